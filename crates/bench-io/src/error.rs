//! The error vocabulary shared by every bench back-end, in the embedded-hal manner.
//!
//! Each back-end has its own error type (a Firmata board fails differently from a Dynamixel
//! bus or the in-process mock). Generic code — the real-time loop, the CLI — must still react
//! to failures without knowing the back-end: retry on a timeout, stop on a disconnect, release
//! the joints on anything else. So every back-end error implements [`Error`], whose
//! [`Error::kind`] maps it onto the small, stable [`ErrorKind`] list.
//!
//! # For backend implementers
//!
//! Implement [`ErrorType`] once for your driver, with `type Error = YourError;`, and implement
//! [`Error`] for `YourError`. Pick the most specific [`ErrorKind`]; use [`ErrorKind::Other`]
//! only when none fits.

use core::fmt;

/// What went wrong, in terms generic code can act on.
///
/// New kinds may be added in minor releases, so match with a wildcard arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The device did not answer in time. Retrying may help.
    Timeout,
    /// The link is gone (port closed, cable pulled, end of stream). Retrying will not help.
    Disconnected,
    /// The device answered with bytes that break the protocol (bad CRC, wrong reply, missing
    /// capability), or reported an error itself.
    Protocol,
    /// A value was outside what the hardware or the calibration allows (a joint angle past its
    /// limit, a sensor reading outside the curve's valid range).
    OutOfRange,
    /// Anything else.
    Other,
}

impl ErrorKind {
    /// A short lower-case description of the kind.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Timeout => "timeout",
            Self::Disconnected => "disconnected",
            Self::Protocol => "protocol error",
            Self::OutOfRange => "value out of range",
            Self::Other => "other error",
        }
    }
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A back-end error that can say which [`ErrorKind`] it is.
pub trait Error: core::error::Error {
    /// The generic kind of this error.
    fn kind(&self) -> ErrorKind;
}

/// [`ErrorKind`] is itself an error, for back-ends with nothing more to say.
impl core::error::Error for ErrorKind {}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

/// The supertrait of every bench trait: it names the back-end's error type.
pub trait ErrorType {
    /// The error type of every fallible method of the back-end.
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}
