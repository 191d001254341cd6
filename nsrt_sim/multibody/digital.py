"""The digital leg servo on the MuJoCo plant: sampled PD(+I), encoder, saturation, friction.

docs/physics-notes.md section 14. :class:`DigitalServo` is the controller of one run: it
updates every ``1 / rate`` s from the plant's state and holds the motor torque between
updates (zero-order hold); its feedback is the motor encoder, quantised to
``counts_per_rev`` (or a linear encoder on each leg), its velocity the difference of two
readings (with a linear encoder and a drive train: of two motor angles, the dual loop; the
PD on the far side of the compliant legs alone is unstable); the command is the
feed-forward plus the PD (and integral) terms in motor coordinates, plus the friction law
when ``friction_compensation`` is on, saturated at the ``[motor]`` peak torque. The plant's
friction at each motor (:func:`friction_bound`, :func:`friction_torque`) is MuJoCo's
friction loss on the rotor hinge (a soft constraint: it also holds static friction, up to
the same bound) plus a viscous damper; the friction bound includes the drive train's
load-dependent efficiency loss, set at every update.

:func:`run_rigid` steps the rigid plant between updates with ``mujoco.mj_step(m, d,
nstep=k)``; :func:`nsrt_sim.multibody.elastic_forward.simulate_elastic` drives the
compliant plant with the same controller. The mount drives keep the forward simulation's
PD on their setpoints, which change at the servo's updates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from nsrt_sim.params.drive_specs import MotorSpec
from nsrt_sim.params.servo import ServoSpec

from ..params import PlatformParams
from ..results import Result
from ..trajectory import Motion
from .control import hermite, spline
from .errors import SimulationError, SimulationOptionError
from .index import ModelIndex
from .record import Recorder

__all__ = ["DigitalServo", "FrictionLaw", "check_servo", "friction_bound", "friction_law",
           "friction_torque", "quantise", "record_run", "rotor_friction", "run_rigid",
           "servo_command", "DigitalRun"]

_D = mujoco.mjtDisableBit
_FRICTION_DOF = int(mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)


@dataclass(frozen=True)
class FrictionLaw:
    """The drive train's friction at each motor (docs/physics-notes.md section 14).

    Attributes
    ----------
    coulomb : N m, T_c; viscous : N m s/rad, b
    motoring : 1 / (eta_g eta_s) - 1, the loss per unit load torque when the motor drives
        the load (T_L w >= 0)
    backdrive : 1 - eta_b, the loss per unit load torque when the load drives the motor
    """

    coulomb: float = 0.0
    viscous: float = 0.0
    motoring: float = 0.0
    backdrive: float = 0.0

    @property
    def none(self) -> bool:
        """True if the law has no friction at all."""
        return not (self.coulomb or self.viscous or self.motoring or self.backdrive)


def friction_law(motor: MotorSpec | None) -> FrictionLaw:
    """The :class:`FrictionLaw` of a ``[motor]`` table (no friction without one)."""
    if motor is None:
        return FrictionLaw()
    return FrictionLaw(motor.coulomb_torque, motor.viscous,
                       1.0 / (motor.gear_efficiency * motor.screw_efficiency) - 1.0,
                       1.0 - motor.backdrive_efficiency)


def friction_bound(law: FrictionLaw, load_torque: np.ndarray, speed: np.ndarray
                   ) -> np.ndarray:
    """The dry friction's magnitude at the motor, ``T_c + c |T_L|`` (N m).

    Parameters
    ----------
    law : FrictionLaw
    load_torque : (...,) N m, ``T_L = p F / (2 pi N)`` of the nut force F
    speed : (...,) rad/s, the motor speed w; ``c = law.motoring`` where ``T_L w >= 0``, else
        ``law.backdrive`` (the regimes of :func:`nsrt_sim.studies.sizing.ratings.motor_torque`)

    Returns
    -------
    (...,) N m, >= 0
    """
    tl = np.asarray(load_torque, dtype=float)
    c = np.where(tl * np.asarray(speed, dtype=float) >= 0.0, law.motoring, law.backdrive)
    return law.coulomb + c * np.abs(tl)


def friction_torque(law: FrictionLaw, load_torque: np.ndarray, speed: np.ndarray
                    ) -> np.ndarray:
    """The sliding friction's torque at the motor that the motor must overcome (N m):
    ``sign(w) friction_bound + b w``, same shapes as ``speed`` (0 bound at w = 0)."""
    w = np.asarray(speed, dtype=float)
    return np.sign(w) * friction_bound(law, load_torque, w) + law.viscous * w


def quantise(x: np.ndarray, step: float | None) -> np.ndarray:
    """An encoder's reading of ``x``: ``step floor(x / step)`` (``x`` itself for None)."""
    if step is None:
        return x
    return step * np.floor(x / step)


