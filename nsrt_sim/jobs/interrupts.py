"""Prompt, clean interrupts: Ctrl-C and SIGTERM stop a command within a second or two.

- :func:`handle_signals`: SIGTERM raises :class:`Terminated` (a ``KeyboardInterrupt``) in
  the main process, so ``finally`` blocks and :func:`nsrt_sim.outputs.atomic_path` clean up
  for both signals alike; numpy floating-point warnings are silenced (every engine result
  is checked finite instead, :mod:`nsrt_sim.results.checks`).
- :func:`run_parallel`: work items in worker processes. The workers ignore SIGINT (a Ctrl-C
  at the terminal reaches the whole process group; only the main process acts on it). On
  an interrupt or an error the main process ignores further signals for the short
  clean-up, cancels the pending items, terminates the workers (SIGTERM, then SIGKILL after
  :data:`TERMINATE_GRACE_S`) and re-raises: a second signal can neither hang the exit nor
  leave workers running. What the workers completed stays on disk.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import signal
import warnings
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np

#: Seconds a terminated worker gets to exit before it is killed.
TERMINATE_GRACE_S = 1.0
#: Exit codes: 128 + signal number, as shells report a signal's end.
EXIT_SIGINT, EXIT_SIGTERM = 128 + signal.SIGINT, 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM received (handled like Ctrl-C)."""


def _raise_terminated(signum, frame) -> None:
    raise Terminated()


def _quiet_numpy() -> None:
    np.seterr(all="ignore")
    warnings.filterwarnings("ignore", category=RuntimeWarning, module="numpy")
    warnings.filterwarnings("ignore", message=".*(overflow|invalid value|divide by zero)",
                            category=RuntimeWarning)


@contextlib.contextmanager
def handle_signals() -> Iterator[None]:
    """SIGTERM -> :class:`Terminated` and quiet numpy within the block (main thread only)."""
    old = signal.signal(signal.SIGTERM, _raise_terminated)
    old_err = np.seterr(all="ignore")
    try:
        with warnings.catch_warnings():
            _quiet_numpy()
            yield
    finally:
        np.seterr(**old_err)
        signal.signal(signal.SIGTERM, old)


def ignore_signals() -> dict:
    """Ignore SIGINT and SIGTERM from now on; returns the previous handlers."""
    return {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}


def restore_signals(old: dict) -> None:
    """Put back the handlers :func:`ignore_signals` returned."""
    for s, h in old.items():
        signal.signal(s, h)


def exit_code(interrupt: KeyboardInterrupt) -> int:
    """130 for Ctrl-C, 143 for SIGTERM."""
    return EXIT_SIGTERM if isinstance(interrupt, Terminated) else EXIT_SIGINT


def _worker_exit(signum, frame) -> None:
    # Raised, not a default death: a write under way removes its temporary file
    # (outputs.atomic_path) before the worker ends.
    raise SystemExit(128 + signum)


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _worker_exit)
    _quiet_numpy()


def _processes(pool: cf.ProcessPoolExecutor) -> list:
    # The executor has no public way to end its workers before Python 3.14
    # (terminate_workers); its process table is the documented-in-source _processes.
    return list((getattr(pool, "_processes", None) or {}).values())


def _end_workers(pool: cf.ProcessPoolExecutor) -> None:
    procs = _processes(pool)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(TERMINATE_GRACE_S)
            if p.is_alive():
                p.kill()
                p.join(TERMINATE_GRACE_S)


def run_parallel(fn: Callable[..., Any], items: Iterable[Any], jobs: int,
                 on_result: Callable[[Any, Any], None], *args: Any) -> None:
    """Call ``fn(*args, item)`` for each item in ``jobs`` worker processes.

    ``on_result(item, value)`` is called in the main process as each item completes (in
    completion order). The first exception of a worker, an interrupt or SIGTERM cancels
    the pending items, ends the workers and is re-raised. No more workers start than there
    are items (a worker without an item would only be forked and ended).
    """
    items = list(items)
    pool = cf.ProcessPoolExecutor(max_workers=max(1, min(jobs, len(items))),
                                  initializer=_worker_init)
    try:
        futs = {pool.submit(fn, *args, it): it for it in items}
        for fut in cf.as_completed(futs):
            on_result(futs[fut], fut.result())
    except BaseException:
        # No second signal may interrupt the clean-up (that is what hung the old exit).
        old = ignore_signals()
        try:
            _end_workers(pool)
        finally:
            restore_signals(old)
        raise
    pool.shutdown(wait=True)
