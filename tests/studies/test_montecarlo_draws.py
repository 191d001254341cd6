"""Tolerance specs (nsrt_sim.params.tolerances) and the kinematic Monte-Carlo core
(nsrt_sim.studies.montecarlo.draws): linear vs Monte-Carlo sigma, chunking invariance, seeded
reproducibility, closed-form cases and bad specs named."""

import copy
import math

import numpy as np
import pytest

from nsrt_sim.kinematics import fk
from nsrt_sim.params import ParameterError
from nsrt_sim.params.tolerances import SOURCES, load_tolerances, spec_from_dict
from nsrt_sim.studies.montecarlo import draws as mc


def doc(**sources):
    """A small spec: two offset poses, the given sources."""
    return {
        "meta": {"name": "t", "params": "nsrt"},
        "sources": sources,
        "evaluation": {"poses": "offsets", "vertex": [0.0, 0.0, 0.25],
                       "offsets": [[0, 0, 0, 0, 0, 0], [0.02, -0.01, 0.03, 0.01, -0.015, 0.02]]},
        "requirement": {"vertex_position_um": 100.0, "orientation_urad": 100.0},
    }


SMALL = dict(leg_length={"distribution": "normal", "sigma": 1e-5},
             homing={"distribution": "uniform", "bound": 2e-5},
             base_joint={"distribution": "normal", "sigma": 1e-5},
             platform_joint={"distribution": "uniform", "bound": 1e-5, "per_leg": False})


def test_shipped_spec(nsrt):
    s = load_tolerances("nsrt_tolerances")
    assert s.params == "nsrt" and s.estimate
    assert s.sources["leg_length"].kind == "uniform" and s.sources["leg_length"].scale == 78.1e-6
    # The split keeps the 80 um budget's variance (models/nsrt_tolerances.toml): within the
    # rounding of the bound to 0.1 um.
    pp = s.sources["leg_length_per_pose"]
    assert pp.kind == "normal" and pp.scale == 1e-5
    total = math.hypot(s.sources["leg_length"].std, pp.std)
    assert total == pytest.approx(80e-6 / math.sqrt(3), rel=1e-3)
    assert s.sources["base_joint"].scale == s.sources["platform_joint"].scale == 4e-5
    assert set(s.sources) == set(SOURCES)
    poses = mc.evaluation_poses(s, nsrt)  # the 64 corners are inside the stroke
    assert len(poses.labels) == 64 and np.unique(poses.position, axis=0).shape[0] == 8


def test_mc_sigma_matches_linear_sigma(nsrt):
    # Tolerances of 10-20 um: the nonlinearity is ~|e|/(1 m) ~ 1e-5 relative, far below the
    # sampling error of a standard deviation from n draws, 1/sqrt(2n) = 1.6 % for n = 2000.
    # Allow 4 of those (6.3 %) per vertex and orientation component.
    spec = spec_from_dict(doc(**SMALL), "t.toml")
    poses = mc.evaluation_poses(spec, nsrt)
    n = 2000
    tab = mc.run_draws(spec, nsrt, 99, np.arange(n), poses)
    cov = sum(mc.linear_covariance(spec, poses, k) for k in spec.sources)
    for j in range(2):
        rows = tab["pose"] == j
        P = poses.vertex_jacobian[j]
        lin_sd_v = 1e6 * np.sqrt(np.diag(P @ cov[j] @ P.T))
        lin_sd_r = 1e6 * np.sqrt(np.diag(cov[j])[3:])
        mc_sd_v = np.array([tab[f"v{a}_um"][rows].std() for a in "xyz"])
        mc_sd_r = np.array([tab[f"r{a}_urad"][rows].std() for a in "xyz"])
        np.testing.assert_allclose(mc_sd_v, lin_sd_v, rtol=4 / math.sqrt(2 * n))
        np.testing.assert_allclose(mc_sd_r, lin_sd_r, rtol=4 / math.sqrt(2 * n))
        # Draw by draw the exact error and its linear prediction differ by the
        # second-order term only: < 1e-3 of the largest error.
        assert (np.abs(tab["vertex_um"][rows] - tab["lin_vertex_um"][rows]).max()
                < 1e-3 * tab["vertex_um"][rows].max())
    b = mc.budget(spec, poses, tab)
    assert abs(sum(b[1].vertex_share.values()) - 1.0) < 1e-12
    # The MC RMS of |dv| against the linear RSS: sampling error of a mean square of a
    # sum of squares, ~ sqrt(2/n) relative on the square, half that on the root: 4 of them.
    assert b[1].vertex_rms_um == pytest.approx(b[1].vertex_rss_um, rel=4 * math.sqrt(0.5 / n))


def test_isotropic_joint_errors_budget_like_leg_errors(nsrt):
    # A joint-centre error enters the leg equations only as s_i . db_i (fk module notes);
    # with the same independent sigma in x, y, z that is a leg-length error of the same
    # sigma (|s_i| = 1). So the three per-leg sources of equal sigma get equal shares.
    src = {k: {"distribution": "normal", "sigma": 3e-5}
           for k in ("leg_length", "base_joint", "platform_joint")}
    spec = spec_from_dict(doc(**src), "t.toml")
    poses = mc.evaluation_poses(spec, nsrt)
    tab = mc.run_draws(spec, nsrt, 1, np.arange(20), poses)
    for pb in mc.budget(spec, poses, tab):
        for share in (pb.vertex_share, pb.orientation_share):
            np.testing.assert_allclose(list(share.values()), 1 / 3, rtol=1e-9)


