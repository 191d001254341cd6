"""Forward simulation of the MuJoCo model along a motion, under feed-forward + PD control.

The model of :func:`nsrt_sim.mjcf.build` is stepped by MuJoCo with the platform free: only
the actuators move it. Each leg motor and each mount drive becomes a MuJoCo ``pid``
actuator with inputs ``pos vel ff``::

    force = kp (l_ref - l) + kv (ldot_ref - ldot) + ff

where ``ff`` is the exact closed-chain inverse-dynamics force of :func:`nsrt_sim.driver.inverse`
(never the analytic package), ``l_ref``/``ldot_ref`` the leg lengths and rates of the motion
(for the drives: E(t), A(t) and their rates). The control loop runs in C
(:class:`mujoco.batch.Batch` ``rollout``), so Python only prepares the control table and
reads the recorded states.

Time grid
---------
The motion's samples are the record times. The integration timestep must divide every
sample interval (to 1e-9 relative); between samples the setpoints are cubic Hermite
interpolants of the sampled leg lengths and rates (exact, from the inverse) and of E, A and
their rates, the feed-forward a not-a-knot cubic spline of the sampled forces. Each
integrator gets its setpoints where it evaluates the servo terms (``_TIMING``): the
single-step integrators are semi-implicit Euler, i.e. leapfrog, whose velocity state is
that of mid-step, so the run starts from ``qvel(t0) - h/2 qacc(t0)`` (exact from the
inverse) and positions stay second-order accurate; "discrete" evaluates the position and
velocity feedback at the end of the step (setpoints at ``t + h`` and ``t + h/2``), RK4 holds
ctrl constant over its stages (all inputs at mid-step). A first-order alignment instead
costs ~1e-4 m of tracking error and ~15 % of force at 1 ms.

Recording
---------
The rollout runs one step past the last sample. The recorded state of sample j is the
integrator's position at ``t_j`` with its velocity synchronised to ``t_j`` (for leapfrog the
mean of the half-step velocities before and after ``t_j``, second order; recorded
``leg_rate`` is that velocity), re-evaluated in continuous time (``mj_forward`` on a copy of
the model with "implicitfast"; see :class:`_Recorder`) with the setpoints at ``t_j``, so the
recorded actuator forces are feed-forward plus the PD response to the actual tracking
errors. The closure forces are those of rigid closures at that state under those
actuator forces (``J qacc = -Jdot qvel``; :func:`_rigid_closure_forces`), which match the
momentum change the integrator realises over the step; MuJoCo's soft ``efc_force`` at a
state is not that force (its Baumgarte terms supply ``Jdot qvel`` only on average over the
steps: 0.6 % of peak off on the Tsai set at every timestep).

Defaults (they meet the targets of tests/test_simulate.py)
----------------------------------------------------------
- ``timestep`` 1 ms, ``integrator`` "discrete": MuJoCo's velocity-stepping integrator,
  whose constraint solve uses the metric ``M + hD + h^2 K`` that also performs the update.
  With "implicitfast", "implicit" or "euler" the stiff leg servo acts on the light pistons
  (7 kg against 370 kg of effective leg inertia) through soft closures that the constraint
  solver computes without the servo's implicit terms: the default gains go unstable
  (``kv h / m_piston`` ~ 13). They remain available for soft gains;
- gains from a servo bandwidth: ``kp = m_eff w^2``, ``kv = 2 zeta m_eff w`` with
  ``w = 2 pi servo_frequency`` (``servo_frequency`` 20 Hz, ``damping_ratio`` 1) and ``m_eff``
  each actuator's effective inertia of the closed chain at the first sample (diagonal of
  ``(G M_c^-1 G^T)^-1``, ``M_c^-1`` the constraint-projected inverse mass matrix); explicit
  ``kp``/``kv`` override. NSRT: legs ~370 kg -> kp ~5.8e6 N/m, kv ~9.3e4 N s/m; elevation
  drive ~6.8e4 kg m^2 -> kp ~1.1e9 N m/rad;
- closures ``solref = (2 timestep, 1)``, ``solimp = (0.9999, 0.9999, 0.001, 0.5, 2)``
  (physics-notes section 7: the soft-constraint error scales with ``1 - solimp[0]``, and
  MuJoCo caps the impedance at ``mjMAXIMP`` = 0.9999 at run time, so larger solimp values
  change nothing; the closure deflection scales with timestep^2 through the solref);
- Newton solver, tolerance 1e-12.

Measured (default NSRT sinusoid at 45 deg, 10 s, 1 ms): platform position error 2.7e-7 m,
orientation error 1.9e-7 rad, leg length error 3.5e-8 m, closure residual 1.9e-7 m,
actuator forces within 1.5e-4 of the peak exact force (max 0.5 N during the first 10 ms
while the closures settle to their soft-constraint deflection, then ~1e-3 N).

Failures
--------
MuJoCo warnings (bad qacc, NaN, ...) stop the rollout; a platform position error above
``max_position_error`` (default 1 mm) or an orientation error above
``max_orientation_error`` (default 1 mrad) is taken as instability. Both raise
:class:`SimulationError` naming the time. Bad options raise :class:`SimulationOptionError`.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mjbatch
from scipy.interpolate import CubicSpline

from . import mjcf
from .params import FixedMount, PlatformParams
from .results import Result
from .rotations import orientation_error
from .trajectory import Motion

#: Integration timestep (s).
DEFAULT_TIMESTEP = 1e-3
#: MuJoCo integrator.
DEFAULT_INTEGRATOR = "discrete"
#: Servo bandwidth (Hz) used to derive the PD gains from the effective inertias.
DEFAULT_SERVO_FREQUENCY = 20.0
#: Servo damping ratio.
DEFAULT_DAMPING_RATIO = 1.0
#: Closure solimp (physics-notes section 7).
DEFAULT_CLOSURE_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: Closure solref damping ratio; the time constant defaults to twice the timestep.
DEFAULT_CLOSURE_DAMPRATIO = 1.0
#: Platform position error (m) taken as instability.
DEFAULT_MAX_POSITION_ERROR = 1e-3
#: Platform orientation error (rad) taken as instability.
DEFAULT_MAX_ORIENTATION_ERROR = 1e-3
#: Constraint solver tolerance.
DEFAULT_SOLVER_TOLERANCE = 1e-12
#: Rotational inertia of a massless yoke in the forward model, as a fraction of the piston's
#: axial inertia (see :func:`build_model`).
YOKE_INERTIA_FLOOR = 1e-3

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
}
#: Where each integrator evaluates the servo terms within a step [t, t + h], in steps:
#: (position setpoint, velocity setpoint, feed-forward, state velocity). The single-step
#: integrators are semi-implicit Euler (leapfrog): their velocities are those of mid-step,
#: v_k ~ v(t_k - h/2), accelerations are taken at t_k; "discrete" evaluates the servo's
#: position and velocity feedback at the end of the step, "implicitfast"/"implicit" the
#: velocity feedback only; RK4 holds ctrl constant over its stages (mid-step is its
#: second-order choice) and integrates velocities at the sample times.
_TIMING = {
    "discrete": (1.0, 0.5, 0.0, -0.5),
    "implicitfast": (0.0, 0.5, 0.0, -0.5),
    "implicit": (0.0, 0.5, 0.0, -0.5),
    "euler": (0.0, -0.5, 0.0, -0.5),
    "rk4": (0.5, 0.5, 0.5, 0.0),
}
LEG_ACTUATORS = tuple(f"leg{i}" for i in range(1, 7))
DRIVE_ACTUATORS = ("elevation_drive", "azimuth_drive")
#: Steps per rollout call: bounds the memory of the recorded states.
_CHUNK_STEPS = 2000
_PID_POS_VEL_FF = 7  # ctrlspec bits: pos | vel | ff
_FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS


class SimulationError(ValueError):
    """The forward simulation failed (MuJoCo warning, NaN, diverging tracking error).

    A ValueError because its causes are the options (gains, timestep, stiffness) or the
    motion; ``time`` (s) is when it was detected.
    """

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time


class SimulationOptionError(ValueError):
    """An option of :func:`simulate` is invalid."""


@dataclass(frozen=True)
class ServoGains:
    """PD gains of the actuators, in model actuator order.

    Attributes
    ----------
    names : tuple of str, actuator names (legs N/m, N s/m; drives N m/rad, N m s/rad)
    kp, kv : (na,) position and velocity gains (na actuators)
    effective_inertia : (na,) kg or kg m^2, the inertia the gains were derived from
    """

    names: tuple[str, ...]
    kp: np.ndarray
    kv: np.ndarray
    effective_inertia: np.ndarray


# --------------------------------------------------------------------------- time grid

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
    if t.size == 1:
        return (np.broadcast_to(y[0], (tau.size,) + y.shape[1:]).copy(),
                np.broadcast_to(ydot[0], (tau.size,) + y.shape[1:]).copy())
    k = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, t.size - 2)
    h = (t[k + 1] - t[k])[:, None]
    s = (tau - t[k])[:, None] / h
    y0, y1, d0, d1 = y[k], y[k + 1], ydot[k] * h, ydot[k + 1] * h
    s2, s3 = s * s, s * s * s
    val = ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * d0 + (3 * s2 - 2 * s3) * y1
           + (s3 - s2) * d1)
    der = ((6 * s2 - 6 * s) * (y0 - y1) + (3 * s2 - 4 * s + 1) * d0
           + (3 * s2 - 2 * s) * d1) / h
    return val, der


def spline(t: np.ndarray, y: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Not-a-knot cubic spline of (N, k) samples at ``tau`` (K,) -> (K, k)."""
    if t.size == 1:
        return np.broadcast_to(y[0], (tau.size,) + y.shape[1:]).copy()
    if t.size == 2:
        return y[0] + (tau - t[0])[:, None] / (t[1] - t[0]) * (y[1] - y[0])
    return CubicSpline(t, y, axis=0)(tau)


