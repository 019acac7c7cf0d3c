"""The effects file: what a real bench does that the kinetic model does not, each off at its
default, each a key of a TOML file (``--effects FILE``; docs/mujoco-bench.md has the table).

Every key is optional. A missing file, or an empty one, is the nominal bench: the MJCF's own
physics behind ideal servos (latched every frame) and noiseless sensors on the calibration's
curves. A bad value raises :class:`EffectsError`, whose message names the key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


class EffectsError(ValueError):
    """An effects key with a value the bench cannot use (the message names the key)."""


@dataclass(frozen=True)
class ServoEffects:
    """The servos' effects (``[servo]``, ``[servo.hip]``, ``[servo.knee]``)."""

    #: The frame (ms): the command is latched at frame boundaries. ``None``: the protocol's
    #: servo (20 ms for a hobby servo on Firmata, 1 ms for a Dynamixel's goal position).
    frame_ms: float | None = None
    #: The hip's first frame boundary after power-on (ms; the knee's is one 2 ms pulse slot
    #: later, as the Servo library drives both in one refresh cycle); ``None``: from the seed.
    frame_phase_ms: float | None = None
    #: Internal latency (ms): a latched command takes effect this much later.
    latency_ms: float = 0.0
    #: Gear backlash (deg): the total play between the motor's gear train and the output.
    backlash_deg: float = 0.0
    #: Deadband (deg): the motor is not driven while the error is within ± this.
    deadband_deg: float = 0.0
    #: Zero offsets (deg) per joint: the output sits this far from where the command says.
    zero_offset_deg: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class RailEffects:
    """The rail's friction on the carriage (``[rail]``): Stribeck friction
    ``F = −(F_c + (F_s − F_c)·exp(−(v/v_s)²))·sign(v) − c·v``. A missing key keeps the MJCF's
    own rail (``frictionloss`` and ``damping`` of the joint ``x_b``)."""

    static_n: float | None = None
    coulomb_n: float | None = None
    stribeck_speed_m_s: float = 0.01
    viscous_n_s_m: float | None = None

    @property
    def active(self) -> bool:
        """Whether the file changes the rail at all."""
        return any(v is not None for v in (self.static_n, self.coulomb_n, self.viscous_n_s_m))


@dataclass(frozen=True)
class IrEffects:
    """The Sharp IR distance sensor (``[ir]``)."""

    #: ``"calibration"``: the host's own power fit; ``"datasheet"``: the GP2Y0A21YK0F's
    #: typical curve, which peaks near 6 cm and folds back to 0 V at contact.
    curve: str = "calibration"
    #: Gaussian noise on the output (V, standard deviation).
    noise_v: float = 0.0
    #: The output lags the distance by this much (ms).
    latency_ms: float = 0.0
    #: The sensor measures once per period and holds its output (ms; 0: continuously).
    period_ms: float = 0.0


@dataclass(frozen=True)
class FsrEffects:
    """The foot FSRs (``[fsr]``)."""

    #: Gaussian noise on each output (V).
    noise_v: float = 0.0
    #: Sensitivity drift: the force an FSR reports grows by this fraction per minute.
    gain_drift_per_min: float = 0.0
    #: Baseline drift of each output (V per minute).
    offset_drift_v_per_min: float = 0.0


@dataclass(frozen=True)
class AngleEffects:
    """The joint-angle feedback a Dynamixel reports (``[angle]``)."""

    #: Gaussian noise on Present Position (deg).
    noise_deg: float = 0.0


@dataclass(frozen=True)
class Effects:
    """The whole effects file."""

    servo: ServoEffects = field(default_factory=ServoEffects)
    rail: RailEffects = field(default_factory=RailEffects)
    ir: IrEffects = field(default_factory=IrEffects)
    fsr: FsrEffects = field(default_factory=FsrEffects)
    angle: AngleEffects = field(default_factory=AngleEffects)


def _table(doc: dict[str, Any], key: str, allowed: set[str], path: str = "") -> dict[str, Any]:
    value = doc.get(key, {})
    if not isinstance(value, dict):
        raise EffectsError(f"{path}{key} must be a table ([{path}{key}])")
    for k in value:
        if k not in allowed:
            known = ", ".join(sorted(allowed))
            raise EffectsError(f"{path}{key}.{k} is not an effects key; known: {known}")
    return value


