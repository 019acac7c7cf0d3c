"""Reproduce the seed paper's experiments and write a report (``docs/reproduction.md``).

The paper (*A Test Bench to Study Bioinspired Control for Robot Walking*, section 5) evolves
CPG gaits for one leg, 10 s at 1 ms, with populations of 20, 30 and 50, in three settings:

1. J1 without constraints (its Fig. 7);
2. J1 with ``theta2 > 0``, ``theta3 > 0`` (Figs. 8 and 9);
3. J2 with the constraints (Figs. 10 and 11), at the paper's ``w_E = 1``, and here also a
   sweep of the energy weight ``w_E``, whose units the paper does not give.

Beside the paper's GA, experiment 3 is also run the way ``cpgwalk evolve --cost j2`` runs it
by default: NSGA-II on J1 against the energy sum, one run per seed at the sweep's population,
whose front gives the lowest-J2 gait at ``w_E = 1`` and, read off the same fronts, at every
weight of the sweep.

Each experiment runs every population size with the seeds ``1..N``, 100 generations, on the
reference model (``Settings()``), one run after another, the GA's evaluations on 2 threads.
The report has, per experiment, the stick figure and displacement of the best gait, the GA's
convergence per population size and a table (mean ± standard deviation over seeds), and a
discussion of each claim of the paper whose sentences are chosen from the measured numbers.

Usage (the ``plot`` extra is needed)::

    python -m cpgwalk.reproduce --out docs              # the full run (about 12 min on 2 cores)
    python -m cpgwalk.reproduce --out /tmp/r --quick    # a smoke test: tiny runs, < 1 min
    python -m cpgwalk.reproduce --out docs --seeds 3 --sweep-seeds 2   # less time

It writes ``OUT/reproduction.md`` and, in ``OUT/reproduction/``, the figures (PNG), the
per-run numbers (``runs.csv``) and the best gait of each experiment (``*_best.json``, a gait
file for ``cpgwalk inspect`` or :func:`cpgwalk.load_gait`). Every number except the wall
times is the same bit for bit on every rerun.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from ._report import (
    TABLE_COLUMNS,
    claim_constraints,
    claim_energy,
    claim_population,
    claim_search,
    discussion,
    experiment_table,
    front_sections,
    sweep_table,
    write_csv,
    write_report,
)
from ._run import (
    EXP1,
    EXP2,
    EXP3,
    SWEEP,
    WALKING_STEPS,
    Experiment,
    FrontRun,
    Plan,
    Run,
    best_known,
    best_of,
    gap,
    run_fronts,
    run_one,
    run_plan,
    select,
    sweep_experiment,
)

__all__ = [
    "EXP1",
    "EXP2",
    "EXP3",
    "SWEEP",
    "TABLE_COLUMNS",
    "WALKING_STEPS",
    "Experiment",
    "FrontRun",
    "Plan",
    "Run",
    "best_known",
    "best_of",
    "claim_constraints",
    "claim_energy",
    "claim_population",
    "claim_search",
    "discussion",
    "experiment_table",
    "front_sections",
    "gap",
    "main",
    "run_fronts",
    "run_one",
    "run_plan",
    "select",
    "sweep_experiment",
    "sweep_table",
    "write_csv",
    "write_report",
]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m cpgwalk.reproduce",
        description="Run the seed paper's experiments and write OUT/reproduction.md.",
    )
    parser.add_argument(
        "--out", type=Path, required=True, help="directory for reproduction.md and reproduction/"
    )
    parser.add_argument("--seeds", type=int, default=5, help="seeds 1..N (default 5)")
    parser.add_argument(
        "--sweep-seeds",
        type=int,
        default=None,
        help="seeds 1..N for the w_E sweep (default: --seeds)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="tiny populations, 4 generations, one seed: tests the pipeline",
    )
    args = parser.parse_args(argv)
    if args.seeds < 1 or (args.sweep_seeds is not None and args.sweep_seeds < 1):
        parser.error("--seeds and --sweep-seeds need at least 1")
    plan = Plan.quick_plan() if args.quick else Plan.full(args.seeds, args.sweep_seeds)
    words = ["python -m cpgwalk.reproduce", *(sys.argv[1:] if argv is None else argv)]
    start = time.perf_counter()
    log = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    runs = run_plan(plan, log=log)
    fronts = run_fronts(plan, log=log)
    report = write_report(runs, plan, args.out, " ".join(words), start, fronts)
    print(report)
    return 0
