//! The columns of a rollout trace: their one definition, which the CSV, the in-memory
//! [`Trace`](crate::Trace), the MCAP rollout log and Python's `Trace` all use.
//!
//! A trace has the [`FLOAT_COLUMNS`], then [`STANCE`] (a boolean), then with the dynamic
//! model the [`DYNAMIC_COLUMNS`], then for a two-leg robot the [`SECOND_LEG_COLUMNS`]. `V2`/`V3` are the CPGs' outputs, `q2`/`q3` a second state
//! of each (`cpg::Oscillator::trace_state`).

use crate::walker::Sample;

/// A float column: its name (the CSV header's), its unit and how a sample gives it.
#[derive(Debug, Clone, Copy)]
pub struct Column {
    /// The name in the CSV header, the MCAP messages and Python.
    pub name: &'static str,
    /// Its unit (`s`, `rad`, `m`, `N`, …; empty for the neurons' states).
    pub unit: &'static str,
    /// Its value at a sample (`NaN` for a dynamic column of a kinematic sample).
    pub get: fn(&Sample) -> f64,
}

/// The float columns every trace has, in order.
pub const FLOAT_COLUMNS: [Column; 12] = [
    col("t", "s", |s| s.t),
    col("theta2", "rad", |s| s.angles.hip),
    col("theta3", "rad", |s| s.angles.knee),
    col("theta2_cmd", "rad", |s| s.commanded.hip),
    col("theta3_cmd", "rad", |s| s.commanded.knee),
    col("V2", "", |s| s.neurons.hip.v),
    col("q2", "", |s| s.neurons.hip.q),
    col("V3", "", |s| s.neurons.knee.v),
    col("q3", "", |s| s.neurons.knee.q),
    col("x_b", "m", |s| s.x_b),
    col("x_foot", "m", |s| s.foot.x),
    col("y_foot", "m", |s| s.foot.y),
];

/// The boolean column after the float ones: the foot is on the ground.
pub const STANCE: &str = "stance";

/// The dynamic model's columns, after [`STANCE`]: body and joint speeds, the foot's contact
/// forces and the servo torques.
pub const DYNAMIC_COLUMNS: [Column; 7] = [
    col("dx_b", "m/s", |s| dynamic(s, |d| d.dx_b)),
    col("dtheta2", "rad/s", |s| dynamic(s, |d| d.joint_speed.hip)),
    col("dtheta3", "rad/s", |s| dynamic(s, |d| d.joint_speed.knee)),
    col("f_normal", "N", |s| dynamic(s, |d| d.normal)),
    col("f_tangential", "N", |s| dynamic(s, |d| d.tangential)),
    col("tau2", "N·m", |s| dynamic(s, |d| d.torque.hip)),
    col("tau3", "N·m", |s| dynamic(s, |d| d.torque.knee)),
];

/// A two-leg robot's second leg's columns, after the others (the unprefixed ones are then the
/// first leg's; `x_b` is the carriage's): its angles, commands, neurons, foot and stance
/// (0 or 1).
pub const SECOND_LEG_COLUMNS: [Column; 11] = [
    col("leg2.theta2", "rad", |s| second(s, |l| l.angles.hip)),
    col("leg2.theta3", "rad", |s| second(s, |l| l.angles.knee)),
    col("leg2.theta2_cmd", "rad", |s| second(s, |l| l.commanded.hip)),
    col("leg2.theta3_cmd", "rad", |s| {
        second(s, |l| l.commanded.knee)
    }),
    col("leg2.V2", "", |s| second(s, |l| l.neurons.hip.v)),
    col("leg2.q2", "", |s| second(s, |l| l.neurons.hip.q)),
    col("leg2.V3", "", |s| second(s, |l| l.neurons.knee.v)),
    col("leg2.q3", "", |s| second(s, |l| l.neurons.knee.q)),
    col("leg2.x_foot", "m", |s| second(s, |l| l.foot.x)),
    col("leg2.y_foot", "m", |s| second(s, |l| l.foot.y)),
    col("leg2.stance", "", |s| {
        second(s, |l| if l.stance { 1.0 } else { 0.0 })
    }),
];

/// Every column name of a trace, in order: with `dynamic` the dynamic model's, with
/// `two_legs` the [`SECOND_LEG_COLUMNS`] after them.
///
/// ```
/// let names: Vec<_> = gait::columns::names_for(false, true).collect();
/// assert_eq!(names.last(), Some(&"leg2.stance"));
/// ```
pub fn names_for(dynamic: bool, two_legs: bool) -> impl Iterator<Item = &'static str> {
    let extra: &[Column] = if two_legs { &SECOND_LEG_COLUMNS } else { &[] };
    names(dynamic).chain(extra.iter().map(|c| c.name))
}

/// Every column name of a trace, in order: with `dynamic` the dynamic model's too.
///
/// ```
/// let names: Vec<_> = gait::columns::names(false).collect();
/// assert_eq!(names.join(","), gait::csv::HEADER);
/// assert_eq!(gait::columns::names(true).last(), Some("tau3"));
/// ```
pub fn names(dynamic: bool) -> impl Iterator<Item = &'static str> {
    let extra: &[Column] = if dynamic { &DYNAMIC_COLUMNS } else { &[] };
    FLOAT_COLUMNS
        .iter()
        .map(|c| c.name)
        .chain(core::iter::once(STANCE))
        .chain(extra.iter().map(|c| c.name))
}

const fn col(name: &'static str, unit: &'static str, get: fn(&Sample) -> f64) -> Column {
    Column { name, unit, get }
}

fn second(s: &Sample, f: fn(&crate::walker::LegSample) -> f64) -> f64 {
    s.second.as_ref().map_or(f64::NAN, f)
}

fn dynamic(s: &Sample, f: fn(&crate::walker::DynamicState) -> f64) -> f64 {
    s.dynamic.as_ref().map_or(f64::NAN, f)
}
