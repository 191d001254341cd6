"""The Monte-Carlo study: draws in chunks on any executor, each chunk written at once,
resumable, with the error budget, the load percentiles and their plots.

:func:`run_montecarlo` splits draws ``0 .. N-1`` into chunks of ``chunk_size`` draws and
runs them on an executor (:mod:`nsrt_sim.jobs.executors`: this process, local processes or
a Dask cluster) through the chunk runner (:mod:`nsrt_sim.jobs.chunks`). A worker computes
a chunk's kinematic table (:func:`nsrt_sim.studies.montecarlo.draws.run_draws`) and, with
a ``[loads]`` table in the spec, its load table
(:func:`nsrt_sim.studies.montecarlo.loads.run_load_draws`); this process writes them as
each chunk completes (:mod:`nsrt_sim.jobs.store`; workers need no shared filesystem).
With ``resume=True`` the valid chunk files on disk are kept and only the draws they do not
cover run; damaged files, and chunks of other settings are replaced (said
once), and a resume with fewer draws than the folder holds is refused, deleting nothing.
A study whose estimated memory or disk need exceeds what is free is refused before
anything starts (:func:`check_resources`, ``--force`` to run it anyway).

Determinism: a draw's values depend on ``(seed, draw)`` alone and every summary is
computed from the full tables read back sorted by draw, so the tables and the summary
files (``summary.json``, ``budget.csv``, ``loads.csv``, ``load_shares.csv``,
``convergence.csv``) are bit-identical for any executor, worker count or chunk size.
What is not (timings, workers, chunks computed) goes to ``run.json``.
"""

from __future__ import annotations

import hashlib
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim import outputs
from nsrt_sim.jobs import chunks, limits
from nsrt_sim.kinematics import fk
from nsrt_sim.params import load_params
from nsrt_sim.params.tolerances import BUDGET_SOURCES, KINEMATIC_SOURCES, load_tolerances
from nsrt_sim.results import io as result_io
from nsrt_sim.studies.montecarlo import draws as mc
from nsrt_sim.studies.montecarlo import loads as mcl
from nsrt_sim.studies.montecarlo.plots import write_plots
from nsrt_sim.studies.montecarlo.report import write_summaries

#: Default draws per chunk (a few seconds of work per chunk with the analytic loads).
DEFAULT_CHUNK = 100
#: Draw counts of the convergence table (those below N, and N).
CONVERGENCE_STEPS = (10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000,
                     100000, 200000, 500000, 1000000)


class MonteCarloError(ValueError):
    """Bad study settings (draws, chunk size, seed, engine)."""


@dataclass(frozen=True)
class Study:
    """What the workers compute (sent to them whole: no shared filesystem needed).

    Attributes
    ----------
    spec : ToleranceSpec; params : PlatformParams
    seed : int, root seed
    engine : load engine (:data:`nsrt_sim.studies.montecarlo.loads.LOAD_ENGINES`)
    key : dict, the settings a resumed study must match (stored in every chunk file)
    """

    spec: Any
    params: Any
    seed: int
    engine: str
    key: dict

    @property
    def loads(self) -> bool:
        """True if the spec has a load study."""
        return self.spec.loads is not None


_LOCAL = threading.local()


def _prepared(study: Study):
    """Evaluation poses and load case, once per worker thread and study."""
    digest = study.key["digest"]
    cache = getattr(_LOCAL, "cache", None)
    if cache is None or cache[0] != digest:
        poses = mc.evaluation_poses(study.spec, study.params)
        case = (mcl.load_case(study.spec, study.params, study.engine) if study.loads
                else None)
        cache = _LOCAL.cache = (digest, poses, case)
    return cache[1], cache[2]


