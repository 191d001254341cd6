"""Elevation sweep: actuator loads over the sky, in parallel, resumable.

For every elevation the chosen motion runs through the chosen engine(s); per actuator the
max, min and RMS force, whether it sees tension (< 0) and/or compression (> 0), the peak
top-joint reaction and the peak elevation-drive torque are kept. Each completed elevation is
written at once (``elevations/E045.00.json`` + ``.npz``, atomically; the JSON is the
completion marker), so an interrupted sweep keeps its work and ``resume=True`` skips it.

The static fit: per actuator, the force at rest at the home pose is fitted over the swept
elevations as ``f(E) = a sin E + b cos E`` and ``f(E) = a sin E + b cos E + c`` by least
squares (exact for a rigid mechanism at rest: gravity in B is g (0, -cos E, sin E) and the
static forces are linear in gravity, physics-notes section 5), with the fit residual.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim import engines, outputs, trajectory
from nsrt_sim.jobs import executors, limits
from nsrt_sim.jobs.executors import run_items
from nsrt_sim.params import PlatformParams, load_params
from nsrt_sim.results import io as result_io
from nsrt_sim.results import plots
from nsrt_sim.trajectory import Motion, MotionError
from nsrt_sim.trajectory import named as motions

#: --engine choices -> engines run
ENGINE_CHOICES = {"analytic": ("analytic",), "mujoco": ("mujoco-inverse",),
                  "both": ("analytic", "mujoco-inverse")}
_LABEL = {"analytic": "analytic", "mujoco-inverse": "mujoco"}


class SweepError(ValueError):
    """Bad sweep settings (elevations, engine, resume of a different sweep)."""


@dataclass(frozen=True)
class SweepConfig:
    """What one sweep computes (compared on ``--resume``).

    Attributes
    ----------
    params : str, parameter file
    params_sha256 : str
    motion : str, motion name (nsrt_sim.trajectory.named)
    duration, sample_rate : float or None, s and Hz
    engine : "analytic", "mujoco" or "both"
    analytic_variant, mujoco_variant : str
    motion_file : str or None, a CSV of platform poses (``nsrt_sim.trajectory.from_csv``,
        without elevation columns) used at every elevation instead of ``motion``
    motion_file_sha256 : str or None, its SHA-256 (so ``--resume`` notices an edited file)
    """

    params: str
    params_sha256: str
    motion: str
    duration: float | None
    sample_rate: float | None
    engine: str
    analytic_variant: str = "exact"
    mujoco_variant: str = "upu"
    motion_file: str | None = None
    motion_file_sha256: str | None = None

    def runs(self) -> list[tuple[str, str]]:
        """(engine, variant) pairs to run."""
        if self.engine not in ENGINE_CHOICES:
            raise SweepError(f"unknown engine {self.engine!r} "
                             f"(known: {', '.join(ENGINE_CHOICES)})")
        var = {"analytic": self.analytic_variant, "mujoco-inverse": self.mujoco_variant}
        return [(e, engines.check_variant(e, var[e])) for e in ENGINE_CHOICES[self.engine]]

    def key(self) -> dict[str, Any]:
        """The settings that must match for ``--resume`` (the file path itself may move)."""
        d = asdict(self)
        d.pop("params")
        if d["motion_file"] is None:  # records written before motion files keep matching
            d.pop("motion_file")
            d.pop("motion_file_sha256")
        else:
            d["motion_file"] = Path(d["motion_file"]).name
        return d

    def motion_at(self, params: PlatformParams, elevation: float) -> Motion:
        """The swept motion at ``elevation`` (rad)."""
        if self.motion_file is not None:
            return motion_from_file(params, self.motion_file, elevation)
        return motions.make_motion(params, self.motion, elevation, duration=self.duration,
                                   sample_rate=self.sample_rate)


def motion_from_file(params: PlatformParams, path: str | Path, elevation: float) -> Motion:
    """The platform motion of a pose CSV at a swept ``elevation`` (rad).

    Raises SweepError if the file has an ``elevation_rad`` column (the sweep sets the
    elevation) and MotionError for anything ``trajectory.from_csv`` rejects.
    """
    path = Path(path)
    if "elevation_rad" in motions.motion_file_columns(path):
        raise SweepError(f"motion file {path}: has an elevation_rad column, but the sweep "
                         "sets the elevation; write the platform poses only "
                         "(trajectory.to_csv(..., base=False)) or drop that column")
    return trajectory.from_csv(params, path, elevation=elevation)








def _stem(elevation_deg: float) -> str:
    """File stem of one elevation: ``E045.00``, ``E010.001``.

    Two decimals at least, up to the 9 that :func:`parse_elevations` keeps (trailing zeros
    dropped), so distinct parsed elevations never share a file and the stems of whole and
    two-decimal elevations stay what they were.
    """
    whole, frac = f"{elevation_deg:.9f}".split(".")
    return f"E{int(whole):03d}.{frac.rstrip('0').ljust(2, '0')}"


def elevation_files(elevations_deg: Sequence[float]) -> list[str]:
    """The files of these elevations relative to the sweep folder (JSON and .npz)."""
    return [f"elevations/{_stem(float(e))}{x}" for e in elevations_deg for x in (".json",
                                                                                 ".npz")]


class DamagedRecord(ValueError):
    """An elevation's files on disk are unreadable or inconsistent (recomputed on resume)."""


