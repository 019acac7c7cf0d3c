//! Helpers for the host-side drivers' serial byte streams (`std::io::Read + Write`).
//!
//! A serial port is read with a short timeout: a read that finds nothing returns
//! `ErrorKind::TimedOut` (the `serialport` crate) or `WouldBlock` (a non-blocking fd). The
//! drivers treat both as "nothing yet" and keep their own deadline on a [`Clock`](crate::Clock).
//! A read of 0 bytes is the end of the stream: the port is gone.

use std::io;

use crate::ErrorKind;

/// What one read attempt gave.
pub(crate) enum ReadOutcome {
    /// Some bytes arrived.
    Data(usize),
    /// Nothing arrived before the port's own timeout.
    Nothing,
}

/// Reads once, classifying timeouts as [`ReadOutcome::Nothing`] and EOF as an error.
pub(crate) fn read_some<T: io::Read + ?Sized>(
    port: &mut T,
    buf: &mut [u8],
) -> io::Result<ReadOutcome> {
    match port.read(buf) {
        Ok(0) => Err(io::Error::new(
            io::ErrorKind::UnexpectedEof,
            "the serial stream ended",
        )),
        Ok(n) => Ok(ReadOutcome::Data(n)),
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
            ) =>
        {
            Ok(ReadOutcome::Nothing)
        }
        Err(e) => Err(e),
    }
}

/// The generic kind of an I/O error.
pub(crate) fn io_error_kind(e: &io::Error) -> ErrorKind {
    match e.kind() {
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock => ErrorKind::Timeout,
        io::ErrorKind::UnexpectedEof
        | io::ErrorKind::BrokenPipe
        | io::ErrorKind::ConnectionReset
        | io::ErrorKind::ConnectionAborted
        | io::ErrorKind::NotConnected
        | io::ErrorKind::NotFound => ErrorKind::Disconnected,
        io::ErrorKind::InvalidData => ErrorKind::Protocol,
        _ => ErrorKind::Other,
    }
}