# --------------------------------------------------------------------------- model

def _check_options(timestep: float, integrator: str, servo_frequency: float,
                   damping_ratio: float, closure_timeconst: float | None,
                   closure_dampratio: float, closure_solimp: tuple[float, ...]) -> None:
    def positive(name: str, v: float) -> None:
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise SimulationOptionError(f"simulate: {name} must be a positive number, got {v!r}")

    positive("timestep", timestep)
    positive("servo_frequency", servo_frequency)
    positive("damping_ratio", damping_ratio)
    positive("closure_dampratio", closure_dampratio)
    if closure_timeconst is not None:
        positive("closure_timeconst", closure_timeconst)
        if closure_timeconst < 2 * timestep * (1 - 1e-12):
            raise SimulationOptionError(
                f"simulate: closure_timeconst {closure_timeconst:.6g} s is below twice the "
                f"timestep ({2 * timestep:.6g} s); MuJoCo would silently clamp it")
    if integrator not in INTEGRATORS:
        raise SimulationOptionError(f"simulate: unknown integrator {integrator!r} "
                                    f"(known: {', '.join(INTEGRATORS)})")
    si = np.asarray(closure_solimp, dtype=float)
    if si.shape != (5,) or not (0 < si[0] < 1 and 0 < si[1] < 1):
        raise SimulationOptionError("simulate: closure_solimp must be 5 numbers (dmin, dmax, "
                                    f"width, midpoint, power) with 0 < dmin, dmax < 1, got "
                                    f"{closure_solimp!r}")


