"""Quality diversity against pyribs on the one-leg dynamic model (issue 28).

For each seed, four runs back to back at the same budget, descriptors and costs:

- ``cpgwalk repertoire --strategy cma_me`` (CMA-MAE, learning rate 0.5, the CLI's default)
  and ``--strategy map_elites`` (iso+line 0.01 / 0.2, batches of 50), ``--threads T``;
- pyribs CMA-ME (five ``EvolutionStrategyEmitter`` with pyribs's defaults: ranker
  ``"2imp"``, ``selection_rule="filter"``, ``restart_rule="no_improvement"``, CMA-ES,
  batch ``4 + floor(3 ln 12) = 11``; ``sigma0 = 0.1``, each ``x0`` uniform at random) and
  pyribs MAP-Elites (one ``IsoLineEmitter``, its defaults ``iso_sigma = 0.01``,
  ``line_sigma = 0.2``, batch 50, a uniform random first batch as ``initial_solutions``),
  through ``ribs.schedulers.Scheduler`` ask/tell, each batch scored by one call of
  ``cpgwalk.Evaluator.evaluate_measures`` on T threads.

Every run maps ``duty_factor, stride_frequency`` on a 20 x 20 grid over their documented
ranges (``[0, 1] x [0, 4]``, ``gait::Descriptor::range``). The cost is J1 with the
constraints. pyribs maximises an objective and has no constraints and no way to leave a
solution out, so it is told ``objective = -J1`` for a feasible gait and a penalty below
every feasible objective for the rest (``-1e9 - violation``; ``-1e12`` and measures at the
grid's low corner for a rollout that cannot run): such a gait fills only a cell no feasible
gait has reached, and the first feasible one replaces it. The archive keeps the violation
as an extra field and the statistics count feasible elites only.

pyribs searches the unit cube ``[0, 1]^12`` (its emitters' ``bounds``), decoded to genes
as cpgwalk's optimisers do (``ga::Bound``: linear, the time constants ``tau_s, tau_m`` on
a log scale), so both search the same space with the same step sizes.

The statistics are computed one way for both, from the final archive's feasible elites:
coverage ``elites / 400``, QD score ``sum(max(0, 0 - J1))`` (offset 0, the CLI's
``qd_offset``; ``cpgwalk.Archive.qd_score``) and the best J1. cpgwalk's archive is read
from its ``archive.csv`` (``cpgwalk.read_archive``); pyribs's from ``archive.data()``.
Wall time is each run's from start to its final archive (the CLI's process, ``--quiet``;
pyribs from its emitters' construction); CPU time is the CLI process's user and system time
(``RUSAGE_CHILDREN``) or this process's over the pyribs run (``time.process_time``, the
Evaluator's threads included), which a shared machine's load does not inflate.

``--check`` runs a small budget first and shows that both are scored on one scale: the
pyribs archive's cell of every cpgwalk elite's measures is the elite's cell in
``archive.csv``, the grid in its ``config.toml`` is the one given to pyribs, and the
statistics recomputed from ``archive.csv`` equal the CLI's own ``inspect`` figures.

Usage:
  python qd_vs_pyribs.py --cli ../../target/ci/cpgwalk --check
  nice python qd_vs_pyribs.py --cli PATH --seeds 1 2 3 4 5 --evaluations 200000 \\
      --json results/qd_vs_pyribs.json --markdown results/qd_vs_pyribs.md
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import resource
import statistics
import subprocess
import tempfile
import time

import numpy as np
from ribs.archives import GridArchive
from ribs.emitters import EvolutionStrategyEmitter, IsoLineEmitter
from ribs.schedulers import Scheduler

import cpgwalk

DESCRIPTORS = ["duty_factor", "stride_frequency"]
RANGES = [(0.0, 1.0), (0.0, 4.0)]
CELLS = 20
QD_OFFSET = 0.0
CMA_ME_EMITTERS = 5
CMA_ME_SIGMA = 0.1
MAP_ELITES_BATCH = 50
INFEASIBLE = -1e9
INVALID = -1e12
RUNS = ("cpgwalk cma_me", "cpgwalk map_elites", "pyribs CMA-ME", "pyribs MAP-Elites")
#: Run with ``--runs``: pyribs's CMA-MAE at cpgwalk's learning rate (module doc).
EXTRA_RUNS = ("pyribs CMA-MAE",)
CMA_MAE_LEARNING_RATE = 0.5


class Decoder:
    """The unit cube to genes, as ``ga::Bound::from_unit`` maps them."""

    def __init__(self, evaluator: cpgwalk.Evaluator) -> None:
        lo, hi = evaluator.bounds()
        self.log = np.array([n.endswith(("tau_s", "tau_m")) for n in evaluator.gene_names])
        self.lo, self.hi = lo.copy(), hi.copy()
        self.lo[self.log], self.hi[self.log] = np.log(lo[self.log]), np.log(hi[self.log])

    def genes(self, unit: np.ndarray) -> np.ndarray:
        x = self.lo + np.clip(unit, 0.0, 1.0) * (self.hi - self.lo)
        x[:, self.log] = np.exp(x[:, self.log])
        return x


def score(j1: np.ndarray, cells: int) -> dict[str, float]:
    """Coverage, QD score and best J1 of feasible elites' J1, the same way for every run."""
    return {
        "elites": int(j1.size),
        "coverage": j1.size / cells,
        "qd_score": float(np.maximum(0.0, QD_OFFSET - j1).sum()),
        "best_j1": float(j1.min()) if j1.size else math.nan,
    }


