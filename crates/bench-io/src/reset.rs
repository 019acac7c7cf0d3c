//! The automatic reset between trials on the rail: scripted steps played through the
//! controller ([`Replay`] of [`scripted_steps`]), planned closed loop on the IR reading
//! ([`ResetPlan`]) so that the carriage never leaves the sensor's window.
//!
//! One reset **attempt**: the carriage at rest, read by the IR; if it is within the tolerance
//! of home the reset is over, else [`ResetPlan::next`] chooses the direction (towards home:
//! backward steps when the body is ahead of home, forward steps after an overshoot) and the
//! size: the move that brings it home, but never more than the room between the carriage and
//! the window's edge on the far side of home divided by [`OVERSHOOT`] (so a step that does
//! half as much again as planned still ends inside the window), at most [`MAX_RESET_STEPS`]
//! steps and at least [`MIN_STROKE`] of one. How many steps a move takes comes from a straight
//! line through what this run's steps did ([`StepEffect`]: the ramps in and out drift the
//! carriage too). The carriage then comes to rest and is read again: the next attempt. At most
//! [`RESET_ATTEMPTS`] attempts; where the carriage is out of the IR's sight (a coast past the
//! edge) one whole step is played blind towards home from where it was last seen.

use std::vec::Vec;

use cpg::Senses;
use joints::JointAngles;
use kinematics::LegGeometry;
use serde::{Deserialize, Serialize};

use crate::calibration::Calibration;
use crate::controller::Pattern;
use crate::legs::Legs;
use crate::window::{EdgeStop, IrWindow};

/// Reset attempts (each a session of steps and a look at where they went) before an
/// automatic reset gives up.
pub const RESET_ATTEMPTS: u32 = 15;
/// The most steps in one reset session.
pub const MAX_RESET_STEPS: usize = 3;
/// The shortest stroke of a reset step (a fraction of the full stroke).
pub const MIN_STROKE: f64 = 0.15;
/// What a backward step moves the carriage before one has been measured (m): the stroke on
/// the paper's leg, 8.5 cm; the foot stays planted after the stroke, so the carriage does not
/// coast on.
pub const STEP_BACK_GUESS_M: f64 = -0.085;
/// How much further than planned a move is assumed to go at worst: a move is at most the room
/// to the window's edge over this.
pub const OVERSHOOT: f64 = 1.5;
/// The least room the window must leave ahead of home for a trial's walk (m).
pub const MIN_WALK_ROOM_M: f64 = 0.10;

/// What a kind of reset move (`u` steps) moved the carriage, the last [`StepEffect::KEEP`]
/// times: `moved ≈ c0 + c1 u`, where `c0` is the ramps' own drift.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StepEffect {
    seen: Vec<[f64; 2]>,
}

impl StepEffect {
    /// Observations kept.
    pub const KEEP: usize = 8;

    /// Books that `units` steps moved the carriage by `moved` (m; a non-finite move is left
    /// out).
    pub fn observe(&mut self, units: f64, moved: f64) {
        if units.is_finite() && moved.is_finite() {
            self.seen.push([units, moved]);
            if self.seen.len() > Self::KEEP {
                self.seen.remove(0);
            }
        }
    }

    /// The observations kept, oldest first (`[units, moved]`).
    pub fn seen(&self) -> &[[f64; 2]] {
        &self.seen
    }

    /// The `(c0, c1)` of the line through what was seen: least squares when the units
    /// differ, else through the origin; `guess` per unit before anything was seen.
    pub fn line(&self, guess: f64) -> (f64, f64) {
        let n = self.seen.len() as f64;
        if self.seen.is_empty() {
            return (0.0, guess);
        }
        let (su, sm) = self
            .seen
            .iter()
            .fold((0.0, 0.0), |(a, b), [u, m]| (a + u, b + m));
        let (mu, mm) = (su / n, sm / n);
        let suu: f64 = self.seen.iter().map(|[u, _]| (u - mu) * (u - mu)).sum();
        if suu > 1e-9 {
            let sum: f64 = self.seen.iter().map(|[u, m]| (u - mu) * (m - mm)).sum();
            let c1 = sum / suu;
            return (mm - c1 * mu, c1);
        }
        (0.0, if mu > 0.0 { mm / mu } else { guess })
    }

