"""What a kinematic calibration buys: ``nsrt-sim calibrate --simulate``, a Monte-Carlo
study of calibrations of simulated platforms (docs/calibration-study.md).

Per draw ``i`` of the tolerance spec (:mod:`nsrt_sim.params.tolerances`):

1. the true platform: the nominal joint centres plus the drawn ``base_joint`` and
   ``platform_joint`` errors, the true homing offset the parameter set's ``[home]
   leg_length_offset`` plus the drawn ``leg_length`` (repeatable part) and ``homing``
   values (the values of :func:`nsrt_sim.studies.montecarlo.draws.sample_draws`, the same
   as the Monte-Carlo budget's draw ``i``);
2. for each number of poses N of the grid, the measurement poses of
   :func:`nsrt_sim.studies.calibration.poses.select_poses` (the same for every draw): the
   controller commands the nominal inverse kinematics (the indicated lengths), the true
   legs are the indicated lengths plus the true offsets plus the per-pose error
   (``leg_length_per_pose`` drawn at each measurement pose, pose set ``N`` of
   :func:`~nsrt_sim.studies.montecarlo.draws.sample_per_pose`) plus, with a
   ``[stiffness]`` table and a measurement elevation, each leg's gravity extension (the
   analytic static deflection, motors locked, through :func:`nsrt_sim.engines.
   elastic_function`, with the drawn stiffness factors on the parts' compliances); the
   true pose is their exact forward kinematics;
3. the tracker measures that pose with a normal noise of sigma ``s`` per position
   coordinate and ``s * rotation_noise_urad_per_um`` per roll, pitch, yaw (one standard
   normal vector per draw and pose set, scaled by each noise of the grid: the noise
   levels compare the same draws); the calibration
   (:func:`nsrt_sim.studies.calibration.identification.identify`) is given the measured poses,
   the indicated lengths, the noise (``sigma_`` columns: the tracker's and the per-pose
   leg sigma) and, with a noise, the tolerance spec as its prior (the offset's prior the
   repeatable leg-length and homing sigmas together). The gravity extension of the
   nominal model, which ``identify`` adds for an ``elevation_rad`` column, is added to
   the indicated lengths handed to it (the same model term, computed once per pose set);
4. the true vertex error at the spec's evaluation poses (the 64 workspace corners of the
   NSRT spec), before (commands of the nominal set) and after (commands of the calibrated
   set) calibration, each with the per-pose leg error of the evaluation poses (pose set
   0, the Monte-Carlo budget's) left in. The gravity sag is left out there: its nominal
   part is a look-up table's, its departure is the Monte-Carlo budget's stiffness share.

Determinism: every random number depends on ``(seed, draw, source or stream, pose)``
alone, so the per-draw table is bit-identical for any chunking, executor or resume, and
every summary is a pure function of it. The summary per grid point (N, s) is the p50 and
p95 of the vertex error before and after, each the largest over the evaluation poses of
the percentile over the draws (as ``nsrt-sim montecarlo`` reports its worst pose).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim import outputs
from nsrt_sim.jobs import chunks
from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import matrix_to_rpy, rpy_to_matrix
from nsrt_sim.params import PlatformParams, load_params
from nsrt_sim.params.tolerances import (
    PER_POSE_SOURCES,
    STIFFNESS_SOURCES,
    ToleranceSpec,
    load_tolerances,
)
from nsrt_sim.results import io as result_io
from nsrt_sim.studies.calibration import model
from nsrt_sim.studies.calibration.identification import CalibrationError, identify
from nsrt_sim.studies.calibration.measurements import Measurements
from nsrt_sim.studies.calibration.poses import select_poses
from nsrt_sim.studies.montecarlo import draws as mc
from nsrt_sim.threads import one_blas_thread

#: Default numbers of measurement poses of the grid.
DEFAULT_POSES = (12, 25, 50)
#: Default tracker noises of the grid, um per position coordinate (1 sigma). ESTIMATE: a
#: laser tracker measures a point to about 15 um + 6 um/m (MPE, 2 sigma) at the few metres
#: of a subreflector survey, so ~10 um (1 sigma) per coordinate of the platform origin
#: fitted to several targets; 5 and 20 um bracket a better and a worse survey.
DEFAULT_NOISE_UM = (5.0, 10.0, 20.0)
#: Default orientation noise per position noise, urad per um. ESTIMATE: targets ~1 m
#: apart on the platform give an orientation of about (position noise) / (1 m): 10 um ->
#: 10 urad per roll, pitch, yaw.
DEFAULT_ROTATION_NOISE_URAD_PER_UM = 1.0
#: Default number of draws.
DEFAULT_DRAWS = 200
#: Default draws per chunk (work item and Parquet file).
DEFAULT_CHUNK = 10
#: Default measurement elevation (deg): the survey at the zenith, the telescope parked.
DEFAULT_ELEVATION_DEG = 90.0
#: Stream key of the tracker noise (``spawn_key=(draw, NOISE_KEY, N)``), far above the
#: tolerance sources' indices.
NOISE_KEY = 1000
#: Columns of the per-draw table, one row per (draw, grid point, evaluation pose).
COLUMNS = ("draw", "poses", "noise_um", "pose", "before_vertex_um", "after_vertex_um",
           "before_orientation_urad", "after_orientation_urad")
#: The table's name in ``OUT/draws``.
TABLE = "calibration"
#: Percentiles of the summary, percent.
PERCENTILES = (50.0, 95.0)


class SimulateError(ValueError):
    """Bad settings of the calibration study (one line, naming the option)."""


@dataclass(frozen=True)
class SimulateConfig:
    """The grid and the noise model of the study.

    Attributes
    ----------
    poses : tuple of int >= 7, the numbers of measurement poses
    noise_um : tuple of float >= 0, tracker noises, um per position coordinate
    rotation_noise_urad_per_um : float >= 0, orientation noise per position noise
    elevation_deg : deg in [-90, 90] or None, the measurement elevation (None: unloaded,
        no gravity sag)
    seed : int >= 0
    """

    poses: tuple[int, ...] = DEFAULT_POSES
    noise_um: tuple[float, ...] = DEFAULT_NOISE_UM
    rotation_noise_urad_per_um: float = DEFAULT_ROTATION_NOISE_URAD_PER_UM
    elevation_deg: float | None = DEFAULT_ELEVATION_DEG
    seed: int = 0

    @property
    def grid(self) -> list[tuple[int, float]]:
        """The grid points (N, noise um), N outer."""
        return list(itertools.product(self.poses, self.noise_um))


@dataclass(frozen=True)
class Study:
    """What the workers compute (sent whole: no shared filesystem needed).

    Attributes
    ----------
    spec : ToleranceSpec; params : PlatformParams; config : SimulateConfig
    key : dict, the settings a resumed study must match (in every chunk file)
    """

    spec: ToleranceSpec
    params: PlatformParams
    config: SimulateConfig
    key: dict


def _check_config(c: SimulateConfig) -> None:
    for n in c.poses:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 7:
            raise SimulateError(f"--poses: each must be an integer >= 7 (seven lengths per "
                                f"leg for its seven parameters), got {n!r}")
    if not c.poses or len(set(c.poses)) != len(c.poses):
        raise SimulateError(f"--poses: give one or more different counts, got {c.poses}")
    if not c.noise_um or len(set(c.noise_um)) != len(c.noise_um) \
            or not all(math.isfinite(s) and s >= 0 for s in c.noise_um):
        raise SimulateError(f"--noise-um: give one or more different finite noises >= 0 "
                            f"um, got {c.noise_um}")
    r = c.rotation_noise_urad_per_um
    if not (math.isfinite(r) and r >= 0):
        raise SimulateError(f"--rotation-noise must be finite and >= 0 urad/um, got {r!r}")
    if c.elevation_deg is not None and not (abs(c.elevation_deg) <= 90.0):
        raise SimulateError(f"--elevation must be in [-90, 90] deg, got {c.elevation_deg!r}")
    s = c.seed
    if isinstance(s, bool) or not isinstance(s, int) or s < 0:
        raise SimulateError(f"--seed must be an integer >= 0, got {s!r}")


def make_study(spec_path: str | Path, config: SimulateConfig | None = None) -> Study:
    """Load the spec and its parameter set, check the settings, prepare the poses.

    Raises
    ------
    SimulateError
        Bad settings, or a spec whose poses the mechanism cannot take.
    ParameterError
        The spec or its parameter set.
    """
    config = SimulateConfig() if config is None else config
    _check_config(config)
    spec = load_tolerances(spec_path)
    params = load_params(spec.params)
    key = {"spec": Path(spec.source).name,
           "spec_sha256": hashlib.sha256(Path(spec.source).read_bytes()).hexdigest(),
           "params": params.name, "params_sha256": params.sha256,
           "poses": [int(n) for n in config.poses],
           "noise_um": [float(s) for s in config.noise_um],
           "rotation_noise_urad_per_um": float(config.rotation_noise_urad_per_um),
           "elevation_deg": config.elevation_deg, "seed": config.seed}
    key["digest"] = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    study = Study(spec, params, config, key)
    try:
        prepared(study)
    except ValueError as e:
        if type(e) is not ValueError:
            raise
        raise SimulateError(str(e)) from None
    return study


@dataclass(frozen=True)
class PoseSet:
    """One set of N measurement poses and what the nominal model says of it.

    Attributes
    ----------
    pose : (N, 6) commanded poses x, y, z (m), roll, pitch, yaw (rad)
    position : (N, 3) m; rotation : (N, 3, 3)
    indicated : (N, 6) m, the indicated leg lengths (nominal inverse kinematics minus the
        nominal offsets)
    extension : (N, 6) m, the nominal gravity extension of each leg (zeros: no sag)
    leg_force : (N, 6) N, the springs' forces of that sag (zeros: no sag)
    """

    pose: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    indicated: np.ndarray
    extension: np.ndarray
    leg_force: np.ndarray


@dataclass(frozen=True)
class Prepared:
    """The study's fixed inputs (once per worker): the evaluation poses, one
    :class:`PoseSet` per N, the prior spec, the stiffness parts' compliances (m/N)."""

    evaluation: mc.EvaluationPoses
    sets: dict[int, PoseSet]
    prior: ToleranceSpec | None
    compliance: dict[str, float]


