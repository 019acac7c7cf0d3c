//! Splitting a Firmata byte stream into frames: MIDI-style commands and SysEx blocks.
//!
//! Firmata is MIDI-shaped: a *command* byte (bit 7 set) is followed by a fixed number of
//! *data* bytes (bit 7 clear), or `F0` opens a SysEx block of data bytes closed by `F7`. How
//! many data bytes a command takes depends on the direction (`F9` is a bare query from the
//! host but carries two bytes from the board), so the [`Framer`] is told its [`Direction`].
//!
//! The framer never panics and always resynchronises: data bytes with no command are
//! skipped, a command byte in the middle of a frame abandons that frame and starts the new
//! one, and a SysEx block longer than the buffer is dropped whole at its `F7`. Each such event
//! is counted in [`ParserStats`].

use super::constants::command_byte;

/// Which way the bytes flow, which fixes how many data bytes each command takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Direction {
    /// Board → host: reports (analog and digital values, version).
    ToHost,
    /// Host → board: commands (pin modes, writes, queries).
    ToBoard,
}

impl Direction {
    /// The number of data bytes that follow `status`, or `None` if the command is not one that
    /// flows this way.
    fn data_len(self, status: u8) -> Option<u8> {
        match (self, status & 0xF0, status) {
            (_, command_byte::DIGITAL_MESSAGE | command_byte::ANALOG_MESSAGE, _) => Some(2),
            (Self::ToHost, _, command_byte::REPORT_VERSION) => Some(2),
            (Self::ToBoard, command_byte::REPORT_ANALOG | command_byte::REPORT_DIGITAL, _) => {
                Some(1)
            }
            (
                Self::ToBoard,
                _,
                command_byte::SET_PIN_MODE | command_byte::SET_DIGITAL_PIN_VALUE,
            ) => Some(2),
            (Self::ToBoard, _, command_byte::REPORT_VERSION | command_byte::SYSTEM_RESET) => {
                Some(0)
            }
            _ => None,
        }
    }
}

/// Counts of the bytes and frames a parser had to throw away. All counters saturate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ParserStats {
    /// Data bytes that arrived outside any frame.
    pub stray_bytes: u32,
    /// Frames cut short by a new command byte (or a stray `F7`).
    pub truncated: u32,
    /// SysEx blocks longer than the parser's buffer.
    pub overlong_sysex: u32,
    /// Command bytes or SysEx IDs this parser does not handle.
    pub unknown: u32,
    /// Complete frames of a known kind whose contents break its format.
    pub malformed: u32,
}

impl ParserStats {
    /// No events counted.
    pub const ZERO: Self = Self {
        stray_bytes: 0,
        truncated: 0,
        overlong_sysex: 0,
        unknown: 0,
        malformed: 0,
    };

    /// The sum of all counters: 0 on a clean stream.
    pub fn total(&self) -> u32 {
        self.stray_bytes
            .saturating_add(self.truncated)
            .saturating_add(self.overlong_sysex)
            .saturating_add(self.unknown)
            .saturating_add(self.malformed)
    }
}

impl ParserStats {
    /// Counts one frame whose kind this parser does not handle.
    pub(crate) fn count_unknown(&mut self) {
        bump(&mut self.unknown);
    }

    /// Counts one frame whose contents break its format.
    pub(crate) fn count_malformed(&mut self) {
        bump(&mut self.malformed);
    }

    /// Both sets of counts added up.
    pub(crate) fn merged(self, other: Self) -> Self {
        Self {
            stray_bytes: self.stray_bytes.saturating_add(other.stray_bytes),
            truncated: self.truncated.saturating_add(other.truncated),
            overlong_sysex: self.overlong_sysex.saturating_add(other.overlong_sysex),
            unknown: self.unknown.saturating_add(other.unknown),
            malformed: self.malformed.saturating_add(other.malformed),
        }
    }
}

fn bump(counter: &mut u32) {
    *counter = counter.saturating_add(1);
}

/// A complete frame, borrowed from the framer's buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Frame<'a> {
    /// A command byte and its data bytes (0–2).
    Command {
        /// The command byte, channel nibble included.
        status: u8,
        /// The data bytes.
        data: &'a [u8],
    },
    /// A SysEx block, without its `F0`/`F7`.
    Sysex {
        /// The first byte after `F0`.
        id: u8,
        /// The bytes after the ID.
        payload: &'a [u8],
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Idle,
    Command { status: u8, need: u8, have: u8 },
    Sysex { len: usize, overflow: bool },
}

