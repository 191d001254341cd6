"""The run loop of the chunked Monte-Carlo studies (``nsrt-sim montecarlo``, ``nsrt-sim
calibrate --simulate``): draws ``0 .. N-1`` in chunks on an executor, each chunk's tables
written as it completes, resumable, interrupted without losing a finished chunk.

A study describes itself with a :class:`ChunkedStudy` (its key, its tables, the worker
function and what the workers are sent) and :func:`run_chunks` does the rest:

1. the draw and chunk-size checks (``--draws``, ``--chunk-size``: the study's error type);
2. the executor (:func:`nsrt_sim.jobs.executors.make_executor`);
3. the chunk files on disk (:mod:`nsrt_sim.jobs.store`): with ``resume`` the valid chunks
   of the same key are kept (a chunk is done when all its tables are) and registered as
   this run's outputs (:func:`nsrt_sim.outputs.reuse`); every other chunk file of the
   study's tables is deleted (chunks of another study said once, damaged ones named); a
   resume with fewer draws than the folder holds is refused before anything is deleted;
4. the draws no kept chunk covers, in chunks of at most ``chunk_size``
   (:func:`chunk_ranges`), run on the executor with a progress bar; this process writes
   each chunk's tables as it completes (workers need no shared filesystem) and adds up the
   workers' CPU time. Ctrl-C (or a worker's error) stops the executor; the chunks written
   so far stay on disk for a resume.

:func:`read_chunks` reads a table back whole, sorted by draw. The layout on disk and the
chunk files' bytes are those of :mod:`nsrt_sim.jobs.store`.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim import outputs
from nsrt_sim.jobs import executors, store


@dataclass(frozen=True)
class ChunkedStudy:
    """What a chunked study gives :func:`run_chunks`.

    Attributes
    ----------
    key : dict, the settings a resumed study must match (stored in every chunk file)
    tables : mapping table name -> (column names, rows per draw), the tables every chunk
        writes (``OUT/draws/<table>/``)
    compute : ``compute(payload, (lo, hi))`` on a worker: ``{table: {column: array}}`` for
        draws ``lo .. hi - 1`` (one entry per table) and ``"cpu_s"``, the worker's CPU
        time for the chunk (s); a module-level function (sent to worker processes)
    payload : what the workers are sent whole with every chunk (the study)
    error : the study's exception type (raised with one line naming the option)
    label : the progress bar's label
    key_names : mapping key field -> how a note names it ("the seed"); a field not
        listed is named as it is
    """

    key: dict
    tables: Mapping[str, tuple[tuple[str, ...], int]]
    compute: Callable[[Any, tuple[int, int]], dict]
    payload: Any
    error: type[Exception]
    label: str
    key_names: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class ChunkRun:
    """What :func:`run_chunks` did.

    Attributes
    ----------
    computed, kept : lists of (lo, hi), the chunks computed and those resumed (draws
        lo .. hi - 1)
    run : dict, the run facts for ``run.json``: executor, workers, chunk_size,
        chunks_computed, chunks_resumed, draws_computed, wall_time_s (s),
        worker_cpu_time_s (s)
    """

    computed: list[tuple[int, int]]
    kept: list[tuple[int, int]]
    run: dict[str, Any]


def chunk_ranges(draws: int, size: int, covered: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Chunks of at most ``size`` draws over draws 0 to ``draws - 1`` outside the
    ``covered`` ranges.

    Parameters
    ----------
    draws : int >= 0; size : int >= 1
    covered : list of (lo, hi), draws lo .. hi - 1 already done (any order)

    Returns
    -------
    list of (lo, hi), ascending, each ``hi - lo <= size``
    """
    todo, start = [], 0
    for lo, hi in sorted(covered) + [(draws, draws)]:
        for a in range(start, lo, size):
            todo.append((a, min(a + size, lo)))
        start = max(start, hi)
    return todo


def check_counts(draws: Any, chunk_size: Any, error: type[Exception]) -> None:
    """Raise ``error`` naming ``--draws`` or ``--chunk-size`` unless each is an int >= 1."""
    for name, v in (("--draws", draws), ("--chunk-size", chunk_size)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise error(f"{name} must be an integer >= 1, got {v!r}")


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr)


