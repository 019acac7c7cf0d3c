"""The board side of StandardFirmata 2.5 (an Arduino Uno running the stock sketch), written
from the Firmata protocol (``firmata/protocol`` protocol.md, servos.md) and the behaviour of
the StandardFirmata sketch that the protocol documents.

- :class:`HostParser` splits the host's bytes into messages (MIDI-style: a command byte with
  bit 7 set and a fixed number of 7-bit data bytes, or a SysEx frame ``F0 … F7``);
- the ``encode_*`` functions write what a board sends;
- :class:`FirmataBoard` is an Uno: 20 pins (digital 2–13 can drive a servo, A0–A5 are pins
  14–19), the version and firmware queries, the capability and analog-mapping queries, pin
  modes, SERVO_CONFIG and servo writes (ANALOG_MESSAGE and EXTENDED_ANALOG, a value below
  544 read as degrees and from 544 on as microseconds), analog reporting every sampling
  interval, and SYSTEM_RESET.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

# Command bytes (the low nibble of the first four carries a channel, pin or port).
DIGITAL_MESSAGE = 0x90
ANALOG_MESSAGE = 0xE0
REPORT_ANALOG = 0xC0
REPORT_DIGITAL = 0xD0
SET_PIN_MODE = 0xF4
SET_DIGITAL_PIN_VALUE = 0xF5
REPORT_VERSION = 0xF9
SYSTEM_RESET = 0xFF
START_SYSEX = 0xF0
END_SYSEX = 0xF7
# SysEx IDs.
EXTENDED_ANALOG = 0x6F
ANALOG_MAPPING_QUERY = 0x69
ANALOG_MAPPING_RESPONSE = 0x6A
CAPABILITY_QUERY = 0x6B
CAPABILITY_RESPONSE = 0x6C
PIN_STATE_QUERY = 0x6D
PIN_STATE_RESPONSE = 0x6E
SERVO_CONFIG = 0x70
STRING_DATA = 0x71
REPORT_FIRMWARE = 0x79
SAMPLING_INTERVAL = 0x7A
# Pin modes.
INPUT, OUTPUT, ANALOG, PWM, SERVO, I2C, PULLUP = 0x00, 0x01, 0x02, 0x03, 0x04, 0x06, 0x0B

PROTOCOL_VERSION = (2, 5)
FIRMWARE_VERSION = (2, 5)
FIRMWARE_NAME = "StandardFirmata"
#: The Servo library's default pulse range (µs), and the value from which a write is µs.
SERVO_MIN_US, SERVO_MAX_US = 544, 2400
DEFAULT_PULSE_US = 1500
DEFAULT_SAMPLING_MS = 19
#: The Uno: pins 0–19, 0 and 1 the serial port, 14–19 the analog inputs A0–A5, PWM on 3, 5,
#: 6, 9, 10, 11, the Servo library's 12 servos on the digital pins 2–13, I2C on A4/A5.
PINS = 20
FIRST_ANALOG_PIN = 14
PWM_PINS = frozenset({3, 5, 6, 9, 10, 11})
SERVO_PINS = frozenset(range(2, 14))

#: Data bytes after each channel command (by the high nibble) and system command.
DATA_BYTES = {0x90: 2, 0xE0: 2, 0xC0: 1, 0xD0: 1, 0xF4: 2, 0xF5: 2, 0xF9: 0, 0xFF: 0}


@dataclass(frozen=True)
class Message:
    """One host message: the command byte (channel nibble included) and its data bytes; for
    a SysEx frame, ``command`` is ``F0`` and ``data`` is the ID and payload."""

    command: int
    data: bytes


@dataclass
class HostParser:
    """Splits a byte stream into :class:`Message` s. Stray data bytes are skipped; a command
    byte interrupts an unfinished message (which is dropped) as on the board."""

    sysex: bytearray | None = None
    command: int | None = None
    need: int = 0
    data: bytearray = field(default_factory=bytearray)
    skipped: int = 0

    def push(self, byte: int) -> Message | None:
        """Feeds one byte; returns a message when one is complete."""
        if self.sysex is not None:
            if byte == END_SYSEX:
                frame, self.sysex = bytes(self.sysex), None
                return Message(START_SYSEX, frame) if frame else None
            if byte < 0x80:
                self.sysex.append(byte)
                return None
            self.sysex = None  # a command byte inside SysEx: the frame is lost
        if byte >= 0x80:
            if byte == START_SYSEX:
                self.sysex, self.command = bytearray(), None
                return None
            kind = byte & 0xF0 if byte < 0xF0 else byte
            if kind not in DATA_BYTES:
                self.command = None
                self.skipped += 1
                return None
            self.command, self.need, self.data = byte, DATA_BYTES[kind], bytearray()
        elif self.command is None:
            self.skipped += 1
            return None
        else:
            self.data.append(byte)
        if len(self.data) == self.need:
            message = Message(self.command, bytes(self.data))
            self.command = None
            return message
        return None

    def feed(self, data: bytes) -> list[Message]:
        """Every message completed by `data`."""
        return [m for b in data if (m := self.push(b)) is not None]


def seven_bit(value: int) -> bytes:
    """A 14-bit value as two 7-bit bytes, LSB first."""
    return bytes((value & 0x7F, (value >> 7) & 0x7F))


def encode_version() -> bytes:
    """REPORT_VERSION: ``F9 major minor``."""
    return bytes((REPORT_VERSION, *PROTOCOL_VERSION))


def encode_firmware() -> bytes:
    """REPORT_FIRMWARE: ``F0 79 major minor <name, 2 bytes a char> F7``."""
    name = b"".join(seven_bit(ord(c)) for c in FIRMWARE_NAME)
    return bytes((START_SYSEX, REPORT_FIRMWARE, *FIRMWARE_VERSION)) + name + bytes((END_SYSEX,))


def encode_analog(channel: int, value: int) -> bytes:
    """ANALOG_MESSAGE: ``E0|channel LSB MSB``."""
    return bytes((ANALOG_MESSAGE | (channel & 0x0F),)) + seven_bit(value)


def pin_capabilities(pin: int) -> list[tuple[int, int]]:
    """The (mode, resolution) pairs an Uno's StandardFirmata advertises for a pin."""
    if pin < 2:
        return []  # the serial port
    caps = [(INPUT, 1), (PULLUP, 1), (OUTPUT, 1)]
    if pin >= FIRST_ANALOG_PIN:
        caps.append((ANALOG, 10))
    if pin in PWM_PINS:
        caps.append((PWM, 8))
    if pin in SERVO_PINS:
        caps.append((SERVO, 14))
    if pin in (18, 19):
        caps.append((I2C, 1))
    return caps


