"""Every speed figure of nsrt-sim in one run: ``python -m benchmarks [--only GROUP] [--json PATH]``.

Measured as users run the library: one process, no thread settings (the benchmark sets no
``OMP_NUM_THREADS`` and no thread-pool limit), each figure the median of
:data:`benchmarks.REPEAT` runs, the 1-minute load average taken beside it (the machine may
be shared: a high load average lowers the figures). All motions are the NSRT parameter
file's default sinusoid at 45 deg elevation, at the sample rate stated in each figure.

Groups (in this order):

- ``simulate``: :func:`nsrt_sim.driver.simulate` end to end (exact feed-forward, setup, C
  rollout with the PD servo in the loop at a 1 ms step, recording) on 10 s of motion
  sampled at 1 kHz and at 100 Hz, ``upu``; figures in x real time, the recording cost per
  sample (ms), and the rollout alone (steps/s). ``ups`` at 100 Hz beside it.
- ``inverse``: the exact closed-chain inverse, 1e4 samples at 1 kHz, samples/s:
  :meth:`nsrt_sim.driver.InverseDriver.run` on a driver built once (``upu`` and ``ups``),
  and :func:`nsrt_sim.driver.inverse` as called once (model compilation included).
- ``calls``: one ``mj_fwdPosition`` and one ``mj_inverse`` on the ``upu`` model (us).
- ``analytic``: :func:`analytic.inverse_dynamics` on 1e5 samples at 100 Hz, samples/s, for
  every variant in three configurations (``full``: all defaults; ``+cond``: forces, drive
  torques and condition number; ``forces``: forces and drive torques only) on the plain
  numpy path (``NSRT_SIM_NO_NUMBA=1``); with numba installed also ``forces`` on the
  compiled loop (``_numba``) and the compiled loop's first call in a fresh process
  (compiling, and loading the cached code); and the per-sample loop of
  :mod:`analytic.reference` as plain Python (a few hundred samples).

- ``elastic``: the elastic legs at one pose (NSRT at home, 45 deg, motors locked), ms
  per call, the median over :data:`ELASTIC_CALLS` calls per run: the analytic
  :func:`analytic.elastic.static_deflection` and :func:`analytic.elastic.modes`, and
  MuJoCo's :func:`nsrt_sim.driver.static_deflection` (model compilation included, as the
  accuracy study's cross-check calls it).

- ``calibrate``: one kinematic calibration
  (:func:`nsrt_sim.studies.calibration.identify`) of a perturbed NSRT (joints moved 1 mm,
  offsets 0.1 mm, sigma) from :data:`CALIBRATION_POSES` selected poses with 10 um / 10 urad
  pose noise, s per calibration (target :data:`TARGET_CALIBRATE_S`), and the pose
  selection (:func:`nsrt_sim.studies.calibration.poses.select_poses`) of as many poses.

Opt-in group (``--only montecarlo``; slow, minutes):

- ``montecarlo``: :func:`nsrt_sim.studies.montecarlo.study.run_montecarlo` on the shipped
  tolerance spec with 18 elevations (5..90 deg step 5; the load motion its 10 s default
  sinusoid at 20 Hz, 201 samples; 64 corner poses), both load engines, 1 and 2 local
  worker processes: draws/s from wall time and, beside it, from the workers' CPU time
  (the CPU figure is per worker: divide by it for the workers a throughput needs). One
  run per figure (not a median).

- ``calibrate_simulate``: ``nsrt-sim calibrate --simulate nsrt_tolerances`` with its
  defaults (:func:`nsrt_sim.studies.calibration.simulate.run_simulation`: 200 draws, the
  3 x 3 grid of pose counts and tracker noises, 9 calibrations per draw, 64 corner poses)
  on 2 local worker processes, the study's setup (pose selection, sag) included: seconds
  of wall time against the 1-minute target. One run (not a median).
- ``control``: ``nsrt-sim control`` with its defaults (2 local workers), wall seconds
  against the 3-minute target; one run.

- ``profile``: where the time goes (:mod:`benchmarks.profile`): each targeted call once
  under cProfile, the functions with the largest own time as shares of it, and the stages
  of one ``mj_step`` of the forward model (us). Write it to its own file
  (``--json benchmarks/profile.json``).

Prints one table and writes a JSON file (machine, versions, BLAS thread pools as found,
load averages, every figure with its runs) to ``--json`` (default
``benchmarks/results.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import mujoco

from analytic import VARIANTS, inverse_dynamics
from analytic.reference import NO_NUMBA_ENV, inverse_dynamics_loop, numba_available
from nsrt_sim import driver, mjcf
from nsrt_sim import trajectory as tr
from nsrt_sim.params import load_params

from . import REPEAT, Figure, load_average, load_averages, machine, median, timed_runs
from .profile import bench_profile

#: Targets (this project's 2-core machine, no thread settings).
TARGET_SIMULATE_1KHZ_RTF = 10.0  # x real time
TARGET_SIMULATE_100HZ_RTF = 25.0  # x real time
TARGET_RECORD_MS = 0.02  # ms per recorded sample
TARGET_INVERSE_RATE = 4e4  # samples/s
TARGET_ANALYTIC_FULL = 4e5  # samples/s, exact, all defaults
TARGET_ANALYTIC_FORCES = 7e5  # samples/s, exact, forces and drive torques only
TARGET_ANALYTIC_COMPILED = 1.5e6  # samples/s, exact, forces only, compiled loop (numba)
TARGET_ELASTIC_MS = 5.0  # ms per analytic static_deflection or modes call
TARGET_CALIBRATE_SIMULATE_S = 60.0  # s, calibrate --simulate defaults on 2 processes
TARGET_CALIBRATE_S = 2.0  # s per calibration from 50 poses (docs/calibration.md)

#: Motion durations and sample rates of the figures.
SIMULATE_DURATION = 10.0  # s
INVERSE_SAMPLES = 10_000
INVERSE_RATE = 1000.0  # Hz
ANALYTIC_SAMPLES = 100_000
ANALYTIC_RATE = 100.0  # Hz (the parameter file's default)
LOOP_SAMPLES = 300
MJ_CALLS = 20_000

#: Analytic configurations: (name, keyword arguments of inverse_dynamics, description).
ANALYTIC_CONFIGS: tuple[tuple[str, dict, str], ...] = (
    ("full", {}, "all defaults: forces, drive torques, condition (fro), reactions, extras"),
    ("+cond", {"reactions": False, "extras": False},
     "forces, drive torques and condition number (fro)"),
    ("forces", {"reactions": False, "extras": False, "condition_norm": None},
     "forces and drive torques only"),
)


def _motion(params, samples: int, rate: float):
    """The default sinusoid (45 deg) with ``samples`` samples at ``rate`` Hz."""
    return tr.default_motion(params, duration=(samples - 1) / rate, sample_rate=rate)


def _figure(name: str, description: str, unit: str, value, secs: list[float],
            cpus: list[float], target: float | None = None, *, higher_is_better: bool = True,
            load: float, details: dict | None = None) -> Figure:
    """A figure whose runs are ``value(seconds)`` of the wall and CPU seconds."""
    runs = tuple(value(s) for s in secs)
    return Figure(name, description, unit, median(list(runs)), runs,
                  median([value(c) for c in cpus]), target, higher_is_better,
                  load, details or {})


def bench_simulate() -> list[Figure]:
    params = load_params("nsrt")
    figs = []
    for variant, rate in (("upu", 1000.0), ("upu", 100.0), ("ups", 100.0)):
        motion = tr.default_motion(params, duration=SIMULATE_DURATION, sample_rate=rate)
        driver.simulate(params, motion.select(slice(0, 11)), variant)  # warm-up
        load = load_average()
        secs, cpus, res = timed_runs(lambda m=motion, v=variant: driver.simulate(params, m, v))
        sim_time = float(motion.t[-1] - motion.t[0])
        timing = {k: median([r.meta["timing_s"][k] for r in res]) for k in res[0].meta["timing_s"]}
        steps = res[0].meta["steps"]
        tag = f"{variant}_{rate:g}hz"
        head = f"simulate end to end, {variant}, {sim_time:g} s at {rate:g} Hz samples, 1 ms step"
        target = None
        if variant == "upu":
            target = TARGET_SIMULATE_1KHZ_RTF if rate == 1000.0 else TARGET_SIMULATE_100HZ_RTF
        figs.append(_figure(
            f"simulate_{tag}", head, "x real time", lambda s, T=sim_time: T / s, secs, cpus,
            target, load=load,
            details={"wall_s": median(secs), **{f"{k}_s": v for k, v in timing.items()},
                     "samples": len(motion), "steps": steps,
                     "rollout_steps_per_s": steps / timing["rollout"],
                     "rollout_x_real_time": sim_time / timing["rollout"]}))
        # Recording: from the runs' own timing split (wall time only).
        rec = tuple(1e3 * r.meta["timing_s"]["record"] / len(motion) for r in res)
        figs.append(Figure(
            f"record_{tag}", f"recording cost per sample, {variant}, {rate:g} Hz samples",
            "ms", median(list(rec)), rec, None, TARGET_RECORD_MS if variant == "upu" else None,
            higher_is_better=False, load_average=load))
    return figs


def bench_inverse() -> list[Figure]:
    params = load_params("nsrt")
    motion = _motion(params, INVERSE_SAMPLES, INVERSE_RATE)
    n = len(motion)
    figs = []
    for variant in ("upu", "ups"):
        drv = driver.InverseDriver(params, variant)
        drv.run(motion.select(slice(0, 50)))  # warm-up
        load = load_average()
        secs, cpus, _ = timed_runs(lambda d=drv: d.run(motion))
        figs.append(_figure(
            f"inverse_{variant}", f"exact inverse, {variant}, InverseDriver.run (driver built "
            f"once), {n} samples at {INVERSE_RATE:g} Hz", "samples/s", lambda s: n / s,
            secs, cpus, TARGET_INVERSE_RATE if variant == "upu" else None, load=load))
    load = load_average()
    secs, cpus, _ = timed_runs(lambda: driver.inverse(params, motion, "upu"))
    figs.append(_figure(
        "inverse_upu_call", f"exact inverse, upu, driver.inverse (model compilation "
        f"included), {n} samples at {INVERSE_RATE:g} Hz", "samples/s", lambda s: n / s,
        secs, cpus, load=load))
    return figs


def bench_calls() -> list[Figure]:
    m = mjcf.compile_model(load_params("nsrt"), "upu")
    d = mujoco.MjData(m)
    figs = []
    for name, fn in (("mj_fwdPosition", mujoco.mj_fwdPosition), ("mj_inverse", mujoco.mj_inverse)):
        load = load_average()
        secs, cpus, _ = timed_runs(lambda f=fn: [f(m, d) for _ in range(MJ_CALLS)])
        figs.append(_figure(f"call_{name}", f"one {name} on the NSRT upu model", "us",
                            lambda s: 1e6 * s / MJ_CALLS, secs, cpus, higher_is_better=False,
                            load=load))
    return figs


@contextmanager
def _numpy_path():
    """The analytic model's plain numpy path (the compiled loop switched off)."""
    old = os.environ.get(NO_NUMBA_ENV)
    os.environ[NO_NUMBA_ENV] = "1"
    try:
        yield
    finally:
        if old is None:
            del os.environ[NO_NUMBA_ENV]
        else:
            os.environ[NO_NUMBA_ENV] = old


