"""The digital leg servo on the MuJoCo plant (nsrt_sim/multibody/digital.py, through
``simulate(..., servo=)``).

References: the continuous PD of today's forward simulation (the same plant, the same
gains), the PD's static closed form in motor coordinates, the encoder's count through gear
and screw, the friction law's power (docs/physics-notes.md section 14), and a second
run of the same inputs.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_allclose

from nsrt_sim import driver, trajectory
from nsrt_sim.driver import SimulationError, SimulationOptionError, simulate
from nsrt_sim.multibody.digital import (
    friction_bound,
    friction_law,
    friction_torque,
    quantise,
    servo_command,
)
from nsrt_sim.multibody.forward_model import build_model
from nsrt_sim.multibody.index import model_index
from nsrt_sim.params import load_params, without_drive
from nsrt_sim.params.servo import ServoSpec

H = 1e-3  # s, the default timestep (NSRT's default motion needs no smaller one)
BANDWIDTH = 20.0  # Hz, the servo's (the forward simulation's default)


@pytest.fixture(scope="module")
def drive():
    """NSRT with its drive train and [motor] table."""
    return load_params("nsrt")


@pytest.fixture(scope="module")
def ideal(drive):
    """The same plant without friction or losses and no saturation."""
    motor = dataclasses.replace(drive.motor, coulomb_torque=0.0, viscous=0.0,
                                gear_efficiency=1.0, screw_efficiency=1.0,
                                backdrive_efficiency=1.0, peak_torque=1e9)
    return dataclasses.replace(drive, motor=motor)


@pytest.fixture(scope="module")
def sine(drive):
    """2 s of the default NSRT sinusoid and its exact inverse."""
    motion = trajectory.default_motion(drive, duration=2.0)
    return motion, driver.inverse(drive, motion, "upu")


@pytest.fixture(scope="module")
def continuous(drive, sine):
    motion, inv = sine
    return simulate(drive, motion, "upu", feedforward=inv)


@pytest.fixture(scope="module")
def every_step(ideal, sine):
    """The digital servo at infinite resolution updating every step, no friction."""
    motion, inv = sine
    return simulate(ideal, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H))


def test_every_step_reproduces_the_continuous_pd(continuous, every_step):
    """The continuous PD of the "discrete" integrator feeds back the state at the end of
    each step, the digital servo the state at its start: a one-step delay in a loop of
    bandwidth w, which changes the tracking error by at most w h of itself (0.13 here;
    measured 1e-3)."""
    e_c, e_d = continuous.leg_length_error, every_step.leg_length_error
    wh = 2 * math.pi * BANDWIDTH * H
    assert np.abs(e_d - e_c).max() <= wh * np.abs(e_c).max()
    assert abs(every_step.position_error.max() - continuous.position_error.max()) <= (
        wh * continuous.position_error.max())
    # the torque to the forward simulation's force target, 1e-3 of the peak (the continuous
    # run records its PD re-evaluated at the sample state, the digital one the torque it
    # held: measured 5e-5 of the peak)
    peak = np.abs(continuous.motor_torque).max()
    assert np.abs(every_step.motor_torque - continuous.motor_torque).max() <= 1e-3 * peak
    assert every_step.meta["mode"] == "forward-digital"
    assert every_step.meta["servo"]["steps_per_update"] == 1


def test_exact_feedforward_brings_the_error_to_the_floor(ideal, sine, continuous,
                                                         every_step):
    """With the exact feed-forward the servo has nothing left to correct but the plant's
    discretisation: its error is the continuous run's floor (to w h, as above), about
    1e-2 of the error without feed-forward (which is the load over the PD stiffness)."""
    motion, inv = sine
    floor = np.abs(continuous.leg_length_error).max()
    wh = 2 * math.pi * BANDWIDTH * H
    assert np.abs(every_step.leg_length_error).max() <= floor * (1 + wh)
    zero = simulate(ideal, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H),
                    feedforward_torque=np.zeros((len(motion), 6)))
    assert np.abs(every_step.leg_length_error).max() < 0.02 * np.abs(
        zero.leg_length_error).max()


def _rotor_angles(params, inv):
    ix = model_index(build_model(params, "upu"))
    return inv.extras["qpos"][:, ix.rotor_qpos]


def test_static_error_without_feedforward_is_the_load_over_kp(ideal):
    """At rest with zero feed-forward the PD alone holds the load: in motor coordinates
    kp (theta_ref - theta) = T, the exact inverse's static motor torque. After 1.5 s (190
    time constants 1/w of the critically damped 20 Hz loop) the error is static; 1e-4
    of the largest torque: the load moves with the pose, which the sag (2e-5 m over 1 m
    lever arms) changes by ~2e-5 of itself (measured 1.4e-5). The leg itself is short by
    T / kp p / (2 pi N) plus the soft nut row's deflection under the load (1.5 % here:
    the closures' softness, physics-notes section 12.5)."""
    motion = trajectory.static(ideal, np.linspace(0.0, 1.5, 151), elevation=np.radians(45))
    inv = driver.inverse(ideal, motion, "upu")
    res = simulate(ideal, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H),
                   feedforward_torque=np.zeros((len(motion), 6)))
    kp = np.array(res.meta["servo"]["kp"])
    held = kp * (_rotor_angles(ideal, inv)[-1] - res.extras["motor_angle"][-1])
    t_static = inv.motor_torque[-1]
    assert_allclose(held, t_static, rtol=0, atol=1e-4 * np.abs(t_static).max())
    d = ideal.drive
    expect = -inv.motor_torque[-1] / kp * d.screw_lead / (2 * math.pi * d.gear_ratio)
    assert_allclose(res.leg_length_error[-1], expect, rtol=0.03)