def servo_command(ff: np.ndarray, e: np.ndarray, edot: np.ndarray, integral: np.ndarray,
                  comp: np.ndarray, kp: np.ndarray, kv: np.ndarray, ki: np.ndarray,
                  peak: float) -> tuple[np.ndarray, np.ndarray]:
    """One update's motor torque (reference form; :class:`DigitalServo` computes the same).

    Parameters
    ----------
    ff : (6,) N m, feed-forward; e, edot : (6,) rad and rad/s, the motor-angle error and its
        rate (setpoint minus reading); integral : (6,) rad s, the error's integral
    comp : (6,) N m, the friction compensation (zeros without)
    kp, kv, ki : (6,) N m/rad, N m s/rad, N m/(rad s)
    peak : N m, the saturation (inf: none)

    Returns
    -------
    command : (6,) N m, ``clip(ff + kp e + kv edot + ki integral + comp, -peak, peak)``
    saturated : (6,) bool, where the unclipped torque exceeds ``peak``
    """
    u = ff + kp * e + kv * edot + ki * integral + comp
    return np.clip(u, -peak, peak), np.abs(u) > peak


def check_servo(servo: object, params: PlatformParams, timestep: float) -> int:
    """Steps per servo update (``timestep`` s divides the period); raises
    :class:`SimulationOptionError` naming the bad part."""
    if not isinstance(servo, ServoSpec):
        raise SimulationOptionError(f"simulate: servo must be a ServoSpec or None, got "
                                    f"{type(servo).__name__}")
    if servo.counts_per_rev is not None and params.drive is None:
        raise SimulationOptionError("simulate: servo counts_per_rev needs a drive train "
                                    "(the params have no [drive] table)")
    k = round(servo.period / timestep)
    if k < 1 or abs(k * timestep - servo.period) > 1e-9 * servo.period:
        raise SimulationOptionError(
            f"simulate: servo rate {servo.rate:g} Hz: its period {servo.period:.6g} s must "
            f"be a whole number of timesteps ({timestep:.6g} s)")
    return int(k)


@dataclass(frozen=True)
class _Feedback:
    """What the encoder reads: qpos and dof addresses (6, j), summed per leg; its quantum;
    motor radians per unit of reading (1 for the motor encoder, 2 pi N / p for a linear
    one, 1 without a drive train); ``per_m`` motor radians per metre of leg."""

    qpos: np.ndarray
    dofs: np.ndarray
    step: float | None
    gain: float
    linear: bool
    per_m: float


def _feedback(servo: ServoSpec, params: PlatformParams, ix: ModelIndex) -> _Feedback:
    drive = params.drive
    per_m = 1.0 if drive is None else 2 * math.pi * drive.gear_ratio / drive.screw_lead
    leg_q, leg_d = ix.slide_qpos[:, None], ix.slide_dofs[:, None]
    if ix.elastic:  # the leg is the slide plus the spring
        leg_q = np.stack([ix.slide_qpos, ix.spring_qpos], -1)
        leg_d = np.stack([ix.slide_dofs, ix.spring_dofs], -1)
    if servo.linear_encoder_resolution is not None or not ix.drive:
        return _Feedback(leg_q, leg_d, servo.linear_encoder_resolution, per_m, True, per_m)
    cpr = servo.counts_per_rev
    step = None if cpr is None or math.isinf(cpr) else 2 * math.pi / cpr
    return _Feedback(ix.rotor_qpos[:, None], ix.rotor_dofs[:, None], step, 1.0, False,
                     per_m)


