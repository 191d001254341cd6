"""Safe output files: atomic writes, one run per output folder, safe names, stale files.

- :func:`atomic_path`: write to a unique temporary file in the target's own folder (so the
  final ``os.replace`` is atomic) and remove it on any failure, ``KeyboardInterrupt`` or
  SIGTERM (the CLI turns SIGTERM into an exception, :mod:`nsrt_sim.jobs.interrupts`).
- :class:`OutputFolder`: a lock file per output folder (:data:`LOCK_NAME`, holding the pid,
  host, command and start time) so a second concurrent run fails naming the first; a lock
  left by a dead process is taken over. At the end of a run the files an earlier run of the
  same command wrote there (its manifest, :data:`MANIFEST_NAME`) and this run did not
  reuse are removed: only files the command itself wrote, never anything else.
- Attribution without clocks: every file :func:`atomic_path` completes is registered with
  the collectors active in the process (:func:`collect`; an :class:`OutputFolder` is one);
  work done in worker processes or Dask tasks runs under :func:`collect` there and returns
  the paths, which the main process registers (:func:`register`); files a resumed run
  keeps are registered by :func:`reuse`. The manifest is exactly that list, so two runs
  that follow within a clock tick are told apart (docs/architecture.md, "Output folders").
- Temporary files get the mode a plain ``open`` would give (``0o666`` minus the umask).
- :func:`write_csv_table`: the one CSV writer (units in the column names, atomic), which
  :mod:`nsrt_sim.results.io` serves as ``write_table``.
- :func:`check_output_folder`: an ``--out`` that is a file or cannot be written, refused
  before any computation.
- :func:`check_safe_name`: names that become file names (a parameter set's ``[meta] name``).
- :func:`check_output_file`: refuse an output path that is a folder or one of the inputs.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import socket
import tempfile
import threading
import time
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

import numpy as np


class OutputError(ValueError):
    """An output path that cannot be used (a folder, an input file, a locked folder)."""


#: A safe file-name part: starts with a letter or digit, then letters, digits, '.', '_', '-'.
SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")
#: The lock file in an output folder.
LOCK_NAME = ".nsrt-sim.lock"
#: Per command, the list of files its last completed run wrote into the folder.
MANIFEST_NAME = ".nsrt-sim-{command}.files.json"
#: The collectors of completed output files active in this process (innermost last),
#: changed under :data:`_COLLECTORS_LOCK` (Dask's thread workers collect concurrently).
_COLLECTORS: list[set[Path]] = []
_COLLECTORS_LOCK = threading.Lock()


def _push(found: set[Path]) -> None:
    with _COLLECTORS_LOCK:
        _COLLECTORS.append(found)


def _pop(found: set[Path]) -> None:
    """Remove ``found`` itself (by identity: two empty sets are equal)."""
    with _COLLECTORS_LOCK:
        _COLLECTORS[:] = [c for c in _COLLECTORS if c is not found]


def check_safe_name(name: str, what: str) -> str:
    """Return ``name`` if it is a safe file-name part, else raise OutputError.

    Safe: 1..64 characters, letters, digits, ``.``, ``_``, ``-``, starting with a letter or
    digit (so no ``..``, no path separators, no hidden files, never empty).
    """
    if not isinstance(name, str) or not SAFE_NAME.fullmatch(name):
        suggestion = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name)).strip("._-")[:64]
        hint = f" (e.g. {suggestion!r})" if suggestion else ""
        raise OutputError(f"{what} {name!r} is not a safe file name: use 1 to 64 letters, "
                          f"digits, '.', '_' or '-', starting with a letter or digit{hint}")
    return name


def _umask() -> int:
    """The process's umask (read without changing it where /proc tells it)."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)  # no /proc: the classic read-and-restore
    os.umask(mask)
    return mask


def register(*paths: str | Path) -> None:
    """Record completed output files with every active collector (:func:`collect`)."""
    resolved = [Path(os.path.abspath(p)) for p in paths]
    with _COLLECTORS_LOCK:
        for c in _COLLECTORS:
            c.update(resolved)


#: A resumed run's files, used without being rewritten, are this run's files too.
reuse = register


@contextlib.contextmanager
def collect() -> Iterator[set[Path]]:
    """Collect the absolute paths of the output files completed within the block.

    Worker processes and Dask tasks run their work item under this and return the paths
    (``sorted(str(p) for p in paths)``) for the main process to :func:`register`.
    """
    found: set[Path] = set()
    _push(found)
    try:
        yield found
    finally:
        _pop(found)


