"""The MuJoCo bench (python/cpgwalk/mujoco_bench): its wire codecs against the protocol
specifications' own examples, the board's and the bus's answers, the effects file's checks,
the servo model, and end to end: the real CLI's `cpgwalk run` walking a gait on it over a
pty, through Firmata and through Dynamixel, on the hand-written MJCF and on the export.
"""

from __future__ import annotations

import json
import math
import os
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import PYTHON_DIR, REPO, cli_binary

try:
    import cpgwalk  # noqa: F401  (the compiled package, when it is built)

    BENCH_MODULE = "cpgwalk.mujoco_bench"
    BENCH_PATH = str(PYTHON_DIR)
except ImportError:  # the extension is not built: the subpackage stands on its own
    BENCH_MODULE = "mujoco_bench"
    BENCH_PATH = str(PYTHON_DIR / "cpgwalk")
    sys.path.insert(0, BENCH_PATH)
from importlib import import_module
from importlib.util import find_spec

calibration = import_module(BENCH_MODULE + ".calibration")
dxl = import_module(BENCH_MODULE + ".dynamixel")
effects_mod = import_module(BENCH_MODULE + ".effects")
fm = import_module(BENCH_MODULE + ".firmata")
plant_mod = import_module(BENCH_MODULE + ".plant")
server = import_module(BENCH_MODULE + ".server")

GAIT = REPO / "docs" / "reproduction" / "exp2_best.json"
#: The plant's tests need MuJoCo (python/requirements-test.txt has it); the codecs' do not.
needs_mujoco = pytest.mark.skipif(find_spec("mujoco") is None, reason="mujoco is not installed")
BENCH_XML = PYTHON_DIR / "cpgwalk" / "mujoco_bench" / "bench.xml"


def h(text: str) -> bytes:
    return bytes.fromhex(text)


# ---- Dynamixel Protocol 2.0 --------------------------------------------------------------


def test_crc16_matches_the_emanual_examples_and_the_check_value() -> None:
    # Ping ID 1, its status (model 1030, firmware 38) and a READ of Present Position, from
    # the e-manual; "123456789" is the CRC-16/BUYPASS check value.
    assert dxl.crc16(h("FFFFFD0001030001")) == 0x4E19
    assert dxl.crc16(h("FFFFFD00010700550006042 6".replace(" ", ""))) == 0x5D65
    assert dxl.crc16(h("FFFFFD000107000284000400")) == 0x151D
    assert dxl.crc16(b"123456789") == 0xFEE8


def test_sync_write_packet_is_the_emanual_example() -> None:
    # Goal Position 150 for ID 1 and 170 for ID 2.
    params = h("74000400") + h("0196000000") + h("02AA000000")
    wire = dxl.encode_instruction(dxl.BROADCAST_ID, dxl.SYNC_WRITE, params)
    assert wire == h("FFFFFD00FE1100837400040001960000 0002AA0000008287".replace(" ", ""))
    (packet,) = dxl.InstructionParser().feed(b"\x00\x12garbage" + wire)
    assert (packet.ident, packet.instruction, packet.params, packet.crc_ok) == (
        0xFE,
        0x83,
        params,
        True,
    )


def test_stuffing_round_trips_and_is_counted_in_the_length() -> None:
    assert dxl.stuff(h("03FFFFFD")) == h("03FFFFFDFD")
    rng = random.Random(4)
    for _ in range(500):
        body = bytes(rng.choice((0xFF, 0xFD, 0x00, rng.randrange(256))) for _ in range(20))
        assert dxl.unstuff(dxl.stuff(body)) == body
        wire = dxl.encode_instruction(3, dxl.WRITE, body)
        assert int.from_bytes(wire[5:7], "little") == len(wire) - 7
        (packet,) = dxl.InstructionParser().feed(wire)
        assert packet.crc_ok and packet.params == body


