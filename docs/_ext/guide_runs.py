"""The guide pages' recorded command runs: what each console block of ``docs/guide/`` shows.

A guide page never holds a typed console output or a measured figure: it includes
``docs/_generated/guide/NAME.md``, which the docs build writes (:func:`console_md`,
:func:`checks_md`) from the committed record ``docs/data/guide_runs.json``. The record is
made by running the commands of :data:`RUNS` as a user would, each in an empty folder::

    python docs/_ext/guide_runs.py --write            # every run (a few minutes)
    python docs/_ext/guide_runs.py --write sweep size # only these, the others kept

and holds each run's command, exit code and console output (stdout and stderr as a
terminal shows them), the files it wrote that the docs show (copied into ``docs/``) and,
for ``validate``, every check of its ``checks.csv``; with the date, the machine and the
git commit. The docs build reads the record only: it runs offline and deterministically.
``tests/test_docs.py`` checks that no guide page holds a console output or a recorded
figure outside these includes.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
#: The committed record, relative to the repository.
RECORD = "docs/data/guide_runs.json"
#: The generated pages' folder, relative to ``docs/``.
GENERATED = "_generated/guide"


@dataclass(frozen=True)
class GuideRun:
    """One recorded command.

    Attributes
    ----------
    name : str
        The include's name (``docs/_generated/guide/NAME.md``).
    argv : tuple of str
        The arguments after ``nsrt-sim``, as the page shows them.
    show : tuple of str
        Regular expressions of the output lines the page shows (each gap of left-out lines
        becomes one ``...``); empty: every line.
    files : tuple of (str, str)
        Files the run writes (relative to its folder) and where the docs keep them
        (relative to the repository).
    checks : bool
        Record the ``checks.csv`` of the run's output folder (``validate``).
    """

    name: str
    argv: tuple[str, ...]
    show: tuple[str, ...] = ()
    files: tuple[tuple[str, str], ...] = ()
    checks: bool = False
    output_folder: str = field(default="")


_TRACK = ("simulate", "--motion", "track", "--ra", "24.422083", "--start",
          "2026-10-15T18:08:22", "--duration", "600", "--sample-rate", "10")

#: Every recorded run, in the order ``--write`` runs them.
RUNS = (
    GuideRun("validate", ("validate",), output_folder="out/validate", checks=True,
             show=(r"^\[1/", r"^check ", r"^nsrt/inverse-upu/default-E45: "
                   r"(actuator_force|elevation_torque|top_joint_force) ",
                   r"^nsrt/forward-upu/default-E45: (actuator_force|position_error) ",
                   r"^nsrt/effect-moving-base/slew-E5to90: actuator 4 ",
                   r"^resolution ", r"effect-passive-rotation/default-E45: effect",
                   r"^validation (PASSED|FAILED)")),
    GuideRun("inspect", ("inspect", "--elevation", "30", "--duration", "2"),
             files=(("out/inspect/discrepancy_top_joint_force.png",
                     "docs/discrepancy_top_joint_force.png"),)),
    GuideRun("sweep", ("sweep", "--jobs", "2", "--rating", "5000"),
             files=(("out/sweep/plots/envelope_analytic.png", "docs/envelope_analytic.png"),
                    ("out/sweep/plots/forces_vs_time_analytic.png",
                     "docs/forces_vs_time_analytic.png"))),
    GuideRun("size", ("size", "--jobs", "2")),
    GuideRun("size_default", ("size", "--motions", "default", "--no-wind", "--no-plots")),
    GuideRun("accuracy", ("accuracy", "--motions", "corners,slew,default,move")),
    GuideRun("accuracy_mujoco", ("accuracy", "--motions", "move", "--mujoco", "--no-plots"),
             show=(r"^MuJoCo cross-check",)),
    GuideRun("montecarlo", ("montecarlo", "models/nsrt_tolerances.toml", "--draws", "2000",
                            "--jobs", "2"),
             files=tuple((f"out/montecarlo/plots/{n}.png", f"docs/montecarlo/{n}.png")
                         for n in ("histograms", "budget_shares", "convergence"))),
    GuideRun("wind", ("wind",)),
    GuideRun("wind_mujoco", ("wind", "--mujoco", "--no-plots"),
             show=(r"^MuJoCo check", r"^  (lateral|tilt) ", r"^  (PASS|FAIL)")),
    GuideRun("track_3c48", _TRACK + ("--dec", "33.15976")),
    GuideRun("track_3c48_prismatic", _TRACK + ("--dec", "33.15976", "--drive", "ignored")),
    GuideRun("track_zenith", _TRACK + ("--dec", "43.03")),
    GuideRun("track_keyhole", _TRACK + ("--dec", "43.37")),
    GuideRun("render", ("render", "--elevation", "60", "--time", "3", "-o",
                        "docs/render_E60.png"),
             files=(("docs/render_E60.png", "docs/render_E60.png"),)),
    GuideRun("render_mode", ("render", "--mode", "1", "--elevation", "45")),
)


def run_named(name: str) -> GuideRun:
    """The run of :data:`RUNS` called ``name`` (``KeyError`` naming it otherwise)."""
    for run in RUNS:
        if run.name == name:
            return run
    raise KeyError(f"no guide run {name!r}; known: {', '.join(r.name for r in RUNS)}")


# --------------------------------------------------------------------------- recording

def terminal_text(raw: str) -> str:
    """``raw`` as a terminal leaves it: of each line the part after its last carriage
    return (a progress bar redrawn in place), trailing blanks and blank lines at the end
    removed."""
    lines = [line.rsplit("\r", 1)[-1].rstrip() for line in raw.split("\n")]
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines)


def _read_checks(path: Path) -> list[dict[str, str]]:
    keep = ("case", "check", "metric", "value", "tolerance", "unit", "status")
    with path.open(encoding="utf-8", newline="") as f:
        return [{k: row[k] for k in keep} for row in csv.DictReader(f)]


def record(run: GuideRun) -> dict[str, Any]:
    """Run ``nsrt-sim`` with ``run.argv`` in an empty folder (``models`` a link to the
    repository's) and return its record: ``argv``, ``exit_code``, ``output`` (stdout and
    stderr, :func:`terminal_text`) and, with ``run.checks``, ``checks`` (the rows of
    ``checks.csv``). The files of ``run.files`` are copied into the repository."""
    exe = shutil.which("nsrt-sim", path=str(Path(sys.executable).parent)) or "nsrt-sim"
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1", PYTHONHASHSEED="0")
    with tempfile.TemporaryDirectory(prefix="nsrt-guide-") as tmp:
        (Path(tmp) / "models").symlink_to(REPO / "models")
        proc = subprocess.run([exe, *run.argv], cwd=tmp, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, check=False)
        out: dict[str, Any] = {"argv": list(run.argv), "exit_code": proc.returncode,
                               "output": terminal_text(proc.stdout)}
        if run.checks:
            out["checks"] = _read_checks(Path(tmp) / run.output_folder / "checks.csv")
        for src, dst in run.files:
            shutil.copyfile(Path(tmp) / src, REPO / dst)
    return out


def _machine() -> dict[str, Any]:
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, text=True,
                            stdout=subprocess.PIPE, check=False).stdout.strip()
    return {"date": datetime.now(timezone.utc).strftime("%Y-%m-%d"), "commit": commit,
            "cpu_count": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version()}


def write(names: list[str]) -> Path:
    """Record the runs ``names`` (all of :data:`RUNS` when empty) into :data:`RECORD`,
    keeping the other runs' records; return the record's path."""
    path = REPO / RECORD
    data = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {"runs": {}}
    todo = [run_named(n) for n in names] if names else list(RUNS)
    for run in todo:
        print(f"recording {run.name}: nsrt-sim {' '.join(run.argv)}", flush=True)
        entry = record(run)
        entry.update(_machine())
        data["runs"][run.name] = entry
    data["runs"] = {r.name: data["runs"][r.name] for r in RUNS if r.name in data["runs"]}
    path.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    return path


# --------------------------------------------------------------------------- pages

#: A progress bar's line (``NAME:  45%|████▌ | 9/20 [...]``), redrawn in place on a terminal.
PROGRESS = re.compile(r"^[^|]*: *\d+%\|")


def shown_lines(output: str, show: tuple[str, ...]) -> list[str]:
    """The lines of ``output`` that match a pattern of ``show`` (all when empty), each gap
    of left-out lines replaced by one ``...``; progress bars (:data:`PROGRESS`) and blank
    lines are left out."""
    lines = [x for x in output.splitlines() if x.strip() and not PROGRESS.match(x)]
    if not show:
        return lines
    pats = [re.compile(p) for p in show]
    out: list[str] = []
    for line in lines:
        if any(p.search(line) for p in pats):
            out.append(line)
        elif not out or out[-1] != "...":
            out.append("...")
    return out


def _provenance(entry: dict[str, Any]) -> str:
    return (f"<small>Recorded {entry['date']} at commit `{entry['commit']}` on "
            f"{entry['cpu_count']} cores ({entry['platform']}), exit code "
            f"{entry['exit_code']}, by `python docs/_ext/guide_runs.py --write`.</small>")


def command_line(argv: list[str]) -> str:
    """``$ nsrt-sim ARGS`` as a shell line (arguments with a blank quoted)."""
    return "$ nsrt-sim " + " ".join(a if a and " " not in a else repr(a) for a in argv)


def console_md(run: GuideRun, entry: dict[str, Any]) -> str:
    """The Markdown of one recorded run: a console block (the command, the shown lines of
    its output, :func:`shown_lines`) and a line saying where it comes from."""
    body = [command_line(entry["argv"])] + shown_lines(entry["output"], run.show)
    return ("<!-- generated by docs/_ext/nsrt_generate.py from " + RECORD
            + "; do not edit -->\n\n```console\n" + "\n".join(body) + "\n```\n\n"
            + _provenance(entry) + "\n")


_PRISMATIC = r"^nsrt/inverse-up[us](-wrench)?/"
#: The tables of measured checks the guide pages include, from the ``validate`` run's
#: ``checks.csv``: name to its groups of cases, each (label, the regular expression of the
#: case names, ``"info"`` for the measured effects or ``""`` for the pass/fail checks).
CHECK_TABLES: dict[str, tuple[tuple[str, str, str], ...]] = {
    "validate_checks": (
        ("NSRT exact inverse, prismatic", _PRISMATIC, ""),
        ("NSRT exact inverse, drive train", r"^nsrt/inverse-up[us]-drive", ""),
        ("Tsai exact inverse", r"^tsai2000/inverse-", ""),
        ("NSRT forward", r"^nsrt/forward-", ""),
        ("Tsai forward", r"^tsai2000/forward-", ""),
        ("NSRT effects", r"^nsrt/effect-(passive-rotation|cylinder-spin|moving-base)", "info"),
        ("Tsai effects", r"^tsai2000/effect-", "info"),
    ),
    "drive_train_checks": (
        ("exact inverse, drive train", r"^nsrt/inverse-up[us]-drive", ""),
        ("forward, drive train", r"^nsrt/forward-upu-drive", ""),
        ("drive train − prismatic", r"^nsrt/effect-drive-train/", "info"),
        ("screw pitch alone − prismatic", r"^nsrt/effect-screw-pitch/", "info"),
    ),
    "elastic_checks": (
        ("static deflection", r"^nsrt/elastic-static-", ""),
        ("modes", r"^nsrt/elastic-modes-", ""),
        ("ring-down", r"^nsrt/elastic-ringdown-", ""),
        ("elastic slew", r"^nsrt/elastic-slew-", ""),
    ),
    "track_checks": (
        ("tracks, exact inverse", r"^nsrt/inverse-upu/track-", ""),
        ("tracks, moving base − base held", r"^nsrt/effect-moving-base/track-", "info"),
    ),
}


def _value(row: dict[str, str]) -> float | None:
    try:
        return abs(float(row["value"]))
    except (KeyError, ValueError):
        return None


def _num(text: str) -> str:
    """A number of ``checks.csv`` to 3 significant digits (``—`` when empty)."""
    try:
        return f"{float(text):.3g}"
    except ValueError:
        return text or "—"


def worst_checks(rows: list[dict[str, str]], case: str, kind: str = "") -> list[
        tuple[str, str, float, str, str, str]]:
    """Per check name (field and metric) of the cases matching the pattern ``case``: the
    worst (largest) value, the case it occurs in, the tolerance and the unit; status
    ``pass`` or ``fail`` only (``info`` rows when ``kind == "info"``); in first-seen
    order."""
    pat = re.compile(case)
    best: dict[tuple[str, str], tuple[float, str, str, str]] = {}
    for row in rows:
        status = row.get("status", "")
        if not pat.search(row.get("case", "")) or (status == "info") != (kind == "info"):
            continue
        v = _value(row)
        if v is None:
            continue
        key = (row.get("check", ""), row.get("metric", ""))
        if key not in best or v > best[key][0]:
            best[key] = (v, row["case"], row.get("tolerance", ""), row.get("unit", ""))
    return [(k[0], k[1], *rest) for k, rest in best.items()]


def checks_md(rows: list[dict[str, str]], selectors: list[tuple[str, str, str]],
              entry: dict[str, Any] | None = None) -> str:
    """A Markdown table of the worst measured value per check over groups of cases.

    Parameters
    ----------
    rows : list of dict
        The rows of a recorded ``checks.csv`` (``case``, ``check``, ``metric``, ``value``,
        ``tolerance``, ``unit``, ``status``).
    selectors : list of (str, str, str)
        Per group: its label, the regular expression of its case names, ``"info"`` for the
        measured effects or ``""`` for the pass/fail checks.
    entry : dict, optional
        The run's record (its provenance line under the table).
    """
    out = ["<!-- generated by docs/_ext/nsrt_generate.py from " + RECORD + "; do not edit -->",
           "", "| cases | check | metric | worst measured | in case | tolerance |",
           "|---|---|---|---|---|---|"]
    for label, case, kind in selectors:
        for check, metric, v, where, tol, unit in worst_checks(rows, case, kind):
            value = f"{v:.3g}" + (f" {unit}" if unit not in ("", "1", "-") else "")
            out.append(f"| {label} | `{check}` | {metric.replace('|', '&#124;')} | {value} | "
                       f"`{where}` | {_num(tol)} |")
    out.append("")
    if entry is not None:
        out += [_provenance(entry), ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """``python docs/_ext/guide_runs.py --write [NAME ...]``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help="record the runs")
    parser.add_argument("names", nargs="*", help="runs to record (default: all)")
    args = parser.parse_args(argv)
    if not args.write:
        parser.error("nothing to do: pass --write")
    print(f"wrote {write(args.names)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
