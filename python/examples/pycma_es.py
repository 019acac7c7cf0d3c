"""cpgwalk's simulator under pycma's CMA-ES: ``ask`` a population, score it in one
``Evaluator.evaluate`` call (parallel in Rust, GIL released), ``tell`` the costs.

    python examples/pycma_es.py [--pop 12] [--iterations 6] [--threads 2]

CMA-ES searches the unit cube, mapped linearly onto the default search box; the
constraints are a penalty (cost + 1000 x violation).
"""

from __future__ import annotations

import argparse

import cma
import numpy as np

import cpgwalk

PENALTY = 1000.0
WORST = 1e12


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pop", type=int, default=12)
    p.add_argument("--iterations", type=int, default=6)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()

    evaluator = cpgwalk.Evaluator(cost="j1", constraints=True, threads=a.threads)
    lo, hi = evaluator.bounds()
    es = cma.CMAEvolutionStrategy(
        12 * [0.5],
        0.25,
        {
            "bounds": [0.0, 1.0],
            "popsize": a.pop,
            "maxiter": a.iterations,
            "seed": a.seed,
            "verbose": -9,
        },
    )
    evaluations = 0
    while not es.stop():
        unit = np.asarray(es.ask(), dtype=np.float64)
        cost, violation = evaluator.evaluate(lo + unit * (hi - lo))
        evaluations += len(unit)
        fitness = np.nan_to_num(cost + PENALTY * violation, nan=WORST)
        es.tell(list(unit), fitness.tolist())
    best = lo + np.asarray(es.result.xbest, dtype=np.float64) * (hi - lo)
    costs = cpgwalk.simulate(best).costs
    print(
        f"pycma CMA-ES: best J1 = {costs.j1:.3f}, violation = {costs.violation:.3g}, "
        f"distance = {costs.distance:.4f} m, {evaluations} evaluations"
    )


if __name__ == "__main__":
    main()