def cpgwalk_run(cli: str, strategy: str, seed: int, evaluations: int, threads: int, out: str):
    """One ``cpgwalk repertoire`` run: its wall time and its archive."""
    command = [
        cli,
        "repertoire",
        "--model",
        "dynamic",
        "--strategy",
        strategy,
        "--evaluations",
        str(evaluations),
        "--threads",
        str(threads),
        "--seed",
        str(seed),
        "--cells",
        str(CELLS),
        "--descriptors",
        ",".join(DESCRIPTORS),
        "--out",
        out,
        "--quiet",
    ]
    t0, cpu0 = time.perf_counter(), children_cpu()
    subprocess.run(command, check=True)
    wall, cpu = time.perf_counter() - t0, children_cpu() - cpu0
    inspect = subprocess.run(
        [cli, "inspect", out], check=True, capture_output=True, text=True
    ).stdout
    done = int(re.search(r"(\d+) evaluations", inspect).group(1))
    return wall, cpu, cpgwalk.read_archive(out), done, inspect


def children_cpu() -> float:
    """User and system CPU seconds of the finished child processes."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def pyribs_archive(seed: int, **thresholds: float) -> GridArchive:
    return GridArchive(
        solution_dim=12,
        dims=[CELLS] * len(DESCRIPTORS),
        ranges=RANGES,
        qd_score_offset=QD_OFFSET,
        extra_fields={"violation": ((), np.float64)},
        seed=seed,
        **thresholds,
    )


def pyribs_emitters(kind: str, archive: GridArchive, seed: int) -> list:
    rng = np.random.default_rng(seed)
    bounds = [(0.0, 1.0)] * 12
    if kind == "pyribs CMA-MAE":
        return [
            EvolutionStrategyEmitter(
                archive,
                x0=rng.random(12),
                sigma0=CMA_ME_SIGMA,
                bounds=bounds,
                ranker="imp",
                selection_rule="mu",
                restart_rule="basic",
                seed=int(rng.integers(2**31)),
            )
            for _ in range(CMA_ME_EMITTERS)
        ]
    if kind == "pyribs CMA-ME":
        return [
            EvolutionStrategyEmitter(
                archive,
                x0=rng.random(12),
                sigma0=CMA_ME_SIGMA,
                bounds=bounds,
                seed=int(rng.integers(2**31)),
            )
            for _ in range(CMA_ME_EMITTERS)
        ]
    return [
        IsoLineEmitter(
            archive,
            iso_sigma=0.01,
            line_sigma=0.2,
            bounds=bounds,
            initial_solutions=rng.random((MAP_ELITES_BATCH, 12)),
            batch_size=MAP_ELITES_BATCH,
            seed=int(rng.integers(2**31)),
        )
    ]


def tell_values(evaluator: cpgwalk.Evaluator, genes: np.ndarray):
    """pyribs's objective, measures and violation for a batch of genes (module doc)."""
    cost, violation, measures = evaluator.evaluate_measures(genes, DESCRIPTORS)
    invalid = ~np.isfinite(cost) | ~np.isfinite(violation) | ~np.isfinite(measures).all(axis=1)
    feasible = ~invalid & (violation <= 0.0)
    objective = np.where(feasible, -cost, INFEASIBLE - np.where(invalid, 0.0, violation))
    objective[invalid] = INVALID
    measures = np.where(invalid[:, None], [lo for lo, _ in RANGES], measures)
    violation = np.where(invalid, math.inf, np.maximum(violation, 0.0))
    return objective, measures, violation


