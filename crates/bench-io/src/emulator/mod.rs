//! Board emulators: the device side of each protocol, attached to a [`MockBench`].
//!
//! An emulator is a byte-in, byte-out state machine with no I/O and no clock of its own:
//!
//! - [`Emulator::boot`] gives what the device sends at power-up (StandardFirmata's version
//!   and firmware reports; nothing for Dynamixels);
//! - [`Emulator::receive`] takes bytes from the host and appends the answers;
//! - [`Emulator::advance`] moves the bench's simulated time and appends what the device sends
//!   by itself (Firmata's analog reports every sampling interval).
//!
//! `cpgwalk emulate` runs one on a pseudo-terminal, paced by the wall clock; tests run them
//! in simulated time against the host drivers. Answers are appended whole, so whatever a
//! caller inserts between calls (garbage, for a fault test) falls between messages.
//!
//! [`MockBench`]: crate::mock::MockBench

mod dynamixel;
mod firmata;

use core::time::Duration;
use std::vec::Vec;

pub use dynamixel::DynamixelEmulator;
pub use firmata::FirmataEmulator;

use crate::mock::MockBench;

/// A device emulator. See the module docs.
pub trait Emulator {
    /// What the device sends when it powers up or the port is opened.
    fn boot(&mut self, out: &mut Vec<u8>);

    /// Handles bytes from the host, appending the answers to `out`.
    fn receive(&mut self, bytes: &[u8], out: &mut Vec<u8>);

    /// Moves simulated time by `dt`, appending what the device sends unasked.
    fn advance(&mut self, dt: Duration, out: &mut Vec<u8>);

    /// The bench the device is attached to.
    fn bench(&self) -> &MockBench;

    /// The bench, mutably (to inject a fault).
    fn bench_mut(&mut self) -> &mut MockBench;

    /// How many host bytes could not be understood so far.
    fn rejected_bytes(&self) -> u32;
}

/// A boxed emulator (what [`for_protocol`] returns) is an emulator.
impl<E: Emulator + ?Sized> Emulator for std::boxed::Box<E> {
    fn boot(&mut self, out: &mut Vec<u8>) {
        E::boot(self, out);
    }

    fn receive(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        E::receive(self, bytes, out);
    }

    fn advance(&mut self, dt: Duration, out: &mut Vec<u8>) {
        E::advance(self, dt, out);
    }

    fn bench(&self) -> &MockBench {
        E::bench(self)
    }

    fn bench_mut(&mut self) -> &mut MockBench {
        E::bench_mut(self)
    }

    fn rejected_bytes(&self) -> u32 {
        E::rejected_bytes(self)
    }
}

/// The emulator of a bench of `protocol` over `bench`: a StandardFirmata board or a
/// Dynamixel bus.
pub fn for_protocol(protocol: crate::Protocol, bench: MockBench) -> std::boxed::Box<dyn Emulator> {
    match protocol {
        crate::Protocol::Firmata => std::boxed::Box::new(FirmataEmulator::new(bench)),
        crate::Protocol::Dynamixel => std::boxed::Box::new(DynamixelEmulator::new(bench)),
    }
}

/// An emulator as an in-memory serial port, in simulated time: a write hands the bytes to
/// the emulator, and every read first advances it by a fixed step (as if the read had waited
/// that long) and then returns what it has sent. A read that finds nothing fails with
/// `TimedOut`, as a serial port with a read timeout does, so the host drivers run against it
/// unchanged.
///
/// ```
/// use std::time::Duration;
/// use bench_io::emulator::{EmulatorStream, FirmataEmulator};
/// use bench_io::firmata::FirmataBoard;
/// use bench_io::mock::{MockBench, MockConfig};
/// use bench_io::{Calibration, ManualClock};
///
/// let cal = Calibration::default();
/// let board = FirmataEmulator::new(MockBench::new(cal, MockConfig::hobby(1))?);
/// let port = EmulatorStream::new(board, Duration::from_millis(1));
/// let mut host = FirmataBoard::with_clock(port, cal.firmata, ManualClock::stepping(Duration::from_millis(1)));
/// let info = host.handshake()?;
/// assert_eq!(info.firmware_name, "StandardFirmata");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct EmulatorStream<E> {
    emulator: E,
    step: Duration,
    pending: Vec<u8>,
    booted: bool,
}

impl<E: Emulator> EmulatorStream<E> {
    /// The emulator behind a port whose reads each take `step` of simulated time.
    pub fn new(emulator: E, step: Duration) -> Self {
        Self {
            emulator,
            step,
            pending: Vec::new(),
            booted: false,
        }
    }

    /// The emulator.
    pub fn emulator(&self) -> &E {
        &self.emulator
    }

    /// The emulator, mutably.
    pub fn emulator_mut(&mut self) -> &mut E {
        &mut self.emulator
    }

    /// Moves simulated time without reading.
    pub fn advance(&mut self, dt: Duration) {
        self.boot();
        self.emulator.advance(dt, &mut self.pending);
    }

    fn boot(&mut self) {
        if !self.booted {
            self.booted = true;
            self.emulator.boot(&mut self.pending);
        }
    }
}

impl<E: Emulator> std::io::Read for EmulatorStream<E> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.advance(self.step);
        if self.pending.is_empty() {
            return Err(std::io::ErrorKind::TimedOut.into());
        }
        let n = buf.len().min(self.pending.len());
        for (dst, src) in buf.iter_mut().zip(self.pending.drain(..n)) {
            *dst = src;
        }
        Ok(n)
    }
}

/// Reads never wait in simulated time, so the timeout is ignored.
impl<E: Emulator> crate::host::Port for EmulatorStream<E> {
    fn set_read_timeout(&mut self, _timeout: Duration) -> std::io::Result<()> {
        Ok(())
    }
}

impl<E: Emulator> std::io::Write for EmulatorStream<E> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.boot();
        self.emulator.receive(buf, &mut self.pending);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
