"""The bench on a pseudo-terminal, in real time: the plant steps at its timestep paced by the
wall clock, the board or bus answers the host, and what it sends leaves no faster than the
calibration's baud rate allows (10 bits a byte; a pty itself ignores the baud rate).

The contract is ``cpgwalk emulate``'s (crates/cli/src/emulate.rs): the first line on stdout
is the device path (e.g. ``/dev/pts/3``); stdin takes one command a line, ``silent S`` (stop
answering for S seconds from now, the plant running on) or ``bench FILE`` (go on with that
bench file's MJCF export from now on, the state kept: a damage scenario starting mid-run);
the bench serves until killed (or for ``--duration`` seconds).
"""

from __future__ import annotations

import math
import os
import select
import sys
import termios
import time
import tty
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

from . import dynamixel as dxl
from . import firmata
from .calibration import Calibration
from .plant import Plant


def parse_command(line: str) -> float | None:
    """The seconds of a ``silent S`` line, or None if the line is not one."""
    words = line.split()
    if len(words) != 2 or words[0] != "silent":
        return None
    try:
        seconds = float(words[1])
    except ValueError:
        return None
    return seconds if math.isfinite(seconds) and 0.0 <= seconds <= 3600.0 else None


def parse_bench_command(line: str) -> str | None:
    """The bench file of a ``bench FILE`` line (the rest of the line), or None if the line
    is not one."""
    words = line.strip().split(maxsplit=1)
    if len(words) != 2 or words[0] != "bench":
        return None
    return words[1].strip()


class FirmataBench:
    """The plant behind a StandardFirmata board: the calibration's servo pins drive the
    joints, its analog channels read the IR and the FSRs."""

    def __init__(self, plant: Plant, cal: Calibration) -> None:
        self.plant, self.cal = plant, cal
        self.board = firmata.FirmataBoard(self.read_channel, self.on_servo)

    def read_channel(self, channel: int) -> int:
        if channel == self.cal.proximity_channel:
            return self.plant.ir_counts()
        if channel in self.cal.fsr_channels:
            return self.plant.fsr_counts()[self.cal.fsr_channels.index(channel)]
        return 0  # an unconnected input, tied low

    def on_servo(self, pin: int, pulse_us: int | None) -> None:
        for i, name in enumerate(("hip", "knee")):
            if pin != (self.cal.hip_pin if i == 0 else self.cal.knee_pin):
                continue
            servo = self.plant.servos[i]
            servo.enabled = pulse_us is not None
            if pulse_us is not None:
                pulse = self.cal.hip_servo if i == 0 else self.cal.knee_servo
                servo.command = self.cal.joint(name).model_angle(pulse.servo_angle(pulse_us))

    def boot(self, out: bytearray) -> None:
        self.board.boot(out)

    def receive(self, data: bytes, now: float, out: Outbox) -> None:
        sent = bytearray()
        self.board.receive(data, sent)
        out.push(now, sent)

    def tick(self, now: float, out: Outbox) -> None:
        sent = bytearray()
        self.board.tick(self.plant.time * 1e3, sent)
        out.push(now, sent)


