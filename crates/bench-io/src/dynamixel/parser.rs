//! Push-style Protocol 2.0 parsers: [`StatusParser`] for the host, [`InstructionParser`] for a
//! servo emulator.
//!
//! Both share one framer: it searches for the header `FF FF FD 00` (ignoring `FF FF FD FD`),
//! reads ID and LEN, collects the body into a fixed buffer while computing the CRC, checks the
//! CRC, and removes the stuffing. Anything that does not frame — garbage between packets, a
//! LEN too short or too long for the buffer, a bad CRC — is counted in [`PacketStats`] and the
//! search for the next header starts again from the following byte. Nothing here allocates or
//! panics on any input.

use super::crc::Crc16;
use super::packet::{HEADER, StatusError, instruction};
use super::stuffing::unstuff_in_place;

/// The default body buffer of the parsers (stuffed INST + parameters).
pub const DEFAULT_PACKET_CAPACITY: usize = 512;

/// Counts of what the parser had to throw away. All counters saturate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PacketStats {
    /// Bytes outside any packet (garbage, broken headers).
    pub skipped_bytes: u32,
    /// Packets whose CRC did not match.
    pub crc_errors: u32,
    /// Packets whose LEN is larger than the parser's buffer.
    pub too_long: u32,
    /// Packets whose LEN or contents break the format.
    pub malformed: u32,
    /// Well-formed packets of the other direction (instructions seen by the status parser,
    /// status packets seen by the instruction parser).
    pub ignored: u32,
}

fn bump(counter: &mut u32) {
    *counter = counter.saturating_add(1);
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Header(u8),
    Id,
    LenLo,
    LenHi,
    Body,
    CrcLo,
    CrcHi,
}

/// Frames packets; shared by both parsers.
#[derive(Debug, Clone)]
struct PacketFramer<const N: usize> {
    state: State,
    id: u8,
    len_lo: u8,
    body_len: usize,
    have: usize,
    crc: Crc16,
    crc_lo: u8,
    buf: [u8; N],
    stats: PacketStats,
}

impl<const N: usize> PacketFramer<N> {
    const fn new() -> Self {
        Self {
            state: State::Header(0),
            id: 0,
            len_lo: 0,
            body_len: 0,
            have: 0,
            crc: Crc16::new(),
            crc_lo: 0,
            buf: [0; N],
            stats: PacketStats {
                skipped_bytes: 0,
                crc_errors: 0,
                too_long: 0,
                malformed: 0,
                ignored: 0,
            },
        }
    }

    fn skip(&mut self, n: u8) {
        self.stats.skipped_bytes = self.stats.skipped_bytes.saturating_add(u32::from(n));
    }

    /// Feeds one byte; returns `(id, unstuffed body)` when a packet with a good CRC completes.
    fn push(&mut self, byte: u8) -> Option<(u8, &[u8])> {
        match self.state {
            State::Header(k) => {
                let expected = HEADER.get(usize::from(k)).copied();
                if expected == Some(byte) {
                    if k == 3 {
                        self.state = State::Id;
                        self.crc = Crc16::new();
                        self.crc.update(&HEADER);
                    } else {
                        self.state = State::Header(k + 1);
                    }
                } else {
                    // The longest tail of what was seen that can still start a header.
                    let next = match (k, byte) {
                        (2, 0xFF) => 2,
                        (_, 0xFF) => 1,
                        _ => 0,
                    };
                    self.skip(k + 1 - next);
                    self.state = State::Header(next);
                }
            }
            State::Id => {
                self.id = byte;
                self.crc.update_byte(byte);
                self.state = State::LenLo;
            }
            State::LenLo => {
                self.len_lo = byte;
                self.crc.update_byte(byte);
                self.state = State::LenHi;
            }
            State::LenHi => {
                self.crc.update_byte(byte);
                let len = usize::from(u16::from_le_bytes([self.len_lo, byte]));
                // LEN covers INST, the parameters and the 2 CRC bytes.
                match len.checked_sub(2) {
                    Some(body_len) if body_len >= 1 && body_len <= N => {
                        self.body_len = body_len;
                        self.have = 0;
                        self.state = State::Body;
                    }
                    Some(body_len) if body_len > N => {
                        bump(&mut self.stats.too_long);
                        self.state = State::Header(0);
                    }
                    _ => {
                        bump(&mut self.stats.malformed);
                        self.state = State::Header(0);
                    }
                }
            }
            State::Body => {
                if let Some(slot) = self.buf.get_mut(self.have) {
                    *slot = byte;
                }
                self.crc.update_byte(byte);
                self.have += 1;
                if self.have >= self.body_len {
                    self.state = State::CrcLo;
                }
            }
            State::CrcLo => {
                self.crc_lo = byte;
                self.state = State::CrcHi;
            }
            State::CrcHi => {
                self.state = State::Header(0);
                if u16::from_le_bytes([self.crc_lo, byte]) != self.crc.value() {
                    bump(&mut self.stats.crc_errors);
                    return None;
                }
                let body = self.buf.get_mut(..self.body_len)?;
                let n = unstuff_in_place(body);
                let body = body.get(..n)?;
                return Some((self.id, body));
            }
        }
        None
    }
}

