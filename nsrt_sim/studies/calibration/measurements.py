"""Calibration measurement files: one row per measured pose (CSV, units in the header).

Columns (docs/guide/calibrate.md):

- ``leg_length_1_m`` .. ``leg_length_6_m`` (required): the indicated leg lengths, m;
- pose mode: ``x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad``, the measured platform pose
  in base coordinates (the project's convention, ``R = Rz(yaw) Ry(pitch) Rx(roll)``,
  platform to base);
- or target mode: ``target_K_x_m, target_K_y_m, target_K_z_m`` (K = 1..T, T >= 3), the
  measured positions of the platform targets in the tracker's frame, with a small TOML
  beside the file (:func:`read_target_setup`: the targets' platform coordinates, and three
  or more base targets with their known base coordinates and their measured positions, the
  datum);
- ``sigma_<column>`` (optional, for any of the columns above): the standard deviation of
  that measurement, in its unit; every row then needs a finite value >= 0 (0: that
  coordinate is exact; a measured column without its sigma column is exact too);
- ``elevation_rad`` (optional): the elevation at which the pose was measured. With a
  ``[stiffness]`` table the model then includes the gravity deflection of the elastic legs
  at each pose; without the column the poses are taken as unloaded.

Lines starting with ``#`` and blank lines are skipped. Every problem is a
:class:`MeasurementError` (a ``ValueError``) of one line naming the file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nsrt_sim.outputs import write_csv_table
from nsrt_sim.params.toml_table import parse_toml
from nsrt_sim.studies.calibration.targets import MIN_TARGETS, TargetSetup
from nsrt_sim.trajectory.csv_files import read_numeric_csv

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


#: Target columns: ``target_K_x_m`` ...
TARGET_AXES = ("x", "y", "z")


def target_columns(k: int) -> tuple[str, str, str]:
    """The three columns of platform target ``k`` (1-based), m, tracker frame."""
    return tuple(f"target_{k}_{ax}_m" for ax in TARGET_AXES)


class MeasurementError(ValueError):
    """A measurement file that cannot be used (one line, naming the file)."""


@dataclass(frozen=True)
class Measurements:
    """Measured poses with their indicated leg lengths (K poses).

    Attributes
    ----------
    indicated : (K, 6) m, indicated leg lengths
    pose : (K, 6) measured pose x, y, z (m, in B), roll, pitch, yaw (rad); None in target
        mode
    sigma_indicated : (K, 6) m or None, standard deviations of the indicated lengths
    sigma_pose : (K, 6) m and rad or None, standard deviations of the pose coordinates
    elevation : (K,) rad or None, elevation of each measurement
    source : str, the file read ("" when built in memory)
    targets : (K, T, 3) m or None, target mode: the platform targets measured in the
        tracker frame
    sigma_targets : (K, T, 3) m or None, their standard deviations
    setup : TargetSetup or None, target mode: the targets' coordinates and the datum
    """

    indicated: np.ndarray
    pose: np.ndarray | None
    sigma_indicated: np.ndarray | None = None
    sigma_pose: np.ndarray | None = None
    elevation: np.ndarray | None = None
    source: str = ""
    targets: np.ndarray | None = None
    sigma_targets: np.ndarray | None = None
    setup: TargetSetup | None = None

    @property
    def target_mode(self) -> bool:
        """True when the poses are measured through targets (:attr:`targets`)."""
        return self.targets is not None

    @property
    def n_poses(self) -> int:
        """K, the number of measured poses."""
        return int(self.indicated.shape[0])

    def subset(self, rows: np.ndarray) -> Measurements:
        """The measurements of the given rows (indices or a boolean mask)."""
        def pick(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[rows]
        return Measurements(self.indicated[rows], pick(self.pose),
                            pick(self.sigma_indicated), pick(self.sigma_pose),
                            pick(self.elevation), self.source, pick(self.targets),
                            pick(self.sigma_targets), self.setup)


def _table(path: Path) -> tuple[list[str], np.ndarray, list[int]]:
    """Header, (rows, cols) finite values, and each row's 1-based line."""
    return read_numeric_csv(path, MeasurementError, "measurement file",
                            f"{','.join(LEG_COLUMNS)} and either {','.join(POSE_COLUMNS)} "
                            "or target_K_x_m ...")


