"""Forward simulation of the elastic hexapod along a motion (MuJoCo's elastic model).

docs/physics-notes.md, "Elastic legs" (MuJoCo side). The elastic forward model
(:func:`.forward_model.forward_spec` with ``elastic=True``; the nut rows stiffened as in
:func:`.ringdown.stiffen_nut_rows`) is stepped under the forward simulation's control: each
motor (and mount drive) a PD on the rigid exact inverse's motor angle and rate with its
feed-forward torque (:func:`nsrt_sim.driver.inverse`; the setpoints of :mod:`.control`
with the integrator's timing), the legs' gains from the RIGID mechanism's effective inertia
at the first sample (:func:`.forward_model.servo_gains`, as :func:`nsrt_sim.driver.simulate`).

- **Mount drives' gains along the motion**: the elevation and azimuth drives' gains follow
  the RIGID mechanism's effective inertia at every sample (:func:`mount_gains`, linearly
  interpolated to the steps), at the same bandwidth and damping. With the first sample's
  gains the azimuth drive's damping ``kv`` stays sized for the inertia at the first
  elevation while that inertia falls (NSRT: 6.8e4 kg m^2 at 5 deg, 541 kg m^2 at 90 deg),
  and in the elastic model, where the leg springs decouple the platform from the mount at
  high frequency, the drive's overdamped local mode (rate ``kv / J_local``, ``J_local`` the
  mount's inertia with the springs free) leaves RK4's real stability interval
  ``h |lambda| < 2.785``: a non-oscillatory divergence (docs/physics-notes.md, "Elastic
  legs", MuJoCo side). The legs' effective inertia (the rotor's) does not change along a
  motion (7e-4 on the NSRT slew), so their gains stay the first sample's.

- **Stiffness along the motion**: before every step each spring's ``jnt_stiffness`` is set
  to k(l) of :func:`nsrt_sim.params.stiffness.leg_stiffness` at the nut's place on the leg (the
  leg slide's qpos: the leg length with the spring relaxed), so k follows the motion;
  within a step it is constant (RK4 holds it over its stages).
- **Start**: the static equilibrium of the compliant mechanism at the first sample
  (:func:`.elastic.static_deflection` with ``hold = "servo"``: exact closures, the servo
  holding the feed-forward of the rigid gravity torques), at rest in the springs (the
  rigid inverse's joint rates for the rest).
- **Defaults**: :data:`.ringdown.ELASTIC_TIMESTEP` and :data:`.ringdown.ELASTIC_INTEGRATOR`
  (chosen by the ring-down test).

``rigid=True`` runs the rigid model (:func:`nsrt_sim.mjcf.build`) through the same loop,
from the rigid assembly, for differences: both share the soft closures' deflection and the
servo's tracking error, so the compliant run minus the rigid run is the legs' elastic
response.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from nsrt_sim.kinematics.rotations import matrix_to_rotvec, matrix_to_rpy
from nsrt_sim.loads.wrench import check_external_wrench, interpolate_wrench
from nsrt_sim.params.servo import ServoSpec, pd_gains
from nsrt_sim.params.stiffness import leg_stiffness

from ..params import PlatformParams
from ..results import Result
from ..trajectory import Motion
from . import elastic as _el
from . import external, forward_model
from .control import TIMING, ctrl_table, references, spline, step_grid, step_times
from .digital import DigitalServo, check_servo
from .forward import check_feedforward_torque
from .index import model_index
from .inverse import inverse
from .ringdown import ELASTIC_INTEGRATOR, ELASTIC_TIMESTEP, stiffen_nut_rows

__all__ = ["ElasticRun", "mount_gains", "simulate_elastic"]


@dataclass(frozen=True)
class ElasticRun:
    """Samples of a forward run (N samples of the motion).

    Attributes
    ----------
    t : (N,) s
    platform_offset : (N, 6) platform pose minus the commanded pose: origin position (m)
        and rotation vector of ``R R_cmd^T`` (rad), base coordinates
    spring_extension : (N, 6) m, the springs' qpos (zeros for the rigid run)
    leg_stiffness : (N, 6) N/m, the springs' k used in the step to the sample (zeros:
        rigid)
    leg_force : (N, 6) N, the springs' forces ``-k e - c edot`` along the legs (positive
        pushes the platform away, the sign of ``actuator_force``); None for the rigid run,
        which does not compute the nut's force
    motor_angle_error : (N, 6) rad, motor angle minus its setpoint (the leg slides', m,
        without a drive train)
    timestep : s; integrator : MuJoCo integrator; rigid : True for the rigid model
    result : the samples as a :class:`nsrt_sim.results.Result` (``actuator_force`` the
        springs' force ``-k e - c edot`` along the legs, the nut's force on the piston;
        rigid run: None there; ``leg_length`` nut place plus extension; ``motor_torque``,
        ``drive_torque`` the PD plus feed-forward at the sample state with the setpoints at
        the sample time; joint reactions None; ``extras``: ``platform_offset``,
        ``spring_extension``, ``leg_stiffness``)
    """

    t: np.ndarray
    platform_offset: np.ndarray
    spring_extension: np.ndarray
    leg_stiffness: np.ndarray
    leg_force: np.ndarray | None
    motor_angle_error: np.ndarray
    timestep: float
    integrator: str
    rigid: bool
    result: Result


def _check(params: PlatformParams, timestep: object, integrator: object, rigid: bool) -> None:
    if not rigid and params.stiffness is None:
        raise ValueError("params has no [stiffness] table: the legs are rigid (add the "
                         "table to the parameter file)")
    if integrator not in forward_model.INTEGRATORS:
        raise ValueError(f"integrator must be one of {list(forward_model.INTEGRATORS)}, got "
                         f"{integrator!r}")
    if not (isinstance(timestep, (int, float)) and math.isfinite(timestep) and timestep > 0):
        raise ValueError(f"timestep must be a finite number > 0 (s), got {timestep!r}")


def _qpos_map(rigid: mujoco.MjModel, m: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """qpos and dof addresses in ``m`` of every joint of ``rigid`` (by name), in the rigid
    model's qpos and dof order."""
    qa, da = [], []
    for j in range(rigid.njnt):
        jm = m.joint(rigid.joint(j).name)
        nq = {0: 7, 1: 4, 2: 1, 3: 1}[int(rigid.jnt_type[j])]
        nd = {0: 6, 1: 3, 2: 1, 3: 1}[int(rigid.jnt_type[j])]
        qa += list(range(int(jm.qposadr[0]), int(jm.qposadr[0]) + nq))
        da += list(range(int(jm.dofadr[0]), int(jm.dofadr[0]) + nd))
    return np.array(qa), np.array(da)


