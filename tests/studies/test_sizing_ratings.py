"""nsrt_sim.studies.sizing.ratings: loss model by hand, RMS over known waveforms, Euler buckling,
margins, the torque-speed envelope and every bad input named."""

import math

import numpy as np
import pytest

from nsrt_sim.params import ParameterError, drive_specs
from nsrt_sim.studies.sizing import ratings as sizing

# Hand-computation drive: lead 5 mm, gear 2:1, efficiencies 0.95 x 0.90 forward, 0.80 back,
# Coulomb 0.05 N m, viscous 1e-4 N m s/rad.
LEAD, GEAR = 0.005, 2.0
MOTOR = sizing.MotorSpec(rated_torque=1.27, peak_torque=3.8, max_speed_rpm=3000.0,
                         gear_efficiency=0.95, screw_efficiency=0.90,
                         backdrive_efficiency=0.80, coulomb_torque=0.05, viscous=1e-4)
# F = 1000 N: T_L = 0.005 * 1000 / (2 pi * 2) = 5 / (4 pi) = 0.3978874 N m.
TL_1000 = 5.0 / (4.0 * math.pi)


def test_load_torque_by_hand():
    assert sizing.load_torque(1000.0, LEAD, GEAR) == pytest.approx(0.3978874, abs=1e-7)


def test_motoring_by_hand():
    # Extending (w = +100 rad/s) against F = +1000 N: T_L w > 0, the motor drives.
    # Ideal torque T = T_L + 0.01 N m (0.01 accelerates the rotor, passes no gear):
    # T_m = 0.01 + 0.3978874 / (0.95 * 0.90) + 0.05 + 1e-4 * 100
    #     = 0.01 + 0.4653654 + 0.05 + 0.01 = 0.5353654 N m.
    T = sizing.motor_torque(TL_1000 + 0.01, 1000.0, 100.0, LEAD, GEAR, MOTOR)
    assert T == pytest.approx(0.5353654, abs=1e-7)


def test_back_driving_by_hand():
    # Retracting (w = -100 rad/s) under F = +1000 N: T_L w < 0, the load drives the motor.
    # T = T_L - 0.01 (rotor decelerating): T_m = -0.01 + 0.80 * 0.3978874 - 0.05 - 0.01
    #     = 0.2483099 N m; the motor absorbs power: T_m w = -24.83 W.
    T = sizing.motor_torque(TL_1000 - 0.01, 1000.0, -100.0, LEAD, GEAR, MOTOR)
    assert T == pytest.approx(0.2483099, abs=1e-7)
    # At w = 0 the drive counts as motoring (T_L w = 0), no friction: T_L / 0.855.
    T0 = sizing.motor_torque(TL_1000, 1000.0, 0.0, LEAD, GEAR, MOTOR)
    assert T0 == pytest.approx(0.3978874 / 0.855, abs=1e-7)


def test_self_locking_by_hand():
    # Back-drive efficiency -0.2 (self-locking): lowering the same load takes motor work.
    # T_m = -0.01 + (-0.2) * 0.3978874 - 0.05 - 0.01 = -0.1495775 N m, same sign as w.
    locked = sizing.MotorSpec(**{**MOTOR.__dict__, "backdrive_efficiency": -0.2})
    assert locked.self_locking and not MOTOR.self_locking
    T = sizing.motor_torque(TL_1000 - 0.01, 1000.0, -100.0, LEAD, GEAR, locked)
    assert T == pytest.approx(-0.1495775, abs=1e-7)
    assert T * -100.0 > 0  # motoring
    # Holding: the locked train holds for free; the back-drivable one needs 0.8 T_L.
    assert sizing.holding_torque(1000.0, LEAD, GEAR, locked) == 0.0
    assert sizing.holding_torque(1000.0, LEAD, GEAR, MOTOR) == pytest.approx(0.8 * TL_1000)
    assert sizing.holding_torque(1000.0, LEAD, GEAR, MOTOR, brake=True) == 0.0


def test_rms_of_a_sine_and_with_dwell():
    # Trapezoidal rule on uniform samples over whole periods integrates sin^2 exactly.
    A, period = 2.0, 0.5
    t = np.linspace(0.0, 4 * period, 801)
    v = A * np.sin(2 * np.pi * t / period)
    assert sizing.rms(t, v) == pytest.approx(A / math.sqrt(2), rel=1e-12)
    # Dwell 6 s at 1.5 after 2 s of sine: sqrt((A^2/2 * 2 + 1.5^2 * 6) / 8) = sqrt(17.5/8).
    assert sizing.rms(t, v, 6.0, 1.5) == pytest.approx(math.sqrt(17.5 / 8.0), rel=1e-12)


def lossless(**kw):
    base = dict(rated_torque=1.0, peak_torque=2.0, max_speed_rpm=3000.0, gear_efficiency=1.0,
                screw_efficiency=1.0, backdrive_efficiency=1.0)
    return sizing.MotorSpec(**{**base, **kw})