/// The push-style frame splitter shared by both Firmata parsers. `N` is the SysEx buffer size.
#[derive(Debug, Clone)]
pub(crate) struct Framer<const N: usize> {
    direction: Direction,
    state: State,
    data: [u8; 2],
    buf: [u8; N],
    stats: ParserStats,
}

impl<const N: usize> Framer<N> {
    pub(crate) const fn new(direction: Direction) -> Self {
        Self {
            direction,
            state: State::Idle,
            data: [0; 2],
            buf: [0; N],
            stats: ParserStats::ZERO,
        }
    }

    pub(crate) fn stats(&self) -> ParserStats {
        self.stats
    }

    pub(crate) fn reset(&mut self) {
        self.state = State::Idle;
    }

    /// Feeds one byte; returns a frame when this byte completes one.
    pub(crate) fn push(&mut self, byte: u8) -> Option<Frame<'_>> {
        if byte & 0x80 == 0 {
            return self.push_data(byte);
        }
        match (self.state, byte) {
            (State::Sysex { len, overflow }, command_byte::END_SYSEX) => {
                self.state = State::Idle;
                if overflow {
                    bump(&mut self.stats.overlong_sysex);
                    return None;
                }
                let body = self.buf.get(..len).unwrap_or_default();
                match body.split_first() {
                    Some((&id, payload)) => Some(Frame::Sysex { id, payload }),
                    None => {
                        bump(&mut self.stats.malformed);
                        None
                    }
                }
            }
            (State::Idle, command_byte::END_SYSEX) => {
                bump(&mut self.stats.truncated);
                None
            }
            (State::Idle, _) => self.start(byte),
            (State::Command { .. } | State::Sysex { .. }, _) => {
                bump(&mut self.stats.truncated);
                self.state = State::Idle;
                if byte == command_byte::END_SYSEX {
                    None
                } else {
                    self.start(byte)
                }
            }
        }
    }

    fn start(&mut self, status: u8) -> Option<Frame<'_>> {
        if status == command_byte::START_SYSEX {
            self.state = State::Sysex {
                len: 0,
                overflow: false,
            };
            return None;
        }
        match self.direction.data_len(status) {
            Some(0) => Some(Frame::Command { status, data: &[] }),
            Some(need) => {
                self.state = State::Command {
                    status,
                    need,
                    have: 0,
                };
                None
            }
            None => {
                bump(&mut self.stats.unknown);
                None
            }
        }
    }

    fn push_data(&mut self, byte: u8) -> Option<Frame<'_>> {
        match self.state {
            State::Idle => {
                bump(&mut self.stats.stray_bytes);
                None
            }
            State::Sysex { len, overflow } => {
                match self.buf.get_mut(len) {
                    Some(slot) if !overflow => {
                        *slot = byte;
                        self.state = State::Sysex {
                            len: len + 1,
                            overflow: false,
                        };
                    }
                    _ => {
                        self.state = State::Sysex {
                            len,
                            overflow: true,
                        }
                    }
                }
                None
            }
            State::Command { status, need, have } => {
                if let Some(slot) = self.data.get_mut(usize::from(have)) {
                    *slot = byte;
                }
                let have = have + 1;
                if have < need {
                    self.state = State::Command { status, need, have };
                    None
                } else {
                    self.state = State::Idle;
                    let data = self.data.get(..usize::from(need)).unwrap_or_default();
                    Some(Frame::Command { status, data })
                }
            }
        }
    }
}

/// Joins two 7-bit bytes, LSB first, into a 14-bit value.
pub(crate) fn join14(lsb: u8, msb: u8) -> u16 {
    u16::from(lsb & 0x7F) | (u16::from(msb & 0x7F) << 7)
}

/// Splits a 14-bit value into two 7-bit bytes, LSB first.
pub(crate) fn split14(value: u16) -> [u8; 2] {
    [(value & 0x7F) as u8, ((value >> 7) & 0x7F) as u8]
}

/// Joins up to four 7-bit bytes, least significant first (EXTENDED_ANALOG, pin state).
pub(crate) fn join7_le(bytes: &[u8]) -> u32 {
    bytes
        .iter()
        .rev()
        .fold(0u32, |acc, &b| (acc << 7) | u32::from(b & 0x7F))
}
