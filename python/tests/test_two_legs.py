"""Robots as data: the one-leg robot is the paper's model to the bit, a two-leg robot (the
bench's two legs on one carriage) simulates, scores, evolves, files, logs and plots."""

from __future__ import annotations

import concurrent.futures
import errno
import json
import math
import pickle
import re
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import cpgwalk
from conftest import REPO, cli_binary, cli_has, parse_csv, same_bits

ROBOTS = REPO / "robots"
ONE_LEG = ROBOTS / "one-leg.toml"
TWO_LEGS = ROBOTS / "two-legs.toml"
TWO_LEGS_PHASE = ROBOTS / "two-legs-phase.toml"
PAPER_GEOMETRY = {"l1": 0.1, "l2": 0.1, "hip_height": 0.18}
COST_FIELDS = ("j1", "j2", "energy", "violation", "distance")


def cost_values(costs: cpgwalk.Costs) -> list[float]:
    return [getattr(costs, f) for f in COST_FIELDS]


def alternating() -> cpgwalk.Genome:
    """The package's example genome with the second leg's pulses half a period late."""
    return cpgwalk.Genome.example().with_legs(phase=0.5)


@pytest.fixture(scope="module")
def phase_robot() -> cpgwalk.Robot:
    return cpgwalk.Robot.from_file(TWO_LEGS_PHASE)


@pytest.fixture(scope="module")
def two_leg_trace(phase_robot: cpgwalk.Robot) -> cpgwalk.Trace:
    return cpgwalk.simulate(alternating(), cpgwalk.Settings(duration=4.0, robot=phase_robot))


# Robots ---------------------------------------------------------------------------------


def test_the_robot_files_describe_their_legs_and_genes() -> None:
    two = cpgwalk.Robot.from_file(TWO_LEGS)
    assert two.name == "two-legs" and not two.is_one_leg
    assert two.legs == [("front", 0.06), ("rear", -0.06)]
    assert (two.phase, two.coupling) == ("evolve", "synaptic")
    assert two.gene_names == cpgwalk.LEG_GENE_NAMES == ("legs.phase", "legs.coupling")
    assert two.geometry == PAPER_GEOMETRY

    phase_only = cpgwalk.Robot.from_file(TWO_LEGS_PHASE)
    assert (phase_only.phase, phase_only.coupling) == ("evolve", "none")
    assert phase_only.gene_names == ("legs.phase",)

    one = cpgwalk.Robot.from_file(ONE_LEG)
    assert one.is_one_leg and one.legs == [("leg", 0.0)] and one.gene_names == ()
    assert one.geometry == PAPER_GEOMETRY and one.name == "one-leg"
    assert cpgwalk.Robot() == cpgwalk.Robot.one_leg() != one  # no geometry of its own
    assert cpgwalk.Robot().geometry is None and cpgwalk.Robot().phase == 0.0

    assert cpgwalk.Robot.from_toml(TWO_LEGS.read_text()) == two != phase_only
    fixed = cpgwalk.Robot(legs=[("a", 0.05), ("b", -0.05)], phase=0.25)
    assert fixed.phase == 0.25 and fixed.coupling == "none" and fixed.gene_names == ()
    assert fixed.name == "robot"
    for robot in (two, phase_only, one, fixed, cpgwalk.Robot()):
        assert eval(repr(robot), {"Robot": cpgwalk.Robot}) == robot, repr(robot)
        assert pickle.loads(pickle.dumps(robot)) == robot


def test_a_robot_bounds_its_joints_as_a_constraint() -> None:
    assert cpgwalk.Robot.from_file(TWO_LEGS).joint_max == {"hip": math.pi / 2, "knee": 2.5}
    assert cpgwalk.Robot().joint_max is None
    genome = cpgwalk.Genome.example()
    free = cpgwalk.simulate(genome, cpgwalk.Settings(duration=2.0))
    peak = float(np.max(free["theta3"][1:]))
    bound = 0.8 * peak
    bounded = cpgwalk.Robot(joint_max={"hip": 10.0, "knee": bound})
    assert eval(repr(bounded), {"Robot": cpgwalk.Robot}) == bounded != cpgwalk.Robot()
    assert pickle.loads(pickle.dumps(bounded)) == bounded
    trace = cpgwalk.simulate(genome, cpgwalk.Settings(duration=2.0, robot=bounded))
    expected = float(np.sum(np.maximum(free["theta3"][1:] - bound, 0.0)))
    assert trace.costs.violation == pytest.approx(expected, rel=1e-12)
    assert trace.costs.j1 == free.costs.j1 and free.costs.violation == 0.0
    for bad, field in (
        ({"hip": 1.0}, "joint_max.knee"),
        ({"hip": 1.0, "knee": 1.0, "ankle": 1.0}, "joint_max.ankle"),
        ({"hip": 1.0, "knee": float("nan")}, "joint_max.knee"),
    ):
        with pytest.raises(cpgwalk.InvalidParameterError) as e:
            cpgwalk.Robot(joint_max=bad)
        assert e.value.field == field, e.value