def _check_shape(what: str, x: Any, shape: tuple[int, ...]) -> np.ndarray:
    try:
        a = np.asarray(x, float)
    except (TypeError, ValueError):
        raise DamagedRecord(f"{what} is not numeric") from None
    if a.shape != shape:
        raise DamagedRecord(f"{what} has shape {a.shape}, expected {shape}")
    return a


def check_record(path: Path, rec: Any, config: SweepConfig) -> float:
    """Check one completed elevation (its JSON ``rec`` read from ``path`` and its .npz).

    Returns the elevation (deg). Raises DamagedRecord saying what is wrong: engine entries
    not the config's runs, wrong array shapes, an elevation that does not match the file
    name, an .npz that does not open or lacks ``t`` / ``force_<engine>`` of the motion's
    length. (A record of other settings is the caller's SweepError, not damage.)
    The message starts with the damaged file's name.
    """
    try:
        e = _check_json_record(rec, config, path.stem)
    except DamagedRecord as err:
        raise DamagedRecord(f"{path.name}: {err}") from None
    n = len(config.motion_at(load_params(config.params), float(np.radians(e))))
    npz = path.with_suffix(".npz")
    try:
        with np.load(npz) as z:
            arrays = {k: z[k] for k in ["t"] + [f"force_{name}" for name in rec["engines"]]}
    except FileNotFoundError:
        raise DamagedRecord(f"{npz.name} is missing") from None
    except KeyError as err:
        raise DamagedRecord(f"{npz.name} has no array {err}") from None
    except Exception as err:  # BadZipFile, EOFError, OSError, ValueError of a truncated file
        raise DamagedRecord(f"{npz.name} does not open ({type(err).__name__}: {err})") from None
    _check_shape(f"{npz.name}: t", arrays.pop("t"), (n,))
    for k, a in arrays.items():
        _check_shape(f"{npz.name}: {k}", a, (n, 6))
    return e


