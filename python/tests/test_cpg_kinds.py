"""The kinds of CPG from Python: genomes of each kind name their genes, pickle and save their
kind, and the optimiser and evaluator search a kind's box (and feedback genes) as the CLI's
``--cpg`` and ``--feedback`` do."""

from __future__ import annotations

import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cpgwalk
from conftest import cli_binary

MATSUOKA = {"A": 0.8, "tau_r": 0.05, "tau_a": 0.6, "beta": 2.5, "gain": 0.6, "offset": 0.6}
HOPF = {"A": 0.5, "mu": 0.25, "gamma": 10.0, "omega0": 6.0, "offset": 0.6, "scale": 0.5}


def test_the_kinds_and_their_gene_names() -> None:
    assert cpgwalk.CPG_KINDS == ("rowat-selverston", "matsuoka", "hopf")
    assert cpgwalk.CPG_GENE_NAMES["rowat-selverston"] == cpgwalk.GENE_NAMES
    assert cpgwalk.CPG_GENE_NAMES["hopf"][3] == "hip.omega0"
    assert "reset" in cpgwalk.FEEDBACK_LAWS


@pytest.mark.parametrize(("kind", "genes"), [("matsuoka", MATSUOKA), ("hopf", HOPF)])
def test_a_genome_of_a_kind_round_trips(kind: str, genes: dict, tmp_path: Path) -> None:
    g = cpgwalk.Genome(hip=genes, knee=genes, cpg=kind)
    assert g.cpg == kind
    assert g.hip == genes
    assert g.to_dict()["cpg"] == kind
    assert pickle.loads(pickle.dumps(g)) == g
    assert cpgwalk.Genome.from_array(g.to_array(), cpg=kind) == g
    assert g[f"knee.{list(genes)[2]}"] == list(genes.values())[2]
    path = tmp_path / "gait.json"
    cpgwalk.save_gait(path, g)
    assert cpgwalk.load_gait(path).genome == g
    trace = cpgwalk.simulate(g)
    assert np.isfinite(trace.costs.j1)
    # The documented starts: Hopf on its limit cycle (x = sqrt(mu)), Matsuoka at u = (0.1, 0).
    start = genes["scale"] * genes["mu"] ** 0.5 if kind == "hopf" else genes["gain"] * 0.1
    assert trace["V2"][0] == pytest.approx(genes["offset"] + start)
    assert cpgwalk.Genome.example().cpg == "rowat-selverston"
    assert "cpg" not in cpgwalk.Genome.example().to_dict()


def test_genes_of_another_kind_are_refused_naming_them() -> None:
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Genome(hip=MATSUOKA, knee=MATSUOKA)
    assert e.value.field == "genome.hip.tau_r"
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Genome(hip=HOPF, knee=HOPF, cpg="van-der-pol")
    assert e.value.field == "genome.cpg"
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Genome(hip={**HOPF, "omega0": -1.0}, knee=HOPF, cpg="hopf")
    assert e.value.field == "genome.hip.omega0"


def test_the_optimiser_searches_a_kind_with_feedback_genes() -> None:
    opt = cpgwalk.Optimizer(pop=10, seed=3, cpg="hopf", feedback=["gate", "reset"])
    genes = opt.ask()
    assert genes.shape == (10, 15)  # 12 + hip.gate, knee.gate, reset
    ev = opt.evaluator()
    lower, upper = ev.bounds()
    assert len(lower) == len(upper) == 15
    assert np.all((genes >= lower) & (genes <= upper))
    costs, violations = ev.evaluate(genes)
    opt.tell(costs, violations)
    best = opt.best
    assert best is not None
    assert best.genome.cpg == "hopf"
    assert best.genome.feedback is not None
    gait = opt.best_gait()
    assert gait.genome == best.genome
    assert gait.costs is not None and gait.costs.j1 == pytest.approx(best.cost)
    with pytest.raises(cpgwalk.InvalidParameterError):
        ev.evaluate(genes[:, :12])
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Optimizer(feedback=["reflex"])
    assert e.value.field == "feedback"


def test_evolve_keeps_the_kind_and_matches_the_cli(tmp_path: Path) -> None:
    settings = cpgwalk.Settings(duration=2.0)
    result = cpgwalk.evolve(
        pop=10, generations=2, threads=1, seed=5, settings=settings, cpg="matsuoka"
    )
    assert result.best.genome.cpg == "matsuoka"
    cli = cli_binary()
    if cli is None:
        pytest.skip("the cpgwalk CLI is not built (cargo build -p cpgwalk)")
    config = tmp_path / "short.toml"
    config.write_text("[settings]\nduration = 2.0\n")
    out = tmp_path / "run"
    subprocess.run(
        [
            str(cli),
            "evolve",
            "--config",
            str(config),
            "--pop",
            "10",
            "--generations",
            "2",
            "--seed",
            "5",
            "--cpg",
            "matsuoka",
            "--out",
            str(out),
            "--quiet",
        ],  # fmt: skip
        check=True,
    )
    assert cpgwalk.load_gait(out / "best.json").genome == result.best.genome
