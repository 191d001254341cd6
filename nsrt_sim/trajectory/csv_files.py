"""CSV motion files: poses or mount logs from CSV, poses to CSV; derivatives by spline fits.

See :func:`from_csv` for the columns (``t_s``, ``x_m`` ... ``yaw_rad``, optionally
``elevation_rad``, ``azimuth_rad``; or a mount log of ``t_s``, ``elevation_rad`` and
optionally ``azimuth_rad``) and :func:`to_csv` for the file it writes. The fits are
:mod:`nsrt_sim.trajectory.smoothing`'s.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim.outputs import write_csv_table
from nsrt_sim.trajectory.focus import focus_position
from nsrt_sim.trajectory.smoothing import NOISE_WARN_SHARE, NoiseWarning, fit_column, noise_share

from ..params import PlatformParams
from .constructors import AngleSpec, as_times, elevation_profile, from_rpy
from .motion import ARRAY_FIELDS, Motion, MotionError

# --------------------------------------------------------------------------- CSV

#: Required CSV columns, in order: time and pose (roll, pitch, yaw: ``R = Rz Ry Rx``).
CSV_POSE_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")
#: Optional CSV columns: the base angles.
CSV_BASE_COLUMNS = ("elevation_rad", "azimuth_rad")
#: Fewest rows a quintic spline fit accepts.
CSV_MIN_ROWS = 6


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _decode_text(path: Path, error: type[Exception], what: str) -> str:
    """The file's text, UTF-8 (a byte-order mark, Excel's "CSV UTF-8", dropped); ``error``
    naming the file and the first bad line for UTF-16, other encodings and binary files."""
    data = path.read_bytes()
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise error(f"{path}: the file is UTF-16 (a spreadsheet's 'Unicode text'); save "
                    "it as CSV UTF-8")
    if b"\x00" in data:
        raise error(f"{path}: not a text file (it holds NUL bytes); a {what} is UTF-8 text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise error(f"{path}: line {line} is not UTF-8 (byte 0x{data[e.start]:02x}); "
                    "save the file as UTF-8 (CSV UTF-8)") from None


def _row(path: Path, error: type[Exception], header: list[str], rec: list[str],
         lineno: int) -> list[float]:
    if len(rec) != len(header):
        raise error(f"{path}: line {lineno} has {len(rec)} fields, the header "
                    f"has {len(header)}")
    vals = []
    for col, cell in zip(header, rec, strict=True):
        try:
            v = float(cell)
        except ValueError:
            raise error(f"{path}: line {lineno}, column {col}: not a number: "
                        f"{cell.strip()!r}") from None
        if not np.isfinite(v):
            raise error(f"{path}: line {lineno}, column {col}: {cell.strip()} is not a "
                        "finite number")
        vals.append(v)
    return vals


def read_numeric_csv(path: str | Path, error: type[Exception], what: str, columns: str
                     ) -> tuple[list[str], np.ndarray, list[int]]:
    """A CSV table of finite numbers under one header line (the motion files, the
    calibration's measurement files).

    UTF-8 (a byte-order mark dropped), comma-separated; blank lines and lines starting
    with ``#`` are skipped; the first other line names the columns.

    Parameters
    ----------
    path : the file (it must exist)
    error : the exception type raised, with one line naming the file, the line and the
        column
    what : the file's kind in a message ("motion CSV")
    columns : the columns a header names, for the message of a header line of numbers

    Returns
    -------
    header : list of str, the column names (stripped)
    values : (rows, columns) float array, every value finite
    lines : list of int, the 1-based file line of each row
    """
    import csv

    path = Path(path)
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    text = _decode_text(path, error, what)
    for lineno, rec in enumerate(csv.reader(io.StringIO(text, newline="")), start=1):
        if not rec or all(not c.strip() for c in rec) or rec[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = [c.strip() for c in rec]
            if all(_is_number(c) for c in header):
                raise error(f"{path}: line {lineno} is numbers, not a header: the first "
                            f"line must name the columns {columns}")
            continue
        rows.append(_row(path, error, header, rec, lineno))
        lines.append(lineno)
    if header is None:
        raise error(f"{path}: empty {what} (no header line)")
    return header, np.array(rows, dtype=float).reshape(len(rows), len(header)), lines


def _read_csv_table(path: Path) -> tuple[list[str], np.ndarray, list[int]]:
    """Header, (rows, cols) values and the 1-based file line of each row of a motion CSV."""
    if not path.is_file():
        raise MotionError(f"{path}: motion CSV file not found")
    return read_numeric_csv(path, MotionError, "motion CSV",
                            f"{','.join(CSV_POSE_COLUMNS)}[,elevation_rad,azimuth_rad]")


def from_csv(params: PlatformParams, path: str | Path, *, t: np.ndarray | None = None,
             smoothing: tuple[float, float] | None = None, elevation: AngleSpec = None,
             name: str | None = None, cutoff: float | None = None) -> Motion:
    """Load a motion from a CSV of poses or a mount log; derivatives from a spline fit.

    File format: comma-separated, lines starting with ``#`` and blank lines ignored, one
    header line naming the columns (any order):

    - required ``t_s`` (s, strictly increasing), ``x_m, y_m, z_m`` (m, platform origin in
      B), ``roll_rad, pitch_rad, yaw_rad`` (rad, ``R = Rz(yaw) Ry(pitch) Rx(roll)``);
    - optional ``elevation_rad``, ``azimuth_rad`` (rad); without ``elevation_rad`` the
      ``elevation`` argument is used as in :func:`sinusoid`, without ``azimuth_rad`` it is 0.
      ``azimuth_rad`` is the mount angle A about world +Z, ``A = -(astronomical azimuth)``
      (docs/physics-notes.md section 1), as :func:`to_csv` writes it.

    A mount log: only ``t_s``, ``elevation_rad`` and optionally ``azimuth_rad``, no pose
    columns. The platform then follows the focus-correction look-up table
    (:func:`nsrt_sim.trajectory.focus.focus_position`, orientation at home) with the fitted angles
    and their derivatives.

    Each column is fitted, as a function of time, by a quintic (k = 5) spline: by default the
    interpolating spline with not-a-knot ends (``scipy.interpolate.make_interp_spline``),
    which reproduces the samples and gives C4-continuous derivatives; with ``smoothing`` a
    smoothing quintic spline (``scipy.interpolate.make_splrep``) whose residual RMS is
    ``smoothing = (position m, angle rad)`` (FITPACK meets it to about 1 %); with ``cutoff``
    (Hz) the cubic smoothing spline that acts as the low-pass ``1 / (1 + (f / cutoff)^4)``
    (:mod:`nsrt_sim.trajectory.smoothing`). With either, ``meta["smoothing"]`` reports the method
    and the RMS residual (sample - fit) per column. Unsmoothed, a :class:`NoiseWarning
    <nsrt_sim.trajectory.smoothing.NoiseWarning>` names the columns whose second differences look
    noise-dominated (:func:`nsrt_sim.trajectory.smoothing.noise_share`). Velocities and
    accelerations are the spline's derivatives; angular velocity and acceleration follow
    from the rpy rates.
    Angle columns are unwrapped (``numpy.unwrap``) before fitting, so a +-pi wrap is fine.
    Derivatives are least accurate within a few samples of either end.

    Parameters
    ----------
    params : PlatformParams
    path : CSV file
    t : (M,) s, optional sample times within the file's time span (default: the file's)
    smoothing : (float m, float rad) or None (interpolate)
    elevation : used when the file has no ``elevation_rad`` column
    name : motion name (default the file name)
    cutoff : float, Hz, or None; the smoothing fit's cut-off frequency (not with
        ``smoothing``)

    Raises
    ------
    MotionError
        Naming the file, line and column: missing, duplicate or unknown columns, a
        non-number or non-finite value, non-increasing time, fewer than 6 rows, a motion
        leaving the stroke or the mount limits.
    """
    path = Path(path)
    col, lines, mount_log = _read_checked(path)
    tt = col["t_s"]
    rms_p, rms_a = _check_fit_options(smoothing, cutoff, tt)
    ts = _sample_times(path, t, tt)
    fitter = _Fitter(col, tt, ts, cutoff)
    pose = None if mount_log else _fit_pose(fitter, rms_p, rms_a)
    if params.fixed_mount:
        _check_fixed_mount(path, params, col, lines)
    el, az = _fit_base(path, params, fitter, ts, elevation, rms_a)
    _warn_noisy(path, fitter)
    if mount_log:
        pose = _focus_pose(params, el, az)
    # Checked under a label naming the file (once) and the motion name if one was given.
    label = str(path) if name is None else f"{path} ({name})"
    m = from_rpy(params, ts, *pose, el, label, azimuth=az)
    meta = _csv_meta(path, mount_log, fitter, cutoff, None if smoothing is None else
                     (rms_p, rms_a))
    return Motion(**{k: getattr(m, k) for k in ARRAY_FIELDS}, name=name or path.name,
                  meta=meta)


def _read_checked(path: Path) -> tuple[dict[str, np.ndarray], list[int], bool]:
    """The file's columns (name to values), the 1-based file line of each row and whether it
    is a mount log; the columns and the times checked (:func:`_check_columns`,
    :func:`_check_increasing`)."""
    header, data, lines = _read_csv_table(path)
    mount_log = _check_columns(path, header, data.shape[0])
    col = {c: data[:, header.index(c)] for c in header}
    _check_increasing(path, col["t_s"], lines)
    return col, lines, mount_log


def _fit_pose(fitter: _Fitter, rms_p: float | None, rms_a: float | None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fitted pose columns and their first two derivatives, each (M, 6) (m, rad)."""
    fits = [fitter.fit(c, rms_p if c.endswith("_m") else rms_a) for c in CSV_POSE_COLUMNS[1:]]
    return tuple(np.stack([f[i] for f in fits], -1) for i in range(3))


