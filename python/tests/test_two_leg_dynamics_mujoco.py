"""Two legs on one carriage in the kinetic model (dynamics::DynamicTwoLegs) against MuJoCo on
the exported two-leg MJCF of the same bench (dynamics::mjcf_two_legs).

- The 5×5 mass matrix and the bias forces equal MuJoCo's ``mj_fullM`` and ``qfrc_bias`` at
  random states (1e-10 relative), and both feet sit where MuJoCo puts the foot spheres.
- The feet collide with the ground only, not with each other.
- Without contact (hips raised) and without the rail's Coulomb friction, the trajectory
  equals MuJoCo's ``Euler`` integration at the same step to 1e-6 over 2 s.
- With contact, the 10 s distances of sinusoidal gaits (the second leg lagging the first)
  and of two-leg CPG gaits agree in rank and mostly within 20 % + 5 cm; docs/dynamics.md
  ("Two legs") has the table.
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

HIPS = (0.06, -0.06)
#: The hips too high for the feet to reach and no rail Coulomb friction.
FLIGHT = "[links]\nhip_height = 0.5\n[carriage]\ncoulomb = 0.0\n"
FRAME = 0.02
JOINTS = ["x_b", "theta2_1", "theta3_1", "theta2_2", "theta3_2"]


def model(
    bench_toml: str | None = None, timestep: float = 1e-3, hips: tuple[float, float] = HIPS
) -> mujoco.MjModel:
    m = mujoco.MjModel.from_xml_string(c.dynamics_export_mjcf_two_legs(hips, bench_toml))
    m.opt.timestep = timestep
    return m


def full_mass_matrix(m: mujoco.MjModel, d: mujoco.MjData) -> Floats:
    out = np.zeros((m.nv, m.nv))
    try:
        mujoco.mj_fullM(m, d, out)  # MuJoCo >= 3.4 takes the data
    except TypeError:
        mujoco.mj_fullM(m, out, d.qM)
    return out


def mujoco_rollout(
    m: mujoco.MjModel, commands: Floats, q0: Floats, substeps: int = 1
) -> tuple[Floats, mujoco.MjData]:
    """MuJoCo `substeps` steps per command row, the command latched every servo frame."""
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


def test_the_export_has_one_carriage_and_two_legs() -> None:
    m = model()
    assert [m.joint(i).name for i in range(m.njnt)] == JOINTS
    assert [m.actuator(i).name for i in range(m.nu)] == ["hip_1", "knee_1", "hip_2", "knee_2"]
    # The carriage's and both legs' mass, counted once each.
    one = mujoco.MjModel.from_xml_string(c.dynamics_export_mjcf())
    legs = sum(one.body_mass[2:])
    assert sum(m.body_mass) == pytest.approx(one.body_mass[1] + 2 * legs, rel=1e-14)
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        c.dynamics_export_mjcf_two_legs(HIPS, "[carriage]\none_sided = true\n")
    assert e.value.field == "carriage.one_sided"


def test_mass_matrix_bias_and_feet_match_mujoco_at_random_states() -> None:
    rng = np.random.default_rng(2027)
    worst_m, worst_b = 0.0, 0.0
    for bench in (None, FLIGHT):
        m = model(bench)
        d = mujoco.MjData(m)
        feet = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"foot_{n}") for n in (1, 2)]
        for _ in range(200):
            q = rng.uniform([-1.0] + [-math.pi] * 4, [1.0] + [math.pi] * 4)
            v = rng.uniform(-8.0, 8.0, 5)
            d.qpos[:] = q
            d.qvel[:] = v
            mujoco.mj_forward(m, d)
            mass = full_mass_matrix(m, d)
            ours = c.dynamics_two_leg_mass_matrix(list(q), bench)
            worst_m = max(worst_m, np.abs(ours - mass).max() / np.abs(mass).max())
            bias = c.dynamics_two_leg_bias(list(q), list(v), bench)
            worst_b = max(worst_b, np.abs(bias - d.qfrc_bias).max() / np.abs(d.qfrc_bias).max())
            ours_feet = c.dynamics_two_leg_feet(list(q), HIPS, bench)
            for i, g in enumerate(feet):
                # Our (x, y) is MuJoCo's (x, z).
                assert d.geom_xpos[g][[0, 2]] == pytest.approx(ours_feet[i], abs=1e-12)
                assert d.geom_xpos[g][1] == 0.0
    print(f"mass matrix {worst_m:.2e}, bias {worst_b:.2e} (largest relative difference)")
    assert worst_m <= 1e-10 and worst_b <= 1e-10


def test_the_feet_do_not_collide_with_each_other() -> None:
    # Both hips at one place and both legs in one pose in the air: the feet overlap.
    m = model(FLIGHT, hips=(0.0, 0.0))
    d = mujoco.MjData(m)
    d.qpos[:] = [0.0, 0.3, 0.4, 0.3, 0.4]
    mujoco.mj_forward(m, d)
    assert d.ncon == 0
    # On the ground both feet touch it, each in a contact of its own with the plane.
    m = model()
    d = mujoco.MjData(m)
    d.qpos[:] = [0.0, math.acos(0.9) - 0.02, 0.0, math.acos(0.9) - 0.02, 0.0]
    mujoco.mj_forward(m, d)
    ground = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ground")
    pairs = {
        tuple(sorted((int(d.contact[i].geom1), int(d.contact[i].geom2)))) for i in range(d.ncon)
    }
    assert len(pairs) == 2 and all(ground in p for p in pairs)


def sinusoids(g: tuple[float, ...], lag: float, steps: int, dt: float = 1e-3) -> Floats:
    """Both legs' hip and knee sinusoids `(hip offset, amplitude, knee offset, amplitude, Hz,
    knee phase)`, the second leg `lag` periods behind the first: (steps, 4)."""
    t = np.arange(steps) * dt

    def leg(shift: float) -> list[Floats]:
        w = 2 * np.pi * g[4] * t - 2 * np.pi * shift
        return [g[0] + g[1] * np.sin(w), g[2] + g[3] * np.sin(w + g[5])]

    return np.stack(leg(0.0) + leg(lag), axis=1)


@pytest.mark.parametrize(
    ("substeps", "gait", "lag", "q0"),
    [
        (1, (0.3, 0.6, 1.0, 0.6, 1.3, 1.0), 0.5, (0.0, 0.2, 0.6, -0.3, 0.1)),
        (1, (-0.2, 1.2, 1.2, 1.0, 2.7, -2.0), 0.25, (0.05, -0.4, 1.0, 0.5, 0.2)),
        (8, (0.4, 0.8, 0.9, 0.8, 1.9, 0.5), 0.3, (0.0, 0.45, 0.0, 0.45, 0.0)),
    ],
)
def test_flight_trajectory_matches_mujoco_euler(
    substeps: int, gait: tuple[float, ...], lag: float, q0: tuple[float, ...]
) -> None:
    commands = sinusoids(gait, lag, 2000)
    ours = c.dynamics_two_leg_rollout(
        commands, HIPS, dt=1e-3, substeps=substeps, bench_toml=FLIGHT, q0=list(q0)
    )
    theirs, d = mujoco_rollout(model(FLIGHT, 1e-3 / substeps), commands, np.array(q0), substeps)
    assert d.ncon == 0 and np.all(ours["normal"] == 0.0)
    assert np.abs(ours["torque"]).max() > 0.9
    assert np.ptp(theirs[:, 0]) > 1e-3
    error = np.abs(ours["q"] - theirs).max(axis=0)
    print(f"largest differences {error}")
    assert np.all(error <= 1e-6), error


#: Sinusoid gaits (as in test_dynamics_mujoco.py) with the second leg's lag.
NAMED = {
    "push, in phase": ((0.45, 0.3, 0.5, 0.5, 1.0, 1.5), 0.0),
    "push, alternating": ((0.45, 0.3, 0.5, 0.5, 1.0, 1.5), 0.5),
    "stride, alternating": ((0.2, 0.5, 0.8, 0.8, 1.0, 3.0), 0.5),
    "shuffle, quarter": ((0.5, 0.2, 0.3, 0.3, 1.5, 0.0), 0.25),
}


def random_gaits(n: int) -> list[tuple[tuple[float, ...], float]]:
    rng = np.random.default_rng(14)
    lo = [0.0, 0.1, 0.2, 0.1, 0.5, -3.1]
    hi = [0.7, 0.5, 1.0, 0.8, 2.5, 3.1]
    return [
        (tuple(float(x) for x in rng.uniform(lo, hi)), float(rng.uniform(0.0, 1.0)))
        for _ in range(n)
    ]


def cpg_commands(genome: cpgwalk.Genome, robot: str) -> Floats:
    """A two-leg genome's commanded angles on the kinematic model, (10 000, 4)."""
    settings = cpgwalk.Settings(robot=cpgwalk.Robot.from_file(REPO / "robots" / robot))
    trace = cpgwalk.simulate(genome, settings)
    names = ["theta2_cmd", "theta3_cmd", "leg2.theta2_cmd", "leg2.theta3_cmd"]
    return np.stack([trace[n][:-1] for n in names], axis=1)


def distances(commands: Floats) -> tuple[float, float, float]:
    """The 10 s distance in our model (1 ms commands, 8 substeps) and in MuJoCo (1 ms), and
    the fraction of the time both our feet are in stance."""
    ours = c.dynamics_two_leg_rollout(commands, HIPS, dt=1e-3, substeps=8)
    a = math.acos(0.9)
    theirs, _ = mujoco_rollout(model(), commands, np.array([0.0, a, 0.0, a, 0.0]))
    both = float(np.mean(ours["stance"].min(axis=1)))
    return float(ours["q"][-1, 0]), float(theirs[-1, 0]), both


def within(ours: float, theirs: float) -> bool:
    return abs(ours - theirs) <= 0.2 * abs(theirs) + 0.05


@pytest.mark.parametrize("name", list(NAMED))
def test_named_gaits_walk_as_far_as_in_mujoco(name: str) -> None:
    gait, lag = NAMED[name]
    ours, theirs, both = distances(sinusoids(gait, lag, 10_000))
    print(f"{name}: ours {ours:.3f} m, MuJoCo {theirs:.3f} m, both feet down {both:.2f}")
    assert within(ours, theirs), (ours, theirs)


@pytest.mark.parametrize(
    ("robot", "phase"), [("two-legs-phase.toml", 0.5), ("two-legs.toml", 0.25)]
)
def test_cpg_gaits_walk_as_far_as_in_mujoco(robot: str, phase: float) -> None:
    genome = cpgwalk.Genome.example().with_legs(phase=phase, coupling=0.0)
    ours, theirs, both = distances(cpg_commands(genome, robot))
    print(f"example, {robot}, phase {phase}: ours {ours:.3f} m, MuJoCo {theirs:.3f} m, {both:.2f}")
    assert within(ours, theirs), (ours, theirs)


def test_random_gaits_rank_as_in_mujoco() -> None:
    rows = []
    for gait, lag in random_gaits(16):
        rows.append(distances(sinusoids(gait, lag, 10_000)))
        ours, theirs, both = rows[-1]
        shown = ", ".join(f"{x:.2f}" for x in gait)
        print(f"| {shown} | {lag:.2f} | {ours:.3f} | {theirs:.3f} | {both:.2f} |")
    table = np.array(rows)
    moving = np.abs(table[:, 1]) > 0.1
    assert moving.sum() >= 10
    ours, theirs, both = table[moving, 0], table[moving, 1], table[moving, 2]
    rank = lambda a: np.argsort(np.argsort(a))  # noqa: E731
    rho = np.corrcoef(rank(ours), rank(theirs))[0, 1]
    ok = np.array([within(o, t) for o, t in zip(ours, theirs, strict=True)])
    # Gaits that stand on both feet most of the time are a tug of war between the feet,
    # which the two contact models decide differently (docs/dynamics.md, "Two legs").
    single = both < 0.5
    rho_single = np.corrcoef(rank(ours[single]), rank(theirs[single]))[0, 1]
    print(
        f"rank correlation {rho:.3f} ({rho_single:.3f} without double stance), "
        f"within 20 % + 5 cm: {ok.sum()} of {moving.sum()}"
    )
    assert rho >= 0.7, rho
    assert rho_single >= 0.8, rho_single
    assert ok.mean() >= 2 / 3


def test_simulate_runs_two_legs_on_the_kinetic_model() -> None:
    """`simulate` with a two-leg robot on the dynamic model is the two-leg model stepped on
    the CPGs' commands, to the bit; the dynamic and leg2 columns come from it."""
    robot = cpgwalk.Robot.from_file(REPO / "robots" / "two-legs.toml")
    settings = cpgwalk.Settings(model="dynamic", robot=robot, duration=2.0)
    trace = cpgwalk.simulate(cpgwalk.Genome.example().with_legs(phase=0.5), settings)
    names = ["theta2_cmd", "theta3_cmd", "leg2.theta2_cmd", "leg2.theta3_cmd"]
    commands = np.stack([trace[n][1:] for n in names], axis=1)
    ours = c.dynamics_two_leg_rollout(commands, (0.06, -0.06), dt=1e-3, substeps=8)
    assert np.array_equal(trace["x_b"][1:], ours["q"][:, 0])
    assert np.array_equal(trace["leg2.theta3"][1:], ours["q"][:, 4])
    assert np.array_equal(trace["f_normal"][1:], ours["normal"][:, 0])
    assert np.array_equal(trace["leg2.y_foot"][1:], ours["feet"][:, 3])
    assert np.array_equal(trace["leg2.stance"][1:], ours["stance"][:, 1] == 1.0)
    assert trace["leg2.stance"].any() and trace["stance"].any()
