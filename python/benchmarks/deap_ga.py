"""A standard DEAP genetic algorithm on the gait problem (reference benchmark).

Problem: minimise J1 with theta2 > 0, theta3 > 0 (Deb's feasibility rules as a
penalty, see ``gait_problem.py``), real-coded genome in the default box, in
physical units (no log scaling: this is the "plain" GA).

Algorithm (DEAP's ``eaSimple``):
  * initial population uniform in the box;
  * tournament selection (size 3);
  * SBX crossover ``cxSimulatedBinaryBounded`` (eta 15) with probability 0.9
    per pair;
  * polynomial mutation ``mutPolynomialBounded`` (eta 20, per-gene probability
    1/12) applied to every offspring (mutpb 1.0), so each generation
    re-evaluates the whole offspring population;
  * no elitism; the best individual ever evaluated is kept in a hall of fame
    and reported.
``--generations G`` counts evaluated populations including the initial one, so
the budget is exactly ``pop * G`` evaluations (50 x 100 = 5000), run as
``eaSimple(ngen=G - 1)`` (with ``--mutpb`` < 1 some offspring are unchanged
clones that DEAP does not re-evaluate, so fewer evaluations are used; the count
is reported). Evaluation goes through ``multiprocessing.Pool(P).map``.
The operator settings can be changed with ``--cxpb --mutpb --indpb --cx-eta
--mut-eta --tournsize``.

Usage:
  python deap_ga.py --seeds 10 --pop 50 --generations 100 --processes 2 \
      --json results/deap_ga.json
"""

from __future__ import annotations

import argparse
import random
import time

import numpy as np
from deap import algorithms, base, creator, tools

import gait_problem as gp
import model_numba as m

LOW = list(m.BOX_LO)
UP = list(m.BOX_HI)

creator.create("FitnessMin", base.Fitness, weights=(-1.0,))
creator.create("Individual", list, fitness=creator.FitnessMin)


def _evaluate(ind):
    return (gp.fitness(ind),)


def _counting_map(pool, counter):
    def mapper(func, items):
        items = list(items)
        counter[0] += len(items)
        # chunksize 1 balances the two workers (one rollout is ~3 ms, IPC ~0.1 ms)
        return pool.map(func, items, chunksize=1) if pool is not None else list(map(func, items))

    return mapper


def make_toolbox(pool, counter, cx_eta=15.0, mut_eta=20.0, indpb=1.0 / 12, tournsize=3):
    tb = base.Toolbox()
    tb.register("attr", lambda: [random.uniform(lo, hi) for lo, hi in zip(LOW, UP, strict=True)])
    tb.register("individual", tools.initIterate, creator.Individual, tb.attr)
    tb.register("population", tools.initRepeat, list, tb.individual)
    tb.register("evaluate", _evaluate)
    tb.register("mate", tools.cxSimulatedBinaryBounded, eta=cx_eta, low=LOW, up=UP)
    tb.register("mutate", tools.mutPolynomialBounded, eta=mut_eta, low=LOW, up=UP, indpb=indpb)
    tb.register("select", tools.selTournament, tournsize=tournsize)
    tb.register("map", _counting_map(pool, counter))
    return tb


def run_seed(seed, pop_size, generations, pool, cxpb=0.9, mutpb=1.0, **ops):
    """One GA run; returns the per-seed record of the best individual.

    ``ops`` go to ``make_toolbox`` (cx_eta, mut_eta, indpb, tournsize).
    """
    random.seed(seed)
    np.random.seed(seed)
    counter = [0]
    tb = make_toolbox(pool, counter, **ops)
    hof = tools.HallOfFame(1)
    t0 = time.perf_counter()
    pop = tb.population(n=pop_size)
    algorithms.eaSimple(
        pop, tb, cxpb=cxpb, mutpb=mutpb, ngen=generations - 1, halloffame=hof, verbose=False
    )
    wall = time.perf_counter() - t0
    return gp.describe(hof[0], seed, wall, counter[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10, help="number of seeds (0..n-1)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--pop", type=int, default=50)
    ap.add_argument(
        "--generations", type=int, default=100, help="evaluated populations incl. the initial one"
    )
    ap.add_argument("--processes", type=int, default=2, help="0 = evaluate in-process")
    ap.add_argument("--cxpb", type=float, default=0.9)
    ap.add_argument("--mutpb", type=float, default=1.0)
    ap.add_argument("--indpb", type=float, default=1.0 / 12)
    ap.add_argument("--cx-eta", type=float, default=15.0)
    ap.add_argument("--mut-eta", type=float, default=20.0)
    ap.add_argument("--tournsize", type=int, default=3)
    ap.add_argument("--json", help="write the results here")
    a = ap.parse_args(argv)

    t0 = time.perf_counter()
    pool = gp.make_pool(a.processes) if a.processes > 0 else None
    startup = time.perf_counter() - t0
    print(f"pool of {a.processes} processes ready in {startup:.2f} s")
    runs = []
    try:
        for seed in range(a.first_seed, a.first_seed + a.seeds):
            r = run_seed(
                seed,
                a.pop,
                a.generations,
                pool,
                cxpb=a.cxpb,
                mutpb=a.mutpb,
                cx_eta=a.cx_eta,
                mut_eta=a.mut_eta,
                indpb=a.indpb,
                tournsize=a.tournsize,
            )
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
            script="deap_ga.py",
            pop=a.pop,
            generations=a.generations,
            processes=a.processes,
            cxpb=a.cxpb,
            mutpb=a.mutpb,
            cx_eta=a.cx_eta,
            mut_eta=a.mut_eta,
            indpb=a.indpb,
            tournsize=a.tournsize,
            elitism=False,
            constraints="Deb feasibility rules via penalty 1e9 + violation",
            pool_startup_s=startup,
        )
        gp.save_json(a.json, cfg, runs, summary)


if __name__ == "__main__":
    main()
