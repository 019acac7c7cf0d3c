"""NSGA-II from Python: the front, its lowest-J2 gait, ask/tell with energies, checkpoints,
executors, `read_pareto` against the CLI's `pareto.csv`, and `plot.pareto`."""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import subprocess
from typing import Any

import numpy as np
import pytest

import cpgwalk
from conftest import REPO, cli_binary, cli_has, same_bits
from test_evolve import assert_same

SHORT = cpgwalk.Settings(duration=2.0)


def assert_same_front(a: cpgwalk.Result, b: cpgwalk.Result) -> None:
    assert a.front is not None and b.front is not None
    for field in ("genes", "j1", "energy", "distance", "violation"):
        assert same_bits(getattr(a.front, field), getattr(b.front, field)), field


@pytest.fixture(scope="module")
def nsga2() -> cpgwalk.Result:
    return cpgwalk.evolve(
        pop=12, generations=5, threads=2, seed=5, strategy="nsga2", settings=SHORT
    )


def test_front_and_best(nsga2: cpgwalk.Result) -> None:
    front = nsga2.front
    assert front is not None and len(front) >= 1
    assert front.genes.shape == (len(front), 12)
    assert np.all(np.diff(front.j1) >= 0) and np.all(np.diff(front.energy) <= 0)
    assert np.all(front.violation <= 0) and np.all(np.isfinite(front.distance))
    # best: the front's lowest J2 at the settings' energy weight (1), simulated again.
    i = front.best_index(1.0)
    assert nsga2.best.genome == cpgwalk.Genome.from_array(front.genes[i])
    costs = nsga2.best.costs
    assert costs is not None
    assert (costs.j1, costs.energy, costs.distance) == (
        front.j1[i],
        front.energy[i],
        front.distance[i],
    )
    assert nsga2.best.provenance is not None and nsga2.best.provenance["strategy"] == "nsga2"
    h = nsga2.history
    assert h["front_size"][-1] == len(front)
    assert h["hypervolume"][-1] == pytest.approx(front.hypervolume(), rel=1e-12)
    assert np.all(np.diff(h["hypervolume"]) >= 0)
    # The other optimisers have no front and NaN in its statistics.
    ga = cpgwalk.evolve(pop=6, generations=2, seed=1, settings=SHORT)
    assert ga.front is None and np.isnan(ga.history["hypervolume"]).all()


def test_cost_j2_defaults_to_nsga2() -> None:
    assert cpgwalk.Optimizer(cost="j2").strategy == "nsga2"
    assert cpgwalk.Optimizer(cost="j1").strategy == "ga"
    assert cpgwalk.Optimizer(cost="j2", strategy="ga").strategy == "ga"


def test_ask_tell_with_energies_equals_run(nsga2: cpgwalk.Result) -> None:
    opt = cpgwalk.Optimizer(pop=12, seed=5, strategy="nsga2", settings=SHORT)
    ev = opt.evaluator(threads=2)
    while opt.generation < 5:
        objectives, violations = ev.evaluate_objectives(opt.ask())
        assert objectives.shape == (12, 2)
        opt.tell(objectives[:, 0], violations, energies=objectives[:, 1])
    again = cpgwalk.Result.of(opt, "generations")
    assert_same(nsga2, again)
    assert_same_front(nsga2, again)
    with pytest.raises(ValueError, match="energies"):
        opt.ask()
        opt.tell(np.zeros(12), np.zeros(12))
    with pytest.raises(ValueError, match="energies"):
        cpgwalk.Optimizer(pop=4).tell([1.0] * 4, energies=[1.0] * 4)


def test_checkpoint_continues_exactly(nsga2: cpgwalk.Result) -> None:
    opt = cpgwalk.Optimizer(pop=12, seed=5, strategy="nsga2", settings=SHORT)
    opt.run(2, threads=1)
    resumed = cpgwalk.Optimizer.from_json(opt.to_json())
    resumed.run(5, threads=2)
    again = cpgwalk.Result.of(resumed, "generations")
    assert_same(nsga2, again)
    assert_same_front(nsga2, again)


def test_thread_executor_equals_in_process(nsga2: cpgwalk.Result) -> None:
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        r = cpgwalk.evolve(
            pop=12,
            generations=5,
            threads=3,
            seed=5,
            strategy="nsga2",
            settings=SHORT,
            executor=pool,
        )
    assert_same(nsga2, r)
    assert_same_front(nsga2, r)


@pytest.mark.slow
def test_worker_processes_equal_in_process(nsga2: cpgwalk.Result) -> None:
    """NSGA-II's two objectives survive pickling: a process pool and a Dask cluster of
    worker processes give the in-process bits."""
    ctx = multiprocessing.get_context("spawn")
    kw: dict[str, Any] = dict(
        pop=12, generations=5, threads=3, seed=5, strategy="nsga2", settings=SHORT
    )
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        r = cpgwalk.evolve(executor=pool, **kw)
    assert_same(nsga2, r)
    assert_same_front(nsga2, r)
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        r = cpgwalk.evolve(executor=client.get_executor(), **kw)
    assert_same(nsga2, r)
    assert_same_front(nsga2, r)


