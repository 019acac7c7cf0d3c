//! What a bench run says: the text of each controller event ([`event_text`]), each fault
//! with what to do about it ([`describe`]), how the leg ended ([`end_text`]), and the run's
//! outcome ([`outcome`]). Printing them is the caller's.

use std::path::Path;

use bench_io::ErrorKind;
use bench_io::controller::{ControllerConfig, End, Event, Fault, ReleaseReason};

use crate::schema::level;

/// The log level and text of a controller event.
pub fn event_text(event: Event) -> (u8, &'static str) {
    match event {
        Event::Walk => (level::INFO, "walk: the CPGs drive the leg"),
        Event::WalkOver => (level::INFO, "safe: the walk is over"),
        Event::EdgeStop => (
            level::INFO,
            "safe: the walk stopped early, the body about to leave the IR's window",
        ),
        Event::Releasing(reason) => (level::WARNING, release_text(reason)),
    }
}

/// Why the joints are being released, as the log says it.
pub fn release_text(reason: ReleaseReason) -> &'static str {
    match reason {
        ReleaseReason::DeviceFault => "release: the device failed, so the joints are released",
        ReleaseReason::SafeTimeout => {
            "release: the safe pose was not reached in time, so the joints are released"
        }
        ReleaseReason::SecondStop => "release: a second Ctrl-C, so the joints are released",
    }
}

/// What a fault means and what to do about it, on `device` (a path, or `mock`), with the
/// device error's message when there was one.
pub fn describe(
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
pub fn end_text(end: End, release: Option<ReleaseReason>) -> &'static str {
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

/// The run's outcome as the log's result metadata names it: `completed`, `interrupted`, or
/// `fault`.
pub fn outcome(fault: Option<&Fault>) -> &'static str {
    match fault {
        None => "completed",
        Some(Fault::Interrupted) => "interrupted",
        Some(_) => "fault",
    }
}