def test_size_actuators_on_a_known_duty_cycle():
    # Constant push F0 = 1000 N, constant extension w = 50 rad/s, and a sinusoidal rotor
    # torque A sin: motoring throughout, so T_m = A sin + c with
    # c = T_L / (0.95 * 0.90) + 0.05 + 1e-4 * 50; over whole periods RMS^2 = c^2 + A^2/2.
    # Then 3 s of dwell held at 0.80 T_L (back-drivable).
    t = np.linspace(0.0, 2.0, 401)
    A = 0.3
    sine = A * np.sin(2 * np.pi * 2.0 * t)
    F = np.full((t.size, 6), 1000.0)
    T = TL_1000 + np.tile(sine[:, None], (1, 6))
    w = np.full((t.size, 6), 50.0)
    c = TL_1000 / 0.855 + 0.05 + 5e-3
    s = sizing.size_actuators(t, T, F, w, LEAD, GEAR, MOTOR, sizing.DutyCycle(dwell_time=3.0))
    hold = 0.8 * TL_1000
    expect_rms = math.sqrt(((c**2 + A**2 / 2) * 2.0 + hold**2 * 3.0) / 5.0)
    np.testing.assert_allclose(s.rms_torque, expect_rms, rtol=1e-12)
    np.testing.assert_allclose(s.holding_torque, hold, rtol=1e-12)
    np.testing.assert_allclose(s.peak_torque, c + A, rtol=1e-9)  # sin = 1 is sampled
    np.testing.assert_allclose(s.max_speed_rpm, 50.0 * 60 / (2 * math.pi), rtol=1e-12)
    np.testing.assert_allclose(s.peak_power, (c + A) * 50.0, rtol=1e-9)
    np.testing.assert_array_equal(s.backdrive_energy, 0.0)
    np.testing.assert_allclose(s.rated_margin, 1.27 / expect_rms, rtol=1e-12)
    np.testing.assert_allclose(s.peak_margin, 3.8 / (c + A), rtol=1e-9)
    np.testing.assert_allclose(s.speed_margin, 3000.0 / (50.0 * 60 / (2 * math.pi)),
                               rtol=1e-12)
    assert s.failures() == [] and s.buckling_margin is None
    # Same with a brake: the dwell contributes nothing.
    sb = sizing.size_actuators(t, T, F, w, LEAD, GEAR, MOTOR,
                               sizing.DutyCycle(dwell_time=3.0, brake=True))
    np.testing.assert_allclose(sb.rms_torque, math.sqrt((c**2 + A**2 / 2) * 2.0 / 5.0),
                               rtol=1e-12)


def test_back_driven_energy_and_power_balance():
    # Lossless train, lowering: F = 1000 N pushing while retracting at -100 rad/s, T = T_L.
    # The load drives the motor: T_m w = -100 T_L W for 2 s, so 200 T_L J come back.
    t = np.linspace(0.0, 2.0, 11)
    F = np.full((11, 6), 1000.0)
    s = sizing.size_actuators(t, np.full((11, 6), TL_1000), F, np.full((11, 6), -100.0),
                              LEAD, GEAR, lossless())
    np.testing.assert_allclose(s.backdrive_energy, 200.0 * TL_1000, rtol=1e-12)
    np.testing.assert_array_equal(s.peak_power, 0.0)
    # Power balance: the returned energy is the work of the force, F * leg speed * time,
    # with leg speed = w p / (2 pi N) (lossless screw).
    np.testing.assert_allclose(s.backdrive_energy, 1000.0 * 100.0 * LEAD / (2 * math.pi * GEAR)
                               * 2.0, rtol=1e-12)


def test_envelope_regions_and_failures():
    m = lossless(max_speed_rpm=60.0 / (2 * math.pi) * 100.0)  # max speed 100 rad/s
    T = np.array([0.5, 1.0, 1.5, 2.0, 2.5, 0.5])
    w = np.array([10.0, 100.0, 10.0, 10.0, 10.0, 100.5])
    np.testing.assert_array_equal(sizing.envelope_region(T, w, m),
                                  [sizing.CONTINUOUS, sizing.CONTINUOUS, sizing.INTERMITTENT,
                                   sizing.INTERMITTENT, sizing.OUTSIDE, sizing.OUTSIDE])
    t = np.array([0.0, 1.0])
    s = sizing.size_actuators(t, np.vstack([T, T]), np.zeros((2, 6)), np.vstack([w, w]),
                              LEAD, GEAR, m)
    assert s.failures() == ["rated_margin", "peak_margin", "speed_margin"]


