//! Host → board commands: [`Command::encode`] for the host, [`CommandParser`] for a board
//! (or a board emulator).
//!
//! | command | bytes |
//! |---|---|
//! | [`Command::ReportVersion`] | `F9` |
//! | [`Command::FirmwareQuery`] | `F0 79 F7` |
//! | [`Command::CapabilityQuery`] | `F0 6B F7` |
//! | [`Command::AnalogMappingQuery`] | `F0 69 F7` |
//! | [`Command::PinStateQuery`] | `F0 6D pin F7` |
//! | [`Command::SetPinMode`] | `F4 pin mode` |
//! | [`Command::SetDigitalPinValue`] | `F5 pin 0/1` |
//! | [`Command::ReportAnalog`] | `C0+ch 0/1` |
//! | [`Command::ReportDigital`] | `D0+port 0/1` |
//! | [`Command::DigitalPortWrite`] | `90+port bits0-6 bit7` |
//! | [`Command::AnalogWrite`] | `E0+pin lsb msb` (pins 0–15, 14 bits) |
//! | [`Command::ExtendedAnalogWrite`] | `F0 6F pin b0-6 b7-13 [b14-20] F7` |
//! | [`Command::ServoConfig`] | `F0 70 pin minL minH maxL maxH F7` |
//! | [`Command::SamplingInterval`] | `F0 7A lsb msb F7` |
//! | [`Command::SystemReset`] | `FF` |
//!
//! A servo is written in microseconds with [`Command::servo_write_us`], which picks
//! ANALOG_MESSAGE or EXTENDED_ANALOG by pin. Values below 544 would be read as degrees by
//! StandardFirmata, so it refuses them.

use super::constants::{
    MAX_7BIT, MAX_14BIT, MAX_21BIT, MAX_ANALOG_MESSAGE_CHANNEL, PinMode,
    SERVO_MICROSECONDS_THRESHOLD, command_byte, sysex,
};
use super::frame::{Direction, Frame, Framer, ParserStats, join7_le, join14, split14};
use crate::wire::{EncodeError, Writer, check_max, check_range};

/// The longest encoded [`Command`] (an EXTENDED_ANALOG write with three value bytes).
pub const MAX_COMMAND_LEN: usize = 8;

/// One host → board command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Ask for the protocol version (`F9`).
    ReportVersion,
    /// Ask for the firmware name and version.
    FirmwareQuery,
    /// Ask for every pin's modes and resolutions.
    CapabilityQuery,
    /// Ask for the analog channel of every pin.
    AnalogMappingQuery,
    /// Ask for one pin's mode and state.
    PinStateQuery {
        /// The pin (0–127).
        pin: u8,
    },
    /// Set a pin's mode (a bare SERVO attaches with 544–2400 µs).
    SetPinMode {
        /// The pin (0–127).
        pin: u8,
        /// The mode.
        mode: PinMode,
    },
    /// Drive one digital output pin.
    SetDigitalPinValue {
        /// The pin (0–127).
        pin: u8,
        /// High (`true`) or low.
        high: bool,
    },
    /// Start or stop the stream of ANALOG_MESSAGEs for one analog channel.
    ReportAnalog {
        /// The analog channel (0–15; A0 = 0).
        channel: u8,
        /// On or off.
        enable: bool,
    },
    /// Start or stop DIGITAL_MESSAGEs for one 8-pin port.
    ReportDigital {
        /// The port (0–15).
        port: u8,
        /// On or off.
        enable: bool,
    },
    /// Write all eight pins of a digital port.
    DigitalPortWrite {
        /// The port (0–15).
        port: u8,
        /// Bit `i` drives pin `8·port + i`.
        pins: u8,
    },
    /// PWM or servo write to pins 0–15 (servo: microseconds if ≥ 544).
    AnalogWrite {
        /// The pin (0–15).
        pin: u8,
        /// The value (14 bits).
        value: u16,
    },
    /// PWM or servo write to any pin, with up to 21 bits of value.
    ExtendedAnalogWrite {
        /// The pin (0–127).
        pin: u8,
        /// The value (21 bits).
        value: u32,
    },
    /// Attach a servo with pulse limits (µs) and put the pin in SERVO mode.
    ServoConfig {
        /// The pin (0–127).
        pin: u8,
        /// The shortest pulse (µs, 14 bits).
        min_us: u16,
        /// The longest pulse (µs, 14 bits).
        max_us: u16,
    },
    /// Set the interval between analog reports (ms, 14 bits; StandardFirmata's minimum is 1).
    SamplingInterval {
        /// The interval (ms).
        ms: u16,
    },
    /// Reset the board's Firmata state (`FF`).
    SystemReset,
}

