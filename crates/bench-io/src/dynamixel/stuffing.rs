//! Byte stuffing: how Protocol 2.0 keeps the header `FF FF FD` out of a packet's body.
//!
//! On transmit, wherever `FF FF FD` occurs in the region from the instruction through the
//! last parameter, an extra `FD` follows it (`FF FF FD` → `FF FF FD FD`). LEN and the CRC are
//! computed over the stuffed bytes. On receive, after the CRC check, the extra `FD` after each
//! `FF FF FD` is removed.

use crate::wire::{EncodeError, Writer};

/// Tracks how much of `FF FF FD` ends the bytes seen so far (0–3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct PatternTracker {
    matched: u8,
}

impl PatternTracker {
    /// Records one byte; returns `true` when it completes `FF FF FD`.
    pub(crate) fn step(&mut self, byte: u8) -> bool {
        self.matched = match (self.matched, byte) {
            (1 | 2, 0xFF) => 2,
            (_, 0xFF) => 1,
            (2, 0xFD) => 3,
            _ => 0,
        };
        self.matched == 3
    }

    /// Forgets the bytes seen so far.
    pub(crate) fn reset(&mut self) {
        self.matched = 0;
    }
}

/// Writes the stuffed form of `data` into `out`; returns its length.
pub fn stuff(data: &[u8], out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut w = Writer::new(out);
    let mut tracker = PatternTracker::default();
    for &b in data {
        w.push(b)?;
        if tracker.step(b) {
            w.push(0xFD)?;
            tracker.reset();
        }
    }
    Ok(w.len())
}

/// The length of the stuffed form of `data`.
pub fn stuffed_len(data: &[u8]) -> usize {
    let mut tracker = PatternTracker::default();
    data.iter()
        .map(|&b| {
            if tracker.step(b) {
                tracker.reset();
                2
            } else {
                1
            }
        })
        .sum()
}

/// Removes stuffing in place and returns the new length; `buf[..len]` is the unstuffed data.
///
/// An `FF FF FD` that is *not* followed by the stuffing `FD` is kept as it is.
pub fn unstuff_in_place(buf: &mut [u8]) -> usize {
    let mut tracker = PatternTracker::default();
    let mut skip_next_fd = false;
    let mut w = 0;
    for r in 0..buf.len() {
        let Some(&b) = buf.get(r) else { break };
        if skip_next_fd {
            skip_next_fd = false;
            if b == 0xFD {
                continue;
            }
        }
        if let Some(slot) = buf.get_mut(w) {
            *slot = b;
        }
        w += 1;
        if tracker.step(b) {
            skip_next_fd = true;
            tracker.reset();
        }
    }
    w
}
