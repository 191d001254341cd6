"""The control study's plant against the servo's closed form (docs/control-notes.md
section 2)."""

import math

import numpy as np

from nsrt_sim import driver, trajectory
from nsrt_sim.params import load_params
from nsrt_sim.studies.control import feedforward as ffm
from nsrt_sim.studies.control.motions import mid_elevation

PARAMS = load_params("nsrt")


def test_no_feedforward_sags_by_the_static_torque_over_kp():
    # at rest with no feed-forward each motor's PD carries its static torque:
    # kp (theta_ref - theta) = T_static, so the leg is short by (p / 2 pi N) T_static / kp
    t = np.linspace(0.0, 2.0, 201)
    m = trajectory.static(PARAMS, t, elevation=mid_elevation(PARAMS))
    none = ffm.feedforward(PARAMS, m, "none")
    static = ffm.feedforward(PARAMS, m, "static")
    inv = driver.inverse(PARAMS, m, "upu")
    res = driver.simulate(PARAMS, m, "upu", feedforward=inv,
                          feedforward_torque=ffm.torque_table(PARAMS, none, inv),
                          max_position_error=0.05)
    kp = np.array([res.meta["kp"][k] for k in list(res.meta["kp"])[:6]])
    d = PARAMS.drive
    expect = -d.screw_lead / (2 * math.pi * d.gear_ratio) * static.motor_torque[-1] / kp
    # against the run with the exact feed-forward: the soft closures' own deflection under
    # the same load (the floor, docs/control-notes.md section 4) is in both and cancels
    ref = driver.simulate(PARAMS, m, "upu", feedforward=inv)
    got = res.leg_length_error[-1] - ref.leg_length_error[-1]
    assert np.abs(expect).max() > 2e-5  # tens of um on the most loaded leg
    # 2 s is 40 time constants of the critically damped 20 Hz servo: settled. What is left
    # is the load's change with the sagged pose and the passive rotation's share of the
    # motor angle, both of order the pitch term p / (2 pi l) ~ 1e-3 of the sag or below
    # (measured 6.1e-5 of the largest sag)
    assert np.abs(got - expect).max() < 5e-4 * np.abs(expect).max()
