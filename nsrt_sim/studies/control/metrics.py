"""Tracking-error figures of one forward run against its commanded motion
(docs/control-notes.md, "Figures of a run").

Every mean over time is weighted by the trapezoid rule on the sample times (weight of
sample j: half the intervals on either side), so a motion sampled unevenly counts each
second once: ``rms(x) = sqrt(sum_j w_j x_j^2 / sum_j w_j)``. A sample is in saturation when
any leg's motor torque magnitude reaches the ``[motor]`` peak torque; the time in saturation
is the sum of those samples' weights.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from nsrt_sim.kinematics import fk
from nsrt_sim.results import Result
from nsrt_sim.trajectory import Motion

#: The figures of :class:`RunMetrics` that are one number, in the order of the table.
SCALARS = ("rms_vertex_error_um", "max_vertex_error_um", "rms_orientation_error_urad",
           "max_orientation_error_urad", "max_leg_error_um", "peak_motor_torque_nm",
           "rms_motor_torque_nm", "saturation_time_s")


@dataclass(frozen=True)
class RunMetrics:
    """The figures of one run.

    Attributes
    ----------
    rms_vertex_error_um, max_vertex_error_um : um, magnitude of the vertex displacement
        against the commanded pose (RMS over time, largest)
    rms_orientation_error_urad, max_orientation_error_urad : urad, angle of ``R_cmd^T R``
    rms_leg_error_um, max_leg_error_um_per_leg : (6,) um, leg length error per leg
    max_leg_error_um : um, the largest of ``max_leg_error_um_per_leg``
    peak_motor_torque_nm : N m, largest |motor torque| of any leg
    rms_motor_torque_nm : N m, largest per-leg RMS motor torque
    saturation_time_s : s, time with any leg at or above ``peak_torque``
    """

    rms_vertex_error_um: float
    max_vertex_error_um: float
    rms_orientation_error_urad: float
    max_orientation_error_urad: float
    rms_leg_error_um: tuple[float, ...]
    max_leg_error_um_per_leg: tuple[float, ...]
    max_leg_error_um: float
    peak_motor_torque_nm: float
    rms_motor_torque_nm: float
    saturation_time_s: float

    def to_dict(self) -> dict:
        """JSON-ready dict (lists for the per-leg figures)."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


def time_weights(t: np.ndarray) -> np.ndarray:
    """(N,) s, the trapezoid weights of the sample times ``t`` (N,) (module docstring); one
    sample weighs 1 s."""
    t = np.asarray(t, dtype=float)
    if t.size == 1:
        return np.ones(1)
    dt = np.diff(t)
    w = np.zeros(t.size)
    w[:-1] += 0.5 * dt
    w[1:] += 0.5 * dt
    return w


def _rms(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Weighted RMS over the first axis of ``x`` (N, ...) with weights ``w`` (N,)."""
    return np.sqrt(np.tensordot(w, x * x, axes=1) / w.sum())


def vertex_error_um(result: Result, motion: Motion, vertex: np.ndarray) -> np.ndarray:
    """(N, 3) um, vertex displacement of the run against the commanded pose, in B
    (:func:`nsrt_sim.kinematics.fk.pose_error` at ``vertex``, (3,) m in P)."""
    return fk.pose_error(result.extras["platform_position"], result.extras["platform_rotation"],
                         motion.position, motion.rotation, point=vertex).point_um


def orientation_error_urad(result: Result, motion: Motion) -> np.ndarray:
    """(N,) urad, angle of ``R_cmd^T R`` of the run."""
    e = fk.pose_error(result.extras["platform_position"], result.extras["platform_rotation"],
                      motion.position, motion.rotation).orientation_urad
    return np.linalg.norm(e, axis=1)


def run_metrics(result: Result, motion: Motion, vertex: np.ndarray,
                peak_torque: float) -> RunMetrics:
    """The figures of ``result`` (a forward run with a drive train) along ``motion``.

    Parameters
    ----------
    result : Result of :func:`nsrt_sim.driver.simulate` (``extras`` platform_position (N, 3)
        m and platform_rotation (N, 3, 3); ``leg_length_error`` (N, 6) m; ``motor_torque``
        (N, 6) N m)
    motion : the commanded Motion (N samples)
    vertex : (3,) m in P, where the pose error is taken
    peak_torque : N m, the ``[motor]`` peak torque (saturation threshold)
    """
    w = time_weights(motion.t)
    ev = np.linalg.norm(vertex_error_um(result, motion, vertex), axis=1)
    eo = orientation_error_urad(result, motion)
    el = np.abs(result.leg_length_error) * 1e6
    tq = np.abs(result.motor_torque)
    sat = np.any(tq >= peak_torque, axis=1)
    return RunMetrics(
        rms_vertex_error_um=float(_rms(ev, w)), max_vertex_error_um=float(ev.max()),
        rms_orientation_error_urad=float(_rms(eo, w)),
        max_orientation_error_urad=float(eo.max()),
        rms_leg_error_um=tuple(float(x) for x in _rms(el, w)),
        max_leg_error_um_per_leg=tuple(float(x) for x in el.max(axis=0)),
        max_leg_error_um=float(el.max()), peak_motor_torque_nm=float(tq.max()),
        rms_motor_torque_nm=float(_rms(tq, w).max()),
        saturation_time_s=float(w[sat].sum()))
