"""`evolve` and `Optimizer`: reproducible, equal to an ask/tell loop, to executors, to the CLI."""

from __future__ import annotations

import concurrent.futures
import json
import multiprocessing
import os
import subprocess
from typing import Any

import pytest

import cpgwalk
from conftest import cli_binary, cli_has, same_bits

DETERMINISTIC = [f for f in cpgwalk.STATS_FIELDS if f != "wall_time_s"]


def assert_same(a: cpgwalk.Result, b: cpgwalk.Result) -> None:
    assert a.best.genome == b.best.genome and a.best.costs == b.best.costs
    assert same_bits(a.population, b.population)
    assert same_bits(a.population_costs, b.population_costs)
    assert same_bits(a.population_violations, b.population_violations)
    for f in DETERMINISTIC:
        assert same_bits(a.history[f], b.history[f]), f
    assert (a.generations, a.evaluations, a.seed) == (b.generations, b.evaluations, b.seed)


@pytest.fixture(scope="module")
def reference() -> cpgwalk.Result:
    return cpgwalk.evolve(
        pop=12, generations=4, threads=2, seed=11, settings=cpgwalk.Settings(duration=2.0)
    )


def test_result_shape(reference: cpgwalk.Result) -> None:
    r = reference
    assert r.generations == 4 and r.stop_reason == "generations"
    assert r.evaluations == 12 + 3 * 10  # the GA keeps 2 elites unevaluated
    assert set(r.history) == set(cpgwalk.STATS_FIELDS)
    assert list(r.history["generation"]) == [0, 1, 2, 3]
    assert r.population.shape == (12, 12)
    assert r.best.costs is not None and r.best.settings.duration == 2.0
    best = r.best_individual
    assert (
        best.cost == pytest.approx(r.history["best_cost"][-1])
        or best.cost <= r.history["best_cost"].min()
    )
    assert r.best.costs.j1 == best.cost or not best.feasible
    prov = r.best.provenance
    assert prov is not None
    assert {
        k: prov[k]
        for k in ("seed", "generations", "evaluations", "cost", "constraints", "strategy")
    } == {
        "seed": 11,
        "generations": 4,
        "evaluations": 42,
        "cost": "j1",
        "constraints": True,
        "strategy": "ga",
    }


def test_reproducible_and_thread_independent(reference: cpgwalk.Result) -> None:
    again = cpgwalk.evolve(
        pop=12, generations=4, threads=1, seed=11, settings=cpgwalk.Settings(duration=2.0)
    )
    assert_same(reference, again)
    other = cpgwalk.evolve(
        pop=12, generations=4, threads=1, seed=12, settings=cpgwalk.Settings(duration=2.0)
    )
    assert not same_bits(other.population, reference.population)


def test_equals_an_ask_tell_loop(reference: cpgwalk.Result) -> None:
    opt = cpgwalk.Optimizer(pop=12, seed=11, settings=cpgwalk.Settings(duration=2.0))
    ev = opt.evaluator(threads=2)
    while opt.generation < 4:
        x = opt.ask()
        assert same_bits(opt.ask(), x)  # asking again gives the same batch
        opt.tell(*ev.evaluate(x))
    assert_same(reference, cpgwalk.Result.of(opt, "generations"))


def test_checkpoint_continues_exactly(reference: cpgwalk.Result) -> None:
    opt = cpgwalk.Optimizer(pop=12, seed=11, settings=cpgwalk.Settings(duration=2.0))
    opt.run(2, threads=2)
    text = opt.to_json()
    assert json.loads(text)["seed"] == 11
    resumed = cpgwalk.Optimizer.from_json(text)
    assert resumed.generation == 2
    resumed.run(4, threads=1)
    assert_same(reference, cpgwalk.Result.of(resumed, "generations"))
    with pytest.raises(cpgwalk.CheckpointError):
        cpgwalk.Optimizer.from_json('{"seed": 1}')


