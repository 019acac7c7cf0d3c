//! What `cpgwalk run` says: the message for each fault and each way the leg ended, the log's
//! text events, the figures printed at the end (for two legs, each leg's stance and
//! touchdowns over the walk), and the log's last event and result metadata.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Result, anyhow};
use bench_io::ErrorKind;
use bench_io::Protocol;
use bench_io::controller::{
    Controller, ControllerConfig, End, Event, Fault, Pattern, ReleaseReason,
};

use crate::args::RunArgs;
use crate::bench_log::{BenchLog, level};
use crate::failure::Interrupted;
use crate::output::say;
use crate::run::{LoopStats, StanceStats};

/// The log level and text of a controller event.
pub fn event_text(event: Event) -> (u8, &'static str) {
    match event {
        Event::Walk => (level::INFO, "walk: the CPGs drive the leg"),
        Event::WalkOver => (level::INFO, "safe: the walk is over"),
        Event::EdgeStop => (
            level::INFO,
            "safe: the walk stopped early, the body about to leave the IR's window",
        ),
        Event::Releasing(ReleaseReason::DeviceFault) => (
            level::WARNING,
            "release: the device failed, so the joints are released",
        ),
        Event::Releasing(ReleaseReason::SafeTimeout) => (
            level::WARNING,
            "release: the safe pose was not reached in time, so the joints are released",
        ),
        Event::Releasing(ReleaseReason::SecondStop) => (
            level::WARNING,
            "release: a second Ctrl-C, so the joints are released",
        ),
    }
}

/// What a fault means and what to do about it, on `device` (a path, or `mock`).
pub(crate) fn describe(
    fault: &Fault,
    device: &str,
    config: &ControllerConfig,
    error: Option<&str>,
) -> String {
    match fault {
        Fault::Interrupted => "interrupted (Ctrl-C)".into(),
        Fault::Device { op, kind } => {
            let vanished = device != "mock" && !Path::new(device).exists();
            let mut msg = format!(
                "serial error while {} the device ({kind}): {}",
                op.as_str(),
                error.unwrap_or("no message")
            );
            if vanished || *kind == ErrorKind::Disconnected {
                msg.push_str(&format!(
                    "; the device {device} has gone (unplugged, powered off or the emulator \
                     exited): reconnect it and run again"
                ));
            }
            msg
        }
        Fault::Watchdog { periods } => format!(
            "watchdog: no fresh sensor data for {periods} periods ({:.0} ms): the device \
             stopped answering; check its power and the cable, then run again",
            config.watchdog_periods as f64 * config.period_s * 1e3
        ),
        Fault::OutOfRange { periods, error } => format!(
            "the IR sensor has read out of range for {periods} periods ({error}): the body is \
             outside the sensor's 10-80 cm or the sensor is unplugged; check the wiring and \
             rail.ir_sensor_x_m"
        ),
        Fault::Stuck { counts, cycles } => format!(
            "the IR reading has been stuck at {counts} counts for {:.2} s: the sensor or its \
             wire has failed; check A0's wiring (or raise --stuck-after)",
            *cycles as f64 * config.period_s
        ),
        Fault::Garbage { count } => format!(
            "the device sent {count} bytes in one second that break the protocol: check the \
             baud rate in the calibration and the cable"
        ),
    }
}

/// How the leg ended, as the end of the fault message.
pub(crate) fn end_text(end: End, release: Option<ReleaseReason>) -> &'static str {
    match (end, release) {
        (End::SafePose, _) => "; the safe pose was commanded",
        (End::Released, Some(ReleaseReason::SecondStop)) => {
            "; the joints were released (a second Ctrl-C ended the ramp to the safe pose)"
        }
        (End::Released, Some(ReleaseReason::SafeTimeout)) => {
            "; the joints were released (the ramp did not reach the safe pose in time)"
        }
        (End::Released, _) => "; the joints were released (the safe pose could not be commanded)",
        (End::Unreachable, _) => {
            "; the device could not be reached to move the leg to the safe pose or release it"
        }
        (End::NothingMoved, _) => " before anything moved",
        (End::Running, _) => "",
    }
}

/// A leg's stance over the walk, in a phrase: "front leg: stance 52 % of the walk, 9
/// touchdowns".
fn stance_text(name: &str, s: &StanceStats) -> String {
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
        let outcome = match &summary.fault {
            None => "completed",
            Some(Fault::Interrupted) => "interrupted",
            Some(_) => "fault",
        };
        finish_log(l, t_end, message.as_deref(), outcome, ctrl, stats, legs)?;
    }

    match (summary.fault, message) {
        (None, _) => Ok(printed?),
        (Some(Fault::Interrupted), Some(m)) => Err(anyhow::Error::new(Interrupted(m))),
        (Some(_), Some(m)) => Err(anyhow!(m)),
        (Some(_), None) => Err(anyhow!("the run stopped on a fault")),
    }
}

/// Writes the last event and the result metadata (for two legs, `legs`, each leg's stance
/// too), and closes the log.
pub fn finish_log(
    mut log: BenchLog,
    t_end: u64,
    message: Option<&str>,
    outcome: &str,
    ctrl: &Controller<impl Pattern>,
    stats: &LoopStats,
    legs: &[String],
) -> Result<()> {
    let summary = ctrl.summary();
    let lat = stats.latencies.jitter();
    let per = stats.period_deviations.jitter();
    let fmt_x = |x: Option<f64>| x.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    match message {
        Some(m) => log.event(t_end, level::ERROR, m),
        None if legs.is_empty() => log.event(
            t_end,
            level::INFO,
            "done: the walk is over, the leg is at the safe pose",
        ),
        None => log.event(
            t_end,
            level::INFO,
            "done: the walk is over, the legs are at their safe poses",
        ),
    }
    let mut result = BTreeMap::new();
    result.insert("outcome".to_string(), outcome.to_string());
    result.insert("message".into(), message.unwrap_or_default().to_string());
    result.insert("cycles".into(), summary.cycles.to_string());
    result.insert("walk_cycles".into(), summary.walk_cycles.to_string());
    result.insert("missed_deadlines".into(), summary.missed.to_string());
    result.insert("latency_p50_us".into(), format!("{:.1}", lat.p50_us));
    result.insert("latency_p99_us".into(), format!("{:.1}", lat.p99_us));
    result.insert("latency_max_us".into(), format!("{:.1}", lat.max_us));
    result.insert("period_jitter_p50_us".into(), format!("{:.1}", per.p50_us));
    result.insert("period_jitter_p99_us".into(), format!("{:.1}", per.p99_us));
    result.insert("period_jitter_max_us".into(), format!("{:.1}", per.max_us));
    result.insert("x_walk_start_m".into(), fmt_x(summary.x_walk_start));
    result.insert("x_end_m".into(), fmt_x(summary.x_end));
    for (name, s) in legs.iter().zip(&stats.stance) {
        result.insert(format!("{name}_stance_cycles"), s.stance_cycles.to_string());
        result.insert(format!("{name}_touchdowns"), s.touchdowns.to_string());
    }
    let dropped = log.dropped();
    let has_file = log.has_file();
    let counts = log.finish(result)?;
    say!(
        "{}: {} samples, {} events{}",
        if has_file { "log" } else { "live view" },
        counts.samples,
        counts.events,
        if dropped > 0 {
            format!(", {dropped} samples dropped (the writer fell behind)")
        } else {
            String::new()
        }
    )?;
    Ok(())
}