def test_quantised_steady_state_error_is_within_one_count(ideal):
    """A 2^12-count encoder (one count = lead / (N counts) = 1.2e-7 m of leg), at rest,
    no friction. The true angle is within one count above the reading (the encoder's
    floor); once settled (0.5 s, 60 loop time constants) the servo holds the reading at
    the count of the infinite-resolution servo's angle or, for a moment after the angle
    crossed a count, the next one (the reading's offset from that angle: 3e-4 count, the
    exact feed-forward leaving the PD only the closures' small static torque: 1 % room);
    the angle drifts within its count with nothing to stop it (the closures creep): the
    motor stays within one count (+1 %) of the exact hold, and so does the leg through gear
    and screw (itself 3e-7 m off its setpoint: the closures' soft deflection)."""
    motion = trajectory.static(ideal, np.linspace(0.0, 1.0, 101), elevation=np.radians(30))
    inv = driver.inverse(ideal, motion, "upu")
    counts = 2 ** 12
    res = simulate(ideal, motion, "upu", feedforward=inv,
                   servo=ServoSpec(rate=1 / H, counts_per_rev=counts))
    exact = simulate(ideal, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H))
    d = ideal.drive
    q = 2 * math.pi / counts
    above = res.extras["motor_angle"] - res.extras["encoder_reading"]
    assert np.all(above >= 0) and np.all(above < q)
    settled = motion.t >= 0.5
    held = (res.extras["encoder_reading"] - exact.extras["motor_angle"])[settled]
    assert np.abs(held).max() <= 1.01 * q
    motor_err = (res.extras["motor_angle"] - exact.extras["motor_angle"])[settled]
    assert np.abs(motor_err).max() <= 1.01 * q
    count_m = d.screw_lead / (d.gear_ratio * counts)
    leg = np.abs(res.leg_length_error - exact.leg_length_error)[settled]
    assert 0 < leg.max() <= 1.01 * count_m
    # the reading is a whole number of counts of 2 pi / counts rad
    q = res.extras["encoder_reading"] / (2 * math.pi / counts)
    assert_allclose(q, np.round(q), rtol=0, atol=1e-6)
    assert res.meta["servo"]["quantum"] == 2 * math.pi / counts


