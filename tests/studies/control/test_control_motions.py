"""The control study's motions."""

import math

import numpy as np

from nsrt_sim import driver
from nsrt_sim.params import load_params
from nsrt_sim.studies.control import motions

PARAMS = load_params("nsrt")


def test_fast_motion_is_within_the_drive_limits():
    # checked with the other engine: the MuJoCo inverse's motor speed and torque
    m = motions.fast_motion(PARAMS)
    inv = driver.inverse(PARAMS, m, "upu")
    mot = PARAMS.motor
    speed = float(np.abs(inv.motor_speed).max())
    limit = mot.max_speed_rpm * 2 * math.pi / 60
    # the scale is set on the analytic model's peak speed: 0.9 of the limit, to round-off
    assert abs(speed - motions.FAST_FRACTION * limit) < 1e-9 * limit
    assert float(np.abs(inv.motor_torque).max()) <= motions.FAST_FRACTION * mot.peak_torque


def test_study_motions():
    track = motions.study_motion(PARAMS, "track")
    assert track.t[-1] == motions.TRACK[4] and np.allclose(np.diff(track.t), 0.1)
    slew = motions.study_motion(PARAMS, "slew")
    mt = PARAMS.mount
    assert math.isclose(slew.elevation[0], mt.elevation_min, abs_tol=1e-12)
    assert math.isclose(slew.elevation[-1], mt.elevation_max, abs_tol=1e-12)
    move = motions.study_motion(PARAMS, "move")
    assert move.name.startswith("move to the worst corner")
    assert np.allclose(move.elevation, motions.mid_elevation(PARAMS))