    /// The units that move the carriage by `wanted` (m), within `[lo, hi]`; the guess's line
    /// when the fitted one slopes the wrong way (or is not finite).
    pub fn units_for(&self, wanted: f64, guess: f64, lo: f64, hi: f64) -> f64 {
        let (mut c0, mut c1) = self.line(guess);
        if !(c1 * guess > 0.0 && c0.is_finite()) {
            (c0, c1) = (0.0, guess);
        }
        let units = (wanted - c0) / c1;
        if units.is_finite() {
            units.clamp(lo, hi)
        } else {
            lo
        }
    }
}

/// One reset session's steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepsMove {
    /// Forward steps (after an overshoot), else backward.
    pub forwards: bool,
    /// How many steps.
    pub count: usize,
    /// Each stroke's fraction of the full one (below 1 only for a single step).
    pub fraction: f64,
    /// Played without a reading: the carriage is out of the IR's sight.
    pub blind: bool,
    /// The move planned (m, signed; NaN when blind).
    pub planned_m: f64,
}

impl StepsMove {
    /// The steps in units of whole steps (`count · fraction`), as [`StepEffect`] books them.
    pub fn units(&self) -> f64 {
        self.count as f64 * self.fraction
    }
}

/// What to do next at a reset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResetMove {
    /// The carriage is within the tolerance of home.
    Home,
    /// Play these steps, then look again.
    Steps(StepsMove),
}

/// Why a reset cannot be planned, or a run cannot start.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ResetError {
    /// The carriage has not been seen by the IR at all.
    #[error(
        "the IR sensor has not seen the carriage, so the reset does not know which way home is"
    )]
    NeverSeen,
    /// The start is not inside the window's usable part.
    #[error(
        "the carriage starts at {home_m:.3} m, outside the IR window's usable part \
         {lo_m:.3}…{hi_m:.3} m (the sensor's range less {margin_m} m at each end): move the \
         carriage, or the sensor (rail.ir_sensor_x_m in the calibration)"
    )]
    StartOutside {
        /// The start (m).
        home_m: f64,
        /// The usable part's low end (m).
        lo_m: f64,
        /// The usable part's high end (m).
        hi_m: f64,
        /// The margin at each end (m).
        margin_m: f64,
    },
    /// The window leaves too little room ahead of the start for a walk.
    #[error(
        "the IR window leaves {room_m:.3} m ahead of the start at {home_m:.3} m (up to \
         {hi_m:.3} m), less than the {min_m} m a trial needs: move the carriage back, or the \
         sensor further away (rail.ir_sensor_x_m in the calibration)"
    )]
    TooLittleRoom {
        /// The start (m).
        home_m: f64,
        /// The room (m).
        room_m: f64,
        /// The usable part's high end (m).
        hi_m: f64,
        /// The least room ([`MIN_WALK_ROOM_M`]).
        min_m: f64,
    },
}

/// The reset's plan: home, its tolerance and the window the carriage must stay in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetPlan {
    /// Where every trial starts (m, the IR body estimate).
    pub home_m: f64,
    /// How close to home is home (m).
    pub tolerance_m: f64,
    /// The IR's window.
    pub window: IrWindow,
    /// How far inside the window's edges the carriage is kept (m).
    pub margin_m: f64,
}

impl ResetPlan {
    /// The plan for a run starting at `home_m` on this calibration's window, kept
    /// [`EdgeStop::MARGIN_M`] inside its edges.
    pub fn new(home_m: f64, tolerance_m: f64, calibration: &Calibration) -> Self {
        Self {
            home_m,
            tolerance_m,
            window: IrWindow::of(calibration),
            margin_m: EdgeStop::MARGIN_M,
        }
    }

    /// Whether trials can start from home: inside the window's usable part, with at least
    /// [`MIN_WALK_ROOM_M`] ahead.
    pub fn check_home(&self) -> Result<(), ResetError> {
        let (lo, hi) = self.window.inner(self.margin_m);
        if !self.window.holds(self.home_m, self.margin_m) {
            return Err(ResetError::StartOutside {
                home_m: self.home_m,
                lo_m: lo,
                hi_m: hi,
                margin_m: self.margin_m,
            });
        }
        let room = hi - self.home_m;
        if room < MIN_WALK_ROOM_M {
            return Err(ResetError::TooLittleRoom {
                home_m: self.home_m,
                room_m: room,
                hi_m: hi,
                min_m: MIN_WALK_ROOM_M,
            });
        }
        Ok(())
    }

