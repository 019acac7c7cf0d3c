//! What a rollout simulates: duration, step, pulse timing, leg geometry and the J2 weight.

use cpg::whole_steps;
use kinematics::LegGeometry;

use crate::error::GaitError;
use crate::limits;

/// The gait file's name of a leg field.
fn leg_field(field: &str) -> &'static str {
    match field {
        "l1" => "leg.l1",
        "l2" => "leg.l2",
        _ => "leg.hip_height",
    }
}

/// The simulation settings, with the spec's defaults (10 s at 1 ms, pulses of 1 s / 0.1 s,
/// `L1 = L2 = 0.10 m`, `h = 0.18 m`, `w_E = 1`).
///
/// In a gait file every field is optional (a missing one takes its default) and an unknown
/// one is an error.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Settings {
    /// Simulated time (s); `N = duration / dt` steps.
    pub duration: f64,
    /// Integration step (s).
    pub dt: f64,
    /// Pulse period `T_pulse` (s), a whole number of steps.
    pub pulse_period: f64,
    /// Pulse width `w_pulse` (s), a whole number of steps, at most the period.
    pub pulse_width: f64,
    /// Leg geometry.
    pub leg: LegGeometry,
    /// The energy weight `w_E` of J2.
    pub energy_weight: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            duration: 10.0,
            dt: 1e-3,
            pulse_period: 1.0,
            pulse_width: 0.1,
            leg: LegGeometry::default(),
            energy_weight: 1.0,
        }
    }
}

impl Settings {
    /// Checks every field and returns the number of steps `N`.
    ///
    /// # Errors
    /// [`GaitError::Setting`] naming the first invalid field and what would be valid, or
    /// [`GaitError::TooManySteps`] beyond [`MAX_STEPS`](crate::limits::MAX_STEPS).
    pub fn validate(&self) -> Result<u64, GaitError> {
        let bad = |field, value, expected| {
            Err(GaitError::Setting {
                field,
                value,
                expected,
            })
        };
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", self.dt, "must be a positive finite number of seconds");
        }
        if self.dt < limits::MIN_DT {
            return bad(
                "dt",
                self.dt,
                "must be at least 1e-6 s (1 µs: no time scale of the model needs a finer step)",
            );
        }
        let ratio = self.duration / self.dt;
        if ratio > limits::MAX_STEPS as f64 + 0.5 {
            return Err(GaitError::TooManySteps {
                duration: self.duration,
                dt: self.dt,
                steps: ratio,
            });
        }
        let steps = match whole_steps(self.duration, self.dt) {
            Some(n) if n > 0 => n,
            _ => {
                return bad(
                    "duration",
                    self.duration,
                    "must be a positive whole number of dt steps",
                );
            }
        };
        let period = match whole_steps(self.pulse_period, self.dt) {
            Some(n) if n > 0 => n,
            _ => {
                return bad(
                    "pulse_period",
                    self.pulse_period,
                    "must be a positive whole number of dt steps",
                );
            }
        };
        if whole_steps(self.pulse_width, self.dt).is_none_or(|w| w > period) {
            return bad(
                "pulse_width",
                self.pulse_width,
                "must be a whole number of dt steps between 0 and pulse_period",
            );
        }
        if !(self.energy_weight.is_finite()
            && libm::fabs(self.energy_weight) <= limits::MAX_ENERGY_WEIGHT)
        {
            return bad(
                "energy_weight",
                self.energy_weight,
                "must be a finite number within ±1e6 (so that J2 stays finite)",
            );
        }
        if let Err(e) = self.leg.validate() {
            return bad(
                leg_field(e.field),
                e.value,
                "must be a positive finite length in metres",
            );
        }
        for (field, value) in [
            ("l1", self.leg.l1),
            ("l2", self.leg.l2),
            ("hip_height", self.leg.hip_height),
        ] {
            if value > limits::MAX_LENGTH {
                return bad(
                    leg_field(field),
                    value,
                    "must be at most 1000 m (lengths are squared and summed)",
                );
            }
        }
        Ok(steps)
    }
}
