//! Where the carriage is between trials, and bringing it back to the start: the automatic
//! reset (scripted steps planned closed loop on the IR reading, `bench_io::reset`) or the
//! operator's.

use std::collections::BTreeMap;
use std::path::PathBuf;

use bench_io::controller::{Controller, ControllerConfig};
use bench_io::reset::{
    RESET_ATTEMPTS, Replay, ResetMove, ResetPlan, StepEffect, StepsMove, scripted_steps,
};
use bench_io::{EdgeStop, JointAngles};
use kinematics::LegGeometry;
use serde::{Deserialize, Serialize};

use super::health::healthy;
use super::score::{Scoring, drive_scored};
use super::{Clocked, Note, Rig, TrialError};

/// How the carriage is brought back to the start between trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResetMode {
    /// Scripted steps through the controller until the IR reading is back at the start.
    Auto,
    /// The operator moves the carriage back ([`Operator`]).
    Operator,
}

/// What the operator answers when asked to bring the carriage back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OperatorReply {
    /// "It is back": check again.
    Done,
    /// "Start from where it is": the start moves there.
    StartHere,
    /// No answer (end of input, Ctrl-C): the session stops.
    Stop,
}

/// Asks the operator to bring the carriage from `x_m` back within `tolerance_m` of `home_m`.
pub type Operator = dyn FnMut(f64, f64, f64) -> OperatorReply + Send;

/// The carriage between trials, as the checkpoint keeps it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Carriage {
    /// Where the carriage starts every trial (m, IR), once seen.
    pub home_x_m: Option<f64>,
    /// What the reset's backward steps did so far.
    pub step_effect: StepEffect,
    /// What the reset's forward steps did so far.
    pub forward_effect: StepEffect,
    /// Whether the carriage still has to be brought back before the next trial.
    pub reset_due: bool,
    /// Where the carriage was last seen (m, IR).
    pub last_x_m: Option<f64>,
    /// Where the last walk's speed would have coasted it (`EdgeStop::comes_to_rest_at`,
    /// braked; m), until the reset sees where it came to rest.
    pub walk_end_x_m: Option<f64>,
    /// What the carriage moved after the walks beyond that (m, the last few): the ramp to
    /// the safe pose's own push, which the edge stop allows for.
    pub drift_after_m: Vec<f64>,
}

impl Carriage {
    /// The mean push after the walk that earlier trials measured (m).
    pub fn drift_after(&self) -> f64 {
        let d = &self.drift_after_m;
        d.iter().sum::<f64>() / d.len().max(1) as f64
    }
}

/// What a reset needs besides the device.
pub struct ResetContext<'a> {
    /// The trials' controller configuration (its rate and steps per cycle).
    pub config: &'a ControllerConfig,
    /// The leg's geometry, for the scripted steps.
    pub leg: &'a LegGeometry,
    /// How close to home is home (m).
    pub tolerance_m: f64,
    /// Automatic or by the operator.
    pub mode: ResetMode,
    /// The log of reset `attempt` after trial `index`.
    pub log_path: &'a dyn Fn(u64, u32) -> PathBuf,
    /// The logs' metadata besides the reset's own.
    pub meta: &'a BTreeMap<String, String>,
    /// The trial the reset follows.
    pub after_trial: u64,
}

