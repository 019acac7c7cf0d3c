"""Genomes per second through ``cpgwalk.Evaluator`` (the Rust simulator, rayon, GIL released)
for a batch of genomes from the default search box, and -- if the reference numba model of
``model_numba.py`` (beside this script) and numba are there -- its ``evaluate_batch`` side by
side on the same genomes and thread count.

    python bench_evaluator.py [--n 1000] [--threads 2] [--repeat 3]

Reports the best of ``--repeat`` timings (the machine is shared); numba is timed after a
warm-up call that compiles it.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import cpgwalk

NUMBA_MODEL = Path(__file__).resolve().parent / "model_numba.py"


def best_time(f: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return min(times)


def numba_batch(threads: int) -> Callable[[np.ndarray], np.ndarray] | None:
    """``model_numba.evaluate_batch`` with numba on ``threads`` threads, or None."""
    if not NUMBA_MODEL.is_file() or importlib.util.find_spec("numba") is None:
        return None
    os.environ.setdefault("NUMBA_NUM_THREADS", str(threads))
    import numba

    spec = importlib.util.spec_from_file_location("model_numba", NUMBA_MODEL)
    if spec is None or spec.loader is None:
        return None
    module = importlib.util.module_from_spec(spec)
    sys.modules["model_numba"] = module
    spec.loader.exec_module(module)
    numba.set_num_threads(threads)
    batch: Callable[[np.ndarray], np.ndarray] = module.evaluate_batch
    return batch


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=1000, help="genomes per batch")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    evaluator = cpgwalk.Evaluator(threads=a.threads)
    lo, hi = evaluator.bounds()
    genomes = np.random.default_rng(a.seed).uniform(lo, hi, size=(a.n, 12))
    t = best_time(lambda: evaluator.evaluate(genomes), a.repeat)
    print(
        f"cpgwalk Evaluator: {a.n / t:.0f} genomes/s "
        f"({a.n} genomes, {a.threads} threads, best of {a.repeat}: {t:.3f} s)"
    )

    batch = numba_batch(a.threads)
    if batch is None:
        print("numba model: skipped (python/benchmarks/model_numba.py or numba not available)")
        return
    batch(genomes[:2])  # compile
    t = best_time(lambda: batch(genomes), a.repeat)
    print(
        f"numba model: {a.n / t:.0f} genomes/s "
        f"({a.n} genomes, {a.threads} threads, best of {a.repeat}: {t:.3f} s)"
    )
    ours = evaluator.costs(genomes)
    theirs = batch(genomes)
    ok = np.isfinite(ours["j1"]) & np.isfinite(theirs[:, 0])
    diff = np.max(np.abs(ours["j1"][ok] - theirs[ok, 0]) / np.maximum(1.0, np.abs(ours["j1"][ok])))
    print(f"agreement: max relative |J1 difference| = {diff:.2e} over {ok.sum()} genomes")


if __name__ == "__main__":
    main()
