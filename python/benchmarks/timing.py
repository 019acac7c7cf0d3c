"""Timing of the numba reference model and of the DEAP job.

Measures, after JIT warm-up:
  * ms per 10 s rollout, single thread (``rollout_costs`` in a Python loop over
    random genomes of the default box, and the same through the 1-thread batch
    kernel);
  * genomes/s for a batch of 1000 with ``evaluate_batch`` (numba ``prange``) at
    ``NUMBA_NUM_THREADS`` threads (default 2 here) and at 1 thread;
  * unless ``--no-deap``: wall time of the DEAP job (pop 50 x 100 generations,
    ``Pool(2)``, one seed), as ``deap_ga.py`` reports it.

Usage: NUMBA_NUM_THREADS=2 python timing.py --json results/timing.json
Each measurement is the best of ``--repeats`` wall-clock runs (least disturbed
by other load on the machine); the median is saved too, and for the single
thread loop also the process CPU time per rollout.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402

import model_numba as m  # noqa: E402


def _best_and_median(fn, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), statistics.median(ts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--single", type=int, default=200, help="genomes in the single-thread loop")
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--no-deap", action="store_true")
    ap.add_argument("--json")
    a = ap.parse_args(argv)

    rng = np.random.default_rng(0)
    genomes = m.BOX_LO + rng.random((a.batch, 12)) * (m.BOX_HI - m.BOX_LO)
    m.rollout_costs(genomes[0])
    m.evaluate_batch(genomes[:4])  # warm-up (JIT / cache load)
    res = {}

    single = genomes[: a.single]
    best, med = _best_and_median(lambda: [m.rollout_costs(g) for g in single], a.repeats)
    c0 = time.process_time()  # CPU time: less sensitive to other load
    for g in single:
        m.rollout_costs(g)
    cpu = time.process_time() - c0
    res["ms_per_rollout_single_thread"] = dict(
        best=best / len(single) * 1e3,
        median=med / len(single) * 1e3,
        cpu_ms=cpu / len(single) * 1e3,
        genomes=len(single),
    )

    threads = numba.config.NUMBA_NUM_THREADS
    for n_thr in sorted({1, threads}):
        numba.set_num_threads(n_thr)
        best, med = _best_and_median(lambda: m.evaluate_batch(genomes), a.repeats)
        res[f"batch_{a.batch}_threads_{n_thr}"] = dict(
            genomes_per_s_best=a.batch / best,
            genomes_per_s_median=a.batch / med,
            ms_per_rollout_best=best / a.batch * 1e3,
        )
    numba.set_num_threads(threads)

    if not a.no_deap:
        import deap_ga
        import gait_problem as gp

        pool = gp.make_pool(2)
        try:
            r = deap_ga.run_seed(0, 50, 100, pool)
        finally:
            pool.close()
            pool.join()
        res["deap_pop50_gen100_2proc"] = dict(
            wall_s=r["wall_s"], evaluations=r["evaluations"], best_J1=r["best_J1"], seed=0
        )

    env = dict(
        python=platform.python_version(),
        numba=numba.__version__,
        numpy=np.__version__,
        threading_layer=numba.threading_layer(),
        numba_num_threads=threads,
        cpu_count=os.cpu_count(),
        loadavg_at_end=os.getloadavg(),
        timestamp=time.strftime("%Y-%m-%dT%H:%M:%S"),
    )
    out = dict(results=res, env=env)
    print(json.dumps(out, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