def test_parser_splits_packets_across_reads_and_flags_a_bad_crc() -> None:
    wire = dxl.encode_instruction(1, dxl.PING) + dxl.encode_instruction(2, dxl.READ, h("84000400"))
    parser = dxl.InstructionParser()
    got = [p for b in wire for p in parser.feed(bytes((b,)))]
    assert [(p.ident, p.instruction) for p in got] == [(1, dxl.PING), (2, dxl.READ)]
    bad = bytearray(dxl.encode_instruction(1, dxl.PING))
    bad[-1] ^= 0x01
    (packet,) = dxl.InstructionParser().feed(bytes(bad))
    assert not packet.crc_ok


class Recorder:
    """The bus's callbacks, recording the writes."""

    def __init__(self) -> None:
        self.writes: list[tuple[int, int, int]] = []

    def before_read(self, dev: object) -> None:
        pass

    def after_write(self, dev: dxl.Device, address: int, size: int) -> None:
        self.writes.append((dev.ident, address, size))


def bus() -> tuple[dxl.DynamixelBus, Recorder]:
    rec = Recorder()
    devices = [
        dxl.Device(lambda: dxl.servo_defaults(1, 57600), dxl.SERVO_READ_ONLY),
        dxl.Device(lambda: dxl.servo_defaults(2, 57600), dxl.SERVO_READ_ONLY),
        dxl.Device(lambda: dxl.node_defaults(100), dxl.NODE_READ_ONLY),
    ]
    return dxl.DynamixelBus(devices, rec.before_read, rec.after_write), rec


def statuses(replies: list[tuple[float, bytes]]) -> list[tuple[int, int, bytes]]:
    """(id, error, params) of status packets, checked for their framing and CRC."""
    out = []
    for _, wire in replies:
        assert wire[:4] == dxl.HEADER and wire[7] == dxl.STATUS
        assert dxl.crc16(wire[:-2]) == int.from_bytes(wire[-2:], "little")
        body = dxl.unstuff(wire[7:-2])
        out.append((wire[4], body[1], body[2:]))
    return out


def test_bus_answers_ping_read_write_and_sync_read_in_id_order() -> None:
    b, rec = bus()
    (ping,) = statuses(b.receive(dxl.encode_instruction(1, dxl.PING)))
    assert ping == (1, 0, (1020).to_bytes(2, "little") + bytes((46,)))
    (node,) = statuses(b.receive(dxl.encode_instruction(100, dxl.PING)))
    assert node[2][:2] == (0x5043).to_bytes(2, "little")
    # Torque on, then a goal: acknowledged, and the plant hears of both.
    assert statuses(b.receive(dxl.encode_instruction(1, dxl.WRITE, h("400001")))) == [(1, 0, b"")]
    goal = (2100).to_bytes(4, "little")
    assert statuses(b.receive(dxl.encode_instruction(1, dxl.WRITE, h("7400") + goal))) == [
        (1, 0, b"")
    ]
    assert rec.writes == [(1, 64, 1), (1, 116, 4)]
    # EEPROM is locked while the torque is on; a goal outside the position limits is refused.
    (locked,) = statuses(b.receive(dxl.encode_instruction(1, dxl.WRITE, h("0B0004"))))
    assert locked[1] == dxl.ACCESS
    far = (5000).to_bytes(4, "little")
    assert statuses(b.receive(dxl.encode_instruction(1, dxl.WRITE, h("7400") + far)))[0][1] == (
        dxl.DATA_LIMIT
    )
    (read,) = statuses(b.receive(dxl.encode_instruction(1, dxl.READ, h("74000400"))))
    assert read == (1, 0, goal)
    # SYNC READ: one status per listed ID, in the listed order; the default 500 µs delay.
    replies = b.receive(dxl.encode_instruction(0xFE, dxl.SYNC_READ, h("74000400") + h("0201")))
    assert [s[0] for s in statuses(replies)] == [2, 1]
    assert all(delay == pytest.approx(500e-6) for delay, _ in replies)
    # Broadcast WRITE and SYNC WRITE: no answer.
    assert b.receive(dxl.encode_instruction(0xFE, dxl.WRITE, h("4100") + b"\x01")) == []
    assert b.receive(dxl.encode_instruction(0xFE, dxl.SYNC_WRITE, h("40000100") + h("0100"))) == []
    # A corrupted packet to ID 2: a CRC error status.
    bad = bytearray(dxl.encode_instruction(2, dxl.PING))
    bad[-2] ^= 0xFF
    assert statuses(b.receive(bytes(bad)))[0][:2] == (2, dxl.CRC_ERROR)
    # Status Return Level 1: a WRITE is no longer answered, a READ is.
    b.receive(dxl.encode_instruction(2, dxl.WRITE, h("4400") + b"\x01"))
    assert b.receive(dxl.encode_instruction(2, dxl.WRITE, h("4100") + b"\x01")) == []
    assert len(b.receive(dxl.encode_instruction(2, dxl.READ, h("41000100")))) == 1