/// A status packet, borrowed from the parser's buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Status<'a> {
    /// The servo that answered.
    pub id: u8,
    /// The ERR byte.
    pub error: StatusError,
    /// The parameters (unstuffed): ping → model (2) and firmware (1); read → the data.
    pub params: &'a [u8],
}

/// A push-style parser of status packets, for the host.
///
/// `N` is the body buffer size (stuffed `55 ERR PARAM…`); [`DEFAULT_PACKET_CAPACITY`] holds a
/// read of the whole X-series RAM area.
#[derive(Debug, Clone)]
pub struct StatusParser<const N: usize = DEFAULT_PACKET_CAPACITY> {
    framer: PacketFramer<N>,
    decode_stats: PacketStats,
}

impl<const N: usize> Default for StatusParser<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> StatusParser<N> {
    /// A parser searching for a header.
    pub const fn new() -> Self {
        Self {
            framer: PacketFramer::new(),
            decode_stats: PacketStats::ZERO,
        }
    }

    /// What has been thrown away so far.
    pub fn stats(&self) -> PacketStats {
        self.framer.stats.merged(self.decode_stats)
    }

    /// Forget a partly received packet.
    pub fn reset(&mut self) {
        self.framer.state = State::Header(0);
    }

    /// Feeds one byte; returns the status packet it completes, if any.
    pub fn push(&mut self, byte: u8) -> Option<Status<'_>> {
        let (id, body) = self.framer.push(byte)?;
        match *body {
            [instruction::STATUS, error, ref params @ ..] => Some(Status {
                id,
                error: StatusError(error),
                params,
            }),
            [instruction::STATUS] => {
                bump(&mut self.decode_stats.malformed);
                None
            }
            _ => {
                bump(&mut self.decode_stats.ignored);
                None
            }
        }
    }
}

impl PacketStats {
    /// Nothing counted.
    pub const ZERO: Self = Self {
        skipped_bytes: 0,
        crc_errors: 0,
        too_long: 0,
        malformed: 0,
        ignored: 0,
    };

    /// The sum of all counters: 0 on a clean stream.
    pub fn total(&self) -> u32 {
        self.skipped_bytes
            .saturating_add(self.crc_errors)
            .saturating_add(self.too_long)
            .saturating_add(self.malformed)
            .saturating_add(self.ignored)
    }

    fn merged(self, other: Self) -> Self {
        Self {
            skipped_bytes: self.skipped_bytes.saturating_add(other.skipped_bytes),
            crc_errors: self.crc_errors.saturating_add(other.crc_errors),
            too_long: self.too_long.saturating_add(other.too_long),
            malformed: self.malformed.saturating_add(other.malformed),
            ignored: self.ignored.saturating_add(other.ignored),
        }
    }
}

/// The data of a SYNC WRITE: `(id, data)` entries of `length` bytes each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SyncWrite<'a> {
    /// The control-table address written.
    pub address: u16,
    /// The bytes written per servo.
    pub length: u16,
    entries: &'a [u8],
}

impl<'a> SyncWrite<'a> {
    /// The `(id, data)` entries, in packet order.
    pub fn entries(&self) -> impl Iterator<Item = (u8, &'a [u8])> + 'a {
        let step = usize::from(self.length) + 1;
        self.entries
            .chunks_exact(step)
            .filter_map(|chunk| chunk.split_first().map(|(&id, d)| (id, d)))
    }

    /// The data for one servo, if the packet has an entry for it.
    pub fn data_for(&self, id: u8) -> Option<&'a [u8]> {
        self.entries().find(|&(i, _)| i == id).map(|(_, d)| d)
    }
}