def _n_targets(path: Path, header: list[str]) -> int:
    """T, the platform targets named in the header (0: pose mode)."""
    cols = [c for c in header if c.startswith("target_")]
    t = 0
    while all(c in header for c in target_columns(t + 1)):
        t += 1
    named = {c for k in range(1, t + 1) for c in target_columns(k)}
    extra = [c for c in cols if c not in named]
    if extra:
        raise MeasurementError(f"{path}: column {extra[0]!r}: target columns are "
                               "target_K_x_m, target_K_y_m, target_K_z_m for K = 1, 2, ... "
                               "without gaps")
    if 0 < t < MIN_TARGETS:
        raise MeasurementError(f"{path}: {t} platform target(s); target mode needs at "
                               f"least {MIN_TARGETS} (target_1_x_m ... target_3_z_m)")
    return t


def _check_header(path: Path, header: list[str]) -> int:
    """Checks the columns; returns the number of platform targets (0: pose mode)."""
    dup = sorted({c for c in header if header.count(c) > 1})
    if dup:
        raise MeasurementError(f"{path}: column {dup[0]} appears twice")
    t = _n_targets(path, header)
    if t and any(c in header for c in POSE_COLUMNS):
        raise MeasurementError(f"{path}: give the measured pose columns or the target "
                               "columns, not both")
    wanted = LEG_COLUMNS + (() if t else POSE_COLUMNS)
    missing = [c for c in wanted if c not in header]
    if missing:
        raise MeasurementError(f"{path}: missing column(s) {','.join(missing)} (a "
                               f"measurement file has {','.join(LEG_COLUMNS)} and either "
                               f"{','.join(POSE_COLUMNS)} or target_K_x_m ... "
                               f"[,{ELEVATION_COLUMN}])")
    measured = LEG_COLUMNS + POSE_COLUMNS + tuple(
        c for k in range(1, t + 1) for c in target_columns(k))
    known = set(measured + (ELEVATION_COLUMN,)) | {SIGMA_PREFIX + c for c in measured}
    unknown = [c for c in header if c not in known]
    if unknown:
        raise MeasurementError(f"{path}: unknown column {unknown[0]!r} (known: leg lengths, "
                               f"pose or targets, {ELEVATION_COLUMN} and "
                               f"{SIGMA_PREFIX}<column>)")
    return t


def _points(path: Path, doc: dict, table: str, key: str, n: int | None) -> np.ndarray:
    v = doc.get(table, {}).get(key) if isinstance(doc.get(table), dict) else None
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.ndim != 2 or a.shape[1] != 3 or (n is not None and a.shape[0] != n) \
            or not np.all(np.isfinite(a)):
        want = f"{n}" if n is not None else "k"
        raise MeasurementError(f"{path}: [{table}] {key} must be a list of {want} finite "
                               "[x, y, z] points (m)")
    return a


def read_target_setup(path: str | Path, n_targets: int | None = None) -> TargetSetup:
    """The targets' coordinates of a target-mode measurement file (TOML).

    Tables: ``[platform] targets`` (T, 3) m in P, target K of the CSV = row K;
    ``[base] targets`` (B, 3) m in B, known (the datum), B >= 3 not on a line;
    ``[base] measured`` (B, 3) m, the same base targets measured in the tracker frame;
    ``[base] sigma`` m, optional, the noise of each measured coordinate.

    Parameters
    ----------
    path : the TOML file; n_targets : the platform targets of the CSV (checked)

    Returns
    -------
    TargetSetup
    """
    p = Path(path)
    if not p.is_file():
        raise MeasurementError(f"{p}: target file not found (target mode reads the "
                               "targets' coordinates from a TOML beside the measurements)")
    try:
        doc = parse_toml(p.read_bytes(), str(p))
    except ValueError as e:
        raise MeasurementError(str(e)) from None
    unknown = ({k for k in doc if k not in ("platform", "base")}
               | {f"platform.{k}" for k in doc.get("platform", {}) if k != "targets"}
               | {f"base.{k}" for k in doc.get("base", {})
                  if k not in ("targets", "measured", "sigma")})
    if unknown:
        raise MeasurementError(f"{p}: unknown key {sorted(unknown)[0]!r} (known: "
                               "platform.targets, base.targets, base.measured, base.sigma)")
    plat = _points(p, doc, "platform", "targets", n_targets)
    base = _points(p, doc, "base", "targets", None)
    if base.shape[0] < MIN_TARGETS:
        raise MeasurementError(f"{p}: [base] targets: {base.shape[0]} base targets; the "
                               f"datum needs at least {MIN_TARGETS}")
    measured = _points(p, doc, "base", "measured", base.shape[0])
    for name, pts in (("platform targets", plat), ("base targets", base)):
        c = pts - pts.mean(axis=0)
        sv = np.linalg.svd(c, compute_uv=False)
        if sv.size < 2 or sv[1] < 1e-6 * max(sv[0], 1e-300):
            raise MeasurementError(f"{p}: the {name} lie on one line: they do not fix a "
                                   "frame")
    sigma = doc["base"].get("sigma")
    if sigma is not None and (isinstance(sigma, bool) or not isinstance(sigma, (int, float))
                              or not 0 < sigma < np.inf):
        raise MeasurementError(f"{p}: [base] sigma must be a length > 0 m, got {sigma!r}")
    return TargetSetup(plat, base, measured, None if sigma is None else float(sigma), str(p))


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