def test_chunking_and_order_give_identical_bytes(nsrt):
    spec = spec_from_dict(doc(**SMALL), "t.toml")
    poses = mc.evaluation_poses(spec, nsrt)
    whole = mc.run_draws(spec, nsrt, 7, np.arange(60), poses)
    parts = [mc.run_draws(spec, nsrt, 7, np.arange(lo, hi), poses)
             for lo, hi in ((0, 17), (17, 18), (18, 60))]
    rev = mc.run_draws(spec, nsrt, 7, np.arange(60)[::-1], poses)
    order = np.lexsort((rev["pose"], rev["draw"]))
    for k, col in whole.items():
        assert np.concatenate([p[k] for p in parts]).tobytes() == col.tobytes(), k
        assert rev[k][order].tobytes() == col.tobytes(), k


def test_seeds_reproduce_and_match_spawned_sequences(nsrt):
    spec = spec_from_dict(doc(**SMALL), "t.toml")
    a = mc.sample_draws(spec, 5, np.arange(4))
    b = mc.sample_draws(spec, 5, np.arange(4))
    c = mc.sample_draws(spec, 6, np.arange(4))
    for k in a:
        assert a[k].tobytes() == b[k].tobytes()
        assert not np.array_equal(a[k], c[k])
    # Draw 3's leg-length values are the stream SeedSequence(5).spawn(4)[3].spawn(1)[0]
    # (source index 0): keyed seeds equal spawned ones.
    child = np.random.SeedSequence(5).spawn(4)[3].spawn(1)[0]
    expect = 1e-5 * np.random.default_rng(child).standard_normal(6)
    assert a["leg_length"][3].tobytes() == expect.tobytes()
    # The shared source is one value per component for all six joints.
    pj = a["platform_joint"]
    assert np.all(pj == pj[:, :1, :]) and np.all(np.abs(pj) <= 1e-5)


def test_shared_leg_error_is_a_vertical_move_at_home(nsrt):
    # One length error delta shared by all legs at the symmetric home pose: the exact pose
    # is a pure z translation to sqrt((l0 + delta)^2 - rho^2) (see tests/kinematics/test_fk.py).
    d = doc(leg_length={"distribution": "uniform", "bound": 1e-3, "per_leg": False})
    d["evaluation"] = {"poses": "home"}
    spec = spec_from_dict(d, "t.toml")
    v = mc.sample_draws(spec, 3, np.arange(10))["leg_length"][:, 0]
    tab = mc.run_draws(spec, nsrt, 3, np.arange(10))
    l0, z0 = nsrt.home_leg_lengths[0], nsrt.home_position[2]
    dz = np.sqrt((l0 + v) ** 2 - (l0**2 - z0**2)) - z0
    np.testing.assert_allclose(tab["dz_um"], 1e6 * dz, atol=1e-6)
    assert np.abs(np.stack([tab["dx_um"], tab["dy_um"]])).max() < 1e-6
    assert np.abs(tab["orientation_urad"]).max() < 1e-6


def test_passive_rotation_bias(nsrt):
    d = doc()
    d["evaluation"]["passive_rotation_compensation"] = False
    spec = spec_from_dict(d, "t.toml")
    with pytest.raises(ValueError, match="passive_rotation_compensation"):
        mc.run_draws(spec, nsrt, 0, np.arange(2))
    with pytest.raises(ValueError, match="leg_bias"):
        mc.run_draws(spec, nsrt, 0, np.arange(2), leg_bias=np.zeros((3, 6)))
    # No random sources: every draw reaches the pose of the biased lengths, the FK of the
    # commands plus the bias, and its linear prediction S_l bias.
    bias = np.array([[1e-5, -2e-5, 0, 3e-5, 0, -1e-5]] * 2)
    tab = mc.run_draws(spec, nsrt, 0, np.arange(3), leg_bias=bias)
    poses = mc.evaluation_poses(spec, nsrt)
    p, R = fk.forward_kinematics(nsrt.base_joints, nsrt.platform_joints,
                                 poses.lengths + bias, poses.position, poses.rotation)
    e = fk.pose_error(p, R, poses.position, poses.rotation, point=spec.vertex)
    np.testing.assert_array_equal(tab["vx_um"].reshape(3, 2), np.tile(e.point_um[:, 0], (3, 1)))
    lin = fk.linear_pose_error(poses.sensitivity, bias)
    np.testing.assert_allclose(tab["lin_dx_um"][:2], 1e6 * lin[:, 0], rtol=1e-12)
    on = spec_from_dict(doc(), "t.toml")
    with pytest.raises(ValueError, match="compensation is on"):
        mc.run_draws(on, nsrt, 0, np.arange(2), leg_bias=bias)


