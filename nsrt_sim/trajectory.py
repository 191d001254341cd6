"""Trajectories: platform motion relative to the base, and the motion of the base (pure numpy).

A :class:`Motion` holds N time samples with *analytic* first and second derivatives.
Platform pose is relative to the base frame B (``platform2base``): position p (m),
rotation R, velocity v (m/s), angular velocity w (rad/s), accelerations (m/s^2, rad/s^2),
all in base coordinates. The base motion is the elevation E and azimuth A of the mount
(rad) with their rates and accelerations.

Constructors check the motion against the parameter set (leg stroke, mount limits) and
raise :class:`MotionError` naming the time and the leg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import ElevationMount, FixedMount, PlatformParams
from .rotations import rpy_rates_to_angular, rpy_to_matrix


class MotionError(ValueError):
    """A motion is malformed or leaves the stroke or the mount limits."""


@dataclass(frozen=True)
class Motion:
    """Sampled platform and base motion with analytic derivatives.

    Attributes
    ----------
    t : (N,) s, strictly increasing
    position, velocity, acceleration : (N, 3) m, m/s, m/s^2; platform origin in B
    rotation : (N, 3, 3) platform2base
    angular_velocity, angular_acceleration : (N, 3) rad/s, rad/s^2, in B, relative to B
    elevation, elevation_rate, elevation_acc : (N,) rad, rad/s, rad/s^2 (zero: fixed mount)
    azimuth, azimuth_rate, azimuth_acc : (N,) rad, rad/s, rad/s^2
    name : str, a short description
    """

    t: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    acceleration: np.ndarray
    angular_acceleration: np.ndarray
    elevation: np.ndarray
    elevation_rate: np.ndarray
    elevation_acc: np.ndarray
    azimuth: np.ndarray
    azimuth_rate: np.ndarray
    azimuth_acc: np.ndarray
    name: str = "motion"

    def __post_init__(self) -> None:
        t = np.asarray(self.t)
        n = t.shape[0] if t.ndim == 1 else -1
        if n < 1:
            raise MotionError("t must be a non-empty 1-D array of sample times (s)")
        shapes = {"position": (n, 3), "rotation": (n, 3, 3), "velocity": (n, 3),
                  "angular_velocity": (n, 3), "acceleration": (n, 3),
                  "angular_acceleration": (n, 3), "elevation": (n,), "elevation_rate": (n,),
                  "elevation_acc": (n,), "azimuth": (n,), "azimuth_rate": (n,),
                  "azimuth_acc": (n,)}
        for k, shape in shapes.items():
            a = np.array(getattr(self, k), dtype=float)
            if a.shape != shape:
                raise MotionError(f"Motion.{k} must have shape {shape}, got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise MotionError(f"Motion.{k} contains non-finite values")
            a.flags.writeable = False
            object.__setattr__(self, k, a)
        t = np.array(t, dtype=float)
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise MotionError("t must be finite and strictly increasing")
        t.flags.writeable = False
        object.__setattr__(self, "t", t)

    def __len__(self) -> int:
        return self.t.shape[0]

    @property
    def moving_base(self) -> bool:
        """True if the base turns (nonzero elevation/azimuth rate or acceleration)."""
        return bool(np.any(self.elevation_rate) or np.any(self.elevation_acc)
                    or np.any(self.azimuth_rate) or np.any(self.azimuth_acc))

    def select(self, index: np.ndarray | slice) -> Motion:
        """A motion with the samples ``index`` (a slice or index array)."""
        kw = {k: getattr(self, k)[index] for k in _ARRAY_FIELDS}
        return Motion(**kw, name=self.name)


_ARRAY_FIELDS = ("t", "position", "rotation", "velocity", "angular_velocity", "acceleration",
                 "angular_acceleration", "elevation", "elevation_rate", "elevation_acc",
                 "azimuth", "azimuth_rate", "azimuth_acc")


# --------------------------------------------------------------------------- checks

def leg_lengths(params: PlatformParams, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Leg lengths (N, 6) m for poses (N, 3), (N, 3, 3)."""
    d = (position[:, None, :] + np.einsum("nij,kj->nki", rotation, params.platform_joints)
         - params.base_joints[None])
    return np.linalg.norm(d, axis=-1)