def encode_capabilities() -> bytes:
    """CAPABILITY_RESPONSE: per pin its (mode, resolution) pairs, each pin closed by 7F."""
    body = bytearray((START_SYSEX, CAPABILITY_RESPONSE))
    for pin in range(PINS):
        for mode, resolution in pin_capabilities(pin):
            body += bytes((mode, resolution))
        body.append(0x7F)
    body.append(END_SYSEX)
    return bytes(body)


def encode_analog_mapping() -> bytes:
    """ANALOG_MAPPING_RESPONSE: per pin its analog channel, or 7F."""
    channels = [p - FIRST_ANALOG_PIN if p >= FIRST_ANALOG_PIN else 0x7F for p in range(PINS)]
    return bytes((START_SYSEX, ANALOG_MAPPING_RESPONSE, *channels, END_SYSEX))


def encode_pin_state(pin: int, mode: int, state: int) -> bytes:
    """PIN_STATE_RESPONSE: ``F0 6E pin mode state(7-bit groups, LSB first) F7``."""
    groups = [state & 0x7F]
    state >>= 7
    while state:
        groups.append(state & 0x7F)
        state >>= 7
    return bytes((START_SYSEX, PIN_STATE_RESPONSE, pin, mode, *groups, END_SYSEX))


@dataclass
class ServoPin:
    """A servo the Servo library drives on a pin: its pulse range and the pulse it sends."""

    min_us: int = SERVO_MIN_US
    max_us: int = SERVO_MAX_US
    pulse_us: int = DEFAULT_PULSE_US
    attached: bool = False

    def write(self, value: int) -> None:
        """``Servo::write``: below 544 degrees (clamped to 0–180, mapped onto min..max),
        from 544 on microseconds (clamped to min..max)."""
        if value < SERVO_MIN_US:
            degrees = max(0, min(180, value))
            value = self.min_us + (degrees * (self.max_us - self.min_us)) // 180
        self.pulse_us = max(self.min_us, min(self.max_us, value))


