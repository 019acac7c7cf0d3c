//! The end of a run: its last event and the result metadata written and the log closed
//! ([`finish_log`], giving a [`ClosedLog`] that says what was written), and a leg's stance
//! over the walk in a phrase ([`stance_text`]).

use std::collections::BTreeMap;
use std::fmt;

use bench_io::controller::{Controller, Pattern};

use crate::cycle::{LoopStats, StanceStats};
use crate::log::{BenchLog, LogCounts, LogError};
use crate::schema::level;

/// A leg's stance over the walk, in a phrase: "front leg: stance 52 % of the walk, 9
/// touchdowns".
pub fn stance_text(name: &str, s: &StanceStats) -> String {
    let percent = if s.walk_cycles == 0 {
        0.0
    } else {
        100.0 * s.stance_cycles as f64 / s.walk_cycles as f64
    };
    format!(
        "{name} leg: stance {percent:.0} % of the walk, {} touchdowns",
        s.touchdowns
    )
}

/// A closed log: what was written, for the run's last line ([`fmt::Display`]: "log: 1000
/// samples, 5 events").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClosedLog {
    /// What the writer wrote.
    pub counts: LogCounts,
    /// Samples dropped because the writer fell behind.
    pub dropped: u64,
    /// Whether there was a file (else only the tap was fed).
    pub has_file: bool,
}

impl fmt::Display for ClosedLog {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} samples, {} events",
            if self.has_file { "log" } else { "live view" },
            self.counts.samples,
            self.counts.events
        )?;
        if self.dropped > 0 {
            write!(
                f,
                ", {} samples dropped (the writer fell behind)",
                self.dropped
            )?;
        }
        Ok(())
    }
}

/// Writes a run's last event (`message`, an error, or `done: …`) at `t_end` and the result
/// metadata (`outcome`, the message, the controller's counts, the loop's timing, the IR body
/// positions; for two legs, each of `legs`' stance), and closes the log.
pub fn finish_log(
    mut log: BenchLog,
    t_end: u64,
    message: Option<&str>,
    outcome: &str,
    ctrl: &Controller<impl Pattern>,
    stats: &LoopStats,
    legs: &[String],
) -> Result<ClosedLog, LogError> {
    let summary = ctrl.summary();
    let lat = stats.latencies.jitter();
    let per = stats.period_deviations.jitter();
    let fmt_x = |x: Option<f64>| x.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    match message {
        Some(m) => log.message(t_end, level::ERROR, m),
        None if legs.is_empty() => log.message(
            t_end,
            level::INFO,
            "done: the walk is over, the leg is at the safe pose",
        ),
        None => log.message(
            t_end,
            level::INFO,
            "done: the walk is over, the legs are at their safe poses",
        ),
    }
    let mut result = BTreeMap::new();
    let mut put = |key: &str, value: String| {
        result.insert(key.to_string(), value);
    };
    put("outcome", outcome.to_string());
    put("message", message.unwrap_or_default().to_string());
    put("cycles", summary.cycles.to_string());
    put("walk_cycles", summary.walk_cycles.to_string());
    put("missed_deadlines", summary.missed.to_string());
    put("latency_p50_us", format!("{:.1}", lat.p50_us));
    put("latency_p99_us", format!("{:.1}", lat.p99_us));
    put("latency_max_us", format!("{:.1}", lat.max_us));
    put("period_jitter_p50_us", format!("{:.1}", per.p50_us));
    put("period_jitter_p99_us", format!("{:.1}", per.p99_us));
    put("period_jitter_max_us", format!("{:.1}", per.max_us));
    put("x_walk_start_m", fmt_x(summary.x_walk_start));
    put("x_end_m", fmt_x(summary.x_end));
    for (name, s) in legs.iter().zip(&stats.stance) {
        put(
            &format!("{name}_stance_cycles"),
            s.stance_cycles.to_string(),
        );
        put(&format!("{name}_touchdowns"), s.touchdowns.to_string());
    }
    let dropped = log.dropped();
    let has_file = log.has_file();
    let counts = log.finish(result)?;
    Ok(ClosedLog {
        counts,
        dropped,
        has_file,
    })
}