def read_measurements(path: str | Path, targets: str | Path | None = None) -> Measurements:
    """Read a measurement CSV (see the module docstring for the columns).

    Parameters
    ----------
    path : str or Path
    targets : the target TOML of a target-mode file (:func:`read_target_setup`); default
        the CSV's name with the suffix ``.toml``

    Returns
    -------
    Measurements

    Raises
    ------
    MeasurementError
        Not found, not UTF-8, a missing or unknown column, a cell that is not a finite
        number (NaN), a duplicate row, a negative sigma, fewer than :data:`MIN_POSES` poses,
        a bad target file.
    """
    p = Path(path)
    if p.is_dir():
        raise MeasurementError(f"{p}: is a folder, not a measurement file")
    if not p.is_file():
        raise MeasurementError(f"{p}: measurement file not found")
    header, data, lines = _table(p)
    t = _check_header(p, header)
    _check_rows(p, data, lines)
    col = {c: data[:, j] for j, c in enumerate(header)}
    k = data.shape[0]
    indicated = np.stack([col[c] for c in LEG_COLUMNS], -1)
    if np.any(indicated <= 0):
        r = int(np.argmax(np.any(indicated <= 0, axis=1)))
        raise MeasurementError(f"{p}: line {lines[r]}: an indicated leg length must be > 0 m")
    common = dict(indicated=indicated, sigma_indicated=_sigma(p, col, LEG_COLUMNS, k),
                  elevation=col.get(ELEVATION_COLUMN), source=str(p))
    if not t:
        return Measurements(pose=np.stack([col[c] for c in POSE_COLUMNS], -1),
                            sigma_pose=_sigma(p, col, POSE_COLUMNS, k), **common)
    names = tuple(c for j in range(1, t + 1) for c in target_columns(j))
    setup = read_target_setup(p.with_suffix(".toml") if targets is None else targets, t)
    sig = _sigma(p, col, names, k)
    return Measurements(pose=None, targets=np.stack([col[c] for c in names], -1).reshape(
        k, t, 3), sigma_targets=None if sig is None else sig.reshape(k, t, 3), setup=setup,
        **common)


def write_measurements(path: str | Path, m: Measurements) -> Path:
    """Write ``m`` as a measurement CSV that :func:`read_measurements` reads back exactly.

    Parameters
    ----------
    path : str or Path
    m : Measurements (target mode: the target TOML is not written here, see
        :func:`write_target_setup`)

    Returns
    -------
    Path, the file written (atomically)
    """
    if m.target_mode:
        t = m.targets.shape[1]
        measured = tuple(c for j in range(1, t + 1) for c in target_columns(j))
        values, sigma = m.targets.reshape(m.n_poses, -1), m.sigma_targets
        sigma = None if sigma is None else sigma.reshape(m.n_poses, -1)
    else:
        measured, values, sigma = POSE_COLUMNS, m.pose, m.sigma_pose
    cols = list(LEG_COLUMNS + measured)
    parts = [m.indicated, values]
    if m.sigma_indicated is not None:
        cols += [SIGMA_PREFIX + c for c in LEG_COLUMNS]
        parts.append(m.sigma_indicated)
    if sigma is not None:
        cols += [SIGMA_PREFIX + c for c in measured]
        parts.append(sigma)
    if m.elevation is not None:
        cols.append(ELEVATION_COLUMN)
        parts.append(np.asarray(m.elevation)[:, None])
    return write_csv_table(path, cols, np.hstack(parts))


def write_target_setup(path: str | Path, setup: TargetSetup) -> Path:
    """Write the target TOML that :func:`read_target_setup` reads back exactly."""
    from nsrt_sim.studies.calibration.toml_out import dumps

    doc: dict = {"platform": {"targets": setup.platform.tolist()},
                 "base": {"targets": setup.base.tolist(),
                          "measured": setup.base_measured.tolist()}}
    if setup.sigma_base is not None:
        doc["base"]["sigma"] = setup.sigma_base
    from nsrt_sim.outputs import write_text

    return write_text(path, dumps(doc, "calibration targets: platform in P, base in B "
                                       "(known) and as measured (tracker frame), m"))
