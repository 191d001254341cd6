"""Analytic kinematics against finite differences of positions and angles; IK/FK round trips.

The motions are sinusoids with analytic derivatives, so positions at shifted times come from
the same closed form; 8th-order central differences with h = 1 ms of ~0.5 Hz signals have a
truncation error ~(2 pi f h)^8 ~ 1e-22 and a rounding error ~eps * x / h (first derivative)
or eps * x / h^2 (second): tolerances below are set from those.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from analytic_cases import AMP, FREQ, PHASE, tilted
from numpy.testing import assert_allclose

from analytic import (
    ForwardKinematicsError,
    UJointSingularityError,
    forward_kinematics,
    inverse_dynamics,
    inverse_kinematics,
    ujoint_angles,
)
from analytic.kinematics import leg_lengths_and_jacobian, solve6
from nsrt_sim.kinematics.rotations import rotvec_to_matrix
from nsrt_sim.params import load_params
from nsrt_sim.trajectory import sinusoid, static

# Every test on both paths of the forces-only calls (numpy; the compiled loop if numba is
# installed): tests/conftest.py::analytic_path.
pytestmark = pytest.mark.usefixtures("analytic_path")

FD1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
FD2 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])
H = 1e-3


@pytest.fixture(scope="module", params=["auto", "tilted"])
def params(request):
    p = load_params("nsrt")
    return p if request.param == "auto" else tilted(p)


def motion(params, t):
    return sinusoid(params, t, AMP, FREQ, PHASE, elevation=np.radians(45.0))


def shifted(params, t, fn):
    """fn(motion at t + k h) for k = -4..4, stacked on axis 0."""
    return np.stack([fn(motion(params, t + k * H)) for k in range(-4, 5)])


def d1(x):
    return np.tensordot(FD1, x, 1) / H


def d2(x):
    return np.tensordot(FD2, x, 1) / H**2


T = np.linspace(0.1, 9.0, 23)


def test_leg_rates_and_accelerations(params):
    ik = inverse_kinematics(params, motion(params, T))
    lengths = shifted(params, T, lambda m: inverse_kinematics(params, m).length)
    # rounding: eps * 1 m / h ~ 2e-13 m/s and eps / h^2 ~ 2e-10 m/s^2 (x10 margin)
    assert_allclose(ik.rate, d1(lengths), rtol=0, atol=3e-12)
    assert_allclose(ik.acc, d2(lengths), rtol=0, atol=3e-9)
    assert np.abs(ik.acc).max() > 1e-3  # not a trivial comparison


def test_leg_angular_velocity_and_acceleration(params):
    ik = inverse_kinematics(params, motion(params, T))
    units = shifted(params, T, lambda m: inverse_kinematics(params, m).unit)
    sdot = d1(units)
    assert_allclose(np.cross(ik.w_perp, ik.unit), sdot, rtol=0, atol=3e-12)
    assert_allclose(np.sum(ik.w_perp * ik.unit, -1), 0.0, atol=1e-15)
    wperp = shifted(params, T, lambda m: inverse_kinematics(params, m).w_perp)
    assert_allclose(ik.wdot_perp, d1(wperp), rtol=0, atol=3e-12)


def test_spin_rates_from_ujoint_angles(params):
    """lam_c = theta1' (h1.s) and lam_p = w.s + theta4' (h4.s): module docstring."""
    m = motion(params, T)
    ik = inverse_kinematics(params, m)
    ang_b = shifted(params, T, lambda mm: ujoint_angles(params, mm.position, mm.rotation)[0])
    ang_t = shifted(params, T, lambda mm: ujoint_angles(params, mm.position, mm.rotation)[1])
    rate_b, rate_t = d1(ang_b), d1(ang_t)
    c1 = np.sum(ik.unit * params.base_axes, -1)
    h4 = np.einsum("nij,kj->nki", m.rotation, params.platform_axes)
    c4 = np.sum(ik.unit * h4, -1)
    ws = np.sum(m.angular_velocity[:, None] * ik.unit, -1)
    assert_allclose(ik.lam_c, rate_b[..., 0] * c1, rtol=0, atol=3e-12)
    assert_allclose(ik.lam_p, ws + rate_t[..., 0] * c4, rtol=0, atol=3e-12)
    # The whole cylinder angular velocity theta1' h1 + theta2' h2 = w_perp + lam_c s.
    d0 = params.home_leg_vectors
    s0 = d0 / np.linalg.norm(d0, axis=1, keepdims=True)
    h1 = np.asarray(params.base_axes)
    p0 = s0 - np.sum(h1 * s0, -1)[:, None] * h1
    n0 = p0 / np.linalg.norm(p0, axis=1, keepdims=True)
    u0 = np.cross(n0, h1)
    th1 = ujoint_angles(params, m.position, m.rotation)[0][..., 0]
    h2 = np.cos(th1)[..., None] * u0 + np.sin(th1)[..., None] * n0
    w_cyl = rate_b[..., 0:1] * h1 + rate_b[..., 1:2] * h2
    assert_allclose(w_cyl, ik.w_perp + ik.lam_c[..., None] * ik.unit, rtol=0, atol=3e-12)
    if np.abs(c1).max() > 0.1:
        assert np.abs(ik.lam_c).max() > 1e-3  # tilted axes: the spin is not trivially 0


def test_spin_accelerations(params):
    ik = inverse_kinematics(params, motion(params, T))
    lc = shifted(params, T, lambda m: inverse_kinematics(params, m).lam_c)
    lp = shifted(params, T, lambda m: inverse_kinematics(params, m).lam_p)
    assert_allclose(ik.lamdot_c, d1(lc), rtol=0, atol=3e-12)
    assert_allclose(ik.lamdot_p, d1(lp), rtol=0, atol=3e-12)


def test_ujoint_angles_zero_at_home(params):
    b, t = ujoint_angles(params, params.home_position[None], params.home_rotation[None])
    assert_allclose(b, 0.0, atol=1e-15)
    assert_allclose(t, 0.0, atol=1e-15)


def test_jacobian_against_finite_differences(params):
    rng = np.random.default_rng(3)
    n = 8
    pos = params.home_position + rng.uniform(-1, 1, (n, 3)) * AMP[:3]
    rot = rotvec_to_matrix(rng.uniform(-1, 1, (n, 3)) * AMP[3:]) @ params.home_rotation
    _, jac = leg_lengths_and_jacobian(params, pos, rot)
    twist = rng.normal(size=(n, 6))
    fd = 0.0
    for k, wk in enumerate(FD1):
        if wk:
            e = (k - 4) * H
            lk, _ = leg_lengths_and_jacobian(params, pos + e * twist[:, :3],
                                             rotvec_to_matrix(e * twist[:, 3:]) @ rot)
            fd = fd + wk * lk / H
    assert_allclose(np.einsum("nij,nj->ni", jac, twist), fd, rtol=0, atol=1e-11)
    # and the Jacobian inverse_kinematics reports is the same matrix
    m = static(params, np.zeros(1), elevation=0.5, pose=np.concatenate(
        [pos[0], [0.0, 0.0, 0.0]]))
    ik = inverse_kinematics(params, m)
    _, j0 = leg_lengths_and_jacobian(params, m.position, m.rotation)
    assert_allclose(ik.jacobian, j0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["nsrt", "tsai2000"])
def test_ik_fk_round_trip(name):
    p = load_params(name)
    rng = np.random.default_rng(11)
    n = 200
    span = 0.04 if name == "nsrt" else 0.2
    pos = p.home_position + rng.uniform(-span, span, (n, 3))
    rot = rotvec_to_matrix(rng.uniform(-0.03, 0.03, (n, 3))) @ p.home_rotation
    lengths, _ = leg_lengths_and_jacobian(p, pos, rot)
    pos2, rot2 = forward_kinematics(p, lengths)
    # Newton converges quadratically to the 1e-12 m length tolerance; cond(J_p) ~ 10, so
    # the pose is within ~1e-11 m / rad.
    assert_allclose(pos2, pos, rtol=0, atol=1e-10)
    assert_allclose(rot2, rot, rtol=0, atol=1e-10)


def test_fk_unreachable_lengths_raise():
    p = load_params("nsrt")
    bad = p.home_leg_lengths * np.array([1, 1, 1, 1, 1, 3.0])
    with pytest.raises(ForwardKinematicsError, match="did not converge|singular"):
        forward_kinematics(p, bad, max_iter=15)
    with pytest.raises(ValueError, match="leg_length must have shape"):
        forward_kinematics(p, np.ones(5))


def test_analytic_fk_is_the_shared_solver():
    """analytic.forward_kinematics adapts nsrt_sim.kinematics.fk: the same iterates, hence
    the same bits, and the one error type."""
    from nsrt_sim.kinematics import fk

    p = load_params("nsrt")
    rng = np.random.default_rng(3)
    pos = p.home_position + rng.uniform(-0.02, 0.02, (5, 3))
    rot = rotvec_to_matrix(rng.uniform(-0.02, 0.02, (5, 3))) @ p.home_rotation
    lengths, _ = leg_lengths_and_jacobian(p, pos, rot)
    got = forward_kinematics(p, lengths)
    want = fk.forward_kinematics(p.base_joints, p.platform_joints, lengths,
                                 p.home_position, p.home_rotation)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    # a single (6,) sample keeps its sample axis
    assert forward_kinematics(p, lengths[0])[0].shape == (1, 3)


def test_ujoint_singularity_is_reported():
    p = load_params("nsrt")
    d0 = p.home_leg_vectors
    h1 = np.array(p.base_axes)
    h1[2] = d0[2] / np.linalg.norm(d0[2])  # leg 3 along its base U-joint axis
    ps = replace(p, base_axes=h1)
    m = static(ps, np.array([0.0, 0.1]), elevation=0.5)
    with pytest.raises(UJointSingularityError, match="base U-joint of leg 3"):
        inverse_dynamics(ps, m, "exact")
    with pytest.raises(UJointSingularityError, match="leg 3"):
        inverse_kinematics(ps, m)
    # Tsai's no-spin variant does not use the base U-joint spin: no error there.
    assert np.all(np.isfinite(inverse_dynamics(ps, m, "simplified").actuator_force))


def test_solve6_matches_lapack_with_pivoting():
    rng = np.random.default_rng(5)
    a = rng.normal(size=(50, 6, 6))
    a[:, 0, 0] = 0.0  # forces a row swap at the first column
    b = rng.normal(size=(50, 6, 3))
    # solve6 takes the batch on the last axis
    x = solve6(a.transpose(1, 2, 0), b.transpose(1, 2, 0)).transpose(2, 0, 1)
    assert_allclose(x, np.linalg.solve(a, b), rtol=0, atol=1e-10)
