"""The damage scenarios of benches/damage/ on the MuJoCo bench (python/cpgwalk/mujoco_bench):
what ``cpgwalk export mjcf --bench FILE`` carries of each (a servo's strength as its gain and
force range, a stuck knee as the joint's range, the FSRs' gain as a ``<custom>`` number) and
the ``bench FILE`` switch of a running plant."""

from __future__ import annotations

import subprocess
import sys
from importlib import import_module
from importlib.util import find_spec
from pathlib import Path

import pytest

from conftest import PYTHON_DIR, REPO, cli_binary

try:
    import cpgwalk  # noqa: F401  (the compiled package, when it is built)

    BENCH_MODULE = "cpgwalk.mujoco_bench"
except ImportError:  # the extension is not built: the subpackage stands on its own
    BENCH_MODULE = "mujoco_bench"
    sys.path.insert(0, str(PYTHON_DIR / "cpgwalk"))

calibration = import_module(BENCH_MODULE + ".calibration")
effects_mod = import_module(BENCH_MODULE + ".effects")
plant_mod = import_module(BENCH_MODULE + ".plant")
server = import_module(BENCH_MODULE + ".server")

DAMAGE = REPO / "benches" / "damage"
needs_mujoco = pytest.mark.skipif(find_spec("mujoco") is None, reason="mujoco is not installed")


def export(bench: Path | None) -> str:
    """`cpgwalk export mjcf [--bench FILE]`."""
    exe = cli_binary()
    if exe is None:
        pytest.skip("the cpgwalk CLI is not built (cargo build --profile ci --bin cpgwalk)")
    cmd = [str(exe), "export", "mjcf", *(["--bench", str(bench)] if bench else [])]
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def plant(xml: str) -> plant_mod.Plant:
    return plant_mod.Plant(
        xml, calibration.Calibration(), effects_mod.parse_effects(""), "firmata", 1
    )


def press(p: plant_mod.Plant, knee: float = 0.2, steps: int = 500) -> None:
    """Both servos on, the hip at 0 and the knee at `knee`: the foot presses on the floor."""
    for i, s in enumerate(p.servos):
        s.enabled = True
        s.command = knee if i == 1 else 0.0
    for _ in range(steps):
        p.step()


def test_bench_commands_parse() -> None:
    assert server.parse_bench_command(" bench benches/damage/weak-knee.toml ") == (
        "benches/damage/weak-knee.toml"
    )
    assert server.parse_bench_command("bench my benches/a b.toml") == "my benches/a b.toml"
    assert server.parse_bench_command("bench") is None
    assert server.parse_bench_command("silent 1") is None
    assert server.parse_command("bench x.toml") is None


@needs_mujoco
def test_the_export_carries_each_scenario() -> None:
    nominal = plant(export(None))
    assert nominal.fsr_gain == 1.0
    weak = plant(export(DAMAGE / "weak-knee.toml"))
    hip, knee = weak.servos
    assert (hip.p.kp, hip.p.stall_torque) == (nominal.servos[0].p.kp, 1.0)
    assert knee.p.kp == pytest.approx(3.5) and knee.p.stall_torque == pytest.approx(0.35)
    # The back-EMF damping stays the full servo's: the no-load speed falls with the torque.
    assert knee.p.no_load_speed == pytest.approx(0.35 * nominal.servos[1].p.no_load_speed)
    stuck = plant(export(DAMAGE / "stuck-knee.toml"))
    press(stuck, knee=1.5, steps=1500)
    # Held by the joint's range whatever commanded: MuJoCo's soft limit gives way by about
    # 0.03 rad under the servo's full 1 N·m (the kinetic model's stops by 1 mrad).
    assert 0.34 < stuck.angle(1) < 0.40
    press(nominal, knee=1.5, steps=1500)
    assert nominal.angle(1) > 1.3
    slippery = plant(export(DAMAGE / "slippery-foot.toml"))
    assert float(slippery.model.geom_friction[slippery.foot, 0]) == pytest.approx(0.1)
    heavy = plant(export(DAMAGE / "heavy-carriage.toml"))
    assert float(heavy.model.body_mass[1]) == pytest.approx(1.2)
    assert heavy.coulomb == pytest.approx(0.2)
    dead = plant(export(DAMAGE / "dead-fsr.toml"))
    assert dead.fsr_gain == 0.0
    press(dead)
    assert dead.normal_force > 1.0 and dead.fsr_counts() == (0, 0)


@needs_mujoco
def test_a_bad_fsr_gain_is_refused() -> None:
    xml = export(None).replace(
        "</mujoco>", '<custom><numeric name="fsr_gain" data="-1"/></custom></mujoco>'
    )
    with pytest.raises(plant_mod.PlantError, match="fsr_gain"):
        plant(xml)


@needs_mujoco
def test_switching_the_model_keeps_the_state_and_changes_the_bench() -> None:
    p = plant(export(None))
    press(p)
    assert min(p.fsr_counts()) > 0
    qpos, k = p.data.qpos.copy(), p.k
    p.switch_model(export(DAMAGE / "dead-fsr.toml"))
    assert (p.data.qpos == qpos).all() and p.k == k
    assert all(s.enabled for s in p.servos) and p.servos[1].command == 0.2
    p.step()
    assert p.normal_force > 1.0 and p.fsr_counts() == (0, 0)
    p.switch_model(export(DAMAGE / "weak-knee.toml"))
    assert p.servos[1].p.stall_torque == pytest.approx(0.35) and p.fsr_gain == 1.0
    one_sided = export(None).replace(
        '<joint name="x_b"', '<joint name="y_b" type="slide" axis="0 0 1"/><joint name="x_b"'
    )
    with pytest.raises(plant_mod.PlantError, match="other joints"):
        p.switch_model(one_sided)


@needs_mujoco
def test_bench_on_stdin_switches_the_running_bench(tmp_path: Path) -> None:
    """`bench FILE` on the running MuJoCo bench's stdin: a usable file is switched to and
    reported, a missing one reported and refused; the bench serves on."""
    import os
    import time

    exe = cli_binary()
    if exe is None:
        pytest.skip("the cpgwalk CLI is not built (cargo build --profile ci --bin cpgwalk)")
    env = dict(os.environ)
    env["CPGWALK_CLI"] = str(exe)
    env["PYTHONPATH"] = str(PYTHON_DIR / "cpgwalk") + os.pathsep + env.get("PYTHONPATH", "")
    errors = tmp_path / "bench.err"
    with (
        errors.open("w") as err,
        subprocess.Popen(
            [sys.executable, "-m", "mujoco_bench", "--protocol", "firmata", "--duration", "20"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            env=env,
        ) as bench,
    ):
        try:
            assert bench.stdout is not None and bench.stdin is not None
            assert bench.stdout.readline().startswith("/dev/")
            bench.stdin.write(f"bench {tmp_path / 'missing.toml'}\n")
            bench.stdin.write(f"bench {DAMAGE / 'dead-fsr.toml'}\n")
            bench.stdin.flush()
            for _ in range(200):  # the commands are read at the next steps
                if errors.read_text().count("mujoco_bench: bench") >= 2:
                    break
                time.sleep(0.05)
            assert bench.poll() is None, "the bench serves on"
        finally:
            bench.kill()
    text = errors.read_text()
    assert "missing.toml" in text and "the plant keeps its model" in text, text
    assert f"mujoco_bench: bench {DAMAGE / 'dead-fsr.toml'} at " in text, text
