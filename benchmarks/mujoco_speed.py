"""MuJoCo-side speed figures on the NSRT model (one function per benchmark).

Run: ``python benchmarks/mujoco_speed.py [--samples N]``. Each benchmark returns a dict of
figures and prints one line; add new ones (e.g. forward stepping) as further functions and
list them in ``BENCHMARKS``.
"""

from __future__ import annotations

import argparse
import os
import time

# One-core figures: the batched numpy linear algebra must not spawn BLAS threads that
# compete with the MuJoCo loop on a shared 2-core machine. Set before numpy is imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco  # noqa: E402

from nsrt_sim import driver, mjcf  # noqa: E402
from nsrt_sim import trajectory as tr  # noqa: E402
from nsrt_sim.params import load_params  # noqa: E402


def _best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _best_of_wall_cpu(fn, repeat: int) -> tuple[float, float]:
    """Best wall (perf_counter) and best CPU (process_time) seconds over ``repeat`` calls."""
    wall = cpu = float("inf")
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - w0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def bench_inverse(samples: int = 10_000, variant: str = "upu", repeat: int = 5) -> dict:
    """Exact closed-chain inverse samples/s along the default NSRT sinusoid (45 deg).

    Best of ``repeat`` runs, wall and CPU time (CPU time is less sensitive to other load on
    a shared machine; the 1-minute load average is printed with the figures).
    """
    params = load_params("nsrt")
    rate = params.default_motion.sample_rate
    motion = tr.default_motion(params, duration=(samples - 1) / rate)
    drv = driver.InverseDriver(params, variant)
    drv.run(motion.select(slice(0, 50)))  # warm-up
    dt, cpu = _best_of_wall_cpu(lambda: drv.run(motion), repeat)
    load = os.getloadavg()[0]
    out = {"benchmark": f"inverse_{variant}", "samples": len(motion), "seconds": dt,
           "cpu_seconds": cpu, "samples_per_s": len(motion) / dt,
           "cpu_samples_per_s": len(motion) / cpu, "load_average": load}
    print(f"exact inverse ({variant}): {len(motion)} samples in {dt:.3f} s = "
          f"{len(motion) / dt:,.0f} samples/s wall, {len(motion) / cpu:,.0f} samples/s CPU "
          f"(best of {repeat}; load average {load:.2f})")
    return out


def bench_mujoco_calls(calls: int = 20_000) -> dict:
    """Cost of one mj_fwdPosition and one mj_inverse on the NSRT upu model (reference)."""
    m = mjcf.compile_model(load_params("nsrt"), "upu")
    d = mujoco.MjData(m)
    t_pos = _best_of(lambda: [mujoco.mj_fwdPosition(m, d) for _ in range(calls)], 2) / calls
    t_inv = _best_of(lambda: [mujoco.mj_inverse(m, d) for _ in range(calls)], 2) / calls
    print(f"mj_fwdPosition {t_pos * 1e6:.1f} us, mj_inverse {t_inv * 1e6:.1f} us")
    return {"benchmark": "mujoco_calls", "fwdPosition_s": t_pos, "inverse_s": t_inv}


def bench_forward(duration: float = 10.0, variant: str = "upu", repeat: int = 3) -> dict:
    """Forward simulation of the default NSRT sinusoid (45 deg) under feed-forward + PD.

    Reports the C stepping loop alone (``mujoco.batch`` rollout with the pid actuators in the
    loop, 1 ms step) and :func:`nsrt_sim.driver.simulate` end to end (exact feed-forward,
    setup, stepping and recording), each as steps/s and real-time factor (best of
    ``repeat``).
    """
    from nsrt_sim.driver import simulate

    params = load_params("nsrt")
    motion = tr.default_motion(params, duration=duration)
    simulate(params, motion.select(slice(0, 11)), variant)  # warm-up
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = simulate(params, motion, variant)
        wall = time.perf_counter() - t0
        if best is None or wall < best[0]:
            best = (wall, res.meta)
    wall, meta = best
    steps, roll = meta["steps"], meta["timing_s"]["rollout"]
    sim_time = float(motion.t[-1] - motion.t[0])
    out = {"benchmark": f"forward_{variant}", "steps": steps, "timestep_s": meta["timestep"],
           "rollout_s": roll, "steps_per_s": steps / roll, "rollout_rtf": sim_time / roll,
           "end_to_end_s": wall, "end_to_end_rtf": sim_time / wall,
           "timing_s": meta["timing_s"]}
    print(f"forward ({variant}): stepping {steps} steps of {meta['timestep'] * 1e3:g} ms in "
          f"{roll:.3f} s = {steps / roll:,.0f} steps/s ({sim_time / roll:.1f}x real time); "
          f"simulate end to end {wall:.3f} s ({sim_time / wall:.1f}x real time; "
          + ", ".join(f"{k} {v:.3f} s" for k, v in meta["timing_s"].items()) + ")")
    return out


BENCHMARKS = {
    "calls": lambda a: bench_mujoco_calls(),
    "inverse_upu": lambda a: bench_inverse(a.samples, "upu"),
    "inverse_ups": lambda a: bench_inverse(a.samples, "ups"),
    "forward_upu": lambda a: bench_forward(variant="upu"),
    "forward_ups": lambda a: bench_forward(variant="ups"),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000, help="inverse samples (default 1e4)")
    ap.add_argument("--only", choices=sorted(BENCHMARKS), action="append",
                    help="run only these benchmarks (repeatable)")
    a = ap.parse_args()
    for name in a.only or list(BENCHMARKS):
        BENCHMARKS[name](a)


if __name__ == "__main__":
    main()
