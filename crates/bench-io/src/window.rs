//! The IR sensor's window on the rail, and the trial's stop before its edge.
//!
//! The Sharp sensor sees the body only between its curve's `min_cm` and `max_cm`
//! ([`SharpCurve`](crate::SharpCurve)); on the rail ([`RailCalibration`](crate::RailCalibration))
//! that is the stretch of body positions [`IrWindow`]. A trial whose body estimate left it
//! would fault (the IR out of range) and the reset after it would be blind; so a trial stops
//! its walk early, and is scored, when the body is about to leave the window ([`EdgeStop`],
//! [`Controller::with_edge_stop`](crate::controller::Controller::with_edge_stop)).

use crate::calibration::Calibration;

/// The body positions (m, the model's `x`) the IR sensor can see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrWindow {
    /// The lowest (the sensor's farthest distance, `max_cm`).
    pub min_x_m: f64,
    /// The highest (the sensor's nearest distance, `min_cm`).
    pub max_x_m: f64,
}

impl IrWindow {
    /// The window of this calibration's sensor curve and rail: with the defaults (the sensor at
    /// 0.70 m, 10–80 cm) `x_b` from −0.10 m to +0.60 m.
    pub fn of(calibration: &Calibration) -> Self {
        let rail = calibration.rail;
        let curve = calibration.proximity;
        Self {
            min_x_m: rail.body_x_m(curve.max_cm / 100.0),
            max_x_m: rail.body_x_m(curve.min_cm / 100.0),
        }
    }

    /// The window `margin_m` in from both edges (empty, `lo > hi`, when it is narrower than
    /// two margins).
    pub fn inner(&self, margin_m: f64) -> (f64, f64) {
        (self.min_x_m + margin_m, self.max_x_m - margin_m)
    }

    /// Whether `x` is at least `margin_m` inside both edges (false for NaN).
    pub fn holds(&self, x: f64, margin_m: f64) -> bool {
        let (lo, hi) = self.inner(margin_m);
        x >= lo && x <= hi
    }
}

/// When a walk stops before the edge of the IR's window: the body moving towards an edge it
/// watches (both, unless [`towards`](Self::towards) one) faster than [`EdgeStop::MIN_SPEED`],
/// and where it will be `lookahead_s` on at its current speed `v` (`x + v·lookahead_s`, the
/// coast after the stop) less than `margin_m` from that edge. A body at rest near an edge (the
/// approach leaves it there) is not stopped: only a walk towards the edge is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeStop {
    /// The window.
    pub window: IrWindow,
    /// How far inside the edges the walk stops (m).
    pub margin_m: f64,
    /// How far ahead at its speed the body is looked for (s): the walk stops on the ramp
    /// out and the carriage coasts on.
    pub lookahead_s: f64,
    /// Whether the low edge (`min_x_m`, behind) is watched.
    pub watch_low: bool,
    /// Whether the high edge (`max_x_m`, ahead) is watched.
    pub watch_high: bool,
    /// The deceleration after the stop (m/s², `INFINITY`: none counted, the look-ahead is all):
    /// the braked carriage's stopping distance `v²/(2a)` is added to the look-ahead position.
    pub stop_decel_mps2: f64,
    /// What the carriage moves after the walk besides its coast (m): the ramp to the safe
    /// pose's own push, as earlier trials measured it; added to the look-ahead position.
    pub drift_after_m: f64,
}

impl EdgeStop {
    /// The default margin (m): the median filter's lag and the Sharp's noise at the far end.
    pub const MARGIN_M: f64 = 0.05;
    /// The default look-ahead (s): the ramp to the safe pose and the coast after it (the
    /// nominal carriage's time constant, 0.6 kg over 0.5 N·s/m, is 1.2 s).
    pub const LOOKAHEAD_S: f64 = 1.2;
    /// The look-ahead (s) when the walk ends with the brake
    /// ([`Controller::with_brake`](crate::controller::Controller::with_brake)): about the IR
    /// median's lag (half its 150 ms window) and the foot coming down.
    pub const BRAKED_LOOKAHEAD_S: f64 = 0.1;
    /// The deceleration (m/s²) of the braked carriage, the foot's friction on it: a braked
    /// walk stops `v·BRAKED_LOOKAHEAD_S + v²/(2·BRAKE_DECEL)` on. Fitted on the mock's nominal
    /// bench: the seed-2 gait stopped at 0.72 m/s came to rest about 0.14 m on (with the lag).
    pub const BRAKE_DECEL_MPS2: f64 = 2.0;
    /// The speed (m/s) below which the body counts as at rest (the IR estimate's noise).
    pub const MIN_SPEED: f64 = 0.01;

    /// The defaults on this calibration's window.
    pub fn of(calibration: &Calibration) -> Self {
        Self {
            window: IrWindow::of(calibration),
            margin_m: Self::MARGIN_M,
            lookahead_s: Self::LOOKAHEAD_S,
            watch_low: true,
            watch_high: true,
            stop_decel_mps2: f64::INFINITY,
            drift_after_m: 0.0,
        }
    }

    /// The same stop for a walk that ends with the brake: its look-ahead
    /// [`BRAKED_LOOKAHEAD_S`](Self::BRAKED_LOOKAHEAD_S) and the braking distance at
    /// [`BRAKE_DECEL_MPS2`](Self::BRAKE_DECEL_MPS2).
    pub fn braked(self) -> Self {
        Self {
            lookahead_s: Self::BRAKED_LOOKAHEAD_S,
            stop_decel_mps2: Self::BRAKE_DECEL_MPS2,
            ..self
        }
    }

