//! [`DynamixelBus`]: a host-side Protocol 2.0 driver over any `Read + Write` byte stream
//! (a U2D2 at `/dev/ttyUSB0`, a pty to an emulator, a scripted stream in tests).
//!
//! Each method writes one instruction packet and, unless nothing answers it (broadcast,
//! SYNC WRITE), waits for the status packet(s) up to the bus timeout. Status packets are read
//! through a small receive buffer, so bytes that arrive together with one answer (the next
//! servo's answer to a SYNC READ) are kept for the next. The servos' Status Return Level is
//! assumed to be 2 (the factory setting: every instruction answered).

use std::io::{self, Read, Write};
use std::time::Duration;

use super::{
    BROADCAST_ID, Register, StatusError, StatusErrorKind, StatusParser, encode_ping, encode_read,
    encode_reboot, encode_sync_read, encode_sync_write, encode_write,
};
use crate::clock::{Clock, SystemClock};
use crate::stream::{ReadOutcome, io_error_kind, read_some};
use crate::wire::EncodeError;
use crate::{ErrorKind, ErrorType};

/// Why a bus transaction failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DynamixelError {
    /// The serial port failed.
    #[error("serial I/O: {0}")]
    Io(#[from] io::Error),
    /// No (valid) status packet arrived in time.
    #[error(
        "no status from servo {id} within {} ms; check its ID, the baud rate (factory 57600), \
         power, and Return Delay Time",
        timeout.as_millis()
    )]
    Timeout {
        /// The servo waited for.
        id: u8,
        /// How long the bus waited.
        timeout: Duration,
    },
    /// The servo answered with an error.
    #[error("servo {id} reported {kind}{}", if *alert { " (hardware alert latched)" } else { "" })]
    Status {
        /// The servo.
        id: u8,
        /// The error.
        kind: StatusErrorKind,
        /// Whether the alert bit was set too.
        alert: bool,
    },
    /// The servo answered with the wrong amount of data.
    #[error("servo {id} answered {got} bytes where {expected} were expected")]
    WrongLength {
        /// The servo.
        id: u8,
        /// Bytes expected.
        expected: usize,
        /// Bytes received.
        got: usize,
    },
    /// A packet could not be encoded (a value outside the wire format, too much data).
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// A joint angle outside the calibrated limits.
    #[error(transparent)]
    Angle(#[from] crate::calibration::AngleError),
    /// A second leg's references for a bus with one leg's servos.
    #[error(
        "a second leg's angles were written to a one-leg Dynamixel bench: open it for two legs \
         (DynamixelLeg::two_legs)"
    )]
    NoSecondLeg,
}

impl crate::Error for DynamixelError {
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Io(e) => io_error_kind(e),
            Self::Timeout { .. } => ErrorKind::Timeout,
            Self::Status { .. } | Self::WrongLength { .. } => ErrorKind::Protocol,
            Self::Encode(e) => crate::Error::kind(e),
            Self::Angle(_) | Self::NoSecondLeg => ErrorKind::OutOfRange,
        }
    }
}

/// The answer to a PING.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PingInfo {
    /// The model number (XL430-W250 1060, XM430-W350 1020).
    pub model: u16,
    /// The firmware version.
    pub firmware: u8,
}

/// Instruction packets are built here; 10 bytes of overhead plus stuffed parameters.
const TX_CAPACITY: usize = 512;

/// How many reads [`DynamixelBus::discard_input`] makes at most (each up to the 256-byte
/// receive buffer).
const DISCARD_READS: usize = 64;

/// A Dynamixel Protocol 2.0 bus. See the module docs.
#[derive(Debug)]
pub struct DynamixelBus<T, C = SystemClock> {
    port: T,
    clock: C,
    timeout: Duration,
    parser: StatusParser,
    rx: [u8; 256],
    rx_pos: usize,
    rx_len: usize,
    last_error: StatusError,
}

impl<T: Read + Write> DynamixelBus<T, SystemClock> {
    /// A bus on `port` (with a short read timeout, e.g. 1 ms) that waits `timeout` for each
    /// status packet, using the host's clock.
    pub fn new(port: T, timeout: Duration) -> Self {
        Self::with_clock(port, timeout, SystemClock::new())
    }
}

