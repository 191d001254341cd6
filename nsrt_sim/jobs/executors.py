"""Where the work items of a study run: this process, local worker processes, or a
``dask.distributed`` cluster (an existing scheduler, or a ``LocalCluster`` started here).

One interface for the studies (``sweep``, ``montecarlo``)::

    with make_executor(jobs=4, scheduler=None) as ex:
        ex.run(fn, items, on_result, *args)

``fn(*args, item)`` runs on a worker; ``on_result(item, value)`` runs in this process as
each item completes (completion order, which is why the studies key their outputs by item
and never depend on that order). The first worker exception, Ctrl-C or SIGTERM cancels
the pending items promptly and is re-raised: local workers are terminated; on a cluster
the futures are cancelled (``Client.cancel(..., force=True)``) and a ``LocalCluster`` is
closed. Whatever completed before stays with the caller (the studies write each completed
item at once).

The output files a work item completes (:func:`nsrt_sim.outputs.atomic_path`) are
collected where it runs (:func:`nsrt_sim.outputs.collecting_call`) and registered in this
process before ``on_result``, so the run's :class:`nsrt_sim.outputs.OutputFolder` lists
what its workers wrote without looking at file times.

The choices (``--jobs`` / ``--scheduler`` of the CLI): :func:`make_executor`.
"""

from __future__ import annotations

import contextlib
import logging
import shutil
import signal
import threading
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from nsrt_sim import outputs
from nsrt_sim.jobs import executors, interrupts

#: Seconds to wait for an existing scheduler to answer.
CONNECT_TIMEOUT_S = 10.0
#: Seconds to wait for a LocalCluster's workers to start.
LOCAL_CLUSTER_TIMEOUT_S = 60.0
#: A LocalCluster's scratch folder (dask's ``local_directory``) inside the output folder,
#: removed when the cluster closes.
SCRATCH_NAME = ".dask-scratch"
#: Address schemes of an existing scheduler that need no settings beyond the address.
SCHEMES = ("tcp", "ws")
#: Schemes dask.distributed knows that need a security context we do not take.
NEEDS_SECURITY = ("tls", "wss")


class ExecutorError(ValueError):
    """Bad executor options (``--jobs``, ``--scheduler``) or an unreachable scheduler."""


def check_options(jobs: object, scheduler: object) -> None:
    """Raise ExecutorError naming ``--jobs`` or ``--scheduler`` if they are bad."""
    if isinstance(jobs, bool) or not isinstance(jobs, int):
        raise ExecutorError(f"--jobs must be an integer, got {jobs!r}")
    if jobs < 1:
        raise ExecutorError(f"--jobs must be >= 1, got {jobs}")
    if scheduler is not None:
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise ExecutorError(f"--scheduler must be 'local' or a scheduler address such "
                                f"as tcp://host:8786, got {scheduler!r}")
        scheme = scheduler.split("://", 1)[0].lower() if "://" in scheduler else None
        if scheme in NEEDS_SECURITY:
            raise ExecutorError(f"--scheduler {scheduler}: {scheme}:// needs TLS settings "
                                "(certificates, a security context) that nsrt-sim does not "
                                "take; use a tcp:// address (e.g. through an SSH tunnel)")
        if scheme is not None and scheme not in SCHEMES:
            known = " or ".join(f"{k}://host:port" for k in SCHEMES)
            raise ExecutorError(f"--scheduler {scheduler}: unknown scheme {scheme}://; give "
                                f"'local' or an address {known}")
        if scheduler != "local" and jobs != 1:
            raise ExecutorError(f"--jobs {jobs} with --scheduler {scheduler}: an existing "
                                "cluster has its own workers; give --jobs only with "
                                "--scheduler local")


class _Executor:
    """Base: a context manager; :meth:`run` is the one entry point."""

    #: number of workers (for reports; a remote cluster's count when connected)
    workers = 1
    #: short description for reports ("in-process", "2 local processes", ...)
    kind = "in-process"

    def __enter__(self) -> _Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Release the workers (idempotent)."""

    def run(self, fn: Callable[..., Any], items: Iterable[Any],
            on_result: Callable[[Any, Any], None], *args: Any) -> None:
        """Call ``fn(*args, item)`` for every item; ``on_result(item, value)`` here."""
        for it in items:
            on_result(it, fn(*args, it))  # in this process: its writes register themselves


def _registered(on_result: Callable[[Any, Any], None]) -> Callable[[Any, Any], None]:
    """``on_result`` of a :func:`nsrt_sim.outputs.collecting_call`: register the paths the
    worker wrote, then pass the value on."""
    def done(item: Any, value_paths: tuple[Any, list[str]]) -> None:
        value, paths = value_paths
        outputs.register(*paths)
        on_result(item, value)

    return done


class _Serial(_Executor):
    pass


class _Processes(_Executor):
    def __init__(self, jobs: int):
        self.workers, self.kind = jobs, f"{jobs} local processes"

    def run(self, fn, items, on_result, *args) -> None:
        # Workers ignore SIGINT; an interrupt or a worker's error cancels the pending items
        # and terminates the workers (nsrt_sim.jobs.interrupts).
        interrupts.run_parallel(outputs.collecting_call, list(items), self.workers,
                                _registered(on_result), fn, *args)


def dask_setup(worker: object) -> None:
    """Dask preload hook of the LocalCluster's worker processes: ignore SIGINT there.

    A Ctrl-C at the terminal reaches the whole process group; only this (the main)
    process acts on it (cancel, close the cluster), so the workers print no tracebacks.
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    # The cancellation of a Ctrl-C is ours: no warnings about the tasks it cancelled.
    logging.getLogger("distributed").setLevel(logging.ERROR)


