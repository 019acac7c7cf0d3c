//! Board → host reports: [`ReportParser`] for the host, `encode_*` functions for a board
//! (or a board emulator).
//!
//! | report | bytes |
//! |---|---|
//! | [`Report::Version`] | `F9 major minor` |
//! | [`Report::Firmware`] | `F0 79 major minor name(LSB, MSB per char) F7` |
//! | [`Report::Capabilities`] | `F0 6C [mode res]… 7F [mode res]… 7F … F7` (one group per pin) |
//! | [`Report::AnalogMapping`] | `F0 6A ch-or-7F per pin F7` |
//! | [`Report::PinState`] | `F0 6E pin mode state(7-bit LE, 1–4 bytes) F7` |
//! | [`Report::Analog`] | `E0+ch lsb msb` (value = lsb \| msb << 7) |
//! | [`Report::Digital`] | `90+port bits0-6 bit7` |
//! | [`Report::String`] | `F0 71 text(LSB, MSB per char) F7` |
//!
//! Reports that carry lists borrow them from the parser's buffer as small views
//! ([`Text`], [`Capabilities`], [`AnalogMapping`]); they are valid until the next
//! [`ReportParser::push`].

use super::command::{DEFAULT_SYSEX_CAPACITY, sysex_frame};
use super::constants::{
    MAX_7BIT, MAX_14BIT, MAX_ANALOG_MESSAGE_CHANNEL, PinMode, command_byte, sysex,
};
use super::frame::{Direction, Frame, Framer, ParserStats, join7_le, join14, split14};
use crate::wire::{EncodeError, Writer, check_max};

/// The `7F` byte that closes a pin's capability list and marks "no channel" in the mapping.
const NONE: u8 = 0x7F;

/// One board → host report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Report<'a> {
    /// The protocol version (`F9 2 5` from StandardFirmata).
    Version {
        /// Major version.
        major: u8,
        /// Minor version.
        minor: u8,
    },
    /// The firmware's version and name.
    Firmware {
        /// Major version.
        major: u8,
        /// Minor version.
        minor: u8,
        /// The name (`StandardFirmata`).
        name: Text<'a>,
    },
    /// Every pin's supported modes and resolutions.
    Capabilities(Capabilities<'a>),
    /// The analog channel of every pin.
    AnalogMapping(AnalogMapping<'a>),
    /// One pin's mode and state.
    PinState {
        /// The pin.
        pin: u8,
        /// Its mode.
        mode: PinMode,
        /// Its state (output level, PWM value, …), up to 28 bits.
        state: u32,
    },
    /// An analog channel's reading (0–1023 on an Uno).
    Analog {
        /// The analog channel (0–15; A0 = 0).
        channel: u8,
        /// The ADC counts (14 bits).
        value: u16,
    },
    /// A digital port's inputs.
    Digital {
        /// The port (0–15).
        port: u8,
        /// Bit `i` is pin `8·port + i`.
        pins: u8,
    },
    /// A text message from the firmware (errors, debug prints).
    String(Text<'a>),
}

/// Text as Firmata sends it: two 7-bit bytes (LSB, MSB) per character.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Text<'a> {
    pairs: &'a [u8],
}

impl<'a> Text<'a> {
    /// The characters. Codes that are not valid `char`s come out as U+FFFD.
    pub fn chars(&self) -> impl Iterator<Item = char> + 'a {
        self.pairs.chunks_exact(2).map(|pair| match *pair {
            [lsb, msb] => char::from_u32(u32::from(join14(lsb, msb))).unwrap_or('\u{FFFD}'),
            _ => '\u{FFFD}',
        })
    }

    /// The number of characters.
    pub fn len(&self) -> usize {
        self.pairs.len() / 2
    }

    /// Whether the text is empty.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Whether the text spells `s`.
    pub fn eq_str(&self, s: &str) -> bool {
        self.chars().eq(s.chars())
    }
}

impl core::fmt::Display for Text<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        self.chars()
            .try_for_each(|c| core::fmt::Write::write_char(f, c))
    }
}

/// One `(mode, resolution)` pair of a pin's capabilities.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PinCapability {
    /// A mode the pin supports.
    pub mode: PinMode,
    /// Its resolution in bits (ANALOG 10, PWM 8, SERVO 14 on StandardFirmata).
    pub resolution: u8,
}