impl Command {
    /// A servo pulse write in microseconds: ANALOG_MESSAGE for pins 0–15, EXTENDED_ANALOG
    /// above. Fails for pulses below 544 µs, which StandardFirmata would read as degrees.
    pub fn servo_write_us(pin: u8, pulse_us: u16) -> Result<Self, EncodeError> {
        check_range(
            "servo pulse (µs; below 544 StandardFirmata reads degrees)",
            u32::from(pulse_us),
            u32::from(SERVO_MICROSECONDS_THRESHOLD),
            u32::from(MAX_14BIT),
        )?;
        Ok(if pin <= MAX_ANALOG_MESSAGE_CHANNEL {
            Self::AnalogWrite {
                pin,
                value: pulse_us,
            }
        } else {
            Self::ExtendedAnalogWrite {
                pin,
                value: u32::from(pulse_us),
            }
        })
    }

    /// Writes the command's bytes at the start of `out` and returns their number.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, EncodeError> {
        let mut w = Writer::new(out);
        match *self {
            Self::ReportVersion => w.push(command_byte::REPORT_VERSION)?,
            Self::FirmwareQuery => sysex_frame(&mut w, sysex::REPORT_FIRMWARE, &[])?,
            Self::CapabilityQuery => sysex_frame(&mut w, sysex::CAPABILITY_QUERY, &[])?,
            Self::AnalogMappingQuery => sysex_frame(&mut w, sysex::ANALOG_MAPPING_QUERY, &[])?,
            Self::PinStateQuery { pin } => {
                check_pin(pin)?;
                sysex_frame(&mut w, sysex::PIN_STATE_QUERY, &[pin])?;
            }
            Self::SetPinMode { pin, mode } => {
                check_pin(pin)?;
                check_max("pin mode", u32::from(mode.0), u32::from(MAX_7BIT))?;
                w.extend(&[command_byte::SET_PIN_MODE, pin, mode.0])?;
            }
            Self::SetDigitalPinValue { pin, high } => {
                check_pin(pin)?;
                w.extend(&[command_byte::SET_DIGITAL_PIN_VALUE, pin, u8::from(high)])?;
            }
            Self::ReportAnalog { channel, enable } => {
                check_nibble("analog channel", channel)?;
                w.extend(&[command_byte::REPORT_ANALOG | channel, u8::from(enable)])?;
            }
            Self::ReportDigital { port, enable } => {
                check_nibble("digital port", port)?;
                w.extend(&[command_byte::REPORT_DIGITAL | port, u8::from(enable)])?;
            }
            Self::DigitalPortWrite { port, pins } => {
                check_nibble("digital port", port)?;
                w.extend(&[command_byte::DIGITAL_MESSAGE | port, pins & 0x7F, pins >> 7])?;
            }
            Self::AnalogWrite { pin, value } => {
                check_nibble("ANALOG_MESSAGE pin", pin)?;
                check_max("analog value", u32::from(value), u32::from(MAX_14BIT))?;
                let [lsb, msb] = split14(value);
                w.extend(&[command_byte::ANALOG_MESSAGE | pin, lsb, msb])?;
            }
            Self::ExtendedAnalogWrite { pin, value } => {
                check_pin(pin)?;
                check_max("extended analog value", value, MAX_21BIT)?;
                let bytes = [
                    (value & 0x7F) as u8,
                    ((value >> 7) & 0x7F) as u8,
                    (value >> 14) as u8,
                ];
                let n = if value > u32::from(MAX_14BIT) { 3 } else { 2 };
                let [b0, b1, b2] = bytes;
                let body = [pin, b0, b1, b2];
                sysex_frame(
                    &mut w,
                    sysex::EXTENDED_ANALOG,
                    body.get(..1 + n).unwrap_or_default(),
                )?;
            }
            Self::ServoConfig {
                pin,
                min_us,
                max_us,
            } => {
                check_pin(pin)?;
                check_max("servo min (µs)", u32::from(min_us), u32::from(MAX_14BIT))?;
                check_max("servo max (µs)", u32::from(max_us), u32::from(MAX_14BIT))?;
                let [min_l, min_h] = split14(min_us);
                let [max_l, max_h] = split14(max_us);
                sysex_frame(
                    &mut w,
                    sysex::SERVO_CONFIG,
                    &[pin, min_l, min_h, max_l, max_h],
                )?;
            }
            Self::SamplingInterval { ms } => {
                check_max(
                    "sampling interval (ms)",
                    u32::from(ms),
                    u32::from(MAX_14BIT),
                )?;
                sysex_frame(&mut w, sysex::SAMPLING_INTERVAL, &split14(ms))?;
            }
            Self::SystemReset => w.push(command_byte::SYSTEM_RESET)?,
        }
        Ok(w.len())
    }
}

fn check_pin(pin: u8) -> Result<(), EncodeError> {
    check_max("pin", u32::from(pin), u32::from(MAX_7BIT))
}

fn check_nibble(field: &'static str, value: u8) -> Result<(), EncodeError> {
    check_max(
        field,
        u32::from(value),
        u32::from(MAX_ANALOG_MESSAGE_CHANNEL),
    )
}

/// Writes `F0 id payload… F7`.
pub(crate) fn sysex_frame(w: &mut Writer<'_>, id: u8, payload: &[u8]) -> Result<(), EncodeError> {
    w.push(command_byte::START_SYSEX)?;
    w.push(id)?;
    w.extend(payload)?;
    w.push(command_byte::END_SYSEX)
}

