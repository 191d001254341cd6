"""The forward simulation's initial state: the closures' settled deflection, and stability.

The exact inverse assembles rigid closures; the forward model's closures are soft (MuJoCo
solref/solimp), and under load they hold a small deflection: the regulariser
``R = (1 - d)/d A_ii`` of each closure row needs a residual ``r`` whose Baumgarte spring
``k r`` supplies ``R f`` (``f``: the closure force), ~``(1 - d) (2 h)^2 f / m`` (m: the
lightest body at the joint), plus the ``Jdot qvel`` term the soft rows leave to the spring.
Started from the rigid state, the closures spring to that deflection: on a 2000 kg
platform 200 N of actuator force at t0, decaying over ~100 ms (the servo's time scale).

:func:`settled_start` removes that transient by starting in the state the discrete
dynamics themselves hold along the motion. With ``x_j`` the exact state of sample j
(positions, and velocities shifted to the integrator's velocity time) and ``Phi_j`` the
model's steps from sample j to j + 1 (the same MuJoCo steps and ctrl rows as the run), the
settled offset ``delta`` (2 nv, tangent space) solves::

    Phi_0(x_0 + delta) = x_1 + delta + drift

where ``drift`` is the offset's own change over the interval, ``delta_1 - delta_0`` from
the same equation solved with zero drift at samples 0 and 1 (the offset follows the load,
which changes on the motion's time scale). Newton's method with the Jacobian
``A^n - I`` (``A``: MuJoCo's finite-difference one-step transition matrix at x_0, n the
steps of the interval) converges in two or three iterations: the offsets are ~1e-7 m, where
the dynamics are linear. The state found holds the closures' deflection, the servo's
steady tracking error and the integrator's own O(h^2) offsets; all of them stay in place
during the run instead of ringing from the first sample.

The spectral radius of ``A`` is the stability test of the combination of gains, timestep,
integrator and closure softness on this platform: above 1 the run would diverge, and
:func:`settled_start` raises :class:`SimulationError` naming the part of the model whose
mode grows and the settings that change it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..results import Result
from .errors import SimulationError
from .forward_model import MAX_TIMESTEP_DIVISOR
from .index import ModelIndex

#: Relative step of the finite-difference transition matrix (``mjd_transitionFD``).
TRANSITION_EPS = 1e-7
#: Newton iterations of the fixed point, at most; it stops when the step residual is below
#: SETTLE_TOLERANCE (m, rad, m/s, rad/s): measured convergence 2e-5 -> 5e-9 -> 2e-12, then
#: the constraint solver's round-off floor ~2e-13; 1e-11 m/s of velocity is < 1e-5 N of
#: servo damping force at the default gains.
SETTLE_ITERATIONS = 8
SETTLE_TOLERANCE = 1e-11
#: A one-step amplification above this is an instability (the finite-difference transition
#: matrix is accurate to ~1e-7; a stable model has ~0.95 at the default gains).
MAX_SPECTRAL_RADIUS = 1.0 + 1e-6


@dataclass(frozen=True)
class StartState:
    """The settled initial state of a forward run.

    Attributes
    ----------
    qpos : (nq,) generalised positions; qvel : (nv,) the integrator's velocity state
    spectral_radius : largest |eigenvalue| of the one-step transition matrix at t0
    platform_offset : (2,) m, rad; platform position and orientation of the settled state
        against the motion's (the deflection the run starts in)
    iterations : Newton iterations used
    """

    qpos: np.ndarray
    qvel: np.ndarray
    spectral_radius: float
    platform_offset: np.ndarray
    iterations: int


def settled_start(m: mujoco.MjModel, ix: ModelIndex, inv: Result, ctrl: np.ndarray,
                  first: np.ndarray, v_at: float, t: np.ndarray, sample: int = 0
                  ) -> StartState:
    """The state the soft closures hold at sample ``sample`` of the motion.

    Parameters
    ----------
    m : the forward model with its servo gains set
    ix : its index (:func:`.index.model_index`)
    inv : the exact inverse of the motion (``extras`` qpos, qvel, qacc per sample)
    ctrl : (S + 1, nu) ctrl rows per step; first : (N,) step index of each sample
        (:func:`.control.step_times`)
    v_at : the integrator's velocity time within a step (:data:`.control.TIMING`)
    t : (N,) s, sample times (N >= 2)
    sample : int, the sample to settle (0 for the start; another one to measure the
        deflection under other loads)

    Returns
    -------
    StartState

    Raises
    ------
    SimulationError
        The one-step transition matrix has an eigenvalue above 1 in magnitude (unstable).
    """
    d = mujoco.MjData(m)
    j = int(sample)
    x0 = _exact_state(m, inv, j, v_at)
    d.qpos[:], d.qvel[:] = x0
    d.ctrl[:] = ctrl[first[j]]
    d.time = float(t[j])
    ns = 2 * m.nv + m.na
    A = np.zeros((ns, ns))
    mujoco.mjd_transitionFD(m, d, TRANSITION_EPS, True, A, None, None, None)
    A = A[:2 * m.nv, :2 * m.nv]
    ev, vec = np.linalg.eig(A)
    k = int(np.argmax(np.abs(ev)))
    rho = float(np.abs(ev[k]))
    if not rho <= MAX_SPECTRAL_RADIUS:
        raise SimulationError(_unstable_message(m, ix, rho, vec[:, k], float(t[j])),
                              float(t[j]))
    n = int(first[j + 1] - first[j])
    step_inv = np.linalg.inv(np.linalg.matrix_power(A, n) - np.eye(2 * m.nv))
    has_next = j + 2 < t.size
    delta, _ = _fixed_point(m, d, inv, ctrl, first, v_at, t, j, 0.0, step_inv)
    it = 0
    if has_next:  # the offset's drift over the interval, from the next sample's offset
        delta1, _ = _fixed_point(m, d, inv, ctrl, first, v_at, t, j + 1, 0.0, step_inv)
        delta, it = _fixed_point(m, d, inv, ctrl, first, v_at, t, j, delta1 - delta,
                                 step_inv, start=delta)
    qpos, qvel = _plus(m, x0, delta)
    return StartState(qpos, qvel, rho, _platform_offset(m, ix, qpos, x0[0]), it)


def _platform_offset(m: mujoco.MjModel, ix: ModelIndex, q: np.ndarray,
                     q_ref: np.ndarray) -> np.ndarray:
    """(2,) m, rad: platform position and orientation of ``q`` against ``q_ref``, base frame."""
    d = mujoco.MjData(m)
    out = []
    for qq in (q, q_ref):
        d.qpos[:] = qq
        mujoco.mj_kinematics(m, d)
        Rb = d.xmat[ix.base].reshape(3, 3)
        out.append(((d.xpos[ix.platform] - d.xpos[ix.base]) @ Rb,
                    Rb.T @ d.xmat[ix.platform].reshape(3, 3)))
    (p, R), (p0, R0) = out
    c = np.clip((np.trace(R0.T @ R) - 1) / 2, -1.0, 1.0)
    return np.array([np.linalg.norm(p - p0), float(np.arccos(c))])


def _exact_state(m: mujoco.MjModel, inv: Result, j: int,
                 v_at: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact positions of sample j and velocities at the integrator's velocity time."""
    h = m.opt.timestep
    return (np.array(inv.extras["qpos"][j]),
            inv.extras["qvel"][j] + v_at * h * inv.extras["qacc"][j])