def build_model(params: PlatformParams, variant: str, *, timestep: float = DEFAULT_TIMESTEP,
                integrator: str = DEFAULT_INTEGRATOR, closure_timeconst: float | None = None,
                closure_dampratio: float = DEFAULT_CLOSURE_DAMPRATIO,
                closure_solimp: tuple[float, ...] = DEFAULT_CLOSURE_SOLIMP,
                solver_tolerance: float = DEFAULT_SOLVER_TOLERANCE) -> mujoco.MjModel:
    """The model of :func:`nsrt_sim.mjcf.build` set up for forward simulation.

    Motors become ``pid`` actuators with inputs ``pos vel ff`` (gains zero until
    :func:`servo_gains` sets them); closures get the given solref/solimp.

    A massless yoke (``upu``; Tsai's set: yoke mass 0, :mod:`nsrt_sim.mjcf` stand-in
    1e-10 kg and 1e-10 kg m^2) gets the isotropic rotational inertia
    :data:`YOKE_INERTIA_FLOOR` x the piston's axial inertia (Tsai: 6.25e-6 kg m^2). MuJoCo
    scales a constraint's regulariser ``R = (1 - d)/d A_ii`` with the inverse inertia of
    its bodies (``body_invweight0``); with 1e-10 kg m^2 the weld's rotation rows get
    ``R`` ~ 1e6, 1e4 times the constraint-space inverse inertia of the piston's spin, so
    the top U-joint no longer holds the spin (measured on Tsai's motion: weld rotation
    residual 9e-3 rad, spin rate 0.1 rad/s where the exact one is 0, forces 0.1 % off at
    all times). The added inertia acts only through the yoke's angular acceleration, i.e.
    the platform's (the yoke is welded to it): a moment ``I alpha`` of at most
    ``YOKE_INERTIA_FLOOR I_piston |alpha|`` per top joint (zero for Tsai's translation).
    """
    spec = mjcf.build(params, variant)
    if variant == "upu" and params.yoke.mass == 0:
        floor = YOKE_INERTIA_FLOOR * params.piston.inertia_axial
        for i in range(1, 7):
            spec.body(f"yoke{i}").fullinertia = [floor, floor, floor, 0.0, 0.0, 0.0]
    spec.option.timestep = float(timestep)
    spec.option.integrator = INTEGRATORS[integrator]
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.tolerance = float(solver_tolerance)
    spec.option.iterations = max(int(spec.option.iterations), 100)
    tc = 2 * timestep if closure_timeconst is None else closure_timeconst
    for eq in spec.equalities:
        eq.solref = [float(tc), float(closure_dampratio)]
        eq.solimp = [float(v) for v in closure_solimp]
    for act in spec.actuators:
        # kp, kv are written into the compiled model's biasprm later.
        act.set_to_pid(kp=1.0, kv=0.0, ctrlspec=_PID_POS_VEL_FF)
    return spec.compile()


def servo_gains(m: mujoco.MjModel, d: mujoco.MjData, *, servo_frequency: float,
                damping_ratio: float, kp: np.ndarray | None = None,
                kv: np.ndarray | None = None) -> ServoGains:
    """PD gains from each actuator's effective inertia at the state in ``d``.

    The effective inertia is the diagonal of ``(G A G^T)^-1``, where ``G`` (na, nv) are the
    actuator moments and ``A = M^-1 - M^-1 J^T (J M^-1 J^T)^-1 J M^-1`` the inverse mass
    matrix of the closed chain (``J``: closure rows). ``kp = m w^2``, ``kv = 2 zeta m w``
    with ``w = 2 pi servo_frequency``; explicit ``kp``/``kv`` (na,) override.
    """
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    G = np.zeros((m.nactuator, m.nv))
    mujoco.mju_sparse2dense(G, d.actuator_moment, d.moment_rownnz, d.moment_rowadr,
                            d.moment_colind)
    J = _equality_jacobian(m, d)
    Minv = np.linalg.inv(M)
    MJ = Minv @ J.T
    A = Minv - MJ @ np.linalg.solve(J @ MJ, MJ.T)
    m_eff = np.diag(np.linalg.inv(G @ A @ G.T)).copy()
    w = 2 * np.pi * servo_frequency
    names = tuple(m.actuator(i).name for i in range(m.nactuator))
    kp_ = m_eff * w**2 if kp is None else _gain_vector(kp, "kp", names)
    kv_ = 2 * damping_ratio * m_eff * w if kv is None else _gain_vector(kv, "kv", names)
    return ServoGains(names, kp_, kv_, m_eff)