def test_saturation_is_never_exceeded(ideal, sine):
    """A peak torque of 80 % of the largest the motion needs: the command stays within it,
    saturates where the motion needs more, and the time in saturation is recorded."""
    motion, inv = sine
    peak = 0.8 * np.abs(inv.motor_torque).max()
    params = dataclasses.replace(ideal, motor=dataclasses.replace(ideal.motor,
                                                                  peak_torque=peak))
    res = simulate(params, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H),
                   max_position_error=1.0, max_orientation_error=1.0)
    assert np.abs(res.motor_torque).max() <= peak
    sat = res.extras["saturated"]
    assert sat.any()
    assert np.all(np.abs(res.motor_torque[sat]) == peak)
    t_sat = np.array(res.meta["servo"]["time_in_saturation_s"])
    assert np.all(t_sat >= 0) and t_sat.max() > 0


def test_friction_dissipates_the_energy_its_law_says(drive, ideal, sine, every_step):
    """The plant's friction on each rotor is the law at the sample state (the bound from
    the inverse's load torque, as the plant sets it), and the motors' extra work with
    friction equals the law's dissipation over the run (power balance: the motion, hence
    the kinetic and potential energy, is the same to the tracking error)."""
    motion, inv = sine
    res = simulate(drive, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H))
    law = friction_law(drive.motor)
    d = drive.drive
    t_load = inv.actuator_force * d.screw_lead / (2 * math.pi * d.gear_ratio)
    w = res.motor_speed
    sliding = np.abs(w) > 1.0  # rad/s; the soft friction loss creeps at ~1e-3 rad/s
    law_f = -friction_torque(law, t_load, w)
    # a sample's friction is the bound set at the last update (< 1 ms before): the load
    # torque moves by < 1e-3 N m/ms on this motion; the regime flips only at reversals
    assert_allclose(res.extras["friction_torque"][sliding], law_f[sliding], rtol=0,
                    atol=2e-3)
    power = friction_bound(law, t_load, w) * np.abs(w) + law.viscous * w**2
    dissipated = np.trapezoid(power, motion.t, axis=0)
    extra_work = res.extras["motor_work"] - every_step.extras["motor_work"]
    # 0.5 %: the 100 Hz quadrature of a power with kinks at each reversal (measured 0.1 %)
    assert_allclose(extra_work, dissipated, rtol=5e-3)
    assert res.meta["servo"]["friction"]["coulomb"] == drive.motor.coulomb_torque


def test_infinite_counts_is_no_quantisation(ideal, sine, every_step):
    motion, inv = sine
    res = simulate(ideal, motion, "upu", feedforward=inv,
                   servo=ServoSpec(rate=1 / H, counts_per_rev=math.inf))
    assert np.array_equal(res.leg_length_error, every_step.leg_length_error)
    assert res.meta["servo"]["quantum"] is None


def test_servo_with_an_external_wrench_is_refused(drive):
    motion = trajectory.default_motion(drive, duration=0.05)
    with pytest.raises(SimulationOptionError, match="servo with an external_wrench"):
        simulate(drive, motion, "upu", servo=ServoSpec(rate=1e3),
                 external_wrench=np.zeros((len(motion), 6)))


