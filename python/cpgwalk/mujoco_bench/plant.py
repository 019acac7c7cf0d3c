"""The plant: a MuJoCo model of the bench behind two hobby-servo models and the sensors.

The MJCF must have a slide joint ``x_b`` (the carriage along the rail, +x the walking
direction), hinge joints ``theta2`` (hip, positive swings the thigh toward +x) and ``theta3``
(knee flexion, 0 straight), a position actuator on each hinge (its ``kp`` and
``forcerange`` are the servo's gain and stall torque; the joint's ``damping`` its back-EMF,
so the no-load speed is ``stall torque / damping``) and a geom ``foot`` (the FSRs read the
normal force of its contacts). ``cpgwalk export mjcf`` writes such a model, and so does
``bench.xml`` next to this file.

The servos are modelled here, not by MuJoCo's actuators (their gains are zeroed and the
torque is applied as ``qfrc_applied``): the command is latched at frame boundaries, reaches
the motor after the internal latency, and drives a P controller on the output angle, clipped
at the stall torque, with a deadband, through gears with backlash (see :class:`Servo`).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from .calibration import Calibration
from .effects import Effects

try:  # MuJoCo stays optional: the codecs and the files import without it.
    import mujoco  # type: ignore[import-untyped, import-not-found, unused-ignore]
except ImportError:  # pragma: no cover - exercised only where MuJoCo is missing
    mujoco = None

#: The GP2Y0A21YK0F's typical output (V) against distance (cm), read off the data sheet's
#: "distance measuring characteristics" figure (white paper): it peaks near 6 cm and folds
#: back toward 0 V as the object comes to the lens; beyond 80 cm it flattens out.
DATASHEET_IR_CM = (
    0.0,
    2.0,
    4.0,
    6.0,
    7.0,
    8.0,
    10.0,
    12.0,
    15.0,
    20.0,
    25.0,
    30.0,
    35.0,
    40.0,
    50.0,
    60.0,
    70.0,
    80.0,
    100.0,
    150.0,
)
DATASHEET_IR_V = (
    0.0,
    1.3,
    2.55,
    3.1,
    3.05,
    2.85,
    2.35,
    2.0,
    1.65,
    1.3,
    1.07,
    0.92,
    0.8,
    0.72,
    0.6,
    0.5,
    0.45,
    0.41,
    0.35,
    0.3,
)

JOINTS = ("hip", "knee")
JOINT_NAMES = {"hip": "theta2", "knee": "theta3"}


class PlantError(ValueError):
    """An MJCF the bench cannot drive (the message says what is missing)."""


@dataclass
class ServoParams:
    """One servo's constants (from the MJCF and the effects)."""

    kp: float
    stall_torque: float
    no_load_speed: float
    frame_steps: int
    phase_steps: int
    latency_steps: int
    deadband_rad: float
    backlash_rad: float
    zero_offset_rad: float


class Servo:
    """A position servo as this bench models it, stepped at the plant's timestep.

    - The command (a joint angle) is latched at frame boundaries, every ``frame_steps``
      steps from ``phase_steps``; the latched value becomes the target ``latency_steps``
      steps later. The output sits ``zero_offset_rad`` from the command.
    - The motor torque is ``clip(kp·e, ±stall)`` of the error ``e`` between the target and
      the output angle (the potentiometer is on the output), and 0 while ``|e|`` is within
      the deadband or the torque is off.
    - Backlash: the motor's side of the gears has ``backlash_rad`` of play ``s`` around the
      output. Out of contact the motor runs free, at ``no_load_speed·τ/stall``, and passes no
      torque; in contact on the side it pushes (``s = ±backlash/2``) the output gets it.
    """

    def __init__(self, p: ServoParams) -> None:
        self.p = p
        self.command = 0.0
        self.target = 0.0
        self.pending: deque[tuple[int, float]] = deque()
        self.play = 0.0
        self.enabled = False
        self.torque = 0.0

    def reset(self, angle: float) -> None:
        """Holds `angle` (as a command, latched and reached): the state at power-on."""
        self.command = self.target = angle
        self.pending.clear()
        self.play = 0.0

    def step(self, k: int, angle: float, speed: float, dt: float) -> float:
        """The torque on the joint at step `k`, the output at `angle` (rad) moving at
        `speed` (rad/s)."""
        p = self.p
        if (k - p.phase_steps) % p.frame_steps == 0:
            self.pending.append((k + p.latency_steps, self.command + p.zero_offset_rad))
        while self.pending and self.pending[0][0] <= k:
            self.target = self.pending.popleft()[1]
        error = self.target - angle
        if not self.enabled or abs(error) <= p.deadband_rad:
            motor = 0.0
        else:
            motor = max(-p.stall_torque, min(p.stall_torque, p.kp * error))
        if p.backlash_rad <= 0.0:
            self.torque = motor
            return motor
        half = p.backlash_rad / 2.0
        free_speed = p.no_load_speed * motor / p.stall_torque
        self.play = max(-half, min(half, self.play + (free_speed - speed) * dt))
        engaged = (motor > 0.0 and self.play >= half) or (motor < 0.0 and self.play <= -half)
        self.torque = motor if engaged else 0.0
        return self.torque


