"""The scalar (one genome at a time, one thread) 10 s kinematic rollout of cpgwalk beside the
numba reference model, in one run: numba as in ``model_numba.py`` (``fastmath=False``, the
bit-faithful model) and the same kernel recompiled with ``fastmath=True`` (the fastest numba
allows, no longer IEEE-exact), against ``cpgwalk.Evaluator(kernel="scalar", threads=1)``
(``gait::Simulator::score``, the path of ``simulate``, traces and the bench) and the batched
kernel for reference. Rounds alternate; the best and the median of ``--rounds`` are printed.

    python scalar_speed.py [--genomes 200] [--rounds 7] [--json results/scalar_speed.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import numba
import numpy as np

import cpgwalk
import model_numba as m


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--genomes", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    scalar = cpgwalk.Evaluator(kernel="scalar", threads=1)
    batched = cpgwalk.Evaluator(kernel="auto", threads=1)
    lo, hi = scalar.bounds()
    genomes = np.random.default_rng(0).uniform(lo, hi, size=(args.genomes, 12))
    kernel_args = m._settings()
    fast = numba.njit(fastmath=True)(m._simulate.py_func)
    dummy = np.zeros((1, len(m.TRACE_COLUMNS)))

    def numba_exact() -> None:
        for g in genomes:
            m._costs_kernel(g, *kernel_args)

    def numba_fast() -> None:
        for g in genomes:
            fast(g, *kernel_args, False, dummy)

    runs = {
        "numba (fastmath=False)": numba_exact,
        "numba (fastmath=True)": numba_fast,
        "cpgwalk scalar": lambda: scalar.evaluate(genomes),
        "cpgwalk batched": lambda: batched.evaluate(genomes),
    }
    for f in runs.values():  # JIT and caches
        f()
    times: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(args.rounds):
        for name, f in runs.items():
            t0 = time.perf_counter()
            f()
            times[name].append((time.perf_counter() - t0) / len(genomes) * 1e3)
    load = os.getloadavg()[0]
    result = {
        name: {"best_ms": min(t), "median_ms": statistics.median(t)} for name, t in times.items()
    }
    print(f"ms per 10 s kinematic rollout, one thread, load average {load:.2f}")
    for name, r in result.items():
        print(f"  {name:24} best {r['best_ms']:.3f}  median {r['median_ms']:.3f}")
    if args.json:
        args.json.write_text(json.dumps({"load": load, "ms_per_rollout": result}, indent=1) + "\n")


if __name__ == "__main__":
    main()
