//! Dynamixel Protocol 2.0: CRC, byte stuffing, packets in both directions, and the X-series
//! control table.
//!
//! - Host side: [`encode_ping`], [`encode_read`], [`encode_write`], [`encode_sync_read`],
//!   [`encode_sync_write`], [`encode_reboot`] write instruction packets; [`StatusParser`]
//!   reads the answers.
//! - Servo side (for an emulator): [`InstructionParser`] reads instructions;
//!   [`encode_status`] writes answers.
//!
//! Like the Firmata codec, this module uses only `core`: fixed buffers, push-style parsers,
//! no allocation, no panics on any input.
//!
//! ```
//! use bench_io::dynamixel::{encode_ping, StatusParser};
//!
//! let mut buf = [0u8; 16];
//! let n = encode_ping(&mut buf, 1)?;
//! assert_eq!(&buf[..n], &[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E]);
//!
//! // The answer of an XM430-W210 (model 1030, firmware 38):
//! let reply = [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x55, 0x00, 0x06, 0x04, 0x26, 0x65, 0x5D];
//! let mut parser: StatusParser = StatusParser::new();
//! let status = reply.iter().find_map(|&b| parser.push(b).map(|s| (s.id, s.params.to_vec())));
//! assert_eq!(status, Some((1, vec![0x06, 0x04, 0x26])));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#[cfg(feature = "std")]
mod bus;
mod control_table;
mod crc;
#[cfg(feature = "std")]
mod leg;
mod packet;
mod parser;
pub mod sensor_node;
mod stuffing;

pub use control_table::*;
pub use crc::{Crc16, crc16};
pub use packet::{
    BROADCAST_ID, HEADER, MAX_ID, PACKET_OVERHEAD, StatusError, StatusErrorKind,
    encode_instruction, encode_ping, encode_read, encode_reboot, encode_status, encode_sync_read,
    encode_sync_write, encode_write, instruction,
};
pub use parser::{
    DEFAULT_PACKET_CAPACITY, Instruction, InstructionPacket, InstructionParser, PacketStats,
    Status, StatusParser, SyncWrite,
};
pub use stuffing::{stuff, stuffed_len, unstuff_in_place};

#[cfg(feature = "std")]
pub use bus::{DynamixelBus, DynamixelError, PingInfo};
#[cfg(feature = "std")]
pub use leg::DynamixelLeg;
