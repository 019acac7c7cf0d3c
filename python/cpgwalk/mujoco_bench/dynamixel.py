"""The device side of Dynamixel Protocol 2.0 (ROBOTIS e-manual, "DYNAMIXEL Protocol 2.0"):
X-series servos in position mode and the bench's sensor node, written from the protocol
specification and the e-manual's X-series control table.

- :func:`crc16` (polynomial 0x8005, MSB first, initial value 0), :func:`stuff` and
  :func:`unstuff` (an ``FD`` inserted after every ``FF FF FD`` from the instruction to the
  last parameter);
- :class:`InstructionParser` finds instruction packets (``FF FF FD 00 ID LEN INST PARAM… CRC``)
  in the host's bytes, :func:`encode_status` writes status packets
  (``FF FF FD 00 ID LEN 55 ERR PARAM… CRC``);
- :class:`Device` is one ID's control table and :class:`DynamixelBus` a bus of devices that
  answers PING, READ, WRITE, REG WRITE / ACTION, REBOOT, FACTORY RESET, SYNC READ / WRITE and
  BULK READ / WRITE, with each device's Return Delay Time and Status Return Level.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
STATUS = 0x55
# Instructions.
PING, READ, WRITE, REG_WRITE, ACTION, FACTORY_RESET, REBOOT, CLEAR = 1, 2, 3, 4, 5, 6, 8, 0x10
SYNC_READ, SYNC_WRITE, BULK_READ, BULK_WRITE = 0x82, 0x83, 0x92, 0x93
# Error numbers of the status's ERR byte (bit 7 is the hardware alert).
RESULT_FAIL, INSTRUCTION_ERROR, CRC_ERROR, DATA_RANGE, DATA_LENGTH, DATA_LIMIT, ACCESS = range(1, 8)
#: The longest instruction accepted (LEN), to resynchronise after garbage.
MAX_LENGTH = 1024


def crc16(data: bytes, crc: int = 0) -> int:
    """The Protocol 2.0 CRC: CRC-16 with polynomial 0x8005, MSB first, initial value 0, no
    final XOR."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def stuff(region: bytes) -> bytes:
    """Byte stuffing of the instruction-to-last-parameter region: ``FF FF FD`` → ``FF FF FD FD``."""
    out = bytearray()
    for b in region:
        out.append(b)
        if out[-3:] == b"\xff\xff\xfd":
            out.append(0xFD)
    return bytes(out)


def unstuff(region: bytes) -> bytes:
    """The inverse of :func:`stuff`: the ``FD`` after each ``FF FF FD`` is dropped."""
    out = bytearray()
    i = 0
    while i < len(region):
        out.append(region[i])
        if out[-3:] == b"\xff\xff\xfd" and region[i + 1 : i + 2] == b"\xfd":
            i += 1
        i += 1
    return bytes(out)


def encode_packet(ident: int, body: bytes) -> bytes:
    """A packet of `ident` with the (unstuffed) instruction/status region `body`."""
    region = stuff(body)
    head = HEADER + bytes((ident,)) + (len(region) + 2).to_bytes(2, "little")
    crc = crc16(head + region)
    return head + region + crc.to_bytes(2, "little")


def encode_status(ident: int, error: int, params: bytes = b"") -> bytes:
    """A status packet: ``55``, the error byte, the parameters."""
    return encode_packet(ident, bytes((STATUS, error)) + params)


def encode_instruction(ident: int, instruction: int, params: bytes = b"") -> bytes:
    """An instruction packet (the host's side, for tests)."""
    return encode_packet(ident, bytes((instruction,)) + params)


@dataclass(frozen=True)
class Instruction:
    """A received instruction packet: ``crc_ok`` False if its CRC did not match (then
    ``instruction`` and ``params`` are not to be trusted)."""

    ident: int
    instruction: int
    params: bytes
    crc_ok: bool = True


