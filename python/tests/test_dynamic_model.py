"""The dynamic model through the package: ``Settings(model="dynamic")`` in ``simulate``,
``Evaluator``, ``Optimizer`` and ``evolve`` gives the CLI's bits, and a gait evolved on it
with the CLI's standard job (``cpgwalk evolve --model dynamic --pop 50 --threads 2``) walks
at least 1 m in 10 s, and as far in MuJoCo on the exported model (within 20 % + 5 cm)."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import mujoco
import numpy as np
import pytest

import cpgwalk
from conftest import cli_binary, parse_csv, same_bits
from cpgwalk import _cpgwalk as c

DYNAMIC = cpgwalk.Settings(model="dynamic")
QUICK = cpgwalk.Settings(model="dynamic", duration=1.0)


def mujoco_distance(commands: np.ndarray, bench_toml: str | None = None) -> float:
    """MuJoCo on the exported bench from the start pose, the commands latched every 20 ms."""
    m = mujoco.MjModel.from_xml_string(c.dynamics_export_mjcf(bench_toml))
    d = mujoco.MjData(m)
    d.qpos[:] = [0.0, math.acos(0.9), 0.0]
    for k, u in enumerate(commands):
        if k % 20 == 0:
            d.ctrl[:] = u
        mujoco.mj_step(m, d)
    return float(d.qpos[0])


def commands(trace: cpgwalk.Trace) -> np.ndarray:
    """The commanded angles of steps 1..N (what each step of the model was given)."""
    return np.stack([trace["theta2_cmd"][1:], trace["theta3_cmd"][1:]], axis=1)


def test_settings_carry_the_model_and_its_bench() -> None:
    assert cpgwalk.Settings().model == "kinematic"
    assert cpgwalk.Settings().bench_toml is None
    assert DYNAMIC.model == "dynamic"
    assert "[carriage]" in (DYNAMIC.bench_toml or "")
    heavy = cpgwalk.Settings(model="dynamic", bench_toml="[carriage]\nmass = 3.0\n")
    assert heavy.to_dict()["bench"]["carriage"]["mass"] == 3.0
    assert heavy.replace(model="kinematic").model == "kinematic"
    with pytest.raises(cpgwalk.InvalidParameterError, match="unknown model") as e:
        cpgwalk.Settings(model="kinetic")
    assert e.value.field == "settings.model"
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Settings(model="dynamic", l1=0.12)
    assert e.value.field == "settings.leg.l1"
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Settings(model="dynamic", bench_toml="[carriage]\nmass = -1.0\n")
    assert "carriage.mass" in str(e.value)


def test_a_dynamic_trace_has_the_dynamic_columns() -> None:
    trace = cpgwalk.simulate(cpgwalk.Genome.example(), QUICK)
    assert trace.model == "dynamic"
    assert trace.columns == cpgwalk.COLUMNS + cpgwalk.DYNAMIC_COLUMNS
    assert set(trace.to_dict()) == set(trace.columns)
    assert (trace["f_normal"] >= 0).all()
    assert np.abs(trace["f_tangential"]).max() <= 0.8 * trace["f_normal"].max() + 1e-12
    kinematic = cpgwalk.simulate(cpgwalk.Genome.example())
    assert kinematic.columns == cpgwalk.COLUMNS
    with pytest.raises(KeyError, match="f_normal"):
        kinematic["f_normal"]


@pytest.mark.skipif(cli_binary() is None, reason="the cpgwalk CLI is not built")
def test_simulate_equals_cli_simulate_model_dynamic(tmp_path: Path) -> None:
    gait = tmp_path / "example.json"
    cpgwalk.save_gait(gait, cpgwalk.Genome.example(), QUICK)
    out = subprocess.run(
        [cli_binary(), "simulate", "--params", gait, "--csv", "-"],
        capture_output=True,
        text=True,
        check=True,
    )
    theirs = parse_csv(out.stdout)
    ours = cpgwalk.simulate(cpgwalk.Genome.example(), QUICK)
    assert list(theirs) == list(ours.columns)
    for name in ours.columns:
        assert same_bits(theirs[name], ours[name]), name
    # The same file simulated on the kinematic model with --model.
    out = subprocess.run(
        [cli_binary(), "simulate", "--params", gait, "--csv", "-", "--model", "kinematic"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.splitlines()[0] == ",".join(cpgwalk.COLUMNS)


def test_evaluator_and_optimizer_score_on_the_dynamic_model() -> None:
    rng = np.random.default_rng(3)
    lo, hi = cpgwalk.Evaluator(QUICK).bounds()
    genes = rng.uniform(lo, hi, size=(9, 12))
    scalar = [cpgwalk.simulate(g, QUICK).costs for g in genes]
    for kernel in ("scalar", "auto", "avx2-x4"):
        got, violations = cpgwalk.Evaluator(QUICK, kernel=kernel).evaluate(genes)
        assert same_bits(got, [s.j1 for s in scalar]), kernel
        assert same_bits(violations, [s.violation for s in scalar]), kernel
    opt = cpgwalk.Optimizer(pop=12, seed=1, settings=QUICK)
    opt.run(2)
    assert opt.best is not None


def test_evolve_on_the_dynamic_model_matches_the_cli(tmp_path: Path) -> None:
    result = cpgwalk.evolve(pop=10, generations=3, seed=4, settings=QUICK)
    if cli_binary() is None:
        pytest.skip("the cpgwalk CLI is not built")
    run = tmp_path / "run"
    subprocess.run(
        [cli_binary(), "evolve", "--model", "dynamic", "--pop", "10", "--generations", "3"]
        + ["--seed", "4", "--out", run, "-q", "--config", config(tmp_path, QUICK)],
        check=True,
    )
    best = json.loads((run / "best.json").read_text())
    assert best["settings"]["model"] == "dynamic"
    assert result.best.costs is not None
    assert best["costs"]["j1"] == result.best.costs.j1


def config(tmp_path: Path, settings: cpgwalk.Settings) -> Path:
    path = tmp_path / "config.toml"
    path.write_text(f"[settings]\nduration = {settings.duration}\n")
    return path


@pytest.mark.skipif(cli_binary() is None, reason="the cpgwalk CLI is not built")
def test_the_standard_dynamic_job_walks_a_metre_and_as_far_in_mujoco(tmp_path: Path) -> None:
    run = tmp_path / "run"
    subprocess.run(
        [cli_binary(), "evolve", "--model", "dynamic", "--pop", "50", "--threads", "2"]
        + ["--seed", "2", "--out", run, "-q"],
        check=True,
        timeout=600,
    )
    gait = cpgwalk.load_gait(run / "best.json")
    assert gait.settings.model == "dynamic"
    trace = cpgwalk.simulate(gait.genome, gait.settings)
    assert trace.costs.feasible
    assert trace.costs.distance >= 1.0, trace.costs
    theirs = mujoco_distance(commands(trace))
    assert abs(trace.costs.distance - theirs) <= 0.2 * abs(theirs) + 0.05, (
        trace.costs.distance,
        theirs,
    )
    # The kinematic model does not see this gait: it barely moves there.
    assert abs(cpgwalk.simulate(gait.genome).costs.distance) < 0.5 * trace.costs.distance


def test_dynamic_settings_pickle_with_their_bench() -> None:
    import pickle

    heavy = cpgwalk.Settings(model="dynamic", bench_toml="[carriage]\nmass = 3.0\n")
    for s in (DYNAMIC, heavy, QUICK, cpgwalk.Settings()):
        assert pickle.loads(pickle.dumps(s)) == s