def test_read_pareto_and_the_cli(tmp_path, nsga2: cpgwalk.Result) -> None:
    exe = cli_binary()
    if exe is None or not cli_has("evolve"):
        pytest.skip("the cpgwalk CLI binary with `evolve` is not built")
    (tmp_path / "short.toml").write_text("[settings]\nduration = 2.0\n")
    out = tmp_path / "run"
    subprocess.run(
        [
            exe,
            "evolve",
            "--strategy",
            "nsga2",
            "--pop",
            "12",
            "--generations",
            "5",
            "--seed",
            "5",
            "--threads",
            "1",
            "--config",
            tmp_path / "short.toml",
            "--out",
            out,
            "--quiet",
        ],
        check=True,
        timeout=600,
        capture_output=True,
    )
    front = cpgwalk.read_pareto(out / "pareto.csv")
    assert_same_front(nsga2, nsga2)  # the fixture is self-consistent
    for field in ("genes", "j1", "energy", "distance", "violation"):
        assert same_bits(getattr(front, field), getattr(nsga2.front, field)), field
    assert same_bits(cpgwalk.read_pareto(out).j1, front.j1)
    assert cpgwalk.load_gait(out / "best.json").genome == front.best(1.0)
    bad = tmp_path / "bad.csv"
    bad.write_text("j1,energy\n1,2\n")
    with pytest.raises(cpgwalk.GaitFileError, match="line 1") as e:
        cpgwalk.read_pareto(bad)
    assert e.value.line == 1
    with pytest.raises(cpgwalk.GaitIOError):
        cpgwalk.read_pareto(tmp_path / "missing.csv")


def test_plot_pareto(nsga2: cpgwalk.Result) -> None:
    plot = pytest.importorskip("cpgwalk.plot")
    fig = plot.pareto(nsga2.front, weights=[0.5, 1.0, 2.0])
    ax = fig.axes[0]
    assert ax.get_xlabel().startswith("J1")
    assert sum(1 for line in ax.get_lines() if line.get_linestyle() == "--") == 3
    fig = plot.pareto(nsga2)  # a Result works too, as does Optimizer.front
    fig = plot.pareto(nsga2.optimizer.front)
    with pytest.raises(ValueError, match="energy weight"):
        plot.pareto(nsga2.front, weights=[0.0])


def test_read_pareto_of_a_two_leg_run(tmp_path) -> None:
    """A two-leg NSGA-II front carries the 14 genes of its layout; ``best()`` is the run's
    ``best.json`` genome, leg genes included."""
    exe = cli_binary()
    if exe is None or not cli_has("evolve"):
        pytest.skip("the cpgwalk CLI binary with `evolve` is not built")
    (tmp_path / "short.toml").write_text("[settings]\nduration = 2.0\n")
    out = tmp_path / "run"
    subprocess.run(
        [
            exe,
            "evolve",
            "--strategy",
            "nsga2",
            "--pop",
            "12",
            "--generations",
            "5",
            # Two legs are feasible less often: seeds 1 and 5 find no feasible gait here.
            "--seed",
            "3",
            "--threads",
            "1",
            "--robot",
            REPO / "robots" / "two-legs.toml",
            "--config",
            tmp_path / "short.toml",
            "--out",
            out,
            "--quiet",
        ],
        check=True,
        timeout=600,
        capture_output=True,
    )
    front = cpgwalk.read_pareto(out)
    assert front.gene_names == (*cpgwalk.GENE_NAMES, "legs.phase", "legs.coupling")
    assert front.genes.shape == (len(front), 14)
    best = front.best(1.0)
    assert best == cpgwalk.load_gait(out / "best.json").genome
    assert best.legs["coupling"] == front.genes[front.best_index(1.0), 13]
    with pytest.raises(cpgwalk.InvalidParameterError, match="not the genes of a run"):
        cpgwalk.Genome.from_genes([0.0] * 14, [*cpgwalk.GENE_NAMES, "legs.x", "legs.y"])


def test_read_pareto_refuses_non_finite_values(tmp_path) -> None:
    """A NaN J1 was summarised as the lowest J2 (issue 26): a value that is not finite is
    refused naming its line and column; a NaN distance (not simulated) is kept."""
    header = ",".join(["j1", "energy", "distance", "violation", *cpgwalk.GENE_NAMES])
    genes = ",".join(repr(float(g)) for g in cpgwalk.Genome.example().to_array())
    path = tmp_path / "pareto.csv"
    path.write_text(f"{header}\n-3.5,100.0,NaN,0.0,{genes}\n")
    front = cpgwalk.read_pareto(path)
    assert len(front) == 1 and np.isnan(front.distance[0])
    for column, row in [
        ("j1", f"nan,100.0,1.0,0.0,{genes}"),
        ("energy", f"-3.5,inf,1.0,0.0,{genes}"),
    ]:
        path.write_text(f"{header}\n-3.0,90.0,1.0,0.0,{genes}\n{row}\n")
        message = f"line 3: {column} = .* is not a finite number"
        with pytest.raises(cpgwalk.GaitFileError, match=message):
            cpgwalk.read_pareto(path)
