"""Analytic vs MuJoCo exact inverse on seeded random states, far beyond the mount's rates.

The validation catalog uses the mount's real limits (0.5 deg/s, 0.5 deg/s^2), where the
Coriolis, centripetal and Euler terms of the base motion are small. Here every sample is an
independent random state: a pose in the workspace, random platform twist and acceleration,
and elevation/azimuth angles, rates (up to 1 rad/s) and accelerations (up to 2 rad/s^2), so
that the moving-base terms are a large part of every force. The two implementations share no
physics code (tests/test_import_isolation.py); they must agree to round-off.
"""

import numpy as np
import pytest

import analytic
from nsrt_sim import driver
from nsrt_sim.params import load_params, without_drive
from nsrt_sim.rotations import rpy_to_matrix
from nsrt_sim.trajectory import Motion, check_motion

NSRT = without_drive(load_params("nsrt"))  # the MuJoCo engine has prismatic legs


def _random_states(n: int, seed: int) -> Motion:
    rng = np.random.default_rng(seed)
    pose = np.concatenate([NSRT.home_position + rng.uniform(-0.03, 0.03, (n, 3)),
                           rng.uniform(-0.03, 0.03, (n, 3))], axis=1)
    u = lambda s, shape: rng.uniform(-s, s, shape)  # noqa: E731
    m = Motion(t=np.arange(n) * 1e-3, position=pose[:, :3], rotation=rpy_to_matrix(pose[:, 3:]),
               velocity=u(0.2, (n, 3)), angular_velocity=u(0.3, (n, 3)),
               acceleration=u(2.0, (n, 3)), angular_acceleration=u(3.0, (n, 3)),
               elevation=rng.uniform(0.1, 1.5, n), elevation_rate=u(1.0, n),
               elevation_acc=u(2.0, n), azimuth=u(np.pi, n), azimuth_rate=u(1.0, n),
               azimuth_acc=u(2.0, n), name="random states")
    # Poses within the stroke (raises otherwise); the base rates exceed the mount limits on
    # purpose, so the mount check is applied to a copy with the base at rest.
    check_motion(NSRT, _with_base_zeroed(m))
    return m


def _with_base_zeroed(m: Motion) -> Motion:
    kw = {k: getattr(m, k) for k in ("t", "position", "rotation", "velocity",
                                      "angular_velocity", "acceleration",
                                      "angular_acceleration")}
    z = np.zeros(len(m))
    e = np.full(len(m), np.radians(45.0))
    return Motion(**kw, elevation=e, elevation_rate=z, elevation_acc=z, azimuth=z,
                  azimuth_rate=z, azimuth_acc=z, name=m.name)


@pytest.mark.parametrize("analytic_variant, mujoco_variant",
                         [("exact", "upu"), ("exact_ups", "ups")])
def test_random_states_agree(analytic_variant, mujoco_variant):
    m = _random_states(200, seed=20261214)
    a = analytic.inverse_dynamics(NSRT, m, analytic_variant)
    b = driver.inverse(NSRT, m, mujoco_variant)
    # The moving base must matter here, or this test would not test it: compare with the
    # same platform motion on a base at rest.
    still = analytic.inverse_dynamics(NSRT, _with_base_zeroed(m), analytic_variant)
    f_peak = np.abs(a.actuator_force).max()
    assert np.abs(a.actuator_force - still.actuator_force).max() > 0.05 * f_peak
    # Round-off of two independent double-precision computations: 1e-12 of the peak (the
    # validation tolerance is 1e-8; measured agreement is ~1e-15).
    np.testing.assert_allclose(b.actuator_force, a.actuator_force, rtol=0, atol=1e-12 * f_peak)
    t_peak = np.abs(a.drive_torque).max()
    np.testing.assert_allclose(b.drive_torque, a.drive_torque, rtol=0, atol=1e-12 * t_peak)
    for k in ("top_joint_force", "base_joint_force"):
        peak = np.abs(getattr(a, k)).max()
        np.testing.assert_allclose(getattr(b, k), getattr(a, k), rtol=0, atol=1e-12 * peak)
    # Joint moments are small (U-joint cross-axis moments): judge them against force x leg.
    scale = np.abs(a.top_joint_force).max() * NSRT.home_leg_lengths.mean()
    for k in ("top_joint_moment", "base_joint_moment"):
        np.testing.assert_allclose(getattr(b, k), getattr(a, k), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(b.passive_rotation_rate, a.passive_rotation_rate, rtol=0,
                               atol=1e-12)