def compute_chunk(study: Study, bounds: tuple[int, int]) -> dict[str, dict[str, np.ndarray]]:
    """Tables of draws ``lo`` to ``hi - 1`` (runs on a worker): ``{"kinematic": cols[, "loads":
    cols]}``, and ``"cpu_s"``: the worker's CPU time for the chunk (s)."""
    t0 = time.process_time()
    lo, hi = bounds
    poses, case = _prepared(study)
    draws = np.arange(lo, hi, dtype=np.int64)
    try:
        kin = mc.run_draws(study.spec, study.params, study.seed, draws, poses)
    except fk.FKError as e:
        raise _fk_failure(study, draws, poses, e) from None
    out: dict[str, Any] = {"kinematic": kin}
    if case is not None:
        out["loads"] = mcl.run_load_draws(study.spec, study.params, case, study.seed, draws)
    out["cpu_s"] = time.process_time() - t0
    return out


def _fk_failure(study: Study, draws: np.ndarray, poses: Any, e: Exception
                ) -> MonteCarloError:
    """The user's error for a chunk whose forward kinematics failed: the first draw that
    fails on its own (each draw's values depend on (seed, draw) only), the FK's reason."""
    for d in draws:
        try:
            mc.run_draws(study.spec, study.params, study.seed, np.array([d]), poses)
        except fk.FKError as one:
            draw, e = int(d), one
            break
    else:  # not reproduced draw by draw: name the chunk
        draw = None
    which = (f"draw {draw}" if draw is not None
             else f"draws {int(draws[0])}..{int(draws[-1])}")
    return MonteCarloError(f"{study.spec.source}: {which} (seed {study.seed}) has no "
                           f"forward-kinematics solution at an evaluation pose ({e}); the "
                           "kinematic tolerances are too large for the mechanism")


