"""Identification: recovery, standard errors against the scatter, identifiability, outliers,
the prior and the gravity deflection."""

import numpy as np
import pytest
from calibration_cases import perturbed, stroke_poses
from scipy import stats

from nsrt_sim.params import load_params
from nsrt_sim.params.tolerances import load_tolerances
from nsrt_sim.studies.calibration import CalibrationError, identify, model, poses, synthetic
from nsrt_sim.studies.calibration.identification import gravity_extensions


@pytest.mark.parametrize("encoder", ["controller", "motor"])
def test_noise_free_poses_recover_all_42(encoder):
    nsrt = load_params("nsrt")  # with [drive]: the motor encoder needs the screw lead
    true = perturbed(nsrt)
    m = synthetic.measure(true, stroke_poses(nsrt), encoder=encoder)
    cal = identify(nsrt, m, encoder=encoder)
    assert cal.unidentifiable == ()
    assert np.abs(cal.x - model.vector(true)).max() < 1e-9  # the 1e-9 m of docs/calibration.md
    assert cal.residual_rms < 1e-12
    assert np.array_equal(cal.params.base_joints, cal.x[:18].reshape(6, 3))
    assert np.array_equal(cal.params.leg_length_offset, cal.x[36:])


def test_standard_errors_match_the_scatter_of_repeated_draws(nsrt):
    """200 noisy draws (1 um on every indicated length, independent): the sample variance
    of each estimate over the predicted variance is chi2(199)/199; with a Bonferroni
    bound over the 42 parameters the test fails by chance with probability 1e-3."""
    true = perturbed(nsrt)
    q = poses.select_poses(nsrt, 20, seed=2).pose
    rng = np.random.default_rng(7)
    xs, se = [], None
    for _ in range(200):
        cal = identify(nsrt, synthetic.measure(true, q, sigma_leg=1e-6, rng=rng))
        assert cal.unidentifiable == () and cal.noise_known
        xs.append(cal.x)
        se = cal.standard_error if se is None else se
    ratio = np.var(np.array(xs), axis=0, ddof=1) / se ** 2
    alpha = 1e-3 / 42
    lo, hi = stats.chi2.ppf([alpha / 2, 1 - alpha / 2], 199) / 199
    assert np.all((ratio > lo) & (ratio < hi)), (ratio.min(), ratio.max(), lo, hi)
    assert np.abs(np.mean(xs, axis=0) - model.vector(true)).max() < 5 * se.max() / np.sqrt(200)


def test_pose_noise_weighting_matches_the_scatter(nsrt):
    """Pose noise (2 um, 2 urad per coordinate) correlates a pose's six residuals; the
    effective-variance whitening (J_k C_k J_k^T + diag(sigma_q^2)) gives standard errors
    that the scatter of 200 draws matches within the same chi-square bound. The reported
    standard errors vary between draws (the Jacobian at the noisy poses) by ~1e-3 of
    themselves: their mean is the prediction."""
    true = perturbed(nsrt)
    q = poses.select_poses(nsrt, 30, seed=2).pose
    rng = np.random.default_rng(8)
    xs, ses = [], []
    for _ in range(200):
        cal = identify(nsrt, synthetic.measure(true, q, sigma_pose=[2e-6] * 6, sigma_leg=1e-6,
                                               rng=rng))
        assert cal.unidentifiable == ()
        xs.append(cal.x)
        ses.append(cal.standard_error)
    ratio = np.var(np.array(xs), axis=0, ddof=1) / np.mean(ses, axis=0) ** 2
    alpha = 1e-3 / 42
    lo, hi = stats.chi2.ppf([alpha / 2, 1 - alpha / 2], 199) / 199
    assert np.all((ratio > lo) & (ratio < hi)), (ratio.min(), ratio.max(), lo, hi)


def test_one_orientation_names_the_joint_pairs(nsrt):
    """Poses that only translate cannot separate a_i from b_i moved together (R a_i shift of
    both): 3 combinations per leg, 18, each of one leg's base and platform joint."""
    true = perturbed(nsrt)
    q = stroke_poses(nsrt, 30)
    q[:, 3:] = 0.0
    q = q[poses._within_limits(nsrt, q)]
    cal = identify(nsrt, synthetic.measure(true, q))
    assert len(cal.unidentifiable) == 18
    for text in cal.unidentifiable:
        legs = {t.split("_")[2] for t in text.replace("- ", "+ ").split(" + ")
                if "joint" in t}
        assert len(legs) == 1 and "base_joint" in text and "platform_joint" in text, text
    # the identified set still reproduces the measurements
    assert cal.residual_rms < 1e-12