def test_the_one_leg_robot_gives_the_paper_s_bits() -> None:
    genome = cpgwalk.Genome.example()
    plain = cpgwalk.Settings(duration=3.0)
    one = cpgwalk.Robot.from_file(ONE_LEG)
    with_file = cpgwalk.Settings(duration=3.0, robot=one)
    assert with_file == plain and with_file.robot == cpgwalk.Robot()
    reference = cpgwalk.simulate(genome, plain)
    for trace in (
        cpgwalk.simulate(genome, with_file),
        cpgwalk.simulate(genome, plain, robot=one),
        cpgwalk.simulate(genome, plain, robot=cpgwalk.Robot()),
    ):
        assert same_bits(cost_values(trace.costs), cost_values(reference.costs))
        assert trace.columns == reference.columns == cpgwalk.COLUMNS
        assert not trace.has_two_legs and trace.second_leg is None
        assert trace.metrics.second_leg is None
        for name in cpgwalk.COLUMNS:
            assert same_bits(trace[name].astype(np.float64), reference[name].astype(np.float64))
    genes = genome.to_array()[None, :]
    a = cpgwalk.Evaluator(plain).costs(genes)
    b = cpgwalk.Evaluator(plain, robot=one).costs(genes)
    assert all(same_bits(a[k], b[k]) for k in a)
    assert same_bits(a["j1"], [reference.costs.j1])


# Simulation -----------------------------------------------------------------------------


def test_two_leg_simulate_is_deterministic_and_its_costs_are_the_evaluator_s(
    phase_robot: cpgwalk.Robot, two_leg_trace: cpgwalk.Trace
) -> None:
    settings = two_leg_trace.settings
    assert settings.robot.legs == phase_robot.legs and settings.robot.geometry is None
    again = cpgwalk.simulate(alternating(), settings)
    assert two_leg_trace.has_two_legs
    assert two_leg_trace.columns == cpgwalk.COLUMNS + cpgwalk.SECOND_LEG_COLUMNS
    for name in two_leg_trace.columns:
        assert same_bits(two_leg_trace[name].astype(np.float64), again[name].astype(np.float64)), (
            name
        )
    costs = two_leg_trace.costs
    assert same_bits(cost_values(again.costs), cost_values(costs))

    # The evaluator (one genome at a time for two legs) and a gait file's simulate agree.
    evaluator = cpgwalk.Evaluator(settings, threads=2)
    row = np.append(alternating().to_array(), 0.5)[None, :]
    scored = evaluator.costs(row)
    assert same_bits([scored[f][0] for f in COST_FIELDS], cost_values(costs))
    assert cpgwalk.Gait(alternating(), settings).simulate().costs == costs

    # Both legs count: the second leg's energy is in the sum, and it makes the gait differ.
    one = cpgwalk.simulate(cpgwalk.Genome.example(), cpgwalk.Settings(duration=4.0)).costs
    assert costs.energy > 1.5 * one.energy

    # The second leg's columns: booleans for its stance, unprefixed in `second_leg`.
    second = two_leg_trace.second_leg
    assert second is not None and set(second) == {
        c.removeprefix("leg2.") for c in cpgwalk.SECOND_LEG_COLUMNS
    }
    assert two_leg_trace["leg2.stance"].dtype == np.bool_ and second["stance"].any()
    assert same_bits(second["theta2"], two_leg_trace["leg2.theta2"])
    # Its foot is on the ground whenever it is in stance.
    assert np.allclose(second["y_foot"][second["stance"]], 0.0, atol=1e-9)

    # The CSV has the second leg's columns after the first's, to the bit.
    csv = parse_csv(two_leg_trace.to_csv())
    assert tuple(csv) == two_leg_trace.columns
    for name in cpgwalk.SECOND_LEG_COLUMNS:
        assert same_bits(csv[name], two_leg_trace[name].astype(np.float64)), name