_CACHE: dict[str, Prepared] = {}


def _sag(params: PlatformParams, pose: np.ndarray, elevation_deg: float | None
         ) -> tuple[np.ndarray, np.ndarray]:
    """Nominal gravity extensions and spring forces (N, 6) at the poses (zeros without a
    ``[stiffness]`` table or an elevation)."""
    zero = np.zeros((len(pose), 6))
    if params.stiffness is None or elevation_deg is None:
        return zero, zero.copy()
    from nsrt_sim import engines

    fn = engines.elastic_function("analytic", "static_deflection")
    el = None if params.fixed_mount else math.radians(elevation_deg)
    d = [fn(params, el, pose=q) for q in pose]
    return (np.array([x.leg_deflection for x in d], float),
            np.array([x.leg_force for x in d], float))


def _pose_set(params: PlatformParams, n: int, elevation_deg: float | None) -> PoseSet:
    pose = np.asarray(select_poses(params, n).pose, float)
    R = rpy_to_matrix(pose[:, 3:])
    lengths = fk.leg_lengths(params.base_joints, params.platform_joints, pose[:, :3], R)
    ext, force = _sag(params, pose, elevation_deg)
    return PoseSet(pose, pose[:, :3], R, lengths - params.leg_length_offset, ext, force)


#: The sources of the identification's prior (identify's ``prior``).
PRIOR_SOURCES = ("base_joint", "platform_joint", "homing", "leg_length")


