"""A perturbed NSRT platform and its poses, shared by the calibration tests."""

import numpy as np

from nsrt_sim.studies.calibration import model, poses


def perturbed(params, seed=1, joint=1e-3, offset=1e-4):
    """``params`` with joints moved ~``joint`` m (normal sigma) and offsets ~``offset`` m."""
    rng = np.random.default_rng(seed)
    dx = np.concatenate([rng.normal(0, joint, 36), rng.normal(0, offset, 6)])
    return model.apply(params, model.vector(params) + dx)


def stroke_poses(params, n=50, seed=3):
    """``n`` candidate poses over the whole stroke."""
    return poses.candidate_poses(params, n, seed)