def test_legs_half_a_period_apart_step_half_a_stride_apart(phase_robot: cpgwalk.Robot) -> None:
    trace = cpgwalk.simulate(alternating(), cpgwalk.Settings(robot=phase_robot))
    metrics = trace.metrics
    second = metrics.second_leg
    assert second is not None
    assert second.phase_lag is not None and abs(second.phase_lag - 0.5) < 0.02, second
    # (Measured: locking 0.80, one counted step, the rear leg down 87 % of the time.)
    assert 0.5 < second.phase_locking <= 1.0 and second.steps > 0
    assert 0.0 < second.duty_factor < 1.0
    assert 0.0 <= second.double_support <= min(second.duty_factor, metrics.duty_factor)
    assert metrics.to_dict()["second_leg"] == second.to_dict()
    assert "second_leg=LegMetrics(" in repr(metrics)


def test_the_genes_between_the_legs() -> None:
    genome = cpgwalk.Genome.example().with_legs(phase=0.25, coupling=-0.5)
    assert genome.legs == {"phase": 0.25, "coupling": -0.5}
    assert genome["legs.phase"] == 0.25 and genome["legs.coupling"] == -0.5
    assert genome.to_dict()["legs"] == genome.legs
    assert "legs" not in cpgwalk.Genome.example().to_dict()
    assert cpgwalk.Genome.example().legs == {"phase": 0.0, "coupling": 0.0}
    example = cpgwalk.Genome.example()
    built = cpgwalk.Genome(hip=example.hip, knee=example.knee, legs={"phase": 0.25})
    assert built == example.with_legs(phase=0.25) != example
    assert pickle.loads(pickle.dumps(genome)) == genome
    assert eval(repr(genome), {"Genome": cpgwalk.Genome}) == genome
    # A one-leg robot ignores them: the paper's bits.
    short = cpgwalk.Settings(duration=2.0)
    assert cpgwalk.simulate(genome, short).costs == cpgwalk.simulate(example, short).costs


# Optimisation ---------------------------------------------------------------------------


def test_the_genes_of_a_two_leg_evaluator_and_optimizer() -> None:
    short = cpgwalk.Settings(duration=1.0)
    two = cpgwalk.Robot.from_file(TWO_LEGS)
    evaluator = cpgwalk.Evaluator(short, robot=two)
    assert evaluator.gene_names == cpgwalk.GENE_NAMES + ("legs.phase", "legs.coupling")
    lower, upper = evaluator.bounds()
    assert len(lower) == len(upper) == 14
    assert (lower[-2:].tolist(), upper[-2:].tolist()) == ([0.0, -1.0], [0.999, 1.0])
    assert evaluator.settings.robot.legs == two.legs

    phase_only = cpgwalk.Optimizer(
        pop=8, seed=1, settings=short, robot=cpgwalk.Robot.from_file(TWO_LEGS_PHASE)
    )
    assert phase_only.gene_names == cpgwalk.GENE_NAMES + ("legs.phase",)
    genomes = phase_only.ask()
    assert genomes.shape == (8, 13)
    costs, violations = phase_only.evaluator().evaluate(genomes)
    assert np.isfinite(costs).all()
    phase_only.tell(costs, violations)
    best = phase_only.best
    assert best is not None and len(best.genes) == 13
    assert best.genome.legs["phase"] == best.genes[-1]

    assert cpgwalk.Evaluator(short).gene_names == cpgwalk.GENE_NAMES
    assert cpgwalk.Optimizer(pop=8, settings=short).gene_names == cpgwalk.GENE_NAMES
    # The configuration carries the robot and its genes; a worker rebuilds the same evaluator.
    config = json.loads(evaluator.config_json())
    assert config["settings"]["robot"]["name"] == "two-legs"
    assert set(config["search_box"]["legs"]) == {"phase", "coupling"}
    del config["search_box"]["legs"]  # left out: the robot's genes, as the CLI does
    rebuilt = cpgwalk.Evaluator.from_config_json(json.dumps(config))
    assert rebuilt.gene_names == evaluator.gene_names


