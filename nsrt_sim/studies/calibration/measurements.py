"""Calibration measurement files: one row per measured pose (CSV, units in the header).

Columns (docs/guide/calibrate.md):

- ``leg_length_1_m`` .. ``leg_length_6_m`` (required): the indicated leg lengths, m;
- ``x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad`` (required): the measured platform pose in
  base coordinates (the project's convention, ``R = Rz(yaw) Ry(pitch) Rx(roll)``, platform
  to base);
- ``sigma_<column>`` (optional, for any of the columns above): the standard deviation of
  that measurement, in its unit; every row then needs a finite value > 0 (0 allowed for
  a column that is exact);
- ``elevation_rad`` (optional): the elevation at which the pose was measured. With a
  ``[stiffness]`` table the model then includes the gravity deflection of the elastic legs
  at each pose; without the column the poses are taken as unloaded.

Lines starting with ``#`` and blank lines are skipped. Every problem is a
:class:`MeasurementError` (a ``ValueError``) of one line naming the file.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nsrt_sim.outputs import write_csv_table

#: The indicated leg-length columns, m.
LEG_COLUMNS = tuple(f"leg_length_{i}_m" for i in range(1, 7))
#: The measured-pose columns: m in B, then rad.
POSE_COLUMNS = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")
#: The optional elevation column, rad.
ELEVATION_COLUMN = "elevation_rad"
#: Prefix of the optional noise columns: ``sigma_`` + a measured column.
SIGMA_PREFIX = "sigma_"
#: Fewest poses: each leg's seven parameters (its two joint centres and its offset) enter
#: only its own residuals, so each leg needs seven independent lengths.
MIN_POSES = 7


class MeasurementError(ValueError):
    """A measurement file that cannot be used (one line, naming the file)."""


@dataclass(frozen=True)
class Measurements:
    """Measured poses with their indicated leg lengths (K poses).

    Attributes
    ----------
    indicated : (K, 6) m, indicated leg lengths
    pose : (K, 6) measured pose x, y, z (m, in B), roll, pitch, yaw (rad)
    sigma_indicated : (K, 6) m or None, standard deviations of the indicated lengths
    sigma_pose : (K, 6) m and rad or None, standard deviations of the pose coordinates
    elevation : (K,) rad or None, elevation of each measurement
    source : str, the file read ("" when built in memory)
    """

    indicated: np.ndarray
    pose: np.ndarray
    sigma_indicated: np.ndarray | None = None
    sigma_pose: np.ndarray | None = None
    elevation: np.ndarray | None = None
    source: str = ""

    @property
    def n_poses(self) -> int:
        """K, the number of measured poses."""
        return int(self.indicated.shape[0])

    def subset(self, rows: np.ndarray) -> Measurements:
        """The measurements of the given rows (indices or a boolean mask)."""
        def pick(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[rows]
        return Measurements(self.indicated[rows], self.pose[rows],
                            pick(self.sigma_indicated), pick(self.sigma_pose),
                            pick(self.elevation), self.source)


def _decode(path: Path) -> str:
    data = path.read_bytes()
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise MeasurementError(f"{path}: the file is UTF-16; save it as CSV UTF-8")
    if b"\x00" in data:
        raise MeasurementError(f"{path}: not a text file (it holds NUL bytes)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise MeasurementError(f"{path}: line {line} is not UTF-8 (byte "
                               f"0x{data[e.start]:02x}); save the file as UTF-8") from None


def _table(path: Path) -> tuple[list[str], np.ndarray, list[int]]:
    """Header, (rows, cols) finite values, and each row's 1-based line."""
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    for lineno, rec in enumerate(csv.reader(io.StringIO(_decode(path), newline="")), 1):
        if not rec or all(not c.strip() for c in rec) or rec[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = [c.strip() for c in rec]
            continue
        if len(rec) != len(header):
            raise MeasurementError(f"{path}: line {lineno} has {len(rec)} fields, the "
                                   f"header has {len(header)}")
        vals = []
        for col, cell in zip(header, rec, strict=True):
            try:
                v = float(cell)
            except ValueError:
                raise MeasurementError(f"{path}: line {lineno}, column {col}: not a "
                                       f"number: {cell.strip()!r}") from None
            if not np.isfinite(v):
                raise MeasurementError(f"{path}: line {lineno}, column {col}: "
                                       f"{cell.strip()} is not a finite number")
            vals.append(v)
        rows.append(vals)
        lines.append(lineno)
    if header is None:
        raise MeasurementError(f"{path}: empty measurement file (no header line)")
    return header, np.array(rows, dtype=float).reshape(len(rows), len(header)), lines


def _check_header(path: Path, header: list[str]) -> None:
    dup = sorted({c for c in header if header.count(c) > 1})
    if dup:
        raise MeasurementError(f"{path}: column {dup[0]} appears twice")
    if any(c.startswith("target_") for c in header):
        raise MeasurementError(f"{path}: target columns (target_K_x_m ...) are not "
                               "supported by this version: give the measured pose "
                               f"columns {','.join(POSE_COLUMNS)}")
    missing = [c for c in LEG_COLUMNS + POSE_COLUMNS if c not in header]
    if missing:
        raise MeasurementError(f"{path}: missing column(s) {','.join(missing)} (a "
                               f"measurement file has {','.join(LEG_COLUMNS)} and "
                               f"{','.join(POSE_COLUMNS)}[,{ELEVATION_COLUMN}])")
    known = set(LEG_COLUMNS + POSE_COLUMNS + (ELEVATION_COLUMN,))
    known |= {SIGMA_PREFIX + c for c in LEG_COLUMNS + POSE_COLUMNS}
    unknown = [c for c in header if c not in known]
    if unknown:
        raise MeasurementError(f"{path}: unknown column {unknown[0]!r} (known: leg lengths, "
                               f"pose, {ELEVATION_COLUMN} and {SIGMA_PREFIX}<column>)")


def _sigma(path: Path, col: dict[str, np.ndarray], names: tuple[str, ...],
           k: int) -> np.ndarray | None:
    """(K, len(names)) standard deviations, None when no sigma column of ``names`` is given
    (a missing one of a partial set is 0: that coordinate exact)."""
    given = [SIGMA_PREFIX + c in col for c in names]
    if not any(given):
        return None
    out = np.zeros((k, len(names)))
    for j, c in enumerate(names):
        if given[j]:
            s = col[SIGMA_PREFIX + c]
            if np.any(s < 0):
                raise MeasurementError(f"{path}: column {SIGMA_PREFIX + c}: a standard "
                                       "deviation must be >= 0")
            out[:, j] = s
    return out


def _check_rows(path: Path, data: np.ndarray, lines: list[int]) -> None:
    if data.shape[0] < MIN_POSES:
        raise MeasurementError(f"{path}: {data.shape[0]} poses are too few for the 42 "
                               f"parameters: each leg's 7 (two joint centres and the "
                               f"homing offset) need at least {MIN_POSES} poses")
    _, first, inverse = np.unique(data, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    for r in range(data.shape[0]):
        if first[inverse[r]] != r:
            raise MeasurementError(f"{path}: line {lines[r]} repeats line "
                                   f"{lines[first[inverse[r]]]} (duplicate row)")


def read_measurements(path: str | Path) -> Measurements:
    """Read a measurement CSV (see the module docstring for the columns).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Measurements

    Raises
    ------
    MeasurementError
        Not found, not UTF-8, a missing or unknown column, a cell that is not a finite
        number (NaN), a duplicate row, a negative sigma, fewer than :data:`MIN_POSES` poses.
    """
    p = Path(path)
    if not p.is_file():
        raise MeasurementError(f"{p}: measurement file not found")
    header, data, lines = _table(p)
    _check_header(p, header)
    _check_rows(p, data, lines)
    col = {c: data[:, j] for j, c in enumerate(header)}
    k = data.shape[0]
    indicated = np.stack([col[c] for c in LEG_COLUMNS], -1)
    if np.any(indicated <= 0):
        r = int(np.argmax(np.any(indicated <= 0, axis=1)))
        raise MeasurementError(f"{p}: line {lines[r]}: an indicated leg length must be > 0 m")
    return Measurements(
        indicated=indicated, pose=np.stack([col[c] for c in POSE_COLUMNS], -1),
        sigma_indicated=_sigma(p, col, LEG_COLUMNS, k),
        sigma_pose=_sigma(p, col, POSE_COLUMNS, k),
        elevation=col.get(ELEVATION_COLUMN), source=str(p))


def write_measurements(path: str | Path, m: Measurements) -> Path:
    """Write ``m`` as a measurement CSV that :func:`read_measurements` reads back exactly.

    Parameters
    ----------
    path : str or Path
    m : Measurements

    Returns
    -------
    Path, the file written (atomically)
    """
    cols = list(LEG_COLUMNS + POSE_COLUMNS)
    parts = [m.indicated, m.pose]
    if m.sigma_indicated is not None:
        cols += [SIGMA_PREFIX + c for c in LEG_COLUMNS]
        parts.append(m.sigma_indicated)
    if m.sigma_pose is not None:
        cols += [SIGMA_PREFIX + c for c in POSE_COLUMNS]
        parts.append(m.sigma_pose)
    if m.elevation is not None:
        cols.append(ELEVATION_COLUMN)
        parts.append(np.asarray(m.elevation)[:, None])
    return write_csv_table(path, cols, np.hstack(parts))