def test_bit_for_bit_reproducible(drive, sine):
    motion, inv = sine
    spec = ServoSpec(rate=500.0, counts_per_rev=2 ** 16, integral=2.0,
                     friction_compensation=True)
    a = simulate(drive, motion, "upu", feedforward=inv, servo=spec)
    b = simulate(drive, motion, "upu", feedforward=inv, servo=spec)
    for f in ("leg_length", "motor_torque", "actuator_force", "position_error"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    for k in ("commanded_torque", "encoder_reading", "friction_torque", "platform_position"):
        assert np.array_equal(a.extras[k], b.extras[k]), k


def test_homing_offset_shifts_the_indicated_length_only(drive, sine):
    """[home] leg_length_offset (true = indicated + offset): the calibrated controller
    commands and reads indicated lengths alike, so the run is the same bit for bit and the
    reported encoder length is the true one less the offset, exactly."""
    motion, inv = sine
    spec = ServoSpec(rate=500.0, counts_per_rev=2 ** 16)
    offset = np.array([1e-5, -2e-5, 3e-5, 0.0, 5e-6, -4e-5])
    a = simulate(drive, motion, "upu", feedforward=inv, servo=spec)
    b = simulate(dataclasses.replace(drive, leg_length_offset=offset), motion, "upu",
                 feedforward=inv, servo=spec)
    assert np.array_equal(a.leg_length, b.leg_length)
    assert np.array_equal(a.extras["encoder_reading"], b.extras["encoder_reading"])
    assert_allclose(b.extras["encoder_leg_length"], a.extras["encoder_leg_length"] - offset,
                    rtol=0, atol=1e-15)


def test_an_unstable_servo_is_an_error(drive, sine):
    """A damping ratio of 1e6 makes the sampled PD unstable: the run says so."""
    motion, inv = sine
    with pytest.raises(SimulationError, match="unstable"):
        simulate(drive, motion, "upu", feedforward=inv,
                 servo=ServoSpec(rate=1000.0, damping_ratio=1e6))


def test_a_reset_simulation_is_an_error(drive):
    """An unstable step makes MuJoCo reset the data, warning counters with it: a state
    whose time is not the sample's is refused, not recorded."""
    from nsrt_sim.multibody.digital import _check_state

    m = build_model(drive, "upu")
    d = mujoco.MjData(m)
    d.time = 1.0
    _check_state(d, d.warning.number.copy(), 1.0)  # in time: accepted
    d.time = 0.0  # what mj_resetData leaves
    with pytest.raises(SimulationError, match="reset the simulation before t = 1 s"):
        _check_state(d, d.warning.number.copy(), 1.0)


def test_friction_compensation_and_integral_reduce_the_friction_error(drive, sine):
    """With friction, the plain PD leaves an error of the friction over kp; adding the
    model's friction to the command removes most of it (the model is the plant's law)."""
    motion, inv = sine
    plain = simulate(drive, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H))
    comp = simulate(drive, motion, "upu", feedforward=inv,
                    servo=ServoSpec(rate=1 / H, friction_compensation=True))
    e_plain = np.abs(plain.leg_length_error).max()
    assert np.abs(comp.leg_length_error).max() < 0.5 * e_plain


def test_linear_encoder_closes_the_loop_on_the_leg(ideal, sine):
    """A linear encoder of 1e-7 m: the reading is the quantised true leg length."""
    motion, inv = sine
    res = simulate(ideal, motion, "upu", feedforward=inv,
                   servo=ServoSpec(rate=1 / H, linear_encoder_resolution=1e-7))
    assert res.meta["servo"]["encoder"] == "linear"
    assert np.all(res.extras["encoder_reading"] <= res.leg_length + 1e-7)
    assert np.abs(res.leg_length_error).max() < 2e-6


def test_prismatic_legs(sine):
    """Without a drive train the servo holds the leg force, feedback the leg length."""
    nsrt = load_params("nsrt")
    motion = trajectory.default_motion(nsrt, duration=0.5)
    p = without_drive(nsrt)
    inv = driver.inverse(p, motion, "upu")
    res = simulate(p, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H))
    cont = simulate(p, motion, "upu", feedforward=inv)
    # after the start's transient: the start is settled under the continuous PD, whose
    # fixed point differs from the digital one (2e-8 m at 0.05 s, decaying as e^(-w t));
    # from 0.15 s (19 time constants). The stiff slides (kp 5.8e6 N/m) track to 5e-10 m,
    # the closures' deflection floor, and the two discretisations of the PD differ by
    # that floor's order (measured 5.5e-10 m): within twice the continuous run's error
    late = motion.t >= 0.15
    floor = np.abs(cont.leg_length_error).max()
    assert np.abs(res.leg_length_error - cont.leg_length_error)[late].max() <= 2 * floor
    assert res.motor_torque is None


def test_pieces():
    """The reference forms: quantiser, PD command, the friction law's regimes."""
    assert quantise(np.array([0.25, -0.25]), 0.1).tolist() == [0.2, -0.30000000000000004]
    cmd, sat = servo_command(np.ones(6), np.full(6, 0.1), np.zeros(6), np.zeros(6),
                             np.zeros(6), np.full(6, 10.0), np.ones(6), np.zeros(6), 1.5)
    assert np.all(cmd == 1.5) and sat.all()  # 1 + 10 * 0.1 = 2 > 1.5
    motor = load_params("nsrt").motor
    law = friction_law(motor)
    eta = motor.gear_efficiency * motor.screw_efficiency
    # motoring: the loss makes the motor supply T_L / eta; back-driving: T_L eta_b
    assert_allclose(friction_bound(law, 1.0, 1.0), motor.coulomb_torque + 1 / eta - 1)
    assert_allclose(friction_bound(law, 1.0, -1.0),
                    motor.coulomb_torque + 1 - motor.backdrive_efficiency)


