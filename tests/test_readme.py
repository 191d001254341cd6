"""The README stays true: its Python example runs, and CI runs its test command."""

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def test_readme_python_example_runs():
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)
    res, mj, fwd = ns["res"], ns["mj"], ns["fwd"]
    assert res.actuator_force.shape == (1001, 6)
    # The example promises the two engines agree: exact inverse to round-off (1e-8 of peak is
    # the validation tolerance), forward simulation within 0.1 % of peak.
    peak = np.abs(res.actuator_force).max()
    assert np.abs(mj.actuator_force - res.actuator_force).max() <= 1e-8 * peak
    assert np.abs(fwd.actuator_force - res.actuator_force).max() <= 1e-3 * peak


def test_readme_opens_with_the_two_commands_and_ci_runs_the_second():
    block = re.search(r"```bash\n(.*?)```", README, re.S).group(1).strip().splitlines()
    assert len(block) == 2
    assert block[0].endswith("pip install -e . && nsrt-sim validate")
    ci = (ROOT / ".ci" / "run").read_text()
    for step in block[1].split(" && ")[2:]:  # after creating and activating the venv
        assert step.replace("'", '"') in ci.replace("pytest -q", "pytest"), step