def _check_json_record(rec: Any, config: SweepConfig, stem: str) -> float:
    """The JSON part of :func:`check_record`; returns the elevation (deg)."""
    if not isinstance(rec, dict) or not isinstance(rec.get("engines"), dict):
        raise DamagedRecord("no engine entries")
    if rec.get("config") != result_io.to_jsonable(config.key()):
        raise DamagedRecord("no settings (config) of this sweep")
    try:
        e = float(rec["elevation_deg"])
    except (KeyError, TypeError, ValueError):
        raise DamagedRecord("no elevation_deg") from None
    if _stem(e) != stem:
        raise DamagedRecord(f"elevation_deg {e:g} does not match the file name")
    want = {_LABEL[eng]: var for eng, var in config.runs()}
    if set(rec["engines"]) != set(want):
        raise DamagedRecord(f"engines {sorted(rec['engines'])}, expected {sorted(want)}")
    for name, s in rec["engines"].items():
        if not isinstance(s, dict):
            raise DamagedRecord(f"engine {name}: not a record")
        try:
            for k in ("max", "min", "rms", "static_force", "tension", "compression"):
                _check_shape(f"{name} {k}", s[k], (6,))
            if s["peak_top_joint"] is not None:
                _check_shape(f"{name} peak_top_joint", s["peak_top_joint"], (6,))
            if s["peak_elevation_torque"] is not None:
                _check_shape(f"{name} peak_elevation_torque", s["peak_elevation_torque"], ())
            w = s["worst"]
            for k in ("actuator", "time_s", "force_N"):
                _check_shape(f"{name} worst {k}", w[k], ())
            if s["variant"] != want[name]:
                raise DamagedRecord(f"engine {name}: variant {s['variant']!r}, "
                                    f"expected {want[name]!r}")
        except (KeyError, TypeError) as err:
            raise DamagedRecord(f"engine {name}: entry {err} missing or malformed") from None
    if len(want) == 2:
        _check_shape("max_abs_difference_N", rec.get("max_abs_difference_N"), ())
    return e


def scan_completed(out: str | Path, config: SweepConfig
                   ) -> tuple[dict[float, dict], dict[float, str]]:
    """The elevations on disk for ``config``: (elevation -> record, elevation -> damage).

    A damaged elevation (see :func:`check_record`; a truncated or unparsable JSON too) is
    keyed by the elevation of its file name. Raises SweepError if the folder holds a
    well-formed record of a different sweep.
    """
    found, damaged = {}, {}
    d = Path(out) / "elevations"
    for p in sorted(d.glob("E*.json")) if d.is_dir() else []:
        try:
            e_name = float(p.stem[1:])
        except ValueError:
            continue  # not one of ours
        try:
            rec = result_io.read_json(p)
        except (OSError, ValueError) as err:  # JSONDecodeError, UnicodeDecodeError
            damaged[e_name] = f"{p.name} is not valid JSON ({err})"
            continue
        if isinstance(rec, dict) and "config" in rec and \
                rec["config"] != result_io.to_jsonable(config.key()):
            raise SweepError(f"{p}: holds a sweep with other settings; use another --out or "
                             "run without --resume")
        try:
            found[check_record(p, rec, config)] = rec
        except DamagedRecord as err:
            damaged[e_name] = str(err)
    return found, damaged


def elevation_stats(result_force: np.ndarray, t: np.ndarray, top: np.ndarray | None,
                    drive: np.ndarray | None) -> dict[str, Any]:
    """Per-actuator load statistics of one run.

    Parameters
    ----------
    result_force : (N, 6) N
    t : (N,) s
    top : (N, 6, 3) N or None, top-joint reaction forces
    drive : (N, 2) N m or None

    Returns
    -------
    dict with max, min, rms (6,) N; tension, compression (6,) bool; peak_top_joint (6,) N or
    None; peak_elevation_torque N m or None; worst (actuator 1..6, time s, force N).
    """
    f = np.asarray(result_force)
    k, i = np.unravel_index(int(np.argmax(np.abs(f))), f.shape)
    return {
        "max": f.max(0), "min": f.min(0), "rms": np.sqrt(np.mean(f**2, 0)),
        "tension": f.min(0) < 0, "compression": f.max(0) > 0,
        "peak_top_joint": None if top is None else np.linalg.norm(top, axis=-1).max(0),
        "peak_elevation_torque": None if drive is None else float(np.abs(drive[:, 0]).max()),
        "worst": {"actuator": int(i) + 1, "time_s": float(t[k]), "force_N": float(f[k, i])},
    }