#: First call of the compiled loop in a fresh process: ``cold`` compiles into an empty
#: cache directory, ``cached`` loads the machine code cached by earlier runs.
_FIRST_CALL = """
import time
t0 = time.perf_counter()
from analytic.reference import loop_arrays
from nsrt_sim.params import load_params
from nsrt_sim import trajectory as tr
p = load_params("nsrt")
m = tr.default_motion(p, duration=0.1, sample_rate=100.0)
t1 = time.perf_counter()
loop_arrays(p, m, "exact", compiled=True)
print(time.perf_counter() - t1)
"""


def _first_call_seconds(cold: bool) -> float:
    env = dict(os.environ)
    env.pop(NO_NUMBA_ENV, None)
    with tempfile.TemporaryDirectory() as tmp:
        if cold:
            env["NUMBA_CACHE_DIR"] = tmp
        out = subprocess.run([sys.executable, "-c", _FIRST_CALL], env=env, check=True,
                             capture_output=True, text=True)
    return float(out.stdout.split()[-1])


def bench_analytic() -> list[Figure]:
    params = load_params("nsrt")
    motion = _motion(params, ANALYTIC_SAMPLES, ANALYTIC_RATE)
    n = len(motion)
    figs = []
    compiled = numba_available()
    for variant in VARIANTS:
        for name, kw, desc in ANALYTIC_CONFIGS:
            paths = ("numpy", "numba") if compiled and name == "forces" else ("numpy",)
            for path in paths:
                ctx = _numpy_path() if path == "numpy" else _no_change()
                with ctx:
                    inverse_dynamics(params, motion.select(slice(0, 100)), variant, **kw)
                    load = load_average()
                    secs, cpus, _ = timed_runs(
                        lambda v=variant, kw=kw: inverse_dynamics(params, motion, v, **kw))
                target = None
                if variant == "exact":
                    target = ({"full": TARGET_ANALYTIC_FULL, "forces": TARGET_ANALYTIC_FORCES}
                              .get(name) if path == "numpy" else TARGET_ANALYTIC_COMPILED)
                tag = "" if path == "numpy" else "_numba"
                figs.append(_figure(
                    f"analytic_{variant}_{name}{tag}", f"analytic {variant}, {desc}, {path} "
                    f"path, {n} samples at {ANALYTIC_RATE:g} Hz", "samples/s",
                    lambda s: n / s, secs, cpus, target, load=load))
    if compiled:
        load = load_average()
        cold, cached = _first_call_seconds(True), _first_call_seconds(False)
        figs.append(Figure(
            "analytic_numba_first_call", "first compiled-loop call in a fresh process, "
            "exact, 11 samples: compiling (empty numba cache) / loading the cached code",
            "s", cold, (cold, cached), None, None, higher_is_better=False, load_average=load,
            details={"compile_s": cold, "cache_load_s": cached}))
    sub = motion.select(slice(0, LOOP_SAMPLES))
    with _numpy_path():
        load = load_average()
        secs, cpus, _ = timed_runs(lambda: inverse_dynamics_loop(params, sub, "exact"))
    figs.append(_figure(
        "analytic_loop_exact", f"analytic.reference per-sample loop as plain Python, exact, "
        f"forces and drive torques, {LOOP_SAMPLES} samples at {ANALYTIC_RATE:g} Hz",
        "samples/s", lambda s: LOOP_SAMPLES / s, secs, cpus, load=load))
    return figs


