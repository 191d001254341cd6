"""The README's first command: ``nsrt-sim validate`` on the default NSRT parameters.

Runs the full suite through the installed console script (as a user would), so CI proves
that the main job passes, not only its quick subset (tests/cli/test_cli.py).
"""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from nsrt_sim.params import DEFAULT_PARAMS
from validation.cases import INVERSE_TOLERANCES
from validation.suite import suite_cases


def test_full_validate_passes_through_console_script(tmp_path):
    script = Path(sys.executable).parent / "nsrt-sim"
    assert script.is_file(), "console script nsrt-sim not installed beside the interpreter"
    r = subprocess.run([str(script), "validate", "--no-plots", "--out", "v"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    s = json.loads((tmp_path / "v" / "summary.json").read_text())
    assert s["ok"] and s["counts"]["fail"] == 0 and s["counts"]["error"] == 0
    # Every analytic-vs-MuJoCo exact-inverse agreement is within its class's tolerance
    # (validation.cases.INVERSE_TOLERANCES, measured agreement x margin), all <= 1e-8.
    with open(tmp_path / "v" / "checks.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    # the full catalog ran, not the quick subset: every case of suite_cases has its checks
    assert {row["case"] for row in rows} == {c.name for c in suite_cases(DEFAULT_PARAMS)}
    inverse = [row for row in rows if "/inverse-" in row["case"]]
    assert inverse and all(row["status"] == "pass" for row in inverse)
    assert max(float(row["value"]) for row in inverse) <= 1e-8
    known = {v for row in INVERSE_TOLERANCES.values() for v in row.values()}
    assert np.all([float(row["tolerance"]) in known for row in inverse])
    nsrt = [float(r["tolerance"]) for r in inverse if r["case"].startswith("nsrt/")
            and r["check"] == "actuator_force"]
    assert max(nsrt) <= INVERSE_TOLERANCES["drive"]["actuator_force"]
    # the report states the resolution: the smallest relative error per field it detects
    assert s["resolution"]["nsrt"]["actuator_force"]["relative"] == min(nsrt)
    assert "resolution (nsrt" in r.stdout
