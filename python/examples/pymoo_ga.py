"""cpgwalk's simulator under pymoo's GA: a vectorised pymoo ``Problem`` whose whole
population is scored in one ``Evaluator.evaluate`` call (parallel in Rust, GIL released).

    python examples/pymoo_ga.py [--pop 20] [--generations 5] [--threads 2]

The constraints ``theta2 >= 0``, ``theta3 >= 0`` are pymoo's inequality ``G <= 0``.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.config import Config
from pymoo.core.problem import Problem
from pymoo.optimize import minimize

import cpgwalk

Config.warnings["not_compiled"] = False
WORST = 1e12  # what a genome the simulator cannot run scores


class GaitProblem(Problem):  # type: ignore[misc]
    """Minimise J1 over the default search box subject to the angle constraints."""

    def __init__(self, evaluator: cpgwalk.Evaluator) -> None:
        lo, hi = evaluator.bounds()
        super().__init__(n_var=12, n_obj=1, n_ieq_constr=1, xl=lo, xu=hi)
        self.evaluator = evaluator

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        cost, violation = self.evaluator.evaluate(x)
        out["F"] = np.nan_to_num(cost, nan=WORST)
        out["G"] = np.nan_to_num(violation, nan=WORST)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pop", type=int, default=20)
    p.add_argument("--generations", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()

    evaluator = cpgwalk.Evaluator(cost="j1", constraints=True, threads=a.threads)
    res = minimize(
        GaitProblem(evaluator),
        GA(pop_size=a.pop),
        ("n_gen", a.generations),
        seed=a.seed,
        verbose=False,
    )
    if res.X is None:
        print(f"pymoo GA: no feasible gait in {res.algorithm.evaluator.n_eval} evaluations")
        return
    costs = cpgwalk.simulate(np.asarray(res.X, dtype=np.float64)).costs
    print(
        f"pymoo GA: best J1 = {costs.j1:.3f}, violation = {costs.violation:.3g}, "
        f"distance = {costs.distance:.4f} m, {res.algorithm.evaluator.n_eval} evaluations"
    )


if __name__ == "__main__":
    main()
