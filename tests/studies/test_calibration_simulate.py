"""The calibration study (nsrt_sim.studies.calibration.simulate): exact recovery without
noise, its "before" against the Monte-Carlo draws, bit-identical for any chunking,
resumable, Ctrl-C keeps the chunks, bad settings named."""

import json

import numpy as np
import pytest

from nsrt_sim.jobs import store
from nsrt_sim.studies.calibration import simulate as cs
from nsrt_sim.studies.montecarlo import draws as mc

REPEATABLE = """
[meta]
name = "repeatable"
params = "nsrt"

[sources.leg_length]
distribution = "uniform"
bound = 78.1e-6
[sources.homing]
distribution = "normal"
sigma = 20e-6
[sources.base_joint]
distribution = "uniform"
bound = 40e-6
[sources.platform_joint]
distribution = "uniform"
bound = 40e-6
"""
PER_POSE = """
[sources.leg_length_per_pose]
distribution = "normal"
sigma = 10e-6
"""
TAIL = """
[evaluation]
poses = "corners"
vertex = [0.0, 0.0, 0.25]

[evaluation.workspace]
x = [-0.030, 0.030]
y = [-0.030, 0.030]
z = [-0.040, 0.040]
roll = [-0.02, 0.02]
pitch = [-0.02, 0.02]
yaw = [-0.02, 0.02]

[requirement]
vertex_position_um = 200.0
orientation_urad = 200.0
"""


@pytest.fixture(scope="module")
def exact(tmp_path_factory):
    """Repeatable errors only, one noise-free and one noisy grid point, measured at 90 deg
    (the NSRT [stiffness] sag in the measurements)."""
    p = tmp_path_factory.mktemp("spec") / "repeatable.toml"
    p.write_text(REPEATABLE + TAIL)
    return cs.make_study(p, cs.SimulateConfig(poses=(12,), noise_um=(0.0, 10.0)))


@pytest.fixture(scope="module")
def noisy(tmp_path_factory):
    p = tmp_path_factory.mktemp("spec") / "per_pose.toml"
    p.write_text(REPEATABLE + PER_POSE + TAIL)
    return cs.make_study(p, cs.SimulateConfig(poses=(12,), noise_um=(10.0,)))


def test_noise_free_calibration_removes_the_repeatable_error(exact):
    # No tracker noise and no per-pose error: identify recovers the 42 parameters to its
    # precision (its tests: 1e-9 m), so the true vertex error after calibration is below
    # 1e-9 m = 1e-3 um at every corner, while before it is the tolerances' tens of um.
    for d in range(4):
        t = cs.simulate_draw(exact, d)
        zero = t["noise_um"] == 0.0
        assert t["after_vertex_um"][zero].max() < 1e-3
        assert t["after_orientation_urad"][zero].max() < 1e-3
        assert t["before_vertex_um"][zero].max() > 10.0
        # With 10 um of tracker noise the after error is that noise's, not zero.
        assert 0.1 < t["after_vertex_um"][~zero].max() < t["before_vertex_um"].max()


def test_before_is_the_montecarlo_error_of_the_same_draw(noisy):
    # The same draw's repeatable and per-pose (pose set 0) values as nsrt-sim montecarlo:
    # the same true lengths through the same forward kinematics (the spec has no
    # stiffness source, so the Monte-Carlo adds no sag): equal to round-off.
    spec, params = noisy.spec, noisy.params
    poses = mc.evaluation_poses(spec, params)
    ref = mc.run_draws(spec, params, 0, np.arange(3), poses)
    for d in range(3):
        t = cs.simulate_draw(noisy, d)
        np.testing.assert_allclose(t["before_vertex_um"], ref["vertex_um"][ref["draw"] == d],
                                   rtol=0, atol=1e-9)


def _files(out):
    return {p.name: p.read_bytes() for p in sorted(out.glob("calibration_study.*"))
            if p.suffix in (".json", ".csv")}


def _table(out):
    return b"".join(p.read_bytes() for p in sorted((out / "draws").rglob("*.parquet")))


