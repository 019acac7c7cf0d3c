"""cpgwalk.evolve on a Dask cluster: a SLURM or PBS cluster started with dask-jobqueue, a
scheduler already running somewhere (its address from the config), or a local cluster of
worker processes. The result is the in-process run's, bit for bit.

    python examples/dask_cluster.py --config cluster.toml [--dry-run]

``cluster.toml``::

    [cluster]
    kind = "slurm"            # "slurm" or "pbs" (dask-jobqueue), "address", or "local"
    # address = "tcp://10.1.2.3:8786"   # kind = "address": the running scheduler
    jobs = 4                  # slurm/pbs: batch jobs to submit, one worker each
    cores = 8                 # per job; each worker runs one evaluation thread per core
    memory = "4GB"            # per job
    walltime = "01:00:00"
    queue = "batch"           # partition (SLURM) or queue (PBS); optional
    account = "myproject"     # optional
    scheduler_host = "10.1.2.3"   # optional: the interface the scheduler listens on, one the
                                  # compute nodes reach (default: dask-jobqueue's choice)
    workers = 2               # kind = "local": worker processes

    [run]
    pop = 500
    generations = 100
    seed = 1
    strategy = "ga"           # or "cma_es", "nsga2"
    cost = "j1"
    duration = 10.0           # simulated seconds per rollout

``--dry-run`` prints the batch script dask-jobqueue would submit (slurm/pbs), or the local
cluster's address, and runs no evolution.
"""

from __future__ import annotations

import argparse
import contextlib
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cpgwalk

JOBQUEUE = {"slurm": "SLURMCluster", "pbs": "PBSCluster"}


@contextlib.contextmanager
def cluster_from(spec: dict[str, Any]) -> Iterator[tuple[Any, str]]:
    """The cluster ``spec`` describes (and a description), closed on exit; ``None`` for a
    scheduler that runs elsewhere (then the description is its address)."""
    kind = spec.get("kind", "local")
    if kind == "address":
        yield None, str(spec["address"])
    elif kind == "local":
        from distributed import LocalCluster

        with LocalCluster(
            n_workers=int(spec.get("workers", 2)),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        ) as cluster:
            yield cluster, f"local cluster at {cluster.scheduler_address}"
    elif kind in JOBQUEUE:
        import dask_jobqueue

        options: dict[str, Any] = {
            "cores": int(spec.get("cores", 1)),
            "processes": 1,  # one worker process per job: it runs `cores` threads
            "memory": str(spec.get("memory", "2GB")),
            "walltime": str(spec.get("walltime", "01:00:00")),
        }
        for key in ("queue", "account"):
            if key in spec:
                options[key] = str(spec[key])
        if "scheduler_host" in spec:
            options["scheduler_options"] = {"host": str(spec["scheduler_host"])}
        with getattr(dask_jobqueue, JOBQUEUE[kind])(**options) as cluster:
            yield cluster, cluster.job_script()
    else:
        raise SystemExit(f"cluster.kind = {kind!r}: use slurm, pbs, address or local")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", type=Path, required=True)
    p.add_argument("--dry-run", action="store_true")
    a = p.parse_args()
    config = tomllib.loads(a.config.read_text())
    spec, run = config.get("cluster", {}), config.get("run", {})
    with cluster_from(spec) as (cluster, description):
        if a.dry_run:
            print(description)
            return
        from distributed import Client

        if cluster is not None and spec.get("kind") in JOBQUEUE:
            cluster.scale(jobs=int(spec.get("jobs", 1)))
        with Client(cluster if cluster is not None else description) as client:
            if spec.get("kind") in JOBQUEUE:
                client.wait_for_workers(int(spec.get("jobs", 1)))
            workers = len(client.scheduler_info()["workers"])
            pop = int(run.get("pop", 500))
            result = cpgwalk.evolve(
                pop=pop,
                generations=int(run.get("generations", 100)),
                seed=int(run.get("seed", 1)),
                cost=str(run.get("cost", "j1")),
                strategy=run.get("strategy"),
                settings=cpgwalk.Settings(duration=float(run.get("duration", 10.0))),
                executor=client.get_executor(),
                threads=max(1, workers),  # one chunk of the generation per worker
            )
    c = result.best.costs
    assert c is not None
    print(
        f"dask cluster: {workers} worker(s), best J1 = {c.j1:.3f}, J2 = {c.j2:.3f}, "
        f"distance = {c.distance:.4f} m, {result.evaluations} evaluations"
    )


if __name__ == "__main__":
    main()