def test_small_workspace_names_homing_against_the_base_joint(nsrt):
    """At the 64 workspace corners each leg's direction hardly changes: its homing offset
    and its base joint moved along the leg are nearly the same parameter. With 10 um leg
    noise their combination's standard error (~2.5 mm) exceeds 1 mm: six combinations, one
    per leg."""
    true = perturbed(nsrt)
    q = poses.workspace_corners(nsrt)
    rng = np.random.default_rng(3)
    cal = identify(nsrt, synthetic.measure(true, q, sigma_leg=10e-6, rng=rng))
    assert len(cal.unidentifiable) >= 6
    for i in range(1, 7):
        assert any(f"leg_length_offset_{i}_m" in t and f"base_joint_{i}_" in t
                   for t in cal.unidentifiable), cal.unidentifiable
    # with the tolerance spec as a prior the same combinations are left to the prior, and
    # the posterior standard errors cannot exceed the prior's (information only adds)
    spec = load_tolerances("nsrt_tolerances")
    cal_p = identify(nsrt, synthetic.measure(true, q, sigma_leg=10e-6, rng=rng), prior=spec)
    assert cal_p.prior and len(cal_p.unidentifiable) >= 6
    # the offset's prior holds the repeatable leg-length error and the homing offset
    offset_sd = np.hypot(spec.sources["leg_length"].std, spec.sources["homing"].std)
    prior_sd = np.r_[[spec.sources["base_joint"].std] * 18,
                     [spec.sources["platform_joint"].std] * 18, [offset_sd] * 6]
    assert np.all(cal_p.standard_error <= prior_sd * (1 + 1e-9))


def test_outlier_is_flagged(nsrt):
    true = perturbed(nsrt)
    rng = np.random.default_rng(5)
    m = synthetic.measure(true, stroke_poses(nsrt), sigma_leg=1e-6, rng=rng)
    bad = m.indicated.copy()
    bad[17, 2] += 50e-6  # 50 sigma on one length
    m = type(m)(bad, m.pose, m.sigma_indicated, m.sigma_pose)
    cal = identify(nsrt, m, outlier_sigma=4.0)
    assert 17 in cal.outliers.tolist()


def test_singular_pose_and_bad_prior_are_one_line_errors(nsrt):
    true = perturbed(nsrt)
    q = stroke_poses(nsrt, 10)
    m = synthetic.measure(true, q)
    pose = m.pose.copy()
    pose[4] = 0.0  # platform joints in the base joint plane: no leg has a z component
    with pytest.raises(CalibrationError, match="pose 5 is singular"):
        identify(nsrt, type(m)(m.indicated, pose))
    with pytest.raises(CalibrationError, match="needs a known measurement noise"):
        identify(nsrt, m, prior=load_tolerances("nsrt_tolerances"))


def test_gravity_deflection_at_the_measured_elevation(nsrt):
    """With [stiffness] and an elevation column the model adds each leg's spring extension
    (the analytic static deflection): measurements that carry the sag are then identified
    to 1e-9 m; the same data read as unloaded leave residuals of the sag's size."""
    true = perturbed(nsrt)
    q = stroke_poses(nsrt, 12)
    el = np.radians(np.linspace(10, 85, 12))
    ext = gravity_extensions(nsrt, q, el)  # the model takes the nominal set's sag
    m = synthetic.measure(true, q, extension=ext)
    m_el = type(m)(m.indicated, m.pose, elevation=el)
    cal = identify(nsrt, m_el)
    assert np.abs(cal.x - model.vector(true)).max() < 1e-9
    cal0 = identify(nsrt, m)
    assert cal0.residual_rms > 0.1 * np.sqrt(np.mean((ext - ext.mean(0)) ** 2))


def test_a_solve_that_does_not_converge_is_refused(nsrt, monkeypatch):
    from nsrt_sim.studies.calibration import identification as identify_module

    monkeypatch.setattr(identify_module, "MAX_NFEV", 1)  # one evaluation cannot converge
    m = synthetic.measure(perturbed(nsrt), stroke_poses(nsrt, 20))
    with pytest.raises(CalibrationError, match="did not converge in 1 evaluations"):
        identify(nsrt, m)