class DynamixelBench:
    """The plant behind two X-series servos (the calibration's hip and knee IDs) and the
    sensor node (its sensor ID) on one bus."""

    def __init__(self, plant: Plant, cal: Calibration) -> None:
        self.plant, self.cal = plant, cal
        baud = cal.dynamixel_baud
        self.joint_of = {cal.hip_id: 0, cal.knee_id: 1}
        devices = [
            dxl.Device(partial(dxl.servo_defaults, cal.hip_id, baud), dxl.SERVO_READ_ONLY),
            dxl.Device(partial(dxl.servo_defaults, cal.knee_id, baud), dxl.SERVO_READ_ONLY),
            dxl.Device(partial(dxl.node_defaults, cal.sensor_id), dxl.NODE_READ_ONLY),
        ]
        self.bus = dxl.DynamixelBus(devices, self.before_read, self.after_write, self.reset)
        for dev in devices[:2]:
            self.hold_present(dev)

    def hold_present(self, dev: dxl.Device) -> None:
        """Goal Position at power-on (and after a reboot): where the servo is."""
        self.before_read(dev)
        dev.put(dxl.GOAL_POSITION, 4, dev.get(dxl.PRESENT_POSITION, 4, True))

    def ticks(self, i: int, joint_rad: float) -> int:
        name = ("hip", "knee")[i]
        offset = self.cal.hip_tick_offset if i == 0 else self.cal.knee_tick_offset
        servo = self.cal.joint(name).servo_angle(joint_rad)
        return round(servo * 4096 / (2 * math.pi)) + 2048 + offset

    def before_read(self, dev: dxl.Device) -> None:
        p = self.plant
        if not dev.is_servo:
            counts = [p.ir_counts(), *p.fsr_counts(), int(p.time * 1e3) & 0xFFFF, 0, 0]
            for k, value in enumerate(counts):
                dev.put(dxl.NODE_SENSORS + 2 * k, 2, value)
            return
        i = self.joint_of.get(dev.ident)
        if i is None:
            return
        servo = p.servos[i]
        rpm = p.speed(i) * 60 / (2 * math.pi)
        velocity = round(self.cal.joint(("hip", "knee")[i]).sign * rpm / 0.229)
        current = round(servo.torque / servo.p.stall_torque * dev.get(38, 2))
        dev.put(dxl.PRESENT_POSITION, 4, self.ticks(i, p.servo_angle_reading(i)))
        dev.put(dxl.PRESENT_VELOCITY, 4, velocity)
        dev.put(dxl.PRESENT_CURRENT, 2, current)
        dev.put(dxl.MOVING, 1, int(abs(velocity) > dev.get(24, 4)))
        dev.put(dxl.REALTIME_TICK, 2, int(p.time * 1e3) % 32768)

    def reset(self, dev: dxl.Device) -> None:
        """A rebooted servo: torque off, holding where it is."""
        if dev.is_servo and dev.ident in self.joint_of:
            self.hold_present(dev)
            self.after_write(dev, dxl.TORQUE_ENABLE, 1)

    def after_write(self, dev: dxl.Device, address: int, size: int) -> None:
        i = self.joint_of.get(dev.ident)
        if i is None or not dev.is_servo:
            return
        end = address + size
        servo = self.plant.servos[i]
        if address <= dxl.TORQUE_ENABLE < end:
            servo.enabled = dev.table[dxl.TORQUE_ENABLE] != 0
        if (
            address < dxl.GOAL_POSITION + 4
            and end > dxl.GOAL_POSITION
            or address <= dxl.TORQUE_ENABLE < end
        ):
            goal = dev.get(dxl.GOAL_POSITION, 4, True)
            offset = self.cal.hip_tick_offset if i == 0 else self.cal.knee_tick_offset
            servo_rad = (goal - offset - 2048) * 2 * math.pi / 4096
            servo.command = self.cal.joint(("hip", "knee")[i]).model_angle(servo_rad)

    def boot(self, out: bytearray) -> None:
        pass  # Dynamixels speak only when spoken to

    def receive(self, data: bytes, now: float, out: Outbox) -> None:
        for delay, status in self.bus.receive(data):
            out.push(now + delay, status)

    def tick(self, now: float, out: Outbox) -> None:
        pass


@dataclass
class Outbox:
    """Bytes waiting to be sent, each message not before its time, at the baud rate."""

    bytes_per_s: float
    queue: deque[tuple[float, bytearray]]
    budget: float = 0.0

    def push(self, ready: float, data: bytes | bytearray) -> None:
        if data:
            self.queue.append((ready, bytearray(data)))

    def due(self, now: float, dt: float) -> bytes:
        """The bytes that may leave now (after `dt` s more of line time)."""
        self.budget = min(self.budget + dt * self.bytes_per_s, self.bytes_per_s * 0.05 + 64)
        out = bytearray()
        while self.queue and self.queue[0][0] <= now and len(out) < int(self.budget):
            ready, data = self.queue[0]
            take = int(self.budget) - len(out)
            out += data[:take]
            del data[:take]
            if not data:
                self.queue.popleft()
        self.budget -= len(out)
        return bytes(out)

    def unsend(self, data: bytes) -> None:
        """Puts back, first in line, what the pty did not take."""
        if data:
            self.queue.appendleft((0.0, bytearray(data)))
            self.budget += len(data)

    def clear(self) -> None:
        self.queue.clear()


