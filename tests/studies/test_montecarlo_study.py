"""Monte-Carlo studies at scale (nsrt_sim.studies.montecarlo.study, executors, store, loads):
the same bytes on one process, local processes and a real dask LocalCluster, for any chunk
size; resume; loads against statics and across the engines; bad settings named."""

import json
import time
from dataclasses import replace

import numpy as np
import pytest

from nsrt_sim import cli
from nsrt_sim.jobs import executors
from nsrt_sim.params import ParameterError, without_drive
from nsrt_sim.params.tolerances import load_tolerances
from nsrt_sim.studies.montecarlo import loads as mcl
from nsrt_sim.studies.montecarlo import study as ms

SUMMARY_FILES = ("summary.json", "budget.csv", "convergence.csv", "loads.csv",
                 "load_shares.csv")

SPEC = """
[meta]
name = "small"
params = "nsrt"

[sources.leg_length]
distribution = "uniform"
bound = 0.08e-3
[sources.homing]
distribution = "normal"
sigma = 0.02e-3
[sources.base_joint]
distribution = "uniform"
bound = 0.04e-3
[sources.platform_mass]
distribution = "normal"
sigma = 0.05
[sources.platform_com]
distribution = "normal"
sigma = 0.01
[sources.platform_inertia]
distribution = "normal"
sigma = 0.1

[evaluation]
poses = "offsets"
offsets = [[0, 0, 0, 0, 0, 0], [0.02, -0.01, 0.03, 0.01, -0.015, 0.02]]
elevations_deg = [30.0, 90.0]
vertex = [0.0, 0.0, 0.25]

[loads]
motion = "default"
duration = 1.0
sample_rate = 10.0

[requirement]
vertex_position_um = 200.0
orientation_urad = 200.0
"""


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("spec") / "small.toml"
    p.write_text(SPEC)
    return p


@pytest.fixture(scope="module")
def study(spec_file):
    return ms.make_study(spec_file, seed=7)


@pytest.fixture(scope="module")
def reference(study, tmp_path_factory):
    """24 draws in chunks of 6, in this process: the bytes every other run must give."""
    out = tmp_path_factory.mktemp("ref")
    ms.run_montecarlo(study, out, 24, chunk_size=6, plot=False, progress=False)
    return out


def _bytes(out, names=SUMMARY_FILES):
    return {n: (out / n).read_bytes() for n in names}


def _parts(out):
    return {p.relative_to(out).as_posix(): p.read_bytes()
            for p in sorted((out / "draws").rglob("*.parquet"))}


def test_local_cluster_two_workers_same_bytes(study, reference, tmp_path):
    # A real dask LocalCluster, two single-threaded workers (threads: a process cluster
    # takes 5-10 s to start on a loaded 2-core machine). Same chunks -> same files, byte
    # for byte, tables and summaries.
    t0 = time.perf_counter()
    o = ms.run_montecarlo(study, tmp_path, 24, chunk_size=6, scheduler="local", jobs=2,
                          local_processes=False, plot=False, progress=False)
    assert o.run["workers"] == 2 and "LocalCluster" in o.run["executor"]
    assert _bytes(tmp_path) == _bytes(reference)
    assert _parts(tmp_path) == _parts(reference)
    assert time.perf_counter() - t0 < 60


def test_local_processes_and_chunk_size_invariance(study, reference, tmp_path):
    # Two local processes, chunks of 5 and of 24 draws: other files, the same table
    # (sorted by draw) and the same summary bytes.
    ms.run_montecarlo(study, tmp_path / "a", 24, chunk_size=5, jobs=2, plot=False,
                      progress=False)
    ms.run_montecarlo(study, tmp_path / "b", 24, chunk_size=24, plot=False, progress=False)
    ref = ms.read_tables(study, reference, 24)
    for d in ("a", "b"):
        assert _bytes(tmp_path / d) == _bytes(reference)
        got = ms.read_tables(study, tmp_path / d, 24)
        for table, cols in ref.items():
            assert list(got[table]) == list(cols)
            for k, v in cols.items():
                assert got[table][k].tobytes() == v.tobytes(), (table, k)
    assert len(list((tmp_path / "a" / "draws" / "kinematic").iterdir())) == 5