/// An instruction, decoded, borrowed from the parser's buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Instruction<'a> {
    /// PING.
    Ping,
    /// READ.
    Read {
        /// The control-table address.
        address: u16,
        /// The number of bytes.
        length: u16,
    },
    /// WRITE.
    Write {
        /// The control-table address.
        address: u16,
        /// The bytes to write there.
        data: &'a [u8],
    },
    /// REG WRITE (applied at ACTION).
    RegWrite {
        /// The control-table address.
        address: u16,
        /// The bytes to write there.
        data: &'a [u8],
    },
    /// ACTION.
    Action,
    /// FACTORY RESET.
    FactoryReset {
        /// `FF` all, `01` all but ID, `02` all but ID and baud.
        option: u8,
    },
    /// REBOOT.
    Reboot,
    /// SYNC READ.
    SyncRead {
        /// The control-table address.
        address: u16,
        /// The number of bytes per servo.
        length: u16,
        /// The servos to answer, in order.
        ids: &'a [u8],
    },
    /// SYNC WRITE.
    SyncWrite(SyncWrite<'a>),
    /// An instruction this crate does not decode (CLEAR, BULK READ/WRITE, …).
    Other {
        /// The INST byte.
        instruction: u8,
        /// The raw (unstuffed) parameters.
        params: &'a [u8],
    },
}

/// An instruction packet: who it is for and what it says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InstructionPacket<'a> {
    /// The target servo, or [`BROADCAST_ID`](super::BROADCAST_ID).
    pub id: u8,
    /// The instruction.
    pub instruction: Instruction<'a>,
}

fn le16(lo: u8, hi: u8) -> u16 {
    u16::from_le_bytes([lo, hi])
}

fn decode_instruction(inst: u8, params: &[u8]) -> Option<Instruction<'_>> {
    use instruction as i;
    Some(match (inst, params) {
        (i::PING, []) => Instruction::Ping,
        (i::READ, &[a0, a1, l0, l1]) => Instruction::Read {
            address: le16(a0, a1),
            length: le16(l0, l1),
        },
        (i::WRITE, &[a0, a1, ref data @ ..]) if !data.is_empty() => Instruction::Write {
            address: le16(a0, a1),
            data,
        },
        (i::REG_WRITE, &[a0, a1, ref data @ ..]) if !data.is_empty() => Instruction::RegWrite {
            address: le16(a0, a1),
            data,
        },
        (i::ACTION, []) => Instruction::Action,
        (i::FACTORY_RESET, &[option]) => Instruction::FactoryReset { option },
        (i::REBOOT, []) => Instruction::Reboot,
        (i::SYNC_READ, &[a0, a1, l0, l1, ref ids @ ..]) => Instruction::SyncRead {
            address: le16(a0, a1),
            length: le16(l0, l1),
            ids,
        },
        (i::SYNC_WRITE, &[a0, a1, l0, l1, ref entries @ ..]) => {
            let length = le16(l0, l1);
            let step = usize::from(length) + 1;
            if length == 0 || entries.len() % step != 0 {
                return None;
            }
            Instruction::SyncWrite(SyncWrite {
                address: le16(a0, a1),
                length,
                entries,
            })
        }
        (
            i::PING
            | i::READ
            | i::WRITE
            | i::REG_WRITE
            | i::ACTION
            | i::FACTORY_RESET
            | i::REBOOT
            | i::SYNC_READ
            | i::SYNC_WRITE,
            _,
        ) => return None,
        (instruction, params) => Instruction::Other {
            instruction,
            params,
        },
    })
}

/// A push-style parser of instruction packets, for a servo emulator. Status packets (other
/// servos' answers on the same bus) are skipped and counted as `ignored`.
#[derive(Debug, Clone)]
pub struct InstructionParser<const N: usize = DEFAULT_PACKET_CAPACITY> {
    framer: PacketFramer<N>,
    decode_stats: PacketStats,
}

impl<const N: usize> Default for InstructionParser<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> InstructionParser<N> {
    /// A parser searching for a header.
    pub const fn new() -> Self {
        Self {
            framer: PacketFramer::new(),
            decode_stats: PacketStats::ZERO,
        }
    }

    /// What has been thrown away so far.
    pub fn stats(&self) -> PacketStats {
        self.framer.stats.merged(self.decode_stats)
    }

    /// Forget a partly received packet.
    pub fn reset(&mut self) {
        self.framer.state = State::Header(0);
    }

    /// Feeds one byte; returns the instruction packet it completes, if any.
    pub fn push(&mut self, byte: u8) -> Option<InstructionPacket<'_>> {
        let (id, body) = self.framer.push(byte)?;
        let (&inst, params) = body.split_first()?;
        if inst == instruction::STATUS {
            bump(&mut self.decode_stats.ignored);
            return None;
        }
        match decode_instruction(inst, params) {
            Some(instruction) => Some(InstructionPacket { id, instruction }),
            None => {
                bump(&mut self.decode_stats.malformed);
                None
            }
        }
    }
}
