"""Where the time goes: ``python -m benchmarks --only profile`` (opt-in group).

For every figure with a target, one call under :mod:`cProfile` (the same call and motion
as its figure) and the functions with the largest own time (``tottime``), as shares of the
profiled call's total: MuJoCo's bindings appear by name (``mj_kinematics``,
``Batch.forward``, ...), numpy's by operation. cProfile adds a few hundred ns per Python
call, so Python-heavy parts weigh somewhat more than unprofiled. It sees only the calling
thread: in ``simulate`` the C stepping runs on a worker thread and shows as the time spent
waiting for it (``acquire``/``result``).

Beside them, the stages of one ``mj_step`` of the forward model (µs per call, median of
:data:`benchmarks.REPEAT` runs of :data:`STEP_CALLS` calls): the floor of the C stepping.
"""

from __future__ import annotations

import cProfile
import os
import pstats
import time

import mujoco

from . import REPEAT, Figure, load_average, median

#: Functions listed per profiled call.
TOP = 12
#: Calls per timed run of a ``mj_step`` stage.
STEP_CALLS = 2000


def _label(func: tuple[str, int, str]) -> str:
    path, line, name = func
    if path == "~":  # built-in: "<built-in method mujoco._functions.mj_kinematics>"
        return name.strip("<>").replace("built-in method ", "")
    return f"{os.path.basename(path)}:{line}({name})"


def _profiled(name: str, description: str, fn) -> Figure:
    """One call of ``fn`` under cProfile: total seconds and the top own-time shares."""
    load = load_average()
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.runcall(fn)
    total = time.perf_counter() - t0
    st = pstats.Stats(prof).stats  # func -> (calls, primitive calls, tottime, cumtime, ...)
    top = sorted(st.items(), key=lambda kv: -kv[1][2])[:TOP]
    details = {f"{_label(f)} %": 100.0 * v[2] / total for f, v in top}
    return Figure(f"profile_{name}", f"{description}: own time of the top {TOP} functions, "
                  "% of the profiled call", "s", total, (total,), None, None, False, load,
                  details)


def _step_stages() -> Figure:
    from nsrt_sim.multibody.forward_model import build_model
    from nsrt_sim.params import load_params

    m = build_model(load_params("nsrt"), "upu")
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    stages = ("mj_fwdPosition", "mj_fwdVelocity", "mj_fwdActuation", "mj_fwdAcceleration",
              "mj_fwdConstraint", "mj_step")
    load = load_average()
    details = {}
    for s in stages:
        fn, runs = getattr(mujoco, s), []
        for _ in range(REPEAT):
            d2 = mujoco.MjData(m)
            d2.qpos[:], d2.qvel[:] = d.qpos, d.qvel
            mujoco.mj_forward(m, d2)
            t0 = time.perf_counter()
            for _ in range(STEP_CALLS):
                fn(m, d2)
            runs.append(1e6 * (time.perf_counter() - t0) / STEP_CALLS)
        details[f"{s} us"] = median(runs)
    return Figure("profile_mj_step_stages", "stages of one mj_step of the NSRT upu forward "
                  "model (drive train) at home, us per call (the floor of the C stepping)",
                  "us", details["mj_step us"], (details["mj_step us"],), None, None, False,
                  load, details)


def bench_profile(inverse_samples: int, inverse_rate: float, analytic_samples: int,
                  analytic_rate: float) -> list[Figure]:
    """The profiles and the step stages (module docstring); the motions' sizes and rates
    those of the timed figures."""
    from analytic import inverse_dynamics
    from analytic.reference import NO_NUMBA_ENV
    from nsrt_sim import driver
    from nsrt_sim import trajectory as tr
    from nsrt_sim.params import load_params

    p = load_params("nsrt")
    sim = tr.default_motion(p, duration=10.0, sample_rate=1000.0)
    inv = tr.default_motion(p, duration=(inverse_samples - 1) / inverse_rate,
                            sample_rate=inverse_rate)
    ana = tr.default_motion(p, duration=(analytic_samples - 1) / analytic_rate,
                            sample_rate=analytic_rate)
    forces = {"reactions": False, "extras": False, "condition_norm": None}
    drv = driver.InverseDriver(p, "upu")
    drv.run(inv.select(slice(0, 50)))  # warm-up
    driver.simulate(p, sim.select(slice(0, 11)), "upu")
    inverse_dynamics(p, ana.select(slice(0, 11)), "exact", **forces)  # compiled loop loaded
    figs = [_profiled("simulate_upu_1000hz", "simulate, upu, 10 s at 1000 Hz samples",
                      lambda: driver.simulate(p, sim, "upu")),
            _profiled("inverse_upu", f"InverseDriver.run, upu, {len(inv)} samples at "
                      f"{inverse_rate:g} Hz", lambda: drv.run(inv))]
    old = os.environ.get(NO_NUMBA_ENV)
    try:
        os.environ[NO_NUMBA_ENV] = "1"
        figs.append(_profiled("analytic_exact_full", "analytic exact, all defaults, numpy, "
                              f"{len(ana)} samples", lambda: inverse_dynamics(p, ana, "exact")))
        figs.append(_profiled("analytic_exact_forces", "analytic exact, forces only, numpy",
                              lambda: inverse_dynamics(p, ana, "exact", **forces)))
    finally:
        if old is None:
            os.environ.pop(NO_NUMBA_ENV, None)
        else:
            os.environ[NO_NUMBA_ENV] = old
    figs.append(_profiled("analytic_exact_forces_compiled", "analytic exact, forces only, "
                          "compiled loop (numba, if installed)",
                          lambda: inverse_dynamics(p, ana, "exact", **forces)))
    figs.append(_step_stages())
    return figs