# ---- StandardFirmata -----------------------------------------------------------------------


def board() -> tuple[fm.FirmataBoard, list[tuple[int, int | None]]]:
    servos: list[tuple[int, int | None]] = []
    b = fm.FirmataBoard(lambda channel: 100 + channel, lambda pin, us: servos.append((pin, us)))
    return b, servos


def answer(b: fm.FirmataBoard, data: str) -> bytes:
    out = bytearray()
    b.receive(h(data), out)
    return bytes(out)


def test_firmata_version_firmware_capabilities_and_mapping() -> None:
    b, _ = board()
    assert answer(b, "F9") == h("F90205")
    firmware = answer(b, "F079F7")
    assert firmware[:6] == h("F07902055300") and firmware[-1] == 0xF7
    name = firmware[4:-1]
    assert "".join(chr(name[i] | name[i + 1] << 7) for i in range(0, len(name), 2)) == (
        "StandardFirmata"
    )
    caps = answer(b, "F06BF7")
    pins = caps[2:-1].split(b"\x7f")[:-1]
    assert len(pins) == 20 and pins[0] == b"" and pins[1] == b""
    modes = [dict(zip(p[::2], p[1::2], strict=True)) for p in pins]
    assert modes[9][fm.SERVO] == 14 and modes[9][fm.PWM] == 8 and fm.SERVO in modes[10]
    assert modes[14][fm.ANALOG] == 10 and fm.SERVO not in modes[14]
    assert answer(b, "F069F7") == h("F06A" + "7F" * 14 + "000102030405" + "F7")


def test_firmata_servo_config_and_writes_in_microseconds_and_degrees() -> None:
    b, servos = board()
    # SERVO_CONFIG pin 9, 544–2400 µs (the guide's example), then writes.
    assert answer(b, "F07009200460 12F7".replace(" ", "")) == b""
    assert servos[-1] == (9, 1500)
    answer(b, "E95C0B")  # 1500 µs
    answer(b, "E95A00")  # 90° → 544 + 90·1856/180
    assert servos[-2:] == [(9, 1500), (9, 1472)]
    answer(b, "E97F7F")  # 16383 µs: clamped to the maximum
    assert servos[-1] == (9, 2400)
    answer(b, "F06F09" + "4C0B" + "F7")  # EXTENDED_ANALOG 1484 µs
    assert servos[-1] == (9, 1484)
    # SERVO_CONFIG with 1000–2000 µs: limits in 4 µs steps.
    answer(b, "F0700A" + "6807" + "5017" + "F7")
    answer(b, "EA0000")  # 0° → the minimum
    assert servos[-1] == (10, 1000)
    # SET_PIN_MODE OUTPUT detaches.
    answer(b, "F40901")
    assert servos[-1] == (9, None)