    /// The next move: `x_m` is the carriage at rest by the IR (`None`: out of its sight),
    /// `last_seen_m` where it was last seen; `back` and `forward` what this run's backward
    /// and forward steps did.
    pub fn next(
        &self,
        x_m: Option<f64>,
        last_seen_m: Option<f64>,
        back: &StepEffect,
        forward: &StepEffect,
    ) -> Result<ResetMove, ResetError> {
        let Some(x) = x_m.filter(|x| x.is_finite()) else {
            // Out of sight: one whole step towards home from where it was last seen.
            let last = last_seen_m
                .filter(|x| x.is_finite())
                .ok_or(ResetError::NeverSeen)?;
            return Ok(ResetMove::Steps(StepsMove {
                forwards: last < self.home_m,
                count: 1,
                fraction: 1.0,
                blind: true,
                planned_m: f64::NAN,
            }));
        };
        let error = x - self.home_m;
        if error.abs() <= self.tolerance_m {
            return Ok(ResetMove::Home);
        }
        let forwards = error < 0.0;
        let (lo, hi) = self.window.inner(self.margin_m);
        // The room to the edge beyond home, in the direction of the move.
        let room = if forwards { hi - x } else { x - lo };
        let size = error.abs().min(room.max(0.0) / OVERSHOOT);
        let (effect, guess, wanted) = if forwards {
            (forward, -STEP_BACK_GUESS_M, size)
        } else {
            (back, STEP_BACK_GUESS_M, -size)
        };
        let units = effect.units_for(wanted, guess, MIN_STROKE, MAX_RESET_STEPS as f64);
        let (count, fraction) = if units < 1.0 {
            (1, units)
        } else {
            (libm::round(units) as usize, 1.0)
        };
        Ok(ResetMove::Steps(StepsMove {
            forwards,
            count,
            fraction,
            blind: false,
            planned_m: wanted,
        }))
    }
}

/// Cycles of one scripted step at `rate_hz`: touch down, stroke (twice as long), hold planted,
/// lift, swing back in the air (twice as long): 0.25 s each quarter, 1.75 s in all.
pub fn step_cycles(rate_hz: f64) -> usize {
    let quarter = libm::ceil(0.25 * rate_hz);
    let quarter = if quarter.is_finite() && quarter >= 2.0 {
        quarter.min(1e6) as usize
    } else {
        2
    };
    7 * quarter
}