def test_tables_read_with_pandas_and_dask(study, reference):
    pd = pytest.importorskip("pandas")
    dd = pytest.importorskip("dask.dataframe")
    ref = ms.read_tables(study, reference, 24)
    for table in ("kinematic", "loads"):
        a = pd.read_parquet(reference / "draws" / table)
        b = dd.read_parquet(str(reference / "draws" / table)).compute()
        for df in (a, b):
            df = df.reset_index(drop=True)
            assert len(df) == ref[table]["draw"].size
            for k, v in ref[table].items():
                np.testing.assert_array_equal(df[k].to_numpy(), v)


def test_resume(study, reference, tmp_path):
    out = tmp_path / "r"
    ms.run_montecarlo(study, out, 24, chunk_size=6, plot=False, progress=False)
    kin = out / "draws" / "kinematic"
    (kin / "part-000000006-000000011.parquet").unlink()           # lost
    (out / "draws" / "loads" / "part-000000012-000000017.parquet").write_bytes(b"junk")
    (kin / ".part-000000000-000000005.parquet.1.tmp").write_bytes(b"")  # unfinished write
    notes = []
    o = ms.run_montecarlo(study, out, 24, chunk_size=6, resume=True, plot=False,
                          progress=False, log=notes.append)
    assert o.computed == [(6, 12), (12, 18)] and o.resumed == [(0, 6), (18, 24)]
    assert any("part-000000012-000000017.parquet does not open" in n for n in notes)
    assert _bytes(out) == _bytes(reference) and _parts(out) == _parts(reference)
    # Extending the study computes only the new draws; resuming with fewer draws than
    # the folder holds is refused and deletes nothing (finished work is never lost).
    o = ms.run_montecarlo(study, out, 30, chunk_size=6, resume=True, plot=False,
                          progress=False)
    assert o.computed == [(24, 30)]
    before = _parts(out)
    with pytest.raises(ms.MonteCarloError, match=r"--resume --draws 24: .* draws up to 29; "
                                                 r"give --draws 30 or more"):
        ms.run_montecarlo(study, out, 24, chunk_size=6, resume=True, plot=False,
                          progress=False)
    assert _parts(out) == before
    # Other settings (seed): nothing is reused, the old files are replaced, and that is
    # said once (not once per file, and not as damage).
    other = replace(study, seed=8, key={**study.key, "seed": 8, "digest": "other"})
    notes = []
    o = ms.run_montecarlo(other, out, 12, chunk_size=6, resume=True, plot=False,
                          progress=False, log=notes.append)
    assert o.computed == [(0, 6), (6, 12)] and len(_parts(out)) == 4
    assert notes == [f"recomputing: the 5 chunk(s) in {out / 'draws'} are of another study "
                     "(the seed differs); they are replaced"]


def test_interrupt_cancels_and_keeps_finished_chunks(study, tmp_path, monkeypatch):
    # Ctrl-C after the first finished chunk: the run stops promptly (the rest of the
    # cluster's work is cancelled, the cluster closed) and the finished chunk stays.
    from nsrt_sim.jobs import store

    real, calls = store.write_chunk, []

    def write_then_interrupt(path, columns, key):
        real(path, columns, key)
        calls.append(path)
        if len(calls) == 2:  # both tables of the first chunk written
            raise KeyboardInterrupt

    monkeypatch.setattr(store, "write_chunk", write_then_interrupt)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        ms.run_montecarlo(study, tmp_path, 60, chunk_size=3, scheduler="local", jobs=2,
                          local_processes=False, plot=False, progress=False)
    assert time.perf_counter() - t0 < 30  # 20 chunks would take far longer
    monkeypatch.setattr(store, "write_chunk", real)
    o = ms.run_montecarlo(study, tmp_path, 6, chunk_size=3, resume=True, plot=False,
                          progress=False)
    assert len(o.resumed) == 1 and len(o.computed) == 1


def _sleep_item(x):
    time.sleep(0.2)
    return x


def test_local_processes_interrupt_ends_workers():
    ex = executors.make_executor(jobs=2)
    t0, seen = time.perf_counter(), []

    def on_result(item, value):
        seen.append(value)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        ex.run(_sleep_item, range(100), on_result)
    assert seen and time.perf_counter() - t0 < 10  # 100 x 0.2 s / 2 workers = 10 s


