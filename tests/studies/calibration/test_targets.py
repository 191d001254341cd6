"""Target mode: laser-tracker targets in the tracker frame, base targets as the datum."""

import numpy as np
import pytest
from calibration_cases import perturbed, stroke_poses

from nsrt_sim.kinematics.rotations import rotvec_to_matrix
from nsrt_sim.studies.calibration import (
    MeasurementError,
    identify,
    model,
    read_measurements,
    synthetic,
    write_measurements,
)
from nsrt_sim.studies.calibration import targets as tg
from nsrt_sim.studies.calibration.measurements import write_target_setup

PLATFORM = np.array([[0.5, 0.0, 0.3], [-0.3, 0.4, 0.3], [-0.2, -0.5, 0.25], [0.0, 0.0, 0.6]])
BASE = np.array([[1.5, 0.0, 0.0], [-0.7, 1.2, 0.0], [-0.7, -1.2, 0.1]])
REG = np.r_[0.1, -0.2, 0.3, 1.0, 2.0, 3.0]  # tracker frame turned 0.39 rad, 3.7 m away


def test_rigid_fit_and_left_jacobian():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(5, 3))
    R = rotvec_to_matrix(np.array([0.3, -0.1, 0.7]))
    Rf, t = tg.fit_rigid(src, src @ R.T + [1.0, 2.0, 3.0])
    assert np.abs(Rf - R).max() < 1e-14 and np.abs(t - [1, 2, 3]).max() < 1e-14
    rho, d = np.array([0.3, -0.4, 0.2]), 1e-7 * np.array([1.0, 2.0, -1.0])
    lhs = rotvec_to_matrix(rho + d)
    rhs = rotvec_to_matrix(tg.left_jacobian(rho) @ d) @ rotvec_to_matrix(rho)
    assert np.abs(lhs - rhs).max() < 1e-13  # second order: |d|^2 ~ 6e-14


def test_jacobian_matches_central_differences(nsrt):
    true = perturbed(nsrt)
    q = stroke_poses(nsrt, 6)
    m = synthetic.measure_targets(true, q, PLATFORM, BASE, REG)
    start = tg.measured_poses(m.targets, m.setup, REG)
    z = np.r_[model.vector(nsrt), REG + 0.01]

    def f(z):
        rb, rt = tg.target_residuals(z[:42], z[42:], m.indicated, m.targets, m.setup, start)
        return np.r_[rb.ravel(), rt.ravel()]

    Jb, Jt = tg.target_jacobian(z[:42], z[42:], m.indicated, m.targets, m.setup, start)
    J = np.r_[Jb.reshape(-1, 48), Jt.reshape(-1, 48)]
    h = 1e-6
    Jf = np.stack([(f(z + h * e) - f(z - h * e)) / (2 * h) for e in np.eye(48)], -1)
    # truncation ~h^2 = 1e-12; the forward kinematics' residual (<= 1e-12 m, converged
    # quadratically, usually far below) over 2h: <= 5e-7; measured ~2e-9
    assert np.abs(J - Jf).max() < 1e-7


def test_noise_free_targets_recover_joints_offsets_and_registration(nsrt):
    true = perturbed(nsrt)
    m = synthetic.measure_targets(true, stroke_poses(nsrt, 30), PLATFORM, BASE, REG)
    cal = identify(nsrt, m)
    assert cal.unidentifiable == ()
    assert np.abs(cal.x - model.vector(true)).max() < 1e-9
    assert np.abs(cal.registration - REG).max() < 1e-12
    assert cal.residuals.shape == (30, 12)


def test_target_file_round_trip_and_errors(nsrt, tmp_path):
    rng = np.random.default_rng(1)
    m = synthetic.measure_targets(perturbed(nsrt), stroke_poses(nsrt, 8), PLATFORM, BASE, REG,
                                  sigma_target=1e-5, rng=rng)
    csv = write_measurements(tmp_path / "t.csv", m)
    write_target_setup(tmp_path / "t.toml", m.setup)
    back = read_measurements(csv)
    assert back.target_mode and back.pose is None
    for f in ("indicated", "targets", "sigma_targets"):
        assert np.array_equal(getattr(back, f), getattr(m, f)), f
    for f in ("platform", "base", "base_measured"):
        assert np.array_equal(getattr(back.setup, f), getattr(m.setup, f)), f
    assert back.setup.sigma_base == 1e-5
    (tmp_path / "t.toml").unlink()
    with pytest.raises(MeasurementError, match="target file not found"):
        read_measurements(csv)
    (tmp_path / "line.toml").write_text(
        "[platform]\ntargets = [[0,0,0],[1,0,0],[2,0,0],[3,0,0]]\n"
        "[base]\ntargets = [[1,0,0],[0,1,0],[0,0,1]]\nmeasured = [[1,0,0],[0,1,0],[0,0,1]]\n")
    with pytest.raises(MeasurementError, match="platform targets lie on one line"):
        read_measurements(csv, tmp_path / "line.toml")
    (tmp_path / "few.toml").write_text(
        "[platform]\ntargets = [[0,0,0],[1,0,0],[0,1,0]]\n"
        "[base]\ntargets = [[1,0,0],[0,1,0],[0,0,1]]\nmeasured = [[1,0,0],[0,1,0],[0,0,1]]\n")
    with pytest.raises(MeasurementError, match=r"\[platform\] targets must be a list of 4"):
        read_measurements(csv, tmp_path / "few.toml")