def prepared(study: Study) -> Prepared:
    """The study's fixed inputs, computed once per process and study."""
    digest = study.key["digest"]
    if digest not in _CACHE:
        spec, params, c = study.spec, study.params, study.config
        evaluation = mc.evaluation_poses(replace(spec, sources={}), params)
        sets = {int(n): _pose_set(params, int(n), c.elevation_deg) for n in c.poses}
        st = params.stiffness
        comp = ({} if st is None else
                {k: sum(1.0 / getattr(st, p) for p in STIFFNESS_SOURCES[k])
                 for k in STIFFNESS_SOURCES})
        _CACHE.clear()
        # the spec is the prior (identify's offset sigma holds leg_length and homing)
        prior = spec if any(k in spec.sources for k in PRIOR_SOURCES) else None
        _CACHE[digest] = Prepared(evaluation, sets, prior, comp)
    return _CACHE[digest]


def _true_platform(study: Study, draw: int) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                     dict[str, np.ndarray]]:
    """The true base joints (6, 3), platform joints (6, 3), offsets (6,) of a draw, and
    its drawn values."""
    v = mc.sample_draws(study.spec, study.config.seed, np.array([draw]))
    p = study.params
    b = p.base_joints + v.get("base_joint", np.zeros((1, 6, 3)))[0]
    a = p.platform_joints + v.get("platform_joint", np.zeros((1, 6, 3)))[0]
    o = np.array(p.leg_length_offset, float)
    for k in ("leg_length", "homing"):
        if k in v:
            o = o + v[k][0]
    return b, a, o, v