/// A capability response: for each pin, in pin order, the modes it supports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities<'a> {
    payload: &'a [u8],
}

impl<'a> Capabilities<'a> {
    /// Checks the payload's shape: pairs, each pin closed by `7F`.
    fn parse(payload: &'a [u8]) -> Option<Self> {
        let mut rest = payload;
        while let Some((&first, tail)) = rest.split_first() {
            rest = if first == NONE {
                tail
            } else {
                tail.get(1..)? // skip the resolution; a missing one is malformed
            };
        }
        // The last group must be closed.
        match payload.last() {
            None | Some(&NONE) => Some(Self { payload }),
            Some(_) => None,
        }
    }

    /// Each pin's capabilities, in pin order.
    pub fn pins(&self) -> impl Iterator<Item = PinCapabilities<'a>> + 'a {
        let mut rest = self.payload;
        core::iter::from_fn(move || {
            if rest.is_empty() {
                return None;
            }
            let mut i = 0;
            while let Some(&b) = rest.get(i) {
                if b == NONE {
                    break;
                }
                i += 2;
            }
            let (group, tail) = rest.split_at(i.min(rest.len()));
            rest = tail.get(1..).unwrap_or_default();
            Some(PinCapabilities { pairs: group })
        })
    }

    /// The number of pins.
    pub fn pin_count(&self) -> usize {
        self.pins().count()
    }

    /// One pin's capabilities.
    pub fn pin(&self, pin: u8) -> Option<PinCapabilities<'a>> {
        self.pins().nth(usize::from(pin))
    }

    /// The resolution of `mode` on `pin`, or `None` if the pin lacks that mode.
    pub fn resolution(&self, pin: u8, mode: PinMode) -> Option<u8> {
        self.pin(pin)?.resolution(mode)
    }
}

/// The modes one pin supports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PinCapabilities<'a> {
    pairs: &'a [u8],
}

impl<'a> PinCapabilities<'a> {
    /// The `(mode, resolution)` pairs.
    pub fn iter(&self) -> impl Iterator<Item = PinCapability> + 'a {
        self.pairs.chunks_exact(2).filter_map(|pair| match *pair {
            [mode, resolution] => Some(PinCapability {
                mode: PinMode(mode),
                resolution,
            }),
            _ => None,
        })
    }

    /// The resolution of `mode`, or `None` if the pin lacks it.
    pub fn resolution(&self, mode: PinMode) -> Option<u8> {
        self.iter().find(|c| c.mode == mode).map(|c| c.resolution)
    }

    /// Whether the pin supports no mode at all.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }
}

/// An analog mapping response: for each pin, its analog channel or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AnalogMapping<'a> {
    channels: &'a [u8],
}

impl<'a> AnalogMapping<'a> {
    /// Each pin's analog channel, in pin order.
    pub fn channels(&self) -> impl Iterator<Item = Option<u8>> + 'a {
        self.channels.iter().map(|&c| (c != NONE).then_some(c))
    }

    /// The number of pins.
    pub fn pin_count(&self) -> usize {
        self.channels.len()
    }

    /// The analog channel of `pin`.
    pub fn channel_of(&self, pin: u8) -> Option<u8> {
        self.channels().nth(usize::from(pin)).flatten()
    }

    /// The pin that carries analog `channel` (A0 is pin 14 on an Uno).
    pub fn pin_of(&self, channel: u8) -> Option<u8> {
        let index = self.channels().position(|c| c == Some(channel))?;
        u8::try_from(index).ok()
    }
}

/// A push-style parser of board → host reports, for the host.
///
/// Feed it bytes one at a time with [`push`](Self::push). It resynchronises on garbage
/// (stray data bytes, truncated or over-long SysEx), skips SysEx it does not know, counts all
/// of that in [`stats`](Self::stats), and never panics. `N` is the SysEx buffer size; the
/// default holds the capability response of boards with well over 70 pins.
#[derive(Debug, Clone)]
pub struct ReportParser<const N: usize = DEFAULT_SYSEX_CAPACITY> {
    framer: Framer<N>,
    decode_stats: ParserStats,
}

