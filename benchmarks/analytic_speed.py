"""Samples per second of the analytic inverse dynamics (issue 2, section 7).

Run on one core:  OMP_NUM_THREADS=1 python benchmarks/analytic_speed.py [N]

Times every variant on N (default 1e5) samples of the NSRT default sinusoid at 45 deg
elevation, with and without the joint reactions and extras, beside the per-sample Python
loop of :mod:`analytic.reference` (timed on a subset and scaled), and prints numpy's
build/BLAS information.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from analytic import VARIANTS, inverse_dynamics
from analytic.reference import inverse_dynamics_loop
from nsrt_sim.params import load_params
from nsrt_sim.trajectory import sinusoid


def best_of(fn, repeat: int = 3) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(n: int = 100_000) -> None:
    params = load_params("nsrt")
    spec = params.default_motion
    t = np.arange(n) / spec.sample_rate
    motion = sinusoid(params, t, spec.amplitude, spec.frequency, spec.phase,
                      elevation=spec.elevation)
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, "
          f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")
    try:
        cfg = np.show_config(mode="dicts")
        blas = cfg.get("Build Dependencies", {}).get("blas", {})
        print(f"BLAS: {blas.get('name')} {blas.get('version')}")
    except Exception:  # noqa: BLE001 - older numpy: config format differs
        np.show_config()
    print(f"N = {n} samples of the NSRT default sinusoid at 45 deg\n")
    print("samples/s: full = defaults (reactions, extras, condition number); "
          "forces = actuator forces + drive torques + condition; bare = forces without the "
          "condition number")
    print(f"{'variant':<11} {'full':>12} {'forces':>12} {'bare':>12}")
    rates = {}
    for v in VARIANTS:
        full = best_of(lambda v=v: inverse_dynamics(params, motion, v))
        lean = best_of(lambda v=v: inverse_dynamics(params, motion, v, reactions=False,
                                                    extras=False))
        bare = best_of(lambda v=v: inverse_dynamics(params, motion, v, reactions=False,
                                                    extras=False, condition_norm=None))
        rates[v] = (n / full, n / lean, n / bare)
        print(f"{v:<11} {n / full:>10.3g}/s {n / lean:>10.3g}/s {n / bare:>10.3g}/s")
    n_loop = 500
    sub = motion.select(slice(0, n_loop))
    loop = best_of(lambda: inverse_dynamics_loop(params, sub, "exact"), repeat=2)
    loop_rate = n_loop / loop
    print(f"\nper-sample Python loop (exact, forces+torques, {n_loop} samples): "
          f"{loop_rate:.3g} samples/s")
    print(f"speed-up of the vectorised exact variant over the loop: "
          f"{rates['exact'][0] / loop_rate:.0f}x (full), {rates['exact'][1] / loop_rate:.0f}x "
          f"(forces), {rates['exact'][2] / loop_rate:.0f}x (bare)")


if __name__ == "__main__":
    main(int(float(sys.argv[1])) if len(sys.argv) > 1 else 100_000)