class InstructionParser:
    """Finds instruction packets in a byte stream, skipping what is not one."""

    def __init__(self) -> None:
        self.buf = bytearray()
        self.skipped = 0

    def feed(self, data: bytes) -> list[Instruction]:
        """Every packet completed by `data`."""
        self.buf += data
        out: list[Instruction] = []
        while True:
            start = self.buf.find(HEADER)
            if start < 0:
                keep = 3  # a header may be split across reads
                self.skipped += max(0, len(self.buf) - keep)
                del self.buf[: max(0, len(self.buf) - keep)]
                return out
            if start:
                self.skipped += start
                del self.buf[:start]
            if len(self.buf) < 7:
                return out
            length = int.from_bytes(self.buf[5:7], "little")
            if not 3 <= length <= MAX_LENGTH:
                self.skipped += 1
                del self.buf[:1]
                continue
            if len(self.buf) < 7 + length:
                return out
            packet = bytes(self.buf[: 7 + length])
            del self.buf[: 7 + length]
            region = unstuff(packet[7:-2])
            ok = crc16(packet[:-2]) == int.from_bytes(packet[-2:], "little")
            out.append(Instruction(packet[4], region[0], region[1:], ok))


# ---- The X-series control table ---------------------------------------------------------

#: Control table size served (EEPROM 0–63, RAM 64–255; the indirect items are plain memory).
TABLE_SIZE = 256
EEPROM_END = 64
MODEL_NUMBER, FIRMWARE_VERSION, ID, BAUD_RATE, RETURN_DELAY = 0, 6, 7, 8, 9
OPERATING_MODE, MAX_POSITION, MIN_POSITION = 11, 48, 52
TORQUE_ENABLE, STATUS_RETURN_LEVEL, HARDWARE_ERROR = 64, 68, 70
GOAL_POSITION, REALTIME_TICK, MOVING = 116, 120, 122
PRESENT_CURRENT, PRESENT_VELOCITY, PRESENT_POSITION = 126, 128, 132
PRESENT_VOLTAGE, PRESENT_TEMPERATURE = 144, 146
XM430_W350 = 1020
BAUD_CODES = {
    9_600: 0,
    57_600: 1,
    115_200: 2,
    1_000_000: 3,
    2_000_000: 4,
    3_000_000: 5,
    4_000_000: 6,
    4_500_000: 7,
}
#: Read-only bytes of a servo's table: model, firmware, hardware error, registered flag and
#: the present values (120–147).
SERVO_READ_ONLY = frozenset([*range(0, 7), 69, 70, *range(120, 148)])
#: The sensor node's table (crates/bench-io's sensor_node contract): model "CP", counts of
#: A0, A1, A2, a sample counter, A3, A4, all read-only.
NODE_MODEL = 0x5043
NODE_SENSORS = 128
NODE_READ_ONLY = frozenset([*range(0, 7), *range(128, 140)])


def servo_defaults(ident: int, baud: int) -> bytearray:
    """An XM430-W350's factory control table, with `ident` and the bus's baud code."""
    t = bytearray(TABLE_SIZE)

    def put(address: int, size: int, value: int) -> None:
        t[address : address + size] = value.to_bytes(size, "little", signed=value < 0)

    put(MODEL_NUMBER, 2, XM430_W350)
    put(FIRMWARE_VERSION, 1, 46)
    put(ID, 1, ident)
    put(BAUD_RATE, 1, BAUD_CODES.get(baud, 1))
    put(RETURN_DELAY, 1, 250)
    put(OPERATING_MODE, 1, 3)
    put(12, 1, 255)  # secondary ID
    put(13, 1, 2)  # protocol type
    put(24, 4, 10)  # moving threshold
    put(31, 1, 80)  # temperature limit
    put(32, 2, 160)  # max voltage
    put(34, 2, 95)  # min voltage
    put(36, 2, 885)  # PWM limit
    put(38, 2, 1193)  # current limit
    put(44, 4, 200)  # velocity limit
    put(MAX_POSITION, 4, 4095)
    put(MIN_POSITION, 4, 0)
    put(63, 1, 52)  # shutdown
    put(STATUS_RETURN_LEVEL, 1, 2)
    put(76, 2, 1920)  # velocity I gain
    put(78, 2, 100)  # velocity P gain
    put(84, 2, 800)  # position P gain
    put(PRESENT_VOLTAGE, 2, 120)
    put(PRESENT_TEMPERATURE, 1, 30)
    return t


