"""The control study's NSRT figures for docs/guide/control.md.

``python -m nsrt_sim.studies.control.docs`` runs the study as ``nsrt-sim control`` does
with its defaults on ``models/nsrt.toml``, writes its ``control.json`` to :data:`FIGURES`
(committed) and the Markdown of :func:`figures_md` to ``docs/_generated/control.md``; the
docs build writes the same Markdown from the committed JSON (docs/_ext/nsrt_generate.py),
so every number on the page comes from one run of the study.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

#: The committed figures, relative to the repository: the rigid plant's and the compliant
#: plant's (``--plant compliant``, no sensitivity).
FIGURES = "docs/data/control_nsrt.json"
COMPLIANT_FIGURES = "docs/data/control_nsrt_compliant.json"
#: The answer's terms: (label on the page, term of :data:`.study.TERMS`).
CLAIMS = (("passive rotation in the feed-forward (simplified -> complete)", "passive rotation"),
          ("cylinder spin in the feed-forward (complete -> exact)", "cylinder spin"),
          ("elevation motion in the feed-forward (exact-held-base -> exact)", "moving base"),
          ("drive train in the feed-forward (exact-no-drive -> exact)", "drive train"),
          ("passive rotation in the command (uncompensated -> exact)",
           "passive-rotation command"),
          ("setpoints corrected by the static deflection (exact -> deflection-corrected)",
           "deflection correction"))


def _f(x: float | None) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3g}"


def variant_table(data: dict[str, Any]) -> list[str]:
    """Markdown table: one row per variant, per motion the RMS / max vertex error (um)."""
    motions = list(data["motions"])
    variants: list[str] = []
    for rec in data["motions"].values():
        variants += [v for v in rec["variants"] if v not in variants]
    out = ["| variant | " + " | ".join(f"{m}: RMS / max (µm)" for m in motions) + " |",
           "|---|" + "---|" * len(motions)]
    for v in variants:
        cells = []
        for m in motions:
            f = data["motions"][m]["variants"].get(v)
            cell = ("-" if f is None else
                    f"{_f(f['rms_vertex_error_um'])} / {_f(f['max_vertex_error_um'])}")
            if f is not None and "rms_dynamic_vertex_error_um" in f:
                cell += (f" (dynamic {_f(f['rms_dynamic_vertex_error_um'])} / "
                         f"{_f(f['max_dynamic_vertex_error_um'])})")
            cells.append(cell)
        out.append(f"| `{v}` | " + " | ".join(cells) + " |")
    for m in motions:
        for v, e in data["motions"][m].get("failed", {}).items():
            msg = e.splitlines()[0]
            msg = msg if len(msg) <= 100 else msg[:97] + "..."
            out.append(f"| `{v}` on {m} | FAILED: {msg} |"
                       + " |" * (len(motions) - 1))
    floors = [data["motions"][m]["floor"] for m in motions]
    out.append("| floor (timestep halved) | " + " | ".join(
        "-" if fl is None else f"{_f(fl['rms_vertex_error_um'])} / "
        f"{_f(fl['max_vertex_error_um'])}" for fl in floors) + " |")
    return out


def claim_lines(data: dict[str, Any]) -> list[str]:
    """One bullet per term of :data:`CLAIMS`: its largest gain over the motions and both
    figures, where, and whether any motion measures it."""
    out = []
    for label, term in CLAIMS:
        rows = [g for g in data["gains"] if g["term"] == term]
        if not rows:
            continue
        best = max(rows, key=lambda g: abs(g["gain"]))
        measured = sorted({g["motion"] for g in rows if g["verdict"] != "no measurable gain"})
        where = (f"measurable on {', '.join(measured)}" if measured
                 else "no measurable gain on any motion")
        fig = best["figure"].removesuffix("_um").replace("_", " ")
        out.append(f"- **{label}**: largest change {best['gain']:+.3g} µm of "
                   f"{fig} ({best['motion']}; one count "
                   f"{best['count_um']:.2g} µm, floor {_f(best['floor'])} µm): {where}.")
    return out


def _measured(data: dict[str, Any], term: str) -> list[str]:
    """The motions on which ``term`` has a measurable gain (either figure)."""
    return sorted({g["motion"] for g in data["gains"]
                   if g["term"] == term and g["verdict"] != "no measurable gain"})


def answer_lines(data: dict[str, Any]) -> list[str]:
    """The answer to the paper's claim ("passive rotation and elevation motion are not
    ignorable for precise control"), from the verdicts of the gains."""
    def said(term: str, what: str) -> str:
        on = _measured(data, term)
        if not any(g["term"] == term for g in data["gains"]):
            return f"{what}: not run"
        return (f"{what}: **measurable** on {', '.join(on)}" if on
                else f"{what}: **no measurable gain** on any motion run")

    out = ["- " + said("passive rotation", "The passive rotation in the feed-forward torque"),
           "- " + said("passive-rotation command",
                       "The passive rotation in the motor-angle command"),
           "- " + said("moving base", "The elevation motion in the feed-forward torque"),
           "- " + said("drive train", "The drive train's inertia in the feed-forward torque")]
    sens = data.get("sensitivity")
    comp = data.get("sensitivity_friction_compensated")
    if sens is not None:
        for s in ("rate", "counts_per_rev"):
            r = sens["settings"].get(s)
            label = {"rate": "Servo rate", "counts_per_rev": "Encoder resolution"}[s]
            text = r["threshold"] if r is not None else "not run (no digital servo)"
            if comp is not None and s in comp["settings"]:
                text += (", with friction compensation "
                         + comp["settings"][s]["threshold"])
            out.append(f"- {label} within the {sens['budget_um']:g} µm budget: {text}")
        r = sens["settings"].get("friction_compensation")
        if r is not None:
            e = r["max_vertex_error_um"]
            out.append(f"- Friction compensation: largest vertex error {_f(e[0])} µm off, "
                       f"{_f(e[1])} µm on")
    return out