class DigitalServo:
    """The leg controller of one run (module docstring); call :meth:`update` at steps
    0, k, 2k, ... of the plant ``m``, ``d`` (``k`` from :func:`check_servo`).

    Parameters
    ----------
    servo : ServoSpec
    params : PlatformParams (``[motor]``: saturation and friction; ``[drive]``: the encoder)
    motion : Motion; inv : its exact inverse (setpoints, load torque)
    m, ix : the plant and its index; its leg actuators' PD gains are set to zero here (the
        servo's torque is their feed-forward input)
    kp, kv : (6,) the legs' gains in motor coordinates (N m/rad, N m s/rad; N/m, N s/m
        without a drive train)
    ff : (N, 6) the feed-forward at the motion's samples (N m; N without a drive train)
    steps : steps per update; timestep : s; ff_at : the integrator's feed-forward time in
        a step (:data:`.control.TIMING`)
    inv_rotor_qpos : (6,) the rotor hinges' addresses in ``inv.extras["qpos"]`` (the rigid
        model's), when ``m`` is another model (the elastic one); default ``ix``'s
    """

    def __init__(self, servo: ServoSpec, params: PlatformParams, motion: Motion, inv: Result,
                 m: mujoco.MjModel, ix: ModelIndex, kp: np.ndarray, kv: np.ndarray,
                 ff: np.ndarray, steps: int, timestep: float, ff_at: float,
                 inv_rotor_qpos: np.ndarray | None = None):
        self.spec, self.m, self.steps = servo, m, steps
        self._inv_rotor = ix.rotor_qpos if inv_rotor_qpos is None else inv_rotor_qpos
        T = self.period = steps * timestep
        self.fb = _feedback(servo, params, ix)
        self.kp, self.kv = np.array(kp, dtype=float), np.array(kv, dtype=float)
        self.ki = self.kp * 2 * math.pi * servo.integral
        motor = params.motor if ix.drive else None
        self.peak = math.inf if motor is None else motor.peak_torque
        self.law = friction_law(motor)
        self.ff_cols = m.actuator_ctrladr[:6] + 2
        m.actuator_biasprm[:6, 1:3] = 0.0  # the legs: torque = the held command
        self.rotor_dofs = ix.rotor_dofs
        n_up = int((motion.t[-1] - motion.t[0]) / T + 1e-9) + 2
        tk = motion.t[0] + T * np.arange(n_up)
        self.t = tk
        self._tables(params, motion, inv, ff, tk, T, timestep, ff_at, ix)
        self._ix, self._h = ix, timestep
        self._fold(ix)
        self.integral = np.zeros(6)
        self.sat = np.zeros(6, bool)
        self.sat_updates = np.zeros(6, int)
        self.reading = self.prev = None
        self.command = np.zeros(6)
        self.k = 0

    def _tables(self, params: PlatformParams, motion: Motion, inv: Result, ff: np.ndarray,
                tk: np.ndarray, T: float, timestep: float, ff_at: float,
                ix: ModelIndex) -> None:
        """Setpoints (at the updates and a period before), feed-forward (at the hold's
        mean force time), load torque and compensation per update."""
        t = motion.t
        if self.fb.linear:
            y, ydot = inv.leg_length, inv.leg_rate
        else:
            y, ydot = inv.extras["qpos"][:, self._inv_rotor], inv.motor_speed
        pos, _ = hermite(t, y, ydot, tk)
        prev, _ = hermite(t, y, ydot, tk - T)
        self.pos_ref, self.vel_ref = pos, (pos - prev) / T
        self.dual = self.fb.linear and ix.drive  # velocity from the motor (dual loop)
        self.gv = self.fb.gain
        if self.dual:
            y, ydot = inv.extras["qpos"][:, self._inv_rotor], inv.motor_speed
            self.vel_ref = (hermite(t, y, ydot, tk)[0] - hermite(t, y, ydot, tk - T)[0]) / T
            self.gv = 1.0
        # the held torque acts in the steps' force times t_k + (ff_at + i) h, i < steps
        self.ff = spline(t, ff, tk + ff_at * timestep + (T - timestep) / 2)
        self.load = np.zeros((tk.size, 6))
        self.comp = np.zeros((tk.size, 6))
        if ix.drive:
            d = params.drive
            self.load = spline(t, inv.actuator_force, tk) * d.screw_lead / (
                2 * math.pi * d.gear_ratio)
            if self.spec.friction_compensation:
                w_ref = hermite(t, inv.extras["qpos"][:, self._inv_rotor], inv.motor_speed,
                                tk)[1]
                self.comp = friction_torque(self.law, self.load, w_ref)
        y0 = hermite(t, y, ydot, t[:1])[0][0]
        self.leg0 = (inv.leg_length[0], y0)  # homing: the first sample's setpoint
        self.offset = np.array(params.leg_length_offset, dtype=float)

    def enable_friction(self) -> None:
        """Give the plant its friction (:func:`_enable_friction`; nothing without a drive
        train or a ``[motor]`` table). Call it after building the run's
        :class:`.record.Recorder`, whose model must have none (it adds the friction to
        the recorded rotor torque itself)."""
        if self._ix.drive and not self.law.none:
            _enable_friction(self.m, self._ix, self.law, self._h)

    def _fold(self, ix: ModelIndex) -> None:
        """The update's constant parts folded into per-update tables: with the reading r
        and the velocity source y (the reading, or the motor angle in the dual loop) and its
        value a period before, ``u = A_k - c_r r - c_v (y - y_prev)`` (+ the integral),
        ``A_k = ff_k + comp_k + kp g pos_k + kv g_v vel_k``, ``c_r = kp g``, ``c_v = kv g_v
        / T`` (:func:`servo_command`'s terms regrouped: equal to round-off)."""
        g, gv, T = self.fb.gain, self.gv, self.period
        self.A = (self.ff + self.comp + self.kp * g * self.pos_ref
                  + self.kv * gv * self.vel_ref)
        self.c_r, self.c_v = self.kp * g, self.kv * gv / T
        bm = self.law.coulomb + self.law.motoring * np.abs(self.load)
        bb = self.law.coulomb + self.law.backdrive * np.abs(self.load)
        self.bound_m, self.bound_b = bm, bb
        self.friction = bool(self.rotor_dofs.size) and not self.law.none
        self.q1 = self.fb.qpos[:, 0] if self.fb.qpos.shape[1] == 1 else None
        self.inv_step = None if self.fb.step is None else 1.0 / self.fb.step
        self.angle_q = ix.rotor_qpos if ix.drive else ix.slide_qpos
        self.work = np.zeros(6)
        self.angle = None

    def read(self, d: mujoco.MjData) -> np.ndarray:
        """The encoder reading (6,) at the state of ``d``: rad, or m (linear encoder)."""
        x = d.qpos[self.fb.qpos].sum(axis=1)
        return quantise(x, self.fb.step)

    def _start(self, d: mujoco.MjData) -> None:
        """The velocity source a period before the start, from the start's velocity."""
        if self.dual:
            self.prev = d.qpos[self.angle_q] - self.period * d.qvel[self._ix.rotor_dofs]
        else:
            x0 = d.qpos[self.fb.qpos].sum(axis=1)
            v0 = d.qvel[self.fb.dofs].sum(axis=1)
            self.prev = quantise(x0 - self.period * v0, self.fb.step)
        self.angle = d.qpos[self.angle_q]

    def update(self, d: mujoco.MjData) -> None:
        """The next update at the state of ``d``: reads, computes, writes the held torque
        into ``d.ctrl`` and (friction on) the friction bound into the plant; adds the last
        held torque's work. The folded form of :meth:`update_reference`."""
        k = self.k
        if self.prev is None:
            self._start(d)
        x = d.qpos[self.q1] if self.q1 is not None else d.qpos[self.fb.qpos].sum(axis=1)
        r = x if self.inv_step is None else self.fb.step * np.floor(x * self.inv_step)
        y = d.qpos[self.angle_q] if self.dual else r
        u = self.A[k] - self.c_r * r - self.c_v * (y - self.prev)
        if self.ki[0]:
            if k > 0:  # conditional integration: none while saturated
                e = self.fb.gain * (self.pos_ref[k] - r)
                self.integral += np.where(self.sat, 0.0, self.period * e)
            u += self.ki * self.integral
        if self.peak != math.inf:
            cmd = np.minimum(np.maximum(u, -self.peak), self.peak)
            self.sat = cmd != u
            self.sat_updates += self.sat
        else:
            cmd = u
        d.ctrl[self.ff_cols] = cmd
        if self.friction:
            w = d.qvel[self.rotor_dofs]
            self.m.dof_frictionloss[self.rotor_dofs] = np.where(
                self.load[k] * w >= 0.0, self.bound_m[k], self.bound_b[k])
        self._account(d, x)
        self.prev, self.reading, self.command = y, r, cmd
        self.k = k + 1

    def update_reference(self, d: mujoco.MjData) -> None:
        """:meth:`update` in its plain form (:func:`servo_command`, :func:`friction_bound`),
        the reference the folded form is tested against."""
        k, T = self.k, self.period
        if self.prev is None:
            self._start(d)
        r = self.read(d)
        y = d.qpos[self.angle_q] if self.dual else r
        e = self.fb.gain * (self.pos_ref[k] - r)
        edot = self.gv * (self.vel_ref[k] - (y - self.prev) / T)
        if self.ki[0] and k > 0:  # conditional integration: none while saturated
            self.integral += np.where(self.sat, 0.0, T * e)
        cmd, self.sat = servo_command(self.ff[k], e, edot, self.integral, self.comp[k],
                                      self.kp, self.kv, self.ki, self.peak)
        self.sat_updates += self.sat
        d.ctrl[self.ff_cols] = cmd
        if self.friction:
            self.m.dof_frictionloss[self.rotor_dofs] = friction_bound(
                self.law, self.load[k], d.qvel[self.rotor_dofs])
        self._account(d, d.qpos[self.fb.qpos].sum(axis=1))
        self.prev, self.reading, self.command = y, r, cmd
        self.k = k + 1

    def _account(self, d: mujoco.MjData, x: np.ndarray) -> None:
        """Add the last held torque's work over the rotor (or slide) travel since the last
        update; ``x`` the encoder's true position (the angle itself for a motor encoder)."""
        angle = d.qpos[self.angle_q] if self.fb.linear else x
        self.work += self.command * (angle - self.angle)
        self.angle = angle

    def finish(self, d: mujoco.MjData) -> None:
        """Add the work of the last held torque up to the state of ``d`` (the run's end)."""
        angle = d.qpos[self.angle_q]
        self.work += self.command * (angle - self.angle)
        self.angle = angle

    def leg_length_of(self, reading: np.ndarray) -> np.ndarray:
        """The indicated leg length (m) the controller infers from readings (..., 6): the
        linear encoder's reading; the motor encoder's through gear and screw, homed at the
        first sample's setpoint (``l_0 + (reading - theta_0) p / (2 pi N)``, blind to the
        passive rotation, as ``nsrt-sim accuracy`` assumes); less the parameter set's
        ``[home] leg_length_offset`` (true = indicated + offset). The controller knows the
        offset (a calibrated controller): it commands and reads indicated lengths alike, so
        the offset shifts what it reports and not the motion."""
        if self.fb.linear:
            return reading - self.offset
        l0, y0 = self.leg0
        return l0 + (reading - y0) / self.fb.per_m - self.offset

    def meta(self) -> dict:
        """``Result.meta["servo"]``: the spec, the gains and the plant's limits used."""
        s = self.spec
        return {
            "rate": s.rate, "period": self.period, "steps_per_update": self.steps,
            "counts_per_rev": s.counts_per_rev,
            "linear_encoder_resolution": s.linear_encoder_resolution,
            "encoder": "linear" if self.fb.linear else "motor",
            "quantum": self.fb.step, "bandwidth": s.bandwidth,
            "damping_ratio": s.damping_ratio, "integral": s.integral,
            "friction_compensation": s.friction_compensation,
            "kp": self.kp.tolist(), "kv": self.kv.tolist(), "ki": self.ki.tolist(),
            "peak_torque": None if math.isinf(self.peak) else self.peak,
            "friction": None if self.law.none else vars(self.law).copy(),
            "time_in_saturation_s": (self.sat_updates * self.period).tolist(),
        }