def node_defaults(ident: int) -> bytearray:
    """The sensor node's table at power-on."""
    t = bytearray(TABLE_SIZE)
    t[0:2] = NODE_MODEL.to_bytes(2, "little")
    t[FIRMWARE_VERSION] = 1
    t[ID] = ident
    t[STATUS_RETURN_LEVEL] = 2
    return t


class Device:
    """One device on the bus: its control table and which bytes the host may write."""

    def __init__(self, factory: Callable[[], bytearray], read_only: frozenset[int]) -> None:
        self.factory = factory
        self.read_only = read_only
        self.table = factory()
        self.registered: tuple[int, bytes] | None = None

    @property
    def ident(self) -> int:
        return self.table[ID]

    def get(self, address: int, size: int, signed: bool = False) -> int:
        return int.from_bytes(self.table[address : address + size], "little", signed=signed)

    def put(self, address: int, size: int, value: int) -> None:
        self.table[address : address + size] = (value & ((1 << 8 * size) - 1)).to_bytes(
            size, "little"
        )

    def check_write(self, address: int, data: bytes) -> int:
        """The error number a write would get (0: allowed)."""
        end = address + len(data)
        if not data:
            return DATA_LENGTH
        if end > TABLE_SIZE:
            return DATA_RANGE
        if any(a in self.read_only for a in range(address, end)):
            return ACCESS
        if address < EEPROM_END and self.table[TORQUE_ENABLE] and self.is_servo:
            return ACCESS  # EEPROM is writable only with the torque off
        if self.is_servo and address <= GOAL_POSITION < end and end >= GOAL_POSITION + 4:
            goal = int.from_bytes(
                data[GOAL_POSITION - address : GOAL_POSITION - address + 4], "little", signed=True
            )
            if self.table[OPERATING_MODE] == 3 and not (
                self.get(MIN_POSITION, 4, True) <= goal <= self.get(MAX_POSITION, 4, True)
            ):
                return DATA_LIMIT
        return 0

    @property
    def is_servo(self) -> bool:
        return self.get(MODEL_NUMBER, 2) != NODE_MODEL


