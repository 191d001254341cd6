"""Candidate poses and the pose selection."""

import numpy as np
import pytest
from calibration_cases import perturbed

from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.params.workspace import joint_bends
from nsrt_sim.studies.calibration import identify, poses, synthetic


def test_candidates_cover_the_stroke_within_the_limits(nsrt):
    q = poses.candidate_poses(nsrt, 300, seed=1)
    R = rpy_to_matrix(q[:, 3:])
    ln = fk.leg_lengths(nsrt.base_joints, nsrt.platform_joints, q[:, :3], R)
    assert np.all((ln >= nsrt.leg_length_min) & (ln <= nsrt.leg_length_max))
    bb, bt = joint_bends(nsrt.base_joints, nsrt.platform_joints, nsrt.home_position,
                         nsrt.home_rotation, q[:, :3], R)
    assert bb.max() <= nsrt.joint_limits.base_max and bt.max() <= nsrt.joint_limits.platform_max
    # beyond the workspace box: the box is +-40 mm axial, the stroke +-100 mm
    assert np.ptp(q[:, 2]) > 2 * 0.04
    assert np.array_equal(q, poses.candidate_poses(nsrt, 300, seed=1))


@pytest.mark.parametrize("index", ["product", "min", "condition"])
def test_selection_raises_the_index_over_random_poses(nsrt, index):
    sel = poses.select_poses(nsrt, 14, index=index, seed=4)
    assert sel.pose.shape == (14, 6)
    assert sel.index > sel.random_index
    assert sel.index == pytest.approx(poses.index_value(sel.singular_values, index))


def test_predicted_standard_errors_are_the_identified_ones(nsrt):
    """The selection's prediction sigma^2 (J^T J)^-1 and the covariance identify reports
    for measurements at those poses with that noise are the same formula on independent
    code paths (at the nominal and at the identified parameters: 1 mm apart, so equal to
    ~1e-3 relative)."""
    sel = poses.select_poses(nsrt, 20, seed=5, noise=1e-6)
    rng = np.random.default_rng(0)
    cal = identify(nsrt, synthetic.measure(perturbed(nsrt), sel.pose, sigma_leg=1e-6, rng=rng))
    assert np.allclose(cal.standard_error, sel.standard_error, rtol=2e-2)
    assert sel.vertex_error.shape == (64,) and np.all(sel.vertex_error > 0)


def test_selection_arguments(nsrt):
    with pytest.raises(ValueError, match="index must be one of"):
        poses.select_poses(nsrt, 10, index="best")
    with pytest.raises(ValueError, match="n must be an integer >= 7"):
        poses.select_poses(nsrt, 6)
    with pytest.raises(ValueError, match="candidates must be"):
        poses.select_poses(nsrt, 10, candidates=np.zeros((5, 6)))