def test_static_loads_are_linear_in_the_platform_mass(study):
    # At rest the actuator forces, the motor torques and the drive torque are linear in
    # gravity and in each body's mass (statics): X(m (1 + d)) = X(m) + d (X(2m) - X(m)).
    # Two nominal analytic runs predict every draw's peaks (the CoM and inertia sources
    # are left out). The NSRT set with its [drive] table: motor torques are produced.
    params = study.params
    assert params.drive is not None
    spec = load_tolerances(study.spec.source)
    spec = replace(spec, sources={"platform_mass": spec.sources["platform_mass"]},
                   loads=replace(spec.loads, motion="static"))
    case = mcl.load_case(spec, params, "analytic")
    tab = mcl.run_load_draws(spec, params, case, 3, np.arange(20))
    import analytic

    def run(factor, motion):
        p = replace(params, platform=replace(params.platform,
                                             mass=factor * params.platform.mass))
        return analytic.inverse_dynamics(p, motion, "exact")

    for k, motion in enumerate(case.motions):
        r1, r2 = run(1.0, motion), run(2.0, motion)
        rows = slice(k, None, len(case.motions))
        d = tab["mass_factor"][rows] - 1.0
        for col, x1, x2 in (("peak_force_N", r1.actuator_force, r2.actuator_force),
                            ("peak_motor_torque_N_m", r1.motor_torque, r2.motor_torque),
                            ("peak_elevation_torque_N_m", r1.drive_torque[:, :1],
                             r2.drive_torque[:, :1])):
            x = x1[None] + d[:, None, None] * (x2 - x1)[None]
            # Round-off of the solves (1e-12 relative) is the only difference; atol 1e-9
            # (N, N m) covers a peak that is itself round-off (the elevation torque at
            # E = 90 deg is zero to ~4e-12 N m, and the numpy and compiled paths round it
            # differently), against loads of 1e3-1e4.
            np.testing.assert_allclose(tab[col][rows], np.abs(x).max(axis=(1, 2)),
                                       rtol=1e-10, atol=1e-9, err_msg=col)


def test_engines_agree_on_loads(study):
    # The exact inverse of the MuJoCo model and the analytic exact variant, with the screw
    # drive train (NSRT [drive]) and with prismatic legs: the peaks agree to round-off
    # (2e-12 relative measured, the elevation torque the largest); 1e-9 leaves room for
    # other platforms. Without a drive table neither engine produces a motor torque: NaN.
    for p in (study.params, without_drive(study.params)):
        a = mcl.run_load_draws(study.spec, p, mcl.load_case(study.spec, p, "analytic"), 5,
                               np.arange(3))
        m = mcl.run_load_draws(study.spec, p, mcl.load_case(study.spec, p, "mujoco"), 5,
                               np.arange(3))
        for q in mcl.LOAD_QUANTITIES:
            if p.drive is None and q == "peak_motor_torque_N_m":
                assert np.all(np.isnan(a[q])) and np.all(np.isnan(m[q]))
            else:
                np.testing.assert_allclose(m[q], a[q], rtol=1e-9, err_msg=q)


@pytest.mark.parametrize("drive", [False, True])
def test_set_platform_equals_a_rebuilt_driver(study, drive):
    from nsrt_sim import trajectory
    from nsrt_sim.driver import InverseDriver

    p = study.params if drive else without_drive(study.params)
    motion = trajectory.default_motion(p, duration=1.0, sample_rate=20.0)
    inertia = np.array([[250.0, 5.0, -3.0], [5.0, 210.0, 2.0], [-3.0, 2.0, 440.0]])
    body = replace(p.platform, mass=600.0, com=np.array([0.01, -0.02, 0.27]),
                   inertia=inertia)
    d = InverseDriver(p)
    d.set_platform(body)
    got = d.run(motion)
    want = InverseDriver(replace(p, platform=body)).run(motion)
    # Same physics; only MuJoCo's compile-time eigen-decomposition differs (1e-15).
    scale = np.abs(want.actuator_force).max()
    np.testing.assert_allclose(got.actuator_force, want.actuator_force, rtol=0,
                               atol=1e-12 * scale)
    np.testing.assert_allclose(got.drive_torque, want.drive_torque, rtol=0,
                               atol=1e-12 * np.abs(want.drive_torque).max())
    with pytest.raises(Exception, match="positive definite"):
        d.set_platform(replace(body, inertia=-inertia))


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("edit, match", [
    (('motion = "default"', 'motion = "slew"'), r"\[loads.motion\] must be one of"),
    (("duration = 1.0", "duration = -1.0"), r"\[loads.duration\] must be > 0"),
    (("sample_rate = 10.0", "sample_rate = 10.0\nspeed = 1"), r"\[loads.speed\] unknown key"),
])
def test_bad_loads_table_named(tmp_path, edit, match):
    with pytest.raises(ParameterError, match=match):
        load_tolerances(_write(tmp_path, SPEC.replace(*edit)))


