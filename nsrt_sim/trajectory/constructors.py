"""Trajectory constructors: rest, sinusoids, point-to-point moves, elevation slews.

Every constructor returns a :class:`~.motion.Motion` checked with
:func:`~.motion.check_motion` (see :mod:`nsrt_sim.trajectory` for the conventions).
"""

from __future__ import annotations

import numpy as np

from nsrt_sim.kinematics.rotations import rpy_rates_to_angular, rpy_to_matrix
from nsrt_sim.trajectory.focus import focus_position

from ..params import PlatformParams
from .motion import ARRAY_FIELDS, Motion, MotionError, check_motion

# --------------------------------------------------------------------------- helpers

#: A base angle: a constant (rad) or (mean rad, amplitude rad, frequency Hz).
AngleSpec = float | tuple[float, float, float] | None


def as_times(t: np.ndarray) -> np.ndarray:
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if t.ndim != 1 or t.size == 0:
        raise MotionError("t must be a non-empty 1-D array of sample times (s)")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise MotionError("t must be finite and strictly increasing (s)")
    return t


def _vec6(x: object, name: str) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise MotionError(f"{name} must be a scalar or a 6-vector over x, y, z, roll, pitch, "
                          f"yaw, got {x!r}") from None
    if a.ndim == 0:
        a = np.full(6, float(a))
    if a.shape != (6,) or not np.all(np.isfinite(a)):
        raise MotionError(f"{name} must be a scalar or a finite 6-vector over x, y, z, roll, "
                          f"pitch, yaw, got shape {a.shape}")
    return a


