"""The bench calibration as the device side needs it: which pins, channels and IDs the host
uses, how a servo pulse or a Dynamixel tick maps onto a joint angle, and the sensor curves
that turn a distance or a force into ADC counts.

The file is the host's calibration TOML (``cpgwalk run --calibration FILE``; the keys and
defaults are those of ``crates/bench-io/src/calibration.rs``, described in docs/bench.md), so
the bench is wired the way the host believes it is. Only the keys this bench uses are read;
each is checked for its type and range, and a bad one raises :class:`CalibrationError` naming
it. Keys this bench does not use are left to the host, which rejects unknown ones.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


class CalibrationError(ValueError):
    """A calibration key with a value the bench cannot use (the message names the key)."""


def number(table: dict[str, Any], key: str, default: float, path: str) -> float:
    """`table[key]` as a finite float (ints accepted), or `default`; `path` names the key."""
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CalibrationError(f"{path}{key} = {value!r} must be a number")
    if not math.isfinite(value):
        raise CalibrationError(f"{path}{key} = {value!r} must be finite")
    return float(value)


def integer(table: dict[str, Any], key: str, default: int, lo: int, hi: int, path: str) -> int:
    """`table[key]` as an int in `lo..=hi`, or `default`."""
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise CalibrationError(f"{path}{key} = {value!r} must be an integer in {lo}..={hi}")
    return value


def section(table: dict[str, Any], key: str, path: str) -> dict[str, Any]:
    """The sub-table `table[key]` (empty if missing)."""
    value = table.get(key, {})
    if not isinstance(value, dict):
        raise CalibrationError(f"{path}{key} must be a table")
    return value


@dataclass(frozen=True)
class Joint:
    """How a joint maps onto its servo: ``servo = sign · (model − zero_offset_rad)``."""

    zero_offset_rad: float = 0.0
    sign: float = 1.0

    def model_angle(self, servo_rad: float) -> float:
        """The joint angle (rad) for a servo angle (rad, 0 at the servo's centre)."""
        return self.zero_offset_rad + self.sign * servo_rad

    def servo_angle(self, model_rad: float) -> float:
        """The servo angle (rad) for a joint angle (rad)."""
        return self.sign * (model_rad - self.zero_offset_rad)


@dataclass(frozen=True)
class ServoPulse:
    """A hobby servo's pulse scale: the angle is ``(pulse − center_us) / us_per_rad``."""

    center_us: float = 1472.0
    us_per_rad: float = 1856.0 / math.pi

    def servo_angle(self, pulse_us: float) -> float:
        """The servo angle (rad) a pulse (µs) commands."""
        return (pulse_us - self.center_us) / self.us_per_rad


@dataclass(frozen=True)
class SharpCurve:
    """The host's Sharp IR fit ``d[cm] = coefficient · V^exponent`` on ``min_cm..max_cm``."""

    coefficient: float = 29.988
    exponent: float = -1.173
    min_cm: float = 10.0
    max_cm: float = 80.0

    def volts(self, distance_cm: float) -> float:
        """The output (V) at a distance (cm), the fit extended beyond its range."""
        return float((max(distance_cm, 1e-3) / self.coefficient) ** (1.0 / self.exponent))


@dataclass(frozen=True)
class FsrCurve:
    """An FSR in a divider: ``V = supply · R_M / (R_M + r_at_1n · F^exponent)``."""

    supply_volts: float = 5.0
    divider_ohms: float = 10_000.0
    r_at_1n_ohms: float = 7_100.0
    exponent: float = -0.77
    actuation_n: float = 0.2

    def volts(self, force_n: float) -> float:
        """The divider output (V) under a force (N): 0 below the actuation force."""
        if not force_n >= self.actuation_n or force_n <= 0.0:
            return 0.0
        r = self.r_at_1n_ohms * math.pow(force_n, self.exponent)
        return self.supply_volts * self.divider_ohms / (self.divider_ohms + r)


@dataclass(frozen=True)
class Adc:
    """The ADC: ``counts = floor(V · 2^bits / reference_volts)``, saturated."""

    reference_volts: float = 5.0
    bits: int = 10

    def counts(self, volts: float) -> int:
        """The code for an input voltage (clamped to the converter's range)."""
        top = (1 << self.bits) - 1
        if not math.isfinite(volts):
            return 0
        return max(0, min(top, math.floor(volts * (1 << self.bits) / self.reference_volts)))


@dataclass(frozen=True)
class Calibration:
    """What the device side needs of the calibration (defaults: the stock bench)."""

    hip: Joint = field(default_factory=Joint)
    knee: Joint = field(default_factory=Joint)
    safe_pose: tuple[float, float] = (0.0, 1.0)
    adc: Adc = field(default_factory=Adc)
    proximity: SharpCurve = field(default_factory=SharpCurve)
    fsr: FsrCurve = field(default_factory=FsrCurve)
    ir_sensor_x_m: float = 0.70
    # Firmata wiring.
    firmata_baud: int = 57_600
    hip_pin: int = 9
    knee_pin: int = 10
    proximity_channel: int = 0
    fsr_channels: tuple[int, int] = (1, 2)
    hip_servo: ServoPulse = field(default_factory=ServoPulse)
    knee_servo: ServoPulse = field(default_factory=ServoPulse)
    # Dynamixel wiring.
    dynamixel_baud: int = 57_600
    hip_id: int = 1
    knee_id: int = 2
    hip_tick_offset: int = 0
    knee_tick_offset: int = 0
    sensor_id: int = 100

    def joint(self, name: str) -> Joint:
        """The joint ``"hip"`` or ``"knee"``."""
        return self.hip if name == "hip" else self.knee

    def baud(self, protocol: str) -> int:
        """The serial rate of the protocol's section."""
        return self.firmata_baud if protocol == "firmata" else self.dynamixel_baud


def _joint(table: dict[str, Any], name: str) -> Joint:
    t = section(table, name, "")
    direction = t.get("direction", "normal")
    if direction not in ("normal", "reversed"):
        raise CalibrationError(f'{name}.direction = {direction!r} must be "normal" or "reversed"')
    offset = number(t, "zero_offset_rad", 0.0, f"{name}.")
    return Joint(offset, 1.0 if direction == "normal" else -1.0)


def _servo(table: dict[str, Any], name: str) -> ServoPulse:
    path = f"firmata.{name}."
    t = section(table, name, "firmata.")
    scale = number(t, "us_per_rad", 1856.0 / math.pi, path)
    if scale == 0.0:
        raise CalibrationError(f"{path}us_per_rad must not be 0")
    return ServoPulse(number(t, "center_us", 1472.0, path), scale)


def _channels(t: dict[str, Any], key: str, default: tuple[int, int]) -> tuple[int, int]:
    value = t.get(key, list(default))
    ok = isinstance(value, list) and len(value) == 2
    if not ok or not all(isinstance(c, int) and not isinstance(c, bool) for c in value):
        raise CalibrationError(f"firmata.{key} = {value!r} must be two channel numbers")
    a, b = value
    if not (0 <= a <= 15 and 0 <= b <= 15):
        raise CalibrationError(f"firmata.{key} = {value!r}: channels are 0..=15")
    return (a, b)


def parse_calibration(text: str) -> Calibration:
    """The calibration in TOML text; raises :class:`CalibrationError` naming a bad key."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CalibrationError(f"calibration TOML: {e}") from e
    pose = section(doc, "safe_pose", "")
    adc_t = section(doc, "adc", "")
    bits = integer(adc_t, "bits", 10, 1, 16, "adc.")
    reference = number(adc_t, "reference_volts", 5.0, "adc.")
    if reference <= 0.0:
        raise CalibrationError(f"adc.reference_volts = {reference} must be positive")
    p = section(doc, "proximity", "")
    prox = SharpCurve(
        number(p, "coefficient", 29.988, "proximity."),
        number(p, "exponent", -1.173, "proximity."),
        number(p, "min_cm", 10.0, "proximity."),
        number(p, "max_cm", 80.0, "proximity."),
    )
    if prox.coefficient <= 0.0 or prox.exponent >= 0.0:
        raise CalibrationError("proximity: coefficient must be positive and exponent negative")
    f = section(doc, "fsr", "")
    fsr = FsrCurve(
        *(
            number(f, key, default, "fsr.")
            for key, default in (
                ("supply_volts", 5.0),
                ("divider_ohms", 10_000.0),
                ("r_at_1n_ohms", 7_100.0),
                ("exponent", -0.77),
                ("actuation_n", 0.2),
            )
        )
    )
    if fsr.supply_volts <= 0 or fsr.divider_ohms <= 0 or fsr.r_at_1n_ohms <= 0:
        raise CalibrationError("fsr: supply_volts, divider_ohms and r_at_1n_ohms must be positive")
    fm = section(doc, "firmata", "")
    dx = section(doc, "dynamixel", "")
    pins = {k: integer(fm, k, d, 2, 13, "firmata.") for k, d in (("hip_pin", 9), ("knee_pin", 10))}
    ids = {
        k: integer(dx, k, d, 0, 252, "dynamixel.")
        for k, d in (("hip_id", 1), ("knee_id", 2), ("sensor_id", 100))
    }
    offsets = {
        k: integer(dx, k, 0, -(2**31), 2**31 - 1, "dynamixel.")
        for k in ("hip_tick_offset", "knee_tick_offset")
    }
    return Calibration(
        hip=_joint(doc, "hip"),
        knee=_joint(doc, "knee"),
        safe_pose=(
            number(pose, "hip_rad", 0.0, "safe_pose."),
            number(pose, "knee_rad", 1.0, "safe_pose."),
        ),
        adc=Adc(reference, bits),
        proximity=prox,
        fsr=fsr,
        ir_sensor_x_m=number(section(doc, "rail", ""), "ir_sensor_x_m", 0.70, "rail."),
        firmata_baud=integer(fm, "baud", 57_600, 300, 10_000_000, "firmata."),
        proximity_channel=integer(fm, "proximity_channel", 0, 0, 15, "firmata."),
        fsr_channels=_channels(fm, "fsr_channels", (1, 2)),
        hip_servo=_servo(fm, "hip_servo"),
        knee_servo=_servo(fm, "knee_servo"),
        dynamixel_baud=integer(dx, "baud", 57_600, 9_600, 10_000_000, "dynamixel."),
        **pins,
        **ids,
        **offsets,
    )


def load_calibration(path: Path | None) -> Calibration:
    """The calibration in `path`, or the stock bench's for ``None``."""
    if path is None:
        return Calibration()
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise CalibrationError(f"--calibration {path}: {e.strerror}") from e
    return parse_calibration(text)