def test_callback_sees_every_generation_and_can_stop() -> None:
    seen: list[dict[str, Any]] = []
    r = cpgwalk.evolve(
        pop=8,
        generations=10,
        threads=1,
        seed=2,
        settings=cpgwalk.Settings(duration=1.0),
        callback=lambda s: seen.append(s) or len(seen) == 3,
    )
    assert r.stop_reason == "observer" and r.generations == 3
    assert [s["generation"] for s in seen] == [0, 1, 2]
    assert set(seen[0]) == set(cpgwalk.STATS_FIELDS)


def test_callback_errors_propagate() -> None:
    def boom(_: dict[str, Any]) -> None:
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        cpgwalk.evolve(
            pop=6, generations=3, threads=2, settings=cpgwalk.Settings(duration=1.0), callback=boom
        )


def test_cma_es() -> None:
    kw: dict[str, Any] = dict(
        pop=8, generations=3, seed=4, strategy="cma_es", settings=cpgwalk.Settings(duration=1.0)
    )
    a = cpgwalk.evolve(threads=2, **kw)
    b = cpgwalk.evolve(threads=1, executor=concurrent.futures.ThreadPoolExecutor(2), **kw)
    assert a.best.provenance and a.best.provenance["strategy"] == "cma_es"
    assert_same(a, b)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="population = 1 is too small"):
        cpgwalk.evolve(pop=1, generations=1)
    with pytest.raises(ValueError, match='strategy = "de" is not an optimiser'):
        cpgwalk.Optimizer(strategy="de")
    with pytest.raises(ValueError, match="generations = 0"):
        cpgwalk.evolve(generations=0)
    opt = cpgwalk.Optimizer(pop=4)
    with pytest.raises(cpgwalk.OptimizerStateError, match="call ask"):
        opt.tell([1.0, 2.0, 3.0, 4.0])
    opt.ask()
    with pytest.raises(ValueError, match="tell.. got 3 evaluations"):
        opt.tell([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="violations must have the shape"):
        opt.tell([1.0, 2.0, 3.0, 4.0], [0.0])


@pytest.mark.slow
def test_process_pool_executor_equals_in_process(reference: cpgwalk.Result) -> None:
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        r = cpgwalk.evolve(
            pop=12,
            generations=4,
            threads=3,
            seed=11,
            executor=pool,
            settings=cpgwalk.Settings(duration=2.0),
        )
    assert_same(reference, r)


@pytest.mark.slow
@pytest.mark.parametrize("processes", [False, True], ids=["threads", "processes"])
def test_dask_executor_equals_in_process(reference: cpgwalk.Result, processes: bool) -> None:
    """A LocalCluster of two workers, in this process (nothing pickled) or as two worker
    processes (every chunk and result pickled, each worker rebuilding the evaluator)."""
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=processes, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        r = cpgwalk.evolve(
            pop=12,
            generations=4,
            threads=2,
            seed=11,
            executor=client.get_executor(),
            settings=cpgwalk.Settings(duration=2.0),
        )
        if processes:
            # The chunks really ran in two other processes.
            pids = client.run(os.getpid)
            assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()
    assert_same(reference, r)


@pytest.mark.slow
def test_equals_the_cli(tmp_path) -> None:
    exe = cli_binary()
    if exe is None or not cli_has("evolve"):
        pytest.skip("the cpgwalk CLI binary with `evolve` is not built")
    out = tmp_path / "run"
    subprocess.run(
        [
            exe,
            "evolve",
            "--pop",
            "8",
            "--generations",
            "3",
            "--seed",
            "5",
            "--threads",
            "1",
            "--cost",
            "j2",
            "--out",
            out,
            "--quiet",
        ],
        check=True,
        timeout=600,
        capture_output=True,
    )
    cli = cpgwalk.load_gait(out / "best.json")
    py = cpgwalk.evolve(pop=8, generations=3, threads=2, seed=5, cost="j2")
    assert cli.genome == py.best.genome and cli.costs == py.best.costs
    # The CLI's checkpoint.json is an Optimizer checkpoint: resume it in Python.
    opt = cpgwalk.Optimizer.from_json((out / "checkpoint.json").read_text())
    assert opt.generation == 3 and same_bits(opt.population()[0], py.population)
