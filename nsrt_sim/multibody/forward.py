"""Forward simulation of the MuJoCo model along a motion, under feed-forward + PD control.

:func:`simulate` steps the model of :func:`nsrt_sim.multibody.mjcf.build` with the platform
free: each leg motor (with a drive train, each rotor motor) and each mount drive is a MuJoCo
``pid`` actuator, ``force = kp (l_ref - l) + kv (ldot_ref - ldot) + ff``, ``ff`` the exact
inverse of :func:`nsrt_sim.multibody.inverse.inverse`. It checks the options, picks the
timestep, runs :mod:`.rollout` and assembles the :class:`~nsrt_sim.results.Result`; the
servo model and defaults are :mod:`.forward_model`'s, the control tables :mod:`.control`'s,
the recording :mod:`.record`'s, the settled start :mod:`.settle`'s.

Usage: ``simulate(params, motion, "upu")`` (or :func:`nsrt_sim.driver.simulate`); options
and outputs in :func:`simulate`. Bad options raise :class:`SimulationOptionError`; a MuJoCo
warning or a tracking error above ``max_position_error`` / ``max_orientation_error`` raises
:class:`SimulationError` naming the time.

The time grid, the recording, the defaults and the figures measured with them:
docs/physics-notes.md section 12.1.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from nsrt_sim.kinematics.rotations import orientation_error
from nsrt_sim.loads.wrench import check_external_wrench, interpolate_wrench
from nsrt_sim.params.servo import ServoSpec, pd_gains

from ..params import PlatformParams
from ..results import Result
from ..trajectory import Motion
from . import digital, external
from .control import (
    TIMING,
    ctrl_table,
    references,
    spline,
    step_grid,
    step_times,
)
from .errors import SimulationError, SimulationOptionError
from .forward_model import (
    DEFAULT_CLOSURE_DAMPRATIO,
    DEFAULT_CLOSURE_SOLIMP,
    DEFAULT_DAMPING_RATIO,
    DEFAULT_INTEGRATOR,
    DEFAULT_MAX_DEFLECTION,
    DEFAULT_MAX_ORIENTATION_ERROR,
    DEFAULT_MAX_POSITION_ERROR,
    DEFAULT_SERVO_FREQUENCY,
    DEFAULT_TIMESTEP,
    INTEGRATORS,
    ServoGains,
    build_model,
    servo_gains,
)
from .index import ModelIndex, model_index
from .inverse import inverse
from .names import DEFAULT_VARIANT, VARIANTS
from .record import Recorder
from .rollout import check_closure_rows_only, check_tracking, rollout
from .settle import StartState, deflection_timestep, settled_start

__all__ = ["SimulationError", "SimulationOptionError", "check_feedforward_torque", "simulate"]


def _check_options(timestep: float | None, integrator: str, servo_frequency: float,
                   damping_ratio: float, closure_timeconst: float | None,
                   closure_dampratio: float, closure_solimp: tuple[float, ...]) -> None:
    def positive(name: str, v: float) -> None:
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise SimulationOptionError(f"simulate: {name} must be a positive number, got {v!r}")

    if timestep is not None:
        positive("timestep", timestep)
    positive("servo_frequency", servo_frequency)
    positive("damping_ratio", damping_ratio)
    positive("closure_dampratio", closure_dampratio)
    if closure_timeconst is not None:
        positive("closure_timeconst", closure_timeconst)
        h = DEFAULT_TIMESTEP if timestep is None else timestep
        if closure_timeconst < 2 * h * (1 - 1e-12):
            raise SimulationOptionError(
                f"simulate: closure_timeconst {closure_timeconst:.6g} s is below twice the "
                f"timestep ({2 * h:.6g} s); MuJoCo would silently clamp it")
    if integrator not in INTEGRATORS:
        raise SimulationOptionError(f"simulate: unknown integrator {integrator!r} "
                                    f"(known: {', '.join(INTEGRATORS)})")
    si = np.asarray(closure_solimp, dtype=float)
    if si.shape != (5,) or not (0 < si[0] < 1 and 0 < si[1] < 1):
        raise SimulationOptionError("simulate: closure_solimp must be 5 numbers (dmin, dmax, "
                                    f"width, midpoint, power) with 0 < dmin, dmax < 1, got "
                                    f"{closure_solimp!r}")

def simulate(
    params: PlatformParams,
    motion: Motion,
    variant: str = DEFAULT_VARIANT,
    *,
    timestep: float | None = None,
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
    external_wrench: np.ndarray | None = None,
    feedforward_external_wrench: bool = False,
    feedforward_torque: np.ndarray | None = None,
    servo: ServoSpec | None = None,
) -> Result:
    """Forward-simulate the MuJoCo model along ``motion`` under feed-forward + PD control.

    Parameters
    ----------
    params : PlatformParams
    motion : Motion; its samples are the record times, the first one the initial state
        (assembled exactly by :func:`nsrt_sim.driver.inverse`)
    variant : "upu" or "ups" (see :mod:`nsrt_sim.multibody.mjcf`)
    timestep : s, integration step; must divide every sample interval (default 1 ms)
    integrator : "discrete" (default), "implicitfast", "implicit", "euler" or "rk4"
        (docs/physics-notes.md section 12.1: only "discrete" is stable with the default
        gains)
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
        computed when None; its ``external_wrench`` must be the one the feed-forward is to
        contain)
    external_wrench : (N, 6) or None; force (N) then moment (N m) ON the platform about the
        platform frame origin, in base coordinates, at the motion's samples: a disturbance,
        linearly interpolated to every step and applied as the platform's ``xfrc_applied``
        (:mod:`.external`; converted on the reference pose: the actual pose differs by the
        tracking error); recorded in ``Result.external_wrench``
    feedforward_external_wrench : bool; True puts the wrench into the feed-forward too (the
        inverse with the same wrench), False (default) leaves it to the PD servo
    feedforward_torque : (N, 6) or (N, 8) or None; the feed-forward at the motion's samples
        in place of the exact inverse's: per leg the motor torque (N m) with a drive train,
        the leg force (N) without one, then (N, 8, a moving mount only) the elevation and
        azimuth drive torques (N m; with (N, 6) the drives keep the exact inverse's).
        Interpolated between the samples as the exact feed-forward is (:mod:`.control`);
        the setpoints and the settled start still come from the exact inverse. Recorded in
        ``extras["feedforward_motor_torque"]`` (drive train) or
        ``extras["feedforward_force"]`` and ``meta["feedforward"]``
    servo : ServoSpec or None; None (default): the continuous PD above. A ServoSpec: the
        legs under the digital servo of :mod:`.digital` (docs/physics-notes.md, "Digital
        servo"): sampled at ``servo.rate`` (its period a whole number of timesteps), torque
        held between updates, encoder feedback, saturation at the ``[motor]`` peak torque,
        the drive train's friction in the plant; the legs' gains from ``servo`` (its
        bandwidth and damping ratio on the effective inertias, or its kp, kv), the mount
        drives' and the settled start's from the options above. Extras: the held command
        ``commanded_torque`` (N, 6) (= ``motor_torque``), ``encoder_reading`` (N, 6; rad or
        m), ``encoder_leg_length`` (N, 6) m, ``saturated`` (N, 6) bool,
        ``friction_torque`` (N, 6) N m, ``motor_work`` (6,) J, ``motor_angle`` (N, 6) rad
        (the true rotor angle; the leg slide, m, without a drive train); ``meta["servo"]``

    Returns
    -------
    Result
        At the motion's samples, in the units and frames of
        :data:`nsrt_sim.results.FIELD_UNITS`: ``actuator_force`` applied by the leg
        actuators (feed-forward + PD; with a drive train the nut's axial force, and
        ``motor_torque`` the applied motor torque, ``motor_speed`` the rotor's rate, None
        without one; then kp, kv are N m/rad and N m s/rad for the legs too),
        ``drive_torque`` applied by the drives (None for a fixed mount, which has no
        drives), the joint reactions (``upu``: piston on yoke through the top U-joint;
        ``ups``: piston on platform through the ball, zero moment), the simulated
        ``leg_length`` and ``leg_rate``, ``passive_rotation_rate`` and ``passive_rotation``
        (spin hinge, zero at home; 0 for ``ups``), ``position_error``,
        ``orientation_error`` and ``leg_length_error`` against the motion,
        ``closure_residual``; ``condition`` None (a forward run solves no system:
        ``meta["condition_kind"]`` is None). ``extras``: feedforward_force (N, 6),
        platform_position (N, 3), platform_rotation (N, 3, 3), mount_error (N, 2) rad
        (elevation mount only). ``meta``: the options and the gains used.

    Raises
    ------
    SimulationOptionError
        Invalid options (e.g. a timestep that does not divide the sample interval).
    SimulationError
        A MuJoCo warning, non-finite state or a tracking error above the limits; the message
        and ``.time`` give the time.
    nsrt_sim.driver.DriverError
        The feed-forward cannot be computed (pose outside the stroke, singular, ...).
    ValueError
        ``external_wrench`` not a finite (N, 6) array (one line naming it).
    """
    _check_options(timestep, integrator, servo_frequency, damping_ratio, closure_timeconst,
                   closure_dampratio, closure_solimp)
    _check_limits(max_position_error, max_orientation_error)
    if variant not in VARIANTS:
        raise SimulationOptionError(f"simulate: unknown MuJoCo variant {variant!r} "
                                    f"(known: {', '.join(VARIANTS)})")
    t = motion.t
    n = len(motion)
    wext = None if external_wrench is None else check_external_wrench(external_wrench, n)
    w_ff = _check_feedforward_wrench(wext, feedforward_external_wrench, feedforward)
    ff_given = check_feedforward_torque(feedforward_torque, n, params.fixed_mount)
    if timestep is not None and n > 1:
        step_grid(t, timestep)  # a timestep that does not divide fails before the inverse

    clock = time.perf_counter
    t_start = clock()
    inv = (inverse(params, motion, variant, external_wrench=w_ff) if feedforward is None
           else feedforward)
    t_ff = clock()
    if inv.t.shape != t.shape or not np.allclose(inv.t, t, rtol=0, atol=1e-12):
        raise SimulationOptionError("simulate: feedforward was computed for other sample times")
    options = (params, motion, variant, inv, integrator, servo_frequency, damping_ratio, kp,
               kv, closure_timeconst, closure_dampratio, closure_solimp, wext)
    prep = _with_feedforward(_prepare_step(timestep, closure_timeconst, w_ff, options),
                             motion, integrator, ff_given)
    meta = _meta(params, motion, variant, integrator, servo_frequency, damping_ratio,
                 closure_timeconst, closure_dampratio, closure_solimp, prep, wext, w_ff,
                 ff_given)
    if servo is not None:
        return _simulate_digital(servo, prep, params, motion, inv, integrator, ff_given,
                                 (max_position_error, max_orientation_error), meta,
                                 (t_start, t_ff, clock))
    o, times = _run(prep, motion, integrator, max_position_error, max_orientation_error,
                    clock)
    # wall times: feed-forward (inverse), model/controls setup, C stepping, recording
    # (and assembly); "overlap": the recording done while the next chunk stepped (.rollout)
    meta["timing_s"] = _timing(t_start, t_ff, *times, clock)
    return _result(params, motion, inv, prep.ix, o, wext, meta, ff_given)


def _simulate_digital(servo: ServoSpec, prep: _Prepared, params: PlatformParams,
                      motion: Motion, inv: Result, integrator: str,
                      ff_given: np.ndarray | None, limits: tuple[float, float], meta: dict,
                      clocks: tuple) -> Result:
    """:func:`simulate` with the digital servo on the legs (:mod:`.digital`)."""
    t_start, t_ff, clock = clocks
    m, d, ix = prep.m, prep.d, prep.ix
    if prep.xfrc is not None:
        raise SimulationOptionError("simulate: servo with an external_wrench is not "
                                    "supported")
    h = float(m.opt.timestep)
    k = digital.check_servo(servo, params, h)
    ff = (ff_given[:, :6] if ff_given is not None
          else inv.motor_torque if ix.drive else inv.actuator_force)
    if servo.kp is not None:
        kp, kv = np.full(6, servo.kp), np.full(6, servo.kv)
    else:
        kp, kv = pd_gains(prep.gains.effective_inertia[:6], servo.bandwidth,
                          servo.damping_ratio)
    ctl = digital.DigitalServo(servo, params, motion, inv, m, ix, kp, kv, ff, k, h,
                               TIMING[integrator][2])
    rec = Recorder(m, ix, len(motion))
    ctl.enable_friction()
    t_setup = clock()
    run = digital.run_rigid(ctl, m, d, ix, prep.ctrl, prep.first, TIMING[integrator][3],
                            motion.t)
    t_roll = clock()
    o = digital.record_run(rec, run)
    check_tracking(rec, motion, 0, len(motion), *limits)
    res = _result(params, motion, inv, ix, o, None, meta, ff_given)
    extras = dict(res.extras, commanded_torque=run.command, encoder_reading=run.reading,
                  encoder_leg_length=ctl.leg_length_of(run.reading), saturated=run.saturated,
                  friction_torque=run.friction, motor_work=run.motor_work,
                  motor_angle=run.qpos[:, ix.rotor_qpos if ix.drive else ix.slide_qpos])
    meta = dict(meta, mode="forward-digital", servo=ctl.meta())
    steps = int(prep.first[-1]) + 1
    meta["timing_s"] = {"feedforward": t_ff - t_start, "setup": t_setup - t_ff,
                        "rollout": t_roll - t_setup, "record": clock() - t_roll,
                        "overlap": 0.0, "rollout_per_step": (t_roll - t_setup) / steps}
    if ix.drive:
        return replace(res, motor_torque=run.command, extras=extras, meta=meta)
    return replace(res, extras=extras, meta=meta)


def _meta(params: PlatformParams, motion: Motion, variant: str, integrator: str,
          servo_frequency: float, damping_ratio: float, closure_timeconst: float | None,
          closure_dampratio: float, closure_solimp: tuple[float, ...], prep: _Prepared,
          wext: np.ndarray | None, w_ff: np.ndarray | None,
          ff_given: np.ndarray | None) -> dict:
    """``Result.meta`` of a forward run (the timing is added by the caller)."""
    return {
        "engine": "mujoco", "mode": "forward", "variant": variant,
        "mujoco": mujoco.__version__, "params": params.name, "params_sha256": params.sha256,
        "motion": motion.name,
        # a forward run computes no condition number (Result.condition is None)
        "condition_kind": None, "timestep": prep.m.opt.timestep, "integrator": integrator,
        "servo_frequency": servo_frequency, "damping_ratio": damping_ratio,
        **_gain_meta(prep.gains),
        "closure_solref": [2 * prep.m.opt.timestep if closure_timeconst is None
                           else closure_timeconst, closure_dampratio],
        "closure_solimp": list(closure_solimp), "steps": int(prep.first[-1]),
        "external_wrench": None if wext is None else (
            "disturbance and feed-forward" if w_ff is not None else "disturbance only"),
        "feedforward": ("exact inverse" if ff_given is None else
                        f"feedforward_torque ({ff_given.shape[1]} columns)"),
        "start": _start_meta(prep.start),
    }


def check_feedforward_torque(ff: object, n: int, fixed: bool) -> np.ndarray | None:
    """The ``feedforward_torque`` option as a float (N, 6) or (N, 8) array, or None.

    Parameters
    ----------
    ff : the option; n : the motion's sample count N; fixed : a fixed mount (no drives:
        only (N, 6))

    Raises
    ------
    SimulationOptionError
        Not a finite array of that shape (one line naming ``feedforward_torque``).
    """
    if ff is None:
        return None
    cols = (6,) if fixed else (6, 8)
    try:
        a = np.array(ff, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.ndim != 2 or a.shape[0] != n or a.shape[1] not in cols:
        shape = "?" if a is None else a.shape
        raise SimulationOptionError(
            f"simulate: feedforward_torque must be ({n}, "
            f"{' or '.join(map(str, cols))}) (samples x legs"
            f"{'' if fixed else '[, elevation, azimuth drives]'}), got shape {shape}")
    if not np.all(np.isfinite(a)):
        raise SimulationOptionError("simulate: feedforward_torque must be finite")
    return a


def _with_feedforward(prep: _Prepared, motion: Motion, integrator: str,
                      ff: np.ndarray | None) -> _Prepared:
    """``prep`` with the feed-forward columns of its ctrl rows replaced by the given
    feed-forward ``ff`` (N, k), interpolated as the exact one (:func:`.control.spline`);
    ``prep`` itself when ``ff`` is None. The settled start stays the exact inverse's."""
    if ff is None:
        return prep
    t = motion.t
    _, _, tau = step_times(t, np.diff(prep.first), float(prep.h[-1]))
    t_ff = tau + TIMING[integrator][2] * prep.h
    ctrl, ctrl_sample = prep.ctrl.copy(), prep.ctrl_sample.copy()
    cols = prep.m.actuator_ctrladr[:ff.shape[1]] + 2  # the ff input of each actuator
    ctrl[:, cols] = spline(t, ff, t_ff)
    ctrl_sample[:, cols] = ff
    return replace(prep, ctrl=ctrl, ctrl_sample=ctrl_sample)


def _check_limits(max_position_error: object, max_orientation_error: object) -> None:
    """The tracking-error limits are positive numbers."""
    for name, v in (("max_position_error", max_position_error),
                    ("max_orientation_error", max_orientation_error)):
        if not (isinstance(v, (int, float)) and v > 0):
            raise SimulationOptionError(f"simulate: {name} must be a positive number, got {v!r}")


def _prepare_step(timestep: float | None, closure_timeconst: float | None,
                  w_ff: np.ndarray | None, options: tuple) -> _Prepared:
    """:func:`_prepare` at the given timestep, or at the default one, made smaller where
    the closures' deflection under the motion's peak load asks for it (:mod:`.settle`)."""
    params, motion, variant, inv, integrator = options[:5]
    t, n = motion.t, len(motion)
    prep = _prepare(DEFAULT_TIMESTEP if timestep is None else timestep, *options)
    if timestep is None and closure_timeconst is None and n > 2:
        h_auto = deflection_timestep(prep.m, prep.ix, inv, prep.ctrl, prep.first,
                                     TIMING[integrator][3], t, DEFAULT_MAX_DEFLECTION,
                                     None if w_ff is None else prep.xfrc)
        if h_auto < prep.m.opt.timestep:
            prep = _prepare(h_auto, *options)
    return prep


def _run(prep: _Prepared, motion: Motion, integrator: str, max_position_error: float,
         max_orientation_error: float, clock) -> tuple[dict[str, np.ndarray], tuple]:
    """Step the prepared model along ``motion``: the recorded arrays
    (:class:`.record.Recorder`) and the clock readings :func:`_timing` takes."""
    m, d, ix = prep.m, prep.d, prep.ix
    rec = Recorder(m, ix, len(motion))
    d.ctrl[:] = prep.ctrl_sample[0]
    if prep.xfrc is not None:
        d.xfrc_applied[ix.platform] = prep.xfrc[0]
    mujoco.mj_forward(m, d)
    t_rollout_call = clock()
    t_batch, t_roll, t_rec = rollout(m, d, rec, motion, prep.ctrl, prep.ctrl_sample,
                                     prep.first, prep.h, TIMING[integrator][3],
                                     max_position_error, max_orientation_error, prep.xfrc,
                                     prep.xfrc_sample)
    t_rollout_end = clock()
    t_setup_end = t_rollout_call + t_batch  # setup includes creating the batch
    return rec.out, (t_setup_end, t_roll, t_rec, t_rollout_end)


def _gain_meta(gains: ServoGains) -> dict[str, dict[str, float]]:
    """``meta`` of the gains used: kp, kv and effective inertia by actuator name."""
    return {"kp": dict(zip(gains.names, gains.kp.tolist(), strict=True)),
            "kv": dict(zip(gains.names, gains.kv.tolist(), strict=True)),
            "effective_inertia": dict(zip(gains.names, gains.effective_inertia.tolist(),
                                          strict=True))}


def _start_meta(start: StartState | None) -> dict | None:
    """``meta["start"]``: the settled start (.settle), one-step spectral radius, platform
    offset (m, rad), iterations."""
    return None if start is None else {
        "spectral_radius": start.spectral_radius,
        "platform_offset": start.platform_offset.tolist(),
        "iterations": start.iterations, "settled": start.settled}


def _result(params: PlatformParams, motion: Motion, inv: Result, ix: ModelIndex,
            o: dict[str, np.ndarray], wext: np.ndarray | None, meta: dict,
            ff_given: np.ndarray | None = None) -> Result:
    """The :class:`Result` of the recorded arrays ``o`` against the motion and the
    exact inverse ``inv``; ``ff_given`` (N, 6 or 8) the feed-forward used instead of the
    inverse's (None: the inverse's)."""
    na = 6
    fixed = params.fixed_mount
    pos_err = np.linalg.norm(o["position"] - motion.position, axis=1)
    ori_err = orientation_error(o["rotation"], motion.rotation)
    drive = None if fixed else o["actuator"][:, na:na + 2]  # a fixed mount has no drives
    mount_ref = np.stack([motion.elevation, motion.azimuth], -1)
    legs = o["actuator"][:, :na]
    drv = {"motor_torque": None, "motor_speed": None}
    ff_legs = inv.motor_torque if ix.drive else inv.actuator_force
    if ff_given is not None:
        ff_legs = ff_given[:, :na]
    ff_extra = {"feedforward_force": ff_legs}
    if ix.drive:  # the leg actuators are the motors; the leg force is the nut's
        drv = {"motor_torque": legs, "motor_speed": o["motor_speed"]}
        legs = o["nut"]
        ff_extra = {"feedforward_force": inv.actuator_force,
                    "feedforward_motor_torque": ff_legs}
    if ff_given is not None and ff_given.shape[1] > na:
        ff_extra["feedforward_drive_torque"] = ff_given[:, na:]
    return Result(
        t=np.array(motion.t), actuator_force=legs, **drv, leg_length=o["leg_length"],
        leg_rate=o["leg_rate"], drive_torque=drive, top_joint_force=o["top_f"],
        top_joint_moment=o["top_m"], base_joint_force=o["base_f"],
        base_joint_moment=o["base_m"], passive_rotation_rate=o["spin"],
        passive_rotation=o["phi"],
        closure_residual=o["residual"], condition=None, position_error=pos_err,
        orientation_error=ori_err,
        leg_length_error=o["leg_length"] - inv.leg_length, external_wrench=wext,
        extras={"platform_position": o["position"],
                "platform_rotation": o["rotation"], **ff_extra,
                **({} if fixed else {"mount_error": o["mount"] - mount_ref})},
        meta=meta,
    )


def _check_feedforward_wrench(wext: np.ndarray | None, in_feedforward: object,
                              feedforward: Result | None) -> np.ndarray | None:
    """The wrench the feed-forward contains (None: none), checking the options."""
    if not isinstance(in_feedforward, bool):
        raise SimulationOptionError("simulate: feedforward_external_wrench must be True or "
                                    f"False, got {in_feedforward!r}")
    if in_feedforward and wext is None:
        raise SimulationOptionError("simulate: feedforward_external_wrench=True needs an "
                                    "external_wrench")
    w_ff = wext if in_feedforward else None
    if feedforward is not None:
        got = feedforward.external_wrench
        if (got is None) != (w_ff is None) or (got is not None and not np.array_equal(
                got, w_ff)):
            raise SimulationOptionError(
                "simulate: feedforward's external_wrench must be "
                f"{'the external_wrench given' if w_ff is not None else 'None'} "
                f"(feedforward_external_wrench={in_feedforward})")
    return w_ff


def _timing(t_start: float, t_ff: float, t_setup_end: float, t_roll: float, t_rec: float,
            t_rollout_end: float, clock) -> dict[str, float]:
    """Wall times (s) of the parts; their sum less "overlap" is the call's wall time."""
    record = t_rec + clock() - t_rollout_end
    wall = clock() - t_ff
    setup = t_setup_end - t_ff
    return {"feedforward": t_ff - t_start, "setup": setup, "rollout": t_roll,
            "record": record, "overlap": max(setup + t_roll + record - wall, 0.0)}


@dataclass(frozen=True)
class _Prepared:
    """A forward model at one timestep, ready to run: gains, controls, settled start."""

    m: mujoco.MjModel
    d: mujoco.MjData
    gains: ServoGains
    ix: ModelIndex
    first: np.ndarray
    h: np.ndarray
    ctrl: np.ndarray
    ctrl_sample: np.ndarray
    start: StartState | None
    xfrc: np.ndarray | None = None         # (S + 1, 6) platform xfrc_applied per step
    xfrc_sample: np.ndarray | None = None  # (N, 6) at the sample times


def _prepare(timestep: float, params: PlatformParams, motion: Motion, variant: str,
             inv: Result, integrator: str, servo_frequency: float, damping_ratio: float,
             kp: np.ndarray | float | None, kv: np.ndarray | float | None,
             closure_timeconst: float | None, closure_dampratio: float,
             closure_solimp: tuple[float, ...], wext: np.ndarray | None = None) -> _Prepared:
    """Model, gains, control tables and settled initial state at ``timestep`` (s);
    ``wext`` (N, 6) the external wrench (then the xfrc rows too)."""
    t, n, fixed = motion.t, len(motion), params.fixed_mount
    nsub = step_grid(t, timestep) if n > 1 else np.zeros(0, int)
    m = build_model(params, variant, timestep=timestep, integrator=integrator,
                    closure_timeconst=closure_timeconst, closure_dampratio=closure_dampratio,
                    closure_solimp=closure_solimp)
    d = mujoco.MjData(m)
    d.qpos[:] = inv.extras["qpos"][0]
    pos_at, vel_at, ff_at, v_at = TIMING[integrator]
    # Leapfrog start: the state velocity of a single-step integrator is v(t0 - h/2).
    d.qvel[:] = inv.extras["qvel"][0] + v_at * timestep * inv.extras["qacc"][0]
    d.time = float(t[0])
    gains = servo_gains(m, d, servo_frequency=servo_frequency, damping_ratio=damping_ratio,
                        kp=kp, kv=kv)
    m.actuator_biasprm[:, 1] = -gains.kp
    m.actuator_biasprm[:, 2] = -gains.kv
    ix = model_index(m)
    check_closure_rows_only(m, d)

    # Controls per step (see TIMING) and, for recording, at the sample states' own times.
    # One step beyond the last sample gives its synchronised velocity.
    first, h, tau = step_times(t, nsub, timestep)
    # (Up to 1.5 steps beyond the last sample the interpolants extrapolate.)
    rotor = ix.rotor_qpos if ix.drive else None  # drive train: PD on the motor angle
    ctrl = ctrl_table(m, *references(motion, inv, fixed, tau + pos_at * h, tau + vel_at * h,
                                     tau + ff_at * h, rotor))
    ctrl_sample = ctrl_table(m, *references(motion, inv, fixed, t, t, t, rotor))
    xfrc = xfrc_sample = None
    if wext is not None:  # where the feed-forward acts (a force), on the reference frames
        rot, off = external.reference_frames(m, ix.base, ix.platform, inv.extras["qpos"])
        t_x = tau + ff_at * h
        xfrc = external.xfrc_rows(interpolate_wrench(t, wext, t_x),
                                  interpolate_wrench(t, rot, t_x),
                                  interpolate_wrench(t, off, t_x))
        xfrc_sample = external.xfrc_rows(wext, rot, off)
    start = settled_start(m, ix, inv, ctrl, first, v_at, t, xfrc=xfrc) if n > 1 else None
    if start is not None:  # the soft closures' settled state (see .settle)
        d.qpos[:], d.qvel[:] = start.qpos, start.qvel
    return _Prepared(m, d, gains, ix, first, h, ctrl, ctrl_sample, start, xfrc, xfrc_sample)