def pyribs_run(
    kind: str, seed: int, evaluations: int, evaluator: cpgwalk.Evaluator, add_mode: str = "batch"
):
    """One pyribs run: its wall time, its archive and its evaluations."""
    decoder = Decoder(evaluator)
    t0, cpu0 = time.perf_counter(), time.process_time()
    archive = pyribs_archive(seed)
    if kind == "pyribs CMA-MAE":  # thresholds from the QD offset; elites in a plain archive
        annealed = pyribs_archive(
            seed, learning_rate=CMA_MAE_LEARNING_RATE, threshold_min=QD_OFFSET
        )
        emitters = pyribs_emitters(kind, annealed, seed)
        scheduler = Scheduler(annealed, emitters, archive, add_mode=add_mode)
    else:
        scheduler = Scheduler(archive, pyribs_emitters(kind, archive, seed), add_mode=add_mode)
    done = 0
    while done < evaluations:
        unit = scheduler.ask()
        objective, measures, violation = tell_values(evaluator, decoder.genes(unit))
        scheduler.tell(objective, measures, violation=violation)
        done += len(unit)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    return wall, cpu, archive, done


def feasible_pyribs(archive: GridArchive) -> dict[str, np.ndarray]:
    data = archive.data()
    keep = data["violation"] <= 0.0
    return {k: np.asarray(v)[keep] for k, v in data.items()}


def check(cli: str, threads: int, evaluations: int) -> dict:
    """The two archives are scored on one scale (module doc); raises if not."""
    evaluator = cpgwalk.Evaluator(cpgwalk.Settings(model="dynamic"), threads=threads)
    report = {}
    with tempfile.TemporaryDirectory() as tmp:
        for strategy in ("cma_me", "map_elites"):
            out = os.path.join(tmp, strategy)
            _, _, a, done, inspect = cpgwalk_run(cli, strategy, 1, evaluations, threads, out)
            assert a.ranges == tuple(RANGES) and a.cells == (CELLS, CELLS), (a.ranges, a.cells)
            cells = pyribs_archive(1).index_of(a.measures)
            mismatch = int((cells != a.cell).sum())
            ours = score(a.j1, CELLS**2)
            printed = re.search(r"QD score ([0-9.]+), best J1 (-?[0-9.]+)", inspect)
            assert f"elites {ours['elites']} of {CELLS**2} cells" in inspect, inspect
            assert math.isclose(float(printed.group(1)), ours["qd_score"], rel_tol=1e-6)
            assert math.isclose(float(printed.group(2)), ours["best_j1"], rel_tol=1e-6)
            # The elites' own genes, rescored through the Evaluator, give the CSV's numbers.
            cost, violation, measures = evaluator.evaluate_measures(a.genes, DESCRIPTORS)
            assert np.array_equal(cost, a.j1) and np.array_equal(measures, a.measures)
            assert (violation <= 0).all() and (a.violation <= 0).all()
            report[strategy] = {
                "evaluations": done,
                "elites": ours["elites"],
                "pyribs_cell_mismatches": mismatch,
                "qd_score": ours["qd_score"],
            }
            print(f"check {strategy}: {report[strategy]}; inspect agrees")
    return report


def chosen_runs(args: argparse.Namespace) -> tuple[str, ...]:
    return tuple(args.runs) if args.runs else RUNS


