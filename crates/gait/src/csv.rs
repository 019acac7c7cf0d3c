//! The rollout as CSV: the columns of [`crate::columns`] (header
//! `t,theta2,theta3,theta2_cmd,theta3_cmd,V2,q2,V3,q3,x_b,x_foot,y_foot,stance`, then with the
//! dynamic model `dx_b,dtheta2,dtheta3,f_normal,f_tangential,tau2,tau3`), one row per sample
//! `k = 0..N`, floats in the shortest form that parses back to the same bits, stance as 0/1.

use std::io::{self, Write};
use std::string::String;
use std::vec::Vec;

use crate::columns::{DYNAMIC_COLUMNS, FLOAT_COLUMNS, SECOND_LEG_COLUMNS};
use crate::rollout::SampleSink;
use crate::trace::Trace;
use crate::walker::Sample;

/// The kinematic model's CSV header line (without the newline): [`header`]`(false)`.
pub const HEADER: &str =
    "t,theta2,theta3,theta2_cmd,theta3_cmd,V2,q2,V3,q3,x_b,x_foot,y_foot,stance";

/// The header line (without the newline), with the dynamic model's columns if `dynamic`.
pub fn header(dynamic: bool) -> String {
    crate::columns::names(dynamic).collect::<Vec<_>>().join(",")
}

/// The header line of a trace of either model and either robot (the second leg's columns
/// with `two_legs`).
pub fn header_for(dynamic: bool, two_legs: bool) -> String {
    crate::columns::names_for(dynamic, two_legs)
        .collect::<Vec<_>>()
        .join(",")
}

/// Writes one sample as a CSV row (with its newline); the dynamic columns if the sample has
/// the dynamic state, the second leg's if it has a second leg.
///
/// # Errors
/// Whatever the writer returns.
pub fn write_row<W: Write>(w: &mut W, s: &Sample) -> io::Result<()> {
    // `{}` on f64 prints the shortest decimal that round-trips to the same bits.
    for c in &FLOAT_COLUMNS {
        write!(w, "{},", (c.get)(s))?;
    }
    write!(w, "{}", u8::from(s.stance))?;
    if s.dynamic.is_some() {
        for c in &DYNAMIC_COLUMNS {
            write!(w, ",{}", (c.get)(s))?;
        }
    }
    if s.second.is_some() {
        for c in &SECOND_LEG_COLUMNS {
            write!(w, ",{}", (c.get)(s))?;
        }
    }
    writeln!(w)
}

/// Writes a whole [`Trace`] as CSV: the header, then one row per sample.
///
/// # Errors
/// Whatever the writer returns.
pub fn write_trace<W: Write>(w: &mut W, trace: &Trace) -> io::Result<()> {
    writeln!(
        w,
        "{}",
        header_for(trace.is_dynamic(), trace.has_two_legs())
    )?;
    for s in (0..trace.len()).map_while(|i| trace.sample(i)) {
        write_row(w, &s)?;
    }
    Ok(())
}

/// A [`SampleSink`] that writes CSV rows to `W` (the header first). The first I/O error stops
/// the writing and is returned by [`CsvSink::finish`].
pub struct CsvSink<W: Write> {
    out: W,
    error: Option<io::Error>,
}

impl<W: Write> CsvSink<W> {
    /// Writes the header (with the dynamic model's columns if `dynamic`) and returns the
    /// sink.
    ///
    /// # Errors
    /// When the header cannot be written.
    pub fn new(out: W, dynamic: bool) -> io::Result<Self> {
        Self::with_columns(out, dynamic, false)
    }

    /// [`CsvSink::new`] with the second leg's columns too if `two_legs`.
    ///
    /// # Errors
    /// When the header cannot be written.
    pub fn with_columns(mut out: W, dynamic: bool, two_legs: bool) -> io::Result<Self> {
        writeln!(out, "{}", header_for(dynamic, two_legs))?;
        Ok(Self { out, error: None })
    }

    /// Flushes and returns the writer, or the first error met.
    ///
    /// # Errors
    /// The first write error, or the flush's.
    pub fn finish(mut self) -> io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write> SampleSink for CsvSink<W> {
    fn push(&mut self, sample: &Sample) {
        if self.error.is_none()
            && let Err(e) = write_row(&mut self.out, sample)
        {
            self.error = Some(e);
        }
    }
}