def _plus(m: mujoco.MjModel, x: tuple[np.ndarray, np.ndarray],
          dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    q = x[0].copy()
    mujoco.mj_integratePos(m, q, dx[:m.nv], 1.0)
    return q, x[1] + dx[m.nv:]


def _minus(m: mujoco.MjModel, a: tuple[np.ndarray, np.ndarray],
           b: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    dq = np.zeros(m.nv)
    mujoco.mj_differentiatePos(m, dq, 1.0, b[0], a[0])
    return np.concatenate([dq, a[1] - b[1]])


def _fixed_point(m: mujoco.MjModel, d: mujoco.MjData, inv: Result, ctrl: np.ndarray,
                 first: np.ndarray, v_at: float, t: np.ndarray, j: int,
                 drift: np.ndarray | float, step_inv: np.ndarray,
                 start: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """``delta`` with ``Phi_j(x_j + delta) = x_{j+1} + delta + drift`` (Newton)."""
    xj, xn = _exact_state(m, inv, j, v_at), _exact_state(m, inv, j + 1, v_at)
    delta = np.zeros(2 * m.nv) if start is None else start.copy()
    rows = ctrl[first[j]:first[j + 1]]
    for it in range(1, SETTLE_ITERATIONS + 1):
        d.qpos[:], d.qvel[:] = _plus(m, xj, delta)
        d.time = float(t[j])
        for c in rows:
            d.ctrl[:] = c
            mujoco.mj_step(m, d)
        G = _minus(m, (d.qpos, d.qvel), _plus(m, xn, delta + drift))
        if np.abs(G).max() < SETTLE_TOLERANCE:
            return delta, it
        delta = delta - step_inv @ G
    return delta, SETTLE_ITERATIONS


def _unstable_message(m: mujoco.MjModel, ix: ModelIndex, rho: float, mode: np.ndarray,
                      t0: float) -> str:
    """Which part of the model the growing mode lives in, and what to change."""
    w = np.abs(mode[:m.nv]) + np.abs(mode[m.nv:]) * m.opt.timestep
    legs = float(w[ix.slide_dofs].sum())
    drives = float(w[ix.mount_dofs].sum()) if ix.mount_dofs.size else 0.0
    if drives > max(legs, 0.5 * w.sum()):
        where, fix = "the mount drives", "lower servo_frequency (or the drives' kp, kv)"
    elif legs >= 0.2 * w.sum():
        where, fix = "the leg servos", ("lower servo_frequency (or kp, kv) or timestep, or "
                                        "use integrator 'discrete' (implicit in the servo)")
    else:
        where, fix = "the closures and passive joints", ("raise closure_timeconst or lower "
                                                         "timestep")
    return (f"simulate: unstable at t = {t0:.6g} s: one step multiplies a mode of {where} "
            f"by {rho:.6g} (> 1) with integrator "
            f"{mujoco.mjtIntegrator(m.opt.integrator).name.removeprefix('mjINT_').lower()}, "
            f"timestep {m.opt.timestep:.6g} s: {fix}")


def deflection_timestep(m: mujoco.MjModel, ix: ModelIndex, inv: Result, ctrl: np.ndarray,
                        first: np.ndarray, v_at: float, t: np.ndarray,
                        max_offset: float) -> float:
    """Timestep (s) at which the closures' deflection under the peak load stays small.

    The settled state (:func:`settled_start`) at the sample of the largest top-joint force
    gives the platform offset (m, rad) the closures' deflection holds under that load at
    the model's timestep ``h``. The deflection scales with ``h^2`` (closure solref
    ``2 h``: spring ``1/(2h)^2``), so the step returned is the largest ``h / k``
    (k = 1 .. :data:`.forward_model.MAX_TIMESTEP_DIVISOR`) that divides every sample
    interval and brings the larger offset below ``max_offset``; ``h`` when it already is.

    Parameters
    ----------
    m, ix, inv, ctrl, first, v_at, t : as for :func:`settled_start` (N >= 3 samples)
    max_offset : m and rad, the largest platform offset accepted
    """
    force = np.linalg.norm(inv.top_joint_force, axis=-1).max(axis=1)  # (N,) N
    j = int(np.argmax(force[:-1]))
    offset = float(settled_start(m, ix, inv, ctrl, first, v_at, t, sample=j)
                   .platform_offset.max())
    h = float(m.opt.timestep)
    if offset <= max_offset:
        return h
    need = h * math.sqrt(max_offset / offset)
    for k in range(2, MAX_TIMESTEP_DIVISOR + 1):
        if h / k <= need and _divides(t, h / k):
            return h / k
    # the largest divisor that divides the samples: the most the default step may change
    return next((h / k for k in range(MAX_TIMESTEP_DIVISOR, 1, -1) if _divides(t, h / k)), h)


def _divides(t: np.ndarray, h: float) -> bool:
    n = np.diff(t) / h
    return bool(np.all(np.abs(n - np.rint(n)) <= 1e-9 * n))