def test_firmata_analog_reporting_follows_the_sampling_interval() -> None:
    b, _ = board()
    # ANALOG mode on A1 (pin 15) turns its reporting on and sends its value at once.
    assert answer(b, "F40F02") == fm.encode_analog(1, 101)
    answer(b, "C001")  # A0 too
    answer(b, "F07A0200F7")  # 2 ms
    out = bytearray()
    for ms in range(0, 20):
        b.tick(float(ms), out)
    parsed = [(out[i] & 0x0F, out[i + 1] | out[i + 2] << 7) for i in range(0, len(out), 3)]
    assert parsed == [(0, 100), (1, 101)] * 10
    assert fm.encode_analog(1, 1023) == h("E17F07")
    answer(b, "FF")  # SYSTEM_RESET: reporting off
    out.clear()
    b.tick(100.0, out)
    assert out == b""


def test_firmata_parser_skips_stray_bytes_and_interrupted_messages() -> None:
    p = fm.HostParser()
    msgs = p.feed(h("1234E9") + h("F9") + h("F07A02F0") + h("79F7") + h("E90102"))
    assert [(m.command, m.data) for m in msgs] == [
        (0xF9, b""),
        (0xF0, b"\x79"),
        (0xE9, b"\x01\x02"),
    ]
    assert p.skipped == 2


# ---- The effects and calibration files ------------------------------------------------------


def test_effects_default_off_and_bad_values_name_their_key() -> None:
    e = effects_mod.parse_effects("")
    assert e == effects_mod.Effects()
    assert e.servo.backlash_deg == 0 and not e.rail.active and e.ir.curve == "calibration"
    full = effects_mod.parse_effects(
        "[servo]\nbacklash_deg = 1.0\nlatency_ms = 5\n[servo.knee]\nzero_offset_deg = -2\n"
        '[rail]\nstatic_n = 0.3\ncoulomb_n = 0.2\n[ir]\ncurve = "datasheet"\nnoise_v = 0.01\n'
        "[fsr]\ngain_drift_per_min = 0.05\n[angle]\nnoise_deg = 0.1\n"
    )
    assert full.servo.zero_offset_deg == (0.0, -2.0) and full.rail.active
    for text, key in [
        ("[servo]\nbacklash_deg = -1", "servo.backlash_deg"),
        ("[servo]\nframe_ms = 0.5", "servo.frame_ms"),
        ("[servo]\nbacklash = 1", "servo.backlash"),
        ("[rail]\nstatic_n = 0.1\ncoulomb_n = 0.2", "rail.static_n"),
        ('[ir]\ncurve = "linear"', "ir.curve"),
        ("[fsr]\nnoise_v = nan", "fsr.noise_v"),
        ("[servo.hip]\nzero_offset_deg = true", "servo.hip.zero_offset_deg"),
        ("[motor]\nx = 1", "[motor]"),
    ]:
        with pytest.raises(
            effects_mod.EffectsError, match=key.replace("[", r"\[").replace("]", r"\]")
        ):
            effects_mod.parse_effects(text)


def test_calibration_reads_the_hosts_keys() -> None:
    cal = calibration.parse_calibration(
        '[hip]\ndirection = "reversed"\nzero_offset_rad = 0.1\n[firmata]\nhip_pin = 5\n'
        "[dynamixel]\nknee_id = 7\n[rail]\nir_sensor_x_m = 0.5\n"
    )
    assert cal.hip_pin == 5 and cal.knee_id == 7 and cal.ir_sensor_x_m == 0.5
    assert cal.hip.model_angle(cal.hip.servo_angle(0.3)) == pytest.approx(0.3)
    assert cal.hip.servo_angle(0.3) == pytest.approx(-0.2)
    # The stock IR curve at 70 cm: 0.4834 V, 99 counts (as the host reads them).
    stock = calibration.Calibration()
    assert stock.adc.counts(stock.proximity.volts(70.0)) == 99
    with pytest.raises(calibration.CalibrationError, match="firmata.knee_pin"):
        calibration.parse_calibration("[firmata]\nknee_pin = 40\n")