impl<T: Read + Write, C: Clock> DynamixelBus<T, C> {
    /// A bus with an explicit clock (a [`ManualClock`](crate::ManualClock) in tests).
    pub fn with_clock(port: T, timeout: Duration, clock: C) -> Self {
        Self {
            port,
            clock,
            timeout,
            parser: StatusParser::new(),
            rx: [0; 256],
            rx_pos: 0,
            rx_len: 0,
            last_error: StatusError::NONE,
        }
    }

    /// How long each status packet is waited for.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Changes how long each status packet is waited for (e.g. a generous timeout for the
    /// pings at start-up, then a fraction of the control period).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// The ERR byte of the last status packet (check [`StatusError::alert`]).
    pub fn last_error(&self) -> StatusError {
        self.last_error
    }

    /// What the status parser had to skip.
    pub fn parser_stats(&self) -> super::PacketStats {
        self.parser.stats()
    }

    /// The byte stream.
    pub fn port_mut(&mut self) -> &mut T {
        &mut self.port
    }

    /// The clock.
    pub fn clock_mut(&mut self) -> &mut C {
        &mut self.clock
    }

    /// Gives the byte stream back.
    pub fn into_inner(self) -> T {
        self.port
    }

    fn send(
        &mut self,
        encode: impl FnOnce(&mut [u8]) -> Result<usize, EncodeError>,
    ) -> Result<(), DynamixelError> {
        let mut tx = [0u8; TX_CAPACITY];
        let n = encode(&mut tx)?;
        self.port.write_all(tx.get(..n).unwrap_or_default())?;
        self.port.flush()?;
        Ok(())
    }

    /// Waits for a status packet from `id` and copies its parameters into `out`; returns
    /// their number. Statuses from other IDs are skipped.
    fn receive(&mut self, id: u8, out: &mut [u8]) -> Result<usize, DynamixelError> {
        let deadline = self.clock.now().saturating_add(self.timeout);
        loop {
            while self.rx_pos < self.rx_len {
                let byte = self.rx.get(self.rx_pos).copied().unwrap_or_default();
                self.rx_pos += 1;
                let Some(status) = self.parser.push(byte) else {
                    continue;
                };
                if status.id != id {
                    continue;
                }
                self.last_error = status.error;
                if let Some(kind) = status.error.kind() {
                    return Err(DynamixelError::Status {
                        id,
                        kind,
                        alert: status.error.alert(),
                    });
                }
                let params = status.params;
                let expected = out.len();
                let dst = out
                    .get_mut(..params.len())
                    .ok_or(DynamixelError::WrongLength {
                        id,
                        expected,
                        got: params.len(),
                    })?;
                dst.copy_from_slice(params);
                return Ok(params.len());
            }
            match read_some(&mut self.port, &mut self.rx)? {
                ReadOutcome::Data(n) => {
                    self.rx_pos = 0;
                    self.rx_len = n;
                }
                ReadOutcome::Nothing => {
                    if self.clock.now() >= deadline {
                        return Err(DynamixelError::Timeout {
                            id,
                            timeout: self.timeout,
                        });
                    }
                }
            }
        }
    }

    fn receive_exact(&mut self, id: u8, out: &mut [u8]) -> Result<(), DynamixelError> {
        let got = self.receive(id, out)?;
        if got == out.len() {
            Ok(())
        } else {
            Err(DynamixelError::WrongLength {
                id,
                expected: out.len(),
                got,
            })
        }
    }

    /// Drops every byte received and not yet parsed, and what the port holds now: statuses
    /// nobody waits for any more (a previous process's answers on the same port, a reply that
    /// came after its timeout), which Protocol 2.0 cannot tell from a fresh answer of the same
    /// ID. The Dynamixel SDK clears the port before every packet; here it is done before the
    /// pings (start-up and health checks), not in the loop, where a read costs a timeout.
    /// Reads at most 64 times (`DISCARD_READS`), so a device that never stops talking cannot
    /// hold it.
    pub fn discard_input(&mut self) -> Result<(), DynamixelError> {
        self.rx_pos = 0;
        self.rx_len = 0;
        self.parser.reset();
        for _ in 0..DISCARD_READS {
            if let ReadOutcome::Nothing = read_some(&mut self.port, &mut self.rx)? {
                break;
            }
        }
        Ok(())
    }