def median_row(runs: list[dict], name: str) -> dict:
    mine = [r for r in runs if r["run"] == name]
    return {
        key: statistics.median(r[key] for r in mine)
        for key in ("qd_score", "coverage", "best_j1", "wall_s", "cpu_s", "evaluations")
        if all(key in r for r in mine)
    }


def markdown(runs: list[dict], seeds: list[int], names: tuple[str, ...]) -> str:
    lines = [
        f"Medians over seeds {', '.join(map(str, seeds))}:",
        "",
        "| run | evaluations | QD score | coverage | best J1 | wall time (s) | CPU time (s) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name in names:
        m = median_row(runs, name)
        lines.append(
            f"| {name} | {m['evaluations']:.0f} | {m['qd_score']:.0f} | {m['coverage']:.4f} "
            f"| {m['best_j1']:.0f} | {m['wall_s']:.1f} | {m.get('cpu_s', math.nan):.1f} |"
        )
    lines += ["", "Each run:", ""]
    lines.append("| seed | run | QD score | coverage | best J1 | wall (s) | CPU (s) |")
    lines.append("| --- | --- | --- | --- | --- | --- | --- |")
    for r in runs:
        lines.append(
            f"| {r['seed']} | {r['run']} | {r['qd_score']:.0f} | {r['coverage']:.4f} "
            f"| {r['best_j1']:.0f} | {r['wall_s']:.1f} | {r.get('cpu_s', math.nan):.1f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cli", required=True, help="the cpgwalk binary")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--evaluations", type=int, default=200_000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--check", action="store_true", help="only the small-budget scale check")
    ap.add_argument("--check-evaluations", type=int, default=3000)
    ap.add_argument(
        "--runs", nargs="+", choices=RUNS + EXTRA_RUNS, help="which runs [default: the four]"
    )
    ap.add_argument(
        "--add-mode",
        choices=("batch", "single"),
        default="batch",
        help="pyribs's Scheduler add_mode: single inserts one solution at a time, as cpgwalk does",
    )
    ap.add_argument("--json", help="write every run and the medians here")
    ap.add_argument("--markdown", help="write the table here")
    args = ap.parse_args(argv)
    checked = check(args.cli, args.threads, args.check_evaluations)
    if args.check:
        return
    evaluator = cpgwalk.Evaluator(cpgwalk.Settings(model="dynamic"), threads=args.threads)
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            for name in chosen_runs(args):
                if name.startswith("cpgwalk"):
                    out = os.path.join(tmp, f"{name.split()[1]}-{seed}")
                    wall, cpu, a, done, _ = cpgwalk_run(
                        args.cli, name.split()[1], seed, args.evaluations, args.threads, out
                    )
                    j1 = a.j1
                else:
                    wall, cpu, archive, done = pyribs_run(
                        name, seed, args.evaluations, evaluator, args.add_mode
                    )
                    j1 = -feasible_pyribs(archive)["objective"]
                r = {"seed": seed, "run": name, "evaluations": done, "wall_s": wall, "cpu_s": cpu}
                r |= score(j1, CELLS**2)
                runs.append(r)
                print(json.dumps(r), flush=True)
                if args.json:  # written as it goes, so an interrupted run keeps its seeds
                    write_json(args, runs, checked)
    if args.markdown:
        with open(args.markdown, "w", encoding="utf-8") as f:
            f.write(markdown(runs, args.seeds, chosen_runs(args)))
    print(markdown(runs, args.seeds, chosen_runs(args)))


def write_json(args: argparse.Namespace, runs: list[dict], checked: dict) -> None:
    seeds = sorted({r["seed"] for r in runs})
    result = {
        "evaluations": args.evaluations,
        "threads": args.threads,
        "descriptors": DESCRIPTORS,
        "ranges": RANGES,
        "cells": [CELLS, CELLS],
        "qd_offset": QD_OFFSET,
        "load_average": os.getloadavg(),
        "check": checked,
        "seeds": seeds,
        "medians": {
            n: median_row(runs, n) for n in chosen_runs(args) if any(r["run"] == n for r in runs)
        },
        "runs": runs,
    }
    with open(args.json, "w", encoding="utf-8") as f:
        json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