def _fit_base(path: Path, params: PlatformParams, fitter: _Fitter, ts: np.ndarray,
              elevation: AngleSpec, rms_a: float | None) -> tuple[tuple, tuple | None]:
    """The elevation (fitted from the file's column, else ``elevation`` as in
    :func:`sinusoid`) and the fitted azimuth (None without a column), each as (angle,
    rate, acceleration), rad, rad/s, rad/s^2."""
    if "elevation_rad" in fitter.col:
        if elevation is not None:
            raise MotionError(f"{path}: the file has an elevation_rad column; give no "
                              "elevation argument")
        el = fitter.fit("elevation_rad", rms_a)
    else:
        el = elevation_profile(params, ts, elevation)
    az = fitter.fit("azimuth_rad", rms_a) if "azimuth_rad" in fitter.col else None
    return el, az


def _warn_noisy(path: Path, fitter: _Fitter) -> None:
    """A :class:`NoiseWarning` (at the caller of :func:`from_csv`) naming the columns whose
    interpolated derivatives look noise-dominated."""
    if fitter.noisy:
        warnings.warn(f"{path}: the derivatives look noise-dominated in "
                      f"{', '.join(fitter.noisy)}: the interpolating spline turns noise into "
                      "acceleration; consider a smoothing fit (cutoff=HZ or smoothing=(m, "
                      "rad))", NoiseWarning, stacklevel=3)


