"""cpgwalk.evolve on a Dask LocalCluster of worker *processes*: population 500 x 100
generations (the GA, J1, 10 s rollouts), with 1 and 2 worker processes of one thread each,
beside the in-process run on 1 and 2 threads. Every run must give the in-process bits.

    python dask_scaling.py --repeats 3 --json results/dask_scaling.json

Efficiency with 2 workers = T(1 worker) / (2 x T(2 workers)).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

import cpgwalk

POP, GENERATIONS = 500, 100


def same(a: cpgwalk.Result, b: cpgwalk.Result) -> bool:
    x, y = np.ascontiguousarray(a.population), np.ascontiguousarray(b.population)
    return a.best.genome == b.best.genome and bool(
        np.array_equal(x.view(np.uint64), y.view(np.uint64))
    )


def timed(**kw: Any) -> tuple[float, cpgwalk.Result]:
    start = time.perf_counter()
    r = cpgwalk.evolve(pop=POP, generations=GENERATIONS, seed=1, **kw)
    return time.perf_counter() - start, r


def main() -> None:
    from distributed import Client, LocalCluster

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--json", type=Path)
    a = p.parse_args()

    rows: dict[str, list[float]] = {}
    reference: cpgwalk.Result | None = None
    identical = True
    for threads in (1, 2):
        for _ in range(a.repeats):
            t, r = timed(threads=threads)
            rows.setdefault(f"in-process, {threads} thread(s)", []).append(t)
            reference = reference or r
            identical &= same(reference, r)
    assert reference is not None
    for workers in (1, 2):
        with (
            LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            # Warm the workers (import, evaluator) outside the timing.
            cpgwalk.evolve(
                pop=8,
                generations=1,
                executor=client.get_executor(),
                settings=cpgwalk.Settings(duration=1.0),
            )
            for _ in range(a.repeats):
                t, r = timed(threads=workers, executor=client.get_executor())
                rows.setdefault(f"dask, {workers} worker process(es)", []).append(t)
                identical &= same(reference, r)
    medians = {k: statistics.median(v) for k, v in rows.items()}
    for k, v in rows.items():
        print(f"{k:34s} median {medians[k]:7.2f} s  ({', '.join(f'{x:.2f}' for x in v)})")
    eff_dask = medians["dask, 1 worker process(es)"] / (2 * medians["dask, 2 worker process(es)"])
    eff_threads = medians["in-process, 1 thread(s)"] / (2 * medians["in-process, 2 thread(s)"])
    overhead = medians["dask, 1 worker process(es)"] / medians["in-process, 1 thread(s)"]
    print(
        f"efficiency at 2 workers: dask {eff_dask:.2f}, in-process threads {eff_threads:.2f}; "
        f"dask 1 worker / in-process 1 thread: {overhead:.2f}x; identical bits: {identical}"
    )
    if a.json:
        a.json.write_text(
            json.dumps(
                {
                    "population": POP,
                    "generations": GENERATIONS,
                    "runs_s": rows,
                    "median_s": medians,
                    "efficiency_dask_2_workers": eff_dask,
                    "efficiency_threads_2": eff_threads,
                    "dask_1_worker_over_in_process": overhead,
                    "identical": identical,
                    "load_average": os.getloadavg(),
                },
                indent=1,
            )
            + "\n"
        )


if __name__ == "__main__":
    main()
