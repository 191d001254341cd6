"""Stepping the forward model in C (``mujoco.batch`` rollout) and recording each sample.

The rollout runs one step past the last sample. The recorded state of sample j is the
integrator's position at ``t_j`` with its velocity synchronised to ``t_j``, re-evaluated in
continuous time with the setpoints at ``t_j`` (:class:`Recorder`); the closure forces are
those of rigid closures at that state (:func:`rigid_closure_forces`). MuJoCo warnings,
non-finite states and tracking errors above the limits raise :class:`SimulationError`.
"""

from __future__ import annotations

import copy
import time

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from ..rotations import orientation_error
from ..trajectory import Motion
from .errors import SimulationError, SimulationOptionError
from .forward_model import equality_jacobian
from .index import ModelIndex

#: Steps per rollout call: bounds the memory of the recorded states.
_CHUNK_STEPS = 2000
_FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS


def check_closure_rows_only(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    """Raise unless every active constraint is a closure row (rigid_closure_forces assumes it)."""
    mujoco.mj_fwdPosition(m, d)
    if not np.all(d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY):
        raise SimulationOptionError("simulate: the model has active constraints other than "
                                    "the closures (contacts or limits)")


class Recorder:
    """Per-sample outputs, filled by :meth:`record` from a state and its controls.

    The recorded state of sample j is the integrator's position ``q_j`` at ``t_j`` with the
    velocity synchronised to ``t_j`` (:func:`synchronised_velocity`), evaluated in
    continuous time on a copy of the model with "implicitfast" (under "discrete" MuJoCo's
    constraint forces are those of the implicit step, solved in the metric
    ``M + hD + h^2 K``, which with stiff servos on light pistons differs from the physical
    forces by ~10 %). The closure forces are those of rigid closures at that state
    (:func:`rigid_closure_forces`), not MuJoCo's soft-constraint ``efc_force`` of the
    state: that one lacks the ``Jdot qvel`` term and gets it, during stepping, from its
    Baumgarte spring ``-b J qvel - k r``, whose value at one state is not the constraint
    acceleration the steps realised (measured on the Tsai set: 0.6 % of peak off at every
    sample, for any timestep).
    """

    def __init__(self, m: mujoco.MjModel, ix: ModelIndex, closure_rows: np.ndarray, n: int):
        m = copy.deepcopy(m)
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        self.m, self.d, self.ix, self.rows = m, mujoco.MjData(m), ix, closure_rows
        self.d_probe = mujoco.MjData(m)  # for Jdot qvel (see _closure_jdot_qvel)
        z3 = np.zeros((n, 6, 3))
        self.out = {
            "actuator": np.zeros((n, m.nactuator)), "leg_length": np.zeros((n, 6)),
            "leg_rate": np.zeros((n, 6)), "position": np.zeros((n, 3)),
            "rotation": np.zeros((n, 3, 3)), "top_f": z3.copy(), "top_m": z3.copy(),
            "base_f": z3.copy(), "base_m": z3.copy(), "residual": np.zeros(n),
            "spin": np.zeros((n, 6)), "mount": np.zeros((n, 2)), "phi": np.zeros((n, 6)),
        }
        self.nut_rows = self.drive_rows = self.drive_dofs = None
        if ix.drive:  # drive train: nut force, motor speed (docs/drivetrain-notes.md)
            mujoco.mj_fwdPosition(m, self.d)
            gear, self.nut_rows = ix.drive_rows(m, self.d)
            self.drive_rows = np.concatenate([gear, self.nut_rows])
            self.drive_dofs = np.concatenate([ix.rotor_dofs, ix.screw_dofs])
            self.out["nut"] = np.zeros((n, 6))
            self.out["motor_speed"] = np.zeros((n, 6))

    def record(self, j: int, state: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        m, d, ix, o, rows = self.m, self.d, self.ix, self.out, self.rows
        mujoco.mj_setState(m, d, state, _FULLPHYSICS)
        d.qvel[:] = qvel
        d.ctrl[:] = ctrl
        mujoco.mj_forward(m, d)
        rigid_closure_forces(m, d, self.d_probe, self.drive_dofs, self.drive_rows)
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
            a = d.qpos[ix.leg_qpos[:, ix.spin]]  # spin hinge angle, zero at home
            o["phi"][j] = np.arctan2(np.sin(a), np.cos(a))
        if self.nut_rows is not None:
            # nut multiplier of the rigid solve: axial force of the nut on the piston, N
            o["nut"][j] = d.efc_force[self.nut_rows]
            o["motor_speed"][j] = d.qvel[ix.rotor_dofs]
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
            o["top_f"][j] = -d.efc_force[rows] @ Rb
        o["residual"][j] = np.abs(d.efc_pos[rows]).max()


def synchronised_velocity(v_k: np.ndarray, v_next: np.ndarray, v_at: float) -> np.ndarray:
    """Velocity at the sample time from two consecutive velocity states, (nv,).

    A state velocity belongs to ``t + v_at h`` (``_TIMING``: -1/2 for the leapfrog-type
    integrators, 0 for RK4), the next one to a step later; linear interpolation to ``t``
    (for leapfrog the mean of the two half-step velocities) is second-order accurate.
    """
    return v_k - v_at * (v_next - v_k)


def _closure_jdot_qvel(m: mujoco.MjModel, d: mujoco.MjData, probe: mujoco.MjData,
                       rows: np.ndarray, linear_dofs: np.ndarray | None = None,
                       linear_rows: np.ndarray | None = None) -> np.ndarray:
    """``Jdot qvel`` (nc,) of the closure rows at the state of ``d``.

    The second central difference of the residuals ``efc_pos`` along the constant-velocity
    path ``q(s) = q (+) s qvel`` (``mj_integratePos``): ``d2r/ds2 = Jdot qvel`` exactly since
    the path has zero acceleration. The step ``s`` moves the fastest coordinate by 1e-4
    (m or rad): truncation ~1e-8 relative, round-off ~1e-16 m / (1e-4 / |qvel|)^2.

    Drive train: the gear and nut rows (``linear_rows``) are linear in qpos, so their
    ``Jdot qvel`` is exactly 0, and the rotor and screw hinges (``linear_dofs``) enter no
    other row; they are left out of the step choice, since the rotor's ~1,600 rad/s would
    shrink ``s`` 1e4-fold and the round-off with it grow 1e8-fold (~200 N on NSRT's legs).
    """
    qv = d.qvel if linear_dofs is None else np.delete(d.qvel, linear_dofs)
    vmax = float(np.max(np.abs(qv))) if qv.size else 0.0
    if vmax == 0.0:
        return np.zeros(rows.size)
    s = 1e-4 / vmax
    r = []
    for sign in (1.0, -1.0):
        probe.qpos[:] = d.qpos
        mujoco.mj_integratePos(m, probe.qpos, d.qvel, sign * s)
        mujoco.mj_kinematics(m, probe)
        mujoco.mj_comPos(m, probe)
        mujoco.mj_tendon(m, probe)  # the drive train's nut rows need the tendon lengths
        mujoco.mj_makeConstraint(m, probe)
        r.append(probe.efc_pos[rows])
    out = (r[0] - 2.0 * d.efc_pos[rows] + r[1]) / (s * s)
    if linear_rows is not None:
        out[np.isin(rows, linear_rows)] = 0.0
    return out


def rigid_closure_forces(m: mujoco.MjModel, d: mujoco.MjData, probe: mujoco.MjData,
                         linear_dofs: np.ndarray | None = None,
                         linear_rows: np.ndarray | None = None) -> None:
    """Replace the soft closure forces of ``d`` (after ``mj_forward``) by rigid ones.

    With the state's applied forces (``qacc_smooth``: actuators, gravity, bias) the closure
    multipliers ``f`` are those that keep the closures' acceleration at that of rigid
    joints, ``J qacc = -Jdot qvel``: ``(J M^-1 J^T) f = -Jdot qvel - J qacc_smooth``;
    ``efc_force`` and ``qacc = qacc_smooth + M^-1 J^T f`` are overwritten so that
    ``mj_rnePostConstraint`` gives the matching body wrenches. These are the forces the
    simulation transmits: they agree with the momentum change the integrator realises over
    a step (central difference of the velocity states) to ~1e-5 of peak at 1 ms on the
    Tsai set (tests/test_simulate.py), falling with timestep^2; MuJoCo's soft ``efc_force``
    of the same state stays 0.6 % off. ``linear_dofs``, ``linear_rows``: the drive train's
    hinges and rows (:func:`_closure_jdot_qvel`).
    """
    rows = np.arange(d.nefc)  # closures only: no contacts or limits in the mechanism
    J = equality_jacobian(m, d)
    MiJt = np.zeros((rows.size, m.nv))
    mujoco.mj_solveM(m, d, MiJt, J)  # rows of (M^-1 J^T)^T
    rhs = -_closure_jdot_qvel(m, d, probe, rows, linear_dofs, linear_rows) - J @ d.qacc_smooth
    f = np.linalg.solve(J @ MiJt.T, rhs)
    d.efc_force[:d.nefc] = f
    d.qacc[:] = d.qacc_smooth + f @ MiJt

def rollout(m: mujoco.MjModel, d: mujoco.MjData, rec: Recorder, motion: Motion,
            ctrl: np.ndarray, ctrl_sample: np.ndarray, first: np.ndarray, h: np.ndarray,
            v_at: float, max_position_error: float,
            max_orientation_error: float) -> tuple[float, float]:
    """Step ``m`` from the state of ``d`` under the ``ctrl`` rows and record every sample.

    Parameters
    ----------
    m, d : the forward model and its initial state (ctrl of sample 0 already applied and
        ``mj_forward`` run)
    rec : Recorder filled in place, one row per sample of ``motion``
    ctrl : (S + 1, nu) ctrl rows per step; ctrl_sample : (N, nu) rows at the sample times
    first, h : step index of each sample and step lengths (s), from
        :func:`.control.step_times`
    v_at : the integrator's velocity time within a step (:data:`.control.TIMING`)
    max_position_error : m; max_orientation_error : rad; limits taken as instability

    Returns
    -------
    (setup, rollout) wall times, s: batch creation and the C stepping.
    """
    clock = time.perf_counter
    t = motion.t
    t0 = clock()
    nstep, nq = int(first[-1]), m.nq
    state = np.zeros(mujoco.mj_stateSize(m, _FULLPHYSICS))
    mujoco.mj_getState(m, d, state, _FULLPHYSICS)
    b = mjbatch.Batch(m, nsim=1, nthread=1)
    t_setup = clock() - t0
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
            qv = synchronised_velocity(st[k, 1 + nq:1 + nq + m.nv],
                                       st[k + 1, 1 + nq:1 + nq + m.nv], v_at)
            rec.record(j, st[k], qv, ctrl_sample[j])
        _check_tracking(rec, motion, j_done, j_end, max_position_error,
                        max_orientation_error)
        j_done = j_end
        prev = st[-1:]
    return t_setup, t_roll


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


def _check_tracking(rec: Recorder, motion: Motion, j0: int, j1: int,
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
