"""The calibration model: the parameter vector, the residuals and their Jacobian."""

import numpy as np
import pytest
from calibration_cases import stroke_poses

from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.studies.calibration import model


def test_names_and_vector_round_trip(nsrt):
    names = model.parameter_names()
    assert len(names) == len(set(names)) == model.N_PARAMETERS == 42
    assert names[0] == "base_joint_1_x_m" and names[-1] == "leg_length_offset_6_m"
    x = model.vector(nsrt) + np.arange(42) * 1e-4
    assert np.array_equal(model.vector(model.apply(nsrt, x)), x)
    with pytest.raises(ValueError, match="42 finite numbers"):
        model.apply(nsrt, np.zeros(41))


def test_residuals_vanish_on_the_model_and_offset_enters_with_minus_sign(nsrt):
    q = stroke_poses(nsrt, 10)
    p, R = q[:, :3], rpy_to_matrix(q[:, 3:])
    x = model.vector(nsrt)
    lengths = np.linalg.norm(model.leg_vectors(x, p, R), axis=-1)
    assert np.abs(model.pose_residuals(x, p, R, lengths)).max() < 1e-15
    x2 = x.copy()
    x2[36:] = 1e-4  # true = indicated + offset: the same indicated length is now too long
    assert np.allclose(model.pose_residuals(x2, p, R, lengths), -1e-4, atol=1e-15)


def test_jacobian_matches_central_differences(nsrt):
    q = stroke_poses(nsrt, 12)
    p, R = q[:, :3], rpy_to_matrix(q[:, 3:])
    x = model.vector(nsrt)
    ind = np.ones((12, 6))
    J = model.pose_jacobian(x, p, R).reshape(-1, 42)
    h = 1e-6
    Jf = np.stack([(model.pose_residuals(x + h * e, p, R, ind)
                    - model.pose_residuals(x - h * e, p, R, ind)).ravel() / (2 * h)
                   for e in np.eye(42)], -1)
    # central differences: truncation h^2 |d3r| / 6 ~ 1e-12 / 6 for legs ~1 m, round-off
    # 1e-16 / 1e-6 = 1e-10: 1e-8 leaves margin for both
    assert np.abs(J - Jf).max() < 1e-8


def test_cross_axis_angle_is_the_analytic_passive_rotation():
    """The motor-angle term uses the closed form of docs/drivetrain-notes.md section 2,
    computed here from the joint centres; the analytic engine computes it independently
    (zero at home)."""
    import analytic
    from nsrt_sim.params import load_params
    from nsrt_sim.studies.accuracy.study import _poses

    nsrt = load_params("nsrt")  # with its [drive] table (the screw lead)
    q = stroke_poses(nsrt, 8)
    p, R = q[:, :3], rpy_to_matrix(q[:, 3:])
    x = model.vector(nsrt)
    phi = model.cross_axis_angle(nsrt, x, p, R)
    phi0 = model.cross_axis_angle(nsrt, x, nsrt.home_position[None], nsrt.home_rotation[None])
    res = analytic.inverse_dynamics(nsrt, _poses(nsrt, p, R), "exact", reactions=False,
                                    extras=False, condition_norm=None)
    # both are the same closed form evaluated in float64: round-off ~1e-15 rad
    assert np.abs((phi - phi0) - res.passive_rotation).max() < 1e-12
    k = nsrt.drive.screw_lead / (2 * np.pi)
    assert np.allclose(model.motor_length_correction(nsrt, x, p, R),
                       -k * res.passive_rotation, atol=1e-15)
