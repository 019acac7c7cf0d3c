//! One controller run on the bench, logged, and its walk scored as the model scores a
//! rollout.

use std::collections::BTreeMap;
use std::path::Path;

use bench_io::controller::{Controller, CycleRecord, Fault, Pattern};
use bench_io::{EdgeReached, EdgeStop};
use gait::Costs;

use super::{Clocked, Note, Rig, TrialError};
use crate::text::{describe, end_text};
use crate::{BenchLog, LoopStats, drive, finish_log};

/// How far below 0 (or above a joint's bound) a measured angle may read before the trial
/// counts as infeasible (rad): a Dynamixel reads to 0.0015 rad and tracks a reference at 0
/// within a few mrad, so with the kinematic model's tolerance of 0 its noise alone made every
/// trial infeasible (no incumbent, no reevaluation). The kinetic model's stops allow the
/// same ([`dynamics::MAX_STOP_OVERTRAVEL`]). Commanded angles (hobby servos report none)
/// keep the model's tolerance.
pub const MEASURED_ANGLE_TOLERANCE_RAD: f64 = dynamics::MAX_STOP_OVERTRAVEL;

/// How a trial's walk is scored: the model's J2 weight, constraint tolerance and joint bounds.
#[derive(Debug, Clone, Copy)]
pub struct Scoring {
    /// J2's energy weight.
    pub energy_weight: f64,
    /// How far past a joint's bound an angle may go before it violates (rad).
    pub tolerance: f64,
    /// The joints' upper bounds, where the robot has them.
    pub joint_max: Option<gait::JointAngles>,
}

impl Scoring {
    /// The scoring of a gait of `settings` that `sim` simulates: its J2 weight, the model's
    /// constraint tolerance and the robot's joint bounds.
    pub fn of(settings: &gait::Settings, sim: &gait::Simulator) -> Self {
        Self {
            energy_weight: settings.energy_weight,
            tolerance: sim.constraint_tolerance(),
            joint_max: settings.robot.joint_max(),
        }
    }

    /// A reset's (its score is not used).
    pub const RESET: Self = Self {
        energy_weight: 0.0,
        tolerance: 0.0,
        joint_max: None,
    };
}

/// How a controller run on the bench went.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// What stopped it early, in words (`None`: it completed).
    pub fault: Option<String>,
    /// Whether Ctrl-C stopped it.
    pub interrupted: bool,
    /// The walk's costs (`None`: a fault, or no valid IR estimate).
    pub costs: Option<Costs>,
    /// Where the walk began (m, IR).
    pub x_start: Option<f64>,
    /// Where it ended (m, IR).
    pub x_end: Option<f64>,
    /// Where the walk stopped at the IR window's edge, if it did.
    pub edge: Option<EdgeReached>,
    /// Where the walk's speed would coast the carriage from its last cycle (m).
    pub coast_to: Option<f64>,
    /// The walk's cycles, as written to the device.
    pub records: Vec<CycleRecord>,
}

impl Outcome {
    /// A trial that could not start (`fault` says why).
    pub fn not_started(fault: String) -> Self {
        Self {
            fault: Some(fault),
            interrupted: false,
            costs: None,
            x_start: None,
            x_end: None,
            edge: None,
            coast_to: None,
            records: Vec::new(),
        }
    }
}

