"""The ``feedforward_torque`` input of the forward simulation (nsrt_sim/multibody/forward.py).

The reference is the same run with the exact inverse's own feed-forward: given that
feed-forward explicitly the run must be the same run, bit for bit; a changed feed-forward
changes the recorded motor torque by exactly the change at the samples (the recorded torque
is feed-forward + PD at the sample state, and the PD part is the same function of the state).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nsrt_sim import driver, trajectory
from nsrt_sim.driver import SimulationOptionError, simulate
from nsrt_sim.params import load_params


@pytest.fixture(scope="module")
def drive():
    """The NSRT set with its drive train (the leg actuators are the motors)."""
    return load_params("nsrt")


@pytest.fixture(scope="module")
def short(drive):
    """0.3 s of the default NSRT sinusoid, its exact inverse and the run with it."""
    motion = trajectory.default_motion(drive, duration=0.3)
    inv = driver.inverse(drive, motion, "upu")
    return motion, inv, simulate(drive, motion, "upu", feedforward=inv)


def _same(a, b):
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y), f.name
    for k, v in a.extras.items():
        assert np.array_equal(v, b.extras[k]), k


def test_the_exact_feedforward_given_reproduces_the_run(drive, short):
    motion, inv, base = short
    ff8 = np.concatenate([inv.motor_torque, inv.drive_torque], axis=1)
    for ff in (inv.motor_torque, ff8):  # legs only (drives from the inverse), or all 8
        res = simulate(drive, motion, "upu", feedforward=inv, feedforward_torque=ff)
        _same(base, res)
        assert res.meta["feedforward"].startswith("feedforward_torque")
    assert base.meta["feedforward"] == "exact inverse"
    assert "feedforward_drive_torque" in res.extras


def test_prismatic_legs_take_leg_forces(nsrt):
    """Without a drive train the leg columns are forces (N): the inverse's reproduce."""
    motion = trajectory.default_motion(nsrt, duration=0.2)
    inv = driver.inverse(nsrt, motion, "upu")
    base = simulate(nsrt, motion, "upu", feedforward=inv)
    res = simulate(nsrt, motion, "upu", feedforward=inv, feedforward_torque=inv.actuator_force)
    _same(base, res)
    assert np.array_equal(res.extras["feedforward_force"], inv.actuator_force)


def test_a_changed_feedforward_is_the_one_applied(drive, short):
    """A constant 0.01 N m more on leg 1 (0.3 % of the 3.8 N m peak). At sample 0 both runs
    have the same position (the settled start); its synchronised velocity takes the state
    after the first step, which the extra torque changed, so the recorded torque differs
    by 0.01 - kv (motor speed change) exactly; the other legs' by their own kv terms."""
    motion, inv, base = short
    ff = inv.motor_torque.copy()
    ff[:, 0] += 0.01
    res = simulate(drive, motion, "upu", feedforward=inv, feedforward_torque=ff)
    assert np.array_equal(res.extras["feedforward_motor_torque"], ff)
    kv = np.array(list(res.meta["kv"].values()))[:6]  # N m s/rad, legs
    d_speed = res.motor_speed[0] - base.motor_speed[0]
    expect = -kv * d_speed + np.array([0.01, 0, 0, 0, 0, 0])
    assert abs(d_speed[0]) > 0
    # round-off of the sums of ~0.1 N m terms: 1e-14 N m; 1e-12 is 1e-10 of the change
    np.testing.assert_allclose(res.motor_torque[0] - base.motor_torque[0], expect,
                               rtol=0, atol=1e-12)
    assert np.abs(res.leg_length[-1] - base.leg_length[-1]).max() > 0


@pytest.mark.parametrize("ff, what", [
    (np.zeros((3, 6)), r"feedforward_torque must be \(31, 6 or 8\)"),
    (np.zeros((31, 7)), r"got shape \(31, 7\)"),
    ("abc", "feedforward_torque must be"),
    (np.full((31, 6), np.nan), "feedforward_torque must be finite"),
])
def test_bad_feedforward_torque(drive, short, ff, what):
    motion, inv, _ = short
    with pytest.raises(SimulationOptionError, match=what):
        simulate(drive, motion, "upu", feedforward=inv, feedforward_torque=ff)


def test_a_fixed_mount_takes_six_columns_only(tsai):
    motion = trajectory.default_motion(tsai, duration=0.01)
    with pytest.raises(SimulationOptionError, match=r"must be \(\d+, 6\)"):
        simulate(tsai, motion, "upu", timestep=5e-4,
                 feedforward_torque=np.zeros((len(motion), 8)))