def run_elevation(config: SweepConfig, elevation_deg: float, out: str | Path) -> dict[str, Any]:
    """Compute one elevation and write its files; returns its JSON record."""
    params = load_params(config.params)
    el = float(np.radians(elevation_deg))
    motion = config.motion_at(params, el)
    home = motions.make_motion(params, "static", el, duration=1.0, sample_rate=1.0)
    record: dict[str, Any] = {"elevation_deg": elevation_deg, "config": config.key(),
                              "engines": {}}
    arrays: dict[str, np.ndarray] = {"t": motion.t}
    forces = {}
    t0 = time.perf_counter()
    for engine, variant in config.runs():
        res = engines.run(engine, variant, params, motion)
        stat = engines.run(engine, variant, params, home)
        name = _LABEL[engine]
        forces[name] = res.actuator_force
        arrays[f"force_{name}"] = res.actuator_force
        s = elevation_stats(res.actuator_force, res.t, res.top_joint_force, res.drive_torque)
        s["variant"] = variant
        s["static_force"] = stat.actuator_force[0]
        s["wall_time_s"] = res.meta.get("wall_time_s")
        record["engines"][name] = s
    if len(forces) == 2:
        record["max_abs_difference_N"] = float(np.abs(forces["analytic"]
                                                      - forces["mujoco"]).max())
    record["wall_time_s"] = time.perf_counter() - t0
    out = Path(out) / "elevations"
    out.mkdir(parents=True, exist_ok=True)
    with outputs.atomic_path(out / (_stem(elevation_deg) + ".npz"), suffix=".npz") as tmp:
        np.savez(tmp, **arrays)
    result_io.write_json(out / (_stem(elevation_deg) + ".json"), record)  # completion marker
    return result_io.to_jsonable(record)


def _run_one(config: SweepConfig, out: str | Path, elevation_deg: float) -> dict[str, Any]:
    return run_elevation(config, elevation_deg, out)


#: Bytes of an elevation's JSON record (measured: about 3 kB for two engines), rounded up.
_RECORD_BYTES = 8192


def check_disk(samples: int, engines: int, elevations: int, out: str | Path,
               force: bool = False) -> None:
    """Refuse a sweep whose per-elevation files would not fit on the disk of ``out`` (unless
    ``force``), before anything starts.

    Per elevation: the ``.npz`` of the time and each engine's forces, ``samples x (1 + 6
    engines)`` 8-byte values, and the JSON record (:data:`_RECORD_BYTES`). Raises
    SweepError naming ``--elevations`` and ``--force``.
    """
    need = elevations * (samples * (1 + 6 * engines) * 8 + _RECORD_BYTES)
    free = outputs.free_disk_bytes(out)
    if not force and need > free:
        raise SweepError(f"--elevations: {elevations} elevations of {samples} samples need "
                         f"about {need / 1e9:.3g} GB of disk space in {out}, "
                         f"{free / 1e9:.3g} GB are free; sweep fewer elevations or a shorter "
                         "motion, or give --force")




def completed(out: str | Path, config: SweepConfig) -> dict[float, dict]:
    """Elevation (deg) -> record of the intact elevations already on disk for this config.

    Raises SweepError if the folder holds elevations of a different sweep.
    """
    return scan_completed(out, config)[0]