def _enable_friction(m: mujoco.MjModel, ix: ModelIndex, law: FrictionLaw,
                     timestep: float) -> None:
    """The rotor hinges' friction: a friction loss (its bound set at every update) as stiff
    as the closures (solref 2 h, solimp of the closures' dmax), and the viscous damper."""
    dofs = ix.rotor_dofs
    m.dof_damping[dofs] = law.viscous
    m.dof_frictionloss[dofs] = law.coulomb
    m.dof_solref[dofs] = [2 * timestep, 1.0]
    m.dof_solimp[dofs] = m.eq_solimp[0]
    m.opt.disableflags &= ~int(_D.mjDSBL_FRICTIONLOSS | _D.mjDSBL_DAMPER
                               | _D.mjDSBL_SPRING)


@dataclass(frozen=True)
class DigitalRun:
    """The samples of a digital-servo run (N samples, before the Recorder's evaluation).

    Attributes
    ----------
    qpos : (N, nq) positions at the samples; qvel : (N, nv) velocities synchronised to
        them; ctrl : (N, nu) the controls held in the step after each sample, the legs'
        feed-forward input replaced by the net rotor torque (command plus friction), which
        is what acts on the rotor
    command : (N, 6) N m (N without a drive train), the held command
    reading : (N, 6) the encoder reading it was computed from (rad; m, linear encoder)
    saturated : (N, 6) bool, the held command is saturated
    friction : (N, 6) N m, the plant's friction torque on each rotor in the step after
        the sample (MuJoCo's friction loss plus the damper; zeros without)
    motor_work : (6,) J, the held commands' work on the rotors over the run,
        ``sum_k command_k (theta_{k+1} - theta_k)`` (motor angle, rad; N m: leg slide, m)
    """

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    command: np.ndarray
    reading: np.ndarray
    saturated: np.ndarray
    friction: np.ndarray
    motor_work: np.ndarray


