"""The kinetic model (crates/dynamics) against MuJoCo on the exported MJCF of the same bench.

- The mass matrix and the bias forces equal MuJoCo's ``mj_fullM`` and ``qfrc_bias`` at random
  states (1e-10 relative), and the foot sits where MuJoCo puts the foot sphere (sign check of
  the axes).
- Without contact (hip raised) and without the rail's Coulomb friction (a constraint in
  MuJoCo, regularised in ours), the trajectory equals MuJoCo's ``Euler`` integration at the
  same step to 1e-6 rad over 2 s.
- With contact (MuJoCo's own soft contact against our compliant one), the 10 s distances of
  sinusoidal and CPG gaits agree in rank and mostly within 20 % + 5 cm; docs/dynamics.md has
  the table.
- With the one-sided rail (the carriage's height a fourth coordinate), the same for the 4×4
  mass matrix and the bias, and the carriage lifts as high as in MuJoCo.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import numpy.typing as npt
import pytest

import cpgwalk
from conftest import REPO
from cpgwalk import _cpgwalk as c

Floats = npt.NDArray[np.float64]

#: The bench with the hip too high for the foot to reach and no rail Coulomb friction.
FLIGHT = "[links]\nhip_height = 0.5\n[carriage]\ncoulomb = 0.0\n"
#: The bench with the one-sided rail: the carriage rests on its rails and may lift.
ONE_SIDED = "[carriage]\none_sided = true\n"
#: Our coordinates (x_b, θ2, θ3, y_b) in MuJoCo's qpos of the one-sided model.
ONE_SIDED_QPOS = [0, 2, 3, 1]
FRAME = 0.02


def model(bench_toml: str | None = None, timestep: float = 1e-3) -> mujoco.MjModel:
    m = mujoco.MjModel.from_xml_string(c.dynamics_export_mjcf(bench_toml))
    m.opt.timestep = timestep
    return m


def full_mass_matrix(m: mujoco.MjModel, d: mujoco.MjData) -> Floats:
    out = np.zeros((m.nv, m.nv))
    try:
        mujoco.mj_fullM(m, d, out)  # MuJoCo >= 3.4 takes the data
    except TypeError:
        mujoco.mj_fullM(m, out, d.qM)  # older: the sparse qM
    return out


def mujoco_rollout(
    m: mujoco.MjModel, commands: Floats, q0: Floats, substeps: int = 1
) -> tuple[Floats, mujoco.MjData]:
    """Steps MuJoCo `substeps` times per command row, latching the command every servo frame
    as the Rust model does; returns qpos after each command row."""
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    frame = round(FRAME / m.opt.timestep)
    out = np.empty((len(commands), m.nq))
    k = 0
    for i, u in enumerate(commands):
        for _ in range(substeps):
            if k % frame == 0:
                d.ctrl[:] = u
            mujoco.mj_step(m, d)
            k += 1
        out[i] = d.qpos
    return out, d


def test_one_sided_mass_matrix_and_bias_match_mujoco() -> None:
    m = model(ONE_SIDED)
    d = mujoco.MjData(m)
    assert [m.joint(i).name for i in range(m.njnt)] == ["x_b", "y_b", "theta2", "theta3"]
    order = ONE_SIDED_QPOS
    rng = np.random.default_rng(7)
    for _ in range(200):
        q = rng.uniform([-1.0, -math.pi, -math.pi, 0.0], [1.0, math.pi, math.pi, 0.5])
        v = rng.uniform(-8.0, 8.0, 4)
        d.qpos[order] = q
        d.qvel[order] = v
        mujoco.mj_forward(m, d)
        mass = full_mass_matrix(m, d)[np.ix_(order, order)]
        ours = c.dynamics_mass_matrix(q, ONE_SIDED)
        assert np.abs(ours - mass).max() <= 1e-10 * np.abs(mass).max()
        bias = c.dynamics_bias(q, v, ONE_SIDED)
        assert np.abs(bias - d.qfrc_bias[order]).max() <= 1e-10 * np.abs(d.qfrc_bias).max()
    with pytest.raises(cpgwalk.InvalidParameterError):
        c.dynamics_mass_matrix([0.0, 0.1, 0.2], ONE_SIDED)


def sinusoids(g: tuple[float, ...], steps: int, dt: float = 1e-3) -> Floats:
    """Hip and knee sinusoids: offsets, amplitudes, frequency (Hz), knee phase."""
    t = np.arange(steps) * dt
    w = 2 * np.pi * g[4] * t
    return np.stack([g[0] + g[1] * np.sin(w), g[2] + g[3] * np.sin(w + g[5])], axis=1)


def test_mass_matrix_bias_and_foot_match_mujoco_at_random_states() -> None:
    rng = np.random.default_rng(2026)
    for bench in (None, FLIGHT):
        m = model(bench)
        d = mujoco.MjData(m)
        foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "foot")
        hip = 0.5 if bench else 0.18
        for _ in range(200):
            q = rng.uniform([-1.0, -math.pi, -math.pi], [1.0, math.pi, math.pi])
            v = rng.uniform(-8.0, 8.0, 3)
            d.qpos[:] = q
            d.qvel[:] = v
            mujoco.mj_forward(m, d)
            mass = full_mass_matrix(m, d)
            ours = c.dynamics_mass_matrix(list(q), bench)
            assert np.abs(ours - mass).max() <= 1e-10 * np.abs(mass).max()
            bias = c.dynamics_bias(list(q), list(v), bench)
            assert np.abs(bias - d.qfrc_bias).max() <= 1e-10 * np.abs(d.qfrc_bias).max()
            # The foot sphere's centre: our (x, y) is MuJoCo's (x, z).
            x_f = q[0] + 0.1 * math.sin(q[1]) + 0.1 * math.sin(q[1] - q[2])
            y_f = hip - 0.1 * math.cos(q[1]) - 0.1 * math.cos(q[1] - q[2])
            assert d.geom_xpos[foot] == pytest.approx([x_f, 0.0, y_f], abs=1e-12)


@pytest.mark.parametrize(
    ("substeps", "gait", "q0"),
    [
        (1, (0.3, 0.6, 1.0, 0.6, 1.3, 1.0), (0.0, 0.2, 0.6)),
        (1, (-0.2, 1.2, 1.2, 1.0, 2.7, -2.0), (0.05, -0.4, 1.0)),
        (8, (0.4, 0.8, 0.9, 0.8, 1.9, 0.5), (0.0, 0.45, 0.0)),
    ],
)
def test_flight_trajectory_matches_mujoco_euler(
    substeps: int, gait: tuple[float, ...], q0: tuple[float, float, float]
) -> None:
    commands = sinusoids(gait, 2000)
    ours = c.dynamics_rollout(commands, dt=1e-3, substeps=substeps, bench_toml=FLIGHT, q0=q0)
    theirs, d = mujoco_rollout(model(FLIGHT, 1e-3 / substeps), commands, np.array(q0), substeps)
    assert d.ncon == 0 and np.all(ours["normal"] == 0.0)
    # The motion is not trivial: the servos saturate and the carriage moves.
    assert np.abs(ours["torque"]).max() > 0.9
    assert np.ptp(theirs[:, 0]) > 1e-3
    error = np.abs(ours["q"] - theirs).max(axis=0)
    assert error[1] <= 1e-6 and error[2] <= 1e-6, error
    assert error[0] <= 1e-6, error


NAMED = {
    "push": (0.45, 0.3, 0.5, 0.5, 1.0, 1.5),
    "shuffle": (0.5, 0.2, 0.3, 0.3, 1.5, 0.0),
    "stride": (0.2, 0.5, 0.8, 0.8, 1.0, 3.0),
}


def random_gaits(n: int) -> list[tuple[float, ...]]:
    rng = np.random.default_rng(13)
    lo = [0.0, 0.1, 0.2, 0.1, 0.5, -3.1]
    hi = [0.7, 0.5, 1.0, 0.8, 2.5, 3.1]
    return [tuple(float(x) for x in rng.uniform(lo, hi)) for _ in range(n)]


def cpg_commands(name: str) -> Floats:
    """The CPG's commanded angles of a gait (the example genome or a docs/reproduction
    file), one pair per 1 ms step of the 10 s rollout."""
    genome = (
        cpgwalk.Genome.example()
        if name == "example"
        else cpgwalk.load_gait(REPO / "docs" / "reproduction" / f"{name}.json").genome
    )
    trace = cpgwalk.simulate(genome)
    return np.stack([trace["theta2_cmd"][:-1], trace["theta3_cmd"][:-1]], axis=1)


def distances(gait: tuple[float, ...] | Floats) -> tuple[float, float]:
    """The 10 s distance in our model (1 ms commands, 8 substeps) and in MuJoCo (1 ms), for
    sinusoid parameters or a (10 000, 2) array of commands."""
    commands = sinusoids(gait, 10_000) if isinstance(gait, tuple) else gait
    ours = c.dynamics_rollout(commands, dt=1e-3, substeps=8)["q"][-1, 0]
    start = np.array([0.0, math.acos(0.9), 0.0])
    theirs, _ = mujoco_rollout(model(), commands, start)
    return float(ours), float(theirs[-1, 0])


def within(ours: float, theirs: float) -> bool:
    return abs(ours - theirs) <= 0.2 * abs(theirs) + 0.05


@pytest.mark.parametrize("name", sorted(NAMED))
def test_named_gaits_walk_as_far_as_in_mujoco(name: str) -> None:
    ours, theirs = distances(NAMED[name])
    assert within(ours, theirs), (ours, theirs)


@pytest.mark.parametrize(
    "name",
    [
        "example",
        "exp2_best",
        "exp3_best",
        pytest.param(
            "exp1_best",
            marks=pytest.mark.xfail(
                strict=True, reason="-0.44 m against MuJoCo's -0.23 m (docs/dynamics.md)"
            ),
        ),
    ],
)
def test_cpg_gaits_walk_as_far_as_in_mujoco(name: str) -> None:
    ours, theirs = distances(cpg_commands(name))
    assert within(ours, theirs), (ours, theirs)


@pytest.mark.parametrize("name", ["push", "example", "exp2_best"])
def test_one_sided_rail_lifts_and_walks_as_in_mujoco(name: str) -> None:
    cpg = name in ("example", "exp2_best")
    commands = cpg_commands(name) if cpg else sinusoids(NAMED[name], 10_000)
    ours = c.dynamics_rollout(commands, dt=1e-3, substeps=8, bench_toml=ONE_SIDED)
    start = np.array([0.0, 0.0, math.acos(0.9), 0.0])
    theirs, _ = mujoco_rollout(model(ONE_SIDED), commands, start)
    assert within(ours["q"][-1, 0], theirs[-1, 0]), (ours["q"][-1, 0], theirs[-1, 0])
    # The servos press the foot harder than the robot weighs: the carriage lifts, by as much
    # in both models.
    lift, their_lift = ours["lift"][:, 0].max(), theirs[:, 1].max()
    assert lift > 5e-3
    assert lift == pytest.approx(their_lift, rel=0.25)


def test_random_gaits_rank_as_in_mujoco() -> None:
    pairs = np.array([distances(g) for g in random_gaits(16)])
    moving = np.abs(pairs[:, 1]) > 0.1
    assert moving.sum() >= 10
    ours, theirs = pairs[moving, 0], pairs[moving, 1]
    rank = lambda a: np.argsort(np.argsort(a))  # noqa: E731
    rho = np.corrcoef(rank(ours), rank(theirs))[0, 1]
    assert rho >= 0.8, rho
    # Not yet every gait within 20 % + 5 cm (docs/dynamics.md: 10 of 13): at least 2/3.
    assert np.mean([within(o, t) for o, t in zip(ours, theirs, strict=True)]) >= 2 / 3