def static_fit(elevation_deg: np.ndarray, force: np.ndarray) -> dict[str, Any]:
    """Least-squares fits f = a sin E + b cos E (+ c) per actuator.

    Parameters
    ----------
    elevation_deg : (M,) deg
    force : (M, 6) N

    Returns
    -------
    dict: "sin_cos" and "sin_cos_const", each with coefficients a, b (and c) (6,) N, and the
    residual max and RMS (6,) N; "force_scale" N (max |force|); None entries if there are
    fewer elevations than coefficients. With exactly as many elevations as coefficients the
    fit passes through every point: its residual is zero by construction, not evidence, so
    it is None (``exactly_determined`` True); a residual needs at least one more elevation
    (3 for a sin E + b cos E).
    """
    e = np.radians(np.asarray(elevation_deg, float))
    f = np.asarray(force, float)
    scale = float(np.abs(f).max())
    out: dict[str, Any] = {"force_scale_N": scale}
    for name, cols in (("sin_cos", [np.sin(e), np.cos(e)]),
                       ("sin_cos_const", [np.sin(e), np.cos(e), np.ones_like(e)])):
        A = np.stack(cols, 1)
        if e.size < A.shape[1]:
            out[name] = None
            continue
        coef, *_ = np.linalg.lstsq(A, f, rcond=None)
        r = A @ coef - f
        exact = bool(e.size == A.shape[1])
        fit = {"a_N": coef[0], "b_N": coef[1],
               "residual_max_N": None if exact else np.abs(r).max(0),
               "residual_rms_N": None if exact else np.sqrt(np.mean(r**2, 0)),
               "residual_relative": None if exact else
               (float(np.abs(r).max() / scale) if scale > 0 else 0.0),
               "exactly_determined": exact}
        if A.shape[1] == 3:
            fit["c_N"] = coef[2]
        out[name] = fit
    return out


def summarize(records: dict[float, dict], rating: float | None) -> dict[str, Any]:
    """Aggregate per-elevation records: arrays per engine, worst case, margin, static fit."""
    elev = np.array(sorted(records))
    first = records[elev[0]]
    summary: dict[str, Any] = {"elevations_deg": elev, "engines": {}}
    for name in first["engines"]:
        rows = [records[e]["engines"][name] for e in elev]
        arr = {k: np.array([r[k] for r in rows], float) for k in ("max", "min", "rms",
                                                                  "static_force")}
        worst_row = max(range(len(rows)), key=lambda j: abs(rows[j]["worst"]["force_N"]))
        w = rows[worst_row]["worst"]
        worst = {**w, "elevation_deg": float(elev[worst_row]),
                 "kind": "compression" if w["force_N"] > 0 else "tension"}
        eng: dict[str, Any] = {
            "variant": rows[0]["variant"],
            "max_N": arr["max"], "min_N": arr["min"], "rms_N": arr["rms"],
            "tension": np.array([r["tension"] for r in rows]),
            "compression": np.array([r["compression"] for r in rows]),
            "peak_top_joint_N": None if rows[0]["peak_top_joint"] is None
            else np.array([r["peak_top_joint"] for r in rows], float),
            "peak_elevation_torque_N_m": None if rows[0]["peak_elevation_torque"] is None
            else np.array([r["peak_elevation_torque"] for r in rows], float),
            "worst": worst,
            "static_force_N": arr["static_force"],
            "static_fit": static_fit(elev, arr["static_force"]),
        }
        # Per actuator, the largest |force| over all swept elevations.
        eng["peak_abs_N"] = np.maximum(np.abs(arr["max"]), np.abs(arr["min"])).max(0)
        if rating is not None:
            eng["rating_N"] = rating
            eng["margin_N"] = rating - abs(worst["force_N"])
            eng["utilisation"] = abs(worst["force_N"]) / rating
            eng["exceeded_actuators"] = [int(i) + 1 for i in
                                         np.flatnonzero(eng["peak_abs_N"] > rating)]
        summary["engines"][name] = eng
    if all("max_abs_difference_N" in records[e] for e in elev):
        summary["max_abs_difference_N"] = np.array([records[e]["max_abs_difference_N"]
                                                    for e in elev])
    return summary


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did: summary, records, and which elevations were computed."""

    summary: dict[str, Any]
    computed: list[float]
    skipped: list[float]
    out: Path

    @property
    def exceeded(self) -> bool:
        """True if some actuator's peak |force| exceeds the rating (of any engine)."""
        return any(eng.get("exceeded_actuators") for eng in self.summary["engines"].values())


