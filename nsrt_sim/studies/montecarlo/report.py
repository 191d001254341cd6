"""Monte-Carlo summaries as files and text: ``summary.json``, ``budget.csv``, ``loads.csv``,
``convergence.csv`` (every number a pure function of the per-draw tables) and the printed
budget table (:func:`format_budget`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from nsrt_sim import outputs
from nsrt_sim.params.tolerances import (
    BUDGET_SOURCES,
    PER_POSE_SOURCES,
    REPEATABLE_SOURCES,
    SOURCE_UNITS,
    SOURCES,
)
from nsrt_sim.results import io as result_io

num = result_io.csv_number


def _cell(x: Any) -> str:
    return "" if x is None or x != x else num(x)  # NaN / None: empty cell


def write_summaries(out: Path, summary: dict) -> list[Path]:
    """Write the summary files; returns their paths."""
    out = Path(out)
    files = [result_io.write_json(out / "summary.json", summary)]
    kin = [k for k in BUDGET_SOURCES if k in summary["sources"]]
    pct = [float(p) for p in summary["poses"][0].vertex_percentiles_um]
    head = (["pose", "label", "draws", "vertex_rss_um", "vertex_rms_um"]
            + [f"vertex_p{p:g}_um" for p in pct]
            + ["orientation_rss_urad", "orientation_rms_urad"]
            + [f"orientation_p{p:g}_urad" for p in pct]
            + [f"vertex_share_{k}" for k in kin] + [f"orientation_share_{k}" for k in kin]
            + ["vertex_pass", "orientation_pass", "vertex_rss_after_calibration_um",
               "orientation_rss_after_calibration_urad"])
    lines = [",".join(head)]
    for j, b in enumerate(summary["poses"]):
        row = ([str(j), f'"{b.label}"', str(b.draws), num(b.vertex_rss_um),
                num(b.vertex_rms_um)] + [num(b.vertex_percentiles_um[p]) for p in pct]
               + [num(b.orientation_rss_urad), num(b.orientation_rms_urad)]
               + [num(b.orientation_percentiles_urad[p]) for p in pct]
               + [num(b.vertex_share[k]) for k in kin]
               + [num(b.orientation_share[k]) for k in kin]
               + [str(int(b.vertex_pass)), str(int(b.orientation_pass)),
                  num(b.vertex_rss_after_calibration_um),
                  num(b.orientation_rss_after_calibration_urad)])
        lines.append(",".join(row))
    outputs.write_text(out / "budget.csv", "\n".join(lines) + "\n")
    files.append(out / "budget.csv")
    conv = summary["convergence"]
    keys = [k for k in next(iter(conv.values())) if k != "draws"]
    lines = ["quantity,draws," + ",".join(keys)]
    for q, c in conv.items():
        for i, n in enumerate(c["draws"]):
            lines.append(f"{q},{n}," + ",".join(num(c[k][i]) for k in keys))
    outputs.write_text(out / "convergence.csv", "\n".join(lines) + "\n")
    files.append(out / "convergence.csv")
    if "loads" in summary:
        rows = summary["loads"]["rows"]
        cols = [k for k in rows[0] if k not in ("elevation_deg", "quantity", "unit", "draws")]
        lines = ["quantity,unit,elevation_deg,draws," + ",".join(cols)]
        for r in rows:
            e = "all" if r["elevation_deg"] is None else num(r["elevation_deg"])
            lines.append(f"{r['quantity']},{r['unit']},{e},{r['draws']},"
                         + ",".join(_cell(r[k]) for k in cols))
        outputs.write_text(out / "loads.csv", "\n".join(lines) + "\n")
        files.append(out / "loads.csv")
        shares = summary["loads"].get("shares", [])
        srcs = sorted({k for r in shares for k in r["shares"]}, key=SOURCES.index)
        lines = ["quantity,elevation_deg,r2," + ",".join(f"share_{k}" for k in srcs)]
        for r in shares:
            lines.append(f"{r['quantity']},{num(r['elevation_deg'])},{num(r['r2'])},"
                         + ",".join(_cell(r["shares"].get(k)) for k in srcs))
        outputs.write_text(out / "load_shares.csv", "\n".join(lines) + "\n")
        files.append(out / "load_shares.csv")
    return files


def _kind(source: str) -> str:
    """What a kinematic calibration does to a source: the printed table's last column."""
    if source in REPEATABLE_SOURCES:
        return "calibrated"
    return "per pose" if source in PER_POSE_SOURCES else "left in"


