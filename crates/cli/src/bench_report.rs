//! What `cpgwalk run` prints at the end: the figures (for two legs, each leg's stance and
//! touchdowns over the walk), the log's last line, and the outcome as the exit status. The
//! texts are `bench_host::text`'s, the log's result metadata `bench_host::report`'s.

use anyhow::{Result, anyhow};
use bench_host::report::stance_text;
use bench_host::text::{describe, end_text, outcome};
use bench_host::{BenchLog, LoopStats};
use bench_io::Protocol;
use bench_io::controller::{Controller, Fault, Pattern};

use crate::args::RunArgs;
use crate::failure::Interrupted;
use crate::output::say;

/// Prints the run's figures, closes the log, and turns the outcome into the exit status.
/// `legs` names a two-leg robot's legs (none for one leg), whose stance is printed.
pub fn report(
    args: &RunArgs,
    protocol: Protocol,
    simulated: bool,
    ctrl: &Controller<impl Pattern>,
    stats: &LoopStats,
    log: Option<BenchLog>,
    legs: &[String],
) -> Result<()> {
    let summary = ctrl.summary();
    let config = ctrl.config();
    let lat = stats.latencies.jitter();
    let per = stats.period_deviations.jitter();
    let message = summary.fault.as_ref().map(|f| {
        let mut m = describe(f, &args.device, config, stats.device_error.as_deref());
        m.push_str(end_text(summary.end, stats.release));
        m
    });
    let walked_s = summary.walk_cycles as f64 * config.period_s;
    let fmt_x = |x: Option<f64>| x.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    // Printed before the log is closed, which a closed stdout (`| head`) must not skip.
    let printed = (|| -> std::io::Result<()> {
        say!(
            "walked {walked_s:.2} s of {:.2} s at {} Hz ({} cycles in all, {} on the {protocol} {})",
            args.duration,
            args.rate,
            summary.cycles,
            if simulated { "simulated" } else { "real" },
            if simulated { "mock bench" } else { "device" },
        )?;
        say!(
            "body x (IR): {} m at the start of the walk, {} m at the end",
            fmt_x(summary.x_walk_start),
            fmt_x(summary.x_end)
        )?;
        say!(
            "missed deadlines: {}; wake-up latency p50 {:.0} us, p99 {:.0} us, max {:.0} us; \
             period jitter p50 {:.0} us, p99 {:.0} us, max {:.0} us; longest cycle {:.0} us",
            summary.missed,
            lat.p50_us,
            lat.p99_us,
            lat.max_us,
            per.p50_us,
            per.p99_us,
            per.max_us,
            stats.work_ns_max as f64 / 1e3
        )?;
        if !legs.is_empty() {
            let lines: Vec<String> = legs
                .iter()
                .zip(&stats.stance)
                .map(|(name, s)| stance_text(name, s))
                .collect();
            say!("{}", lines.join("; "))?;
        }

        Ok(())
    })();
    if let Some(l) = log {
        let t_end = summary.cycles.saturating_mul(config.period_ns());
        let outcome = outcome(summary.fault.as_ref());
        finish_log(l, t_end, message.as_deref(), outcome, ctrl, stats, legs)?;
    }

    match (summary.fault, message) {
        (None, _) => Ok(printed?),
        (Some(Fault::Interrupted), Some(m)) => Err(anyhow::Error::new(Interrupted(m))),
        (Some(_), Some(m)) => Err(anyhow!(m)),
        (Some(_), None) => Err(anyhow!("the run stopped on a fault")),
    }
}

/// Writes the last event and the result metadata and closes the log
/// (`bench_host::finish_log`), then says what the log holds.
pub fn finish_log(
    log: BenchLog,
    t_end: u64,
    message: Option<&str>,
    outcome: &str,
    ctrl: &Controller<impl Pattern>,
    stats: &LoopStats,
    legs: &[String],
) -> Result<()> {
    let closed = bench_host::finish_log(log, t_end, message, outcome, ctrl, stats, legs)?;
    say!("{closed}")?;
    Ok(())
}