def run_sweep(config: SweepConfig, elevations_deg: Sequence[float], out: str | Path, *,
              jobs: int = 1, scheduler: str | None = None, resume: bool = False,
              rating: float | None = None,
              plot: bool = True, plot_elevations: Sequence[float] | None = None,
              progress: bool = True,
              log: Callable[[str], None] | None = None) -> SweepOutcome:
    """Run (or resume) a sweep and write sweep.json, sweep.csv, static_fit.csv and plots.

    Parameters
    ----------
    config : SweepConfig
    elevations_deg : elevations, deg (already checked: :func:`parse_elevations`)
    out : output folder
    jobs : worker processes (1: in this process); a LocalCluster's workers with scheduler
    scheduler : None, ``"local"`` or a dask.distributed scheduler address
        (:func:`nsrt_sim.jobs.executors.make_executor`)
    resume : skip elevations already on disk (same config)
    rating : actuator rating, N (margin = rating - worst |force|)
    plot_elevations : elevations for the time-series plot (default: up to 5 spread out)
    progress : show a tqdm progress bar (on stderr)
    log : where resume notes go ("recomputing E = 30 deg: damaged file ..."); default stderr
    """
    if log is None:
        def log(msg: str) -> None:
            print(msg, file=sys.stderr)

    elev = _check_sweep(config, elevations_deg, jobs, scheduler, rating,
                        plot_elevations if plot else None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    todo, skipped, records = _resumed(out, config, elev, resume, log)
    from tqdm import tqdm

    bar = tqdm(total=len(elev), initial=len(skipped), unit="elevation", disable=not progress,
               desc="sweep")
    workers, note = limits.cap_jobs(jobs, max(1, len(todo)))
    if note:
        log(note)

    def done_one(e: float, rec: dict) -> None:
        records[e] = rec
        bar.update(1)

    try:
        # Interrupts cancel the pending elevations and end the workers (executors); on a
        # cluster the workers write the elevation files (a shared output folder).
        run_items(_run_one, todo, workers, done_one, config, out, scheduler=scheduler,
                  scratch=out / executors.SCRATCH_NAME)
    finally:
        bar.close()
    summary = summarize(records, rating)
    summary["config"] = config
    summary["computed_deg"], summary["skipped_deg"] = todo, skipped
    summary["environment"] = _environment(config)
    _write_tables(out, summary)
    if plot:
        summary["plots"] = _plots(out, summary, plot_elevations)
    result_io.write_json(out / "sweep.json", summary)
    return SweepOutcome(summary, todo, skipped, out)


def _check_sweep(config: SweepConfig, elevations_deg: Sequence[float], jobs: int,
                 scheduler: str | None, rating: float | None,
                 plot_elevations: Sequence[float] | None) -> list[float]:
    """The elevations (deg) as floats, after checking the options of :func:`run_sweep`
    (:class:`SweepError` naming the bad one): jobs, scheduler, rating, the engine and
    variants, plot elevations that are swept, elevations the files tell apart."""
    if jobs < 1:
        raise SweepError(f"--jobs must be >= 1, got {jobs}")
    executors.check_options(jobs, scheduler)
    if rating is not None and not np.isfinite(rating):
        raise SweepError(f"--rating must be finite, got {rating}")
    if rating is not None and not rating > 0:
        raise SweepError(f"--rating must be > 0 N, got {rating}")
    config.runs()  # validate engine and variants before starting workers
    elev = [float(e) for e in elevations_deg]
    if plot_elevations is not None:
        missing = [float(p) for p in plot_elevations
                   if not any(abs(float(p) - e) < 1e-9 for e in elev)]
        if missing:
            raise SweepError(f"--plot-elevations {', '.join(f'{m:g}' for m in missing)} deg "
                             "not swept; the swept elevations are "
                             + ", ".join(f"{e:g}" for e in elev) + " deg")
    stems: dict[str, float] = {}
    for e in elev:
        if stems.setdefault(_stem(e), e) != e:
            raise SweepError(f"elevations {stems[_stem(e)]!r} and {e!r} deg differ by less "
                             "than 1e-9 deg (the resolution of the per-elevation files)")
    return elev


def _resumed(out: Path, config: SweepConfig, elev: list[float], resume: bool,
             log: Callable[[str], None]) -> tuple[list[float], list[float], dict[float, dict]]:
    """The elevations to compute, those resumed from valid files on disk (with ``resume``)
    and the resumed records; a damaged file is logged and its elevation recomputed."""
    done, damaged = scan_completed(out, config) if resume else ({}, {})
    for e in elev:
        for d, why in damaged.items():
            if abs(e - d) < 1e-9:
                log(f"recomputing E = {e:g} deg: damaged file {why}")
    todo = [e for e in elev if not any(abs(e - d) < 1e-9 for d in done)]
    skipped = [e for e in elev if e not in todo]
    records = {e: r for e, r in done.items() if any(abs(e - x) < 1e-9 for x in elev)}
    # The resumed elevations are this sweep's files, though not rewritten (nsrt_sim.outputs).
    outputs.reuse(*(out / f for f in elevation_files(skipped)))
    return todo, skipped, records


def _environment(config: SweepConfig) -> dict:
    from nsrt_sim.jobs.provenance import environment

    env = environment()
    env["params"] = {"file": config.params, "sha256": config.params_sha256}
    if config.motion_file is not None:
        env["motion_file"] = {"file": config.motion_file, "sha256": config.motion_file_sha256}
    return env


def _write_tables(out: Path, summary: dict) -> None:
    elev = summary["elevations_deg"]
    rows = []
    for name, eng in summary["engines"].items():
        top, drv = eng["peak_top_joint_N"], eng["peak_elevation_torque_N_m"]
        for j, e in enumerate(elev):
            for i in range(6):
                rows.append((name, float(e), i + 1, float(eng["max_N"][j, i]),
                             float(eng["min_N"][j, i]), float(eng["rms_N"][j, i]),
                             int(eng["tension"][j, i]), int(eng["compression"][j, i]),
                             None if top is None else float(top[j, i]),
                             None if drv is None else float(drv[j]),
                             float(eng["static_force_N"][j, i])))
    result_io.write_table(out / "sweep.csv", [
        "engine", "elevation_deg", "actuator", "max_N", "min_N", "rms_N", "tension",
        "compression", "peak_top_joint_N", "peak_elevation_torque_N_m", "static_force_N"],
        rows)
    fit_rows = []
    for name, eng in summary["engines"].items():
        for model, fit in eng["static_fit"].items():
            if model == "force_scale_N" or fit is None:
                continue
            for i in range(6):
                # An exactly determined fit has no residual: empty cells, not zeros.
                none = fit["residual_max_N"] is None
                fit_rows.append((name, i + 1, model, float(fit["a_N"][i]),
                                 float(fit["b_N"][i]),
                                 float(fit["c_N"][i]) if "c_N" in fit else None,
                                 None if none else float(fit["residual_max_N"][i]),
                                 None if none else float(fit["residual_rms_N"][i])))
    result_io.write_table(out / "static_fit.csv", [
        "engine", "actuator", "model", "a_N", "b_N", "c_N", "residual_max_N",
        "residual_rms_N"], fit_rows)


def _plots(out: Path, summary: dict, plot_elevations: Sequence[float] | None) -> list[str]:
    elev = np.asarray(summary["elevations_deg"])
    cfg = summary["config"]
    files = []
    if plot_elevations is None:
        idx = np.unique(np.linspace(0, elev.size - 1, min(5, elev.size)).round().astype(int))
        sel = [float(elev[i]) for i in idx]
    else:
        # run_sweep has checked that every requested elevation was swept
        sel = [float(elev[np.argmin(np.abs(elev - e))]) for e in plot_elevations]
    for name, eng in summary["engines"].items():
        model = f"{name} {eng['variant']}"
        files.append(plots.force_envelope(
            out / "plots" / f"envelope_{name}.png", elev, eng["max_N"], eng["min_N"],
            eng["rms_N"], f"Actuator force envelope vs elevation: {cfg.motion} motion, "
            f"{Path(cfg.params).stem}", model, eng.get("rating_N")))
        series = {}
        t = None
        for e in sel:
            with np.load(out / "elevations" / (_stem(e) + ".npz")) as z:
                t = z["t"]
                series[e] = z[f"force_{name}"]
        if series:
            files.append(plots.series_by_elevation(
                out / "plots" / f"forces_vs_time_{name}.png", t, series,
                f"Actuator driving force vs time at selected elevations: {cfg.motion} motion, "
                f"{Path(cfg.params).stem}", model))
    return [str(Path(f).relative_to(out)) for f in files]


def format_summary(summary: dict) -> str:
    """A short readable text summary of a sweep."""
    lines = []
    elev = summary["elevations_deg"]
    lines.append(f"swept {len(elev)} elevations {elev[0]:g}..{elev[-1]:g} deg "
                 f"({len(summary['computed_deg'])} computed, "
                 f"{len(summary['skipped_deg'])} resumed from disk)")
    for name, eng in summary["engines"].items():
        w = eng["worst"]
        lines.append(f"{name} {eng['variant']}: worst |force| {abs(w['force_N']):.4g} N "
                     f"({w['kind']}) on actuator {w['actuator']} at E = "
                     f"{w['elevation_deg']:g} deg, t = {w['time_s']:.4g} s")
        if "margin_N" in eng:
            lines.append(f"  rating {eng['rating_N']:g} N: margin {eng['margin_N']:.4g} N "
                         f"({100 * eng['utilisation']:.1f} % used)")
            for i in eng["exceeded_actuators"]:
                lines.append(f"  EXCEEDED: actuator {i} peak |force| "
                             f"{eng['peak_abs_N'][i - 1]:.4g} N > rating {eng['rating_N']:g} N")
        if eng["peak_elevation_torque_N_m"] is not None:
            pk = np.asarray(eng["peak_elevation_torque_N_m"])
            lines.append(f"  peak elevation-drive torque {pk.max():.4g} N m at E = "
                         f"{elev[int(np.argmax(pk))]:g} deg")
        fit = eng["static_fit"]["sin_cos"]
        if fit is None:
            lines.append(f"  static fit f = a sin E + b cos E: skipped, {len(elev)} elevation "
                         "swept (needs at least 2, and 3 for a residual)")
        elif fit["exactly_determined"]:
            lines.append("  static fit f = a sin E + b cos E: 2 elevations determine a, b "
                         "exactly; no residual (needs at least 3 elevations)")
        if fit is not None and fit["exactly_determined"]:
            lines.append("    a (N): " + ", ".join(f"{x:.4g}" for x in fit["a_N"]))
            lines.append("    b (N): " + ", ".join(f"{x:.4g}" for x in fit["b_N"]))
        elif fit is not None:
            lines.append(f"  static fit f = a sin E + b cos E: max residual "
                         f"{np.max(fit['residual_max_N']):.3g} N "
                         f"({fit['residual_relative']:.2g} of "
                         f"{eng['static_fit']['force_scale_N']:.4g} N)")
            lines.append("    a (N): " + ", ".join(f"{x:.4g}" for x in fit["a_N"]))
            lines.append("    b (N): " + ", ".join(f"{x:.4g}" for x in fit["b_N"]))
    if "max_abs_difference_N" in summary:
        lines.append(f"analytic vs mujoco: max |difference| "
                     f"{np.max(summary['max_abs_difference_N']):.3g} N")
    return "\n".join(lines)


__all__ = ["SweepConfig", "SweepError", "DamagedRecord", "run_sweep",
           "static_fit", "check_record", "scan_completed",
           "format_summary", "MotionError"]