def simulate_elastic(params: PlatformParams, motion: Motion, *,
                     timestep: float = ELASTIC_TIMESTEP,
                     integrator: str = ELASTIC_INTEGRATOR,
                     servo_frequency: float = forward_model.DEFAULT_SERVO_FREQUENCY,
                     damping_ratio: float = forward_model.DEFAULT_DAMPING_RATIO,
                     rigid: bool = False,
                     external_wrench: np.ndarray | None = None,
                     feedforward_torque: np.ndarray | None = None,
                     servo: ServoSpec | None = None) -> ElasticRun:
    """Step the elastic (or, ``rigid=True``, the rigid) model along ``motion``.

    Parameters
    ----------
    params : PlatformParams, with a ``[stiffness]`` table (unless ``rigid``)
    motion : Motion; the timestep must divide every sample interval
    timestep : s; integrator : one of :data:`.forward_model.INTEGRATORS`
    servo_frequency : Hz; damping_ratio : dimensionless (the PD gains)
    rigid : the rigid model, from the rigid assembly
    external_wrench : (N, 6) or None; force (N) then moment (N m) ON the platform about its
        origin, base coordinates, at the motion's samples: a disturbance the servo alone
        resists (not in the feed-forward), linearly interpolated to every step's
        feed-forward time and applied as the platform's ``xfrc_applied``, converted on the
        reference pose (as :func:`.forward.simulate`); the start is the equilibrium
        without it
    feedforward_torque : (N, 6) or (N, 8) or None; the feed-forward in place of the rigid
        exact inverse's, as :func:`.forward.simulate` takes it (setpoints and start from
        the exact inverse)
    servo : ServoSpec or None; the digital leg servo of :mod:`.digital` on this plant
        instead of the continuous PD (as :func:`.forward.simulate`; the linear encoder reads
        the leg, slide plus spring); the result's ``motor_torque`` is then the held command
        and its extras and meta carry the servo's records (``commanded_torque``,
        ``encoder_reading``, ``saturated``, ``motor_angle``; ``meta["servo"]``)

    Returns
    -------
    ElasticRun

    Raises
    ------
    ValueError
        Bad options (naming them), no ``[stiffness]`` table, a timestep that does not divide
        the sample intervals.
    """
    _check(params, timestep, integrator, rigid)
    t = motion.t
    n = len(motion)
    nsub = step_grid(t, timestep) if n > 1 else np.zeros(0, int)
    ff_given = check_feedforward_torque(feedforward_torque, n, params.fixed_mount)
    steps = None if servo is None else check_servo(servo, params, timestep)
    inv = inverse(params, motion, "upu")
    rig, gains, ix_r = _rigid_gains(params, inv, timestep, integrator, servo_frequency,
                                    damping_ratio)
    m = rig if rigid else _elastic_model(params, timestep, integrator)
    kp_s, kv_s = _gain_table(rig, inv, gains, servo_frequency, damping_ratio)
    m.actuator_biasprm[:, 1] = -kp_s[0]
    m.actuator_biasprm[:, 2] = -kv_s[0]
    ix = model_index(m)
    d = _start(params, motion, inv, rig, m, ix, rigid, servo_frequency, damping_ratio)
    pos_at, vel_at, ff_at, _ = TIMING[integrator]
    first, h, tau = step_times(t, nsub, timestep)
    rotor = ix_r.rotor_qpos if ix_r.drive else None
    ctrl = ctrl_table(m, *references(motion, inv, params.fixed_mount, tau + pos_at * h,
                                     tau + vel_at * h, tau + ff_at * h, rotor))
    refs = references(motion, inv, params.fixed_mount, t, t, t, rotor)
    if ff_given is not None:  # the given feed-forward's columns, interpolated as the exact
        cols = m.actuator_ctrladr[:ff_given.shape[1]] + 2
        ctrl[:, cols] = spline(t, ff_given, tau + ff_at * h)
        refs[2][:, :ff_given.shape[1]] = ff_given
    xfrc = (None if external_wrench is None else
            _wrench_rows(external_wrench, t, tau + ff_at * h, rig, ix_r, inv))
    ctl = None
    if servo is not None:
        ctl = _digital(servo, params, motion, inv, m, ix, gains, ff_given, steps, timestep,
                       ff_at, ix_r.rotor_qpos)
    rec = _Samples(params, motion, m, ix, gains, rigid, refs, kp_s, kv_s)
    sched = None if ix.fixed else (_at_steps(t, kp_s, tau), _at_steps(t, kv_s, tau))
    _step_all(params, m, d, ix, rigid, ctrl, xfrc, first, tau, h, rec, ctl, sched)
    return rec.run(params, motion, inv, timestep, integrator, servo_frequency,
                   damping_ratio, ctl)


