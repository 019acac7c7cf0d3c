"""The examples run (pymoo, pycma, DEAP driving cpgwalk's Evaluator) and end with their line."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
LINE = r"best J1 = -?\d+\.\d{3}, violation = \S+, distance = -?\d+\.\d{4} m, \d+ evaluations"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("script", "library", "prefix", "evaluations"),
    [
        ("pymoo_ga.py", "pymoo", "pymoo GA: ", 100),
        ("pycma_es.py", "cma", "pycma CMA-ES: ", 72),
        ("deap_ga.py", "deap", "DEAP GA: ", None),
    ],
)
def test_example(script: str, library: str, prefix: str, evaluations: int | None) -> None:
    if importlib.util.find_spec(library) is None:
        pytest.skip(f"{library} is not installed")
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    last = out.stdout.strip().splitlines()[-1]
    assert re.fullmatch(re.escape(prefix) + LINE, last), last
    if evaluations is not None:
        assert last.endswith(f" {evaluations} evaluations")
    again = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    )
    assert again.stdout.strip().splitlines()[-1] == last, "the example is not reproducible"


def test_bench_script_runs() -> None:
    bench = EXAMPLES.parent / "benchmarks" / "bench_evaluator.py"
    out = subprocess.run(
        [sys.executable, str(bench), "--n", "8", "--repeat", "1"],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert re.search(r"^cpgwalk Evaluator: \d+ genomes/s", out.stdout, flags=re.M), out.stdout


@pytest.mark.slow
def test_dask_cluster_example(tmp_path: Path) -> None:
    """The cluster example on a local cluster of worker processes, and the batch scripts it
    would submit through dask-jobqueue."""
    if importlib.util.find_spec("distributed") is None:
        pytest.skip("distributed is not installed")
    script = EXAMPLES / "dask_cluster.py"
    config = tmp_path / "local.toml"
    config.write_text(
        '[cluster]\nkind = "local"\nworkers = 2\n'
        "[run]\npop = 12\ngenerations = 3\nseed = 2\nduration = 1.0\n"
    )
    out = subprocess.run(
        [sys.executable, str(script), "--config", str(config)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    last = out.stdout.strip().splitlines()[-1]
    assert re.fullmatch(
        r"dask cluster: 2 worker\(s\), best J1 = \S+, J2 = \S+, "
        r"distance = \S+ m, 32 evaluations",
        last,
    ), last
    import cpgwalk

    r = cpgwalk.evolve(pop=12, generations=3, seed=2, settings=cpgwalk.Settings(duration=1.0))
    assert r.best.costs is not None and f"best J1 = {r.best.costs.j1:.3f}," in last
    if importlib.util.find_spec("dask_jobqueue") is None:
        return
    for kind, directive in [("slurm", "#SBATCH"), ("pbs", "#PBS")]:
        config.write_text(
            f'[cluster]\nkind = "{kind}"\ncores = 4\nmemory = "2GB"\n'
            'queue = "batch"\nscheduler_host = "127.0.0.1"\n'
        )
        out = subprocess.run(
            [sys.executable, str(script), "--config", str(config), "--dry-run"],
            capture_output=True,
            text=True,
            timeout=600,
            check=False,
        )
        assert out.returncode == 0, out.stderr
        assert directive in out.stdout and "distributed.cli.dask_worker" in out.stdout, out.stdout