@contextmanager
def _no_change():
    yield


#: Calls per run of the elastic figures (analytic, MuJoCo).
ELASTIC_CALLS = {"analytic": 50, "mujoco": 5}


def bench_elastic(calls: dict[str, int] | None = None, repeat: int = REPEAT) -> list[Figure]:
    """The ``elastic`` group (module docstring); ``calls`` and ``repeat`` shrink it for a
    check that the entries run."""
    import math

    from analytic import elastic

    calls = ELASTIC_CALLS if calls is None else calls
    params = load_params("nsrt")
    e = math.radians(45.0)
    entries = (
        ("elastic_static_deflection", "analytic.elastic.static_deflection, NSRT home, 45 deg, "
         "locked", "analytic", lambda: elastic.static_deflection(params, e), TARGET_ELASTIC_MS),
        ("elastic_modes", "analytic.elastic.modes, NSRT home, 45 deg, locked", "analytic",
         lambda: elastic.modes(params, e), TARGET_ELASTIC_MS),
        ("elastic_static_deflection_mujoco", "nsrt_sim.driver.static_deflection (MuJoCo, "
         "model compilation included), NSRT home, 45 deg, locked", "mujoco",
         lambda: driver.static_deflection(params, e), None),
    )
    figs = []
    for name, desc, engine, fn, target in entries:
        k = calls[engine]
        fn()  # warm-up
        load = load_average()
        secs, cpus, _ = timed_runs(lambda f=fn, k=k: [f() for _ in range(k)], repeat)
        figs.append(_figure(name, f"{desc}, {k} calls per run", "ms",
                            lambda s, k=k: 1e3 * s / k, secs, cpus, target,
                            higher_is_better=False, load=load))
    return figs