/// `steps` backward (or, [`StepsMove::forwards`], forward) steps of the leg `leg`, one
/// reference a cycle at `rate_hz`, each stroke `fraction` of the full one. A backward step
/// touches the foot down behind the hip (the thigh vertical, the knee bent so the foot just
/// reaches the ground) and sweeps it forward on the ground towards ahead of the hip (the hip
/// to `0.9 acos((h − l2)/l1)`, the knee keeping the foot on the ground): with the foot fixed
/// the hip, and so the carriage, moves back by the stroke (about 8.5 cm on the paper's leg).
/// The foot then stays planted for a quarter (its friction stops the carriage's coast), lifts
/// in place and swings back in the air, slowly, to where the step began. A forward step is the
/// mirror: touch down ahead, sweep back on the ground, plant, lift, swing forward in the air.
/// Every contact angle is 0.9 of the exact one, so the foot presses a few millimetres into
/// the ground.
pub fn scripted_steps(leg: &LegGeometry, step: StepsMove, rate_hz: f64) -> Vec<JointAngles> {
    let (l1, l2, h) = (leg.l1, leg.l2, leg.hip_height);
    let acos = |c: f64| libm::acos(c.clamp(-1.0, 1.0));
    let ahead = 0.9 * acos((h - l2) / l1);
    // The knee that keeps the foot on the ground at hip angle `hip`.
    let knee_on_ground = |hip: f64| hip + 0.9 * acos((h - l1 * libm::cos(hip)) / l2);
    let lifted = 1.2_f64.max(knee_on_ground(ahead) + 0.5);
    let n = step_cycles(rate_hz) / 7;
    let lerp = |a: JointAngles, b: JointAngles, i: usize, m: usize| {
        let t = (i + 1) as f64 / m as f64;
        JointAngles::new(a.hip + (b.hip - a.hip) * t, a.knee + (b.knee - a.knee) * t)
    };
    // The stroke's ends: backward from the thigh vertical towards ahead, forward from ahead
    // back towards vertical.
    let reach = ahead * step.fraction.clamp(0.0, 1.0);
    let (from, to) = if step.forwards {
        (ahead, ahead - reach)
    } else {
        (0.0, reach)
    };
    let up = JointAngles::new(from, lifted);
    let down = JointAngles::new(from, knee_on_ground(from));
    let end = JointAngles::new(to, knee_on_ground(to));
    let end_up = JointAngles::new(to, lifted);
    let count = step.count.min(MAX_RESET_STEPS);
    let mut refs = Vec::with_capacity(count * 7 * n);
    for _ in 0..count {
        refs.extend((0..n).map(|i| lerp(up, down, i, n)));
        refs.extend((0..2 * n).map(|i| {
            let hip = from + (to - from) * (i + 1) as f64 / (2 * n) as f64;
            JointAngles::new(hip, knee_on_ground(hip))
        }));
        refs.extend((0..n).map(|_| end));
        refs.extend((0..n).map(|i| lerp(end, end_up, i, n)));
        refs.extend((0..2 * n).map(|i| lerp(end_up, up, i, 2 * n)));
    }
    refs
}

/// References played back one per control cycle (`steps_per_ref` CPG steps each): the
/// reset's scripted steps as the controller's walk [`Pattern`].
#[derive(Debug, Clone)]
pub struct Replay {
    refs: Vec<JointAngles>,
    steps_per_ref: u64,
    step: u64,
}

impl Replay {
    /// `refs`, one a control cycle of `steps_per_ref` CPG steps.
    pub fn new(refs: Vec<JointAngles>, steps_per_ref: u32) -> Self {
        Self {
            refs,
            steps_per_ref: u64::from(steps_per_ref.max(1)),
            step: 0,
        }
    }

    /// The references' count (the walk's cycles).
    pub fn len(&self) -> usize {
        self.refs.len()
    }

    /// Whether there is nothing to play.
    pub fn is_empty(&self) -> bool {
        self.refs.is_empty()
    }
}

impl Pattern for Replay {
    fn output(&self) -> Legs<JointAngles> {
        let i = usize::try_from(self.step / self.steps_per_ref).unwrap_or(usize::MAX);
        let last = self.refs.len().saturating_sub(1);
        Legs::one(
            self.refs
                .get(i.min(last))
                .copied()
                .unwrap_or(JointAngles::new(f64::NAN, f64::NAN)),
        )
    }

    fn has_feedback(&self) -> bool {
        false
    }

    fn step(&mut self) {
        self.step = self.step.saturating_add(1);
    }

