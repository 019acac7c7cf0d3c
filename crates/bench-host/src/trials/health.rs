//! The health check before every trial: fresh readings, the IR in range, a foot sensor
//! valid, the servos' angles finite where reported, and the carriage at rest.

use std::sync::atomic::Ordering;

use bench_io::Calibration;

use super::{Clocked, Note, Rig, TrialError, wait};
use crate::trials::error::HealthError;

/// Readings of a health check, 20 ms apart: the IR position is their median.
pub const HEALTH_READINGS: usize = 25;
/// The longest wait for the carriage to come to rest before a health check fails (s).
pub const SETTLE_S: f64 = 10.0;
/// Health checks before a trial (a second apart) before the session stops.
pub const HEALTH_ATTEMPTS: u32 = 3;

/// [`HEALTH_READINGS`] readings over 0.5 s. Returns the body's position (m, the median of
/// the IR readings) or what failed.
///
/// # Errors
/// What the readings showed wrong.
pub fn health_check<D: Clocked>(device: &mut D, cal: &Calibration) -> Result<f64, HealthError> {
    let fresh_before = device.fresh_readings();
    let mut xs = Vec::with_capacity(HEALTH_READINGS);
    let mut last = String::from("no reading");
    let mut fsr_ok = false;
    for _ in 0..HEALTH_READINGS {
        wait(device, 0.02);
        match device.read_sample() {
            Ok(s) => {
                match s.proximity_m {
                    Ok(d) if d.is_finite() => xs.push(cal.rail.body_x_m(d)),
                    Ok(d) => last = format!("the IR distance is {d}"),
                    Err(e) => last = format!("the IR sensor: {e}"),
                }
                fsr_ok |= s.foot_force_n.iter().any(Result::is_ok);
                if let Some(a) = s.joint_angles
                    && !(a.hip.is_finite() && a.knee.is_finite())
                {
                    return Err(HealthError::Angles {
                        hip: a.hip,
                        knee: a.knee,
                    });
                }
            }
            Err(e) => last = format!("reading the sensors failed: {e}"),
        }
    }
    if device.fresh_readings() == fresh_before {
        return Err(HealthError::NoFreshData { last });
    }
    if !fsr_ok {
        return Err(HealthError::FootSensors);
    }
    if xs.len() < HEALTH_READINGS / 2 {
        return Err(HealthError::Ir {
            valid: xs.len(),
            of: HEALTH_READINGS,
            last,
        });
    }
    // At rest: the medians of the first and the second half within 1 cm (the readings span
    // 0.5 s, so a carriage coasting faster than about 4 cm/s is still moving).
    let median = |v: &mut [f64]| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let half = xs.len() / 2;
    let (early, late) = xs.split_at_mut(half);
    let moving = (median(early) - median(late)).abs() > 0.01;
    xs.sort_by(f64::total_cmp);
    let x_m = xs[xs.len() / 2];
    if moving {
        return Err(HealthError::Moving { x_m });
    }
    Ok(x_m)
}

/// [`health_check`] until it passes, [`HEALTH_ATTEMPTS`] times a second apart; a coasting
/// carriage is waited for (up to [`SETTLE_S`]), not a failure.
///
/// # Errors
/// [`TrialError::Interrupted`], or [`TrialError::Unhealthy`] with the last failure.
pub fn healthy<D: Clocked>(
    device: &mut D,
    rig: &Rig,
    note: &mut dyn FnMut(Note),
) -> Result<f64, TrialError> {
    let mut why = HealthError::NoFreshData {
        last: "no check ran".into(),
    };
    let interrupted = || rig.interrupts.load(Ordering::Relaxed) > 0;
    for attempt in 0..HEALTH_ATTEMPTS {
        if interrupted() {
            return Err(TrialError::Interrupted("before the trial".into()));
        }
        match health_check(device, &rig.calibration) {
            Ok(x) => return Ok(x),
            Err(e @ HealthError::Moving { .. }) => {
                let mut waited = 0.0;
                loop {
                    match health_check(device, &rig.calibration) {
                        Err(HealthError::Moving { .. }) => {}
                        Ok(x) => return Ok(x),
                        Err(_) => break,
                    }
                    waited += 0.5;
                    if waited >= SETTLE_S || interrupted() {
                        why = e;
                        break;
                    }
                }
            }
            Err(e) => {
                note(Note::HealthRetry {
                    attempt: attempt + 1,
                    why: e.clone(),
                });
                why = e;
                wait(device, 1.0);
            }
        }
    }
    Err(TrialError::Unhealthy {
        attempts: HEALTH_ATTEMPTS,
        why,
        device: rig.device_name.clone(),
    })
}