#: Measured poses of the calibration figure.
CALIBRATION_POSES = 50


def bench_calibrate(repeat: int = REPEAT) -> list[Figure]:
    """The ``calibrate`` group (module docstring)."""
    import numpy as np

    from nsrt_sim.studies.calibration import identify, model, poses, synthetic

    params = load_params("nsrt")
    rng = np.random.default_rng(0)
    x = model.vector(params) + np.r_[rng.normal(0, 1e-3, 36), rng.normal(0, 1e-4, 6)]
    true = model.apply(params, x)
    n = CALIBRATION_POSES
    q = poses.select_poses(params, n).pose
    m = synthetic.measure(true, q, sigma_pose=[1e-5] * 6, rng=rng)
    figs = []
    for name, desc, fn, target in (
            ("calibrate_identify", f"one calibration (identify) from {n} poses, NSRT, "
             "10 um / 10 urad pose noise", lambda: identify(params, m), TARGET_CALIBRATE_S),
            ("calibrate_select_poses", f"select_poses of {n} from 600 candidates (product "
             "index)", lambda: poses.select_poses(params, n), None)):
        fn()  # warm-up
        load = load_average()
        secs, cpus, _ = timed_runs(fn, repeat)
        figs.append(_figure(name, desc, "s", lambda s: s, secs, cpus, target,
                            higher_is_better=False, load=load))
    return figs


