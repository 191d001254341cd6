"""Control tables of the forward simulation: time grid, interpolants, MuJoCo ctrl rows.

Between the motion's samples the setpoints are cubic Hermite interpolants of the sampled
leg lengths and rates (exact, from the inverse) and of E, A and their rates, the
feed-forward a not-a-knot cubic spline of the sampled forces; each integrator gets them
where it evaluates the servo terms (:data:`TIMING`; :mod:`.forward` explains why).
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.interpolate import CubicSpline

from ..results import Result
from ..trajectory import Motion
from .errors import SimulationOptionError

#: Where each integrator evaluates the servo terms within a step [t, t + h], in steps:
#: (position setpoint, velocity setpoint, feed-forward, state velocity). The single-step
#: integrators are semi-implicit Euler (leapfrog): their velocities are those of mid-step,
#: v_k ~ v(t_k - h/2), accelerations are taken at t_k; "discrete" evaluates the servo's
#: position and velocity feedback at the end of the step, "implicitfast"/"implicit" the
#: velocity feedback only; RK4 holds ctrl constant over its stages (mid-step is its
#: second-order choice) and integrates velocities at the sample times.
TIMING = {
    "discrete": (1.0, 0.5, 0.0, -0.5),
    "implicitfast": (0.0, 0.5, 0.0, -0.5),
    "implicit": (0.0, 0.5, 0.0, -0.5),
    "euler": (0.0, -0.5, 0.0, -0.5),
    "rk4": (0.5, 0.5, 0.5, 0.0),
}


def step_grid(t: np.ndarray, timestep: float) -> np.ndarray:
    """Number of steps per sample interval, (N-1,) int; the timestep must divide each.

    Raises
    ------
    SimulationOptionError
        If an interval is not a whole number of timesteps (to 1e-9 relative).
    """
    dt = np.diff(t)
    n = np.rint(dt / timestep).astype(int)
    bad = (n < 1) | (np.abs(n * timestep - dt) > 1e-9 * dt)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SimulationOptionError(
            f"timestep {timestep:.6g} s does not divide the sample interval "
            f"[{t[k]:.6g}, {t[k + 1]:.6g}] s ({dt[k]:.6g} s): choose a timestep that divides "
            "every interval of the motion")
    return n


def hermite(t: np.ndarray, y: np.ndarray, ydot: np.ndarray,
            tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite interpolant of samples and their derivatives, and its derivative.

    Parameters
    ----------
    t : (N,) s, increasing
    y, ydot : (N, k) values and time derivatives at ``t``
    tau : (K,) s, evaluation times within [t[0], t[-1]]

    Returns
    -------
    value, rate : (K, k)
    """
    return _hermite(t, y, ydot, tau, False), _hermite(t, y, ydot, tau, True)


def _hermite(t: np.ndarray, y: np.ndarray, ydot: np.ndarray, tau: np.ndarray,
             rate: bool) -> np.ndarray:
    """The value (``rate`` False) or the rate of :func:`hermite`, (K, k): each costs only
    its own terms."""
    if t.size == 1:
        return np.broadcast_to((ydot if rate else y)[0], (tau.size,) + y.shape[1:]).copy()
    k = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, t.size - 2)
    h = (t[k + 1] - t[k])[:, None]
    s = (tau - t[k])[:, None] / h
    y0, y1, d0, d1 = y[k], y[k + 1], ydot[k] * h, ydot[k + 1] * h
    s2 = s * s
    if rate:
        return ((6 * s2 - 6 * s) * (y0 - y1) + (3 * s2 - 4 * s + 1) * d0
                + (3 * s2 - 2 * s) * d1) / h
    s3 = s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * d0 + (3 * s2 - 2 * s3) * y1
            + (s3 - s2) * d1)


def spline(t: np.ndarray, y: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Not-a-knot cubic spline of (N, k) samples at ``tau`` (K,) -> (K, k)."""
    if t.size == 1:
        return np.broadcast_to(y[0], (tau.size,) + y.shape[1:]).copy()
    if t.size == 2:
        return y[0] + (tau - t[0])[:, None] / (t[1] - t[0]) * (y[1] - y[0])
    return CubicSpline(t, y, axis=0)(tau)


def step_times(t: np.ndarray, nsub: np.ndarray,
               timestep: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step starts and lengths on the sample grid, one step beyond the last sample.

    Parameters
    ----------
    t : (N,) s, sample times; nsub : (N-1,) steps per interval (:func:`step_grid`)
    timestep : s, the step after the last sample (when N = 1)

    Returns
    -------
    first : (N,) int, step index at which sample j starts (sample j is the state after
        step first[j])
    h : (S + 1,) s, step lengths (S = first[-1] steps, then one beyond the last sample)
    tau : (S + 1,) s, step start times
    """
    first = np.concatenate([[0], np.cumsum(nsub)]).astype(int)
    nstep = int(first[-1])
    h = np.repeat(np.diff(t) / np.maximum(nsub, 1), nsub)
    h = np.append(h, h[-1] if h.size else timestep)
    tau = np.append(np.repeat(t[:-1], nsub)
                    + (np.arange(nstep) - np.repeat(first[:-1], nsub)) * h[:-1], t[-1])
    return first, h, tau


def references(motion: Motion, inv: Result, fixed: bool, t_pos: np.ndarray,
                t_vel: np.ndarray, t_ff: np.ndarray,
                rotor_qpos: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position and velocity setpoints and feed-forward (K, na) at their own times (K,).

    Legs: leg length (m), rate and force; with a drive train (``rotor_qpos``: the rotor
    hinges' qpos addresses in ``inv.extras["qpos"]``) the motor angle (rad), motor speed and
    the exact feed-forward motor torque (N m) instead.
    """
    t = motion.t
    if rotor_qpos is None:
        value, rate, force = inv.leg_length, inv.leg_rate, inv.actuator_force
    else:
        value, rate, force = inv.extras["qpos"][:, rotor_qpos], inv.motor_speed, inv.motor_torque
    if not fixed:  # the mount drives' columns after the legs' (one interpolation of each)
        value = np.concatenate([value, np.stack([motion.elevation, motion.azimuth], -1)], -1)
        rate = np.concatenate([rate, np.stack([motion.elevation_rate, motion.azimuth_rate],
                                              -1)], -1)
        force = np.concatenate([force, inv.drive_torque], -1)
    return (_hermite(t, value, rate, t_pos, False), _hermite(t, value, rate, t_vel, True),
            spline(t, force, t_ff))


def ctrl_table(m: mujoco.MjModel, pos: np.ndarray, vel: np.ndarray,
                ff: np.ndarray) -> np.ndarray:
    """(K, na) setpoints -> (K, m.nu) MuJoCo ctrl rows (per actuator: pos, vel, ff)."""
    ctrl = np.empty((pos.shape[0], m.nu))  # m.nu counts controls, m.nactuator actuators
    for a in range(m.nactuator):
        adr = int(m.actuator_ctrladr[a])
        ctrl[:, adr] = pos[:, a]
        ctrl[:, adr + 1] = vel[:, a]
        ctrl[:, adr + 2] = ff[:, a]
    return ctrl
