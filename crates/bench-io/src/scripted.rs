//! An in-memory byte stream that replays a script, for testing drivers without hardware.
//!
//! In the manner of embedded-hal-mock: the test lists the [`Transaction`]s it expects — bytes
//! the driver must write, bytes the "device" answers, I/O errors — and the
//! [`ScriptedStream`] checks each `write` against the script and serves each `read` from it.
//! Call [`ScriptedStream::done`] at the end to check that the whole script was used.
//!
//! - Writes may be split or merged freely: the written bytes are compared with the
//!   concatenation of consecutive [`Transaction::Write`]s.
//! - A `read` when the next transaction is not a read returns `ErrorKind::TimedOut`, as a
//!   serial port with nothing to read does. A driver that reads when it should write thus
//!   sees a timeout rather than a hang.
//! - A write that does not match returns `ErrorKind::InvalidData`, and the mismatch is kept
//!   for `done()` to report.

use std::collections::VecDeque;
use std::io;
use std::string::{String, ToString};
use std::vec::Vec;

/// One step of a script.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Transaction {
    /// The driver must write exactly these bytes.
    Write(Vec<u8>),
    /// The device sends these bytes; the driver may read them in any number of calls.
    Read(Vec<u8>),
    /// The next `read` fails with this error.
    ReadError(io::ErrorKind),
    /// The next `write` fails with this error.
    WriteError(io::ErrorKind),
}

impl Transaction {
    /// `Write` of the given bytes.
    pub fn write(bytes: impl AsRef<[u8]>) -> Self {
        Self::Write(bytes.as_ref().to_vec())
    }

    /// `Read` of the given bytes.
    pub fn read(bytes: impl AsRef<[u8]>) -> Self {
        Self::Read(bytes.as_ref().to_vec())
    }
}

/// What was wrong with a script run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScriptError {
    /// The driver wrote bytes the script did not expect.
    #[error("unexpected write: expected {expected:02X?}, got {got:02X?}")]
    UnexpectedWrite {
        /// What the script expected next (empty if nothing).
        expected: Vec<u8>,
        /// What the driver wrote.
        got: Vec<u8>,
    },
    /// Some transactions were never used.
    #[error("{} transaction(s) were never used, starting with {first}", remaining)]
    Unfinished {
        /// How many were left.
        remaining: usize,
        /// The first one, formatted.
        first: String,
    },
}

/// A `Read + Write` stream that replays a script. See the module docs.
///
/// # Panics
///
/// Dropping a `ScriptedStream` on which [`done`](Self::done) was never called panics (unless
/// the thread is already panicking), so that a forgotten check cannot pass silently.
#[derive(Debug)]
pub struct ScriptedStream {
    script: VecDeque<Transaction>,
    mismatch: Option<ScriptError>,
    done_called: bool,
    written: Vec<u8>,
}

impl ScriptedStream {
    /// A stream that expects `script`, in order.
    pub fn new(script: impl IntoIterator<Item = Transaction>) -> Self {
        Self {
            script: script.into_iter().collect(),
            mismatch: None,
            done_called: false,
            written: Vec::new(),
        }
    }

    /// Appends transactions to the script.
    pub fn expect(&mut self, more: impl IntoIterator<Item = Transaction>) {
        self.done_called = false;
        self.script.extend(more);
    }

    /// Every byte the driver has written so far.
    pub fn written(&self) -> &[u8] {
        &self.written
    }

    /// Checks that every transaction was used and no write mismatched.
    pub fn done(&mut self) -> Result<(), ScriptError> {
        self.done_called = true;
        if let Some(m) = self.mismatch.take() {
            return Err(m);
        }
        match self.script.front() {
            None => Ok(()),
            Some(first) => Err(ScriptError::Unfinished {
                remaining: self.script.len(),
                first: std::format!("{first:02X?}"),
            }),
        }
    }

    fn fail_write(&mut self, expected: Vec<u8>, got: &[u8]) -> io::Error {
        let err = ScriptError::UnexpectedWrite {
            expected,
            got: got.to_vec(),
        };
        let message = err.to_string();
        if self.mismatch.is_none() {
            self.mismatch = Some(err);
        }
        io::Error::new(io::ErrorKind::InvalidData, message)
    }
}

impl io::Read for ScriptedStream {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.script.front_mut() {
            Some(Transaction::Read(bytes)) => {
                let n = bytes.len().min(buf.len());
                for (dst, src) in buf.iter_mut().zip(bytes.drain(..n)) {
                    *dst = src;
                }
                if bytes.is_empty() {
                    self.script.pop_front();
                }
                Ok(n)
            }
            Some(Transaction::ReadError(kind)) => {
                let kind = *kind;
                self.script.pop_front();
                Err(io::Error::new(kind, "scripted read error"))
            }
            _ => Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "nothing scripted to read",
            )),
        }
    }
}

impl io::Write for ScriptedStream {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if let Some(Transaction::WriteError(kind)) = self.script.front() {
            let kind = *kind;
            self.script.pop_front();
            return Err(io::Error::new(kind, "scripted write error"));
        }
        let mut rest = buf;
        while !rest.is_empty() {
            match self.script.front_mut() {
                Some(Transaction::Write(expected)) => {
                    let n = expected.len().min(rest.len());
                    let (now, later) = rest.split_at(n);
                    if expected.get(..n) != Some(now) {
                        let expected = expected.clone();
                        return Err(self.fail_write(expected, rest));
                    }
                    self.written.extend_from_slice(now);
                    expected.drain(..n);
                    if expected.is_empty() {
                        self.script.pop_front();
                    }
                    rest = later;
                }
                _ => return Err(self.fail_write(Vec::new(), rest)),
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Drop for ScriptedStream {
    fn drop(&mut self) {
        if !self.done_called && !std::thread::panicking() {
            panic!("ScriptedStream dropped without calling done()");
        }
    }
}