def switch_bench(
    plant: Plant, path: str, bench_mjcf: Callable[[str], str] | None, now: float
) -> None:
    """``bench FILE``: the plant goes on with that bench file's export, reported on stderr;
    a file that cannot be used is reported and the plant keeps its model."""
    try:
        if bench_mjcf is None:
            raise ValueError("this bench takes no bench files")
        plant.switch_model(bench_mjcf(path))
    except ValueError as e:  # BadInput and PlantError are ValueErrors
        print(f"mujoco_bench: bench {path}: {e}; the plant keeps its model", file=sys.stderr)
        return
    print(f"mujoco_bench: bench {path} at {now:.3f} s", file=sys.stderr)


def open_pty() -> tuple[int, int, str]:
    """A pseudo-terminal in raw mode: (master, slave, the slave's path)."""
    master, slave = os.openpty()
    tty.setraw(slave, termios.TCSANOW)
    os.set_blocking(master, False)
    return master, slave, os.ttyname(slave)


def serve(
    plant: Plant,
    protocol: str,
    cal: Calibration,
    duration: float | None,
    bench_mjcf: Callable[[str], str] | None = None,
) -> None:
    """Opens the pty, prints its path and serves until killed (or `duration` s).
    `bench_mjcf` turns a bench file into its MJCF for ``bench FILE`` on stdin (None: the
    command is refused)."""
    bench: FirmataBench | DynamixelBench = (
        FirmataBench(plant, cal) if protocol == "firmata" else DynamixelBench(plant, cal)
    )
    master, slave, path = open_pty()
    sys.stdout.write(path + "\n")
    sys.stdout.flush()
    outbox = Outbox(cal.baud(protocol) / 10.0, deque())
    banner = bytearray()
    bench.boot(banner)
    start = time.monotonic()
    outbox.push(0.0, banner)
    stdin_open = True
    stdin_buf = b""
    silent_until = -1.0
    last = 0.0
    lag = 0.0
    try:
        while True:
            now = time.monotonic() - start
            if duration is not None and now >= duration:
                return
            wait = max(0.0, plant.dt - (now - plant.time))
            fds = [master, 0] if stdin_open else [master]
            ready, _, _ = select.select(fds, [], [], min(wait, 1e-3))
            data = b""
            if master in ready:
                try:
                    data = os.read(master, 4096)
                except (BlockingIOError, InterruptedError):
                    data = b""
            if stdin_open and 0 in ready:
                chunk = os.read(0, 4096)
                if not chunk:
                    stdin_open = False
                stdin_buf += chunk
                *lines, stdin_buf = stdin_buf.split(b"\n")
                for line in lines:
                    text = line.decode(errors="replace")
                    seconds = parse_command(text)
                    bench_file = parse_bench_command(text)
                    if seconds is not None:
                        print(
                            f"mujoco_bench: silent for {seconds} s at {now:.3f} s", file=sys.stderr
                        )
                        silent_until = now + seconds
                    elif bench_file is not None:
                        switch_bench(plant, bench_file, bench_mjcf, now)
                    elif text.strip():
                        print(
                            f"mujoco_bench: unknown command {text!r}: use `silent SECONDS` or "
                            "`bench FILE`",
                            file=sys.stderr,
                        )
            now = time.monotonic() - start
            steps = 0
            while plant.time + plant.dt <= now and steps < 50:
                plant.step()
                steps += 1
            lag = max(lag, now - plant.time)
            if plant.time + 0.05 < now:  # could not keep up: the plant slips behind the clock
                start += now - plant.time - plant.dt
            silent = now < silent_until
            if silent:
                outbox.clear()
            else:
                if data:
                    bench.receive(data, now, outbox)
                bench.tick(now, outbox)
            send = outbox.due(now, now - last)
            last = now
            if send:
                try:
                    written = os.write(master, send)
                except BlockingIOError:
                    outbox.clear()  # nobody reads (the host has not opened the port, or left)
                else:
                    outbox.unsend(send[written:])
    except KeyboardInterrupt:
        return
    finally:
        if lag > 0.05:
            print(
                f"mujoco_bench: the plant fell behind the wall clock by up to {lag * 1e3:.0f} ms",
                file=sys.stderr,
            )
        os.close(master)
        os.close(slave)