def run_chunks(study: ChunkedStudy, out: str | Path, draws: int, *, chunk_size: int,
               jobs: int = 1, scheduler: str | None = None, processes: bool = True,
               resume: bool = False, progress: bool = True,
               log: Callable[[str], None] | None = None,
               before_start: Callable[[], None] | None = None) -> ChunkRun:
    """Compute (or resume) the chunks of draws 0 to ``draws - 1``; write their tables.

    Parameters
    ----------
    study : ChunkedStudy
    out : output folder (the chunks go to ``out/draws/<table>/``)
    draws : int >= 1; chunk_size : int >= 1, draws per work item and per file
    jobs, scheduler, processes : the executor
        (:func:`nsrt_sim.jobs.executors.make_executor`)
    resume : keep the valid chunk files of the same key and compute the rest; refused
        (``study.error``) if they hold draws beyond ``draws`` (nothing is deleted)
    progress : a progress bar on stderr; log : where the resume notes go (default stderr)
    before_start : called after the option checks, before the executor starts or a file
        is deleted (the study's own refusals)

    Returns
    -------
    ChunkRun

    Raises
    ------
    study.error
        Bad draws or chunk size, a resume with fewer draws than on disk.
    KeyboardInterrupt
        On Ctrl-C, after the finished chunks are written.
    """
    log = _stderr if log is None else log
    check_counts(draws, chunk_size, study.error)
    out = Path(out)
    executors.check_options(jobs, scheduler)
    if before_start is not None:
        before_start()
    ex = executors.make_executor(jobs, scheduler, processes=processes,
                                 scratch=out / executors.SCRATCH_NAME)
    t0, cpu = time.perf_counter(), [0.0]
    try:
        out.mkdir(parents=True, exist_ok=True)
        kept = _reuse(out, study, draws, resume, log)
        # The kept chunks are this run's files, though not rewritten (nsrt_sim.outputs).
        outputs.reuse(*(store.chunk_path(out, t, lo, hi) for lo, hi in kept
                        for t in study.tables))
        todo = chunk_ranges(draws, chunk_size, kept)
        from tqdm import tqdm

        bar = tqdm(total=draws, initial=sum(b - a for a, b in kept), unit="draw",
                   disable=not progress, desc=study.label)

        def done(bounds: tuple[int, int], tables: dict) -> None:
            lo, hi = bounds
            cpu[0] += tables.pop("cpu_s")
            for table, cols in tables.items():
                store.write_chunk(store.chunk_path(out, table, lo, hi), cols, study.key)
            bar.update(hi - lo)

        try:
            with ex:
                ex.run(study.compute, todo, done, study.payload)
        finally:
            bar.close()
    finally:
        ex.close()
    run = {"executor": ex.kind, "workers": ex.workers, "chunk_size": chunk_size,
           "chunks_computed": len(todo), "chunks_resumed": len(kept),
           "draws_computed": sum(b - a for a, b in todo),
           "wall_time_s": time.perf_counter() - t0, "worker_cpu_time_s": cpu[0]}
    return ChunkRun(todo, kept, run)


def _scans(out: Path, study: ChunkedStudy) -> dict[str, tuple[dict, dict]]:
    return {table: store.scan(out, table, study.key, cols, rows)
            for table, (cols, rows) in study.tables.items()}


def _check_resume(out: Path, study: ChunkedStudy, draws: int, scans: dict,
                  log: Callable[[str], None]) -> None:
    """Refuse a resume with fewer draws than the folder holds; say what is recomputed."""
    last = max((b[1] for good, _ in scans.values() for b in good), default=0)
    if last > draws:
        raise study.error(
            f"--resume --draws {draws}: {out} holds this study's draws up to "
            f"{last - 1}; give --draws {last} or more to keep them, or run without "
            "--resume to start over (which deletes them)")
    other = {p: e for _, bad in scans.values() for p, e in bad.items()
             if isinstance(e, store.OtherStudy)}
    if other:
        names = sorted({study.key_names.get(f, f) for e in other.values() for f in e.fields})
        log(f"recomputing: the {len({p.name for p in other})} chunk(s) in "
            f"{out / 'draws'} are of another study ({' and '.join(names)} "
            f"differ{'s' if len(names) == 1 else ''}); they are replaced")
    for _, bad in scans.values():
        for e in bad.values():
            if not isinstance(e, store.OtherStudy):
                log(f"recomputing: damaged chunk {e}")


def _reuse(out: Path, study: ChunkedStudy, draws: int, resume: bool,
           log: Callable[[str], None]) -> list[tuple[int, int]]:
    """Valid chunks to keep (resume) after removing every other chunk file of the study's
    tables (:func:`_check_resume` first, before anything is deleted)."""
    scans = _scans(out, study)
    if resume:
        _check_resume(out, study, draws, scans, log)
    keep: set[tuple[int, int]] | None = None
    files: dict[tuple[int, int], list[Path]] = {}
    for good, bad in scans.values():
        for p in bad:
            p.unlink()
        ok = set(good) if resume else set()
        keep = ok if keep is None else keep & ok  # a chunk is done when all its tables are
        for b, p in good.items():
            files.setdefault(b, []).append(p)
    kept: list[tuple[int, int]] = []
    for b in sorted(keep or ()):
        if not kept or b[0] >= kept[-1][1]:  # overlapping ranges: keep the first
            kept.append(b)
    for b, ps in files.items():
        if b not in kept:
            for p in ps:
                p.unlink()
    return kept


def read_chunks(study: ChunkedStudy, out: str | Path, table: str, draws: int,
                columns: list[str] | None = None) -> dict[str, np.ndarray]:
    """One table of draws 0 to ``draws - 1`` on disk, sorted by draw.

    Parameters
    ----------
    study : ChunkedStudy; out : output folder; table : a name of ``study.tables``
    draws : int >= 1; columns : the columns to read (default all)

    Returns
    -------
    dict column -> array (rows sorted by draw)

    Raises
    ------
    study.error
        A draw is missing.
    """
    cols, rows = study.tables[table]
    good, _ = store.scan(Path(out), table, study.key, cols, rows)
    ranges = sorted(b for b in good if b[1] <= draws)
    covered = sum(b - a for a, b in ranges)
    gaps = any(x[1] != y[0] for x, y in zip(ranges[:-1], ranges[1:], strict=True))
    if covered != draws or gaps:
        raise study.error(f"{out}: the {table} table covers {covered} of {draws} draws")
    return store.read_table([good[b] for b in ranges], columns)
