"""Search quality on the gait problem: cpgwalk's GA and CMA-ES against DEAP and pycma.

J1 with the constraints, the standard budget (population 50, 100 generations), seeds 0..N-1.
Runs the `cpgwalk` binary for our two strategies and reads the DEAP and pycma results that
`deap_ga.py` and `pycma_run.py` saved (results/*.json), then prints one table:

    python search_quality.py --cpgwalk ../../target/release/cpgwalk --seeds 10 \
        --json results/search_quality.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def run_cpgwalk(binary: str, strategy: str, seed: int, threads: int) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run(
            [
                binary,
                "evolve",
                "--pop",
                "50",
                "--generations",
                "100",
                "--threads",
                str(threads),
                "--seed",
                str(seed),
                "--strategy",
                strategy,
                "--out",
                out,
                "--quiet",
            ],
            check=True,
        )
        wall = time.perf_counter() - start
        best = json.loads((Path(out) / "best.json").read_text())
    costs = best["costs"]
    return {
        "seed": seed,
        "best_J1": costs["j1"],
        "distance": costs["distance"],
        "violation": costs["violation"],
        "evaluations": best["provenance"]["evaluations"],
        "wall_s": wall,
    }


def summary(values: list[float]) -> dict[str, float]:
    q = statistics.quantiles(values, n=4) if len(values) > 1 else [values[0]] * 3
    return {
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
        "q1": q[0],
        "q3": q[2],
    }


def row(name: str, runs: list[dict[str, float]]) -> dict[str, object]:
    return {
        "optimizer": name,
        "runs": len(runs),
        "best_J1": summary([r["best_J1"] for r in runs]),
        "distance": summary([r["distance"] for r in runs]),
        "feasible": sum(1 for r in runs if r["violation"] == 0.0),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cpgwalk", default=str(HERE.parent.parent / "target/release/cpgwalk"))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()

    rows = []
    for strategy, name in [
        ("ga", "cpgwalk GA (defaults)"),
        ("cma-es", "cpgwalk CMA-ES (defaults)"),
    ]:
        runs = [run_cpgwalk(args.cpgwalk, strategy, s, args.threads) for s in range(args.seeds)]
        rows.append(row(name, runs) | {"per_seed": runs})
    for file, name in [
        ("deap_ga.json", "DEAP GA (SBX + polynomial + tournament)"),
        ("pycma.json", "pycma (popsize 11)"),
        ("pycma_pop50.json", "pycma (popsize 50)"),
    ]:
        path = HERE / "results" / file
        if path.exists():
            rows.append(row(name, json.loads(path.read_text())["runs"]))

    print(
        f"{'optimizer':42} {'median J1':>10} {'J1 q1..q3':>20} {'min..max':>20} "
        f"{'median m':>9} feasible"
    )
    for r in rows:
        j = r["best_J1"]
        d = r["distance"]
        assert isinstance(j, dict) and isinstance(d, dict)
        print(
            f"{r['optimizer']:42} {j['median']:10.1f} {j['q1']:9.1f}..{j['q3']:<9.1f} "
            f"{j['min']:9.1f}..{j['max']:<9.1f} {d['median']:9.3f} {r['feasible']}/{r['runs']}"
        )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