@pytest.mark.parametrize(
    ("flag", "text", "named"),
    [
        ("--effects", "[servo]\ndeadband_deg = 99\n", "servo.deadband_deg"),
        ("--calibration", "[dynamixel]\nsensor_id = 300\n", "dynamixel.sensor_id"),
        ("--mjcf", "<mujoco><worldbody/></mujoco>", "x_b"),
    ],
)
def test_bad_files_exit_2_naming_the_key(tmp_path: Path, flag: str, text: str, named: str) -> None:
    if flag == "--mjcf" and find_spec("mujoco") is None:
        pytest.skip("mujoco is not installed")
    bad = tmp_path / "bad"
    bad.write_text(text)
    cmd = [sys.executable, "-m", BENCH_MODULE, "--protocol", "dynamixel", "--mjcf", "bench"]
    run = subprocess.run(
        [*cmd, flag, str(bad)],
        capture_output=True,
        text=True,
        env=bench_env(),
        timeout=60,
        check=False,
    )
    assert run.returncode == 2 and named in run.stderr and run.stdout == ""
    missing = subprocess.run(
        [*cmd, flag, str(tmp_path / "missing")],
        capture_output=True,
        text=True,
        env=bench_env(),
        timeout=60,
        check=False,
    )
    assert missing.returncode == 2 and flag in missing.stderr


def test_silent_commands_parse() -> None:
    assert server.parse_command(" silent 1.5 ") == 1.5
    assert server.parse_command("silent") is None
    assert server.parse_command("silent -1") is None
    assert server.parse_command("loud 1") is None


# ---- The servo model and the plant ---------------------------------------------------------


def servo(**overrides: float) -> plant_mod.Servo:
    params = dict(
        kp=10.0,
        stall_torque=1.0,
        no_load_speed=6.0,
        frame_steps=20,
        phase_steps=5,
        latency_steps=0,
        deadband_rad=0.0,
        backlash_rad=0.0,
        zero_offset_rad=0.0,
    )
    params.update(overrides)
    s = plant_mod.Servo(plant_mod.ServoParams(**params))  # type: ignore[arg-type]
    s.reset(0.0)
    s.enabled = True
    return s


def test_servo_latches_at_frame_boundaries_after_its_latency() -> None:
    s = servo(latency_steps=3, zero_offset_rad=0.01)
    s.command = 0.05
    torques = [s.step(k, 0.0, 0.0, 1e-3) for k in range(30)]
    # Latched at step 5, applied at step 8 (with the offset), held: kp·0.06.
    assert torques[:8] == [0.0] * 8
    assert torques[8:] == pytest.approx([0.6] * 22)
    s.command = 1.0  # between frames: unseen until step 45 + 3
    assert s.step(40, 0.0, 0.0, 1e-3) == pytest.approx(0.6)
    assert s.step(47, 0.0, 0.0, 1e-3) == pytest.approx(0.6)
    s.step(45, 0.0, 0.0, 1e-3)
    assert s.step(48, 0.0, 0.0, 1e-3) == 1.0  # clipped at the stall torque


def test_servo_deadband_and_backlash() -> None:
    s = servo(deadband_rad=0.02, phase_steps=0)
    s.command = 0.015
    assert s.step(0, 0.0, 0.0, 1e-3) == 0.0
    s.command = 0.03
    s.step(20, 0.0, 0.0, 1e-3)
    assert s.step(21, 0.0, 0.0, 1e-3) == pytest.approx(0.3)
    # 2° of play, the motor starting in its middle: the first torque passes once the motor
    # has crossed half of it at the free speed of its command (6 rad/s at stall), ≈ 3 ms; a
    # reversal then passes none until it has crossed all of it, ≈ 6 ms.
    b = servo(backlash_rad=math.radians(2.0), phase_steps=0)
    b.command = 1.0
    first = [b.step(k, 0.0, 0.0, 1e-3) for k in range(20)]
    assert first[:2] == [0.0, 0.0] and first[3:] == [1.0] * 17
    b.command = -1.0
    reverse = [b.step(k, 0.0, 0.0, 1e-3) for k in range(20, 40)]
    gap = reverse.index(-1.0)
    assert 5 <= gap <= 6 and reverse[:gap] == [0.0] * gap and reverse[gap:] == [-1.0] * (20 - gap)