/// Runs one controller to its end on the device, logging to `log_path` (none: no log), and
/// scores its walk.
///
/// # Errors
/// The log could not be created or closed.
pub fn drive_scored<D: Clocked, P: Pattern>(
    device: &mut D,
    rig: &Rig,
    mut ctrl: Controller<P>,
    log_path: Option<&Path>,
    meta: BTreeMap<String, String>,
    scoring: Scoring,
    note: &mut dyn FnMut(Note),
) -> Result<Outcome, TrialError> {
    let log_error = |e: crate::LogError| TrialError::Log {
        path: log_path.map(Path::to_path_buf).unwrap_or_default(),
        message: e.to_string(),
    };
    let config = *ctrl.config();
    let capacity = (config.walk_cycles as usize + 4096).min(1 << 20);
    let mut log = match log_path {
        Some(path) => {
            Some(BenchLog::create(Some(path), None, meta, capacity, &[]).map_err(log_error)?)
        }
        None => None,
    };
    let mut records: Vec<CycleRecord> = Vec::with_capacity(config.walk_cycles as usize);
    let stats: LoopStats = {
        let mut time = D::time();
        drive(
            device,
            &mut time,
            &mut ctrl,
            &mut log,
            &rig.interrupts,
            &mut |r: &CycleRecord| {
                if r.cpg_rad.hip.is_finite() {
                    records.push(*r);
                }
            },
        )
    };
    if stats.release.is_some() {
        // A released leg is made safe by the next power-up's ramp from the safe pose.
        note(Note::JointsReleased);
    }
    let summary = ctrl.summary();
    let message = summary.fault.as_ref().map(|f| {
        let mut m = describe(f, &rig.device_name, &config, stats.device_error.as_deref());
        m.push_str(end_text(summary.end, stats.release));
        m
    });
    let outcome = match &summary.fault {
        None => "completed",
        Some(Fault::Interrupted) => "interrupted",
        Some(_) => "fault",
    };
    if let Some(l) = log {
        let t_end = summary.cycles.saturating_mul(config.period_ns());
        let closed = finish_log(l, t_end, message.as_deref(), outcome, &ctrl, &stats, &[])
            .map_err(log_error)?;
        note(Note::LogClosed {
            text: closed.to_string(),
        });
    }
    let window = config.median_window.max(2);
    let coast_to = match (records.last(), records.len().checked_sub(window)) {
        (Some(last), Some(i)) => records.get(i).map(|first| {
            let v = (last.x_body_m - first.x_body_m) / ((window - 1) as f64 * config.period_s);
            EdgeStop::of(&rig.calibration)
                .braked()
                .comes_to_rest_at(last.x_body_m, v)
        }),
        _ => None,
    }
    .filter(|x| x.is_finite());
    let costs = match (summary.fault, summary.x_walk_start) {
        (None, Some(x0)) => walk_costs(
            &records,
            x0,
            summary.x_end,
            summary.edge,
            config.walk_cycles,
            config.steps_per_cycle,
            scoring,
        ),
        _ => None,
    };
    Ok(Outcome {
        fault: match summary.fault {
            None => None,
            Some(_) => message,
        },
        interrupted: matches!(summary.fault, Some(Fault::Interrupted)),
        costs,
        x_start: summary.x_walk_start,
        x_end: summary.x_end,
        edge: summary.edge,
        coast_to,
        records,
    })
}

/// The walk's costs from its cycles' records: the IR body estimate relative to `x0`, the
/// angles measured where the servos report them (else the commanded ones), summed as the
/// model sums its samples ([`gait::CostLanes`]), each cycle counted for the
/// `steps_per_cycle` model steps it spans. A walk stopped at the window's `edge` counts the
/// cycles it did not get to at the position where it stopped. `None` when a cost is not
/// finite (no valid IR estimate).
pub fn walk_costs(
    records: &[CycleRecord],
    x0: f64,
    x_end: Option<f64>,
    edge: Option<EdgeReached>,
    walk_cycles: u64,
    steps_per_cycle: u32,
    scoring: Scoring,
) -> Option<Costs> {
    // Angles the servos measured (Dynamixel) sit a few mrad either side of a reference at 0:
    // scored on them, the constraints allow what the kinetic model allows its stops.
    let measured = records.iter().any(|r| r.measured_rad.hip.is_finite());
    let tolerance = if measured {
        scoring.tolerance.max(MEASURED_ANGLE_TOLERANCE_RAD)
    } else {
        scoring.tolerance
    };
    let mut sums = gait::CostLanes::new(0.0, tolerance).with_joint_max(scoring.joint_max);
    for r in records {
        let angle = |m: f64, c: f64| if m.is_finite() { m } else { c };
        sums.add(
            angle(r.measured_rad.hip, r.cmd_rad.hip),
            angle(r.measured_rad.knee, r.cmd_rad.knee),
            if r.x_body_m.is_finite() {
                r.x_body_m - x0
            } else {
                f64::NAN
            },
        );
    }
    let mut c = sums.costs(0, scoring.energy_weight);
    // Stopping at the edge is never worse than standing there: the gait would have walked on.
    if let (Some(edge), Some(last)) = (edge, records.last()) {
        let rest = walk_cycles.saturating_sub(edge.walk_cycles) as f64;
        let x = last.x_body_m - x0;
        if x.is_finite() {
            c.j1 -= rest * x;
            c.j2 -= rest * x;
        }
    }
    let per = f64::from(steps_per_cycle);
    c.j1 *= per;
    c.j2 *= per;
    c.energy *= per;
    c.violation *= per;
    c.distance = x_end.map_or(f64::NAN, |x| x - x0);
    let finite = [c.j1, c.j2, c.energy, c.violation, c.distance];
    finite.iter().all(|x| x.is_finite()).then_some(c)
}