def test_evaluation_outside_the_stroke_is_named(nsrt):
    d = doc()
    d["evaluation"]["offsets"] = [[0, 0, 0.2, 0, 0, 0]]
    with pytest.raises(ValueError, match="offset 0.*outside the stroke"):
        mc.evaluation_poses(spec_from_dict(d, "t.toml"), nsrt)


def test_bad_draw_arguments(nsrt):
    spec = spec_from_dict(doc(**SMALL), "t.toml")
    with pytest.raises(ValueError, match="draws"):
        mc.sample_draws(spec, 0, np.array([0.5]))
    with pytest.raises(ValueError, match="root_seed"):
        mc.sample_draws(spec, -1, np.arange(2))


def _set(d, path, value):
    *head, last = path
    for k in head:
        d = d[k]
    if value is None:
        del d[last]
    else:
        d[last] = value


@pytest.mark.parametrize("path, value, key", [
    (("meta", "name"), None, r"\[meta\.name\] is missing"),
    (("meta", "params"), 3, r"\[meta\.params\] must be a string"),
    (("meta", "author"), "x", r"\[meta\.author\] unknown key"),
    (("sources", "leg_lenght"), {"distribution": "normal", "sigma": 1.0},
     r"\[sources\.leg_lenght\] unknown error source"),
    (("sources", "leg_length", "distribution"), "gauss",
     r"\[sources\.leg_length\.distribution\] must be one of"),
    (("sources", "leg_length", "sigma"), -1e-5, r"\[sources\.leg_length\.sigma\] must be >= 0"),
    (("sources", "leg_length", "bound"), 1e-5, r"\[sources\.leg_length\.bound\] belongs to"),
    (("sources", "homing", "bound"), None, r"\[sources\.homing\.bound\] is missing"),
    (("sources", "homing", "per_leg"), "yes", r"\[sources\.homing\.per_leg\] must be true"),
    (("sources", "platform_mass"), {"distribution": "normal", "sigma": 0.1, "per_leg": True},
     r"\[sources\.platform_mass\.per_leg\] platform_mass is one value"),
    (("sources", "base_joint", "sigma"), math.nan, r"\[sources\.base_joint\.sigma\] must be a"),
    (("evaluation", "poses"), "random", r"\[evaluation\.poses\] must be one of"),
    (("evaluation", "offsets"), [[0, 0, 0]], r"\[evaluation\.offsets\] must have shape"),
    (("evaluation", "vertex"), [0, 0], r"\[evaluation\.vertex\] must have shape \(3\)"),
    (("evaluation", "elevations_deg"), [95.0], r"\[evaluation\.elevations_deg\]"),
    (("evaluation", "motion_stride"), 2.5, r"\[evaluation\.motion_stride\] must be an integer"),
    (("evaluation", "passive_rotation_compensation"), 1,
     r"\[evaluation\.passive_rotation_compensation\] must be true or false"),
    (("evaluation", "poses"), "corners", r"\[evaluation\.workspace\] is missing"),
    (("requirement", "vertex_position_um"), 0.0,
     r"\[requirement\.vertex_position_um\] must be > 0"),
    (("requirement", "percentile"), 101.0, r"\[requirement\.percentile\] must be <= 100"),
    (("requirement",), None, r"\[requirement\] is missing"),
    (("extra",), {}, r"\[extra\] unknown key"),
])
def test_bad_specs_are_named(path, value, key):
    d = copy.deepcopy(doc(**SMALL))
    _set(d, path, value)
    with pytest.raises(ParameterError, match=r"t\.toml: " + key):
        spec_from_dict(d, "t.toml")


def test_bad_workspace_is_named():
    d = doc()
    ws = {a: [-0.01, 0.01] for a in ("x", "y", "z", "roll", "pitch", "yaw")}
    d["evaluation"] = {"poses": "corners", "workspace": {**ws, "yaw": [0.02, 0.01]}}
    with pytest.raises(ParameterError, match=r"\[evaluation\.workspace\.yaw\] min"):
        spec_from_dict(d, "t.toml")
    d["evaluation"]["workspace"] = {k: v for k, v in ws.items() if k != "roll"}
    with pytest.raises(ParameterError, match=r"\[evaluation\.workspace\.roll\] is missing"):
        spec_from_dict(d, "t.toml")


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ParameterError, match="not found"):
        load_tolerances(tmp_path / "none.toml")
    f = tmp_path / "bad.toml"
    f.write_text("[meta\nname = 1")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_tolerances(f)


def test_motion_poses_follow_the_default_motion(nsrt):
    from nsrt_sim import trajectory

    d = doc()
    d["evaluation"] = {"poses": "motion", "motion_stride": 100}
    poses = mc.evaluation_poses(spec_from_dict(d, "t.toml"), nsrt)
    m = trajectory.default_motion(nsrt)
    assert len(poses.labels) == len(range(0, m.t.size, 100))
    np.testing.assert_array_equal(poses.position, m.position[::100])
    np.testing.assert_allclose(poses.lengths, trajectory.leg_lengths(nsrt, m.position[::100],
                                                                     m.rotation[::100]),
                               rtol=1e-14)