    /// PING one servo (after [`discard_input`](Self::discard_input), so a stale status of
    /// the same ID is not taken for the answer).
    pub fn ping(&mut self, id: u8) -> Result<PingInfo, DynamixelError> {
        self.discard_input()?;
        self.send(|tx| encode_ping(tx, id))?;
        let mut p = [0u8; 3];
        self.receive_exact(id, &mut p)?;
        let [m0, m1, firmware] = p;
        Ok(PingInfo {
            model: u16::from_le_bytes([m0, m1]),
            firmware,
        })
    }

    /// READ `out.len()` bytes from `address`.
    pub fn read(&mut self, id: u8, address: u16, out: &mut [u8]) -> Result<(), DynamixelError> {
        let length = u16::try_from(out.len()).unwrap_or(u16::MAX);
        self.send(|tx| encode_read(tx, id, address, length))?;
        self.receive_exact(id, out)
    }

    /// WRITE `data` at `address`, and wait for the acknowledgement unless `id` is broadcast.
    pub fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<(), DynamixelError> {
        self.send(|tx| encode_write(tx, id, address, data))?;
        if id == BROADCAST_ID {
            return Ok(());
        }
        self.receive_exact(id, &mut [])
    }

    /// Reads a 1-, 2- or 4-byte control-table item as an unsigned value.
    pub fn read_register(&mut self, id: u8, register: Register) -> Result<u32, DynamixelError> {
        let mut buf = [0u8; 4];
        let size = usize::from(register.size).min(4);
        self.read(
            id,
            register.address,
            buf.get_mut(..size).unwrap_or_default(),
        )?;
        Ok(u32::from_le_bytes(buf))
    }

    /// Writes a 1-, 2- or 4-byte control-table item (the low bytes of `value`).
    pub fn write_register(
        &mut self,
        id: u8,
        register: Register,
        value: u32,
    ) -> Result<(), DynamixelError> {
        let bytes = value.to_le_bytes();
        let size = usize::from(register.size).min(4);
        self.write(id, register.address, bytes.get(..size).unwrap_or_default())
    }

    /// SYNC READ `length` bytes at `address` from each of `ids`, into `out` (`ids.len() ·
    /// length` bytes, in ID order).
    pub fn sync_read(
        &mut self,
        address: u16,
        length: u16,
        ids: &[u8],
        out: &mut [u8],
    ) -> Result<(), DynamixelError> {
        let per = usize::from(length);
        if out.len() != ids.len() * per {
            return Err(DynamixelError::WrongLength {
                id: BROADCAST_ID,
                expected: ids.len() * per,
                got: out.len(),
            });
        }
        self.send(|tx| encode_sync_read(tx, address, length, ids))?;
        if per == 0 {
            return Ok(());
        }
        for (&id, chunk) in ids.iter().zip(out.chunks_mut(per)) {
            self.receive_exact(id, chunk)?;
        }
        Ok(())
    }

    /// SYNC WRITE `length` bytes at `address`: one `(id, data)` per servo. Nothing answers.
    pub fn sync_write(
        &mut self,
        address: u16,
        length: u16,
        entries: &[(u8, &[u8])],
    ) -> Result<(), DynamixelError> {
        self.send(|tx| encode_sync_write(tx, address, length, entries))
    }

    /// REBOOT a servo and wait for its acknowledgement.
    pub fn reboot(&mut self, id: u8) -> Result<(), DynamixelError> {
        self.send(|tx| encode_reboot(tx, id))?;
        if id == BROADCAST_ID {
            return Ok(());
        }
        self.receive_exact(id, &mut [])
    }
}

impl<T, C> ErrorType for DynamixelBus<T, C> {
    type Error = DynamixelError;
}
