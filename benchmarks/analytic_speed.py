"""Samples per second of the analytic inverse dynamics .

Run on one core:  OMP_NUM_THREADS=1 python benchmarks/analytic_speed.py [N]

Times every variant on N (default 1e5) samples of the NSRT default sinusoid at 45 deg
elevation in three configurations (:data:`CONFIGS`: the full default result; actuator forces
+ drive torques + condition number; actuator forces + drive torques only), beside the
per-sample Python loop of :mod:`analytic.reference` (timed on a subset), and prints one table
(variant, configuration, samples/s, speed-up vs the loop) with numpy's BLAS and the machine
load.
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

#: (name, keyword arguments of inverse_dynamics, description)
CONFIGS: tuple[tuple[str, dict, str], ...] = (
    ("full", {}, "defaults: forces, drive torques, condition (fro), reactions, extras"),
    ("forces+cond", {"reactions": False, "extras": False},
     "actuator forces + drive torques + condition number (fro)"),
    ("forces", {"reactions": False, "extras": False, "condition_norm": None},
     "actuator forces + drive torques only (condition=None)"),
)


def best_of(fn, repeat: int = 5) -> float:
    """Shortest wall time (s) of ``repeat`` calls (the machine is shared: take the best)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def load_average() -> str:
    try:
        return ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover - platform without getloadavg
        return "n/a"


def main(n: int = 100_000, repeat: int = 5) -> dict[tuple[str, str], float]:
    """Print the table; return samples/s per (variant, configuration) plus ("loop", "exact")."""
    params = load_params("nsrt")
    spec = params.default_motion
    t = np.arange(n) / spec.sample_rate
    motion = sinusoid(params, t, spec.amplitude, spec.frequency, spec.phase,
                      elevation=spec.elevation)
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, "
          f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}, "
          f"load average {load_average()} (shared machine: figures vary)")
    try:
        cfg = np.show_config(mode="dicts")
        blas = cfg.get("Build Dependencies", {}).get("blas", {})
        print(f"BLAS: {blas.get('name')} {blas.get('version')}")
    except Exception:  # noqa: BLE001 - older numpy: config format differs
        np.show_config()
    print(f"N = {n} samples of the NSRT default sinusoid at 45 deg, best of {repeat}\n")
    n_loop = 500
    sub = motion.select(slice(0, n_loop))
    loop_rate = n_loop / best_of(lambda: inverse_dynamics_loop(params, sub, "exact"), repeat=2)
    rates = {("loop", "exact"): loop_rate}
    for name, _, desc in CONFIGS:
        print(f"  {name:<12} {desc}")
    print(f"\n{'variant':<11} {'configuration':<13} {'samples/s':>11} {'vs loop':>9}")
    for v in VARIANTS:
        for name, kw, _ in CONFIGS:
            rate = n / best_of(lambda v=v, kw=kw: inverse_dynamics(params, motion, v, **kw),
                               repeat)
            rates[(v, name)] = rate
            print(f"{v:<11} {name:<13} {rate:>11.3g} {rate / loop_rate:>8.0f}x")
    print(f"{'loop':<11} {'exact':<13} {loop_rate:>11.3g} {1:>8.0f}x   "
          f"(analytic.reference, forces + drive torques, {n_loop} samples)")
    return rates


if __name__ == "__main__":
    main(int(float(sys.argv[1])) if len(sys.argv) > 1 else 100_000)
