"""`Evaluator`: batches in parallel in Rust, equal to per-genome `simulate`."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cpgwalk
from conftest import same_bits


def batch(n: int, seed: int = 3) -> np.ndarray:
    """n genomes drawn uniformly from the default search box."""
    lo, hi = cpgwalk.Evaluator().bounds()
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 12))


@pytest.mark.parametrize("threads", [1, 2])
def test_batch_equals_per_genome_simulate(quick, threads: int) -> None:
    genomes = batch(12)
    ev = cpgwalk.Evaluator(settings=quick, cost="j1", constraints=True, threads=threads)
    cost, violation = ev.evaluate(genomes)
    full = ev.costs(genomes)
    for i, g in enumerate(genomes):
        c = cpgwalk.simulate(g, quick).costs
        assert same_bits(cost[i], c.j1) and same_bits(violation[i], c.violation)
        for k in ("j1", "j2", "energy", "violation", "distance"):
            assert same_bits(full[k][i], getattr(c, k)), k


@pytest.mark.parametrize("kernel", ["scalar", "avx2-x4", "avx2-x16", "avx512-x8", "avx512-x32"])
def test_every_kernel_gives_the_same_bits(quick, kernel: str) -> None:
    genomes = batch(21, seed=7)
    genomes[4, 3] = 0.0  # an invalid row inside a batch
    auto = cpgwalk.Evaluator(settings=quick, threads=2)
    other = cpgwalk.Evaluator(settings=quick, threads=2, kernel=kernel)
    assert other.kernel == kernel and auto.kernel != "scalar"
    assert f'kernel="{kernel}"' in repr(other)
    a, b = auto.costs(genomes), other.costs(genomes)
    for k in ("j1", "j2", "energy", "violation", "distance"):
        assert same_bits(a[k], b[k]), k
    assert np.isnan(a["j1"][4]) and np.isfinite(np.delete(a["j1"], 4)).all()
    ea, eb = auto.evaluate(genomes), other.evaluate(genomes)
    assert same_bits(ea[0], eb[0]) and same_bits(ea[1], eb[1])


@pytest.mark.parametrize("kernel", ["avx2", "avx2-x8", "portable-x3", "sse9-x4", ""])
def test_unknown_kernels_are_refused(kernel: str) -> None:
    with pytest.raises(ValueError, match="kernel"):
        cpgwalk.Evaluator(kernel=kernel)


def test_cost_and_constraints_options(quick) -> None:
    genomes = batch(5)
    full = cpgwalk.Evaluator(settings=quick).costs(genomes)
    cost, violation = cpgwalk.Evaluator(settings=quick, cost="j2", constraints=False).evaluate(
        genomes
    )
    assert same_bits(cost, full["j2"]) and same_bits(violation, np.zeros(5))


def test_thread_count_does_not_change_results(quick) -> None:
    genomes = batch(9)
    a = cpgwalk.Evaluator(settings=quick, threads=1).evaluate(genomes)
    b = cpgwalk.Evaluator(settings=quick, threads=2).evaluate(genomes)
    assert same_bits(a[0], b[0]) and same_bits(a[1], b[1])


def test_unsimulable_rows_are_nan(quick) -> None:
    genomes = batch(3)
    genomes[1, 3] = 0.0  # hip.tau_m
    genomes[2, 0] = math.nan
    cost, violation = cpgwalk.Evaluator(settings=quick).evaluate(genomes)
    assert np.isfinite(cost[0]) and np.isnan(cost[1:]).all() and np.isnan(violation[1:]).all()


@pytest.mark.parametrize("shape", [(12,), (3, 11), (2, 3, 12)])
def test_wrong_shape(shape: tuple[int, ...]) -> None:
    with pytest.raises(ValueError, match=r"shape \(n, 12\)"):
        cpgwalk.Evaluator().evaluate(np.zeros(shape))


def test_empty_batch_and_lists(quick) -> None:
    cost, violation = cpgwalk.Evaluator().evaluate(np.zeros((0, 12)))
    assert cost.shape == violation.shape == (0,)
    g = cpgwalk.Genome.example().to_array().tolist()
    assert (
        cpgwalk.Evaluator(settings=quick).evaluate([g])[0][0] == cpgwalk.simulate(g, quick).costs.j1
    )


def test_bad_options() -> None:
    with pytest.raises(ValueError, match='cost = "j3" is not a cost'):
        cpgwalk.Evaluator(cost="j3")
    with pytest.raises(ValueError, match="threads = 0 is invalid"):
        cpgwalk.Evaluator(threads=0)


def test_config_json_rebuilds_the_same_evaluator(quick) -> None:
    ev = cpgwalk.Evaluator(settings=quick, cost="j2", constraints=False)
    again = cpgwalk.Evaluator.from_config_json(ev.config_json(), threads=2)
    assert (again.cost, again.constraints, again.settings, again.threads) == ("j2", False, quick, 2)
    genomes = batch(4)
    assert same_bits(ev.evaluate(genomes)[0], again.evaluate(genomes)[0])
    with pytest.raises(ValueError, match="configuration"):
        cpgwalk.Evaluator.from_config_json('{"cost": "j9"}')