def plant(xml: str, effects_text: str = "", protocol: str = "firmata") -> plant_mod.Plant:
    return plant_mod.Plant(
        xml, calibration.Calibration(), effects_mod.parse_effects(effects_text), protocol, 1
    )


@needs_mujoco
def test_bench_xml_holds_the_safe_pose_and_senses_the_rail() -> None:
    p = plant(BENCH_XML.read_text())
    for s in p.servos:
        s.enabled = True
    for _ in range(1000):
        p.step()
    assert p.angle(0) == pytest.approx(0.0, abs=0.02)
    assert p.angle(1) == pytest.approx(1.0, abs=0.02)
    assert p.normal_force == 0.0  # the foot is lifted at the safe pose
    assert p.ir_counts() == 99 and p.fsr_counts() == (0, 0)
    # Knee straight: the foot presses on the floor and the FSRs read it.
    for s in p.servos:
        s.command = 0.2 if s is p.servos[1] else 0.0
    for _ in range(500):
        p.step()
    assert p.normal_force > 1.0 and min(p.fsr_counts()) > 0


@needs_mujoco
def test_rail_stiction_holds_a_push_below_it() -> None:
    xml = BENCH_XML.read_text()
    moved = []
    for text in ("", "[rail]\nstatic_n = 2.0\ncoulomb_n = 0.1\n"):
        p = plant(xml, text)
        p.data.qfrc_applied[p.x_dof] = 1.0  # 1 N along the rail, leg limp and lifted
        for s in p.servos:
            s.enabled = True
        for _ in range(300):
            p.step()
        moved.append(p.x_b)
    assert moved[0] > 0.01 and abs(moved[1]) < 1e-3


def test_ir_datasheet_curve_folds_below_its_peak() -> None:
    cal = calibration.Calibration()
    v = [plant_mod.ir_volts("datasheet", cal, d) for d in (2.0, 6.0, 10.0, 40.0, 80.0)]
    assert v[0] < v[1] and v[1] > v[2] > v[3] > v[4]
    fit = [plant_mod.ir_volts("calibration", cal, d) for d in (2.0, 6.0, 10.0)]
    assert fit[0] > fit[1] > fit[2]  # the host's fit does not fold


# ---- End to end: `cpgwalk run` on the bench over a pty --------------------------------------


def bench_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = BENCH_PATH + os.pathsep + env.get("PYTHONPATH", "")
    return env


def walk_samples(log: Path) -> list[dict[str, object]]:
    from mcap.reader import make_reader

    with log.open("rb") as f:
        rows = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(["/bench/sample"])]
    return [r for r in rows if r["mode"] == "walk"]


