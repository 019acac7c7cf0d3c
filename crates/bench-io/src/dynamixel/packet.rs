//! Protocol 2.0 packet layout and encoders: instruction packets (host) and status packets
//! (servo, for an emulator).
//!
//! ```text
//! instruction: FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAM…       | CRC_L CRC_H
//! status:      FF FF FD 00 | ID | LEN_L LEN_H | 55   | ERR | PARAM… | CRC_L CRC_H
//! ```
//!
//! LEN counts the bytes after it (INST, the stuffed parameters, and the two CRC bytes). The
//! CRC ([`crc16`](super::crc16)) covers everything from the header to the last parameter, after
//! [stuffing](super::stuff). All multi-byte fields are little-endian.

use super::crc::Crc16;
use super::stuffing::PatternTracker;
use crate::wire::{EncodeError, Writer, check_max};

/// The packet header.
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];

/// The broadcast ID: every servo acts; only PING is answered.
pub const BROADCAST_ID: u8 = 0xFE;

/// The highest ID a servo can have (`FD` and `FF` are never IDs).
pub const MAX_ID: u8 = 252;

/// Header, ID, LEN, INST and CRC: the bytes of a packet with no parameters.
pub const PACKET_OVERHEAD: usize = 10;

/// Instruction codes (the INST byte).
pub mod instruction {
    /// Ping; the reply carries model number (2 bytes) and firmware version.
    pub const PING: u8 = 0x01;
    /// Read: address (2), length (2).
    pub const READ: u8 = 0x02;
    /// Write: address (2), data.
    pub const WRITE: u8 = 0x03;
    /// Registered write, applied at ACTION.
    pub const REG_WRITE: u8 = 0x04;
    /// Apply registered writes.
    pub const ACTION: u8 = 0x05;
    /// Factory reset: option (1).
    pub const FACTORY_RESET: u8 = 0x06;
    /// Reboot.
    pub const REBOOT: u8 = 0x08;
    /// Clear (multi-turn, errors).
    pub const CLEAR: u8 = 0x10;
    /// The INST byte of a status packet.
    pub const STATUS: u8 = 0x55;
    /// Sync read: address (2), length (2), IDs.
    pub const SYNC_READ: u8 = 0x82;
    /// Sync write: address (2), length (2), then (ID, data) per servo.
    pub const SYNC_WRITE: u8 = 0x83;
    /// Bulk read.
    pub const BULK_READ: u8 = 0x92;
    /// Bulk write.
    pub const BULK_WRITE: u8 = 0x93;
}

/// The ERR byte of a status packet: bit 7 is the alert flag, bits 0–6 the error number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StatusError(pub u8);

/// The error numbers a status packet can carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StatusErrorKind {
    /// 1: the instruction failed.
    ResultFail,
    /// 2: undefined instruction, or ACTION without REG_WRITE.
    Instruction,
    /// 3: the packet's CRC did not match.
    Crc,
    /// 4: the data is outside the item's range.
    DataRange,
    /// 5: the data is shorter than the item.
    DataLength,
    /// 6: the data exceeds the item's limit.
    DataLimit,
    /// 7: read-only item, or EEPROM written while torque is on.
    Access,
    /// Any other number.
    Unknown(u8),
}

impl StatusError {
    /// No error, no alert.
    pub const NONE: Self = Self(0);

    /// Whether a hardware error is latched: read [`HARDWARE_ERROR_STATUS`](super::HARDWARE_ERROR_STATUS).
    pub const fn alert(self) -> bool {
        self.0 & 0x80 != 0
    }

    /// The error number (bits 0–6); 0 means success.
    pub const fn code(self) -> u8 {
        self.0 & 0x7F
    }

    /// The error, or `None` if the instruction succeeded (the alert flag aside).
    pub const fn kind(self) -> Option<StatusErrorKind> {
        Some(match self.code() {
            0 => return None,
            1 => StatusErrorKind::ResultFail,
            2 => StatusErrorKind::Instruction,
            3 => StatusErrorKind::Crc,
            4 => StatusErrorKind::DataRange,
            5 => StatusErrorKind::DataLength,
            6 => StatusErrorKind::DataLimit,
            7 => StatusErrorKind::Access,
            other => StatusErrorKind::Unknown(other),
        })
    }
}

impl core::fmt::Display for StatusErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::ResultFail => f.write_str("result fail"),
            Self::Instruction => f.write_str("instruction error"),
            Self::Crc => f.write_str("CRC error"),
            Self::DataRange => f.write_str("data range error"),
            Self::DataLength => f.write_str("data length error"),
            Self::DataLimit => f.write_str("data limit error"),
            Self::Access => f.write_str("access error (read-only, or EEPROM with torque on)"),
            Self::Unknown(n) => write!(f, "unknown error {n}"),
        }
    }
}

/// Writes one packet: header and ID, then the body through the stuffer, then LEN and CRC.
struct PacketWriter<'a> {
    w: Writer<'a>,
    tracker: PatternTracker,
}

impl<'a> PacketWriter<'a> {
    fn begin(out: &'a mut [u8], id: u8) -> Result<Self, EncodeError> {
        let mut w = Writer::new(out);
        w.extend(&HEADER)?;
        w.push(id)?;
        w.extend(&[0, 0])?; // LEN, patched in `finish`
        Ok(Self {
            w,
            tracker: PatternTracker::default(),
        })
    }

