"""``[home] leg_length_offset`` (true = indicated + offset) in the commands that turn
indicated lengths into poses: the accuracy study and the Monte-Carlo draws move the pose as
the forward kinematics' sensitivity to the leg lengths says."""

from dataclasses import replace

import numpy as np

from nsrt_sim import trajectory
from nsrt_sim.kinematics import fk
from nsrt_sim.kinematics.rotations import rpy_to_matrix
from nsrt_sim.params import load_params
from nsrt_sim.params.tolerances import spec_from_dict
from nsrt_sim.studies.accuracy import study as accuracy
from nsrt_sim.studies.montecarlo import draws as mc

OFFSET = np.array([2e-5, -1e-5, 0.0, 3e-5, -2e-5, 1e-5])


def test_accuracy_study_pose_moves_by_the_offset():
    params = load_params("nsrt")
    q = trajectory.home_pose(params) + params.workspace.corners()[::9]
    R = rpy_to_matrix(q[:, 3:])
    motion = accuracy._poses(params, q[:, :3], R)
    a = accuracy.passive_rotation_error(params, motion)
    b = accuracy.passive_rotation_error(replace(params, leg_length_offset=OFFSET), motion)
    s = fk.sensitivity(params.base_joints, params.platform_joints, q[:, :3], R)
    pred = np.einsum("kji,i->kj", s.leg, OFFSET)  # first order, at the commanded poses
    d = 1e-6 * np.concatenate([b.position_um - a.position_um,
                               b.orientation_urad - a.orientation_urad], axis=1)
    # remainder: the moved pose changes the passive-rotation length error by
    # (p / 2 pi) dphi ~ 8e-4 m/rad * 4e-5 rad = 3e-8 m, plus second order ~1e-9
    assert np.abs(d - pred).max() < 5e-8
    assert np.abs(pred).max() > 1e-5  # the offset does move the pose
    # exactly: the reached pose is the forward kinematics of command + offset + the
    # passive-rotation length error the study reports
    l_cmd = fk.leg_lengths(params.base_joints, params.platform_joints, q[:, :3], R)
    p, Rr = fk.forward_kinematics(params.base_joints, params.platform_joints,
                                  l_cmd + OFFSET + b.length_error, q[:, :3], R)
    assert np.abs(1e6 * (p - q[:, :3]) - b.position_um).max() < 1e-6  # 1e-12 m


def test_montecarlo_draws_include_the_offset(nsrt):
    doc = {"meta": {"name": "t", "params": "nsrt"}, "sources": {},
           "evaluation": {"poses": "offsets", "vertex": [0.0, 0.0, 0.25],
                          "offsets": [[0, 0, 0, 0, 0, 0], [0.02, -0.01, 0.03, 0.01, 0.0, 0.0]]},
           "requirement": {"vertex_position_um": 100.0, "orientation_urad": 100.0}}
    spec = spec_from_dict(doc, "t.toml")
    shifted = replace(nsrt, leg_length_offset=OFFSET)
    poses = mc.evaluation_poses(spec, shifted)
    tab = mc.run_draws(spec, shifted, 0, np.arange(2), poses)
    lin = np.einsum("mji,i->mj", poses.sensitivity.leg, OFFSET)
    for j in range(2):
        row = tab["pose"] == j
        exact = np.array([tab[f"d{a}_um"][row][0] for a in "xyz"])
        assert np.abs(1e-6 * exact - lin[j, :3]).max() < 3e-9  # second order, as above
        assert np.allclose([tab[f"lin_d{a}_um"][row][0] for a in "xyz"], 1e6 * lin[j, :3],
                           atol=1e-9)