/// The default SysEx buffer of the parsers (bytes after `F0`, ID included).
pub const DEFAULT_SYSEX_CAPACITY: usize = 1024;

/// A push-style parser of host → board commands, for a board emulator.
///
/// Feed it bytes one at a time with [`push`](Self::push). Bytes that do not form a command it
/// knows are skipped and counted in [`stats`](Self::stats); it never panics. `N` is the SysEx
/// buffer size (StandardFirmata itself keeps 64 bytes).
#[derive(Debug, Clone)]
pub struct CommandParser<const N: usize = DEFAULT_SYSEX_CAPACITY> {
    framer: Framer<N>,
    decode_stats: ParserStats,
}

impl<const N: usize> Default for CommandParser<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> CommandParser<N> {
    /// A parser in its idle state.
    pub const fn new() -> Self {
        Self {
            framer: Framer::new(Direction::ToBoard),
            decode_stats: ParserStats::ZERO,
        }
    }

    /// What has been skipped so far.
    pub fn stats(&self) -> ParserStats {
        self.framer.stats().merged(self.decode_stats)
    }

    /// Forget a partly received frame.
    pub fn reset(&mut self) {
        self.framer.reset();
    }

    /// Feeds one byte; returns the command it completes, if any.
    pub fn push(&mut self, byte: u8) -> Option<Command> {
        let frame = self.framer.push(byte)?;
        let parsed = match frame {
            Frame::Command { status, data } => decode_command(status, data),
            Frame::Sysex { id, payload } => decode_sysex(id, payload),
        };
        match parsed {
            Decoded::Ok(cmd) => Some(cmd),
            Decoded::Unknown => {
                self.decode_stats.count_unknown();
                None
            }
            Decoded::Malformed => {
                self.decode_stats.count_malformed();
                None
            }
        }
    }
}

enum Decoded {
    Ok(Command),
    Unknown,
    Malformed,
}

fn decode_command(status: u8, data: &[u8]) -> Decoded {
    let nibble = status & 0x0F;
    let cmd = match (status & 0xF0, status, data) {
        (command_byte::ANALOG_MESSAGE, _, &[lsb, msb]) => Command::AnalogWrite {
            pin: nibble,
            value: join14(lsb, msb),
        },
        (command_byte::DIGITAL_MESSAGE, _, &[lsb, msb]) => Command::DigitalPortWrite {
            port: nibble,
            pins: lsb | (msb << 7),
        },
        (command_byte::REPORT_ANALOG, _, &[on]) => Command::ReportAnalog {
            channel: nibble,
            enable: on != 0,
        },
        (command_byte::REPORT_DIGITAL, _, &[on]) => Command::ReportDigital {
            port: nibble,
            enable: on != 0,
        },
        (_, command_byte::SET_PIN_MODE, &[pin, mode]) => Command::SetPinMode {
            pin,
            mode: PinMode(mode),
        },
        (_, command_byte::SET_DIGITAL_PIN_VALUE, &[pin, value]) => Command::SetDigitalPinValue {
            pin,
            high: value != 0,
        },
        (_, command_byte::REPORT_VERSION, &[]) => Command::ReportVersion,
        (_, command_byte::SYSTEM_RESET, &[]) => Command::SystemReset,
        _ => return Decoded::Unknown,
    };
    Decoded::Ok(cmd)
}

fn decode_sysex(id: u8, payload: &[u8]) -> Decoded {
    let cmd = match (id, payload) {
        (sysex::REPORT_FIRMWARE, &[]) => Command::FirmwareQuery,
        (sysex::CAPABILITY_QUERY, &[]) => Command::CapabilityQuery,
        (sysex::ANALOG_MAPPING_QUERY, &[]) => Command::AnalogMappingQuery,
        (sysex::PIN_STATE_QUERY, &[pin]) => Command::PinStateQuery { pin },
        (sysex::SERVO_CONFIG, &[pin, min_l, min_h, max_l, max_h]) => Command::ServoConfig {
            pin,
            min_us: join14(min_l, min_h),
            max_us: join14(max_l, max_h),
        },
        (sysex::SAMPLING_INTERVAL, &[lsb, msb]) => Command::SamplingInterval {
            ms: join14(lsb, msb),
        },
        (sysex::EXTENDED_ANALOG, &[pin, ref value @ ..]) if (1..=3).contains(&value.len()) => {
            Command::ExtendedAnalogWrite {
                pin,
                value: join7_le(value),
            }
        }
        (
            sysex::REPORT_FIRMWARE
            | sysex::CAPABILITY_QUERY
            | sysex::ANALOG_MAPPING_QUERY
            | sysex::PIN_STATE_QUERY
            | sysex::SERVO_CONFIG
            | sysex::SAMPLING_INTERVAL
            | sysex::EXTENDED_ANALOG,
            _,
        ) => return Decoded::Malformed,
        _ => return Decoded::Unknown,
    };
    Decoded::Ok(cmd)
}