class DynamixelBus:
    """The devices on one bus. :meth:`receive` takes the host's bytes and returns the status
    packets to send, each with the delay (s) its device waits before answering.

    `before_read(device)` is called before a device's table is read (to refresh its present
    values), `after_write(device, address, size)` after the host wrote to it, and
    `on_reset(device)` after a REBOOT or FACTORY RESET has restored its table (torque off).
    """

    def __init__(
        self,
        devices: list[Device],
        before_read: Callable[[Device], None],
        after_write: Callable[[Device, int, int], None],
        on_reset: Callable[[Device], None] = lambda device: None,
    ) -> None:
        self.devices = devices
        self.before_read = before_read
        self.after_write = after_write
        self.on_reset = on_reset
        self.parser = InstructionParser()
        self.crc_errors = 0

    def device(self, ident: int) -> Device | None:
        return next((d for d in self.devices if d.ident == ident), None)

    def receive(self, data: bytes) -> list[tuple[float, bytes]]:
        out: list[tuple[float, bytes]] = []
        for packet in self.parser.feed(data):
            self.handle(packet, out)
        return out

    def reply(
        self, dev: Device, error: int, params: bytes, out: list[tuple[float, bytes]], kind: int
    ) -> None:
        """Queues `dev`'s status unless its Status Return Level keeps it quiet."""
        level = dev.table[STATUS_RETURN_LEVEL]
        if kind == PING or (kind == READ and level >= 1) or level >= 2:
            out.append((dev.table[RETURN_DELAY] * 2e-6, encode_status(dev.ident, error, params)))

    def read(self, dev: Device, address: int, length: int) -> tuple[int, bytes]:
        if address + length > TABLE_SIZE:
            return DATA_RANGE, b""
        self.before_read(dev)
        return 0, bytes(dev.table[address : address + length])

    def write(self, dev: Device, address: int, data: bytes) -> int:
        error = dev.check_write(address, data)
        if error == 0:
            dev.table[address : address + len(data)] = data
            self.after_write(dev, address, len(data))
        return error

    def handle(self, p: Instruction, out: list[tuple[float, bytes]]) -> None:
        targets = (
            self.devices
            if p.ident == BROADCAST_ID
            else [d for d in self.devices if d.ident == p.ident]
        )
        if not p.crc_ok:
            self.crc_errors += 1
            for dev in targets if p.ident != BROADCAST_ID else []:
                self.reply(dev, CRC_ERROR, b"", out, WRITE)
            return
        inst, params = p.instruction, p.params
        if inst in (SYNC_READ, SYNC_WRITE, BULK_READ, BULK_WRITE):
            if p.ident == BROADCAST_ID:
                self.handle_multi(inst, params, out)
            return
        for dev in targets:
            answer = p.ident != BROADCAST_ID or inst == PING
            error, data = self.single(dev, inst, params)
            if answer:
                self.reply(dev, error, data, out, inst)

    def single(self, dev: Device, inst: int, params: bytes) -> tuple[int, bytes]:
        if inst == PING:
            return 0, bytes(dev.table[MODEL_NUMBER : MODEL_NUMBER + 2]) + bytes(
                (dev.table[FIRMWARE_VERSION],)
            )
        if inst == READ:
            if len(params) != 4:
                return DATA_LENGTH, b""
            return self.read(
                dev, int.from_bytes(params[:2], "little"), int.from_bytes(params[2:], "little")
            )
        if inst == WRITE:
            if len(params) < 3:
                return DATA_LENGTH, b""
            return self.write(dev, int.from_bytes(params[:2], "little"), params[2:]), b""
        if inst == REG_WRITE:
            if len(params) < 3:
                return DATA_LENGTH, b""
            address, data = int.from_bytes(params[:2], "little"), params[2:]
            error = dev.check_write(address, data)
            if error == 0:
                dev.registered = (address, data)
                dev.table[69] = 1
            return error, b""
        if inst == ACTION:
            if dev.registered is None:
                return RESULT_FAIL, b""
            address, data = dev.registered
            dev.registered, dev.table[69] = None, 0
            return self.write(dev, address, data), b""
        if inst in (REBOOT, FACTORY_RESET):
            keep_id = dev.table[ID]
            dev.table = dev.factory()
            if inst == REBOOT:
                dev.table[ID] = keep_id
            self.on_reset(dev)
            return 0, b""
        return INSTRUCTION_ERROR, b""

    def handle_multi(self, inst: int, params: bytes, out: list[tuple[float, bytes]]) -> None:
        if inst in (SYNC_READ, SYNC_WRITE):
            if len(params) < 4:
                return
            address = int.from_bytes(params[:2], "little")
            length = int.from_bytes(params[2:4], "little")
            rest = params[4:]
            if inst == SYNC_READ:
                for ident in rest:
                    dev = self.device(ident)
                    if dev is not None:
                        error, data = self.read(dev, address, length)
                        self.reply(dev, error, data, out, READ)
                return
            step = 1 + length
            for i in range(0, len(rest) - step + 1, step):
                dev = self.device(rest[i])
                if dev is not None:
                    self.write(dev, address, rest[i + 1 : i + step])
            return
        i = 0
        while i + 5 <= len(params):
            ident = params[i]
            address = int.from_bytes(params[i + 1 : i + 3], "little")
            length = int.from_bytes(params[i + 3 : i + 5], "little")
            dev = self.device(ident)
            if inst == BULK_READ:
                i += 5
                if dev is not None:
                    error, data = self.read(dev, address, length)
                    self.reply(dev, error, data, out, READ)
            else:
                data = params[i + 5 : i + 5 + length]
                i += 5 + length
                if dev is not None and len(data) == length:
                    self.write(dev, address, data)
