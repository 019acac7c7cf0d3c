"""pycma (CMA-ES) on the gait problem (reference benchmark).

Same problem as ``deap_ga.py``: minimise J1 with theta2 > 0, theta3 > 0 via
Deb's feasibility rules as a penalty (``gait_problem.penalised``; CMA-ES is
rank-based, so this is exactly the feasibility ordering), in the default box.

Search space: normalised u in [0, 1]^12, decoded by ``gait_problem.decode``
(linear for A, A_f, sigma_f, sigma_s; log scale for tau_s and tau_m), with
pycma's ``bounds=[0, 1]`` (its default boundary handler, BoundTransform).
Start: x0 uniform at random in [0, 1]^12 from the seed, ``sigma0 = 0.3``.
Population: pycma's default for n = 12 (4 + floor(3 ln 12) = 11) unless
``--popsize`` is given. Budget: whole generations while they fit in 5000
evaluations (454 x 11 = 4994; 100 x 50 = 5000); no restarts, so a run that
meets one of pycma's own stopping rules earlier reports fewer evaluations.
Each population is evaluated through ``multiprocessing.Pool(P).map``.

Usage:
  python pycma_run.py --seeds 10 --processes 2 --json results/pycma.json
"""

from __future__ import annotations

import argparse
import time
import warnings

with warnings.catch_warnings():  # pycma warns when matplotlib is absent
    warnings.simplefilter("ignore")
    import cma
import numpy as np

import gait_problem as gp


def run_seed(seed, budget, sigma0, popsize, pool):
    rng = np.random.default_rng(seed)
    x0 = rng.random(12)
    opts = {
        "bounds": [0.0, 1.0],
        "maxfevals": budget,
        "seed": seed + 1,
        "verbose": -9,
        "verb_log": 0,
        "verb_disp": 0,
    }
    if popsize:
        opts["popsize"] = popsize
    t0 = time.perf_counter()
    es = cma.CMAEvolutionStrategy(x0, sigma0, opts)
    best_u, best_f, n_evals = None, np.inf, 0
    # stop before a generation that would exceed the budget, so at most
    # `budget` evaluations are used (pycma's maxfevals alone overshoots)
    while not es.stop() and n_evals + es.popsize <= budget:
        xs = es.ask()
        fs = (
            pool.map(gp.fitness_unit, xs, chunksize=1)
            if pool is not None
            else [gp.fitness_unit(x) for x in xs]
        )
        es.tell(xs, fs)
        n_evals += len(xs)
        i = int(np.argmin(fs))
        if fs[i] < best_f:
            best_f, best_u = fs[i], np.array(xs[i])
    wall = time.perf_counter() - t0
    r = gp.describe(gp.decode(best_u), seed, wall, n_evals)
    stop = {k: (v if isinstance(v, (int, float, str)) else str(v)) for k, v in es.stop().items()}
    r["stop"] = stop or {"budget": budget}
    return r


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10, help="number of seeds (0..n-1)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--budget", type=int, default=5000, help="max evaluations")
    ap.add_argument("--sigma0", type=float, default=0.3)
    ap.add_argument("--popsize", type=int, default=0, help="0 = pycma default (11)")
    ap.add_argument("--processes", type=int, default=2, help="0 = evaluate in-process")
    ap.add_argument("--json", help="write the results here")
    a = ap.parse_args(argv)

    t0 = time.perf_counter()
    pool = gp.make_pool(a.processes) if a.processes > 0 else None
    startup = time.perf_counter() - t0
    print(f"pool of {a.processes} processes ready in {startup:.2f} s")
    runs = []
    try:
        for seed in range(a.first_seed, a.first_seed + a.seeds):
            r = run_seed(seed, a.budget, a.sigma0, a.popsize, pool)
            gp.print_run(r)
            runs.append(r)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    summary = gp.summarise(runs)
    gp.print_summary(summary)
    if a.json:
        cfg = dict(
            script="pycma_run.py",
            cma_version=cma.__version__,
            budget=a.budget,
            sigma0=a.sigma0,
            popsize=a.popsize or "default (11)",
            processes=a.processes,
            space="[0,1]^12, tau_s and tau_m log-scaled, bounds=[0,1]",
            x0="uniform random in [0,1]^12 from the seed",
            constraints="Deb feasibility rules via penalty 1e9 + violation",
            pool_startup_s=startup,
        )
        gp.save_json(a.json, cfg, runs, summary)


if __name__ == "__main__":
    main()