def check_motion(params: PlatformParams, motion: Motion) -> Motion:
    """Raise :class:`MotionError` if the motion leaves the stroke or the mount limits.

    Returns the motion unchanged, so constructors can ``return check_motion(...)``.
    """
    t = motion.t
    tol = 1e-9
    lengths = leg_lengths(params, motion.position, motion.rotation)
    lo = lengths < params.leg_length_min - tol
    hi = lengths > params.leg_length_max + tol
    if np.any(lo | hi):
        k, i = np.argwhere(lo | hi)[0]
        lim = params.leg_length_min[i] if lo[k, i] else params.leg_length_max[i]
        raise MotionError(
            f"{motion.name}: leg {i + 1} leaves the stroke at t = {t[k]:.6g} s "
            f"(length {lengths[k, i]:.6g} m, limit {lim:.6g} m)")
    m = params.mount
    if isinstance(m, FixedMount):
        if motion.moving_base or np.any(motion.elevation) or np.any(motion.azimuth):
            raise MotionError(f"{motion.name}: a fixed mount ({params.name}) cannot have "
                              "elevation or azimuth motion")
        return motion
    assert isinstance(m, ElevationMount)
    checks = [
        (motion.elevation < m.elevation_min - tol, "elevation below the minimum",
         motion.elevation, m.elevation_min),
        (motion.elevation > m.elevation_max + tol, "elevation above the maximum",
         motion.elevation, m.elevation_max),
        (np.abs(motion.elevation_rate) > m.elevation_rate_max * (1 + 1e-9),
         "elevation rate above the limit", motion.elevation_rate, m.elevation_rate_max),
        (np.abs(motion.elevation_acc) > m.elevation_acc_max * (1 + 1e-9),
         "elevation acceleration above the limit", motion.elevation_acc, m.elevation_acc_max),
    ]
    for bad, what, val, lim in checks:
        if np.any(bad):
            k = int(np.argmax(bad))
            raise MotionError(f"{motion.name}: {what} at t = {t[k]:.6g} s "
                              f"({np.degrees(val[k]):.6g} deg, limit {np.degrees(lim):.6g} deg; "
                              "rates in deg/s, accelerations in deg/s^2)")
    return motion


# --------------------------------------------------------------------------- helpers

def _as_times(t: np.ndarray) -> np.ndarray:
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if t.ndim != 1 or t.size == 0:
        raise MotionError("t must be a non-empty 1-D array of sample times (s)")
    return t


def _vec6(x: object, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = np.full(6, float(a))
    if a.shape != (6,) or not np.all(np.isfinite(a)):
        raise MotionError(f"{name} must be a scalar or a 6-vector over x, y, z, roll, pitch, "
                          f"yaw, got shape {a.shape}")
    return a


def elevation_profile(
    params: PlatformParams, t: np.ndarray, elevation: float | tuple[float, float, float] | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """E(t), Edot, Eddot (rad, rad/s, rad/s^2) for a constant angle or (mean, amp, freq Hz)."""
    n = t.size
    if isinstance(params.mount, FixedMount):
        if elevation not in (None, 0, 0.0):
            raise MotionError(f"parameter set {params.name} has a fixed mount: "
                              "give no elevation")
        return np.zeros(n), np.zeros(n), np.zeros(n)
    if elevation is None:
        raise MotionError(f"parameter set {params.name} has an elevation mount: "
                          "give an elevation (rad)")
    if np.ndim(elevation) == 0:
        return np.full(n, float(elevation)), np.zeros(n), np.zeros(n)
    e = np.asarray(elevation, dtype=float)
    if e.shape != (3,):
        raise MotionError("elevation must be an angle (rad) or (mean rad, amplitude rad, "
                          "frequency Hz)")
    mean, amp, f = e
    w = 2 * np.pi * f
    return (mean + amp * np.sin(w * t), amp * w * np.cos(w * t),
            -amp * w**2 * np.sin(w * t))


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
    """Build a motion from (N, 6) poses (x, y, z m; roll, pitch, yaw rad) and derivatives."""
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


# --------------------------------------------------------------------------- constructors

def static(params: PlatformParams, t: np.ndarray, elevation: float | None = None,
           pose: np.ndarray | None = None) -> Motion:
    """Platform at rest at ``pose`` (default home) with the dish at a fixed elevation.

    Parameters
    ----------
    params : PlatformParams
    t : (N,) s
    elevation : float, rad; required for an elevation mount, None for a fixed mount
    pose : (6,) x, y, z (m), roll, pitch, yaw (rad, ``R = Rz Ry Rx``); default home
    """
    t = _as_times(t)
    p6 = _home6(params) if pose is None else _vec6(pose, "pose")
    z = np.zeros((t.size, 6))
    return from_rpy(params, t, np.broadcast_to(p6, (t.size, 6)).copy(), z, z,
                    elevation_profile(params, t, elevation), f"static E={elevation}")


def sinusoid(params: PlatformParams, t: np.ndarray, amplitude: np.ndarray,
             frequency: np.ndarray, phase: np.ndarray | float = 0.0,
             elevation: float | tuple[float, float, float] | None = None) -> Motion:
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
    """
    t = _as_times(t)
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
                    "sinusoid")


def default_motion(params: PlatformParams, elevation: float | None = None,
                   duration: float | None = None, sample_rate: float | None = None) -> Motion:
    """The parameter file's ``[default_motion]`` sinusoid (elevation in rad overrides)."""
    spec = params.default_motion
    dur = spec.duration if duration is None else duration
    rate = spec.sample_rate if sample_rate is None else sample_rate
    n = int(round(dur * rate)) + 1
    t = np.linspace(0.0, dur, n)
    el = spec.elevation if elevation is None else elevation
    m = sinusoid(params, t, spec.amplitude, spec.frequency, spec.phase, elevation=el)
    return Motion(**{k: getattr(m, k) for k in _ARRAY_FIELDS}, name="default sinusoid")