/// Brings the carriage back within the tolerance of home.
///
/// # Errors
/// Ctrl-C, a failed health check, a reset that cannot plan or runs out of attempts, no
/// operator for the operator reset, a log that cannot be written.
pub fn reset<D: Clocked>(
    device: &mut D,
    rig: &Rig,
    carriage: &mut Carriage,
    cx: &ResetContext,
    operator: Option<&mut Operator>,
    note: &mut dyn FnMut(Note),
) -> Result<(), TrialError> {
    let Some(home) = carriage.home_x_m else {
        return Ok(());
    };
    let tol = cx.tolerance_m;
    if cx.mode == ResetMode::Operator {
        let operator = operator.ok_or(TrialError::NoOperator)?;
        loop {
            let x = healthy(device, rig, note)?;
            if (x - home).abs() <= tol {
                return Ok(());
            }
            match operator(x, home, tol) {
                OperatorReply::Done => {}
                OperatorReply::StartHere => {
                    carriage.home_x_m = Some(x);
                    return Ok(());
                }
                OperatorReply::Stop => {
                    return Err(TrialError::Interrupted("at the reset".into()));
                }
            }
        }
    }
    let plan = ResetPlan::new(home, tol, &rig.calibration);
    let mut last_seen = carriage.last_x_m;
    // The last move, to book once its result is seen.
    let mut pending: Option<(f64, StepsMove)> = None;
    // The direction of this reset's last move (`true`: forwards).
    let mut last_move: Option<bool> = None;
    for attempt in 1..=RESET_ATTEMPTS {
        // The carriage at rest, read by the IR; out of its sight (a coast past the window's
        // edge) it is stepped blind towards home from where it was seen.
        let x = match healthy(device, rig, note) {
            Ok(x) => Some(x),
            Err(TrialError::Unhealthy { why, .. }) if why.is_ir() => {
                note(Note::ResetBlind { why });
                // Lost from sight by a move of this reset: beyond the window's edge on that
                // move's side (an overshoot past home leaves by the other edge than the one
                // it was last seen nearest).
                if let Some(forwards) = last_move {
                    let w = plan.window;
                    last_seen = Some(if forwards { w.max_x_m } else { w.min_x_m });
                }
                None
            }
            Err(e) => return Err(e),
        };
        if let Some(x) = x {
            if let Some(coast_to) = carriage.walk_end_x_m.take() {
                let drift = &mut carriage.drift_after_m;
                drift.push(x - coast_to);
                if drift.len() > StepEffect::KEEP {
                    drift.remove(0);
                }
            }
            if let Some((x0, done)) = pending.take() {
                let effect = if done.forwards {
                    &mut carriage.forward_effect
                } else {
                    &mut carriage.step_effect
                };
                effect.observe(done.units(), x - x0);
            }
            last_seen = Some(x);
            carriage.last_x_m = Some(x);
        }
        pending = None;
        let step = match plan.next(
            x,
            last_seen,
            &carriage.step_effect,
            &carriage.forward_effect,
        ) {
            Ok(ResetMove::Home) => return Ok(()),
            Ok(ResetMove::Steps(step)) => step,
            Err(e) => return Err(TrialError::ResetPlan(e)),
        };
        let refs = scripted_steps(cx.leg, step, rig.rate_hz);
        let cycles = refs.len();
        step_session(device, rig, cx, refs, x, step, attempt, note)?;
        last_move = Some(step.forwards);
        if let Some(x) = x {
            pending = Some((x, step));
        }
        note(Note::ResetStep {
            attempt,
            units: step.units(),
            forwards: step.forwards,
            cycles,
            from_m: x,
            home_m: home,
        });
    }
    let x = healthy(device, rig, note)?;
    if (x - home).abs() <= tol {
        return Ok(());
    }
    Err(TrialError::ResetFailed {
        attempts: RESET_ATTEMPTS,
        x_m: x,
        home_m: home,
        tolerance_m: tol,
    })
}

/// One reset move: `refs` played through the controller (ramp in, the references, ramp
/// out), logged as reset `attempt`; its walk stops early where the carriage, starting at `x`
/// (`None`: out of the IR's sight, a blind step, where the IR's range is no fault), is about
/// to leave the IR's window.
#[allow(clippy::too_many_arguments)]
fn step_session<D: Clocked>(
    device: &mut D,
    rig: &Rig,
    cx: &ResetContext,
    refs: Vec<JointAngles>,
    x: Option<f64>,
    step: StepsMove,
    attempt: u32,
    note: &mut dyn FnMut(Note),
) -> Result<(), TrialError> {
    let config = ControllerConfig {
        walk_cycles: refs.len() as u64,
        ..*cx.config
    };
    let replay = Replay::new(refs, cx.config.steps_per_cycle);
    let mut ctrl = Controller::new(rig.calibration, config, replay, cx.leg)
        .with_edge_stop(
            EdgeStop::of(&rig.calibration)
                .braked()
                .starting_at(x, step.forwards),
        )
        .with_approach_in_the_air()
        .with_brake()
        .with_lift_before_safe();
    if x.is_none() {
        ctrl = ctrl.without_ir_range_fault();
    }
    let mut meta = cx.meta.clone();
    meta.insert("reset_after_trial".into(), cx.after_trial.to_string());
    let log = (cx.log_path)(cx.after_trial, attempt);
    let out = drive_scored(device, rig, ctrl, Some(&log), meta, Scoring::RESET, note)?;
    if out.interrupted {
        return Err(TrialError::Interrupted(
            "during the reset; the leg was made safe".into(),
        ));
    }
    Ok(())
}