@pytest.mark.parametrize("servo, what", [
    ("fast", "servo must be a ServoSpec"),
    (ServoSpec(rate=300.0), r"period .* whole number of timesteps"),
])
def test_bad_servo(drive, servo, what):
    motion = trajectory.default_motion(drive, duration=0.05)
    with pytest.raises(SimulationOptionError, match=what):
        simulate(drive, motion, "upu", servo=servo)


def test_counts_per_rev_needs_a_drive_train(sine):
    p = without_drive(load_params("nsrt"))
    motion = trajectory.default_motion(p, duration=0.05)
    with pytest.raises(SimulationOptionError, match="counts_per_rev needs a drive train"):
        simulate(p, motion, "upu", servo=ServoSpec(rate=1e3, counts_per_rev=4096))


def test_the_folded_update_is_the_plain_one(drive, sine, monkeypatch):
    """The fast update (terms regrouped into per-update tables) against its plain
    reference form, with every part on (friction, compensation, integral, saturation at
    90 % of the peak need): the same run to round-off (the loop is stable, so the
    regrouping's 1e-16 relative differences stay at ~1e-12 of the error)."""
    from nsrt_sim.multibody import digital
    motion, inv = sine
    params = dataclasses.replace(drive, motor=dataclasses.replace(
        drive.motor, peak_torque=0.9 * np.abs(inv.motor_torque).max()))
    spec = ServoSpec(rate=500.0, integral=2.0, friction_compensation=True)
    fast = simulate(params, motion, "upu", feedforward=inv, servo=spec,
                    max_position_error=1.0, max_orientation_error=1.0)
    monkeypatch.setattr(digital.DigitalServo, "update", digital.DigitalServo.update_reference)
    plain = simulate(params, motion, "upu", feedforward=inv, servo=spec,
                     max_position_error=1.0, max_orientation_error=1.0)
    assert fast.extras["saturated"].any()
    scale = np.abs(plain.leg_length_error).max()
    assert_allclose(fast.leg_length_error, plain.leg_length_error, rtol=0, atol=1e-9 * scale)
    assert_allclose(fast.motor_torque, plain.motor_torque, rtol=0,
                    atol=1e-9 * np.abs(plain.motor_torque).max())
    assert fast.meta["servo"]["time_in_saturation_s"] == plain.meta["servo"][
        "time_in_saturation_s"]


# --------------------------------------------------------------------------- compliant plant

@pytest.fixture(scope="module")
def rest(ideal):
    """1 s at rest at 45 deg, and the compliant run under the continuous PD."""
    from nsrt_sim.multibody.elastic_forward import simulate_elastic
    motion = trajectory.static(ideal, np.arange(101) * 0.01, elevation=np.radians(45))
    return motion, simulate_elastic(ideal, motion)


def test_compliant_plant_feedforward_given_reproduces_the_run(ideal, rest):
    from nsrt_sim.multibody.elastic_forward import simulate_elastic
    motion, cont = rest
    inv = driver.inverse(ideal, motion, "upu")
    again = simulate_elastic(ideal, motion, feedforward_torque=inv.motor_torque)
    for f in ("platform_offset", "spring_extension", "motor_angle_error"):
        assert np.array_equal(getattr(cont, f), getattr(again, f)), f
    assert np.array_equal(cont.result.motor_torque, again.result.motor_torque)