    /// The same stop with the carriage moving `drift_m` after the walk besides its coast (a
    /// non-finite drift counts as 0).
    pub fn with_drift_after(self, drift_m: f64) -> Self {
        Self {
            drift_after_m: if drift_m.is_finite() { drift_m } else { 0.0 },
            ..self
        }
    }

    /// The same stop watching only the edge a move goes towards (`forwards`: the high one):
    /// a reset that starts beyond the other edge is not stopped for moving away from it.
    pub fn towards(self, forwards: bool) -> Self {
        Self {
            watch_low: !forwards,
            watch_high: forwards,
            ..self
        }
    }

    /// The stop for a move that starts at `x_m` (`None`: out of the IR's sight) towards
    /// `forwards` (the high edge) or not: both edges watched but one the start is beyond
    /// already (a move from there is not stopped for where it starts); out of sight, the edge
    /// it moves towards ([`towards`](Self::towards)).
    pub fn starting_at(self, x_m: Option<f64>, forwards: bool) -> Self {
        match x_m.filter(|x| x.is_finite()) {
            None => self.towards(forwards),
            Some(x) => {
                let (lo, hi) = self.window.inner(self.margin_m);
                Self {
                    watch_low: x >= lo,
                    watch_high: x <= hi,
                    ..self
                }
            }
        }
    }

    /// Where a body at `x_m` moving at `speed_mps` comes to rest once the walk stops: its
    /// look-ahead at that speed and, braked ([`braked`](Self::braked)), the braking distance
    /// (the drift after the walk not included).
    pub fn comes_to_rest_at(&self, x_m: f64, speed_mps: f64) -> f64 {
        let braking = speed_mps * libm::fabs(speed_mps) / (2.0 * self.stop_decel_mps2);
        let braking = if braking.is_finite() { braking } else { 0.0 };
        x_m + speed_mps * self.lookahead_s + braking
    }

    /// Whether a body at `x_m` moving at `speed_mps` is about to leave the window (true for a
    /// NaN position: no estimate is not inside; a NaN speed counts as 0, at rest).
    pub fn leaving(&self, x_m: f64, speed_mps: f64) -> bool {
        if !x_m.is_finite() {
            return true;
        }
        let speed = if speed_mps.is_finite() {
            speed_mps
        } else {
            0.0
        };
        let ahead = self.comes_to_rest_at(x_m, speed) + self.drift_after_m;
        let (lo, hi) = self.window.inner(self.margin_m);
        let low = self.watch_low && (speed < -Self::MIN_SPEED || ahead < x_m) && ahead < lo;
        let high = self.watch_high && (speed > Self::MIN_SPEED || ahead > x_m) && ahead > hi;
        low || high
    }
}

/// Where and when a walk was stopped at the window's edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeReached {
    /// The walk's time at the stop (s since the walk began).
    pub walk_s: f64,
    /// Walk cycles done when it stopped.
    pub walk_cycles: u64,
    /// The body estimate then (m).
    pub x_m: f64,
    /// The body's speed then (m/s).
    pub speed_mps: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_window_is_the_documented_one() {
        let w = IrWindow::of(&Calibration::default());
        assert!((w.min_x_m + 0.10).abs() < 1e-12, "{w:?}");
        assert!((w.max_x_m - 0.60).abs() < 1e-12, "{w:?}");
    }

    #[test]
    fn the_edge_stop_looks_ahead_at_the_speed() {
        let edge = EdgeStop::of(&Calibration::default());
        assert!(!edge.leaving(0.0, 0.0));
        assert!(!edge.leaving(0.3, 0.2));
        // 0.3 m + 0.3 m/s · 1.2 s = 0.66 m, beyond 0.55.
        assert!(edge.leaving(0.3, 0.3));
        assert!(edge.leaving(0.56, 0.02));
        assert!(edge.leaving(0.0, -0.1));
        assert!(edge.leaving(f64::NAN, 0.0));
        assert!(!edge.leaving(0.0, f64::NAN));
        // At rest near an edge, or moving away from it: no stop.
        assert!(!edge.leaving(-0.08, 0.0));
        assert!(!edge.leaving(-0.08, 0.05));
        assert!(!edge.leaving(0.57, -0.05));
        // Watching one edge: moving towards the other is no stop.
        assert!(!edge.towards(false).leaving(0.5, 0.1));
        assert!(edge.towards(false).leaving(0.0, -0.1));
        assert!(!edge.towards(true).leaving(0.0, -0.1));
        assert!(edge.towards(true).leaving(0.3, 0.3));
        // A move from inside watches both edges; from beyond one, the other only.
        let inside = edge.starting_at(Some(0.3), false);
        assert!(inside.leaving(0.3, 0.3) && inside.leaving(0.0, -0.1));
        let beyond = edge.starting_at(Some(0.57), false);
        assert!(!beyond.leaving(0.57, 0.05) && beyond.leaving(0.0, -0.1));
        // A drift after the walk counts as a move towards its edge.
        assert!(edge.with_drift_after(0.4).leaving(0.2, 0.0));
        assert!(!edge.with_drift_after(0.4).leaving(0.1, 0.0));
        // Braked: a short look-ahead and the braking distance, 0.3 + 0.5·0.1 + 0.25/7 = 0.385.
        let braked = edge.braked();
        assert!(!braked.leaving(0.3, 0.5) && braked.leaving(0.45, 0.5));
        assert!(!braked.leaving(-0.01, -0.18) && braked.leaving(-0.03, -0.18));
        let blind = edge.starting_at(None, true);
        assert!(!blind.leaving(0.0, -0.1) && blind.leaving(0.5, 0.1));
    }
}