#: Draws per Monte-Carlo figure (per engine) and the elevations of its load study.
MC_DRAWS = {"analytic": 80, "mujoco": 24}
MC_ELEVATIONS = [5.0 * k for k in range(1, 19)]


def bench_montecarlo() -> list[Figure]:
    import re
    import tempfile

    from nsrt_sim.params import MODELS_DIR
    from nsrt_sim.studies.montecarlo import study as ms

    text = (MODELS_DIR / "nsrt_tolerances.toml").read_text()
    text, n = re.subn(r"(?m)^elevations_deg = .*$",
                      f"elevations_deg = {MC_ELEVATIONS}", text)
    assert n == 1, "elevations_deg line not found in the shipped spec"
    figs = []
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "nsrt_tolerances_18el.toml"
        spec.write_text(text)
        for engine, draws in MC_DRAWS.items():
            study = ms.make_study(spec, seed=0, engine=engine)
            for jobs in (1, 2):
                load = load_average()
                o = ms.run_montecarlo(study, Path(tmp) / f"{engine}{jobs}", draws,
                                      chunk_size=max(1, draws // (2 * jobs)), jobs=jobs,
                                      plot=False, progress=False)
                r = o.run
                figs.append(Figure(
                    f"montecarlo_{engine}_{jobs}w",
                    f"Monte-Carlo draws, {engine} loads at 18 elevations x 201 samples + 64 "
                    f"corner poses, {jobs} local worker process(es), {draws} draws",
                    "draws/s", draws / r["wall_time_s"], (draws / r["wall_time_s"],),
                    draws / r["worker_cpu_time_s"], None, True, load,
                    {"wall_s": r["wall_time_s"], "worker_cpu_s": r["worker_cpu_time_s"],
                     "cpu_s_per_draw": r["worker_cpu_time_s"] / draws}))
    return figs


def bench_calibrate_simulate() -> list[Figure]:
    import tempfile

    from nsrt_sim.studies.calibration import simulate as cs

    with tempfile.TemporaryDirectory() as tmp:
        load = load_average()
        t0, c0 = time.perf_counter(), time.process_time()
        study = cs.make_study("nsrt_tolerances")
        setup = time.perf_counter() - t0
        o = cs.run_simulation(study, tmp, cs.DEFAULT_DRAWS, jobs=2, plot=False,
                              progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    r = o.run
    return [Figure(
        "calibrate_simulate", f"calibrate --simulate nsrt_tolerances, defaults "
        f"({cs.DEFAULT_DRAWS} draws x {len(study.config.grid)} calibrations), 2 local "
        "worker processes, setup included", "s", wall, (wall,),
        cpu + r["worker_cpu_time_s"], TARGET_CALIBRATE_SIMULATE_S, False, load,
        {"setup_s": setup, "run_wall_s": r["wall_time_s"],
         "worker_cpu_s": r["worker_cpu_time_s"]})]
#: The digital servo's figure: a sky track of this length (s) from the NSRT site at
#: 1 ms steps under the parameter file's [servo] (the control study's unit of work).
DIGITAL_DURATION = 120.0
#: The servo's update must stay a fraction of the plant's step for ~50 such runs to fit
#: the control study's 3 minutes on 2 cores: at most this many us per step end to end.
TARGET_DIGITAL_US_PER_STEP = 60.0


def bench_digital() -> list[Figure]:
    """The digital servo on the rigid plant (:mod:`nsrt_sim.multibody.digital`): cost per
    1 ms step of a 2-minute sky track, end to end and for the stepping loop alone."""
    params = load_params("nsrt")
    motion = tr.track(params, 1.0, 0.7, "2026-01-01T18:00:00", DIGITAL_DURATION)
    inv = driver.inverse(params, motion, "upu")
    load = load_average()
    secs, cpus, res = timed_runs(lambda: driver.simulate(params, motion, "upu",
                                                         feedforward=inv,
                                                         servo=params.servo), repeat=3)
    steps = res[0].meta["steps"] + 1
    loop = [r.meta["timing_s"]["rollout"] for r in res]
    return [_figure(
        "digital_servo_sky_track", f"simulate with the [servo] digital servo, "
        f"{DIGITAL_DURATION:g} s sky track at 100 Hz samples, 1 ms step (feed-forward given)",
        "us/step", lambda s: 1e6 * s / steps, secs, cpus, TARGET_DIGITAL_US_PER_STEP,
        higher_is_better=False, load=load,
        details={"wall_s": median(secs), "steps": steps,
                 "loop_us_per_step": 1e6 * median(loop) / steps})]


#: Target of the control figure: ``nsrt-sim control`` with its defaults within 3 minutes.
TARGET_CONTROL_S = 180.0


def bench_control() -> list[Figure]:
    """``nsrt-sim control`` with its defaults (four motions, every variant, the
    sensitivity; 2 local workers), one run: wall seconds."""
    import tempfile

    from nsrt_sim import cli

    with tempfile.TemporaryDirectory() as tmp:
        load = load_average()
        t0, c0 = time.perf_counter(), time.process_time()
        rc = cli.main(["control", "--out", str(Path(tmp) / "control"), "--no-plots",
                       "--no-progress"])
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        assert rc == 0, f"nsrt-sim control exited {rc}"
    return [Figure("control_defaults", "nsrt-sim control with its defaults (4 motions x 9 "
                   "variants + floors + sensitivity, 2 workers), one run", "s", wall, (wall,),
                   cpu, TARGET_CONTROL_S, False, load, {})]


GROUPS = {"simulate": bench_simulate, "inverse": bench_inverse, "calls": bench_calls,
          "analytic": bench_analytic, "elastic": bench_elastic, "calibrate": bench_calibrate}
#: Groups run only when named with --only (slow).
OPT_IN = {"montecarlo": bench_montecarlo, "calibrate_simulate": bench_calibrate_simulate,
          "control": bench_control,
          "digital": bench_digital,
          "profile": lambda: bench_profile(INVERSE_SAMPLES, INVERSE_RATE, ANALYTIC_SAMPLES,
                                           ANALYTIC_RATE)}


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x:.3g}" if abs(x) < 1e4 else f"{x:.2e}"


def print_table(figs: list[Figure]) -> None:
    print(f"\n{'figure':<28} {'median':>10} {'(CPU)':>10} {'unit':<12} {'target':>8} "
          f"{'met':>4} {'load':>5}  runs")
    for f in figs:
        met = {None: "", True: "yes", False: "NO"}[f.met]
        runs = " ".join(_fmt(r) for r in f.runs)
        print(f"{f.name:<28} {_fmt(f.median):>10} {_fmt(f.cpu_median):>10} {f.unit:<12} "
              f"{_fmt(f.target):>8} {met:>4} {f.load_average:>5.2f}  {runs}")
    print()
    for f in figs:
        print(f"  {f.name}: {f.description}")
        if f.details:
            print("    " + ", ".join(f"{k} {_fmt(v)}" for k, v in f.details.items()))


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m benchmarks",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=list(GROUPS) + list(OPT_IN), action="append",
                    help="run only this group (repeatable; default: all but the opt-in "
                         f"{', '.join(OPT_IN)})")
    ap.add_argument("--json", type=Path, default=Path(__file__).with_name("results.json"),
                    help="where to write the results (default benchmarks/results.json)")
    a = ap.parse_args(argv)
    info = machine()
    load_start = [round(float(x), 2) for x in load_averages()]
    print(f"python {info['python']}, numpy {info['numpy']}, scipy {info['scipy']}, mujoco "
          f"{info['mujoco']}, {info['cpu_count']} cpus; load average {load_start} "
          f"(1, 5, 15 min); median of {REPEAT}; no thread settings "
          f"(environment: {info['thread_environment']})")
    t0 = time.perf_counter()
    figs = []
    for g in a.only or list(GROUPS):
        figs += {**GROUPS, **OPT_IN}[g]()
    print_table(figs)
    out = {"machine": info, "repeat": REPEAT, "load_average_start": load_start,
           "load_average_end": [round(float(x), 2) for x in load_averages()],
           "wall_s": time.perf_counter() - t0,
           "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
           "figures": {f.name: f.as_dict() for f in figs}}
    a.json.write_text(json.dumps(out, indent=1) + "\n")
    print(f"load average at the end {out['load_average_end']}; wrote {a.json}")
    return out


if __name__ == "__main__":
    main()