def collecting_call(fn, *args):
    """``(fn(*args), paths)``: the value and the output files ``fn`` completed (str, sorted).

    The wrapper the executors run on their workers (picklable: a module-level function).
    """
    with collect() as found:
        value = fn(*args)
    return value, sorted(str(p) for p in found)


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    The temporary file (``.NAME.XXXX.tmp`` + ``suffix``, in ``path``'s folder, unique per
    writer) is removed if the block raises anything, ``KeyboardInterrupt`` included. It has
    the mode a plain ``open`` gives (``0o666`` minus the umask), not ``mkstemp``'s 0600.
    ``suffix`` is for writers that insist on an extension (``numpy.savez``: ``.npz``).
    On success ``path`` is registered with the active collectors (:func:`register`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + suffix,
                               dir=path.parent)
    tmp_path = Path(tmp)
    try:
        try:
            os.fchmod(fd, 0o666 & ~_umask())
        finally:
            os.close(fd)
        yield tmp_path
        os.replace(tmp_path, path)
        register(path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def csv_cell(x: object, digits: int = 17) -> str:
    """One CSV cell: a number to ``digits`` significant digits (17: float64 round-trips
    exactly; never numpy's ``repr``), an integer or a bool as an integer, a string as it
    is, None as an empty cell.

    Raises
    ------
    ValueError
        A string holding a comma, a quote or a line break (it would break the table).
    """
    if x is None:
        return ""
    if isinstance(x, str):
        if any(c in x for c in ',"\n\r'):
            raise ValueError(f"CSV cell {x!r} holds a comma, a quote or a line break")
        return x
    if isinstance(x, (bool, int, np.bool_, np.integer)):
        return str(int(x))
    return f"{float(x):.{int(digits)}g}"


def csv_text(columns: Sequence[str], rows: np.ndarray | Iterable[Sequence[object]],
             digits: int = 17) -> str:
    """The text of a CSV table: a header line of ``columns``, then one line per row.

    Column names carry their unit (``t_s``, ``max_N``, ``drive_torque_elevation_N_m``;
    a label or a count has none). ``rows`` is a numeric (rows, columns) array, every cell
    written ``%.{digits}g`` (as ``numpy.savetxt`` does), or rows of cells for
    :func:`csv_cell` (labels, integers, empty cells).

    Raises
    ------
    ValueError
        A column name or a cell that would break the table, or a row of another length.
    """
    if not all(isinstance(c, str) and c for c in columns):
        raise ValueError(f"CSV columns must be non-empty names, got {list(columns)!r}")
    cols = [csv_cell(c) for c in columns]
    lines = [",".join(cols)]
    if isinstance(rows, np.ndarray):
        if rows.ndim != 2 or rows.shape[1] != len(cols):
            raise ValueError(f"CSV table of shape {rows.shape} for {len(cols)} columns")
        fmt = ",".join([f"%.{int(digits)}g"] * len(cols))
        lines += [fmt % tuple(row) for row in rows]
    else:
        for row in rows:
            if len(row) != len(cols):
                raise ValueError(f"CSV row of {len(row)} cells for {len(cols)} columns")
            lines.append(",".join(csv_cell(x, digits) for x in row))
    return "\n".join(lines) + "\n"


def write_csv_table(path: str | Path, columns: Sequence[str],
                    rows: np.ndarray | Iterable[Sequence[object]], digits: int = 17) -> Path:
    """The one CSV writer: :func:`csv_text` of the table written to ``path`` atomically
    (:func:`write_text`). Returns ``path``."""
    return write_text(path, csv_text(columns, rows, digits))


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_output_file(path: str | Path, option: str,
                      inputs: Iterable[tuple[str, str | Path | None]] = ()) -> Path:
    """Refuse an output file that is a folder, in a folder that cannot be created or
    written, or one of the ``inputs`` ((option, path)).

    Returns ``path``. Raises OutputError naming ``option``.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a folder; give a file name")
    _check_writable(path.parent, f"{option} {path}")
    for name, p in inputs:
        if p is not None and (_same_file(path, Path(p))
                              or path.resolve() == Path(p).resolve()):
            raise OutputError(f"{option} {path}: is the input file of {name}; writing it "
                              "would overwrite your input")
    return path


def check_output_folder(folder: str | Path, option: str = "--out") -> Path:
    """Refuse an output folder that is a file or cannot be created or written.

    Nothing is created: the folder, or its nearest existing parent, must be a folder this
    process may write into. Returns ``folder``. Raises OutputError naming ``option``.
    """
    folder = Path(folder)
    _check_writable(folder, f"{option} {folder}")
    return folder


def available_memory_bytes() -> float:
    """Bytes of memory available to a new allocation (MemAvailable, else free pages)."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return float(line.split()[1]) * 1024
    return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))


def free_disk_bytes(folder: str | Path) -> int:
    """Free bytes on the file system that holds ``folder`` (or would: its nearest existing
    parent)."""
    probe = Path(os.path.abspath(folder))
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    return shutil.disk_usage(probe).free


def _check_writable(folder: Path, shown: str) -> None:
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{shown}: {folder} is a file, not a folder")
    probe = folder
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise OutputError(f"{shown}: {probe} is a file, so the folder {folder} cannot be "
                          "created")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(f"{shown}: {'the folder' if probe == folder else 'its parent'} "
                          f"{probe} is not writable")


