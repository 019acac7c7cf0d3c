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
    out = subprocess.run([sys.executable, str(EXAMPLES / script)], capture_output=True,
                         text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr
    last = out.stdout.strip().splitlines()[-1]
    assert re.fullmatch(re.escape(prefix) + LINE, last), last
    if evaluations is not None:
        assert last.endswith(f" {evaluations} evaluations")
    again = subprocess.run([sys.executable, str(EXAMPLES / script)], capture_output=True,
                           text=True, timeout=600, check=True)
    assert again.stdout.strip().splitlines()[-1] == last, "the example is not reproducible"


def test_bench_script_runs() -> None:
    bench = EXAMPLES.parent / "bench" / "bench_evaluator.py"
    out = subprocess.run([sys.executable, str(bench), "--n", "8", "--repeat", "1"],
                         capture_output=True, text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr
    assert re.search(r"^cpgwalk Evaluator: \d+ genomes/s", out.stdout, flags=re.M), out.stdout
