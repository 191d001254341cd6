"""The feed-forward variants of the control study against independent computations."""

import math
from dataclasses import replace

import numpy as np
import pytest

from nsrt_sim import driver, trajectory
from nsrt_sim.params import load_params
from nsrt_sim.studies.control import feedforward as ffm
from nsrt_sim.studies.control.motions import mid_elevation, study_motion

PARAMS = load_params("nsrt")
#: The validation suite's tolerance of the drive train's motor torque, analytic exact vs
#: MuJoCo inverse, relative to the peak (validation/cases.py, "drive"); measured here 3.2e-13
#: (exact, move) and 3.5e-13 (static, move at rest).
SUITE_TOL = 5e-11


@pytest.fixture(scope="module")
def move():
    return study_motion(PARAMS, "move")


def _peak_rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_none_is_zero(move):
    ff = ffm.feedforward(PARAMS, move, "none")
    assert ff.motor_torque.shape == (len(move), 6) and not ff.motor_torque.any()
    assert ff.drive_torque.shape == (len(move), 2) and not ff.drive_torque.any()


def test_exact_against_the_mujoco_inverse(move):
    a = ffm.feedforward(PARAMS, move, "exact")
    b = ffm.feedforward(PARAMS, move, "mujoco")
    assert _peak_rel(a.motor_torque, b.motor_torque) < SUITE_TOL


def test_static_is_the_mujoco_inverse_at_rest(move):
    # gravity only: the independent engine at each pose and elevation with every rate zero
    st = ffm.feedforward(PARAMS, move, "static")
    inv = driver.inverse(PARAMS, ffm.at_rest(move), "upu")
    assert _peak_rel(st.motor_torque, inv.motor_torque) < SUITE_TOL
    # and the motion's dynamics are not in it: the exact torques differ by 9.7 % of peak
    ex = ffm.feedforward(PARAMS, move, "exact")
    assert _peak_rel(st.motor_torque, ex.motor_torque) > 1e-2


def test_held_base_equals_exact_when_the_base_is_still(move):
    # the move runs at a fixed elevation: holding the base changes nothing, bit for bit
    a = ffm.feedforward(PARAMS, move, "exact-held-base")
    b = ffm.feedforward(PARAMS, move, "exact")
    assert np.array_equal(a.motor_torque, b.motor_torque)


def test_no_drive_is_the_exact_model_at_rest(move):
    # the rotor's and screw's inertia do nothing at rest: the inertia-free drive equals
    # the exact model there (measured: bit for bit)
    rest = ffm.at_rest(move)
    a = ffm.feedforward(PARAMS, rest, "exact-no-drive")
    b = ffm.feedforward(PARAMS, rest, "exact")
    assert _peak_rel(a.motor_torque, b.motor_torque) < 1e-12
    # moving, the reflected rotor inertia (6.7e3 kg per leg) is most of the dynamic torque
    # (measured 9.3 % of the peak torque on the move)
    c = ffm.feedforward(PARAMS, move, "exact-no-drive")
    d = ffm.feedforward(PARAMS, move, "exact")
    assert _peak_rel(c.motor_torque, d.motor_torque) > 1e-2


def test_uncompensated_setpoints_drop_the_passive_rotation(move):
    from nsrt_sim.multibody.forward_model import build_model
    from nsrt_sim.multibody.index import model_index

    inv = driver.inverse(PARAMS, move, "upu")
    rotors = model_index(build_model(PARAMS, "upu")).rotor_qpos
    ff = ffm.feedforward(PARAMS, move, "uncompensated")
    sp, table = ffm.command(PARAMS, inv, ff, rotors)
    assert table.shape == (len(move), 8)
    assert np.array_equal(table[:, :6], ffm.feedforward(PARAMS, move, "exact").motor_torque)
    # theta_m = N [(2 pi / p)(l - l_home) + phi] (docs/drivetrain-notes.md section 1): the
    # compensated minus the uncompensated setpoint is N phi, phi from MuJoCo's own hinges
    d = PARAMS.drive
    diff = inv.extras["qpos"][:, rotors] - sp.extras["qpos"][:, rotors]
    scale = d.gear_ratio * 2 * math.pi / d.screw_lead * float(np.abs(inv.leg_length).max())
    assert np.abs(diff - d.gear_ratio * inv.passive_rotation).max() < 1e-12 * scale
    assert np.abs(inv.passive_rotation).max() > 1e-4  # the move does turn the pistons


def test_command_keeps_the_inverse_for_compensated_variants(move):
    inv = driver.inverse(PARAMS, move, "upu")
    ff = ffm.feedforward(PARAMS, move, "none")
    sp, table = ffm.command(PARAMS, inv, ff, np.arange(6))
    assert sp is inv and not table.any()
    short = replace(ff, motor_torque=ff.motor_torque[:-1])
    with pytest.raises(ffm.ControlError, match="motor torque of shape"):
        ffm.command(PARAMS, inv, short, np.arange(6))


def test_bad_variants_and_no_drive_table():
    m = trajectory.static(PARAMS, np.linspace(0, 1, 3), elevation=mid_elevation(PARAMS))
    with pytest.raises(ffm.ControlError, match="unknown feed-forward variant 'ideal'"):
        ffm.feedforward(PARAMS, m, "ideal")
    with pytest.raises(ffm.ControlError, match="give each variant once"):
        ffm.check_variants(("exact", "exact"))
    with pytest.raises(ffm.ControlError, match="has no \\[drive\\] table"):
        ffm.feedforward(replace(PARAMS, drive=None), m, "exact")
