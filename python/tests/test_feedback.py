"""Sensory feedback in the Python package: genomes carry it, pickle it, gait files keep it,
and the simulator runs the closed loop the CLI ran."""

from __future__ import annotations

import pickle
import subprocess
from pathlib import Path

import pytest

import cpgwalk
from conftest import cli_binary

FEEDBACK = {
    "hip": {"gate": 0.5, "load": 0.0, "slow": -1.0, "stretch": 0.0, "speed": 0.0},
    "knee": {"gate": 0.0, "load": 0.25, "slow": 0.0, "stretch": 2.0, "speed": 1.5},
    "reset": 0.125,
}


def fed() -> cpgwalk.Genome:
    g = cpgwalk.Genome.example()
    return cpgwalk.Genome(hip=g.hip, knee=g.knee, feedback=FEEDBACK)


def test_a_genome_carries_and_pickles_its_feedback() -> None:
    g = fed()
    assert g.feedback == FEEDBACK
    assert cpgwalk.Genome.example().feedback is None
    assert pickle.loads(pickle.dumps(g)) == g
    assert g != cpgwalk.Genome.example()
    assert g.to_dict()["feedback"] == FEEDBACK


def test_feedback_changes_the_walk_and_zero_gains_do_not() -> None:
    example = cpgwalk.Genome.example()
    open_loop = cpgwalk.simulate(example).costs
    assert cpgwalk.simulate(fed()).costs.j1 != open_loop.j1
    zero = cpgwalk.Genome(hip=example.hip, knee=example.knee, feedback={})
    assert cpgwalk.simulate(zero).costs == open_loop


def test_bad_feedback_is_refused_naming_the_gain() -> None:
    g = cpgwalk.Genome.example()
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Genome(hip=g.hip, knee=g.knee, feedback={"hip": {"gate": 3.0}})
    assert e.value.field == "genome.feedback.hip.gate"
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Genome(hip=g.hip, knee=g.knee, feedback={"knee": {"reflex": 1.0}})
    assert e.value.field == "genome.feedback.knee.reflex"


def test_a_cli_feedback_gait_reproduces_its_costs(tmp_path: Path) -> None:
    cli = cli_binary()
    if cli is None:
        pytest.skip("the cpgwalk CLI is not built (cargo build -p cpgwalk)")
    out = tmp_path / "run"
    config = tmp_path / "short.toml"
    config.write_text("[settings]\nduration = 2.0\n")
    subprocess.run(
        [str(cli), "evolve", "--model", "dynamic", "--pop", "8", "--generations", "2",
         "--seed", "5", "--feedback", "gate,load,stretch,reset", "--config", str(config),
         "--out", str(out), "-q"],
        check=True,
    )  # fmt: skip
    gait = cpgwalk.load_gait(out / "best.json")
    assert gait.genome.feedback is not None
    assert gait.simulate().costs == gait.costs
    copy = tmp_path / "copy.json"
    gait.save(copy)
    assert cpgwalk.load_gait(copy).genome == gait.genome
