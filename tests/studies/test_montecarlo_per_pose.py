"""The leg-length error split of the tolerance spec (nsrt_sim.params.tolerances): the
repeatable part (``leg_length``, once per draw) and the per-pose part
(``leg_length_per_pose``, drawn again at every pose), their seeding, old specs, and the
budget's after-calibration RSS (nsrt_sim.studies.montecarlo.draws)."""

import math

import numpy as np
import pytest

from nsrt_sim.params.tolerances import SOURCES, spec_from_dict
from nsrt_sim.studies.montecarlo import draws as mc

SIGMA = 1e-5  # m


def doc(n_home=1, **sources):
    """A spec whose evaluation poses are ``n_home`` copies of home and one offset pose."""
    offsets = [[0.0] * 6] * n_home + [[0.02, -0.01, 0.03, 0.01, -0.015, 0.02]]
    return {"meta": {"name": "t", "params": "nsrt"}, "sources": sources,
            "evaluation": {"poses": "offsets", "vertex": [0.0, 0.0, 0.25],
                           "offsets": offsets},
            "requirement": {"vertex_position_um": 100.0, "orientation_urad": 100.0}}


def normal(sigma=SIGMA, **kw):
    return {"distribution": "normal", "sigma": sigma, **kw}


def test_repeatable_part_is_the_same_at_every_pose_the_per_pose_part_is_not(nsrt):
    # Three copies of the home pose: the same commands, so the same true lengths give the
    # same pose error to the FK's precision (its residual < 1e-12 of the leg: 1e-6 um).
    rep = spec_from_dict(doc(3, leg_length=normal()), "t.toml")
    t = mc.run_draws(rep, nsrt, 4, np.arange(30))
    e = t["vertex_um"].reshape(30, 4)[:, :3]
    assert np.abs(e - e[:, :1]).max() < 1e-6 and e.min() > 0.1
    per = spec_from_dict(doc(3, leg_length_per_pose=normal()), "t.toml")
    t = mc.run_draws(per, nsrt, 4, np.arange(30))
    e = t["vertex_um"].reshape(30, 4)[:, :3]
    # Independent draws at the three poses: a continuous distribution never repeats.
    assert np.abs(e[:, 1:] - e[:, :1]).min() > 1e-6


def test_per_pose_values_have_the_spec_sigma_and_are_independent(nsrt):
    spec = spec_from_dict(doc(leg_length_per_pose=normal()), "t.toml")
    n, m = 400, 10
    v = mc.sample_per_pose(spec, 2, np.arange(n), m)["leg_length_per_pose"]
    assert v.shape == (n, m, 6)
    x = v.ravel()
    # Sample sd of N = 24000 normal values: relative sampling error 1/sqrt(2N) = 0.46 %;
    # allow 4 of them. Mean within 4 sigma / sqrt(N).
    assert x.std() == pytest.approx(SIGMA, rel=4 / math.sqrt(2 * x.size))
    assert abs(x.mean()) < 4 * SIGMA / math.sqrt(x.size)
    # Pose 0 and pose 1 of a draw, and leg 0 and leg 1 of a pose, uncorrelated: |r| within
    # 4 / sqrt(N) of 0 (N = n x 6 and n x m pairs).
    r_pose = np.corrcoef(v[:, 0].ravel(), v[:, 1].ravel())[0, 1]
    r_leg = np.corrcoef(v[..., 0].ravel(), v[..., 1].ravel())[0, 1]
    assert abs(r_pose) < 4 / math.sqrt(6 * n) and abs(r_leg) < 4 / math.sqrt(m * n)