def rotor_friction(m: mujoco.MjModel, d: mujoco.MjData, rotor_dofs: np.ndarray
                   ) -> np.ndarray:
    """The friction torque (6,) N m on each rotor hinge in the step ``d`` last computed:
    the friction-loss rows' forces plus the damper's."""
    n = d.nefc
    rows = np.flatnonzero(d.efc_type[:n] == _FRICTION_DOF)
    q = np.zeros(m.nv)
    q[d.efc_id[rows]] = d.efc_force[rows]
    return q[rotor_dofs] + d.qfrc_damper[rotor_dofs]


def run_rigid(servo: DigitalServo, m: mujoco.MjModel, d: mujoco.MjData, ix: ModelIndex,
              ctrl: np.ndarray, first: np.ndarray, v_at: float, t: np.ndarray
              ) -> DigitalRun:
    """Step the rigid plant from the state of ``d`` under ``servo`` through the samples.

    Parameters
    ----------
    servo : DigitalServo of the plant ``m``; d : its start state (sample 0)
    ix : the plant's index
    ctrl : (S + 1, nu) the forward simulation's ctrl rows per step (:mod:`.control`): the
        mount drives' setpoints and feed-forward, taken at each update
    first : (N,) the step of each sample; v_at : the integrator's velocity time
        (:data:`.control.TIMING`); t : (N,) s, the sample times (for the messages)

    Returns
    -------
    DigitalRun

    Raises
    ------
    SimulationError
        A non-finite state or a MuJoCo warning (naming the time).
    """
    n, k, S = first.size, servo.steps, int(first[-1])
    events = np.union1d(np.union1d(np.arange(0, S + 1, k), first), first + 1).tolist()
    sample_of = dict(zip(first.tolist(), range(n), strict=True))
    qpos, qv0, qv1 = np.zeros((n, m.nq)), np.zeros((n, m.nv)), np.zeros((n, m.nv))
    ctrl_s = np.zeros((n, m.nu))
    cmd, read, fric = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    sat = np.zeros((n, 6), bool)
    rotor = ix.rotor_dofs
    warn0 = d.warning.number.copy()
    for i, s in enumerate(events[:-1]):
        j1 = sample_of.get(s - 1)
        if j1 is not None:
            qv1[j1] = d.qvel
            fric[j1] = rotor_friction(m, d, rotor) if rotor.size else 0.0
        if s % k == 0:
            d.ctrl[:] = ctrl[s]
            servo.update(d)
        j = sample_of.get(s)
        if j is not None:
            _check_state(d, warn0, float(t[j]))
            qpos[j], qv0[j], ctrl_s[j] = d.qpos, d.qvel, d.ctrl
            cmd[j], read[j], sat[j] = servo.command, servo.reading, servo.sat
        mujoco.mj_step(m, d, nstep=events[i + 1] - s)
    qv1[n - 1] = d.qvel
    fric[n - 1] = rotor_friction(m, d, rotor) if rotor.size else 0.0
    servo.finish(d)
    # d is the steps beyond the last sample past it (the last sample's synchronised rate)
    _check_state(d, warn0, float(t[-1]) + (events[-1] - S) * m.opt.timestep)
    qvel = qv0 - v_at * (qv1 - qv0)  # synchronised to the sample times (.rollout)
    gear = m.actuator_gear[:6, 0]
    ctrl_s[:, servo.ff_cols] = cmd + fric / gear
    return DigitalRun(qpos, qvel, ctrl_s, cmd, read, sat, fric, servo.work.copy())