class FirmataBoard:
    """An Uno running StandardFirmata. Feed it the host's bytes with :meth:`receive` and the
    passing of time with :meth:`tick`; it appends what it sends to the outbox given to
    both. `read_channel(channel)` gives an analog channel's ADC counts at the moment it is
    sampled, and `on_servo(pin, pulse_us or None)` hears about every servo pulse change
    (``None``: detached, no more pulses)."""

    def __init__(
        self,
        read_channel: Callable[[int], int],
        on_servo: Callable[[int, int | None], None],
    ) -> None:
        self.read_channel = read_channel
        self.on_servo = on_servo
        self.parser = HostParser()
        self.servos: dict[int, ServoPin] = {}
        self.modes = [OUTPUT] * PINS
        self.values = [0] * PINS
        self.reporting = 0  # bit per analog channel
        self.sampling_ms = DEFAULT_SAMPLING_MS
        self.next_sample_ms = 0.0
        self.reset(None)

    def boot(self, out: bytearray) -> None:
        """What the sketch sends as it starts: the version, then the firmware."""
        out += encode_version() + encode_firmware()

    def reset(self, out: bytearray | None) -> None:
        """SYSTEM_RESET: analog pins to ANALOG (not reporting), the others OUTPUT, servos
        detached, the default sampling interval."""
        for pin in range(PINS):
            self.set_pin_mode(pin, ANALOG if pin >= FIRST_ANALOG_PIN else OUTPUT, None)
        self.reporting = 0
        self.sampling_ms = DEFAULT_SAMPLING_MS

    def detach(self, pin: int) -> None:
        servo = self.servos.get(pin)
        if servo is not None and servo.attached:
            servo.attached = False
            self.on_servo(pin, None)

    def attach(self, pin: int, min_us: int | None, max_us: int | None) -> None:
        servo = self.servos.setdefault(pin, ServoPin())
        if min_us is not None and max_us is not None:
            # The Servo library keeps (544 − min)/4 and (2400 − max)/4 (C division), 4 µs steps.
            servo.min_us = SERVO_MIN_US - 4 * int((SERVO_MIN_US - min_us) / 4)
            servo.max_us = SERVO_MAX_US - 4 * int((SERVO_MAX_US - max_us) / 4)
        else:
            servo.min_us, servo.max_us = SERVO_MIN_US, SERVO_MAX_US
        servo.attached = True
        servo.pulse_us = max(servo.min_us, min(servo.max_us, servo.pulse_us))
        self.on_servo(pin, servo.pulse_us)

    def set_pin_mode(self, pin: int, mode: int, out: bytearray | None) -> None:
        if not 0 <= pin < PINS:
            return
        if mode != SERVO:
            self.detach(pin)
        if pin >= FIRST_ANALOG_PIN:
            self.report_analog(pin - FIRST_ANALOG_PIN, mode == ANALOG, out)
        if mode == SERVO and pin in SERVO_PINS:
            self.modes[pin] = SERVO
            servo = self.servos.get(pin)
            if servo is None or not servo.attached:
                self.attach(pin, None, None)
        elif mode in (m for m, _ in pin_capabilities(pin)):
            self.modes[pin] = mode

    def report_analog(self, channel: int, enable: bool, out: bytearray | None) -> None:
        """REPORT_ANALOG; when turned on the current value is sent at once (not during a
        reset, `out` None)."""
        if not 0 <= channel < PINS - FIRST_ANALOG_PIN:
            return
        if enable:
            self.reporting |= 1 << channel
            if out is not None:
                out += encode_analog(channel, self.read_channel(channel))
        else:
            self.reporting &= ~(1 << channel)

    def analog_write(self, pin: int, value: int) -> None:
        servo = self.servos.get(pin)
        if self.modes[pin] == SERVO and servo is not None and servo.attached:
            servo.write(value)
            self.on_servo(pin, servo.pulse_us)

    def receive(self, data: bytes, out: bytearray) -> None:
        """Handles the host's bytes, appending the answers to `out`."""
        for message in self.parser.feed(data):
            self.handle(message, out)

    def handle(self, msg: Message, out: bytearray) -> None:
        c, d = msg.command, msg.data
        kind = c & 0xF0 if c < 0xF0 else c
        if kind == ANALOG_MESSAGE:
            self.analog_write(c & 0x0F, d[0] | d[1] << 7)
        elif kind == REPORT_ANALOG:
            self.report_analog(c & 0x0F, d[0] != 0, out)
        elif kind == SET_PIN_MODE:
            self.set_pin_mode(d[0], d[1], out)
        elif kind == SET_DIGITAL_PIN_VALUE:
            if d[0] < PINS and self.modes[d[0]] == OUTPUT:
                self.values[d[0]] = d[1] & 1
        elif kind == REPORT_VERSION:
            out += encode_version()
        elif kind == SYSTEM_RESET:
            self.reset(out)
        elif kind == START_SYSEX:
            self.sysex(d[0], d[1:], out)
        # DIGITAL_MESSAGE and REPORT_DIGITAL: no digital pin is wired on this bench.

    def sysex(self, ident: int, p: bytes, out: bytearray) -> None:
        if ident == REPORT_FIRMWARE:
            out += encode_firmware()
        elif ident == CAPABILITY_QUERY:
            out += encode_capabilities()
        elif ident == ANALOG_MAPPING_QUERY:
            out += encode_analog_mapping()
        elif ident == SAMPLING_INTERVAL and len(p) >= 2:
            self.sampling_ms = max(1, p[0] | p[1] << 7)
        elif ident == SERVO_CONFIG and len(p) >= 5 and p[0] in SERVO_PINS:
            pin = p[0]
            self.detach(pin)
            self.attach(pin, p[1] | p[2] << 7, p[3] | p[4] << 7)
            self.modes[pin] = SERVO
        elif ident == EXTENDED_ANALOG and len(p) >= 2 and p[0] < PINS:
            value = 0
            for i, b in enumerate(p[1:4]):
                value |= b << (7 * i)
            self.analog_write(p[0], value)
        elif ident == PIN_STATE_QUERY and len(p) >= 1 and p[0] < PINS:
            pin = p[0]
            servo = self.servos.get(pin)
            state = servo.pulse_us if self.modes[pin] == SERVO and servo else self.values[pin]
            out += encode_pin_state(pin, self.modes[pin], state)

    def tick(self, now_ms: float, out: bytearray) -> None:
        """Sends the analog reports due by `now_ms` (ms since boot): every reporting
        channel, in channel order, once per sampling interval."""
        if now_ms < self.next_sample_ms:
            return
        if self.next_sample_ms + self.sampling_ms < now_ms:
            self.next_sample_ms = now_ms  # fell behind (or just started): no burst
        self.next_sample_ms += self.sampling_ms
        for channel in range(PINS - FIRST_ANALOG_PIN):
            pin = FIRST_ANALOG_PIN + channel
            if self.reporting >> channel & 1 and self.modes[pin] == ANALOG:
                out += encode_analog(channel, self.read_channel(channel))