def _extension(ps: PoseSet, comp: dict[str, float], v: dict[str, np.ndarray]) -> np.ndarray:
    """The true gravity extension (N, 6) m: the nominal one plus ``-F d(1/k)`` of the drawn
    stiffness factors (``1/k' = 1/k + sum_p (1/f_p - 1)/k_p``)."""
    dc = np.zeros(6)
    for k, c in comp.items():
        if k in v:
            dc = dc + c * (1.0 / (1.0 + v[k][0]) - 1.0)
    return ps.extension - ps.leg_force * dc[None]


def _per_pose(study: Study, draw: int, poses: int, stream: int) -> np.ndarray:
    """The per-pose leg errors (poses, 6) m of a draw at pose set ``stream``."""
    v = mc.sample_per_pose(study.spec, study.config.seed, np.array([draw]), poses, stream)
    out = np.zeros((poses, 6))
    for k in PER_POSE_SOURCES:
        if k in v:
            out = out + v[k][0]
    return out


def _vertex_errors(study: Study, ev: mc.EvaluationPoses, truth, commanded: np.ndarray,
                   leg_error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The true vertex (um) and orientation (urad) error magnitudes (m,) of the commanded
    (indicated) lengths (m, 6) at the evaluation poses."""
    b, a, o = truth
    p, R = fk.forward_kinematics(b, a, commanded + o + leg_error, ev.position, ev.rotation)
    err = fk.pose_error(p, R, ev.position, ev.rotation, point=study.spec.vertex)
    return (np.linalg.norm(err.point_um, axis=-1),
            np.linalg.norm(err.orientation_urad, axis=-1))


def _measurements(study: Study, draw: int, ps: PoseSet, truth, leg_error: np.ndarray,
                  noise_um: float) -> Measurements:
    """The tracker's measurements of the true poses of a pose set."""
    b, a, o = truth
    n = len(ps.pose)
    p, R = fk.forward_kinematics(b, a, ps.indicated + o + leg_error, ps.position,
                                 ps.rotation)
    seq = np.random.SeedSequence(study.config.seed, spawn_key=(draw, NOISE_KEY, n))
    z = np.random.default_rng(seq).standard_normal((n, 6))
    s = np.array([1e-6 * noise_um] * 3
                 + [1e-6 * noise_um * study.config.rotation_noise_urad_per_um] * 3)
    pose = np.concatenate([p, matrix_to_rpy(R)], axis=1) + s * z
    sig_q = sum(study.spec.sources[k].std for k in PER_POSE_SOURCES
                if k in study.spec.sources)
    known = noise_um > 0 or sig_q > 0
    return Measurements(ps.indicated + ps.extension, pose,
                        sigma_indicated=np.full((n, 6), sig_q) if known else None,
                        sigma_pose=np.broadcast_to(s, (n, 6)).copy() if known else None)


def simulate_draw(study: Study, draw: int) -> dict[str, np.ndarray]:
    """One draw's rows of the per-draw table (:data:`COLUMNS`; module docstring)."""
    pre = prepared(study)
    ev = pre.evaluation
    m = len(ev.labels)
    b, a, o, v = _true_platform(study, draw)
    truth = (b, a, o)
    eval_error = _per_pose(study, draw, m, 0)
    nominal = ev.lengths - study.params.leg_length_offset
    before = _vertex_errors(study, ev, truth, nominal, eval_error)
    rows: dict[str, list] = {k: [] for k in COLUMNS}
    for n, noise in study.config.grid:
        ps = pre.sets[n]
        meas_error = _per_pose(study, draw, n, n) + _extension(ps, pre.compliance, v)
        meas = _measurements(study, draw, ps, truth, meas_error, noise)
        try:
            cal = identify(study.params, meas,
                           prior=pre.prior if meas.sigma_pose is not None else None)
        except CalibrationError as e:
            raise SimulateError(f"draw {draw}, {n} poses, noise {noise:g} um: the "
                                f"calibration failed ({e})") from None
        cb, ca, co = model.split(cal.x)
        cmd = fk.leg_lengths(cb, ca, ev.position, ev.rotation) - co
        after = _vertex_errors(study, ev, truth, cmd, eval_error)
        for col, val in (("draw", draw), ("poses", n), ("noise_um", noise)):
            rows[col].append(np.full(m, val))
        rows["pose"].append(np.arange(m))
        for col, x in (("before_vertex_um", before[0]), ("after_vertex_um", after[0]),
                       ("before_orientation_urad", before[1]),
                       ("after_orientation_urad", after[1])):
            rows[col].append(x)
    dtypes = {"draw": np.int64, "poses": np.int64, "pose": np.int64}
    return {k: np.concatenate(x).astype(dtypes.get(k, float)) for k, x in rows.items()}


def compute_chunk(study: Study, bounds: tuple[int, int]) -> dict[str, Any]:
    """The per-draw table of draws lo to hi - 1 (runs on a worker) under the key
    :data:`TABLE`, and ``"cpu_s"``: the worker's CPU time for the chunk (s)."""
    t0 = time.process_time()
    try:
        with one_blas_thread():  # small matrices: BLAS threads only contend with workers
            parts = [simulate_draw(study, d) for d in range(*bounds)]
    except fk.FKError as e:
        raise SimulateError(f"{study.spec.source}: draws {bounds[0]}..{bounds[1] - 1}: no "
                            f"forward-kinematics solution ({e}); the tolerances are too "
                            "large for the mechanism") from None
    table = {k: np.concatenate([p[k] for p in parts]) for k in COLUMNS}
    return {TABLE: table, "cpu_s": time.process_time() - t0}


@dataclass
class Outcome:
    """What :func:`run_simulation` did: the summary (as ``calibration_study.json``), the
    chunks computed and resumed, the output folder and the run facts (``run.json``)."""

    summary: dict[str, Any]
    computed: list[tuple[int, int]]
    resumed: list[tuple[int, int]]
    out: Path
    run: dict[str, Any]


def _rows_per_draw(study: Study) -> int:
    return len(study.config.grid) * len(prepared(study).evaluation.labels)


#: The parts of a study key, as a note names them ("the seed differs").
_KEY_NAMES = {"spec": "the spec", "spec_sha256": "the spec", "params": "the parameter set",
              "params_sha256": "the parameter set", "poses": "the poses",
              "noise_um": "the noise", "rotation_noise_urad_per_um": "the rotation noise",
              "elevation_deg": "the elevation", "seed": "the seed"}


def _chunked(study: Study) -> chunks.ChunkedStudy:
    """The study as the chunk runner sees it (:mod:`nsrt_sim.jobs.chunks`)."""
    return chunks.ChunkedStudy(study.key, {TABLE: (COLUMNS, _rows_per_draw(study))},
                               compute_chunk, study, SimulateError, "calibrate --simulate",
                               _KEY_NAMES)



def check_memory(study: Study, draws: object) -> None:
    """SimulateError naming ``--draws`` when the table alone would not fit in the free
    memory: :func:`read_table` holds all of it (``draws`` x grid points x evaluation poses
    rows of :data:`COLUMNS`, 8 bytes a value) for the summaries, so a larger study can only
    end killed by the system after its chunks have run. A bad ``draws`` is left to the
    chunk runner's check."""
    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 1:
        return
    need = float(draws) * _rows_per_draw(study) * len(COLUMNS) * 8
    free = outputs.available_memory_bytes()
    if need > free:
        raise SimulateError(f"--draws {draws}: the study's table alone needs "
                            f"{need / 1e9:.3g} GB of memory, {free / 1e9:.3g} GB are free; "
                            "lower --draws")


def run_simulation(study: Study, out: str | Path, draws: int = DEFAULT_DRAWS, *,
                   chunk_size: int = DEFAULT_CHUNK, jobs: int = 1,
                   scheduler: str | None = None, resume: bool = False, plot: bool = True,
                   progress: bool = True,
                   log: Callable[[str], None] | None = None) -> Outcome:
    """Run (or resume) the calibration study; write the table, the summaries, the plot.

    Parameters
    ----------
    study : Study (:func:`make_study`)
    out : output folder
    draws : int >= 1 (indices 0 .. draws-1)
    chunk_size : int >= 1, draws per work item and per Parquet file
    jobs, scheduler : the executor (:func:`nsrt_sim.jobs.executors.make_executor`)
    resume : keep the valid chunk files of the same settings, compute the rest
    plot : write ``calibration_study.png``; progress : a progress bar on stderr
    log : where resume notes go (default stderr)

    Returns
    -------
    Outcome

    Raises
    ------
    SimulateError
        Bad draws or chunk size, a resume with fewer draws than on disk, a failed
        calibration or forward kinematics (naming the draw).
    KeyboardInterrupt
        On Ctrl-C, after the finished chunks are written.
    """
    out = Path(out)
    check_memory(study, draws)
    done = chunks.run_chunks(_chunked(study), out, draws, chunk_size=chunk_size, jobs=jobs,
                             scheduler=scheduler, resume=resume, progress=progress, log=log)
    table = read_table(study, out, draws)
    summary = summarize(study, table)
    write_summaries(out, summary)
    files = [str(write_plot(out, summary))] if plot else []
    run = {**done.run, "plots": files}
    result_io.write_json(out / "run.json", run)
    return Outcome(summary, done.computed, done.kept, out, run)


def read_table(study: Study, out: str | Path, draws: int) -> dict[str, np.ndarray]:
    """The per-draw table of draws 0 .. draws-1 on disk, sorted by draw (SimulateError if
    a draw is missing)."""
    return chunks.read_chunks(_chunked(study), out, TABLE, draws)


def _worst_percentile(x: np.ndarray, pose: np.ndarray, m: int, q: float) -> float:
    """The largest over the m evaluation poses of the q-th percentile over the draws."""
    return max(float(np.percentile(x[pose == j], q)) for j in range(m))


def summarize(study: Study, table: dict[str, np.ndarray]) -> dict[str, Any]:
    """The summary per grid point (a pure function of the table: bit-identical for any
    chunking)."""
    m = len(prepared(study).evaluation.labels)
    c = study.config
    rows = []
    for n, s in c.grid:
        sel = (table["poses"] == n) & (table["noise_um"] == s)
        row: dict[str, Any] = {"poses": int(n), "noise_um": float(s),
                               "rotation_noise_urad": float(s * c.rotation_noise_urad_per_um)}
        for when in ("before", "after"):
            for q in PERCENTILES:
                for what, unit in (("vertex", "um"), ("orientation", "urad")):
                    row[f"{when}_{what}_p{q:g}_{unit}"] = _worst_percentile(
                        table[f"{when}_{what}_{unit}"][sel], table["pose"][sel], m, q)
        rows.append(row)
    spec = study.spec
    return {"spec": spec.name, "key": study.key,
            "draws": int(table["draw"].size // max(1, len(c.grid) * m)),
            "evaluation_poses": m, "elevation_deg": c.elevation_deg,
            "sources": {k: {"distribution": d.kind, "scale": d.scale, "per_leg": d.per_leg}
                        for k, d in spec.sources.items()},
            "requirement": {"percentile": spec.requirement_percentile,
                            "vertex_position_um": spec.requirement_position_um},
            "grid": rows}


def write_summaries(out: Path, summary: dict[str, Any]) -> list[Path]:
    """``calibration_study.json`` (the summary) and ``calibration_study.csv`` (one row per
    grid point, units in the header)."""
    out = Path(out)
    files = [result_io.write_json(out / "calibration_study.json", summary)]
    head = list(summary["grid"][0])
    lines = [",".join(head)] + [",".join(result_io.csv_number(r[k]) for k in head)
                                for r in summary["grid"]]
    outputs.write_text(out / "calibration_study.csv", "\n".join(lines) + "\n")
    files.append(out / "calibration_study.csv")
    return files


def format_summary(summary: dict[str, Any]) -> str:
    """The printed table: vertex p50 and p95 (um) before and after, per grid point."""
    el = summary["elevation_deg"]
    lines = [f"{summary['spec']}: calibration of {summary['draws']} simulated platforms, "
             f"vertex error over {summary['evaluation_poses']} evaluation poses (worst pose's "
             f"percentile over the draws), measured at "
             f"{'no load' if el is None else f'E = {el:g} deg'}",
             f"{'poses':>5} {'noise um':>8} {'noise urad':>10} {'before p50':>10} "
             f"{'before p95':>10} {'after p50':>10} {'after p95':>10}  (um)"]
    for r in summary["grid"]:
        lines.append(f"{r['poses']:>5} {r['noise_um']:>8.3g} {r['rotation_noise_urad']:>10.3g} "
                     f"{r['before_vertex_p50_um']:>10.2f} {r['before_vertex_p95_um']:>10.2f} "
                     f"{r['after_vertex_p50_um']:>10.2f} {r['after_vertex_p95_um']:>10.2f}")
    req = summary["requirement"]
    lines.append(f"requirement: vertex {req['vertex_position_um']:g} um at "
                 f"p{req['percentile']:g}")
    return "\n".join(lines)


def write_plot(out: Path, summary: dict[str, Any]) -> Path:
    """``calibration_study.png``: vertex p95 after calibration against the number of
    poses, one line per tracker noise, with the p95 before."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    grid = summary["grid"]
    for s in sorted({r["noise_um"] for r in grid}):
        rs = sorted((r for r in grid if r["noise_um"] == s), key=lambda r: r["poses"])
        ax.plot([r["poses"] for r in rs], [r["after_vertex_p95_um"] for r in rs], "o-",
                label=f"after, tracker {s:g} um")
    ax.axhline(grid[0]["before_vertex_p95_um"], color="k", ls="--", label="before")
    ax.axhline(summary["requirement"]["vertex_position_um"], color="r", ls=":",
               label="requirement")
    ax.set_xlabel("measurement poses")
    ax.set_ylabel("vertex error p95 (um)")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.set_title(f"{summary['spec']}: {summary['draws']} draws")
    path = Path(out) / "calibration_study.png"
    with outputs.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
