//! The one cycle loop every back-end uses ([`drive`]), and what it measured ([`LoopStats`]).
//!
//! One cycle per period `T`, on the absolute deadline `start + k·T` of its [`Pacer`]. A
//! cycle that wakes more than a period late counts the deadlines it missed and skips them
//! (the controller runs the CPGs through them) instead of catching up with a burst. Each
//! cycle: read the sensors, step the controller, do what it says (write the references, or
//! release the joints, or stop), and hand the cycle's record to the log (a `Copy` record into
//! a bounded channel allocated up front). Nothing in the cycle allocates or blocks but the
//! port's own I/O; a phase change or a fault is queued as a typed [`LogEvent`], which the
//! log's writer thread turns into text. A device error's message is kept (once) for the
//! report.

use std::sync::atomic::{AtomicU32, Ordering};

use bench_io::controller::{
    Action, Controller, CycleRecord, DeviceOp, Event, Fault, Inputs, Pattern, Phase, ReleaseReason,
};
use bench_io::{Bench, ErrorKind};

use crate::jitter::Histogram;
use crate::log::{BenchLog, LogEvent};
use crate::time::Pacer;

/// One leg's stance over the walk's cycles that were written (and logged).
#[derive(Debug, Default, Clone, Copy)]
pub struct StanceStats {
    /// Walk cycles counted.
    pub walk_cycles: u64,
    /// Of them, in stance.
    pub stance_cycles: u64,
    /// Flight-to-stance changes.
    pub touchdowns: u64,
    was_stance: bool,
}

impl StanceStats {
    /// Counts one walk cycle, in stance or not.
    pub fn add(&mut self, stance: bool) {
        self.walk_cycles += 1;
        self.stance_cycles += u64::from(stance);
        self.touchdowns += u64::from(stance && !self.was_stance && self.walk_cycles > 1);
        self.was_stance = stance;
    }
}

/// What the loop measured besides the controller's summary.
#[derive(Debug, Default)]
pub struct LoopStats {
    /// How late each cycle woke (ns).
    pub latencies: Histogram,
    /// How far each cycle's period was from the nominal one (ns).
    pub period_deviations: Histogram,
    /// The longest cycle's work (ns).
    pub work_ns_max: u64,
    /// The message of the device error that stopped the run.
    pub device_error: Option<String>,
    /// Why the joints were released, when the controller asked for it.
    pub release: Option<ReleaseReason>,
    /// Each leg's stance over the walk (the first leg's, then a second's).
    pub stance: [StanceStats; bench_io::MAX_LEGS],
}

/// Runs the controller on a device until it says stop: the one loop for every back-end.
/// `interrupts` counts Ctrl-C presses (the controller stops on the first and releases on the
/// second); `log`, when there is one, gets every event and every written cycle's record;
/// `on_record` sees every cycle's record that was written to the device (what the log gets).
pub fn drive<D: Bench, T: Pacer<D>, P: Pattern>(
    device: &mut D,
    pacer: &mut T,
    ctrl: &mut Controller<P>,
    log: &mut Option<BenchLog>,
    interrupts: &AtomicU32,
    on_record: &mut dyn FnMut(&CycleRecord),
) -> LoopStats {
    let mut stats = LoopStats::default();
    let period_ns = ctrl.config().period_ns();
    let Some(pose) = ctrl.power_up_legs(
        interrupts.load(Ordering::Relaxed),
        device.fresh_readings(),
        device.garbage(),
    ) else {
        return stats;
    };
    // Power-up: every leg starts from its safe pose with torque on.
    let mut last = match device
        .write_legs(pose)
        .and_then(|()| device.enable_torque())
    {
        Ok(()) => {
            if let Some(l) = log.as_mut() {
                l.event(0, LogEvent::Approach);
            }
            None
        }
        Err(e) => {
            stats.device_error = Some(e.to_string());
            Some(ctrl.device_failed(DeviceOp::Enabling, bench_io::Error::kind(&e)))
        }
    };
    let mut deadline = 0u64;
    let mut last_wake: Option<u64> = None;
    let mut work_ns = 0u64;
    while last.is_none() {
        pacer.sleep_until(deadline, device);
        let woke = pacer.now_ns();
        let late = woke.saturating_sub(deadline);
        let skipped = late / period_ns;
        deadline += skipped * period_ns;
        stats.latencies.record(late);
        if let Some(previous) = last_wake {
            stats
                .period_deviations
                .record(woke.saturating_sub(previous).abs_diff(period_ns));
        }
        last_wake = Some(woke);

        let mut read_error = None;
        let (sample, second) = match device.read_legs() {
            Ok(reading) => (Ok(reading.sample), reading.second),
            Err(e) => {
                let kind = bench_io::Error::kind(&e);
                if kind != ErrorKind::Timeout {
                    read_error = Some(e);
                }
                (Err(kind), None)
            }
        };
        let inputs = Inputs {
            t_ns: deadline,
            skipped,
            sample,
            fresh: device.fresh_readings(),
            garbage: device.garbage(),
            stop_requests: interrupts.load(Ordering::Relaxed),
        };
        let step = ctrl.step_legs(&inputs, second.as_ref());
        if matches!(ctrl.fault(), Some(Fault::Device { .. })) && stats.device_error.is_none() {
            stats.device_error = read_error.map(|e| e.to_string());
        }
        if let Some(event) = step.event {
            if let Event::Releasing(reason) = event {
                stats.release = Some(reason);
            }
            if let Some(l) = log.as_mut() {
                l.event(deadline, LogEvent::Controller(event));
            }
        }
        match step.references() {
            Some(refs) => match device.write_legs(refs) {
                Ok(()) => {
                    let mut record = step.record;
                    record.wake_latency_us = late as f64 / 1e3;
                    record.work_us = work_ns as f64 / 1e3;
                    if record.mode == Phase::Walk {
                        for ((_, part), counted) in record.legs().iter().zip(&mut stats.stance) {
                            counted.add(part.stance);
                        }
                    }
                    on_record(&record);
                    if let Some(l) = log.as_mut() {
                        l.sample(&record);
                    }
                }
                Err(e) => {
                    stats.device_error.get_or_insert_with(|| e.to_string());
                    last = Some(ctrl.device_failed(DeviceOp::Writing, bench_io::Error::kind(&e)));
                }
            },
            None => last = Some(step.action),
        }
        work_ns = pacer.now_ns().saturating_sub(woke);
        stats.work_ns_max = stats.work_ns_max.max(work_ns);
        deadline += period_ns;
    }
    if last == Some(Action::Release) {
        stats.release.get_or_insert(ReleaseReason::DeviceFault);
        ctrl.released(device.release().is_ok());
    }
    stats
}