    fn step_fed(&mut self, _senses: &Legs<Senses<f64>>) {
        self.step();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> ResetPlan {
        ResetPlan::new(0.005, 0.05, &Calibration::default())
    }

    fn steps(m: ResetMove) -> StepsMove {
        match m {
            ResetMove::Steps(s) => s,
            ResetMove::Home => panic!("planned no steps"),
        }
    }

    #[test]
    fn home_within_the_tolerance_needs_nothing() {
        let none = StepEffect::default();
        assert_eq!(
            plan().next(Some(0.04), None, &none, &none),
            Ok(ResetMove::Home)
        );
    }

    #[test]
    fn the_direction_is_towards_home_and_the_move_keeps_inside_the_window() {
        let none = StepEffect::default();
        let p = plan();
        let (lo, _) = p.window.inner(p.margin_m);
        // Far ahead: backward, at most the room behind over the overshoot.
        let s = steps(p.next(Some(0.5), None, &none, &none).unwrap());
        assert!(!s.forwards && !s.blind);
        assert!(s.planned_m < 0.0);
        assert!(0.5 + OVERSHOOT * s.planned_m >= lo - 1e-12, "{s:?}");
        // Just ahead of the tolerance: a fraction of a step, the room behind home small.
        let s = steps(p.next(Some(0.08), None, &none, &none).unwrap());
        assert_eq!(s.count, 1);
        assert!(s.fraction < 1.0, "{s:?}");
        assert!(0.08 + OVERSHOOT * s.planned_m >= lo - 1e-12, "{s:?}");
        // Behind home: forward.
        let s = steps(p.next(Some(-0.049), None, &none, &none).unwrap());
        assert!(s.forwards);
    }

    #[test]
    fn a_learnt_effect_sizes_the_steps() {
        let mut back = StepEffect::default();
        // Each backward step moved the carriage 0.2 m back.
        back.observe(1.0, -0.2);
        back.observe(2.0, -0.4);
        let none = StepEffect::default();
        let s = steps(plan().next(Some(0.405), None, &back, &none).unwrap());
        // 0.4 m wanted, but the room behind (0.455 m) over 1.5 allows 0.303 m: 1.5 steps,
        // rounded to 2.
        assert!((s.planned_m + 0.455 / OVERSHOOT).abs() < 1e-9, "{s:?}");
        assert_eq!((s.count, s.fraction), (2, 1.0));
    }

    #[test]
    fn out_of_sight_it_steps_blind_towards_home_or_gives_up() {
        let none = StepEffect::default();
        let s = steps(plan().next(None, Some(0.58), &none, &none).unwrap());
        assert!(s.blind && !s.forwards);
        assert_eq!((s.count, s.fraction), (1, 1.0));
        let s = steps(plan().next(None, Some(-0.09), &none, &none).unwrap());
        assert!(s.blind && s.forwards);
        assert_eq!(
            plan().next(None, None, &none, &none),
            Err(ResetError::NeverSeen)
        );
    }

    #[test]
    fn a_start_outside_the_window_or_without_room_is_refused() {
        let cal = Calibration::default();
        assert!(ResetPlan::new(0.005, 0.05, &cal).check_home().is_ok());
        assert!(matches!(
            ResetPlan::new(-0.08, 0.05, &cal).check_home(),
            Err(ResetError::StartOutside { .. })
        ));
        assert!(matches!(
            ResetPlan::new(0.48, 0.05, &cal).check_home(),
            Err(ResetError::TooLittleRoom { .. })
        ));
    }

    #[test]
    fn a_step_strokes_on_the_ground_and_swings_back_in_the_air() {
        let leg = LegGeometry::default();
        let (l1, l2, h) = (leg.l1, leg.l2, leg.hip_height);
        // The foot's depth below the hip (the knee angle is the shank's from vertical).
        let depth = |a: JointAngles| l1 * libm::cos(a.hip) + l2 * libm::cos(a.knee - a.hip);
        for forwards in [false, true] {
            let step = StepsMove {
                forwards,
                count: 2,
                fraction: 1.0,
                blind: false,
                planned_m: if forwards { 0.3 } else { -0.3 },
            };
            let refs = scripted_steps(&leg, step, 100.0);
            assert_eq!(refs.len(), 2 * step_cycles(100.0));
            let q = step_cycles(100.0) / 7;
            // Each step begins and ends lifted, at the same pose (a step repeats).
            assert!(depth(refs[0]) < h && depth(refs[7 * q - 1]) < h);
            assert_eq!(refs[7 * q - 1], refs[14 * q - 1]);
            // The stroke: the foot on the ground, the hip moving one way only: forward
            // (the carriage back) for a backward step, backward for a forward one.
            let stroke = &refs[q..3 * q];
            assert!(stroke.iter().all(|a| depth(*a) >= h), "{forwards}");
            let sign = if forwards { -1.0 } else { 1.0 };
            assert!(
                stroke
                    .windows(2)
                    .all(|w| sign * (w[1].hip - w[0].hip) > 0.0)
            );
            // Planted, then lifted in place: the hip held.
            assert!(refs[3 * q..4 * q].iter().all(|a| *a == refs[3 * q]));
            assert!(refs[4 * q..5 * q].iter().all(|a| a.hip == refs[3 * q].hip));
            // The swing back: in the air throughout.
            assert!(
                refs[5 * q..7 * q].iter().all(|a| depth(*a) < h),
                "{forwards}"
            );
        }
    }
}
