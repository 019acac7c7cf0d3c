"""Speed, side by side in one invocation: the standard evolve job
`cpgwalk evolve --pop 50 --threads 2 --generations 100` on the batched SIMD path and on the
scalar path, the same job in numba + DEAP with 2 processes, and how the batched path scales
(1 thread, pop 500, 60 s rollouts).

For every cpgwalk job it reports the wall time of the process (median of `--repeats`), the
kernel, and from cpgwalk's own summary the rollouts' thread time per rollout and per simulated
second. The numba model's time per 10 s rollout (one thread, after JIT warm-up) is measured
here too. Run from `python/benchmarks`:

    python speed.py --cpgwalk ../../target/release/cpgwalk --json results/speed.json
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from evolve_job import deap_job

HERE = Path(__file__).resolve().parent


def cpgwalk_job(
    binary: str,
    *,
    kernel: str,
    threads: int = 2,
    pop: int = 50,
    duration: float = 10.0,
    seed: int = 0,
) -> dict[str, float | str]:
    """One `cpgwalk evolve` run of 100 generations: wall time and its summary's figures."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [
            binary,
            "evolve",
            "--pop",
            str(pop),
            "--generations",
            "100",
            "--threads",
            str(threads),
            "--seed",
            str(seed),
            "--kernel",
            kernel,
            "--out",
            str(Path(out) / "run"),
        ]
        if duration != 10.0:
            config = Path(out) / "config.toml"
            config.write_text(f"[settings]\nduration = {duration}\n")
            cmd += ["--config", str(config)]
        start = time.perf_counter()
        done = subprocess.run(cmd, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - start
    speed = re.search(
        r"speed: (\d+) evaluations in ([0-9.]+) s .*kernel ([\w-]+)\); rollouts ([0-9.]+) % "
        r"of the threads' time, ([0-9.]+) ms of thread time each",
        done.stdout,
    )
    if speed is None:
        raise RuntimeError(f"no speed line in cpgwalk's output:\n{done.stdout}")
    ms_each = float(speed.group(5))
    return {
        "wall_s": wall,
        "evaluations": int(speed.group(1)),
        "kernel": speed.group(3),
        "rollout_share": float(speed.group(4)) / 100,
        "ms_per_rollout": ms_each,
        "us_per_rollout_second": 1e3 * ms_each / duration,
        "threads": threads,
        "pop": pop,
        "duration_s": duration,
    }


def median_job(repeats: int, binary: str, **kw) -> dict[str, float | str]:
    """The run with the median wall time of `repeats` (seeds 0, 1, ...)."""
    runs = sorted(
        (cpgwalk_job(binary, seed=s, **kw) for s in range(repeats)), key=lambda r: r["wall_s"]
    )
    return runs[len(runs) // 2]


def numba_ms_per_rollout(genomes: int = 200) -> float:
    """The numba model's time per 10 s rollout, one thread, after JIT warm-up (best of 3)."""
    import numpy as np

    import model_numba as m

    rng = np.random.default_rng(0)
    batch = m.BOX_LO + rng.random((genomes, 12)) * (m.BOX_HI - m.BOX_LO)
    m.rollout_costs(batch[0])
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for g in batch:
            m.rollout_costs(g)
        best = min(best, time.perf_counter() - t0)
    return best / genomes * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cpgwalk", default=str(HERE.parent.parent / "target/release/cpgwalk"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-numba", action="store_true", help="skip numba and DEAP")
    ap.add_argument("--no-scaling", action="store_true", help="skip pop 500 and 60 s")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    r = args.repeats

    jobs: dict[str, dict[str, float | str]] = {
        "batched_2_threads": median_job(r, args.cpgwalk, kernel="auto"),
        "scalar_2_threads": median_job(r, args.cpgwalk, kernel="scalar"),
        "batched_1_thread": median_job(r, args.cpgwalk, kernel="auto", threads=1),
    }
    if not args.no_scaling:
        jobs["batched_pop500"] = median_job(1, args.cpgwalk, kernel="auto", pop=500)
        jobs["batched_60s_rollouts"] = median_job(1, args.cpgwalk, kernel="auto", duration=60.0)
    result: dict[str, object] = {"jobs": jobs}
    batched = float(jobs["batched_2_threads"]["wall_s"])
    ratios = {
        "scalar_over_batched": float(jobs["scalar_2_threads"]["wall_s"]) / batched,
        "batched_1_over_2_threads": float(jobs["batched_1_thread"]["wall_s"]) / batched,
        "batched_ms_per_rollout_over_0.3": float(jobs["batched_2_threads"]["ms_per_rollout"]) / 0.3,
    }
    if not args.no_numba:
        deap = statistics.median(deap_job(seed) for seed in range(r))
        fast = statistics.median(deap_job(seed, fastmath=True) for seed in range(r))
        result["numba_deap_2_processes_s"] = deap
        result["numba_fastmath_deap_2_processes_s"] = fast
        result["numba_ms_per_rollout_1_thread"] = numba_ms_per_rollout()
        ratios["numba_deap_over_batched"] = deap / batched
        ratios["numba_fastmath_deap_over_batched"] = fast / batched
    result["ratios"] = ratios
    result["env"] = {
        "machine": platform.machine(),
        "processor": platform.processor(),
        "timestamp": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }

    print(
        f"{'job':24} {'kernel':12} {'wall s':>8} {'evals':>7} {'ms/rollout':>10} "
        f"{'us/sim s':>9} {'rollouts %':>10}"
    )
    for name, j in jobs.items():
        print(
            f"{name:24} {j['kernel']:12} {j['wall_s']:8.3f} {j['evaluations']:7d} "
            f"{j['ms_per_rollout']:10.3f} {j['us_per_rollout_second']:9.1f} "
            f"{100 * float(j['rollout_share']):10.1f}"
        )
    for k in (
        "numba_deap_2_processes_s",
        "numba_fastmath_deap_2_processes_s",
        "numba_ms_per_rollout_1_thread",
    ):
        if k in result:
            print(f"{k:36} {result[k]:.3f}")
    for k, v in ratios.items():
        print(f"{k:36} {v:.2f}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