impl<const N: usize> Default for ReportParser<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> ReportParser<N> {
    /// A parser in its idle state.
    pub const fn new() -> Self {
        Self {
            framer: Framer::new(Direction::ToHost),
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

    /// Feeds one byte; returns the report it completes, if any.
    pub fn push(&mut self, byte: u8) -> Option<Report<'_>> {
        let (report, known) = match self.framer.push(byte)? {
            Frame::Command { status, data } => (command_report(status, data), false),
            Frame::Sysex { id, payload } => (sysex_report(id, payload), is_known_sysex(id)),
        };
        match (report, known) {
            (Some(report), _) => Some(report),
            (None, true) => {
                self.decode_stats.count_malformed();
                None
            }
            (None, false) => {
                self.decode_stats.count_unknown();
                None
            }
        }
    }
}

fn is_known_sysex(id: u8) -> bool {
    matches!(
        id,
        sysex::REPORT_FIRMWARE
            | sysex::STRING_DATA
            | sysex::CAPABILITY_RESPONSE
            | sysex::ANALOG_MAPPING_RESPONSE
            | sysex::PIN_STATE_RESPONSE
    )
}

fn command_report(status: u8, data: &[u8]) -> Option<Report<'_>> {
    let nibble = status & 0x0F;
    match (status & 0xF0, status, data) {
        (command_byte::ANALOG_MESSAGE, _, &[lsb, msb]) => Some(Report::Analog {
            channel: nibble,
            value: join14(lsb, msb),
        }),
        (command_byte::DIGITAL_MESSAGE, _, &[lsb, msb]) => Some(Report::Digital {
            port: nibble,
            pins: lsb | (msb << 7),
        }),
        (_, command_byte::REPORT_VERSION, &[major, minor]) => {
            Some(Report::Version { major, minor })
        }
        _ => None,
    }
}

fn sysex_report(id: u8, payload: &[u8]) -> Option<Report<'_>> {
    match (id, payload) {
        (sysex::REPORT_FIRMWARE, &[major, minor, ref name @ ..]) if name.len() % 2 == 0 => {
            Some(Report::Firmware {
                major,
                minor,
                name: Text { pairs: name },
            })
        }
        (sysex::STRING_DATA, text) if text.len() % 2 == 0 => {
            Some(Report::String(Text { pairs: text }))
        }
        (sysex::CAPABILITY_RESPONSE, caps) => Capabilities::parse(caps).map(Report::Capabilities),
        (sysex::ANALOG_MAPPING_RESPONSE, channels) => {
            Some(Report::AnalogMapping(AnalogMapping { channels }))
        }
        (sysex::PIN_STATE_RESPONSE, &[pin, mode, ref state @ ..])
            if (1..=4).contains(&state.len()) =>
        {
            Some(Report::PinState {
                pin,
                mode: PinMode(mode),
                state: join7_le(state),
            })
        }
        _ => None,
    }
}

// ---- Board side: encoders ------------------------------------------------------------------

/// Encodes a version report `F9 major minor` (StandardFirmata: `F9 02 05`).
pub fn encode_version(out: &mut [u8], major: u8, minor: u8) -> Result<usize, EncodeError> {
    check_max("major version", u32::from(major), u32::from(MAX_7BIT))?;
    check_max("minor version", u32::from(minor), u32::from(MAX_7BIT))?;
    let mut w = Writer::new(out);
    w.extend(&[command_byte::REPORT_VERSION, major, minor])?;
    Ok(w.len())
}

fn push_text(w: &mut Writer<'_>, text: &str) -> Result<(), EncodeError> {
    for c in text.chars() {
        let code = u32::from(c);
        check_max("character code", code, u32::from(MAX_14BIT))?;
        w.extend(&split14(code as u16))?;
    }
    Ok(())
}

fn text_sysex(w: &mut Writer<'_>, id: u8, head: &[u8], text: &str) -> Result<(), EncodeError> {
    w.push(command_byte::START_SYSEX)?;
    w.push(id)?;
    w.extend(head)?;
    push_text(w, text)?;
    w.push(command_byte::END_SYSEX)
}

/// Encodes a firmware report `F0 79 major minor name… F7`, two bytes per character.
pub fn encode_firmware(
    out: &mut [u8],
    major: u8,
    minor: u8,
    name: &str,
) -> Result<usize, EncodeError> {
    check_max("major version", u32::from(major), u32::from(MAX_7BIT))?;
    check_max("minor version", u32::from(minor), u32::from(MAX_7BIT))?;
    let mut w = Writer::new(out);
    text_sysex(&mut w, sysex::REPORT_FIRMWARE, &[major, minor], name)?;
    Ok(w.len())
}