def run_on_bench(
    tmp_path: Path, protocol: str, mjcf: str, via_cli: bool = False
) -> tuple[subprocess.CompletedProcess[str], list[dict[str, object]]]:
    """`cpgwalk run` for 3 s on the MuJoCo bench, started as a module or (`via_cli`) by
    `cpgwalk emulate --mujoco`."""
    exe = cli_binary()
    if exe is None:
        pytest.skip("the cpgwalk CLI is not built (cargo build --profile ci --bin cpgwalk)")
    env = bench_env()
    env["CPGWALK_CLI"] = str(exe)
    errors = tmp_path / "bench.err"
    log = tmp_path / f"{protocol}.mcap"
    with (
        errors.open("w") as err,
        subprocess.Popen(
            [
                *(
                    [str(exe), "emulate", "--mujoco", "--python", sys.executable]
                    if via_cli
                    else [sys.executable, "-m", BENCH_MODULE]
                ),
                "--protocol",
                protocol,
                "--mjcf",
                mjcf,
                "--seed",
                "3",
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            env=env,
        ) as bench,
    ):
        try:
            assert bench.stdout is not None
            device = bench.stdout.readline().strip()
            assert device.startswith("/dev/"), errors.read_text()
            run = subprocess.run(
                [
                    exe,
                    "run",
                    "--device",
                    device,
                    "--protocol",
                    protocol,
                    "--params",
                    str(GAIT),
                    "--duration",
                    "3",
                    "--log",
                    str(log),
                ],
                capture_output=True,
                text=True,
                timeout=120,
                check=False,
            )
        finally:
            bench.kill()
    assert run.returncode == 0, run.stdout + run.stderr
    return run, walk_samples(log)


@needs_mujoco
@pytest.mark.parametrize(
    ("protocol", "mjcf", "via_cli"),
    [
        ("firmata", "bench", False),
        ("dynamixel", "bench", False),
        ("firmata", "export", False),
        ("dynamixel", "export", True),
    ],
)
def test_cpgwalk_run_walks_on_the_mujoco_bench(
    tmp_path: Path, protocol: str, mjcf: str, via_cli: bool
) -> None:
    run, walk = run_on_bench(tmp_path, protocol, mjcf, via_cli)
    assert f"on the {protocol} device" in run.stdout
    assert len(walk) >= 290  # 3 s at 100 Hz
    x = np.array([s["x_body_m"] for s in walk], dtype=float)
    assert np.all(np.isfinite(x)) and np.ptp(x) > 0.02  # the body moves along the rail
    stance = np.array([s["stance"] for s in walk], dtype=bool)
    assert 0.05 < stance.mean() < 0.98 and np.any(np.diff(stance.astype(int)) != 0)
    if protocol == "dynamixel":
        # Measured angles (Present Position) follow the commands.
        for joint in ("hip", "knee"):
            pairs = [
                (s[f"{joint}_cmd_rad"], s[f"{joint}_rad"])
                for s in walk
                if s[f"{joint}_rad"] is not None
            ]
            cmd, measured = np.array(pairs, dtype=float).T
            assert len(cmd) > 280
            assert np.corrcoef(cmd, measured)[0, 1] > 0.5


def read_for(fd: int, seconds: float) -> bytes:
    """What arrives on `fd` within `seconds`."""
    import select
    import time

    out = b""
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        if select.select([fd], [], [], left)[0]:
            out += os.read(fd, 4096)
    return out


@needs_mujoco
def test_pty_contract_boot_banner_answers_and_silent_on_stdin(tmp_path: Path) -> None:
    import termios
    import tty

    errors = tmp_path / "bench.err"
    with (
        errors.open("w") as err,
        subprocess.Popen(
            [sys.executable, "-m", BENCH_MODULE, "--protocol", "firmata", "--mjcf", "bench"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            env=bench_env(),
        ) as bench,
    ):
        try:
            assert bench.stdout is not None and bench.stdin is not None
            device = bench.stdout.readline().strip()
            fd = os.open(device, os.O_RDWR | os.O_NOCTTY)
            try:
                tty.setraw(fd, termios.TCSANOW)
                boot = read_for(fd, 1.0)
                assert boot.startswith(fm.encode_version() + fm.encode_firmware())
                os.write(fd, h("F9"))
                assert read_for(fd, 1.0) == fm.encode_version()
                bench.stdin.write("silent 3\nhello\n")
                bench.stdin.flush()
                read_for(fd, 0.3)  # the command is read at the next step
                os.write(fd, h("F9"))
                assert read_for(fd, 0.5) == b""
                back = b""
                for _ in range(20):
                    os.write(fd, h("F9"))
                    back = read_for(fd, 0.5)
                    if back:
                        break
                assert back == fm.encode_version()
            finally:
                os.close(fd)
        finally:
            bench.kill()
    assert (
        "silent for 3.0 s" in errors.read_text() and "unknown command 'hello'" in errors.read_text()
    )