def test_chunking_gives_identical_bytes_and_resume_computes_the_rest(noisy, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    cs.run_simulation(noisy, a, 4, chunk_size=4, plot=False, progress=False)
    o = cs.run_simulation(noisy, b, 4, chunk_size=1, plot=False, progress=False)
    assert len(o.computed) == 4
    assert _files(a) == _files(b) and len(_files(a)) == 2
    # Two local worker processes, chunks of 3 and 1: the same bytes.
    p2 = tmp_path / "p2"
    o = cs.run_simulation(noisy, p2, 4, chunk_size=3, jobs=2, plot=False, progress=False)
    assert o.run["workers"] == 2 and _files(p2) == _files(a)
    ta, tb = cs.read_table(noisy, a, 4), cs.read_table(noisy, b, 4)
    for k in cs.COLUMNS:
        assert ta[k].tobytes() == tb[k].tobytes(), k
    # Resume to 6 draws: only draws 4 and 5 run; the result is that of one run of 6.
    o = cs.run_simulation(noisy, b, 6, chunk_size=2, resume=True, plot=False,
                          progress=False)
    assert o.resumed == [(0, 1), (1, 2), (2, 3), (3, 4)] and o.computed == [(4, 6)]
    c = tmp_path / "c"
    cs.run_simulation(noisy, c, 6, chunk_size=3, plot=False, progress=False)
    assert _files(b) == _files(c)
    with pytest.raises(cs.SimulateError, match=r"--resume --draws 3: .* up to 5"):
        cs.run_simulation(noisy, c, 3, resume=True, plot=False, progress=False)


def test_interrupt_keeps_finished_chunks(noisy, tmp_path, monkeypatch):
    real, calls = store.write_chunk, []

    def write_then_interrupt(path, columns, key):
        real(path, columns, key)
        calls.append(path)
        raise KeyboardInterrupt

    monkeypatch.setattr(store, "write_chunk", write_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        cs.run_simulation(noisy, tmp_path, 4, chunk_size=2, plot=False, progress=False)
    assert len(calls) == 1 and calls[0].is_file()
    monkeypatch.setattr(store, "write_chunk", real)
    o = cs.run_simulation(noisy, tmp_path, 4, chunk_size=2, resume=True, plot=False,
                          progress=False)
    assert o.resumed == [(0, 2)] and o.computed == [(2, 4)]


def test_summary_is_the_worst_corner_percentile(noisy, tmp_path):
    o = cs.run_simulation(noisy, tmp_path, 5, chunk_size=5, progress=False)
    t = cs.read_table(noisy, tmp_path, 5)
    m = 64
    after = t["after_vertex_um"].reshape(5, m)
    row = o.summary["grid"][0]
    assert row["after_vertex_p95_um"] == max(np.percentile(after[:, j], 95)
                                             for j in range(m))
    doc = json.loads((tmp_path / "calibration_study.json").read_text())
    assert doc["grid"][0]["before_vertex_p50_um"] == row["before_vertex_p50_um"]
    assert (tmp_path / "calibration_study.png").stat().st_size > 0
    head = (tmp_path / "calibration_study.csv").read_text().splitlines()[0]
    assert "after_vertex_p95_um" in head and "noise_um" in head
    assert "before p95" in cs.format_summary(o.summary)


@pytest.mark.parametrize("kw, match", [
    (dict(poses=(6,)), r"--poses: each must be an integer >= 7"),
    (dict(poses=(12, 12)), r"--poses: give one or more different counts"),
    (dict(noise_um=(-1.0,)), r"--noise-um: give one or more different finite noises"),
    (dict(noise_um=()), r"--noise-um"),
    (dict(rotation_noise_urad_per_um=float("nan")), r"--rotation-noise must be finite"),
    (dict(elevation_deg=91.0), r"--elevation must be in \[-90, 90\] deg"),
    (dict(seed=-1), r"--seed must be an integer >= 0"),
])
def test_bad_settings_are_named(kw, match):
    with pytest.raises(cs.SimulateError, match=match):
        cs.make_study("nsrt_tolerances", cs.SimulateConfig(**kw))


def test_bad_run_arguments_are_named(noisy, tmp_path):
    for kw, match in ((dict(draws=0), "--draws must be an integer >= 1"),
                      (dict(draws=2, chunk_size=0), "--chunk-size must be an integer >= 1")):
        with pytest.raises(cs.SimulateError, match=match):
            cs.run_simulation(noisy, tmp_path, plot=False, progress=False, **kw)


def test_drawn_stiffness_changes_the_sag_as_the_statics_do(tmp_path):
    # One nut factor f shared by the six legs: the measurement's gravity extension
    # e' = e - F (1/f - 1) / k_nut must be the static deflection of the set whose nut
    # stiffness is f k_nut. The forces of the statics depend on k only through the load
    # terms (the sag moves the geometry, and so the forces, by ~1e-5 relative at most,
    # nsrt_sim.studies.montecarlo.draws): 1e-5 of the extension.
    from dataclasses import replace

    from analytic.elastic import static_deflection

    p = tmp_path / "nut.toml"
    p.write_text(REPEATABLE + """
[sources.stiffness_nut]
distribution = "uniform"
bound = 0.3
per_leg = false
""" + TAIL)
    study = cs.make_study(p, cs.SimulateConfig(poses=(12,), noise_um=(10.0,)))
    pre = cs.prepared(study)
    ps = pre.sets[12]
    v = mc.sample_draws(study.spec, 0, np.array([4]))
    f = 1.0 + v["stiffness_nut"][0, 0]
    ext = cs._extension(ps, pre.compliance, {k: x for k, x in v.items()})
    params = study.params
    soft = replace(params, stiffness=replace(params.stiffness, nut=f * params.stiffness.nut))
    for k in (0, 5, 11):
        e = static_deflection(soft, np.radians(90.0), pose=ps.pose[k]).leg_deflection
        np.testing.assert_allclose(ext[k], e, rtol=1e-5, atol=0)
    assert abs(f - 1.0) > 0.05  # the draw does change the sag
    assert np.abs(ext - ps.extension).max() > 1e-3 * np.abs(ps.extension).max()
