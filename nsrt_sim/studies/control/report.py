"""The control study's printed table and files: ``control.json``, ``control.csv`` (one row
per motion and variant), ``gains.csv`` (one row per motion, model term and figure),
``sensitivity.csv`` (one row per setting and value) and ``plots/error_<motion>.png``
(docs/guide/control.md, "Outputs")."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from nsrt_sim.outputs import write_csv_table
from nsrt_sim.params import PlatformParams
from nsrt_sim.results import io as result_io

from .metrics import SCALARS
from .study import DYNAMIC, ControlRun, count_um, counts_per_rev, servo_spec

#: control.csv's columns after motion and variant (units in the names; the dynamic
#: figures empty on the rigid plant).
CSV_COLUMNS = (*SCALARS, *DYNAMIC, *(f"rms_leg{i}_error_um" for i in range(1, 7)),
               "timestep_s")
_HEAD = ("variant", "rms vertex um", "max vertex um", "rms tilt urad", "max leg um",
         "peak T N m", "rms T N m", "sat s")


def _servo_dict(params: PlatformParams, run: ControlRun) -> dict[str, Any] | None:
    spec = servo_spec(params, run.config)
    return None if spec is None else asdict(spec)


def summary(run: ControlRun, params: PlatformParams, gains: list[dict[str, Any]],
            sensitivity: dict[str, Any] | None) -> dict[str, Any]:
    """The JSON-ready record of the study: ``motions`` {motion: {name, floor, variants
    {variant: figures}}}, ``gains``, ``count_um``, ``sensitivity``, ``complete``."""
    motions: dict[str, Any] = {}
    for m in run.config.motions:
        variants = {v: run.metrics[(m, v)] for v in run.config.variants
                    if (m, v) in run.metrics}
        failed = {v: e for (mm, v), e in run.failed.items() if mm == m}
        motions[m] = {"name": run.motion_names.get(m), "floor": run.floors.get(m),
                      "variants": variants, "failed": failed}
    return {"params": {"name": params.name, "source": str(params.source),
                       "sha256": params.sha256},
            "config": asdict(run.config), "servo": _servo_dict(params, run),
            "counts_per_rev": counts_per_rev(params, run.config),
            "count_um": count_um(params, counts_per_rev(params, run.config)),
            "motions": motions, "gains": gains, "sensitivity": sensitivity,
            "complete": run.complete, "wall_time_s": run.wall_time_s}


def format_table(data: dict[str, Any]) -> str:
    """The printed report of :func:`summary`'s record: per motion the variant table and
    the gains, then the sensitivity."""
    sv = data["servo"]
    lines = ["servo: " + ("continuous PD (no sampling, encoder, saturation or friction)"
                          if sv is None else
                          f"digital, {sv['rate']:g} Hz, {sv['counts_per_rev']:g} counts/rev, "
                          f"bandwidth {sv['bandwidth']:g} Hz, friction compensation "
                          f"{'on' if sv['friction_compensation'] else 'off'}")]
    widths = (22, 14, 14, 14, 11, 11, 11, 8)
    for m, rec in data["motions"].items():
        lines.append(f"{m}: {rec['name']}")
        lines.append("  " + "".join(h.rjust(w) if k else h.ljust(w)
                                    for k, (h, w) in enumerate(zip(_HEAD, widths,
                                                                   strict=True))))
        for v, f in rec["variants"].items():
            cells = [f[k] for k in ("rms_vertex_error_um", "max_vertex_error_um",
                                    "rms_orientation_error_urad", "max_leg_error_um",
                                    "peak_motor_torque_nm", "rms_motor_torque_nm",
                                    "saturation_time_s")]
            lines.append("  " + v.ljust(widths[0]) + "".join(
                f"{c:.4g}".rjust(w) for c, w in zip(cells, widths[1:], strict=True)))
        dyn = [(v, f) for v, f in rec["variants"].items() if DYNAMIC[0] in f]
        if dyn:
            lines.append("  dynamic vertex error (against the quasi-static equilibrium), "
                         "rms / max um: " + ", ".join(
                             f"{v} {f[DYNAMIC[0]]:.3g} / {f[DYNAMIC[1]]:.3g}" for v, f in dyn))
        for v, e in rec.get("failed", {}).items():
            lines.append(f"  {v}: FAILED, the plant went unstable ({e})")
        fl = rec["floor"]
        if fl is not None:
            lines.append(f"  run-to-run floor (timestep halved): rms vertex "
                         f"{fl['rms_vertex_error_um']:.3g} um, max vertex "
                         f"{fl['max_vertex_error_um']:.3g} um")
    lines.append(f"gains (one encoder count = {data['count_um']:.3g} um of leg length):")
    for g in data["gains"]:
        lines.append(f"  {g['motion']:6s} {g['term']:25s} {g['figure']:20s} "
                     f"{g['gain']:+.3g} um: {g['verdict']}")
    if not data["gains"]:
        lines.append("  none: no model term's pair of variants was run (--variants)")
    lines += format_sensitivity(data["sensitivity"])
    if not data["complete"]:
        lines.append("INTERRUPTED: the figures above are the runs that completed")
    return "\n".join(lines)


def format_sensitivity(sens: dict[str, Any] | None) -> list[str]:
    """The sensitivity lines of the printed report ([] without one)."""
    if sens is None:
        return []
    out = [f"sensitivity at {sens['motion']} (exact feed-forward), budget "
           f"{sens['budget_um']:g} um of the largest vertex error:"]
    for s, r in sens["settings"].items():
        pts = ", ".join(f"{v:g}: {e:.3g}" for v, e in zip(r["values"],
                                                           r["max_vertex_error_um"],
                                                           strict=True))
        out.append(f"  {s} ({r['unit']}: max vertex um) {pts}; lowest within the "
                   f"budget: {r['threshold']}")
    for s in sens["unavailable"]:
        out.append(f"  {s}: not run (the continuous PD ran: no digital servo)")
    return out


def _rows(data: dict[str, Any]) -> list[list[Any]]:
    rows = []
    for m, rec in data["motions"].items():
        for v, f in rec["variants"].items():
            rows.append([m, v, *(f[k] for k in SCALARS), *(f.get(k) for k in DYNAMIC),
                         *f["rms_leg_error_um"], f["timestep_s"]])
    return rows


def write_outputs(out: str | Path, run: ControlRun, data: dict[str, Any],
                  plot: bool = True) -> list[str]:
    """Write the study's files into ``out`` (module docstring); their names relative to
    ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv_table(out / "control.csv", ("motion", "variant", *CSV_COLUMNS), _rows(data))
    g_cols = ("motion", "term", "simpler", "with_term", "figure", "simpler_value_um",
              "with_term_value_um", "gain_um", "count_um", "floor_um", "verdict")
    write_csv_table(out / "gains.csv", g_cols,
                    [[g[k] for k in ("motion", "term", "simpler", "with_term", "figure",
                                     "simpler_value", "with_term_value", "gain",
                                     "count_um", "floor", "verdict")]
                     for g in data["gains"]])
    files = ["control.csv", "gains.csv"]
    sens = data["sensitivity"]
    if sens is not None:
        rows = [[s, r["unit"], v, a, b] for s, r in sens["settings"].items()
                for v, a, b in zip(r["values"], r["rms_vertex_error_um"],
                                   r["max_vertex_error_um"], strict=True)]
        write_csv_table(out / "sensitivity.csv", ("setting", "unit", "value",
                                                  "rms_vertex_error_um",
                                                  "max_vertex_error_um"), rows)
        files.append("sensitivity.csv")
    if plot:
        from . import plots

        for m in run.config.motions:
            series = {v: run.series[(m, v)] for v in run.config.variants
                      if (m, v) in run.series}
            if series:
                p = plots.error_vs_time(out / "plots" / f"error_{m}.png", series,
                                        f"{data['params']['name']}: tracking error, "
                                        f"{run.motion_names.get(m, m)}")
                files.append(str(p.relative_to(out)))
    result_io.write_json(out / "control.json", data)
    return [*files, "control.json"]