def _check_state(d: mujoco.MjData, before: np.ndarray, t: float) -> None:
    """Raise SimulationError if MuJoCo warned since the start (warning counters above
    ``before``), reset the simulation (its time is not the sample's: an unstable step
    resets the data, counters included) or the state is not finite, at sample time ``t``
    (s)."""
    if abs(d.time - t) > 1e-6 * max(1.0, abs(t)):
        raise SimulationError(f"simulate: MuJoCo reset the simulation before t = {t:.6g} s "
                              f"(its time is {d.time:.6g} s): the simulation is unstable "
                              "(lower the gains or raise the servo rate)", t)
    now = d.warning.number
    if np.any(now > before):
        names = [mujoco.mjtWarning(int(i)).name for i in np.flatnonzero(now > before)]
        raise SimulationError(f"simulate: MuJoCo warning {', '.join(names)} by t = "
                              f"{t:.6g} s: the simulation is unstable (lower the gains or "
                              "raise the servo rate)", t)
    if not np.all(np.isfinite(d.qpos)):
        raise SimulationError(f"simulate: non-finite state at t = {t:.6g} s", t)


def record_run(rec: Recorder, run: DigitalRun) -> dict[str, np.ndarray]:
    """The Recorder's arrays (:class:`.record.Recorder`) of the run's samples."""
    state = np.zeros((run.qpos.shape[0], 1 + run.qpos.shape[1]))
    state[:, 1:] = run.qpos
    rec.record(0, state, run.qvel, run.ctrl)
    return rec.out