def _digital(servo: ServoSpec, params: PlatformParams, motion: Motion, inv: Result,
             m: mujoco.MjModel, ix, gains, ff_given: np.ndarray | None, steps: int,
             timestep: float, ff_at: float, inv_rotor: np.ndarray) -> DigitalServo:
    """The digital servo of the run (:mod:`.digital`), the plant's friction on."""
    ff = (ff_given[:, :6] if ff_given is not None
          else inv.motor_torque if ix.drive else inv.actuator_force)
    if servo.kp is not None:
        kp, kv = np.full(6, servo.kp), np.full(6, servo.kv)
    else:
        kp, kv = pd_gains(gains.effective_inertia[:6], servo.bandwidth, servo.damping_ratio)
    ctl = DigitalServo(servo, params, motion, inv, m, ix, kp, kv, ff, steps, timestep,
                       ff_at, inv_rotor)
    ctl.enable_friction()
    return ctl


def _step_all(params: PlatformParams, m: mujoco.MjModel, d: mujoco.MjData, ix,
              rigid: bool, ctrl: np.ndarray, xfrc: np.ndarray | None, first: np.ndarray,
              tau: np.ndarray, h: np.ndarray, rec: _Samples,
              ctl: DigitalServo | None,
              sched: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """Step the model through the samples, the springs' k following the motion, under
    the continuous PD (``ctl`` None) or the digital servo; ``rec`` records each sample;
    ``sched``: the mount drives' (kp, kv) at every step, (nstep, 2) each, or None."""
    spring_j = (np.array([m.dof_jntid[k] for k in ix.spring_dofs]) if not rigid
                else np.zeros(0, int))
    k_now = np.zeros(6)
    if not rigid:
        k_now = leg_stiffness(params.stiffness, d.qpos[ix.slide_qpos])
    sample_of = dict(zip(first.tolist(), range(first.size), strict=True))
    nstep = int(first[-1])
    for s in range(nstep + 1):
        if ctl is not None and s % ctl.steps == 0:  # an update holds from this step on
            d.ctrl[:] = ctrl[s]
            ctl.update(d)
        j = sample_of.get(s)
        if j is not None:
            rec.record(j, d, k_now, ctl)
        if s == nstep:
            break
        if not rigid:
            k_now = leg_stiffness(params.stiffness, d.qpos[ix.slide_qpos])
            m.jnt_stiffness[spring_j] = k_now
        if ctl is None:
            d.ctrl[:] = ctrl[s]
        if xfrc is not None:
            d.xfrc_applied[ix.platform] = xfrc[s]
        if sched is not None:
            m.actuator_biasprm[6:8, 1] = -sched[0][s]
            m.actuator_biasprm[6:8, 2] = -sched[1][s]
        t_before = d.time
        mujoco.mj_step(m, d)
        # an unstable step makes MuJoCo reset the data (its time goes back to 0)
        if not np.all(np.isfinite(d.qpos)) or not d.time > t_before:
            raise RuntimeError(f"elastic forward run diverged at t = {tau[s] + h[s]:.6g} s")
    if ctl is not None:
        ctl.finish(d)


def _wrench_rows(external_wrench: np.ndarray, t: np.ndarray, t_x: np.ndarray,
                 rig: mujoco.MjModel, ix_r, inv: Result) -> np.ndarray:
    """The platform's ``xfrc_applied`` rows at the steps' feed-forward times ``t_x`` (s)
    of the wrench sampled at ``t`` (checked), converted on the reference frames."""
    wext = check_external_wrench(external_wrench, t.size)
    rot, off = external.reference_frames(rig, ix_r.base, ix_r.platform, inv.extras["qpos"])
    return external.xfrc_rows(interpolate_wrench(t, wext, t_x),
                              interpolate_wrench(t, rot, t_x),
                              interpolate_wrench(t, off, t_x))


def _rigid_gains(params: PlatformParams, inv: Result, timestep: float, integrator: str,
                 servo_frequency: float, damping_ratio: float):
    """The rigid forward model, its servo gains at the first sample (the RIGID mechanism's
    effective inertia) and its index."""
    rig = forward_model.build_model(params, "upu", timestep=timestep, integrator=integrator)
    d_r = mujoco.MjData(rig)
    d_r.qpos[:] = inv.extras["qpos"][0]
    gains = forward_model.servo_gains(rig, d_r, servo_frequency=servo_frequency,
                                      damping_ratio=damping_ratio)
    return rig, gains, model_index(rig)


def mount_gains(rig: mujoco.MjModel, qpos: np.ndarray, *, servo_frequency: float,
                damping_ratio: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mount drives' PD gains at each of N rigid-model states.

    Parameters
    ----------
    rig : the rigid forward model (:func:`.forward_model.build_model`), with a mount
    qpos : (N, nq) its states (the rigid exact inverse's ``extras["qpos"]``)
    servo_frequency : Hz; damping_ratio : dimensionless

    Returns
    -------
    kp : (N, 2) N m/rad; kv : (N, 2) N m s/rad; inertia : (N, 2) kg m^2, the effective
        inertia of the elevation and azimuth drives (:func:`.forward_model.servo_gains`,
        actuator order)
    """
    d = mujoco.MjData(rig)
    inertia = np.zeros((len(qpos), 2))
    for j, q in enumerate(qpos):
        d.qpos[:] = q
        inertia[j] = forward_model.servo_gains(
            rig, d, servo_frequency=servo_frequency,
            damping_ratio=damping_ratio).effective_inertia[6:8]
    kp, kv = pd_gains(inertia, servo_frequency, damping_ratio)
    return kp, kv, inertia


def _gain_table(rig: mujoco.MjModel, inv: Result, gains, servo_frequency: float,
                damping_ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Every actuator's (kp, kv) at every sample, (N, na) each: the first sample's gains,
    the mount drives' following the motion (:func:`mount_gains`)."""
    qpos = inv.extras["qpos"]
    kp = np.tile(gains.kp, (len(qpos), 1))
    kv = np.tile(gains.kv, (len(qpos), 1))
    if kp.shape[1] > 6:
        kp[:, 6:8], kv[:, 6:8], _ = mount_gains(rig, qpos, servo_frequency=servo_frequency,
                                                damping_ratio=damping_ratio)
    return kp, kv


def _at_steps(t: np.ndarray, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """The mount columns of ``x`` (N, na) at the step start times ``tau`` (s), linearly
    interpolated: (nstep, 2)."""
    if t.size == 1:
        return np.tile(x[0, 6:8], (tau.size, 1))
    return np.stack([np.interp(tau, t, x[:, c]) for c in (6, 7)], axis=1)


def _elastic_model(params: PlatformParams, timestep: float, integrator: str
                   ) -> mujoco.MjModel:
    """The elastic forward model, its nut rows stiffened, unused stages off."""
    m = forward_model.forward_spec(params, "upu", timestep=timestep,
                                   integrator=integrator, elastic=True).compile()
    stiffen_nut_rows(m, params, "upu")
    m.opt.disableflags |= forward_model.unused_stages(m)
    return m


def _start(params: PlatformParams, motion: Motion, inv: Result, rig: mujoco.MjModel,
           m: mujoco.MjModel, ix, rigid: bool, servo_frequency: float,
           damping_ratio: float) -> mujoco.MjData:
    """The state at the first sample: the rigid assembly, or (elastic) the compliant static
    equilibrium under the servo, at rest in the springs."""
    qa, da = _qpos_map(rig, m)
    d = mujoco.MjData(m)
    d.qpos[qa] = inv.extras["qpos"][0]
    d.qvel[da] = inv.extras["qvel"][0]
    if not rigid:
        pose0 = np.concatenate([motion.position[0], matrix_to_rpy(motion.rotation[0])])
        e0 = None if params.fixed_mount else float(motion.elevation[0])
        su = _el._setup(params, pose0, e0, float(motion.azimuth[0]), "servo",
                        servo_frequency, damping_ratio)
        eq = _el._solve(su, np.zeros(6))[0]
        d.qpos[:] = eq.qpos
        d.qvel[ix.spring_dofs] = 0.0
    return d


class _Samples:
    """The recorded samples of one run (N samples), filled by :meth:`record`."""

    def __init__(self, params: PlatformParams, motion: Motion, m: mujoco.MjModel, ix,
                 gains, rigid: bool, refs: tuple[np.ndarray, np.ndarray, np.ndarray],
                 kp: np.ndarray, kv: np.ndarray):
        n = len(motion)
        self.kp, self.kv = kp, kv  # (N, na) the gains at each sample
        self.motion, self.ix, self.gains, self.rigid = motion, ix, gains, rigid
        self.ref_pos, self.ref_vel, self.ref_ff = refs
        self.motors = ix.rotor_qpos if ix.drive else ix.slide_qpos
        self.act_q = np.concatenate([self.motors] + ([ix.mount_qpos] if not ix.fixed else []))
        self.act_d = np.concatenate([ix.rotor_dofs if ix.drive else ix.slide_dofs]
                                    + ([ix.mount_dofs] if not ix.fixed else []))
        self.off, self.e, self.k, self.err = (np.zeros((n, 6)) for _ in range(4))
        self.len, self.rate, self.force = (np.zeros((n, 6)) for _ in range(3))
        self.act = np.zeros((n, self.act_q.size))
        self.spin, self.spin_rate, self.motor_speed = (np.zeros((n, 6)) for _ in range(3))
        self.c_spring = m.dof_damping[ix.spring_dofs] if not rigid else np.zeros(6)
        self.servo = {k: np.zeros((n, 6), bool if k == "saturated" else float)
                      for k in ("commanded_torque", "encoder_reading", "saturated",
                                "motor_angle")}
        self.Rq = np.zeros(9)
        self.R_home = np.asarray(params.home_rotation, dtype=float)

    def record(self, j: int, d: mujoco.MjData, k_now: np.ndarray,
               ctl: DigitalServo | None = None) -> None:
        """Sample ``j`` from the state ``d``; ``k_now`` (6,) N/m the springs' k; ``ctl`` the
        digital servo (its held command is the legs' torque), or None."""
        ix, motion = self.ix, self.motion
        mujoco.mju_quat2Mat(self.Rq, d.qpos[ix.plat_qpos[3:]])
        R = self.R_home @ self.Rq.reshape(3, 3)
        self.off[j, :3] = d.qpos[ix.plat_qpos[:3]] - motion.position[j]
        self.off[j, 3:] = matrix_to_rotvec(R @ motion.rotation[j].T)
        self.len[j] = d.qpos[ix.slide_qpos]
        self.rate[j] = d.qvel[ix.slide_dofs]
        if not self.rigid:
            self.e[j] = d.qpos[ix.spring_qpos]
            self.k[j] = k_now
            self.len[j] += self.e[j]
            self.rate[j] += d.qvel[ix.spring_dofs]
            self.force[j] = -k_now * self.e[j] - self.c_spring * d.qvel[ix.spring_dofs]
        self.err[j] = d.qpos[self.motors] - self.ref_pos[j, :6]
        self.act[j] = (self.ref_ff[j] + self.kp[j] * (self.ref_pos[j] - d.qpos[self.act_q])
                       + self.kv[j] * (self.ref_vel[j] - d.qvel[self.act_d]))
        self.spin[j] = d.qpos[ix.leg_qpos[:, ix.spin]]
        self.spin_rate[j] = d.qvel[ix.leg_dofs[:, ix.spin]]
        if ix.drive:
            self.motor_speed[j] = d.qvel[ix.rotor_dofs]
        if ctl is not None:
            self.act[j, :6] = ctl.command
            self.servo["commanded_torque"][j] = ctl.command
            self.servo["encoder_reading"][j] = ctl.reading
            self.servo["saturated"][j] = ctl.sat
            self.servo["motor_angle"][j] = d.qpos[self.motors]

    def run(self, params: PlatformParams, motion: Motion, inv: Result, timestep: float,
            integrator: str, servo_frequency: float, damping_ratio: float,
            ctl: DigitalServo | None = None) -> ElasticRun:
        """The :class:`ElasticRun` of the recorded samples (``ctl``: the digital servo's
        records too)."""
        ix, gains, rigid, t = self.ix, self.gains, self.rigid, motion.t
        res = Result(
            t=np.array(t), actuator_force=None if rigid else self.force, leg_length=self.len,
            leg_rate=self.rate, drive_torque=None if ix.fixed else self.act[:, 6:8],
            passive_rotation_rate=self.spin_rate, passive_rotation=self.spin,
            motor_torque=self.act[:, :6] if ix.drive else None,
            motor_speed=self.motor_speed if ix.drive else None,
            position_error=np.linalg.norm(self.off[:, :3], axis=1),
            orientation_error=np.linalg.norm(self.off[:, 3:], axis=1),
            leg_length_error=self.len - inv.leg_length,
            extras={"platform_offset": self.off, "spring_extension": self.e,
                    "leg_stiffness": self.k, "feedforward_motor_torque": inv.motor_torque},
            meta={"engine": "mujoco", "mode": "forward-elastic" if not rigid else "forward",
                  "variant": "upu", "mujoco": mujoco.__version__, "params": params.name,
                  "params_sha256": params.sha256, "motion": motion.name,
                  "timestep": timestep, "integrator": integrator,
                  "servo_frequency": servo_frequency, "damping_ratio": damping_ratio,
                  "condition_kind": None,
                  "kp": dict(zip(gains.names, gains.kp.tolist(), strict=True)),
                  "kv": dict(zip(gains.names, gains.kv.tolist(), strict=True))})
        if ctl is not None:
            res.extras.update(self.servo, motor_work=ctl.work.copy(),
                              encoder_leg_length=ctl.leg_length_of(
                                  self.servo["encoder_reading"]))
            res.meta["servo"] = ctl.meta()
        return ElasticRun(np.array(t), self.off, self.e, self.k, None if rigid else self.force,
                          self.err, float(timestep), str(integrator), bool(rigid), res)
