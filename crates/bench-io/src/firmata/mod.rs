//! Firmata, the StandardFirmata 2.5 subset, both directions.
//!
//! - Host side: [`Command::encode`] writes commands; [`ReportParser`] reads what the board
//!   sends.
//! - Board side (for a board emulator): [`CommandParser`] reads commands; the `encode_*`
//!   functions ([`encode_version`], [`encode_firmware`], [`encode_capabilities`],
//!   [`encode_analog_mapping`], [`encode_analog`], …) write reports.
//!
//! The codec uses only `core`: parsers are push-style state machines fed one byte at a time
//! into a fixed-size buffer, and encoders write into a caller's `&mut [u8]`. Neither allocates
//! or panics on any input.
//!
//! ```
//! use bench_io::firmata::{Command, Report, ReportParser};
//!
//! // 1500 µs on pin 9:
//! let mut buf = [0u8; 8];
//! let n = Command::servo_write_us(9, 1500)?.encode(&mut buf)?;
//! assert_eq!(&buf[..n], &[0xE9, 0x5C, 0x0B]);
//!
//! // A0 = 512, with a stray byte in front:
//! let mut parser: ReportParser = ReportParser::new();
//! let mut seen = None;
//! for &b in &[0x42, 0xE0, 0x00, 0x04] {
//!     if let Some(Report::Analog { channel, value }) = parser.push(b) {
//!         seen = Some((channel, value));
//!     }
//! }
//! assert_eq!(seen, Some((0, 512)));
//! assert_eq!(parser.stats().stray_bytes, 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#[cfg(feature = "std")]
mod board;
mod command;
mod constants;
mod frame;
#[cfg(feature = "std")]
mod leg;
mod report;

pub use command::{Command, CommandParser, DEFAULT_SYSEX_CAPACITY, MAX_COMMAND_LEN};
pub use constants::{
    DEFAULT_BAUD, DEFAULT_SAMPLING_INTERVAL_MS, MAX_7BIT, MAX_14BIT, MAX_21BIT,
    MAX_ANALOG_MESSAGE_CHANNEL, PROTOCOL_VERSION, PinMode, SERVO_DEFAULT_MAX_US,
    SERVO_DEFAULT_MIN_US, SERVO_MICROSECONDS_THRESHOLD, STANDARD_FIRMATA_NAME, command_byte, sysex,
};
pub use frame::ParserStats;
pub use report::{
    AnalogMapping, Capabilities, PinCapabilities, PinCapability, Report, ReportParser, Text,
    encode_analog, encode_analog_mapping, encode_capabilities, encode_digital, encode_firmware,
    encode_pin_state, encode_string, encode_version,
};

#[cfg(feature = "std")]
pub use board::{BoardInfo, FirmataBoard, FirmataError};
#[cfg(feature = "std")]
pub use leg::FirmataLeg;