class _Dask(_Executor):
    def __init__(self, scheduler: str, jobs: int, processes: bool,
                 scratch: Path | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError as e:  # a broken installation: dask[distributed] is a dependency
            raise ImportError(f"--scheduler needs dask.distributed ({e})") from e
        self.cluster = None
        self.scratch = None
        if scheduler == "local":
            kw = {}
            if scratch is not None:
                self.scratch = Path(scratch)
                self.scratch.mkdir(parents=True, exist_ok=True)
                kw["local_directory"] = str(self.scratch)
            if processes:  # worker processes ignore SIGINT (dask_setup)
                kw["preload"] = [__name__]
            import dask

            # The scheduler's and the nanny's scratch too (dask's temporary-directory).
            tmp = {} if self.scratch is None else {"temporary-directory": str(self.scratch)}
            with dask.config.set(tmp):
                self.cluster = LocalCluster(n_workers=jobs, threads_per_worker=1,
                                            processes=processes, dashboard_address=None,
                                            timeout=LOCAL_CLUSTER_TIMEOUT_S, **kw)
            self.client = Client(self.cluster)
            self.kind = (f"dask LocalCluster, {jobs} "
                         f"{'processes' if processes else 'threads'}")
        else:
            try:
                self.client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError, ValueError) as e:
                raise ExecutorError(f"--scheduler {scheduler}: cannot connect "
                                    f"({type(e).__name__}: {e})") from None
            self.kind = f"dask scheduler {scheduler}"
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def close(self) -> None:
        client, cluster = getattr(self, "client", None), getattr(self, "cluster", None)
        self.client = self.cluster = None
        with contextlib.suppress(Exception):
            if client is not None:
                client.close()
        with contextlib.suppress(Exception):
            if cluster is not None:
                cluster.close()
        if self.scratch is not None:
            shutil.rmtree(self.scratch, ignore_errors=True)

    def run(self, fn, items, on_result, *args) -> None:
        from distributed import as_completed

        futs = {}
        done = _registered(on_result)
        try:
            for it in items:
                futs[self.client.submit(outputs.collecting_call, fn, *args, it,
                                        pure=False)] = it
            for fut in as_completed(futs):
                done(futs[fut], fut.result())
        except BaseException:
            old = interrupts.ignore_signals()  # a second Ctrl-C must not stop the clean-up
            # The scheduler's complaints about the work cancelled here are not news.
            log = logging.getLogger("distributed")
            level = log.level
            log.setLevel(logging.CRITICAL)
            try:
                with contextlib.suppress(Exception):
                    self.client.cancel(list(futs), force=True)
                self.close()
            finally:
                log.setLevel(level)
                for sig, handler in old.items():
                    signal.signal(sig, handler)
            raise


def make_executor(jobs: int = 1, scheduler: str | None = None, *,
                  processes: bool = True, scratch: str | Path | None = None) -> _Executor:
    """The executor for ``--jobs`` / ``--scheduler`` of the CLI:

    - ``jobs=1``, no scheduler: in this process;
    - ``jobs=N > 1``: N local worker processes (:func:`nsrt_sim.jobs.interrupts.run_parallel`:
      workers ignore SIGINT, the main process handles it and terminates them);
    - ``scheduler="local"``: a ``dask.distributed.LocalCluster`` of ``jobs`` single-threaded
      workers (processes; ``processes=False`` gives threads, for tests), its scratch folder
      inside the output folder (``scratch``); its worker processes ignore SIGINT
      (:func:`dask_setup`), so a Ctrl-C at the terminal stops the run without worker
      tracebacks;
    - ``scheduler="tcp://host:8786"`` (any address ``dask.distributed.Client`` takes): an
      existing scheduler and its workers (``dask-jobqueue`` starts them on SLURM, PBS, ...).
      ``jobs`` must then be left at 1 (the cluster decides).

    Parameters
    ----------
    jobs : int >= 1, local workers (processes, or a LocalCluster's workers)
    scheduler : None, ``"local"`` or a dask scheduler address
    processes : bool, a LocalCluster's workers are processes (True) or threads
    scratch : a LocalCluster's scratch folder (dask's ``local_directory``; created, and
        removed when the executor closes), normally ``OUT/.dask-scratch``
        (:data:`SCRATCH_NAME`); None: dask's default (the system's temporary folder)

    Raises
    ------
    ExecutorError
        Naming the bad option, or the scheduler that does not answer.
    """
    check_options(jobs, scheduler)
    if scheduler is not None:
        return _Dask(scheduler, jobs, processes, None if scratch is None else Path(scratch))
    return _Serial() if jobs == 1 else _Processes(jobs)


def run_items(fn: Callable[..., Any], items: Sequence[Any], jobs: int,
              on_result: Callable[[Any, Any], None], *args: Any,
              scheduler: str | None = None, scratch: str | Path | None = None) -> None:
    """Call ``fn(*args, item)`` for every item, in this process (``jobs == 1`` or a single
    item), in ``jobs`` worker processes, or on a Dask cluster (``scheduler``: ``"local"`` or
    an address, :func:`nsrt_sim.jobs.executors.make_executor`); ``on_result(item, value)``
    runs in this process as each item completes (in completion order). The sweep's and the
    sizing study's work loop; ``fn`` must be a module-level function (it is pickled to the
    workers). An interrupt cancels the pending items and ends the workers. ``scratch``: a
    LocalCluster's scratch folder (inside the output folder; removed at the end)."""
    if scheduler is None and len(items) <= 1:
        jobs = 1
    with executors.make_executor(jobs, scheduler, scratch=scratch) as ex:
        ex.run(fn, items, on_result, *args)
