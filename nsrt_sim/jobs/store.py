"""Per-draw Monte-Carlo tables on disk: one Parquet file per chunk of draws (pyarrow).

Layout under a study folder: ``draws/<table>/part-<first>-<last>.parquet`` (draw indices,
9 digits, ``last`` included), one table per study part (``kinematic``, ``loads``). The
files of one table read as one table, e.g. ``pandas.read_parquet("out/draws/kinematic")``
or ``dask.dataframe.read_parquet("out/draws/kinematic")``. Rows are sorted by draw within a
file and the file names sort by draw, so :func:`read_table` gives the table sorted by
draw.

Each file carries the study's key (JSON) in its schema metadata; it is written to a
temporary name beside the target and renamed, so a file under a final name is complete.
:func:`scan` checks the files (readable, the key, the columns, the draws) and reports the
damaged ones, which a resumed study recomputes.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from nsrt_sim import outputs

#: Schema-metadata key holding the study key (JSON).
META_KEY = b"nsrt_sim.montecarlo"
_NAME = re.compile(r"^part-(\d{9})-(\d{9})\.parquet$")


class DamagedChunk(ValueError):
    """A chunk file that cannot be used (unreadable, other settings, wrong draws)."""


class OtherStudy(DamagedChunk):
    """An intact chunk file of another study: its key differs in ``fields``."""

    def __init__(self, message: str, fields: tuple[str, ...]):
        super().__init__(message)
        self.fields = fields


def chunk_path(folder: Path, table: str, lo: int, hi: int) -> Path:
    """The file of draws ``lo .. hi - 1`` of ``table``."""
    return Path(folder) / "draws" / table / f"part-{lo:09d}-{hi - 1:09d}.parquet"


def write_chunk(path: Path, columns: dict[str, np.ndarray], key: dict) -> Path:
    """Write one chunk's columns (numpy arrays, equal length) atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({k: np.ascontiguousarray(v) for k, v in columns.items()})
    table = table.replace_schema_metadata({META_KEY: json.dumps(key, sort_keys=True)})
    with outputs.atomic_path(path) as tmp:  # removed on any failure or interrupt
        pq.write_table(table, tmp)
    return path


def _check(path: Path, key: dict, columns: tuple[str, ...], rows_per_draw: int
           ) -> tuple[int, int]:
    import pyarrow.parquet as pq

    m = _NAME.match(path.name)
    lo, hi = int(m.group(1)), int(m.group(2)) + 1
    try:
        t = pq.read_table(path)
    except Exception as e:  # ArrowInvalid, OSError of a truncated file
        raise DamagedChunk(f"{path.name} does not open ({type(e).__name__}: {e})") from None
    meta = (t.schema.metadata or {}).get(META_KEY)
    if meta is None:
        raise DamagedChunk(f"{path.name} has no study key")
    theirs = json.loads(meta)
    if theirs != key:
        fields = tuple(k for k in sorted(set(key) | set(theirs))
                       if k != "digest" and theirs.get(k) != key.get(k))
        raise OtherStudy(f"{path.name} is of another study ({', '.join(fields)} differ)",
                         fields)
    if tuple(t.column_names) != columns:
        raise DamagedChunk(f"{path.name} has columns {t.column_names}, expected {columns}")
    draw = t.column("draw").to_numpy()
    want = np.repeat(np.arange(lo, hi, dtype=np.int64), rows_per_draw)
    if hi <= lo or not np.array_equal(draw, want):
        raise DamagedChunk(f"{path.name} does not hold draws {lo}..{hi - 1} "
                           f"x {rows_per_draw} rows")
    return lo, hi


def scan(folder: Path, table: str, key: dict, columns: tuple[str, ...], rows_per_draw: int
         ) -> tuple[dict[tuple[int, int], Path], dict[Path, str]]:
    """The valid chunk files of ``table``: ``{(lo, hi): path}`` (draws lo..hi-1), and the
    unusable ones ``{path: why}`` (``why`` a :class:`DamagedChunk`, an :class:`OtherStudy`
    for an intact file of other settings). Temporary files of an interrupted write count
    as damaged.
    """
    d = Path(folder) / "draws" / table
    good: dict[tuple[int, int], Path] = {}
    bad: dict[Path, DamagedChunk] = {}
    for p in sorted(d.iterdir()) if d.is_dir() else []:
        if p.name.endswith(".tmp"):
            bad[p] = DamagedChunk(f"{p.name} is an unfinished write")
        elif _NAME.match(p.name):
            try:
                good[_check(p, key, columns, rows_per_draw)] = p
            except DamagedChunk as e:
                bad[p] = e
    return good, bad


def read_table(paths: list[Path], columns: list[str] | None = None) -> dict[str, np.ndarray]:
    """The columns (default all) of the given chunk files, in the order given, as numpy
    arrays."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pa.concat_tables([pq.read_table(p, columns=columns) for p in paths])
    return {k: t.column(k).to_numpy() for k in t.column_names}