def _gain_vector(x: object, what: str, names: tuple[str, ...]) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = np.full(len(names), float(a))
    if a.shape != (len(names),) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise SimulationOptionError(
            f"simulate: {what} must be a non-negative number or {len(names)} numbers "
            f"(actuators {', '.join(names)}), got {x!r}")
    return a


def _equality_jacobian(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """Dense closure rows of efc_J (after a position-stage computation)."""
    rows = d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    if m.opt.jacobian == mujoco.mjtJacobian.mjJAC_SPARSE or (
            m.opt.jacobian == mujoco.mjtJacobian.mjJAC_AUTO and m.nv >= 60):
        Jd = np.zeros((d.nefc, m.nv))
        mujoco.mju_sparse2dense(Jd, d.efc_J, d.efc_J_rownnz, d.efc_J_rowadr, d.efc_J_colind)
    else:
        Jd = d.efc_J[:d.nefc * m.nv].reshape(d.nefc, m.nv)
    return Jd[rows]


# --------------------------------------------------------------------------- controls

def _references(motion: Motion, inv: Result, fixed: bool, t_pos: np.ndarray,
                t_vel: np.ndarray, t_ff: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position and velocity setpoints and feed-forward (K, na) at their own times (K,)."""
    t = motion.t
    pos = hermite(t, inv.leg_length, inv.leg_rate, t_pos)[0]
    vel = hermite(t, inv.leg_length, inv.leg_rate, t_vel)[1]
    ff = spline(t, inv.actuator_force, t_ff)
    if not fixed:
        ang = np.stack([motion.elevation, motion.azimuth], -1)
        rate = np.stack([motion.elevation_rate, motion.azimuth_rate], -1)
        pos = np.concatenate([pos, hermite(t, ang, rate, t_pos)[0]], -1)
        vel = np.concatenate([vel, hermite(t, ang, rate, t_vel)[1]], -1)
        ff = np.concatenate([ff, spline(t, inv.drive_torque, t_ff)], -1)
    return pos, vel, ff


def _ctrl_table(m: mujoco.MjModel, pos: np.ndarray, vel: np.ndarray,
                ff: np.ndarray) -> np.ndarray:
    """(K, na) setpoints -> (K, m.nu) MuJoCo ctrl rows (per actuator: pos, vel, ff)."""
    ctrl = np.empty((pos.shape[0], m.nu))  # m.nu counts controls, m.nactuator actuators
    for a in range(m.nactuator):
        adr = int(m.actuator_ctrladr[a])
        ctrl[:, adr] = pos[:, a]
        ctrl[:, adr + 1] = vel[:, a]
        ctrl[:, adr + 2] = ff[:, a]
    return ctrl


# --------------------------------------------------------------------------- recording

@dataclass(frozen=True)
class _Ids:
    """Body, joint and equality addresses of the compiled model."""

    base: int
    platform: int
    cylinders: np.ndarray
    yokes: np.ndarray
    slide_qpos: np.ndarray
    slide_dofs: np.ndarray
    spin_dofs: np.ndarray | None
    mount_qpos: np.ndarray
    closure_rows: np.ndarray  # (6, 3) efc rows of each closure's position part
    weld: bool


def _ids(m: mujoco.MjModel, d: mujoco.MjData, variant: str, fixed: bool) -> _Ids:
    mujoco.mj_fwdPosition(m, d)
    eq = d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    if not np.all(eq):  # _rigid_closure_forces assumes closure rows only
        raise SimulationOptionError("simulate: the model has active constraints other than "
                                    "the closures (contacts or limits)")
    rows = []
    for i in range(1, 7):
        r = np.flatnonzero(eq & (d.efc_id[:d.nefc] == m.equality(f"closure{i}").id))
        rows.append(r[:3])  # weld: 3 position rows, then 3 rotation rows; connect: 3
    upu = variant == "upu"
    return _Ids(
        base=m.body("base").id, platform=m.body("platform").id,
        cylinders=np.array([m.body(f"cylinder{i}").id for i in range(1, 7)]),
        yokes=np.array([m.body(f"yoke{i}").id for i in range(1, 7)]),
        slide_qpos=np.array([m.joint(f"slide{i}").qposadr[0] for i in range(1, 7)]),
        slide_dofs=np.array([m.joint(f"slide{i}").dofadr[0] for i in range(1, 7)]),
        spin_dofs=(np.array([m.joint(f"spin{i}").dofadr[0] for i in range(1, 7)])
                   if upu else None),
        mount_qpos=(np.zeros(0, int) if fixed else
                    np.array([m.joint(n).qposadr[0] for n in ("elevation", "azimuth")])),
        closure_rows=np.array(rows), weld=upu)


class _Recorder:
    """Per-sample outputs, filled by :meth:`record` from a state and its controls.

    The recorded state of sample j is the integrator's position ``q_j`` at ``t_j`` with the
    velocity synchronised to ``t_j`` (:func:`_synchronised_velocity`), evaluated in
    continuous time on a copy of the model with "implicitfast" (under "discrete" MuJoCo's
    constraint forces are those of the implicit step, solved in the metric
    ``M + hD + h^2 K``, which with stiff servos on light pistons differs from the physical
    forces by ~10 %). The closure forces are those of rigid closures at that state
    (:func:`_rigid_closure_forces`), not MuJoCo's soft-constraint ``efc_force`` of the
    state: that one lacks the ``Jdot qvel`` term and gets it, during stepping, from its
    Baumgarte spring ``-b J qvel - k r``, whose value at one state is not the constraint
    acceleration the steps realised (measured on the Tsai set: 0.6 % of peak off at every
    sample, for any timestep).
    """

    def __init__(self, m: mujoco.MjModel, ids: _Ids, n: int):
        m = copy.deepcopy(m)
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        self.m, self.d, self.ids = m, mujoco.MjData(m), ids
        self.d_probe = mujoco.MjData(m)  # for Jdot qvel (see _closure_jdot_qvel)
        z3 = np.zeros((n, 6, 3))
        self.out = {
            "actuator": np.zeros((n, m.nactuator)), "leg_length": np.zeros((n, 6)),
            "leg_rate": np.zeros((n, 6)), "position": np.zeros((n, 3)),
            "rotation": np.zeros((n, 3, 3)), "top_f": z3.copy(), "top_m": z3.copy(),
            "base_f": z3.copy(), "base_m": z3.copy(), "residual": np.zeros(n),
            "spin": np.zeros((n, 6)), "mount": np.zeros((n, 2)),
        }

    def record(self, j: int, state: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        m, d, ix, o = self.m, self.d, self.ids, self.out
        mujoco.mj_setState(m, d, state, _FULLPHYSICS)
        d.qvel[:] = qvel
        d.ctrl[:] = ctrl
        mujoco.mj_forward(m, d)
        _rigid_closure_forces(m, d, self.d_probe)
        mujoco.mj_rnePostConstraint(m, d)
        Rb = d.xmat[ix.base].reshape(3, 3)
        xb = d.xpos[ix.base]
        o["actuator"][j] = d.actuator_force
        o["leg_length"][j] = d.qpos[ix.slide_qpos]
        o["leg_rate"][j] = d.qvel[ix.slide_dofs]
        o["position"][j] = (d.xpos[ix.platform] - xb) @ Rb
        o["rotation"][j] = Rb.T @ d.xmat[ix.platform].reshape(3, 3)
        if ix.spin_dofs is not None:
            o["spin"][j] = d.qvel[ix.spin_dofs]
        if ix.mount_qpos.size:
            o["mount"][j] = d.qpos[ix.mount_qpos]
        # cfrc_int: [moment about the subtree com c of the tree root; force], world axes,
        # of the parent on the body, closure forces included (mj_rnePostConstraint).
        c = d.subtree_com[m.body_rootid[ix.base]]
        cyl = d.cfrc_int[ix.cylinders]
        xc = d.xpos[ix.cylinders]
        o["base_f"][j] = cyl[:, 3:] @ Rb
        o["base_m"][j] = (cyl[:, :3] + np.cross(c - xc, cyl[:, 3:])) @ Rb
        if ix.weld:
            yk = d.cfrc_int[ix.yokes]  # piston on yoke through the top U-joint
            xy = d.xpos[ix.yokes]
            o["top_f"][j] = yk[:, 3:] @ Rb
            o["top_m"][j] = (yk[:, :3] + np.cross(c - xy, yk[:, 3:])) @ Rb
        else:
            # connect rows: world force on body1 (the piston) from the platform.
            o["top_f"][j] = -d.efc_force[ix.closure_rows] @ Rb
        o["residual"][j] = np.abs(d.efc_pos[ix.closure_rows]).max()


def _synchronised_velocity(v_k: np.ndarray, v_next: np.ndarray, v_at: float) -> np.ndarray:
    """Velocity at the sample time from two consecutive velocity states, (nv,).

    A state velocity belongs to ``t + v_at h`` (``_TIMING``: -1/2 for the leapfrog-type
    integrators, 0 for RK4), the next one to a step later; linear interpolation to ``t``
    (for leapfrog the mean of the two half-step velocities) is second-order accurate.
    """
    return v_k - v_at * (v_next - v_k)


def _closure_jdot_qvel(m: mujoco.MjModel, d: mujoco.MjData, probe: mujoco.MjData,
                       rows: np.ndarray) -> np.ndarray:
    """``Jdot qvel`` (nc,) of the closure rows at the state of ``d``.

    The second central difference of the residuals ``efc_pos`` along the constant-velocity
    path ``q(s) = q (+) s qvel`` (``mj_integratePos``): ``d2r/ds2 = Jdot qvel`` exactly since
    the path has zero acceleration. The step ``s`` moves the fastest coordinate by 1e-4
    (m or rad): truncation ~1e-8 relative, round-off ~1e-16 m / (1e-4 / |qvel|)^2.
    """
    vmax = float(np.max(np.abs(d.qvel)))
    if vmax == 0.0:
        return np.zeros(rows.size)
    s = 1e-4 / vmax
    r = []
    for sign in (1.0, -1.0):
        probe.qpos[:] = d.qpos
        mujoco.mj_integratePos(m, probe.qpos, d.qvel, sign * s)
        mujoco.mj_kinematics(m, probe)
        mujoco.mj_comPos(m, probe)
        mujoco.mj_makeConstraint(m, probe)
        r.append(probe.efc_pos[rows])
    return (r[0] - 2.0 * d.efc_pos[rows] + r[1]) / (s * s)


def _rigid_closure_forces(m: mujoco.MjModel, d: mujoco.MjData, probe: mujoco.MjData) -> None:
    """Replace the soft closure forces of ``d`` (after ``mj_forward``) by rigid ones.

    With the state's applied forces (``qacc_smooth``: actuators, gravity, bias) the closure
    multipliers ``f`` are those that keep the closures' acceleration at that of rigid
    joints, ``J qacc = -Jdot qvel``: ``(J M^-1 J^T) f = -Jdot qvel - J qacc_smooth``;
    ``efc_force`` and ``qacc = qacc_smooth + M^-1 J^T f`` are overwritten so that
    ``mj_rnePostConstraint`` gives the matching body wrenches. These are the forces the
    simulation transmits: they agree with the momentum change the integrator realises over
    a step (central difference of the velocity states) to ~1e-5 of peak at 1 ms on the
    Tsai set (tests/test_simulate.py), falling with timestep^2; MuJoCo's soft ``efc_force``
    of the same state stays 0.6 % off.
    """
    rows = np.arange(d.nefc)  # closures only: no contacts or limits in the mechanism
    J = _equality_jacobian(m, d)
    MiJt = np.zeros((rows.size, m.nv))
    mujoco.mj_solveM(m, d, MiJt, J)  # rows of (M^-1 J^T)^T
    rhs = -_closure_jdot_qvel(m, d, probe, rows) - J @ d.qacc_smooth
    f = np.linalg.solve(J @ MiJt.T, rhs)
    d.efc_force[:d.nefc] = f
    d.qacc[:] = d.qacc_smooth + f @ MiJt


# --------------------------------------------------------------------------- main

def simulate(
    params: PlatformParams,
    motion: Motion,
    variant: str = "upu",
    *,
    timestep: float = DEFAULT_TIMESTEP,
    integrator: str = DEFAULT_INTEGRATOR,
    servo_frequency: float = DEFAULT_SERVO_FREQUENCY,
    damping_ratio: float = DEFAULT_DAMPING_RATIO,
    kp: np.ndarray | float | None = None,
    kv: np.ndarray | float | None = None,
    closure_timeconst: float | None = None,
    closure_dampratio: float = DEFAULT_CLOSURE_DAMPRATIO,
    closure_solimp: tuple[float, ...] = DEFAULT_CLOSURE_SOLIMP,
    max_position_error: float = DEFAULT_MAX_POSITION_ERROR,
    max_orientation_error: float = DEFAULT_MAX_ORIENTATION_ERROR,
    feedforward: Result | None = None,
) -> Result:
    """Forward-simulate the MuJoCo model along ``motion`` under feed-forward + PD control.

    Parameters
    ----------
    params : PlatformParams
    motion : Motion; its samples are the record times, the first one the initial state
        (assembled exactly by :func:`nsrt_sim.driver.inverse`)
    variant : "upu" or "ups" (see :mod:`nsrt_sim.mjcf`)
    timestep : s, integration step; must divide every sample interval (default 1 ms)
    integrator : "discrete" (default), "implicitfast", "implicit", "euler" or "rk4" (see the
        module docstring: only "discrete" is stable with the default gains)
    servo_frequency : Hz, PD bandwidth when kp/kv are not given (default 20 Hz)
    damping_ratio : PD damping ratio when kv is not given (default 1)
    kp, kv : scalar or (na,) gains in actuator order leg1..leg6[, elevation_drive,
        azimuth_drive]: N/m and N s/m for legs, N m/rad and N m s/rad for drives; override
        the bandwidth-derived gains
    closure_timeconst : s, closure solref time constant (default 2 timestep, the smallest
        MuJoCo accepts); closure_dampratio : solref damping ratio (default 1)
    closure_solimp : closure solimp (default (0.9999, 0.9999, 0.001, 0.5, 2))
    max_position_error : m, platform position error taken as instability (default 1 mm)
    max_orientation_error : rad, orientation error taken as instability (default 1 mrad)
    feedforward : Result of ``driver.inverse(params, motion, variant)`` to reuse (it is
        computed when None)

    Returns
    -------
    Result, per sample (t (N,) s, the motion's samples): actuator_force (N, 6) N applied by the
    leg actuators (feed-forward + PD, positive pushes the platform away from the base),
    drive_torque (N, 2) N m applied by the elevation and azimuth drives (None for a fixed mount,
    which has no drives), top_joint_force (N, 6, 3) N and top_joint_moment (N, 6, 3) N m
    (``upu``: piston on yoke through the top U-joint, about its centre; ``ups``: piston on
    platform through the ball, zero moment), base_joint_force (N, 6, 3) N and
    base_joint_moment (N, 6, 3) N m (base on cylinder, about b_i), all in base coordinates;
    leg_length (N, 6) m and leg_rate (N, 6) m/s of the slides (simulated, between the joint
    centres); condition None (a forward run solves no system: ``meta["condition_kind"]`` is
    None); passive_rotation_rate (N, 6) rad/s; position_error
    (N,) m and orientation_error (N,) rad of the platform pose against the motion; leg_length_error
    (N, 6) m (actual - reference); closure_residual (N,) m (largest positional closure violation).
    ``extras``: feedforward_force (N, 6), platform_position (N, 3), platform_rotation (N, 3, 3),
    mount_error (N, 2) rad (elevation mount only). ``meta``: the options and the gains used.

    Raises
    ------
    SimulationOptionError
        Invalid options (e.g. a timestep that does not divide the sample interval).
    SimulationError
        A MuJoCo warning, non-finite state or a tracking error above the limits; the message
        and ``.time`` give the time.
    nsrt_sim.driver.DriverError
        The feed-forward cannot be computed (pose outside the stroke, singular, ...).
    """
    _check_options(timestep, integrator, servo_frequency, damping_ratio, closure_timeconst,
                   closure_dampratio, closure_solimp)
    for name, v in (("max_position_error", max_position_error),
                    ("max_orientation_error", max_orientation_error)):
        if not (isinstance(v, (int, float)) and v > 0):
            raise SimulationOptionError(f"simulate: {name} must be a positive number, got {v!r}")
    if variant not in mjcf.VARIANTS:
        raise SimulationOptionError(f"simulate: unknown MuJoCo variant {variant!r} "
                                    f"(known: {', '.join(mjcf.VARIANTS)})")
    t = motion.t
    n = len(motion)
    nsub = step_grid(t, timestep) if n > 1 else np.zeros(0, int)
    # Imported here: driver re-exports this function (driver.simulate), so importing it at
    # module level would be circular.
    from .driver import inverse

    clock = time.perf_counter
    t_start = clock()
    inv = inverse(params, motion, variant) if feedforward is None else feedforward
    t_ff = clock()
    if inv.t.shape != t.shape or not np.allclose(inv.t, t, rtol=0, atol=1e-12):
        raise SimulationOptionError("simulate: feedforward was computed for other sample times")
    fixed = isinstance(params.mount, FixedMount)

    m = build_model(params, variant, timestep=timestep, integrator=integrator,
                    closure_timeconst=closure_timeconst, closure_dampratio=closure_dampratio,
                    closure_solimp=closure_solimp)
    d = mujoco.MjData(m)
    d.qpos[:] = inv.extras["qpos"][0]
    pos_at, vel_at, ff_at, v_at = _TIMING[integrator]
    # Leapfrog start: the state velocity of a single-step integrator is v(t0 - h/2).
    d.qvel[:] = inv.extras["qvel"][0] + v_at * timestep * inv.extras["qacc"][0]
    d.time = float(t[0])
    gains = servo_gains(m, d, servo_frequency=servo_frequency, damping_ratio=damping_ratio,
                        kp=kp, kv=kv)
    m.actuator_biasprm[:, 1] = -gains.kp
    m.actuator_biasprm[:, 2] = -gains.kv
    ids = _ids(m, d, variant, fixed)

    # Controls per step (see _TIMING) and, for recording, at the sample states' own times.
    # One step beyond the last sample gives its synchronised velocity.
    first = np.concatenate([[0], np.cumsum(nsub)])  # step index at which sample j starts
    nstep = int(first[-1])
    h = np.repeat(np.diff(t) / np.maximum(nsub, 1), nsub)
    h = np.append(h, h[-1] if h.size else timestep)
    tau = np.append(np.repeat(t[:-1], nsub)
                    + (np.arange(nstep) - np.repeat(first[:-1], nsub)) * h[:-1], t[-1])
    # (Up to 1.5 steps beyond the last sample the interpolants extrapolate.)
    ctrl = _ctrl_table(m, *_references(motion, inv, fixed, tau + pos_at * h, tau + vel_at * h,
                                       tau + ff_at * h))
    ctrl_sample = _ctrl_table(m, *_references(motion, inv, fixed, t, t, t))

    rec = _Recorder(m, ids, n)
    d.ctrl[:] = ctrl_sample[0]
    mujoco.mj_forward(m, d)
    state = np.zeros(mujoco.mj_stateSize(m, _FULLPHYSICS))
    mujoco.mj_getState(m, d, state, _FULLPHYSICS)
    nq = m.nq

    b = mjbatch.Batch(m, nsim=1, nthread=1)
    t_setup = clock()
    t_roll = 0.0
    mujoco.mj_getState(m, d, b.state[0], mujoco.mjtState.mjSTATE_INTEGRATION)
    nwarn = b.warning[0, :, 1].copy()
    j_done = 0
    prev = state[None]  # the state after step c0 (here: the initial state)
    for c0 in range(0, nstep + 1, _CHUNK_STEPS):
        c1 = min(c0 + _CHUNK_STEPS, nstep + 1)
        t0 = clock()
        out = b.rollout(c1 - c0, ctrl[None, c0:c1], record=[_FULLPHYSICS])
        t_roll += clock() - t0
        st = out[_FULLPHYSICS][0]
        _check_rollout(m, b, nwarn, st, t[0] + np.cumsum(np.r_[0, h])[c0 + 1:c1 + 1])
        st = np.concatenate([prev, st])  # states after steps c0 .. c1
        # sample j is the state after step first[j]; its velocity needs the next state.
        j_end = int(np.searchsorted(first, c1 - 1, side="right"))
        for j in range(j_done, j_end):
            k = first[j] - c0
            qv = _synchronised_velocity(st[k, 1 + nq:1 + nq + m.nv],
                                        st[k + 1, 1 + nq:1 + nq + m.nv], v_at)
            rec.record(j, st[k], qv, ctrl_sample[j])
        _check_tracking(rec, motion, j_done, j_end, max_position_error,
                        max_orientation_error)
        j_done = j_end
        prev = st[-1:]

    o = rec.out
    na = 6
    pos_err = np.linalg.norm(o["position"] - motion.position, axis=1)
    ori_err = orientation_error(o["rotation"], motion.rotation)
    drive = None if fixed else o["actuator"][:, na:na + 2]  # a fixed mount has no drives
    mount_ref = np.stack([motion.elevation, motion.azimuth], -1)
    meta = {
        "engine": "mujoco", "mode": "forward", "variant": variant,
        "mujoco": mujoco.__version__, "params": params.name, "params_sha256": params.sha256,
        "motion": motion.name,
        # a forward run computes no condition number (Result.condition is None)
        "condition_kind": None, "timestep": timestep, "integrator": integrator,
        "servo_frequency": servo_frequency, "damping_ratio": damping_ratio,
        "kp": dict(zip(gains.names, gains.kp.tolist(), strict=True)),
        "kv": dict(zip(gains.names, gains.kv.tolist(), strict=True)),
        "effective_inertia": dict(zip(gains.names, gains.effective_inertia.tolist(),
                                      strict=True)),
        "closure_solref": [2 * timestep if closure_timeconst is None else closure_timeconst,
                           closure_dampratio],
        "closure_solimp": list(closure_solimp), "steps": nstep,
        # wall times: feed-forward (inverse), model/controls setup, C stepping, recording
        "timing_s": {"feedforward": t_ff - t_start, "setup": t_setup - t_ff,
                     "rollout": t_roll, "record": clock() - t_setup - t_roll},
    }
    return Result(
        t=np.array(t), actuator_force=o["actuator"][:, :na], leg_length=o["leg_length"],
        leg_rate=o["leg_rate"], drive_torque=drive, top_joint_force=o["top_f"],
        top_joint_moment=o["top_m"], base_joint_force=o["base_f"],
        base_joint_moment=o["base_m"], passive_rotation_rate=o["spin"],
        closure_residual=o["residual"], condition=None, position_error=pos_err,
        orientation_error=ori_err,
        leg_length_error=o["leg_length"] - inv.leg_length,
        extras={"feedforward_force": inv.actuator_force, "platform_position": o["position"],
                "platform_rotation": o["rotation"],
                **({} if fixed else {"mount_error": o["mount"] - mount_ref})},
        meta=meta,
    )


def _check_rollout(m: mujoco.MjModel, b: mjbatch.Batch, nwarn: np.ndarray, st: np.ndarray,
                   times: np.ndarray) -> None:
    """Raise SimulationError if MuJoCo warned or the recorded states are not finite."""
    now = b.warning[0, :, 1]
    # A simulation whose warning counters rise stops: its time stops advancing.
    stalled = np.flatnonzero(np.abs(st[:, 0] - times) > 0.5 * m.opt.timestep)
    if np.any(now > nwarn) or stalled.size:
        names = [mujoco.mjtWarning(int(i)).name for i in np.flatnonzero(now > nwarn)]
        k = stalled[0] if stalled.size else st.shape[0] - 1
        raise SimulationError(
            f"simulate: MuJoCo warning {', '.join(names) or '(none)'} at t = {times[k]:.6g} s: "
            "the simulation is unstable (lower the gains or the timestep, or soften the "
            "closures)", float(times[k]))
    bad = ~np.all(np.isfinite(st), axis=1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise SimulationError(f"simulate: non-finite state at t = {times[k]:.6g} s",
                              float(times[k]))


def _check_tracking(rec: _Recorder, motion: Motion, j0: int, j1: int,
                    max_pos: float, max_ori: float) -> None:
    """Raise SimulationError at the first sample in [j0, j1) whose pose error is too large."""
    if j1 <= j0:
        return
    o = rec.out
    pe = np.linalg.norm(o["position"][j0:j1] - motion.position[j0:j1], axis=1)
    oe = orientation_error(o["rotation"][j0:j1], motion.rotation[j0:j1])
    bad = ~(pe <= max_pos) | ~(oe <= max_ori)
    if np.any(bad):
        k = int(np.argmax(bad))
        tk = float(motion.t[j0 + k])
        raise SimulationError(
            f"simulate: tracking diverged at t = {tk:.6g} s (platform position error "
            f"{pe[k]:.3g} m, limit {max_pos:.3g} m; orientation error {oe[k]:.3g} rad, limit "
            f"{max_ori:.3g} rad): the simulation is unstable or the gains are too low", tk)
