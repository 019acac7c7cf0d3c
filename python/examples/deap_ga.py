"""cpgwalk's simulator under a DEAP genetic algorithm: SBX crossover and polynomial mutation
within the default search box, each generation's new individuals scored in one
``Evaluator.evaluate`` call (parallel in Rust, GIL released) instead of ``toolbox.map``.

    python examples/deap_ga.py [--pop 20] [--generations 5] [--threads 2]

The constraints are a penalty (cost + 1000 x violation).
"""

from __future__ import annotations

import argparse
import random

import numpy as np
from deap import algorithms, base, creator, tools

import cpgwalk

PENALTY = 1000.0
WORST = 1e12


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pop", type=int, default=20)
    p.add_argument("--generations", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    random.seed(a.seed)

    evaluator = cpgwalk.Evaluator(cost="j1", constraints=True, threads=a.threads)
    lo, hi = (list(map(float, b)) for b in evaluator.bounds())
    creator.create("FitnessMin", base.Fitness, weights=(-1.0,))
    creator.create("Individual", list, fitness=creator.FitnessMin)
    tb = base.Toolbox()
    tb.register(
        "individual",
        lambda: creator.Individual(random.uniform(a, b) for a, b in zip(lo, hi, strict=True)),
    )
    tb.register("population", tools.initRepeat, list, tb.individual)
    tb.register("mate", tools.cxSimulatedBinaryBounded, eta=15.0, low=lo, up=hi)
    tb.register("mutate", tools.mutPolynomialBounded, eta=20.0, low=lo, up=hi, indpb=1 / 12)
    tb.register("select", tools.selTournament, tournsize=2)

    evaluations = 0

    def score(individuals: list[list[float]]) -> None:
        """Scores the individuals without a fitness, all in one batch."""
        nonlocal evaluations
        todo = [ind for ind in individuals if not ind.fitness.valid]
        if not todo:
            return
        cost, violation = evaluator.evaluate(np.array(todo, dtype=np.float64))
        evaluations += len(todo)
        for ind, f in zip(todo, np.nan_to_num(cost + PENALTY * violation, nan=WORST), strict=True):
            ind.fitness.values = (float(f),)

    pop = tb.population(n=a.pop)
    score(pop)
    hof = tools.HallOfFame(1)
    hof.update(pop)
    for _ in range(1, a.generations):
        offspring = algorithms.varAnd(tb.select(pop, len(pop)), tb, cxpb=0.9, mutpb=0.3)
        score(offspring)
        hof.update(offspring)
        pop = tools.selBest(pop, 2) + tools.selBest(offspring, len(pop) - 2)
    costs = cpgwalk.simulate(np.array(hof[0], dtype=np.float64)).costs
    print(
        f"DEAP GA: best J1 = {costs.j1:.3f}, violation = {costs.violation:.3g}, "
        f"distance = {costs.distance:.4f} m, {evaluations} evaluations"
    )


if __name__ == "__main__":
    main()