def _value_label(v: float, unit: str) -> str:
    """``'500 Hz'``, or ``'off'`` / ``'on'`` for a two-valued setting."""
    return ("on" if v else "off") if unit == "off/on" else f"{v:g} {unit}"


def sensitivity_lines(sens: dict[str, Any] | None) -> list[str]:
    """One bullet per setting of the sensitivity: its errors and its threshold."""
    if sens is None:
        return ["No sensitivity was run."]
    out = [f"At the worst motion, `{sens['motion']}`, with the `exact` feed-forward, budget "
           f"{sens['budget_um']:g} µm of the largest vertex error:", ""]
    for s, r in sens["settings"].items():
        pts = ", ".join(f"{_value_label(v, r['unit'])}: {_f(e)} µm" for v, e in
                        zip(r["values"], r["max_vertex_error_um"], strict=True))
        tail = ("" if r["threshold_value"] is None and r["unit"] == "off/on"
                else f"; lowest within the budget: **{r['threshold']}**")
        out.append(f"- `{s}`: {pts}{tail}.")
    for s in sens["unavailable"]:
        out.append(f"- `{s}`: not run (the continuous PD ran, no digital servo).")
    return out


def _compensated_lines(data: dict[str, Any]) -> list[str]:
    """The rate and encoder sweep with friction compensation on, when it was run."""
    sens = data.get("sensitivity_friction_compensated")
    if sens is None:
        return []
    return ["The same with friction compensation on:", "", *sensitivity_lines(sens)[2:], ""]


def figures_md(name: str, data: dict[str, Any]) -> str:
    """The Markdown of the figures page (:data:`FIGURES`'s JSON ``data``; ``name`` the file
    it came from)."""
    sv = data.get("servo")
    servo = ("the continuous PD" if sv is None else
             f"the digital servo at {sv['rate']:g} Hz, {sv['counts_per_rev']:g} counts per "
             f"motor revolution, bandwidth {sv['bandwidth']:g} Hz, damping ratio "
             f"{sv['damping_ratio']:g}, friction compensation "
             f"{'on' if sv['friction_compensation'] else 'off'}")
    head = [f"From `{name}` (parameter set {data['params']['name']}, sha256 "
            f"`{data['params']['sha256'][:12]}`; {servo}; "
            f"{'complete' if data['complete'] else 'INTERRUPTED'}, "
            f"{data['wall_time_s']:.0f} s).", "",
            "Vertex tracking error against the commanded pose:", ""]
    return "\n".join([*head, *variant_table(data), "", "The model terms:", "",
                      *claim_lines(data), "", *sensitivity_lines(data["sensitivity"]), "",
                      *_compensated_lines(data),
                      "What this says about the paper's claim:", "",
                      *answer_lines(data)]) + "\n"


def _relative_paths(data: dict[str, Any], root: Path) -> None:
    """The parameter file's paths in ``data`` relative to the repository ``root`` (the
    committed figures name no folder of the machine that wrote them)."""
    for table, key in (("params", "source"), ("config", "params_file")):
        path = Path(data.get(table, {}).get(key, ""))
        if path.is_absolute() and path.is_relative_to(root):
            data[table][key] = path.relative_to(root).as_posix()


def main(argv: list[str] | None = None) -> int:
    """Run the study as ``nsrt-sim control`` does with its defaults (2 workers) and write
    :data:`FIGURES` and the page's Markdown (``argv`` ``["--plant-compliant"]``: the
    compliant plant without the sensitivity, :data:`COMPLIANT_FIGURES`); the repository
    root is the current folder."""
    from dataclasses import replace

    from nsrt_sim.params import DEFAULT_PARAMS
    from nsrt_sim.results import io as result_io

    from . import report, sensitivity, study

    compliant = bool(argv) and argv[0] == "--plant-compliant"
    plant = "compliant" if compliant else "rigid"
    config = study.ControlConfig(str(DEFAULT_PARAMS), plant=plant,
                                 variants=study.default_variants(plant))
    params = config.check()
    run = study.study(config, jobs=2, progress=False)
    digital = study.servo_spec(params, config) is not None
    sens = None if compliant else sensitivity.sensitivity(
        config, study.worst_motion(run), tuple(sensitivity.SETTINGS),
        sensitivity.DEFAULT_BUDGET_UM, digital, jobs=2, progress=False)
    data = report.summary(run, params, study.gains(run, params), sens)
    if sens is not None and digital and not study.servo_spec(params,
                                                             config).friction_compensation:
        # the rate and the encoder again with the friction law compensated: what they need
        # once friction no longer dominates
        fc = replace(config, servo=(*config.servo, ("friction_compensation", True)))
        data["sensitivity_friction_compensated"] = sensitivity.sensitivity(
            fc, sens["motion"], ("rate", "counts_per_rev"), sensitivity.DEFAULT_BUDGET_UM,
            digital, jobs=2, progress=False)
    name, page = ((COMPLIANT_FIGURES, "control_compliant.md") if compliant
                  else (FIGURES, "control.md"))
    root = Path.cwd()
    _relative_paths(data, root)
    dest = result_io.write_json(root / name, data)
    gen = root / "docs" / "_generated"
    gen.mkdir(parents=True, exist_ok=True)
    (gen / page).write_text(figures_md(name, result_io.read_json(dest)), encoding="utf-8")
    print(report.format_table(result_io.read_json(dest)))
    print(f"wrote {name} and docs/_generated/{page}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
