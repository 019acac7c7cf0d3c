"""The standard evolve job end to end: `cpgwalk evolve --pop 50 --threads 2 --generations 100`
against the same job in numba + DEAP with 2 processes (`deap_ga.py`), on this machine.

Reports the wall time of each (median of `--repeats` runs), cpgwalk's rollouts' share of its
threads' time (everything else — GA, I/O, logging, progress — is overhead), and the speed-up
of 2 threads over 1:

    python evolve_job.py --cpgwalk ../../target/release/cpgwalk --repeats 3
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def cpgwalk_job(binary: str, threads: int, seed: int) -> tuple[float, float]:
    """Wall time (s) and the rollouts' share of the threads' time (0..1)."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        done = subprocess.run(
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
                "--out",
                out,
            ],
            check=True,
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - start
    share = re.search(r"rollouts ([0-9.]+) %", done.stdout)
    return wall, float(share.group(1)) / 100 if share else float("nan")


def deap_job(seed: int, fastmath: bool = False) -> float:
    """The numba + DEAP job's wall time (s, its GA loop, after the pool's start and JIT);
    `fastmath` compiles the numba model with `fastmath=True` (its own numba cache)."""
    env = dict(os.environ)
    if fastmath:
        env["CPGWALK_NUMBA_FASTMATH"] = "1"
        env["NUMBA_CACHE_DIR"] = str(Path(tempfile.gettempdir()) / "cpgwalk-numba-fastmath")
    with tempfile.TemporaryDirectory() as out:
        path = Path(out) / "deap.json"
        subprocess.run(
            [
                sys.executable,
                str(HERE / "deap_ga.py"),
                "--seeds",
                "1",
                "--first-seed",
                str(seed),
                "--pop",
                "50",
                "--generations",
                "100",
                "--processes",
                "2",
                "--json",
                str(path),
            ],
            check=True,
            capture_output=True,
            text=True,
            env=env,
        )
        return float(json.loads(path.read_text())["runs"][0]["wall_s"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cpgwalk", default=str(HERE.parent.parent / "target/release/cpgwalk"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-deap", action="store_true", help="skip the numba + DEAP job")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()

    two = [cpgwalk_job(args.cpgwalk, 2, seed) for seed in range(args.repeats)]
    one = [cpgwalk_job(args.cpgwalk, 1, seed) for seed in range(args.repeats)]
    result: dict[str, float] = {
        "cpgwalk_2_threads_s": statistics.median(w for w, _ in two),
        "cpgwalk_1_thread_s": statistics.median(w for w, _ in one),
        "rollout_share_2_threads": statistics.median(s for _, s in two),
        "rollout_share_1_thread": statistics.median(s for _, s in one),
    }
    result["speedup_2_over_1"] = result["cpgwalk_1_thread_s"] / result["cpgwalk_2_threads_s"]
    if not args.no_deap:
        result["numba_deap_2_processes_s"] = statistics.median(
            deap_job(seed) for seed in range(args.repeats)
        )
        result["deap_over_cpgwalk"] = (
            result["numba_deap_2_processes_s"] / result["cpgwalk_2_threads_s"]
        )
    for k, v in result.items():
        print(f"{k:28} {v:.3f}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