def _csv_meta(path: Path, mount_log: bool, fitter: _Fitter, cutoff: float | None,
              rms: tuple[float, float] | None) -> dict[str, Any]:
    """The motion's ``meta``: the file, where the platform comes from and, with a smoothing
    fit (``cutoff`` Hz or the noise RMS ``rms``, m and rad), its method and residuals."""
    meta: dict[str, Any] = {"source_file": str(path),
                            "platform": "focus look-up table" if mount_log else "file"}
    if rms is not None or cutoff is not None:
        meta["smoothing"] = {
            "method": (f"cutoff {cutoff:g} Hz" if cutoff is not None
                       else f"noise RMS {rms[0]:g} m, {rms[1]:g} rad"),
            "residual_rms": dict(fitter.residual)}
    return meta


def _check_columns(path: Path, header: list[str], rows: int) -> bool:
    """Check the header's columns and the number of data rows; True for a mount log."""
    known = CSV_POSE_COLUMNS + CSV_BASE_COLUMNS
    dup = sorted({c for c in header if header.count(c) > 1})
    if dup:
        raise MotionError(f"{path}: duplicate column(s) {dup} in the header")
    unknown = [c for c in header if c not in known]
    if unknown:
        raise MotionError(f"{path}: unknown column(s) {unknown} in the header; "
                          f"known: {list(known)}")
    missing = [c for c in CSV_POSE_COLUMNS if c not in header]
    mount_log = ("t_s" in header and "elevation_rad" in header
                 and not any(c in header for c in CSV_POSE_COLUMNS[1:]))
    if missing and not mount_log:
        raise MotionError(f"{path}: missing column(s) {missing}; the header must name "
                          f"{list(CSV_POSE_COLUMNS)} (optional {list(CSV_BASE_COLUMNS)}), or, "
                          "for a mount log, t_s, elevation_rad[, azimuth_rad] only")
    if rows < CSV_MIN_ROWS:
        raise MotionError(f"{path}: {rows} data rows, need at least {CSV_MIN_ROWS} "
                          "for the quintic spline fit")
    return mount_log