def test_a_small_two_leg_evolution_finds_genes_within_their_ranges() -> None:
    robot = cpgwalk.Robot.from_file(TWO_LEGS)
    kwargs: dict[str, Any] = dict(
        pop=8, generations=3, seed=1, settings=cpgwalk.Settings(duration=1.5), robot=robot
    )
    result = cpgwalk.evolve(threads=2, **kwargs)
    assert result.generations == 3 and result.population.shape == (8, 14)
    legs = result.best.genome.legs
    assert 0.0 <= legs["phase"] <= 0.999 and -1.0 <= legs["coupling"] <= 1.0
    assert result.best_individual.genes[-2:].tolist() == [legs["phase"], legs["coupling"]]
    assert result.best.settings.robot.legs == robot.legs
    assert result.best.costs == result.best.simulate().costs
    # On an executor (the job's configuration JSON rebuilt per worker): the same run.
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        spread = cpgwalk.evolve(threads=2, executor=pool, **kwargs)
    assert spread.best.genome == result.best.genome
    assert same_bits(spread.history["best_cost"], result.history["best_cost"])


# Files ----------------------------------------------------------------------------------


def test_a_gait_file_with_a_robot_round_trips(tmp_path: Path) -> None:
    robot = cpgwalk.Robot.from_file(TWO_LEGS)
    settings = cpgwalk.Settings(duration=2.0, robot=robot)
    assert pickle.loads(pickle.dumps(settings)) == settings
    assert settings.replace(duration=1.0).robot == settings.robot
    genome = cpgwalk.Genome.example().with_legs(phase=0.25, coupling=-0.5)
    costs = cpgwalk.simulate(genome, settings).costs
    path = tmp_path / "two.json"
    cpgwalk.save_gait(path, genome, settings, costs=costs)
    gait = cpgwalk.load_gait(path)
    assert gait.genome == genome and gait.settings == settings and gait.costs == costs
    assert gait.simulate().costs == costs
    doc = json.loads(path.read_text())
    assert doc["genome"]["legs"] == {"phase": 0.25, "coupling": -0.5}
    assert doc["settings"]["robot"] == {
        "name": "two-legs",
        "legs": [{"name": "front", "hip_x": 0.06}, {"name": "rear", "hip_x": -0.06}],
        "controller": {"phase": "evolve", "coupling": "synaptic"},
        "joint_max": {"hip": math.pi / 2, "knee": 2.5},
    }
    assert settings.to_dict()["robot"] == doc["settings"]["robot"]
    assert "robot=Robot(" in repr(settings)
    # A one-leg gait file is as it was before robots.
    one = cpgwalk.Gait(cpgwalk.Genome.example(), cpgwalk.Settings(duration=2.0)).to_json()
    assert '"robot"' not in one and '"legs"' not in one


def test_settings_take_the_robot_s_geometry_unless_lengths_are_given() -> None:
    long_legs = cpgwalk.Robot(
        legs=[("front", 0.06), ("rear", -0.06)],
        phase="evolve",
        geometry={"l1": 0.12, "l2": 0.11, "hip_height": 0.2},
    )
    s = cpgwalk.Settings(robot=long_legs)
    assert (s.l1, s.l2, s.hip_height) == (0.12, 0.11, 0.2)
    s = cpgwalk.Settings(robot=long_legs, l1=0.1)
    assert (s.l1, s.l2, s.hip_height) == (0.1, 0.11, 0.2)
    s = cpgwalk.Settings().replace(robot=long_legs, hip_height=0.19)
    assert (s.l1, s.l2, s.hip_height) == (0.12, 0.11, 0.19)
    # Without a geometry, the robot keeps the settings' lengths.
    s = cpgwalk.Settings(l1=0.09).replace(robot=cpgwalk.Settings(robot=long_legs).robot)
    assert (s.l1, s.l2, s.hip_height) == (0.09, 0.1, 0.18)