def _file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def make_study(spec_path: str | Path, *, seed: int = 0, engine: str = "analytic",
               force: bool = False) -> Study:
    """Load the spec and its parameter set; the study key for resume and chunk files.

    Raises ParameterError (spec, parameters), MonteCarloError (seed), LoadStudyError
    (engine, no mount), MotionError / ValueError (poses or elevations the mechanism
    cannot take), LimitError (a ``[loads]`` motion above the sample cap of
    :mod:`nsrt_sim.jobs.limits`, unless ``force``) before any worker starts.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise MonteCarloError(f"--seed must be an integer >= 0, got {seed!r}")
    if engine not in mcl.LOAD_ENGINES:
        raise MonteCarloError(f"--engine must be one of {list(mcl.LOAD_ENGINES)}, "
                              f"got {engine!r}")
    spec = load_tolerances(spec_path)
    params = load_params(spec.params)
    if spec.loads is not None:  # the sample cap of every motion (--force lifts it)
        ld = spec.loads
        n, what = limits.motion_samples(params, ld.motion, ld.duration, ld.sample_rate)
        limits.check_samples(n, f"the spec's [loads] motion {ld.motion} ({what})", force)
    key = {"spec": Path(spec.source).name, "spec_sha256": _file_sha256(spec.source),
           "params": params.name, "params_sha256": params.sha256, "seed": seed,
           "engine": engine if spec.loads is not None else None}
    key["digest"] = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    study = Study(spec, params, seed, engine, key)
    try:
        _prepared(study)  # checks poses and elevations here, with named errors
    except ValueError as e:
        if type(e) is not ValueError:  # ParameterError, MotionError, LoadStudyError
            raise
        raise MonteCarloError(str(e)) from None  # a pose outside the stroke
    return study


def _columns(study: Study) -> dict[str, tuple[tuple[str, ...], int]]:
    poses, case = _prepared(study)
    cols = {"kinematic": (tuple(mc.run_draws(study.spec, study.params, study.seed,
                                             np.zeros(0, np.int64), poses)),
                          len(poses.labels))}
    if case is not None:
        cols["loads"] = (("draw", "elevation_deg") + mcl.LOAD_COLUMNS, len(case.motions))
    return cols


@dataclass
class Outcome:
    """What :func:`run_montecarlo` did."""

    summary: dict[str, Any]
    computed: list[tuple[int, int]]
    resumed: list[tuple[int, int]]
    out: Path
    run: dict[str, Any]
    tables: tuple[str, ...] = ("kinematic",)


#: The parts of a study key, as a reader names them ("the spec differs").
_KEY_NAMES = {"spec": "the spec", "spec_sha256": "the spec", "params": "the parameter set",
              "params_sha256": "the parameter set", "seed": "the seed",
              "engine": "the engine"}


def _chunked(study: Study) -> chunks.ChunkedStudy:
    """The study as the chunk runner sees it (:mod:`nsrt_sim.jobs.chunks`)."""
    return chunks.ChunkedStudy(study.key, _columns(study), compute_chunk, study,
                               MonteCarloError, "montecarlo", _KEY_NAMES)


#: Bytes per table value (8-byte numbers) for the memory and disk estimates.
_VALUE_BYTES = 8
#: In-memory copies of the summary columns while they are read and summarised (the Arrow
#: table, its numpy copy, percentile's partitioned copy): the memory estimate's factor.
_MEMORY_COPIES = 3


def estimate_bytes(study: Study, draws: int) -> tuple[float, float]:
    """Estimated (memory, disk) need in bytes of a study of ``draws`` draws.

    Memory: the summary columns of every draw (:data:`SUMMARY_COLUMNS`), read back whole,
    times :data:`_MEMORY_COPIES`; disk: every column of every table at 8 bytes a value
    (an upper estimate for large chunks: Parquet encodes and compresses the values).
    """
    mem = disk = 0.0
    for table, (cols, rows) in _columns(study).items():
        values = float(draws) * rows * _VALUE_BYTES
        mem += values * len(SUMMARY_COLUMNS[table]) * _MEMORY_COPIES
        disk += values * len(cols)
    return mem, disk



def _tree_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) \
        if folder.is_dir() else 0


def check_resources(study: Study, draws: int, out: str | Path, force: bool = False) -> None:
    """Refuse a study whose estimated memory or disk need exceeds what is free (unless
    ``force``), before anything is computed or deleted.

    Free disk counts the study's chunk files already in ``out`` (they are replaced or
    kept). Raises MonteCarloError naming ``--draws`` and ``--force``.
    """
    if force:
        return
    mem, disk = estimate_bytes(study, draws)
    free_disk = outputs.free_disk_bytes(out) + _tree_bytes(Path(out) / "draws")
    free_mem = outputs.available_memory_bytes()
    for what, need, free in (("memory", mem, free_mem), ("disk space", disk, free_disk)):
        if need > free:
            raise MonteCarloError(
                f"--draws {draws}: the study needs about {need / 1e9:.3g} GB of {what}, "
                f"{free / 1e9:.3g} GB are free; lower --draws, or give --force")


def run_montecarlo(study: Study, out: str | Path, draws: int, *,
                   chunk_size: int = DEFAULT_CHUNK, jobs: int = 1,
                   scheduler: str | None = None, local_processes: bool = True,
                   resume: bool = False, plot: bool = True, progress: bool = True,
                   force: bool = False,
                   log: Callable[[str], None] | None = None) -> Outcome:
    """Run (or resume) a Monte-Carlo study; write the tables, summaries and plots.

    Parameters
    ----------
    study : Study (:func:`make_study`)
    out : output folder
    draws : int >= 1, number of draws (indices 0 .. draws-1)
    chunk_size : int >= 1, draws per work item and per Parquet file
    jobs, scheduler, local_processes : the executor (:func:`nsrt_sim.jobs.executors.make_executor`)
    resume : keep the valid chunk files on disk (same settings) and compute the rest;
        refused if they hold draws beyond ``draws`` (nothing is deleted)
    force : run even if the estimated memory or disk need exceeds what is free
        (:func:`check_resources`)
    plot : write the plots; progress : tqdm progress bar on stderr
    log : where resume notes go (default stderr)

    Returns
    -------
    Outcome; ``summary`` as written to ``summary.json``.
    """
    out = Path(out)
    done = chunks.run_chunks(
        _chunked(study), out, draws, chunk_size=chunk_size, jobs=jobs, scheduler=scheduler,
        processes=local_processes, resume=resume, progress=progress, log=log,
        # before anything is deleted or started:
        before_start=lambda: check_resources(study, draws, out, force))
    tables = read_tables(study, out, draws, SUMMARY_COLUMNS)
    summary = summarize(study, tables)
    write_summaries(out, summary)
    summary_plots = write_plots(out, summary, tables) if plot else []
    run = {**done.run, "plots": summary_plots}
    result_io.write_json(out / "run.json", run)
    return Outcome(summary, done.computed, done.kept, out, run, tuple(tables))


#: The columns the summaries and plots read (a fraction of the tables: 1e6 draws x 64
#: poses read as these three columns take 1.5 GB, the whole kinematic table 16 GB).
SUMMARY_COLUMNS = {"kinematic": ["pose", "vertex_um", "orientation_urad"],
                   "loads": ["draw", "elevation_deg", *mcl.SHARE_COLUMNS,
                             *mcl.LOAD_QUANTITIES]}


def read_tables(study: Study, out: str | Path, draws: int,
                columns: dict[str, list[str]] | None = None
                ) -> dict[str, dict[str, np.ndarray]]:
    """The study's per-draw tables on disk, sorted by draw (raises if a draw is missing);
    ``columns``: table -> the columns to read (default all)."""
    chunked = _chunked(study)
    return {table: chunks.read_chunks(chunked, out, table, draws,
                                      None if columns is None else columns[table])
            for table in chunked.tables}


def _convergence(x: np.ndarray, pcts: tuple[float, ...]) -> dict[str, list]:
    steps = [n for n in CONVERGENCE_STEPS if n < x.size] + [x.size]
    return {"draws": steps,
            **{f"p{p:g}": [float(np.percentile(x[:n], p)) for n in steps] for p in pcts}}


def summarize(study: Study, tables: dict[str, dict[str, np.ndarray]]) -> dict[str, Any]:
    """The budget (every pose and the worst), load percentiles and convergence from the
    per-draw tables (:func:`read_tables`; a pure function of them: bit-identical for any
    chunking)."""
    spec = study.spec
    poses, case = _prepared(study)
    draws = tables["kinematic"]["pose"].size // len(poses.labels)
    kin = tables["kinematic"]
    budgets = mc.budget(spec, poses, kin)
    q = spec.requirement_percentile
    worst = max(range(len(budgets)), key=lambda j: budgets[j].vertex_percentiles_um[q])
    worst_o = max(range(len(budgets)),
                  key=lambda j: budgets[j].orientation_percentiles_urad[q])
    pcts = tuple(sorted(set(mc.PERCENTILES) | {q}))
    rows = kin["pose"] == worst
    summary: dict[str, Any] = {
        "spec": spec.name, "key": study.key, "draws": draws,
        "sources": {k: {"distribution": d.kind, "scale": d.scale, "per_leg": d.per_leg,
                        "kinematic": k in KINEMATIC_SOURCES, "budget": k in BUDGET_SOURCES}
                    for k, d in spec.sources.items()},
        "requirement": {"percentile": q, "vertex_position_um": spec.requirement_position_um,
                        "orientation_urad": spec.requirement_orientation_urad},
        "poses": budgets,
        "sag_elevation_deg": None if poses.sag is None else poses.sag.elevation_deg,
        "worst_vertex_pose": worst, "worst_orientation_pose": worst_o,
        "pass": bool(all(b.vertex_pass and b.orientation_pass for b in budgets)),
        "convergence": {
            "vertex_um": _convergence(kin["vertex_um"][rows], pcts),
            "orientation_urad": _convergence(
                kin["orientation_urad"][kin["pose"] == worst_o], pcts)},
    }
    if case is not None:
        lt = tables["loads"]
        nominal = mcl.nominal_loads(study.params, case)
        summary["loads"] = {"engine": study.engine,
                            "motion": spec.loads.motion,
                            "samples": len(case.motions[0]),
                            "rows": mcl.load_summary(case, lt, nominal),
                            "wind_case": spec.loads.wind_case,
                            "shares": mcl.load_shares(case, lt)}
        env = lt["peak_force_N"].reshape(draws, len(case.motions)).max(axis=1)
        summary["convergence"]["peak_force_N"] = _convergence(env, pcts)
    return summary