def test_per_pose_seeding_is_per_draw_pose_and_stream(nsrt):
    spec = spec_from_dict(doc(leg_length_per_pose=normal(), leg_length=normal()), "t.toml")
    v = mc.sample_per_pose(spec, 9, np.array([3, 7]), 5, stream=2)["leg_length_per_pose"]
    k = SOURCES.index("leg_length_per_pose")
    seq = np.random.SeedSequence(9, spawn_key=(7, k, 2, 4))
    assert v[1, 4].tobytes() == (SIGMA * np.random.default_rng(seq).standard_normal(6)
                                 ).tobytes()
    # A pose's values do not depend on how many poses are drawn; streams differ.
    fewer = mc.sample_per_pose(spec, 9, np.array([7]), 2, stream=2)["leg_length_per_pose"]
    assert fewer[0].tobytes() == v[1, :2].tobytes()
    other = mc.sample_per_pose(spec, 9, np.array([7]), 2, stream=0)["leg_length_per_pose"]
    assert not np.any(other[0] == v[1, :2])
    # The per-draw sampler leaves the per-pose source out.
    assert set(mc.sample_draws(spec, 9, np.arange(2))) == {"leg_length"}


def test_chunking_gives_identical_bytes_with_per_pose_errors(nsrt):
    spec = spec_from_dict(doc(2, leg_length=normal(), leg_length_per_pose=normal(
        per_leg=False)), "t.toml")
    poses = mc.evaluation_poses(spec, nsrt)
    whole = mc.run_draws(spec, nsrt, 7, np.arange(25), poses)
    parts = [mc.run_draws(spec, nsrt, 7, np.arange(lo, hi), poses)
             for lo, hi in ((0, 1), (1, 13), (13, 25))]
    for k, col in whole.items():
        assert np.concatenate([p[k] for p in parts]).tobytes() == col.tobytes(), k


def test_a_spec_without_the_per_pose_key_reads_as_before(nsrt):
    # No leg_length_per_pose: no per-pose error. The table is the bytes of the same spec
    # with a zero per-pose sigma (adding +0.0 changes no bit), and the repeatable values
    # are the same with or without the new source (streams keyed by source index).
    old = spec_from_dict(doc(leg_length=normal(), homing=normal()), "t.toml")
    zero = spec_from_dict(doc(leg_length=normal(), homing=normal(),
                              leg_length_per_pose=normal(0.0)), "t.toml")
    assert mc.sample_per_pose(old, 1, np.arange(3), 2) == {}
    a = mc.run_draws(old, nsrt, 1, np.arange(20))
    b = mc.run_draws(zero, nsrt, 1, np.arange(20))
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k


def test_budget_after_calibration_keeps_only_the_per_pose_part(nsrt):
    # Equal sigma: the per-pose part enters the leg equations as the repeatable one does
    # (same sensitivity), so their linear variances are equal; after calibration only the
    # per-pose part is left.
    spec = spec_from_dict(doc(leg_length=normal(), leg_length_per_pose=normal(),
                              base_joint=normal(2 * SIGMA)), "t.toml")
    poses = mc.evaluation_poses(spec, nsrt)
    tab = mc.run_draws(spec, nsrt, 3, np.arange(50), poses)
    for b in mc.budget(spec, poses, tab):
        vv, ov = b.vertex_variance_um2, b.orientation_variance_urad2
        assert vv["leg_length_per_pose"] == pytest.approx(vv["leg_length"], rel=1e-12)
        assert b.vertex_rss_after_calibration_um == pytest.approx(
            math.sqrt(vv["leg_length_per_pose"]), rel=1e-12)
        assert b.orientation_rss_after_calibration_urad == pytest.approx(
            math.sqrt(ov["leg_length_per_pose"]), rel=1e-12)
        assert b.vertex_rss_after_calibration_um < b.vertex_rss_um


@pytest.mark.parametrize("kw, match", [
    (dict(poses=-1), "poses must be an integer >= 0"),
    (dict(poses=2, stream=1.5), "stream must be an integer >= 0"),
])
def test_bad_per_pose_arguments_are_named(kw, match):
    spec = spec_from_dict(doc(leg_length_per_pose=normal()), "t.toml")
    with pytest.raises(ValueError, match=match):
        mc.sample_per_pose(spec, 0, np.arange(2), **kw)