def _number(t: dict[str, Any], key: str, path: str, lo: float, hi: float) -> float | None:
    if key not in t:
        return None
    v = t[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise EffectsError(f"{path}.{key} = {v!r} must be a finite number")
    if not lo <= v <= hi:
        raise EffectsError(f"{path}.{key} = {v!r} must be in {lo}..={hi}")
    return float(v)


def _or(value: float | None, default: float) -> float:
    return default if value is None else value


def parse_effects(text: str) -> Effects:
    """The effects in TOML text; raises :class:`EffectsError` naming a bad key."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise EffectsError(f"effects TOML: {e}") from e
    sections = {"servo", "rail", "ir", "fsr", "angle"}
    for k in doc:
        if k not in sections:
            raise EffectsError(
                f"[{k}] is not an effects section; known: {', '.join(sorted(sections))}"
            )
    s = _table(
        doc,
        "servo",
        {"frame_ms", "frame_phase_ms", "latency_ms", "backlash_deg", "deadband_deg", "hip", "knee"},
    )
    offsets = []
    for joint in ("hip", "knee"):
        j = _table(s, joint, {"zero_offset_deg"}, "servo.")
        offsets.append(_or(_number(j, "zero_offset_deg", f"servo.{joint}", -45.0, 45.0), 0.0))
    frame = _number(s, "frame_ms", "servo", 0.0, 100.0)
    if frame is not None and frame < 1.0:
        raise EffectsError(f"servo.frame_ms = {frame} must be at least 1 (the plant's step)")
    phase = _number(s, "frame_phase_ms", "servo", 0.0, 100.0)
    if phase is not None and frame is not None and phase >= frame:
        raise EffectsError(f"servo.frame_phase_ms = {phase} must be below servo.frame_ms")
    servo = ServoEffects(
        frame_ms=frame,
        frame_phase_ms=phase,
        latency_ms=_or(_number(s, "latency_ms", "servo", 0.0, 1000.0), 0.0),
        backlash_deg=_or(_number(s, "backlash_deg", "servo", 0.0, 20.0), 0.0),
        deadband_deg=_or(_number(s, "deadband_deg", "servo", 0.0, 20.0), 0.0),
        zero_offset_deg=(offsets[0], offsets[1]),
    )
    r = _table(doc, "rail", {"static_n", "coulomb_n", "stribeck_speed_m_s", "viscous_n_s_m"})
    rail = RailEffects(
        static_n=_number(r, "static_n", "rail", 0.0, 100.0),
        coulomb_n=_number(r, "coulomb_n", "rail", 0.0, 100.0),
        stribeck_speed_m_s=_or(_number(r, "stribeck_speed_m_s", "rail", 1e-6, 10.0), 0.01),
        viscous_n_s_m=_number(r, "viscous_n_s_m", "rail", 0.0, 1000.0),
    )
    if rail.static_n is not None and rail.coulomb_n is not None and rail.static_n < rail.coulomb_n:
        raise EffectsError(
            f"rail.static_n = {rail.static_n} must be at least rail.coulomb_n = {rail.coulomb_n}"
        )
    i = _table(doc, "ir", {"curve", "noise_v", "latency_ms", "period_ms"})
    curve = i.get("curve", "calibration")
    if curve not in ("calibration", "datasheet"):
        raise EffectsError(f'ir.curve = {curve!r} must be "calibration" or "datasheet"')
    ir = IrEffects(
        curve=curve,
        noise_v=_or(_number(i, "noise_v", "ir", 0.0, 5.0), 0.0),
        latency_ms=_or(_number(i, "latency_ms", "ir", 0.0, 1000.0), 0.0),
        period_ms=_or(_number(i, "period_ms", "ir", 0.0, 1000.0), 0.0),
    )
    f = _table(doc, "fsr", {"noise_v", "gain_drift_per_min", "offset_drift_v_per_min"})
    fsr = FsrEffects(
        noise_v=_or(_number(f, "noise_v", "fsr", 0.0, 5.0), 0.0),
        gain_drift_per_min=_or(_number(f, "gain_drift_per_min", "fsr", -1.0, 10.0), 0.0),
        offset_drift_v_per_min=_or(_number(f, "offset_drift_v_per_min", "fsr", -5.0, 5.0), 0.0),
    )
    a = _table(doc, "angle", {"noise_deg"})
    angle = AngleEffects(noise_deg=_or(_number(a, "noise_deg", "angle", 0.0, 45.0), 0.0))
    return Effects(servo=servo, rail=rail, ir=ir, fsr=fsr, angle=angle)


def load_effects(path: Path | None) -> Effects:
    """The effects in `path`, or none for ``None``."""
    if path is None:
        return Effects()
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise EffectsError(f"--effects {path}: {e.strerror}") from e
    return parse_effects(text)