def _check_increasing(path: Path, tt: np.ndarray, lines: list[int]) -> None:
    """The file's times (s) strictly increase, else the line that breaks it."""
    bad = np.flatnonzero(np.diff(tt) <= 0)
    if bad.size:
        k = bad[0] + 1
        raise MotionError(f"{path}: line {lines[k]}, column t_s: time {tt[k]:.9g} s does not "
                          f"increase (previous row {tt[k - 1]:.9g} s)")


def _check_fit_options(smoothing: object, cutoff: object, tt: np.ndarray
                       ) -> tuple[float | None, float | None]:
    """The smoothing fit's noise RMS (position m, angle rad), or (None, None); ``cutoff``
    (Hz) checked against the Nyquist frequency of the file's times ``tt`` (s)."""
    rms_p = rms_a = None
    if smoothing is not None:
        try:
            sm = np.asarray(smoothing, dtype=float)
        except (TypeError, ValueError):
            sm = np.empty(0)
        if sm.shape != (2,) or not np.all(np.isfinite(sm)) or np.any(sm < 0):
            raise MotionError(f"smoothing must be (position RMS m, angle RMS rad) >= 0, "
                              f"got {smoothing!r}")
        rms_p, rms_a = float(sm[0]), float(sm[1])
    if cutoff is not None:
        if smoothing is not None:
            raise MotionError("give smoothing (noise RMS) or cutoff (Hz), not both")
        if not (isinstance(cutoff, int | float) and np.isfinite(cutoff) and cutoff > 0):
            raise MotionError(f"cutoff must be a frequency > 0 Hz, got {cutoff!r}")
        nyquist = 0.5 * (tt.size - 1) / (tt[-1] - tt[0])
        if cutoff >= nyquist:
            raise MotionError(f"cutoff {cutoff:.6g} Hz is not below the file's Nyquist "
                              f"frequency {nyquist:.6g} Hz")
    return rms_p, rms_a


def _sample_times(path: Path, t: np.ndarray | None, tt: np.ndarray) -> np.ndarray:
    """The output times (s): the file's ``tt``, or ``t`` within their span."""
    if t is None:
        return tt
    ts = as_times(t)
    if ts[0] < tt[0] - 1e-12 or ts[-1] > tt[-1] + 1e-12:
        raise MotionError(f"{path}: requested times [{ts[0]:.6g}, {ts[-1]:.6g}] s leave "
                          f"the file's span [{tt[0]:.6g}, {tt[-1]:.6g}] s")
    return ts