    fn body(&mut self, bytes: &[u8]) -> Result<(), EncodeError> {
        for &b in bytes {
            self.w.push(b)?;
            if self.tracker.step(b) {
                self.w.push(0xFD)?;
                self.tracker.reset();
            }
        }
        Ok(())
    }

    fn finish(mut self) -> Result<usize, EncodeError> {
        // LEN = stuffed body + 2 CRC bytes; the body starts after header, ID and LEN (7 bytes).
        let len = self.w.len() - 7 + 2;
        check_max(
            "packet LEN",
            u32::try_from(len).unwrap_or(u32::MAX),
            u32::from(u16::MAX),
        )?;
        let [lo, hi] = (len as u16).to_le_bytes();
        self.w.set(5, lo)?;
        self.w.set(6, hi)?;
        let mut crc = Crc16::new();
        crc.update(self.w.written());
        self.w.extend(&crc.value().to_le_bytes())?;
        Ok(self.w.len())
    }
}

fn check_id(id: u8, broadcast_ok: bool) -> Result<(), EncodeError> {
    if id <= MAX_ID || (broadcast_ok && id == BROADCAST_ID) {
        Ok(())
    } else {
        let max = u32::from(if broadcast_ok { BROADCAST_ID } else { MAX_ID });
        Err(EncodeError::OutOfRange {
            field: "servo ID (0–252, FE broadcast)",
            value: u32::from(id),
            min: 0,
            max,
        })
    }
}

/// Encodes any instruction packet from its raw parameters (stuffing, LEN and CRC included).
pub fn encode_instruction(
    out: &mut [u8],
    id: u8,
    instruction: u8,
    params: &[u8],
) -> Result<usize, EncodeError> {
    check_id(id, true)?;
    let mut p = PacketWriter::begin(out, id)?;
    p.body(&[instruction])?;
    p.body(params)?;
    p.finish()
}

/// Encodes PING (`FF FF FD 00 01 03 00 01 19 4E` for ID 1).
pub fn encode_ping(out: &mut [u8], id: u8) -> Result<usize, EncodeError> {
    encode_instruction(out, id, instruction::PING, &[])
}

/// Encodes READ of `length` bytes from `address`.
pub fn encode_read(
    out: &mut [u8],
    id: u8,
    address: u16,
    length: u16,
) -> Result<usize, EncodeError> {
    let [a0, a1] = address.to_le_bytes();
    let [l0, l1] = length.to_le_bytes();
    encode_instruction(out, id, instruction::READ, &[a0, a1, l0, l1])
}

/// Encodes WRITE of `data` at `address`.
pub fn encode_write(
    out: &mut [u8],
    id: u8,
    address: u16,
    data: &[u8],
) -> Result<usize, EncodeError> {
    check_id(id, true)?;
    let mut p = PacketWriter::begin(out, id)?;
    p.body(&[instruction::WRITE])?;
    p.body(&address.to_le_bytes())?;
    p.body(data)?;
    p.finish()
}

/// Encodes SYNC READ (broadcast) of `length` bytes at `address` from each of `ids`; each servo
/// answers with its own status packet, in order.
pub fn encode_sync_read(
    out: &mut [u8],
    address: u16,
    length: u16,
    ids: &[u8],
) -> Result<usize, EncodeError> {
    let mut p = PacketWriter::begin(out, BROADCAST_ID)?;
    p.body(&[instruction::SYNC_READ])?;
    p.body(&address.to_le_bytes())?;
    p.body(&length.to_le_bytes())?;
    for &id in ids {
        check_id(id, false)?;
    }
    p.body(ids)?;
    p.finish()
}

/// Encodes SYNC WRITE (broadcast) of `length` bytes at `address`: one `(id, data)` entry per
/// servo, each `data` exactly `length` bytes. Nothing answers.
pub fn encode_sync_write(
    out: &mut [u8],
    address: u16,
    length: u16,
    entries: &[(u8, &[u8])],
) -> Result<usize, EncodeError> {
    let mut p = PacketWriter::begin(out, BROADCAST_ID)?;
    p.body(&[instruction::SYNC_WRITE])?;
    p.body(&address.to_le_bytes())?;
    p.body(&length.to_le_bytes())?;
    for &(id, data) in entries {
        check_id(id, false)?;
        if data.len() != usize::from(length) {
            return Err(EncodeError::OutOfRange {
                field: "sync write data length (must equal the length field)",
                value: u32::try_from(data.len()).unwrap_or(u32::MAX),
                min: u32::from(length),
                max: u32::from(length),
            });
        }
        p.body(&[id])?;
        p.body(data)?;
    }
    p.finish()
}

/// Encodes REBOOT.
pub fn encode_reboot(out: &mut [u8], id: u8) -> Result<usize, EncodeError> {
    encode_instruction(out, id, instruction::REBOOT, &[])
}

/// Encodes a status packet, as a servo sends it (ID 0–252, not broadcast).
pub fn encode_status(
    out: &mut [u8],
    id: u8,
    error: StatusError,
    params: &[u8],
) -> Result<usize, EncodeError> {
    check_id(id, false)?;
    let mut p = PacketWriter::begin(out, id)?;
    p.body(&[instruction::STATUS, error.0])?;
    p.body(params)?;
    p.finish()
}