def test_buckling_against_a_hand_number():
    # Steel screw, d_r = 21 mm, E = 200 GPa, K = 0.7, L = 1.0 m:
    # I = pi d^4 / 64 = pi * 1.94481e-7 / 64 = 9.54656e-9 m^4;
    # F_cr = pi^2 * 200e9 * 9.54656e-9 / (0.7 * 1.0)^2 = 18843.9 / 0.49 = 38457 N.
    screw = sizing.ScrewSpec(root_diameter=0.021, youngs_modulus=200e9, end_fixity=0.7,
                             length_factor=1.0, length_offset=-0.30)
    assert screw.critical_load(1.30) == pytest.approx(38457.0, rel=2e-5)
    # F_cr ~ 1/L^2: at L = 0.5 m four times that.
    assert screw.critical_load(0.80) == pytest.approx(4 * 38457.0, rel=2e-5)
    # Margin against the largest compression at its own length: leg 1 pushes 10 kN at
    # L = 1.0 m (margin 3.8457) and 20 kN at L = 0.5 m (7.6914): the first is worse.
    # Tension (F < 0) never buckles: legs 2-6 pull, margin inf, index -1.
    t = np.array([0.0, 1.0])
    ll = np.array([[1.30] * 6, [0.80] * 6])
    F = np.array([[1e4] + [-5e4] * 5, [2e4] + [-5e4] * 5])
    z = np.zeros((2, 6))
    s = sizing.size_actuators(t, z, F, z, LEAD, GEAR, MOTOR, leg_length=ll, screw=screw)
    assert s.buckling_margin[0] == pytest.approx(3.8457, rel=2e-5)
    assert s.buckling_index[0] == 0
    assert np.all(np.isinf(s.buckling_margin[1:])) and np.all(s.buckling_index[1:] == -1)
    with pytest.raises(ValueError, match="unsupported screw length"):
        screw.critical_load(0.25)


GOOD_MOTOR = dict(rated_torque=1.27, peak_torque=3.8, max_speed_rpm=3000, gear_efficiency=0.95,
                  screw_efficiency=0.90, backdrive_efficiency=0.80, coulomb_torque=0.05,
                  viscous=1e-4)
GOOD_SCREW = dict(root_diameter=0.021, youngs_modulus=2.0e11, end_fixity=0.7,
                  unsupported_length_factor=1.0, unsupported_length_offset=-0.30)


def test_tables_parse():
    m = drive_specs.motor_from_table(GOOD_MOTOR, "x.toml")
    assert m == MOTOR
    assert m.max_speed == pytest.approx(3000 * 2 * math.pi / 60)
    req = {k: v for k, v in GOOD_MOTOR.items() if k not in ("coulomb_torque", "viscous")}
    assert drive_specs.motor_from_table(req, "x.toml").coulomb_torque == 0.0
    s = drive_specs.screw_from_table(GOOD_SCREW, "x.toml")
    assert s.unsupported_length(1.3) == pytest.approx(1.0)


_BAD_MOTOR = [("rated_torque", 0.0), ("rated_torque", "1"), ("peak_torque", 1.0),
              ("max_speed_rpm", -1.0), ("gear_efficiency", 1.1), ("gear_efficiency", 0.0),
              ("screw_efficiency", math.nan), ("backdrive_efficiency", 1.5),
              ("coulomb_torque", -0.1), ("viscous", True), ("rated_torqe", 1.0),
              ("peak_torque", None)]
_BAD_SCREW = [("root_diameter", 0.0), ("youngs_modulus", -1.0), ("end_fixity", "0.7"),
              ("unsupported_length_offset", math.inf), ("length", 1.0),
              ("root_diameter", None)]


@pytest.mark.parametrize("name, key, value", [("motor", k, v) for k, v in _BAD_MOTOR]
                         + [("screw", k, v) for k, v in _BAD_SCREW])
def test_bad_motor_and_screw_keys_are_named(name, key, value):
    table = dict({"motor": GOOD_MOTOR, "screw": GOOD_SCREW}[name])
    if value is None:
        del table[key]
    else:
        table[key] = value
    reader = getattr(drive_specs, f"{name}_from_table")
    with pytest.raises(ParameterError, match=rf"x\.toml: \[{name}\.{key}\]"):
        reader(table, "x.toml")


def test_a_table_that_is_not_a_table_is_named():
    with pytest.raises(ParameterError, match=r"\[motor\] must be a table"):
        drive_specs.motor_from_table(3.0, "x.toml")


@pytest.mark.parametrize("kw, name", [
    (dict(t=np.array([0.0, 0.0])), "t"),
    (dict(t=np.zeros(1)), "t"),
    (dict(torque=np.zeros((3, 6))), "torque"),
    (dict(force=np.full((2, 6), np.nan)), "force"),
    (dict(speed=np.zeros((2, 5))), "speed"),
    (dict(lead=0.0), "lead"),
    (dict(gear_ratio=-2.0), "gear_ratio"),
    (dict(motor="m"), "motor"),
    (dict(screw=sizing.ScrewSpec(0.02, 2e11, 0.7)), "leg_length"),
    (dict(leg_length=np.ones((2, 4)), screw=sizing.ScrewSpec(0.02, 2e11, 0.7)),
     "leg_length"),
])
def test_bad_arguments_are_named(kw, name):
    args = dict(t=np.array([0.0, 1.0]), torque=np.zeros((2, 6)), force=np.zeros((2, 6)),
                speed=np.zeros((2, 6)), lead=LEAD, gear_ratio=GEAR, motor=MOTOR)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        sizing.size_actuators(**args)


def test_rms_names_bad_arguments():
    with pytest.raises(ValueError, match="values"):
        sizing.rms(np.array([0.0, 1.0]), np.zeros(3))
    with pytest.raises(ValueError, match="dwell_time"):
        sizing.rms(np.array([0.0, 1.0]), np.zeros(2), -1.0)