def format_budget(summary: dict) -> str:
    """The budget table (worst pose), the requirement check and the load percentiles.

    Its "after cal um" column is each source's vertex RMS after a kinematic calibration
    (0 for the repeatable sources, unchanged for the others; :class:`PoseBudget`)."""
    req = summary["requirement"]
    q = req["percentile"]
    b = summary["poses"][summary["worst_vertex_pose"]]
    bo = summary["poses"][summary["worst_orientation_pose"]]
    lines = [f"{summary['spec']}: {summary['draws']} draws, {len(summary['poses'])} poses",
             f"worst pose (vertex p{q:g}): {b.label}",
             f"{'source':<26} {'distribution':<22} {'vertex share':>12} {'vertex rms um':>12}"
             f" {'orient share':>12} {'orient rms urad':>14} {'after cal um':>12}"]
    for k, s in summary["sources"].items():
        dist = f"{s['distribution']} {s['scale']:.3g} {SOURCE_UNITS[k]}"
        if not s["budget"]:
            what = "(not applied)" if k == "ujoint_axis" else "(loads only)"
            lines.append(f"{k:<26} {dist:<22} {what:>12}")
            continue
        lines.append(f"{k:<26} {dist:<22} {100 * b.vertex_share[k]:>11.1f}% "
                     f"{b.vertex_variance_um2[k] ** 0.5:>12.2f} "
                     f"{100 * bo.orientation_share[k]:>11.1f}% "
                     f"{bo.orientation_variance_urad2[k] ** 0.5:>14.2f} "
                     f"{0.0 if k in REPEATABLE_SOURCES else b.vertex_variance_um2[k] ** 0.5:>12.2f}"
                     f" ({_kind(k)})")
    lines.append(f"{'RSS (linear)':<49} {'':>12} {b.vertex_rss_um:>12.2f} {'':>12} "
                 f"{bo.orientation_rss_urad:>14.2f} "
                 f"{b.vertex_rss_after_calibration_um:>12.2f}")
    lines.append(f"{'RMS (Monte-Carlo, exact)':<49} {'':>12} {b.vertex_rms_um:>12.2f} "
                 f"{'':>12} {bo.orientation_rms_urad:>14.2f}")
    for p in sorted(b.vertex_percentiles_um):
        lines.append(f"{f'p{p:g} (Monte-Carlo)':<49} {'':>12} "
                     f"{b.vertex_percentiles_um[p]:>12.2f} {'':>12} "
                     f"{bo.orientation_percentiles_urad[p]:>14.2f}")
    lines.append("after cal: a kinematic calibration (joints and homing offsets) removes the "
                 "repeatable sources and leaves the per-pose and stiffness ones; its RSS is "
                 "the limit of noise-free measurements (nsrt-sim calibrate --simulate gives "
                 "it for a tracker noise)")
    if summary.get("sag_elevation_deg") is not None:
        lines.append(f"stiffness sources: the gravity sag's departure from the nominal sag "
                     f"(what a table fitted to the nominal model leaves), at "
                     f"E = {summary['sag_elevation_deg']:g} deg, motors locked")
    vp, op = b.vertex_percentiles_um[q], bo.orientation_percentiles_urad[q]
    lines.append(f"requirement at p{q:g}: vertex {vp:.1f} um vs {req['vertex_position_um']:g} "
                 f"um {'PASS' if vp <= req['vertex_position_um'] else 'FAIL'}; orientation "
                 f"{op:.1f} urad vs {req['orientation_urad']:g} urad "
                 f"{'PASS' if op <= req['orientation_urad'] else 'FAIL'} (worst of all poses)")
    if "loads" in summary:
        ld = summary["loads"]
        lines.append(f"loads ({ld['engine']} engine, {ld['motion']} motion, {ld['samples']} "
                     "samples per elevation; envelope over elevations):")
        lines.append(f"  {'quantity':<28} {'nominal':>10} {'p50':>10} {'p95':>10} "
                     f"{'p99':>10} {'max':>10}")
        for r in ld["rows"]:
            if r["elevation_deg"] is not None:
                continue
            if r["p50"] != r["p50"]:
                lines.append(f"  {r['quantity']:<28} (not produced by this engine/parameters)")
                continue
            lines.append(f"  {r['quantity']:<28} " + " ".join(
                f"{r[k]:>10.4g}" for k in ("nominal", "p50", "p95", "p99", "max")))
        wind = ld.get("wind_case")
        lines.append(f"  wind: {'none' if wind is None else repr(wind) + ' case, design peak'}")
        for r in ld.get("shares", []):
            if r["quantity"] != "peak_force_N":
                continue
            lines.append(f"  peak force variance shares at E = {r['elevation_deg']:g} deg: "
                         + ", ".join(f"{k} {100 * v:.1f}%" for k, v in r["shares"].items())
                         + f" (linear fit R^2 {r['r2']:.3f})")
    return "\n".join(lines)