# --------------------------------------------------------------------------- lock

def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def _read_lock(lock: Path) -> dict:
    try:
        d = json.loads(lock.read_text())
        return d if isinstance(d, dict) else {}
    except (OSError, ValueError):
        return {}


class OutputFolder:
    """One run's hold on an output folder: the lock, then stale-file cleanup at the end.

    Use as a context manager; call :meth:`finish` after the run has written its files.
    Within the block the folder collects the files this process completes
    (:func:`atomic_path`) or registers (:func:`register`, :func:`reuse`). A run that ends
    without :meth:`finish` (an error, an interrupt) adds its files to the earlier
    manifest, so a later run still knows them as this command's.

    Parameters
    ----------
    folder : the output folder (created)
    command : the command's name (``"sweep"``): whose manifest this is
    log : where the notes go (stale lock taken over, stale files removed)
    """

    def __init__(self, folder: str | Path, command: str, log=print) -> None:
        self.folder, self.command, self.log = Path(folder), command, log
        self.lock = self.folder / LOCK_NAME
        self.manifest = self.folder / MANIFEST_NAME.format(command=command)
        self.files: set[Path] = set()
        self._held = self._finished = False

    def __enter__(self) -> OutputFolder:
        check_output_folder(self.folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        info = {"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                "started": time.strftime("%Y-%m-%d %H:%M:%S %z")}
        for _ in range(2):
            try:
                fd = os.open(self.lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                other = _read_lock(self.lock)
                pid = other.get("pid")
                same_host = other.get("host") in (None, info["host"])
                if isinstance(pid, int) and (not same_host or _pid_alive(pid)):
                    raise OutputError(
                        f"--out {self.folder}: another nsrt-sim run is writing there "
                        f"({other.get('command', '?')}, pid {pid} on {other.get('host')}, "
                        f"started {other.get('started', '?')}); wait for it or use another "
                        f"--out (if that run is gone, delete {self.lock})") from None
                self.log(f"nsrt-sim: taking over the stale lock {self.lock} "
                         f"(pid {pid}, started {other.get('started', '?')}, no longer running)")
                with contextlib.suppress(FileNotFoundError):
                    self.lock.unlink()
                continue
            with os.fdopen(fd, "w") as f:
                json.dump(info, f)
            self._held = True
            break
        else:
            raise OutputError(f"--out {self.folder}: cannot take the lock {self.lock}")
        _push(self.files)
        return self

    def __exit__(self, *exc) -> None:
        _pop(self.files)
        if self._held:
            if not self._finished:  # keep knowing what this run wrote (never raises)
                with contextlib.suppress(OSError, ValueError):
                    self._write_manifest(set(self._old()) | self._mine())
            with contextlib.suppress(OSError):
                if _read_lock(self.lock).get("pid") == os.getpid():
                    self.lock.unlink()
            self._held = False

    def _mine(self) -> set[str]:
        """This run's files under the folder (relative, POSIX), the lock and manifest not."""
        root = Path(os.path.abspath(self.folder))
        out = set()
        for p in self.files:
            with contextlib.suppress(ValueError):
                out.add(p.relative_to(root).as_posix())
        return out - {LOCK_NAME, self.manifest.name}

    def _old(self) -> list[str]:
        """The files the earlier run's manifest lists (safe relative paths only)."""
        old = _read_lock(self.manifest).get("files", []) if self.manifest.exists() else []
        return [r for r in old if isinstance(r, str) and r and not Path(r).is_absolute()
                and ".." not in Path(r).parts]

    def _write_manifest(self, files: set[str]) -> None:
        text = json.dumps({"command": self.command, "files": sorted(files)}, indent=1)
        with atomic_path(self.manifest) as tmp:
            tmp.write_text(text + "\n")

    def finish(self, keep: Iterable[str | Path] = ()) -> list[str]:
        """Remove the earlier run's stale files; record this run's. Returns the removed.

        ``keep``: more files (relative to the folder) this run uses without rewriting them
        (besides those registered with :func:`reuse`). Files the earlier run's manifest
        lists that this run neither wrote nor reused are deleted (and folders left empty
        by that). The new manifest is exactly this run's files.
        """
        mine = self._mine() | {Path(k).as_posix() for k in keep}
        removed = []
        for rel in self._old():
            if rel in mine:
                continue
            p = self.folder / rel
            if p.is_file():
                p.unlink()
                removed.append(rel)
                with contextlib.suppress(OSError):  # only if now empty
                    for parent in p.relative_to(self.folder).parents:
                        if parent != Path("."):
                            (self.folder / parent).rmdir()
        self._write_manifest(mine)
        self._finished = True
        if removed:
            shown = ", ".join(removed[:5]) + (", ..." if len(removed) > 5 else "")
            self.log(f"nsrt-sim: removed {len(removed)} stale file(s) of an earlier "
                     f"{self.command} run in {self.folder}: {shown}")
        return removed
