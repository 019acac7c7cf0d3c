"""Distance against energy on the gait, at the standard budget (population 50, 100
generations, constraints on), seeds 0..N-1, in one run:

1. The hypervolume of the feasible front in (J1, energy) against the reference point
   (0, 10 000): `cpgwalk evolve --strategy nsga2` (its pareto.csv) beside pymoo's NSGA-II with
   its defaults (SBX eta 15, polynomial mutation eta 20; population 50 x 100 generations, and
   also its default population 100 x 50 generations) on the same problem, scored by
   cpgwalk's Evaluator. pymoo's front is taken two ways: its result (the final population's
   non-dominated feasible members) and, more generously, every feasible non-dominated gait
   it evaluated (the archive our pareto.csv is).
2. Whether J2 (w_E = 1) walks: `cpgwalk evolve --cost j2 --seed S` (the default, NSGA-II's
   lowest-J2 front member) beside the other searches for J2 (the GA and CMA-ES on J2,
   NSGA-II with the literature operators); a seed walks when best.json has distance > 0.1 m
   and J2 < 1 000.

    python pareto_quality.py --cpgwalk ../../target/release/cpgwalk --seeds 5 \\
        --json results/pareto_quality.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

import cpgwalk

REFERENCE = (0.0, 10_000.0)
POP, GENERATIONS = 50, 100
WORST = 1e12

LITERATURE_NSGA2 = """[strategy]
kind = "nsga2"
population = 50
reference_point = [0.0, 10000.0]
"""


def hypervolume(points: np.ndarray) -> float:
    """The 2-D hypervolume of `points` (n, 2) against REFERENCE (minimisation)."""
    inside = points[(points[:, 0] < REFERENCE[0]) & (points[:, 1] < REFERENCE[1])]
    area, ceiling = 0.0, REFERENCE[1]
    for a, b in sorted(map(tuple, inside)):
        if b < ceiling:
            area += (REFERENCE[0] - a) * (ceiling - b)
            ceiling = b
    return area


def non_dominated(points: np.ndarray) -> np.ndarray:
    """The non-dominated rows of `points` (n, 2)."""
    order = np.lexsort((points[:, 1], points[:, 0]))
    keep, best = [], np.inf
    for i in order:
        if points[i, 1] < best:
            keep.append(i)
            best = points[i, 1]
    return points[keep]


def cpgwalk_run(
    binary: str, seed: int, extra: list[str], config: str | None = None
) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as out:
        args = [
            binary,
            "evolve",
            "--pop",
            str(POP),
            "--generations",
            str(GENERATIONS),
            "--threads",
            "2",
            "--seed",
            str(seed),
            "--out",
            out,
            "--quiet",
            *extra,
        ]
        if config is not None:
            path = Path(out) / "extra.toml"
            path.write_text(config)
            args += ["--config", str(path)]
        start = time.perf_counter()
        subprocess.run(args, check=True)
        wall = time.perf_counter() - start
        best = json.loads((Path(out) / "best.json").read_text())
        pareto = Path(out) / "pareto.csv"
        front = cpgwalk.read_pareto(pareto) if pareto.exists() else None
    costs = best["costs"]
    row: dict[str, Any] = {
        "seed": seed,
        "j1": costs["j1"],
        "j2": costs["j2"],
        "energy": costs["energy"],
        "distance": costs["distance"],
        "violation": costs["violation"],
        "strategy": best["provenance"]["strategy"],
        "evaluations": best["provenance"]["evaluations"],
        "wall_s": wall,
    }
    row["walks"] = costs["distance"] > 0.1 and costs["j2"] < 1000.0 and costs["violation"] <= 0.0
    if front is not None:
        row["front_size"] = len(front)
        row["hypervolume"] = hypervolume(np.column_stack([front.j1, front.energy]))
        row["front_best_j1"] = float(front.j1.min()) if len(front) else None
    return row


def pymoo_run(seed: int, pop: int = POP) -> dict[str, Any]:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.config import Config
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    Config.warnings["not_compiled"] = False
    evaluator = cpgwalk.Evaluator(cost="j1", constraints=True, threads=2)
    archive: list[np.ndarray] = []

    class Gait(Problem):  # type: ignore[misc]
        def __init__(self) -> None:
            lo, hi = evaluator.bounds()
            super().__init__(n_var=12, n_obj=2, n_ieq_constr=1, xl=lo, xu=hi)

        def _evaluate(self, x: np.ndarray, out: dict[str, Any], *a: Any, **k: Any) -> None:
            c = evaluator.costs(x)
            f = np.column_stack([c["j1"], c["energy"]])
            g = c["violation"]
            feasible = np.isfinite(f).all(axis=1) & (g <= 0)
            archive.append(f[feasible])
            out["F"] = np.nan_to_num(f, nan=WORST)
            out["G"] = np.nan_to_num(g, nan=WORST)

    start = time.perf_counter()
    generations = POP * GENERATIONS // pop  # the same 5 000 evaluations
    res = minimize(Gait(), NSGA2(pop_size=pop), ("n_gen", generations), seed=seed, verbose=False)
    wall = time.perf_counter() - start
    result_front = np.empty((0, 2))
    if res.F is not None and res.G is not None:
        f = np.atleast_2d(res.F)
        g = np.atleast_1d(np.asarray(res.G).reshape(len(f), -1).max(axis=1))
        result_front = non_dominated(f[g <= 0]) if (g <= 0).any() else result_front
    every = non_dominated(np.concatenate(archive)) if archive else np.empty((0, 2))
    lowest_j2 = float((every[:, 0] + every[:, 1]).min()) if len(every) else None
    return {
        "seed": seed,
        "evaluations": int(res.algorithm.evaluator.n_eval),
        "wall_s": wall,
        "hypervolume_result": hypervolume(result_front),
        "result_front_size": len(result_front),
        "hypervolume_archive": hypervolume(every),
        "archive_front_size": len(every),
        "best_j1": float(every[:, 0].min()) if len(every) else None,
        "lowest_j2": lowest_j2,
    }


def summary(values: list[float]) -> dict[str, float]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cpgwalk", required=True, help="the cpgwalk binary")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--json", type=Path)
    a = p.parse_args()
    seeds = list(range(a.seeds))

    ours = [cpgwalk_run(a.cpgwalk, s, ["--strategy", "nsga2"]) for s in seeds]
    literature = [cpgwalk_run(a.cpgwalk, s, [], LITERATURE_NSGA2) for s in seeds]
    pymoo = [pymoo_run(s) for s in seeds]
    pymoo_100 = [pymoo_run(s, pop=100) for s in seeds]
    hv = {
        "cpgwalk nsga2 (gait defaults)": [r["hypervolume"] for r in ours],
        "cpgwalk nsga2 (eta 15/20, 1/n)": [r["hypervolume"] for r in literature],
        "pymoo NSGA2 defaults, result": [r["hypervolume_result"] for r in pymoo],
        "pymoo NSGA2 defaults, every evaluation": [r["hypervolume_archive"] for r in pymoo],
        "pymoo NSGA2 pop 100 x 50, result": [r["hypervolume_result"] for r in pymoo_100],
    }
    print(
        f"hypervolume of the feasible front in (J1, energy) vs {REFERENCE}, "
        f"pop {POP} x {GENERATIONS} generations, seeds {seeds}"
    )
    for name, values in hv.items():
        s = summary(values)
        print(
            f"  {name:42s} median {s['median']:.3e}  min {s['min']:.3e}  max {s['max']:.3e}  "
            + " ".join(f"{v:.3e}" for v in values)
        )
    ratio = statistics.median(hv["cpgwalk nsga2 (gait defaults)"]) / max(
        statistics.median(hv["pymoo NSGA2 defaults, result"]), 1e-300
    )
    ratio_archive = statistics.median(hv["cpgwalk nsga2 (gait defaults)"]) / max(
        statistics.median(hv["pymoo NSGA2 defaults, every evaluation"]), 1e-300
    )
    print(f"  ours / pymoo median: {ratio:.2f}x (result), {ratio_archive:.2f}x (every evaluation)")

    j2 = {
        "cpgwalk evolve --cost j2 (default: nsga2)": [
            cpgwalk_run(a.cpgwalk, s, ["--cost", "j2"]) for s in seeds
        ],
        "--cost j2 --strategy ga": [
            cpgwalk_run(a.cpgwalk, s, ["--cost", "j2", "--strategy", "ga"]) for s in seeds
        ],
        "--cost j2 --strategy cma-es": [
            cpgwalk_run(a.cpgwalk, s, ["--cost", "j2", "--strategy", "cma-es"]) for s in seeds
        ],
        "--cost j2, nsga2 eta 15/20, 1/n": [
            cpgwalk_run(a.cpgwalk, s, ["--cost", "j2"], LITERATURE_NSGA2) for s in seeds
        ],
    }
    print("\nJ2 at w_E = 1: best.json per seed (walks: distance > 0.1 m and J2 < 1000)")
    for name, runs in j2.items():
        walks = sum(r["walks"] for r in runs)
        print(
            f"  {name:42s} walks {walks}/{len(runs)}  J2 "
            + " ".join(f"{r['j2']:.1f}" for r in runs)
            + "  distance "
            + " ".join(f"{r['distance']:.3f}" for r in runs)
        )
    if a.json:
        a.json.write_text(
            json.dumps(
                {
                    "budget": {"population": POP, "generations": GENERATIONS},
                    "reference": REFERENCE,
                    "seeds": seeds,
                    "cpgwalk_nsga2": ours,
                    "cpgwalk_nsga2_literature": literature,
                    "pymoo_nsga2": pymoo,
                    "pymoo_nsga2_pop100": pymoo_100,
                    "hypervolume": {k: summary(v) for k, v in hv.items()},
                    "ratio_median_result": ratio,
                    "ratio_median_every_evaluation": ratio_archive,
                    "j2": j2,
                },
                indent=1,
            )
            + "\n"
        )


if __name__ == "__main__":
    main()