def fsr_gain(m: mujoco.MjModel) -> float:
    """The fraction of the foot's normal force its FSRs read: the MJCF's ``<custom>``
    number ``fsr_gain`` (``cpgwalk export mjcf`` writes it for a bench file's
    ``contact.fsr_gain`` other than 1; 0 is a dead sensor), else 1."""
    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, "fsr_gain")
    if i < 0:
        return 1.0
    adr, size = int(m.numeric_adr[i]), int(m.numeric_size[i])
    gain = float(m.numeric_data[adr]) if size == 1 else math.nan
    if not (math.isfinite(gain) and 0.0 <= gain <= 10.0):
        raise PlantError(
            "the MJCF's <custom> numeric 'fsr_gain' must be one number within [0, 10] (the "
            "fraction of the foot's normal force its FSRs read, as contact.fsr_gain)"
        )
    return gain


def ir_volts(curve: str, cal: Calibration, distance_cm: float) -> float:
    """The Sharp IR's output (V) at a distance (cm): the calibration's own fit, or the
    data sheet's curve with its fold below 6 cm."""
    if curve == "datasheet":
        return float(np.interp(distance_cm, DATASHEET_IR_CM, DATASHEET_IR_V))
    return cal.proximity.volts(distance_cm)


class Plant:
    """The MuJoCo bench, its servos and its sensors, stepped one timestep at a time."""

    def __init__(
        self, xml: str, cal: Calibration, effects: Effects, protocol: str, seed: int
    ) -> None:
        if mujoco is None:
            raise PlantError("the MuJoCo bench needs the `mujoco` package: pip install mujoco")
        try:
            self.model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as e:
            raise PlantError(f"MuJoCo cannot load the MJCF: {e}") from e
        m = self.model
        self.data = mujoco.MjData(m)
        self.protocol = protocol
        self.cal = cal
        self.effects = effects
        self.rng = np.random.default_rng(seed)
        self.dt = float(m.opt.timestep)
        self.k = 0

        def joint(name: str, kind: int) -> int:
            j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if j < 0 or m.jnt_type[j] != kind:
                raise PlantError(
                    f"the MJCF needs a joint {name!r} ({'slide' if kind == 2 else 'hinge'})"
                )
            return int(j)

        self.x_dof = int(m.jnt_dofadr[joint("x_b", mujoco.mjtJoint.mjJNT_SLIDE)])
        self.x_qpos = int(m.jnt_qposadr[joint("x_b", mujoco.mjtJoint.mjJNT_SLIDE)])
        self.foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "foot")
        if self.foot < 0:
            raise PlantError("the MJCF needs a geom named 'foot' (the FSRs read its contacts)")
        se = effects.servo
        frame_ms = (
            se.frame_ms if se.frame_ms is not None else (20.0 if protocol == "firmata" else 1.0)
        )
        frame_steps = max(1, round(frame_ms * 1e-3 / self.dt))
        phase = se.frame_phase_ms
        first_frame = (
            round(phase * 1e-3 / self.dt)
            if phase is not None
            else int(self.rng.integers(frame_steps))
        )
        self.qpos: list[int] = []
        self.dof: list[int] = []
        self.servos: list[Servo] = []
        for i, name in enumerate(JOINTS):
            j = joint(JOINT_NAMES[name], mujoco.mjtJoint.mjJNT_HINGE)
            self.qpos.append(int(m.jnt_qposadr[j]))
            dof = int(m.jnt_dofadr[j])
            self.dof.append(dof)
            acts = [
                a for a in range(m.nu) if m.actuator_trntype[a] == 0 and m.actuator_trnid[a, 0] == j
            ]
            if not acts:
                raise PlantError(f"the MJCF needs a position actuator on {JOINT_NAMES[name]!r}")
            a = acts[0]
            kp = float(m.actuator_gainprm[a, 0])
            stall = float(m.actuator_forcerange[a, 1]) if m.actuator_forcelimited[a] else 0.0
            damping = float(m.dof_damping[dof])
            if not (kp > 0 and stall > 0 and damping > 0):
                raise PlantError(
                    f"the actuator on {JOINT_NAMES[name]!r} needs kp > 0 and a forcerange (the "
                    "servo's gain and stall torque), and the joint a damping (its back-EMF)"
                )
            speed = stall / damping
            m.actuator_gainprm[a, 0] = 0.0  # the servo model below drives the joint
            m.actuator_biasprm[a, :] = 0.0
            # One refresh cycle drives both servos (the Servo library sends their pulses one
            # after the other): the knee's frame starts one pulse slot, 2 ms, after the hip's.
            phase_steps = first_frame + i * round(2e-3 / self.dt)
            self.servos.append(
                Servo(
                    ServoParams(
                        kp=kp,
                        stall_torque=stall,
                        no_load_speed=speed,
                        frame_steps=frame_steps,
                        phase_steps=phase_steps % frame_steps,
                        latency_steps=round(se.latency_ms * 1e-3 / self.dt),
                        deadband_rad=math.radians(se.deadband_deg),
                        backlash_rad=math.radians(se.backlash_deg),
                        zero_offset_rad=math.radians(se.zero_offset_deg[i]),
                    )
                )
            )
        self.fsr_gain = fsr_gain(m)
        rail = effects.rail
        mjcf_coulomb = float(m.dof_frictionloss[self.x_dof])
        self.coulomb = rail.coulomb_n if rail.coulomb_n is not None else mjcf_coulomb
        self.static = rail.static_n if rail.static_n is not None else self.coulomb
        if rail.viscous_n_s_m is not None:
            m.dof_damping[self.x_dof] = rail.viscous_n_s_m
        self.rail_active = rail.active
        ir = effects.ir
        self.ir_delay = round(ir.latency_ms * 1e-3 / self.dt)
        self.ir_period = max(1, round(ir.period_ms * 1e-3 / self.dt)) if ir.period_ms > 0 else 1
        self.x_history: deque[float] = deque(maxlen=self.ir_delay + 1)
        self.ir_held = 0.0
        self.normal_force = 0.0
        self.start_pose(cal.safe_pose)

    def start_pose(self, pose: tuple[float, float]) -> None:
        """The power-on state: carriage at 0, joints at `pose`, at rest, servos off."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.x_qpos] = 0.0
        for i, servo in enumerate(self.servos):
            self.data.qpos[self.qpos[i]] = pose[i]
            servo.reset(pose[i])
            servo.enabled = False
        mujoco.mj_forward(self.model, self.data)
        self.x_history.clear()
        self.x_history.append(self.x_b)
        self.ir_held = self.x_b

    def switch_model(self, xml: str) -> None:
        """Goes on with the MJCF `xml` (another bench's export: a damage scenario starting
        mid-run) from now on: its servos' gains and stall torques, joint ranges, masses,
        friction and FSR gain, the carriage and the leg keeping their state, the servos their
        commands, frame phases and torque."""
        new = Plant(xml, self.cal, self.effects, self.protocol, 0)
        if (new.model.nq, new.model.nv) != (self.model.nq, self.model.nv):
            raise PlantError(
                "the new MJCF has other joints than the running one (a one-sided rail, or "
                "another leg): it cannot take over the running bench's state"
            )
        new.data.qpos[:] = self.data.qpos
        new.data.qvel[:] = self.data.qvel
        mujoco.mj_forward(new.model, new.data)
        for servo, fresh in zip(self.servos, new.servos, strict=True):
            servo.p.kp = fresh.p.kp
            servo.p.stall_torque = fresh.p.stall_torque
            servo.p.no_load_speed = fresh.p.no_load_speed
        self.model, self.data = new.model, new.data
        self.fsr_gain = new.fsr_gain
        self.coulomb, self.static = new.coulomb, new.static

    @property
    def time(self) -> float:
        """Simulated time since power-on (s)."""
        return self.k * self.dt

    @property
    def x_b(self) -> float:
        """The carriage's position (m)."""
        return float(self.data.qpos[self.x_qpos])

    def angle(self, i: int) -> float:
        """Joint `i`'s angle (rad; 0 hip, 1 knee)."""
        return float(self.data.qpos[self.qpos[i]])

    def speed(self, i: int) -> float:
        """Joint `i`'s speed (rad/s)."""
        return float(self.data.qvel[self.dof[i]])

    def step(self) -> None:
        """One timestep: servos, rail friction, MuJoCo, sensors."""
        m, d = self.model, self.data
        for i, servo in enumerate(self.servos):
            d.qfrc_applied[self.dof[i]] = servo.step(self.k, self.angle(i), self.speed(i), self.dt)
        if self.rail_active:
            v = float(d.qvel[self.x_dof])
            vs = self.effects.rail.stribeck_speed_m_s
            m.dof_frictionloss[self.x_dof] = self.coulomb + (self.static - self.coulomb) * math.exp(
                -((v / vs) ** 2)
            )
        mujoco.mj_step(m, d)
        self.k += 1
        self.x_history.append(self.x_b)
        if self.k % self.ir_period == 0:
            self.ir_held = self.x_history[0]
        self.normal_force = self.foot_force()

    def foot_force(self) -> float:
        """The normal force (N) of the foot's contacts now."""
        m, d = self.model, self.data
        total = 0.0
        wrench = np.zeros(6)
        for c in range(d.ncon):
            con = d.contact[c]
            if con.geom1 == self.foot or con.geom2 == self.foot:
                mujoco.mj_contactForce(m, d, c, wrench)
                total += float(wrench[0])
        return total

    # ---- Sensors, as the ADC sees them --------------------------------------------------

    def ir_counts(self) -> int:
        """The IR channel's ADC counts: the distance to the sensor (with its latency and
        update period) through the IR's curve, plus noise."""
        cal, ir = self.cal, self.effects.ir
        distance_cm = (cal.ir_sensor_x_m - self.ir_held) * 100.0
        volts = ir_volts(ir.curve, cal, distance_cm)
        if ir.noise_v > 0:
            volts += ir.noise_v * float(self.rng.standard_normal())
        return cal.adc.counts(volts)

    def fsr_counts(self) -> tuple[int, int]:
        """The two FSR channels' counts: half the foot's normal force each (times the MJCF's
        ``fsr_gain``), drifting and noisy."""
        cal, fe = self.cal, self.effects.fsr
        minutes = self.time / 60.0
        load = self.normal_force * self.fsr_gain
        force = 0.5 * load * (1.0 + fe.gain_drift_per_min * minutes)
        out = []
        for _ in range(2):
            volts = cal.fsr.volts(force) + fe.offset_drift_v_per_min * minutes
            if fe.noise_v > 0:
                volts += fe.noise_v * float(self.rng.standard_normal())
            out.append(cal.adc.counts(volts))
        return (out[0], out[1])

    def servo_angle_reading(self, i: int) -> float:
        """What joint `i`'s own position sensor reads, as a joint angle (rad): the output
        without the zero offset (the sensor turns with the servo, not with the joint), noisy."""
        reading = self.angle(i) - self.servos[i].p.zero_offset_rad
        noise = self.effects.angle.noise_deg
        if noise > 0:
            reading += math.radians(noise) * float(self.rng.standard_normal())
        return reading