def test_bad_robot_files_name_the_problem(tmp_path: Path) -> None:
    text = TWO_LEGS.read_text()
    three = text + '\n[[legs]]\nname = "middle"\nhip_x = 0.0\n'
    for bad, field, message in [
        (text.replace("hip_x = -0.06", "hip_x = 5.0"), "legs.rear.hip_x", "legs.rear.hip_x = 5"),
        (text.replace('phase = "evolve"', "phase = 1.5"), "controller.phase", "phase = 1.5"),
        (text.replace('"rear"', '"front"'), "legs", 'two legs are named "front"'),
        (text[: text.index("[controller]")], "controller", "needs a [controller] table"),
        (three, "legs", "1 or 2 legs, not 3"),
        (
            text.replace('["hip", "knee"]\n\n[[legs]]', '["hip"]\n\n[[legs]]'),
            "legs.front.joints",
            "legs.front.joints",
        ),
        (text.replace("l1 = 0.10", "l1 = -0.1"), "geometry.l1", "geometry.l1 = -0.1"),
        (
            ONE_LEG.read_text().replace("hip_x = 0.0", "hip_x = 0.1"),
            "legs.leg.hip_x",
            "a one-leg robot has its hip at x_b",
        ),
    ]:
        with pytest.raises(cpgwalk.InvalidParameterError, match=re.escape(message)) as e:
            cpgwalk.Robot.from_toml(bad)
        assert e.value.field == field, (field, str(e.value))

    with pytest.raises(cpgwalk.GaitFileError, match="not a robot file") as shape:
        cpgwalk.Robot.from_toml("legs = 3")
    assert (shape.value.line, shape.value.column) == (1, 8)
    with pytest.raises(cpgwalk.GaitFileError, match="colour"):
        cpgwalk.Robot.from_toml(text + "\ncolour = 1\n")

    path = tmp_path / "bad.toml"
    path.write_text(text.replace("hip_x = -0.06", "hip_x = 5.0"))
    prefix = re.escape(f"robot file {path}: legs.rear.hip_x")
    with pytest.raises(cpgwalk.InvalidParameterError, match=f"^{prefix}"):
        cpgwalk.Robot.from_file(path)
    path.write_text("name = \n")
    with pytest.raises(cpgwalk.GaitFileError) as syntax:
        cpgwalk.Robot.from_file(path)
    assert syntax.value.path == str(path) and syntax.value.line == 1
    with pytest.raises(OSError) as missing:
        cpgwalk.Robot.from_file(tmp_path / "none.toml")
    assert isinstance(missing.value, cpgwalk.GaitIOError)
    assert missing.value.errno == errno.ENOENT


def test_bad_robots_and_genes_name_the_field() -> None:
    legs = [("front", 0.06), ("rear", -0.06)]
    for kwargs, field in [
        (dict(legs=legs, phase="sometimes"), "controller.phase"),
        (dict(legs=legs, coupling="weird"), "controller.coupling"),
        (dict(legs=[("a b", 0.0)]), "legs[0].name"),
        (dict(legs=[("a", 0.0)] * 3), "legs"),
        (dict(legs=3), "legs"),
        (dict(geometry={"l1": 0.1}), "geometry.l2"),
        (dict(legs=legs, phase=1.0), "controller.phase"),
    ]:
        with pytest.raises(cpgwalk.InvalidParameterError) as e:
            cpgwalk.Robot(**kwargs)
        assert e.value.field == field, (kwargs, str(e.value))

    two = cpgwalk.Robot.from_file(TWO_LEGS)
    # Two legs run on the kinetic model, but not on its one-sided rail.
    assert cpgwalk.Settings(model="dynamic", robot=two).model == "dynamic"
    one_sided = "[carriage]\none_sided = true\n"
    with pytest.raises(cpgwalk.InvalidParameterError, match="one_sided") as dynamic:
        cpgwalk.Settings(model="dynamic", robot=two, bench_toml=one_sided)
    assert dynamic.value.field == "settings.bench.carriage.one_sided"

    example = cpgwalk.Genome.example()
    for change, field in [
        (dict(phase=1.2), "genome.legs.phase"),
        (dict(coupling=float("nan")), "genome.legs.coupling"),
        (dict(coupling=11.0), "genome.legs.coupling"),
    ]:
        with pytest.raises(cpgwalk.InvalidParameterError) as e:
            example.with_legs(**change)
        assert e.value.field == field, (change, str(e.value))
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Genome(hip=example.hip, knee=example.knee, legs={"speed": 1.0})
    assert e.value.field == "genome.legs.speed"

    config = json.loads(cpgwalk.Evaluator(robot=two).config_json())
    config["search_box"]["legs"] = {"phase": {"min": 0.0, "max": 0.5, "log": False}}
    with pytest.raises(cpgwalk.InvalidParameterError, match="leave search_box.legs out") as box:
        cpgwalk.Evaluator.from_config_json(json.dumps(config))
    assert box.value.field == "search_box.legs"