def test_bad_settings_named(study, spec_file, tmp_path):
    with pytest.raises(ms.MonteCarloError, match="--draws must be an integer >= 1"):
        ms.run_montecarlo(study, tmp_path, 0)
    with pytest.raises(ms.MonteCarloError, match="--chunk-size must be an integer >= 1"):
        ms.run_montecarlo(study, tmp_path, 5, chunk_size=0)
    with pytest.raises(ms.MonteCarloError, match="--seed must be an integer >= 0"):
        ms.make_study(spec_file, seed=-1)
    with pytest.raises(ms.MonteCarloError, match="--engine must be one of"):
        ms.make_study(spec_file, engine="fast")
    with pytest.raises(executors.ExecutorError, match="--jobs must be >= 1"):
        ms.run_montecarlo(study, tmp_path, 5, jobs=0)
    with pytest.raises(executors.ExecutorError, match="--jobs 2 with --scheduler tcp"):
        ms.run_montecarlo(study, tmp_path, 5, jobs=2, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(executors.ExecutorError, match="--scheduler must be 'local' or"):
        executors.make_executor(1, " ")
    # A pose outside the stroke: a named study error, not a bare ValueError.
    far = SPEC.replace("[0.02, -0.01, 0.03", "[0.9, -0.01, 0.03")
    with pytest.raises(ms.MonteCarloError, match="offset 1.*outside the stroke"):
        ms.make_study(_write(tmp_path, far))
    # Elevations beyond the mount: the motion's error names the elevation.
    low = SPEC.replace("[30.0, 90.0]", "[-30.0, 90.0]")
    with pytest.raises(ValueError, match="elevation -30 deg"):
        ms.make_study(_write(tmp_path, low))
    # A spec without [loads] runs the kinematic study only.
    nol = SPEC.split("[loads]")[0] + "[requirement]" + SPEC.split("[requirement]")[1]
    s = ms.make_study(_write(tmp_path, nol))
    o = ms.run_montecarlo(s, tmp_path / "k", 4, plot=False, progress=False)
    assert "loads" not in o.summary and not (tmp_path / "k" / "loads.csv").exists()


def test_cli_montecarlo(spec_file, tmp_path, capsys):
    out = tmp_path / "cli"
    code = cli.main(["montecarlo", str(spec_file), "--draws", "12", "--chunk-size", "6",
                     "--seed", "7", "--out", str(out), "--no-progress"])
    text = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert code == (0 if summary["pass"] else 1)
    for s in ("leg_length", "RSS (linear)", "p95 (Monte-Carlo)", "requirement at p95",
              "peak_force_N", "peak_motor_torque_N_m", "peak_elevation_torque_N_m"):
        assert s in text
    assert sorted(p.name for p in (out / "plots").iterdir()) == [
        "budget_shares.png", "convergence.png", "histograms.png"]
    # Resumed in the same (locked) output folder: the reused chunk files are this run's
    # too, so the stale-file clean-up keeps them (4 files: 2 chunks x 2 tables).
    parts = _parts(out)
    code = cli.main(["montecarlo", str(spec_file), "--draws", "12", "--chunk-size", "6",
                     "--seed", "7", "--out", str(out), "--no-progress", "--resume",
                     "--no-plots"])
    assert "0 draws computed in 0 chunks (2 resumed)" in capsys.readouterr().out
    assert _parts(out) == parts and len(parts) == 4
    assert cli.main(["montecarlo", str(spec_file), "--draws", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["nsrt-sim: error: --draws must be an integer >= 1, got 0"]
    assert cli.main(["montecarlo", str(tmp_path / "none.toml")]) == 2
    assert "tolerance spec not found" in capsys.readouterr().err


def test_sweep_on_local_cluster_same_bytes(tmp_path):
    # nsrt-sim sweep --scheduler local (two worker processes) writes the same tables as
    # one process.
    args = ["sweep", "--elevations", "20,70", "--duration", "1", "--sample-rate", "10",
            "--no-plots", "--no-progress"]
    assert cli.main(args + ["--out", str(tmp_path / "one")]) == 0
    assert cli.main(args + ["--out", str(tmp_path / "dask"), "--scheduler", "local",
                            "--jobs", "2"]) == 0
    for name in ("sweep.csv", "static_fit.csv"):
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "dask" / name).read_bytes()