def test_compliant_plant_every_step_reproduces_the_continuous_pd(ideal, rest):
    """As on the rigid plant: the one-step delay changes the platform's offset (the sag,
    4.7e-5 m) by at most w h of it (measured 1.2e-4 of it)."""
    from nsrt_sim.multibody.elastic_forward import simulate_elastic
    motion, cont = rest
    dig = simulate_elastic(ideal, motion, servo=ServoSpec(rate=1 / H))
    wh = 2 * math.pi * BANDWIDTH * H
    sag = np.abs(cont.platform_offset[:, :3]).max()
    assert np.abs(dig.platform_offset - cont.platform_offset)[:, :3].max() <= wh * sag
    assert dig.result.meta["servo"]["steps_per_update"] == 1
    assert np.array_equal(dig.result.motor_torque, dig.result.extras["commanded_torque"])


def test_compliant_plant_linear_encoder_removes_the_legs_compression(ideal, rest):
    """The motor encoder cannot see the springs: at rest the leg is off its setpoint by
    the spring's extension (to the closures' soft deflection, < 2 % of it). A linear
    encoder on the leg (with the motor's velocity: the dual loop, stable where the
    non-collocated PD is not) brings the leg to its setpoint: the error falls below 1e-4
    of the extension once settled (0.9 s, 110 loop time constants)."""
    from nsrt_sim.multibody.elastic_forward import simulate_elastic
    motion, cont = rest
    ext = np.abs(cont.spring_extension[-1])
    assert_allclose(cont.result.leg_length_error[-1], cont.spring_extension[-1], rtol=0,
                    atol=0.02 * ext.max())
    lin = simulate_elastic(ideal, motion, servo=ServoSpec(
        rate=1 / H, linear_encoder_resolution=1e-12))
    assert lin.result.meta["servo"]["encoder"] == "linear"
    assert np.abs(lin.result.leg_length_error[-10:]).max() < 1e-4 * ext.max()
    assert np.abs(lin.spring_extension[-1]).max() > 0.5 * ext.max()  # still compressed


def test_the_plant_friction_is_the_sizing_loss():
    """The sizing's motor torque with losses (nsrt_sim.studies.sizing.ratings) minus the
    ideal torque is the plant's friction torque at the motor, in both regimes and both
    directions: one law (docs/drivetrain-notes.md section 9), to round-off."""
    from nsrt_sim.studies.sizing.ratings import load_torque, motor_torque
    params = load_params("nsrt")
    motor, d = params.motor, params.drive
    rng = np.random.default_rng(1)
    force = rng.normal(0.0, 3e3, 200)  # N, nut forces of either sign
    speed = rng.normal(0.0, 200.0, 200)  # rad/s, either sign
    ideal_t = rng.normal(0.0, 0.3, 200)  # N m
    lossy = motor_torque(ideal_t, force, speed, d.screw_lead, d.gear_ratio, motor)
    law = friction_law(motor)
    t_load = load_torque(force, d.screw_lead, d.gear_ratio)
    assert_allclose(lossy - ideal_t, friction_torque(law, t_load, speed), rtol=1e-12,
                    atol=1e-15)


def test_integral_action_removes_the_static_error(ideal):
    """At rest with zero feed-forward the PD leaves the load over kp (test above); the
    integral (corner f_i = 2 Hz, a tenth of the bandwidth) drives it out. Its slowest
    closed-loop pole lies near f_i (time constant 1 / (2 pi f_i) = 0.08 s): after 2 s (25
    of them, e^-25 = 1.4e-11) the motor error is below 1e-9 of the PD's static error
    (measured 1.2e-12)."""
    motion = trajectory.static(ideal, np.linspace(0.0, 2.0, 201), elevation=np.radians(45))
    inv = driver.inverse(ideal, motion, "upu")
    zero = np.zeros((len(motion), 6))
    pd = simulate(ideal, motion, "upu", feedforward=inv, servo=ServoSpec(rate=1 / H),
                  feedforward_torque=zero)
    pid = simulate(ideal, motion, "upu", feedforward=inv,
                   servo=ServoSpec(rate=1 / H, integral=2.0), feedforward_torque=zero)
    ref = _rotor_angles(ideal, inv)[-1]
    e_pd = np.abs(pd.extras["motor_angle"][-1] - ref)
    e_pid = np.abs(pid.extras["motor_angle"][-1] - ref)
    assert np.all(e_pid < 1e-9 * e_pd)
    assert pid.meta["servo"]["ki"][0] == pytest.approx(pid.meta["servo"]["kp"][0] * 4 * math.pi)