/// Encodes a STRING_DATA message `F0 71 text… F7`, two bytes per character.
pub fn encode_string(out: &mut [u8], text: &str) -> Result<usize, EncodeError> {
    let mut w = Writer::new(out);
    text_sysex(&mut w, sysex::STRING_DATA, &[], text)?;
    Ok(w.len())
}

/// Encodes a capability response: `pins[i]` lists pin `i`'s modes. Modes must be below `7F`.
pub fn encode_capabilities(
    out: &mut [u8],
    pins: &[&[PinCapability]],
) -> Result<usize, EncodeError> {
    let mut w = Writer::new(out);
    w.extend(&[command_byte::START_SYSEX, sysex::CAPABILITY_RESPONSE])?;
    for pin in pins {
        for cap in *pin {
            check_max(
                "capability mode",
                u32::from(cap.mode.0),
                u32::from(MAX_7BIT - 1),
            )?;
            check_max(
                "capability resolution",
                u32::from(cap.resolution),
                u32::from(MAX_7BIT),
            )?;
            w.extend(&[cap.mode.0, cap.resolution])?;
        }
        w.push(NONE)?;
    }
    w.push(command_byte::END_SYSEX)?;
    Ok(w.len())
}

/// Encodes an analog mapping response: `channels[i]` is pin `i`'s analog channel (below `7F`).
pub fn encode_analog_mapping(
    out: &mut [u8],
    channels: &[Option<u8>],
) -> Result<usize, EncodeError> {
    let mut w = Writer::new(out);
    w.extend(&[command_byte::START_SYSEX, sysex::ANALOG_MAPPING_RESPONSE])?;
    for channel in channels {
        match *channel {
            Some(c) => {
                check_max("analog channel", u32::from(c), u32::from(MAX_7BIT - 1))?;
                w.push(c)?;
            }
            None => w.push(NONE)?,
        }
    }
    w.push(command_byte::END_SYSEX)?;
    Ok(w.len())
}

/// Encodes a pin state response; the state takes as many 7-bit bytes as it needs (1–4).
pub fn encode_pin_state(
    out: &mut [u8],
    pin: u8,
    mode: PinMode,
    state: u32,
) -> Result<usize, EncodeError> {
    check_max("pin", u32::from(pin), u32::from(MAX_7BIT))?;
    check_max("pin mode", u32::from(mode.0), u32::from(MAX_7BIT))?;
    check_max("pin state", state, (1 << 28) - 1)?;
    let mut body = [pin, mode.0, 0, 0, 0, 0];
    let mut n = 2;
    let mut rest = state;
    loop {
        if let Some(slot) = body.get_mut(n) {
            *slot = (rest & 0x7F) as u8;
        }
        n += 1;
        rest >>= 7;
        if rest == 0 {
            break;
        }
    }
    let mut w = Writer::new(out);
    sysex_frame(
        &mut w,
        sysex::PIN_STATE_RESPONSE,
        body.get(..n).unwrap_or_default(),
    )?;
    Ok(w.len())
}

/// Encodes an analog reading `E0+channel lsb msb` (A0 = 512 is `E0 00 04`).
pub fn encode_analog(out: &mut [u8], channel: u8, value: u16) -> Result<usize, EncodeError> {
    check_max(
        "analog channel",
        u32::from(channel),
        u32::from(MAX_ANALOG_MESSAGE_CHANNEL),
    )?;
    check_max("analog value", u32::from(value), u32::from(MAX_14BIT))?;
    let [lsb, msb] = split14(value);
    let mut w = Writer::new(out);
    w.extend(&[command_byte::ANALOG_MESSAGE | channel, lsb, msb])?;
    Ok(w.len())
}

/// Encodes a digital port report `90+port bits0-6 bit7`.
pub fn encode_digital(out: &mut [u8], port: u8, pins: u8) -> Result<usize, EncodeError> {
    check_max(
        "digital port",
        u32::from(port),
        u32::from(MAX_ANALOG_MESSAGE_CHANNEL),
    )?;
    let mut w = Writer::new(out);
    w.extend(&[command_byte::DIGITAL_MESSAGE | port, pins & 0x7F, pins >> 7])?;
    Ok(w.len())
}