# Logs -----------------------------------------------------------------------------------

LOG_CHANNELS = {
    "/joints": ["theta2", "theta3", "theta2_cmd", "theta3_cmd"],
    "/cpg": ["V2", "q2", "V3", "q3"],
    "/body": ["x_b", "x_foot", "y_foot"],
    "/contact": ["stance"],
    "/leg2": list(cpgwalk.SECOND_LEG_COLUMNS),
}


def write_two_leg_log(path: Path, trace: cpgwalk.Trace) -> None:
    """A log in the shape `cpgwalk simulate --mcap` writes for two legs (crates/cli's
    mcap_log.rs): JSON messages, a `/leg2` channel with the `leg2.*` fields, `stance` a
    boolean and `leg2.stance` a number."""
    writer_module = pytest.importorskip("mcap.writer")
    with path.open("wb") as f:
        w = writer_module.Writer(f)
        w.start(profile="", library="cpgwalk tests")
        ids = {}
        for topic, fields in LOG_CHANNELS.items():
            props = {k: {"type": "boolean" if k == "stance" else "number"} for k in fields}
            schema = w.register_schema(
                name=f"cpgwalk{topic}",
                encoding="jsonschema",
                data=json.dumps({"type": "object", "properties": props}).encode(),
            )
            ids[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=schema)
        for k in range(len(trace)):
            ns = round(float(trace.t[k]) * 1e9)
            for topic, fields in LOG_CHANNELS.items():
                msg: dict[str, Any] = {"timestamp": {"sec": ns // 10**9, "nsec": ns % 10**9}}
                for name in fields:
                    value = trace[name][k]
                    msg[name] = bool(value) if name == "stance" else float(value)
                w.add_message(
                    channel_id=ids[topic],
                    log_time=ns,
                    publish_time=ns,
                    data=json.dumps(msg).encode(),
                )
        w.finish()


def check_second_leg(log: dict[str, dict[str, np.ndarray]], trace: cpgwalk.Trace) -> None:
    assert "/leg2" in log
    for name in cpgwalk.SECOND_LEG_COLUMNS:
        assert same_bits(log["/leg2"][name], trace[name].astype(np.float64)), name
    assert np.allclose(log["/leg2"]["t"], trace.t, atol=1e-9)


def test_read_mcap_gives_the_second_leg_back(tmp_path: Path) -> None:
    pytest.importorskip("mcap")
    short = cpgwalk.simulate(
        alternating(), cpgwalk.Settings(duration=0.5, robot=cpgwalk.Robot.from_file(TWO_LEGS))
    )
    path = tmp_path / "two.mcap"
    write_two_leg_log(path, short)
    check_second_leg(cpgwalk.read_mcap(path), short)


def test_read_mcap_of_the_cli_s_two_leg_log(tmp_path: Path) -> None:
    pytest.importorskip("mcap")
    exe = cli_binary()
    if exe is None or not cli_has("simulate"):
        pytest.skip("the cpgwalk CLI binary with `simulate` is not built")
    help_text = subprocess.run(
        [exe, "simulate", "--help"], capture_output=True, text=True, timeout=60
    ).stdout
    if "--robot" not in help_text:
        pytest.skip("this CLI build has no robots (--robot)")
    settings = cpgwalk.Settings(duration=0.5, robot=cpgwalk.Robot.from_file(TWO_LEGS))
    trace = cpgwalk.simulate(alternating(), settings)
    gait = tmp_path / "gait.json"
    cpgwalk.save_gait(gait, alternating(), settings)
    out = subprocess.run(
        [exe, "simulate", "--params", gait, "--mcap", tmp_path / "run.mcap"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    check_second_leg(cpgwalk.read_mcap(tmp_path / "run.mcap"), trace)


# Plots ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def plot() -> Any:
    return pytest.importorskip("cpgwalk.plot")


def assert_drawn(fig: Any, path: Path) -> None:
    image = pytest.importorskip("PIL.Image")
    fig.savefig(path, dpi=60)
    pixels = np.asarray(image.open(path).convert("RGB"), dtype=np.float64)
    assert pixels.std() > 0.0 and len(np.unique(pixels.reshape(-1, 3), axis=0)) > 10


def test_both_legs_hang_from_the_carriage(plot: Any, two_leg_trace: cpgwalk.Trace) -> None:
    robot = two_leg_trace.settings.robot
    for leg, (name, hip_x) in enumerate(robot.legs, start=1):
        pts = plot.leg_points(two_leg_trace, leg=leg)
        prefix = "" if leg == 1 else "leg2."
        assert np.allclose(pts.hip[:, 0], two_leg_trace.x_b + hip_x), name
        assert np.allclose(np.hypot(*(pts.knee - pts.hip).T), 0.1)
        assert np.allclose(pts.foot[:, 0], two_leg_trace[prefix + "x_foot"], atol=1e-9), name
        assert np.allclose(pts.foot[:, 1], two_leg_trace[prefix + "y_foot"], atol=1e-9), name
    with pytest.raises(cpgwalk.InvalidParameterError, match="leg = 3"):
        plot.leg_points(two_leg_trace, leg=3)
    one = cpgwalk.simulate(cpgwalk.Genome.example(), cpgwalk.Settings(duration=0.5))
    with pytest.raises(cpgwalk.InvalidParameterError, match="has legs 1 to 1"):
        plot.leg_points(one, leg=2)


def test_stance_intervals_are_the_stance_samples(plot: Any, two_leg_trace: cpgwalk.Trace) -> None:
    dt = two_leg_trace.settings.dt
    for leg, column in ((1, "stance"), (2, "leg2.stance")):
        bars = plot.stance_intervals(two_leg_trace, leg=leg)
        stance = two_leg_trace[column]
        assert bars and np.isclose(sum(d for _, d in bars), stance.sum() * dt)
        # Each bar starts at a touchdown and covers stance samples only.
        t = two_leg_trace.t
        for begin, duration in bars:
            inside = (t >= begin - 1e-12) & (t < begin + duration - 1e-12)
            assert stance[inside].all()
    window = plot.stance_intervals(two_leg_trace, leg=2, start=1.0, end=2.0)
    assert window and all(1.0 <= b and b + d <= 2.0 + dt + 1e-9 for b, d in window)


@pytest.mark.parametrize(
    "draw",
    [
        lambda p, tr: p.stick_figure(tr, every=0.2),
        lambda p, tr: p.stick_figure(tr.to_dict(), every=0.5, settings=tr.settings),
        lambda p, tr: p.gait_diagram(tr),
        lambda p, tr: p.gait_diagram(tr, start=1.0, end=3.0),
        lambda p, tr: p.joint_angles(tr, leg=2),
        lambda p, tr: p.cpg_outputs(tr, end=2.0, leg=2),
        lambda p, tr: p.displacement(tr),
    ],
    ids=[
        "stick_figure",
        "stick_figure_from_columns",
        "gait_diagram",
        "gait_diagram_window",
        "joint_angles_leg2",
        "cpg_outputs_leg2",
        "displacement",
    ],
)
def test_two_leg_plots_draw(
    plot: Any, tmp_path: Path, two_leg_trace: cpgwalk.Trace, draw: Any
) -> None:
    assert_drawn(draw(plot, two_leg_trace), tmp_path / "fig.png")


def test_a_one_leg_gait_diagram_and_a_second_leg_without_its_robot(
    plot: Any, tmp_path: Path, two_leg_trace: cpgwalk.Trace
) -> None:
    one = cpgwalk.simulate(cpgwalk.Genome.example(), cpgwalk.Settings(duration=3.0))
    assert_drawn(plot.gait_diagram(one), tmp_path / "one.png")
    with pytest.raises(cpgwalk.InvalidParameterError, match="Settings\\(robot=...\\)"):
        plot.stick_figure(two_leg_trace.to_dict())


def test_two_leg_animation(plot: Any, tmp_path: Path) -> None:
    image = pytest.importorskip("PIL.Image")
    short = cpgwalk.simulate(
        alternating(), cpgwalk.Settings(duration=0.6, robot=cpgwalk.Robot.from_file(TWO_LEGS))
    )
    path = tmp_path / "walk.gif"
    plot.animate(short, path, fps=10, dpi=40)
    with image.open(path) as gif:
        assert gif.n_frames >= 6
