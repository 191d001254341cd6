"""MuJoCo-side speed figures on the NSRT model (one function per benchmark).

Run: ``python benchmarks/mujoco_speed.py [--samples N]``. Each benchmark returns a dict of
figures and prints one line; add new ones (e.g. forward stepping) as further functions and
list them in ``BENCHMARKS``.
"""

from __future__ import annotations

import argparse
import time

import mujoco

from nsrt_sim import driver
from nsrt_sim import trajectory as tr
from nsrt_sim.params import load_params


def _best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_inverse(samples: int = 10_000, variant: str = "upu", repeat: int = 3) -> dict:
    """Exact closed-chain inverse samples/s along the default NSRT sinusoid (45 deg)."""
    params = load_params("nsrt")
    rate = params.default_motion.sample_rate
    motion = tr.default_motion(params, duration=(samples - 1) / rate)
    drv = driver.InverseDriver(params, variant)
    drv.run(motion.select(slice(0, 50)))  # warm-up
    dt = _best_of(lambda: drv.run(motion), repeat)
    out = {"benchmark": f"inverse_{variant}", "samples": len(motion), "seconds": dt,
           "samples_per_s": len(motion) / dt}
    print(f"exact inverse ({variant}): {len(motion)} samples in {dt:.3f} s = "
          f"{len(motion) / dt:,.0f} samples/s")
    return out


def bench_mujoco_calls(calls: int = 20_000) -> dict:
    """Cost of one mj_fwdPosition and one mj_inverse on the NSRT upu model (reference)."""
    m = driver.mjcf.compile_model(load_params("nsrt"), "upu")
    d = mujoco.MjData(m)
    t_pos = _best_of(lambda: [mujoco.mj_fwdPosition(m, d) for _ in range(calls)], 2) / calls
    t_inv = _best_of(lambda: [mujoco.mj_inverse(m, d) for _ in range(calls)], 2) / calls
    print(f"mj_fwdPosition {t_pos * 1e6:.1f} us, mj_inverse {t_inv * 1e6:.1f} us")
    return {"benchmark": "mujoco_calls", "fwdPosition_s": t_pos, "inverse_s": t_inv}


BENCHMARKS = {
    "calls": lambda a: bench_mujoco_calls(),
    "inverse_upu": lambda a: bench_inverse(a.samples, "upu"),
    "inverse_ups": lambda a: bench_inverse(a.samples, "ups"),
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