class _Fitter:
    """Fits columns of one file at the output times, keeping each column's RMS residual
    (``residual``, m or rad) and the noise-dominated unsmoothed columns (``noisy``)."""

    def __init__(self, col: dict[str, np.ndarray], tt: np.ndarray, ts: np.ndarray,
                 cutoff: float | None):
        self.col, self.tt, self.ts, self.cutoff = col, tt, ts, cutoff
        self.residual: dict[str, float] = {}
        self.noisy: list[str] = []

    def fit(self, c: str, rms: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, rate and acceleration (M,) of column ``c`` (angles unwrapped)."""
        ts = self.ts
        y = self.col[c] if c.endswith("_m") else np.unwrap(self.col[c])
        if np.all(y == y[0]):
            # A constant column is at rest: exactly zero derivatives (a spline's would be
            # round-off, which would make a resting base count as moving).
            z = np.zeros(ts.size)
            self.residual[c] = 0.0
            return np.full(ts.size, y[0]), z, z.copy()
        f = fit_column(self.tt, y, ts, noise_rms=rms, cutoff_hz=self.cutoff)
        self.residual[c] = f.residual_rms
        if f.method == "interpolate":
            sigma, share = noise_share(y)
            if share >= NOISE_WARN_SHARE:
                unit = "m" if c.endswith("_m") else "rad"
                self.noisy.append(f"{c} (noise ~{sigma:.2g} {unit}, {100 * share:.0f} % of "
                                  "its second differences)")
        return f.value, f.rate, f.acc


def _check_fixed_mount(path: Path, params: PlatformParams, col: dict[str, np.ndarray],
                       lines: list[int]) -> None:
    """A fixed mount's file has zero base-angle columns, else the first nonzero line."""
    for c in CSV_BASE_COLUMNS:
        if c in col and np.any(col[c] != 0):
            k = int(np.flatnonzero(col[c] != 0)[0])
            raise MotionError(f"{path}: line {lines[k]}: the file's {c} column is nonzero "
                              f"({col[c][k]:.6g} rad) but parameter set {params.name} "
                              "has a fixed mount")


def _focus_pose(params: PlatformParams, el: tuple[np.ndarray, ...],
                az: tuple[np.ndarray, ...] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A mount log's poses (M, 6) (m, rad: x, y, z, roll, pitch, yaw) and their first and
    second derivatives: the focus look-up table at the fitted angles, orientation at home."""
    p, v, a = focus_position(params, el, az)
    n = p.shape[0]
    z = np.zeros((n, 3))
    pose = np.hstack([p, np.broadcast_to(params.home_rpy, (n, 3))])
    return pose, np.hstack([v, z]), np.hstack([a, z])


def to_csv(motion: Motion, path: str | Path, *, base: bool = True) -> Path:
    """Write the motion's poses as a CSV that :func:`from_csv` reads back.

    Columns ``t_s, x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad`` (rpy from the rotation,
    ``R = Rz Ry Rx``) and, if ``base``, ``elevation_rad, azimuth_rad``; 17 significant
    digits, so the samples round-trip exactly; written atomically
    (:func:`nsrt_sim.outputs.write_csv_table`). Derivatives are not written: from_csv
    refits them. Raises :class:`MotionError` if a pitch is within 1e-6 rad of +-pi/2 (rpy singular).

    Returns the path written.
    """
    from nsrt_sim.kinematics.rotations import matrix_to_rpy

    path = Path(path)
    rpy = matrix_to_rpy(motion.rotation)
    near = np.abs(np.abs(rpy[:, 1]) - np.pi / 2) < 1e-6
    if np.any(near):
        k = int(np.argmax(near))
        raise MotionError(f"{motion.name}: pitch at t = {motion.t[k]:.6g} s is at +-90 deg, "
                          "where roll-pitch-yaw is singular; cannot write it as rpy")
    cols = [motion.t[:, None], motion.position, rpy]
    names = list(CSV_POSE_COLUMNS)
    if base:
        cols += [motion.elevation[:, None], motion.azimuth[:, None]]
        names += list(CSV_BASE_COLUMNS)
    return write_csv_table(path, names, np.hstack(cols))