def _angle_profile(t: np.ndarray, spec: AngleSpec, what: str
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Angle, rate, acceleration (rad, rad/s, rad/s^2) of a constant or a sinusoid spec."""
    n = t.size
    if spec is None:
        z = np.zeros(n)
        return z, z.copy(), z.copy()
    try:
        e = np.asarray(spec, dtype=float)
    except (TypeError, ValueError):
        e = np.empty(0)
    if e.ndim == 0 and np.isfinite(e):
        return np.full(n, float(e)), np.zeros(n), np.zeros(n)
    if e.shape != (3,) or not np.all(np.isfinite(e)):
        raise MotionError(f"{what} must be an angle (rad) or (mean rad, amplitude rad, "
                          f"frequency Hz), got {spec!r}")
    mean, amp, f = e
    w = 2 * np.pi * f
    return (mean + amp * np.sin(w * t), amp * w * np.cos(w * t),
            -amp * w**2 * np.sin(w * t))


def _is_zero_spec(spec: AngleSpec) -> bool:
    return spec is None or (np.ndim(spec) == 0 and float(spec) == 0.0)


def elevation_profile(
    params: PlatformParams, t: np.ndarray, elevation: AngleSpec
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """E(t), Edot, Eddot (rad, rad/s, rad/s^2) for a constant angle or (mean, amp, freq Hz).

    The sinusoid form is ``E(t) = mean + amplitude sin(2 pi f t)``. A fixed mount takes
    None (or 0); an elevation mount requires an elevation.
    """
    t = np.asarray(t, dtype=float)
    if params.fixed_mount:
        if not _is_zero_spec(elevation):
            raise MotionError(f"parameter set {params.name} has a fixed mount: "
                              "give no elevation")
        return _angle_profile(t, None, "elevation")
    if elevation is None:
        raise MotionError(f"parameter set {params.name} has an elevation mount: "
                          "give an elevation (rad)")
    return _angle_profile(t, elevation, "elevation")


def azimuth_profile(
    params: PlatformParams, t: np.ndarray, azimuth: AngleSpec
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A(t), Adot, Addot (rad, rad/s, rad/s^2); same forms as :func:`elevation_profile`.

    None means azimuth 0 at rest. A fixed mount accepts only None (or 0).
    """
    t = np.asarray(t, dtype=float)
    if params.fixed_mount and not _is_zero_spec(azimuth):
        raise MotionError(f"parameter set {params.name} has a fixed mount: give no azimuth")
    return _angle_profile(t, azimuth, "azimuth")


def from_rpy(
    params: PlatformParams,
    t: np.ndarray,
    pose: np.ndarray,
    pose_dot: np.ndarray,
    pose_ddot: np.ndarray,
    elevation: tuple[np.ndarray, np.ndarray, np.ndarray],
    name: str,
    azimuth: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    check: bool = True,
) -> Motion:
    """Build a motion from (N, 6) poses (x, y, z m; roll, pitch, yaw rad) and derivatives.

    ``elevation`` and ``azimuth`` are (angle, rate, acceleration) triples of (N,) arrays.
    """
    w, wd = rpy_rates_to_angular(pose[:, 3:], pose_dot[:, 3:], pose_ddot[:, 3:])
    z = np.zeros(t.size)
    az = azimuth if azimuth is not None else (z, z, z)
    m = Motion(t=t, position=pose[:, :3], rotation=rpy_to_matrix(pose[:, 3:]),
               velocity=pose_dot[:, :3], angular_velocity=w, acceleration=pose_ddot[:, :3],
               angular_acceleration=wd, elevation=elevation[0], elevation_rate=elevation[1],
               elevation_acc=elevation[2], azimuth=az[0], azimuth_rate=az[1],
               azimuth_acc=az[2], name=name)
    return check_motion(params, m) if check else m


def _home6(params: PlatformParams) -> np.ndarray:
    return np.concatenate([params.home_position, params.home_rpy])


def renamed(m: Motion, name: str) -> Motion:
    return Motion(**{k: getattr(m, k) for k in ARRAY_FIELDS}, name=name, meta=m.meta)


# --------------------------------------------------------------------------- constructors

def static(params: PlatformParams, t: np.ndarray, elevation: AngleSpec = None,
           pose: np.ndarray | None = None, azimuth: AngleSpec = None) -> Motion:
    """Platform at rest at ``pose`` (default home) with the dish at a fixed elevation.

    Parameters
    ----------
    params : PlatformParams
    t : (N,) s
    elevation : float, rad; required for an elevation mount, None for a fixed mount.
        (mean, amplitude, frequency Hz) is accepted too: the platform then rests relative
        to a pitching base.
    pose : (6,) x, y, z (m), roll, pitch, yaw (rad, ``R = Rz Ry Rx``); default home
    azimuth : float rad or (mean rad, amplitude rad, frequency Hz); None = 0

    Returns
    -------
    Motion
        N samples at ``pose`` with zero platform velocity and acceleration relative to the
        base, the base angles as given (their rates and accelerations are 0 for constants),
        named ``static E=... deg`` (angles in degrees; ``static`` for a fixed mount).

    Raises
    ------
    MotionError
        For an invalid angle spec, an elevation on a fixed mount (or none on an elevation
        mount), or a pose leaving the stroke or the mount limits.
    """
    t = as_times(t)
    p6 = _home6(params) if pose is None else _vec6(pose, "pose")
    z = np.zeros((t.size, 6))
    el = elevation_profile(params, t, elevation)
    az = azimuth_profile(params, t, azimuth)  # both validate their specs before the name
    return from_rpy(params, t, np.broadcast_to(p6, (t.size, 6)).copy(), z, z, el,
                    _static_name(elevation, azimuth), azimuth=az)


def _angle_label(spec: AngleSpec) -> str:
    """A base-angle spec in degrees: ``45 deg`` or ``45 deg + 5 deg sin(2 pi 0.1 Hz t)``."""
    e = np.asarray(spec, dtype=float)
    if e.ndim == 0:
        return f"{np.degrees(float(e)):.6g} deg"
    mean, amp, f = e
    return (f"{np.degrees(mean):.6g} deg + {np.degrees(amp):.6g} deg "
            f"sin(2 pi {f:.6g} Hz t)")


def _static_name(elevation: AngleSpec, azimuth: AngleSpec) -> str:
    """``static``, ``static E=45 deg``, ``static E=45 deg, A=10 deg`` (degrees)."""
    parts = [f"{k}={_angle_label(v)}" for k, v in (("E", elevation), ("A", azimuth))
             if v is not None]
    return "static" + (" " + ", ".join(parts) if parts else "")


def sinusoid(params: PlatformParams, t: np.ndarray, amplitude: np.ndarray,
             frequency: np.ndarray, phase: np.ndarray | float = 0.0,
             elevation: AngleSpec = None, azimuth: AngleSpec = None) -> Motion:
    """Multi-axis sinusoid about home: ``pose(t) = home + amplitude sin(2 pi f t + phase)``.

    Parameters
    ----------
    params : PlatformParams
    t : (N,) s
    amplitude : (6,) over x, y, z (m) and roll, pitch, yaw (rad); the orientation is
        ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (rotations about the fixed base x, y, z axes)
    frequency : (6,) Hz
    phase : (6,) or scalar, rad
    elevation : rad, or (mean rad, amplitude rad, frequency Hz) for
        ``E(t) = mean + amplitude sin(2 pi f t)``; None for a fixed mount
    azimuth : same forms as ``elevation``; None = 0 (the default, backwards compatible)
    """
    t = as_times(t)
    amp, f, ph = (_vec6(amplitude, "amplitude"), _vec6(frequency, "frequency"),
                  _vec6(phase, "phase"))
    if np.any(f < 0):
        raise MotionError("frequency must be >= 0 Hz")
    w = 2 * np.pi * f
    arg = np.outer(t, w) + ph
    pose = _home6(params) + amp * np.sin(arg)
    pose_d = amp * w * np.cos(arg)
    pose_dd = -amp * w**2 * np.sin(arg)
    return from_rpy(params, t, pose, pose_d, pose_dd, elevation_profile(params, t, elevation),
                    "sinusoid", azimuth=azimuth_profile(params, t, azimuth))


def default_motion(params: PlatformParams, elevation: float | None = None,
                   duration: float | None = None, sample_rate: float | None = None) -> Motion:
    """The parameter file's ``[default_motion]`` sinusoid, named ``default sinusoid``.

    Parameters
    ----------
    params : PlatformParams
    elevation : float, rad; overrides the file's ``elevation_deg`` (elevation mounts only)
    duration : float, s; default the file's ``duration``
    sample_rate : float, Hz; default the file's ``sample_rate``. The samples are
        ``linspace(0, duration, round(duration sample_rate) + 1)`` (s): the spacing is
        ``1 / sample_rate`` when ``duration sample_rate`` is an integer.

    Returns
    -------
    Motion
        ``pose(t) = home + amplitude sin(2 pi f t + phase)`` (see :func:`sinusoid`) with the
        dish at a constant elevation (rad) and azimuth 0.
    """
    spec = params.default_motion
    dur = spec.duration if duration is None else duration
    rate = spec.sample_rate if sample_rate is None else sample_rate
    if not (dur > 0 and rate > 0):
        raise MotionError(f"duration ({dur} s) and sample_rate ({rate} Hz) must be > 0")
    n = int(round(dur * rate)) + 1
    t = np.linspace(0.0, dur, n)
    el = spec.elevation if elevation is None else elevation
    m = sinusoid(params, t, spec.amplitude, spec.frequency, spec.phase, elevation=el)
    return renamed(m, "default sinusoid")


def min_jerk_profile(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and ds/dtau, d2s/dtau2.

    ``tau`` is clipped to [0, 1], so the blend holds (s = 0 or 1, zero derivatives) outside.
    """
    u = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    s = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * u**2 * (1.0 - u) ** 2
    dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)
    return s, ds, dds


def min_jerk(params: PlatformParams, t: np.ndarray, start: np.ndarray, end: np.ndarray,
             t0: float | None = None, t1: float | None = None, elevation: AngleSpec = None,
             azimuth: AngleSpec = None) -> Motion:
    """Minimum-jerk point-to-point motion between two platform poses.

    Position ``p0 + (p1 - p0) s(tau)`` and orientation ``R0 Exp(s(tau) phi)`` with
    ``phi = rotvec(R0^T R1)`` (rotation vector in platform coordinates at the start, the
    shorter way round), ``tau = (t - t0) / (t1 - t0)``, ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``.
    Hence ``w = R0 phi sdot`` and ``wdot = R0 phi sddot`` (base coordinates): the platform
    turns about one fixed axis. The pose holds at ``start`` before t0 and at ``end`` after t1.

    Parameters
    ----------
    params : PlatformParams
    t : (N,) s, sample times
    start, end : (6,) poses x, y, z (m), roll, pitch, yaw (rad, ``R = Rz Ry Rx``), or
        ``(p, R)`` pairs: position (3,) m and rotation matrix (3, 3) platform2base
    t0, t1 : float, s; start and end of the move (defaults ``t[0]``, ``t[-1]``), t1 > t0
    elevation, azimuth : as for :func:`sinusoid`

    Returns
    -------
    Motion
    """
    from nsrt_sim.kinematics.rotations import matrix_to_rotvec, rotvec_to_matrix

    t = as_times(t)
    p0, R0 = _pose_pR(start, "start")
    p1, R1 = _pose_pR(end, "end")
    if t0 is None and t1 is None and t.size == 1:
        raise MotionError(f"min_jerk: t has a single sample ({t[0]:.6g} s), so the move's "
                          "start and end (default t[0] and t[-1]) coincide: pass t0 and t1 "
                          "(s, t1 > t0), or sample times spanning the move")
    src0 = "" if t0 is None else " (given)"
    src1 = "" if t1 is None else " (given)"
    t0 = float(t[0]) if t0 is None else float(t0)
    t1 = float(t[-1]) if t1 is None else float(t1)
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
        src0 = src0 or " (default t[0])"
        src1 = src1 or " (default t[-1])"
        raise MotionError(f"min_jerk needs t1 > t0, got t0 = {t0:.6g} s{src0}, "
                          f"t1 = {t1:.6g} s{src1}")
    T = t1 - t0
    s, ds, dds = min_jerk_profile((t - t0) / T)
    sd, sdd = ds / T, dds / T**2
    dp = p1 - p0
    phi = matrix_to_rotvec(R0.T @ R1)
    axis_b = R0 @ phi  # the fixed rotation axis (times angle) in base coordinates
    m = Motion(
        t=t,
        position=p0 + np.outer(s, dp),
        rotation=R0 @ rotvec_to_matrix(np.outer(s, phi)),
        velocity=np.outer(sd, dp),
        angular_velocity=np.outer(sd, axis_b),
        acceleration=np.outer(sdd, dp),
        angular_acceleration=np.outer(sdd, axis_b),
        **_base_fields(params, t, elevation, azimuth),
        name="min_jerk",
    )
    return check_motion(params, m)


def _pose_pR(x: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    """A pose as (position (3,) m, rotation (3, 3)) from a 6-vector or a (p, R) pair."""
    if isinstance(x, tuple | list) and len(x) == 2:
        try:
            p, R = np.asarray(x[0], dtype=float), np.asarray(x[1], dtype=float)
        except (TypeError, ValueError):
            p = R = np.empty(0)
        if p.shape != (3,) or R.shape != (3, 3) or not (np.all(np.isfinite(p))
                                                       and np.all(np.isfinite(R))):
            raise MotionError(f"{name} as (p, R) needs a finite (3,) position and (3, 3) "
                              f"rotation, got shapes {p.shape}, {R.shape}")
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
            raise MotionError(f"{name}: R is not a rotation matrix")
        return p, R
    q = _vec6(x, name)
    return q[:3], rpy_to_matrix(q[3:])


def _base_fields(params: PlatformParams, t: np.ndarray, elevation: AngleSpec,
                 azimuth: AngleSpec) -> dict[str, np.ndarray]:
    e, ed, edd = elevation_profile(params, t, elevation)
    a, ad, add = azimuth_profile(params, t, azimuth)
    return dict(elevation=e, elevation_rate=ed, elevation_acc=edd, azimuth=a,
                azimuth_rate=ad, azimuth_acc=add)


def trapezoid_profile(t: np.ndarray, x0: float, x1: float, rate: float, acc: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Rest-to-rest trapezoidal rate profile from x0 at t = 0 to x1 (triangular if short).

    Accelerates at ``acc`` to ``rate``, cruises, decelerates at ``acc``; when
    ``|x1 - x0| < rate^2 / acc`` the rate is never reached and the profile is triangular
    (peak rate ``sqrt(acc |x1 - x0|)``). Holds x0 before 0 and x1 after the end.
    The acceleration jumps at the corners (:func:`trapezoid_corners`); exactly at a corner
    time it takes its value *after* the corner (right-continuous), the value that acts
    over the following time step.

    Returns
    -------
    x, xdot, xddot : (N,) arrays, units of x, x/s, x/s^2
    duration : float, s
    """
    t = np.asarray(t, dtype=float)
    dist = abs(x1 - x0)
    sgn = 1.0 if x1 >= x0 else -1.0
    if dist >= rate**2 / acc:
        ta, vp = rate / acc, rate
        tc = dist / rate - ta
    else:
        ta = np.sqrt(dist / acc)
        vp, tc = acc * ta, 0.0
    T = 2.0 * ta + tc
    u = T - t  # time left
    acc_phase = (t >= 0) & (t < ta)
    cruise = (t >= ta) & (t < ta + tc)
    dec = (t >= ta + tc) & (t < T)
    after = t >= T
    x = np.full(t.shape, float(x0))
    xd = np.zeros(t.shape)
    xdd = np.zeros(t.shape)
    x[acc_phase] = x0 + sgn * 0.5 * acc * t[acc_phase] ** 2
    xd[acc_phase] = sgn * acc * t[acc_phase]
    xdd[acc_phase] = sgn * acc
    x[cruise] = x0 + sgn * (0.5 * acc * ta**2 + vp * (t[cruise] - ta))
    xd[cruise] = sgn * vp
    x[dec] = x1 - sgn * 0.5 * acc * u[dec] ** 2
    xd[dec] = sgn * acc * u[dec]
    xdd[dec] = -sgn * acc
    x[after] = x1
    return x, xd, xdd, float(T)


def trapezoid_corners(x0: float, x1: float, rate: float, acc: float) -> np.ndarray:
    """Times (s, from the start) where the acceleration of :func:`trapezoid_profile` jumps.

    Start, end of acceleration, start of deceleration and end: ``(0, ta, ta + tc, T)``
    with ``ta`` the acceleration time and ``tc`` the cruise time; a triangular profile
    (``tc = 0``) has three, a zero-length move one (0).

    Returns
    -------
    (K,) s, strictly increasing, K in 1..4
    """
    dist = abs(x1 - x0)
    if dist == 0:
        return np.zeros(1)
    if dist >= rate**2 / acc:
        ta = rate / acc
        tc = dist / rate - ta
    else:
        ta, tc = float(np.sqrt(dist / acc)), 0.0
    c = [0.0, ta] + ([ta + tc] if tc > 0 else []) + [2.0 * ta + tc]
    return np.array(c, dtype=float)


def refined_grid(corners: np.ndarray, duration: float, step: float, fine_step: float,
                 window: float) -> np.ndarray:
    """Sample times 0..duration: every ``step``, and every ``fine_step`` within ``window``.

    All times are integer multiples of ``fine_step`` (to 1e-9 relative; ``step``, the
    corners and ``duration`` must be, else :class:`MotionError`), so a simulation timestep
    of ``fine_step`` divides every interval; the corners are sample times exactly (their
    given values, not a lattice rounding of them). Samples lie every ``fine_step`` within
    ``window`` s on both sides of each corner, every ``step`` (from 0) elsewhere.

    Parameters
    ----------
    corners : (K,) s, within [0, duration]
    duration, step, fine_step, window : float, s; step >= fine_step > 0, window >= 0

    Returns
    -------
    (N,) s, strictly increasing, from 0 to ``duration``
    """
    if not (np.isfinite(fine_step) and fine_step > 0 and np.isfinite(step)
            and step >= fine_step and np.isfinite(window) and window >= 0):
        raise MotionError(f"refined grid needs step ({step} s) >= fine step ({fine_step} s)"
                          f" > 0 and window ({window} s) >= 0")

    def units(x: float, what: str) -> int:
        k = round(x / fine_step)
        if abs(k * fine_step - x) > 1e-9 * max(fine_step, abs(x)):
            raise MotionError(f"refined grid: {what} ({x:.12g} s) is not an integer multiple "
                              f"of the fine step {fine_step:.6g} s")
        return int(k)

    n_end = units(duration, "duration")
    k_step = units(step, "the sample interval")
    c = np.asarray(corners, dtype=float)
    k_c = np.array([units(x, f"corner time {x:.12g} s") for x in c], dtype=np.int64)
    w = int(np.floor(window / fine_step + 1e-9))
    idx = [np.arange(0, n_end + 1, k_step), np.array([n_end])]
    idx += [np.arange(max(k - w, 0), min(k + w, n_end) + 1) for k in k_c]
    lattice = np.unique(np.concatenate(idx))
    t = lattice * fine_step
    # The corners themselves, as given: the profile's branch at a corner must not depend
    # on the round-off of k * fine_step.
    t[np.searchsorted(lattice, k_c)] = c
    t[-1] = duration
    return t


def _lattice_grid(duration: float, sample_rate: float) -> np.ndarray:
    """Times ``k / sample_rate`` (s), k = 0 .. ceil(duration sample_rate): every interval
    exactly one sample period; the last time is ``duration`` itself if that is on the
    lattice (to 1e-9 relative), else the next lattice time after it."""
    x = duration * sample_rate
    k_end = round(x)
    on_lattice = abs(k_end - x) <= 1e-9 * max(1.0, x)
    if not on_lattice:
        k_end = int(np.ceil(x))
    tau = np.arange(k_end + 1) / sample_rate
    if on_lattice:
        tau[-1] = duration  # exactly the end of the profile: the rest branch, E = e_end
    return tau


def on_table(params: PlatformParams, t: np.ndarray, elevation: tuple, azimuth: tuple,
             name: str, meta: dict | None = None) -> Motion:
    """The (unchecked) motion of the platform on the focus-correction look-up table at
    home orientation while the mount moves.

    Parameters
    ----------
    params : PlatformParams
    t : (N,) s
    elevation, azimuth : (angle, rate, acceleration), each (N,), rad, rad/s, rad/s^2
    name : str
    meta : dict, optional, the motion's ``meta``
    """
    pos, vel, acc = focus_position(params, elevation, azimuth)
    n = t.size
    zeros = np.zeros((n, 3))
    (E, Ed, Edd), (A, Ad, Add) = elevation, azimuth
    return Motion(t=t, position=pos, rotation=np.broadcast_to(params.home_rotation, (n, 3, 3)),
                  velocity=vel, angular_velocity=zeros, acceleration=acc,
                  angular_acceleration=zeros, elevation=E, elevation_rate=Ed,
                  elevation_acc=Edd, azimuth=A, azimuth_rate=Ad, azimuth_acc=Add, name=name,
                  **({} if meta is None else {"meta": meta}))


def _check_slew(params: PlatformParams, e_start: float, e_end: float, rate: float | None,
                acc: float | None) -> tuple[float, float, float, float]:
    """The slew's (e_start, e_end, rate, acc) as floats, the mount's maxima by default;
    :class:`MotionError` for a fixed mount, non-positive rates or non-finite angles."""
    m = params.mount
    if params.fixed_mount:
        raise MotionError(f"slew: parameter set {params.name} has a fixed mount; an "
                          "elevation slew needs an elevation mount")
    rate = m.elevation_rate_max if rate is None else float(rate)
    acc = m.elevation_acc_max if acc is None else float(acc)
    if not (np.isfinite(rate) and rate > 0 and np.isfinite(acc) and acc > 0):
        raise MotionError(f"slew: rate ({rate} rad/s) and acc ({acc} rad/s^2) must be > 0")
    e0, e1 = float(e_start), float(e_end)
    if not (np.isfinite(e0) and np.isfinite(e1)):
        raise MotionError("slew: e_start and e_end must be finite (rad)")
    return e0, e1, rate, acc


def _slew_tau(params: PlatformParams, profile: tuple[float, float, float, float],
              sample_rate: float | None, refine_corners: float | None,
              refine_window: float) -> np.ndarray:
    """The slew's default sample times since its start (s): the lattice of the sample rate
    (:func:`_lattice_grid`) or, with ``refine_corners``, the refined grid
    (:func:`refined_grid`); ``profile`` is (e_start, e_end, rate, acc)."""
    sr = params.default_motion.sample_rate if sample_rate is None else float(sample_rate)
    if not sr > 0:
        raise MotionError(f"slew: sample_rate must be > 0 Hz, got {sr}")
    T = trapezoid_profile(np.zeros(1), *profile)[3]
    if refine_corners is None:
        return _lattice_grid(T, sr)
    try:
        return refined_grid(trapezoid_corners(*profile), T, 1.0 / sr, float(refine_corners),
                            float(refine_window))
    except MotionError as e:
        raise MotionError(f"slew: {e}") from None


def _corner_means(Edd: np.ndarray, tau: np.ndarray, profile: tuple[float, float, float, float],
                  step: float) -> None:
    """Set ``Edd`` at the corner samples after the first to the mean of the accelerations
    before and after the corner, in place: the average over a step centred on the sample,
    which is what a leapfrog-type integrator (velocities at half steps) realises there; the
    first sample keeps the value after the start, since the motion starts there."""
    corners = trapezoid_corners(*profile)[1:]
    k = np.searchsorted(tau, corners)
    half = 0.5 * step  # the pieces are >= one step long
    left = trapezoid_profile(corners - half, *profile)[2]
    right = trapezoid_profile(corners + half, *profile)[2]
    Edd[k] = 0.5 * (left + right)


def slew(params: PlatformParams, e_start: float, e_end: float, *, rate: float | None = None,
         acc: float | None = None, sample_rate: float | None = None,
         t: np.ndarray | None = None, t0: float = 0.0, azimuth: float | None = None,
         refine_corners: float | None = None, refine_window: float = 0.05) -> Motion:
    """Elevation slew with a trapezoidal rate profile; the platform follows focus correction.

    The elevation goes rest-to-rest from ``e_start`` at ``t0`` to ``e_end`` (see
    :func:`trapezoid_profile`; triangular if too short to reach ``rate``), E, Edot, Eddot
    analytic and piecewise. The platform position is the focus-correction curve
    ``p(E) = home + focus_sin sin E + focus_cos cos E`` (``params.focus_sin/focus_cos``; plus
    the table's optional polynomial and azimuth terms, :mod:`nsrt_sim.trajectory.focus`) with
    ``v = p'(E) Edot`` and ``a = p'(E) Eddot + p''(E) Edot^2``; orientation at home.

    Parameters
    ----------
    params : PlatformParams, with an elevation mount
    e_start, e_end : float, rad
    rate, acc : float, rad/s and rad/s^2; default the mount's maxima (larger values are
        rejected by :func:`check_motion`)
    sample_rate : float, Hz, for the default samples ``t0 + k / sample_rate``, k = 0 .. K,
        every interval exactly ``1 / sample_rate`` (so a forward-simulation timestep that
        divides the sample period divides every interval). The slew's duration T is a
        sample if it is on this lattice (to 1e-9 relative); otherwise the samples run on to
        the next lattice time ``K / sample_rate = ceil(T sample_rate) / sample_rate`` and
        the samples after ``t0 + T`` hold the end pose: the dish rests at ``e_end``, the
        platform at ``p(e_end)``, all rates and accelerations exactly 0. The last sample is
        always at rest at ``e_end``. Default the parameter set's default-motion sample rate
    t : (N,) s, explicit sample times instead (the elevation holds outside the slew)
    t0 : float, s, start of the slew
    azimuth : float, rad, constant azimuth (None = 0)
    refine_corners : float, s, or None (default: uniform samples). With a step ``dt``, the
        default samples include the corners of the rate profile (:func:`trapezoid_corners`)
        exactly and lie every ``dt`` within ``refine_window`` of each corner, every
        ``1 / sample_rate`` elsewhere, all at integer multiples of ``dt`` from ``t0``
        (:func:`refined_grid`): a forward simulation at timestep ``dt`` then gets the
        feed-forward step at the corners at its knots. The last sample is ``t0 + T``
        exactly (T is a corner), so the last interval may be shorter than the sample
        period (it is a multiple of ``dt``). Needs the corner offsets and the sample
        interval to be multiples of ``dt``; not with ``t``.
    refine_window : float, s, half-width of the refined windows (default 0.05 s)

    At a corner sample the elevation acceleration is its value after the corner (see
    :func:`trapezoid_profile`), except with ``refine_corners``: there the corner samples
    after the first take the mean of the values before and after the corner (what a
    leapfrog-type integrator, whose velocities live at half steps, applies over the step
    centred on the sample), and the first sample the value after the start.

    Raises
    ------
    MotionError
        For a fixed mount, non-positive rate/acc, or a slew outside the mount limits; a
        refinement step that does not divide the corner times or the sample interval.
    """
    profile = _check_slew(params, e_start, e_end, rate, acc)
    if refine_corners is not None and t is not None:
        raise MotionError("slew: give either t or refine_corners, not both")
    tau = None  # time since t0, when the samples are made here
    if t is None:
        tau = _slew_tau(params, profile, sample_rate, refine_corners, refine_window)
        t = t0 + tau
    t = as_times(t)
    E, Ed, Edd, _ = trapezoid_profile(t - t0 if tau is None else tau, *profile)
    if refine_corners is not None:
        _corner_means(Edd, tau, profile, float(refine_corners))
    if azimuth is not None and np.ndim(azimuth) != 0:
        raise MotionError("slew: azimuth must be a constant angle (rad)")
    e0, e1 = profile[:2]
    mo = on_table(params, t, (E, Ed, Edd), _angle_profile(t, azimuth, "azimuth"),
                  f"slew {np.degrees(e0):.6g}->{np.degrees(e1):.6g} deg")
    return check_motion(params, mo)
