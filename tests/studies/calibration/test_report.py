"""The calibrated parameter file and the report's vertex errors."""

import numpy as np
from calibration_cases import perturbed, stroke_poses

from nsrt_sim.params import load_params
from nsrt_sim.studies.calibration import identify, poses, synthetic
from nsrt_sim.studies.calibration import report as cal_report
from nsrt_sim.studies.calibration.toml_out import write_calibrated


def test_calibrated_file_round_trips_through_load_params(tmp_path):
    nsrt = load_params("nsrt")
    true = perturbed(nsrt)
    cal = identify(nsrt, synthetic.measure(true, stroke_poses(nsrt)))
    path = write_calibrated(tmp_path / "cal.toml", nsrt, cal.params, "calibrated from test\n"
                            "frame: the poses' base frame")
    back = load_params(path)
    for f in ("base_joints", "platform_joints", "leg_length_offset"):
        assert np.array_equal(getattr(back, f), getattr(cal.params, f)), f
    for f in ("base_axes", "platform_axes"):  # the loader divides by the norm: 1 ulp
        assert np.abs(getattr(back, f) - getattr(nsrt, f)).max() < 1e-15, f
    assert back.name == "nsrt-calibrated"
    assert back.stiffness == nsrt.stiffness and back.drive == nsrt.drive
    assert path.read_text().startswith("# calibrated from test\n# frame:")


def test_vertex_before_is_what_the_identified_platform_does(nsrt):
    """Offsets only: the corners' vertex error of the nominal commands is the forward
    kinematics of the offset lengths; to first order the sensitivity (an independent
    computation, fk.sensitivity) times the offsets."""
    x_off = np.r_[[1e-5, -2e-5, 0.5e-5, 0.0, 1e-5, -1e-5]]
    from dataclasses import replace

    cal = replace(nsrt, leg_length_offset=x_off)
    corners = poses.workspace_corners(nsrt)
    dv = cal_report.vertex_before(nsrt, cal, corners)
    A = poses.vertex_jacobian(nsrt, corners)[:, :, 36:]
    # second-order remainder ~ |dl|^2 / leg ~ (2e-5)^2 / 1 m = 4e-10 m
    assert np.abs(dv - A @ x_off).max() < 2e-9
    assert np.abs(cal_report.vertex_before(nsrt, nsrt, corners)).max() < 1e-15


def test_cross_validation_after_is_below_before(nsrt):
    true = perturbed(nsrt)
    m = synthetic.measure(true, stroke_poses(nsrt, 20))
    cv = cal_report.cross_validate(nsrt, m, folds=4)
    assert cv["before_m"].min() > 1e-5  # mm-sized joint errors move the vertex
    assert cv["after_m"].max() < 1e-9  # noise-free: each fold is predicted exactly
