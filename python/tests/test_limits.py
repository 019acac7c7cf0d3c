"""The limits on sizes and values (`cpgwalk.LIMITS`): each refused up front, naming the field."""

from __future__ import annotations

import json

import pytest

import cpgwalk


def test_the_limits_are_published() -> None:
    assert cpgwalk.LIMITS == {
        "max_steps": 1_000_000,
        "min_dt": 1e-6,
        "max_length": 1e3,
        "max_energy_weight": 1e6,
        "max_generations": 100_000,
        "max_population": 100_000,
        "max_threads": 1024,
    }


@pytest.mark.parametrize(
    ("kwargs", "field", "message"),
    [
        ({"duration": 1e7}, "settings.duration", "at most 1000000 steps"),
        ({"dt": 1e-300}, "settings.dt", "at least 1e-6 s"),
        ({"energy_weight": 1e308}, "settings.energy_weight", "within ±1e6"),
        ({"l2": 1e308}, "settings.leg.l2", "at most 1000 m"),
    ],
)
def test_settings_beyond_the_limits(kwargs: dict[str, float], field: str, message: str) -> None:
    with pytest.raises(cpgwalk.InvalidParameterError, match=message) as e:
        cpgwalk.Settings(**kwargs)
    assert e.value.field == field


@pytest.mark.parametrize("gene", ["A", "A_f", "tau_s", "tau_m", "sigma_f", "sigma_s"])
@pytest.mark.parametrize("value", [1e308, -1e308])
def test_genes_beyond_the_limits(gene: str, value: float) -> None:
    g = cpgwalk.Genome.example().to_dict()
    g["knee"][gene] = value
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.simulate(cpgwalk.Genome(**g))
    assert e.value.field == f"genome.knee.{gene}"
    assert not isinstance(e.value, cpgwalk.DivergedError)


def test_population_and_generations_beyond_the_limits() -> None:
    with pytest.raises(cpgwalk.InvalidParameterError, match="too large") as e:
        cpgwalk.Optimizer(pop=10**12)
    assert e.value.field == "pop"
    with pytest.raises(cpgwalk.InvalidParameterError, match="too large"):
        cpgwalk.evolve(pop=200_000, generations=1, strategy="cma_es")
    with pytest.raises(cpgwalk.InvalidParameterError, match="generations = 1000000000") as e:
        cpgwalk.evolve(pop=4, generations=10**9)
    assert e.value.field == "generations"
    with pytest.raises(cpgwalk.InvalidParameterError, match="threads = 100000 is too many"):
        cpgwalk.Evaluator(threads=100_000)
    opt = cpgwalk.Optimizer(pop=4)
    with pytest.raises(cpgwalk.InvalidParameterError, match="threads = 5000 is too many"):
        opt.run(1, threads=5000)
    with pytest.raises(cpgwalk.InvalidParameterError, match="stop.max_generations") as e:
        opt.run(10**9)
    assert e.value.field == "generations"
    assert opt.generation == 0


def test_a_checkpoint_is_validated_like_a_fresh_configuration() -> None:
    opt = cpgwalk.Optimizer(pop=4, settings=cpgwalk.Settings(duration=0.2))
    opt.run(1)
    state = json.loads(opt.to_json())
    assert cpgwalk.Optimizer.from_json(json.dumps(state)).generation == 1

    endless = json.loads(json.dumps(state))
    endless["config"]["stop"]["max_generations"] = None
    with pytest.raises(cpgwalk.InvalidParameterError, match="stop.max_generations = none"):
        cpgwalk.Optimizer.from_json(json.dumps(endless))

    long = json.loads(json.dumps(state))
    long["config"]["settings"]["duration"] = 1e7
    with pytest.raises(cpgwalk.InvalidParameterError, match="settings.duration") as e:
        cpgwalk.Optimizer.from_json(json.dumps(long))
    assert e.value.field == "settings.duration"

    huge = json.loads(json.dumps(state))
    huge["config"]["strategy"]["population"] = 10**12
    with pytest.raises(cpgwalk.InvalidParameterError, match="too large"):
        cpgwalk.Optimizer.from_json(json.dumps(huge))

    three = json.loads(json.dumps(state))
    ga = three["optimizer"]["strategy"]["ga"]
    ga["bounds"] = ga["bounds"][:3]
    for ind in ga["population"]:
        ind["genome"] = ind["genome"][:3]
    ga["record"]["best"]["genome"] = ga["record"]["best"]["genome"][:3]
    with pytest.raises(cpgwalk.CheckpointError, match="3 genes but a gait has 12"):
        cpgwalk.Optimizer.from_json(json.dumps(three))
