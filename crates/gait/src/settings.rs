//! What a rollout simulates: the model, duration, step, pulse timing, leg geometry, the
//! bench (for the dynamic model) and the J2 weight.

use core::fmt;
use core::str::FromStr;

use cpg::whole_steps;
use dynamics::Bench;
use kinematics::LegGeometry;

use crate::error::GaitError;
use crate::limits;
use crate::robot::Robot;

/// The gait file's name of a leg field.
fn leg_field(field: &str) -> &'static str {
    match field {
        "l1" => "leg.l1",
        "l2" => "leg.l2",
        _ => "leg.hip_height",
    }
}

/// Which model of the leg a rollout steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Model {
    /// The paper's hybrid kinematic leg (`kinematics::Leg`): the commanded angles are the
    /// actual ones in flight, stance pins the foot, the body stops dead at lift-off.
    #[default]
    Kinematic,
    /// The kinetic model (`dynamics::DynamicLeg`): carriage, torque- and speed-limited
    /// servos, a compliant foot contact with Coulomb friction (`docs/dynamics.md`).
    Dynamic,
}

impl Model {
    /// Every model, in the order of [`Model::NAMES`].
    pub const ALL: [Model; 2] = [Model::Kinematic, Model::Dynamic];
    /// Their names in flags, files and Python (`kinematic`, `dynamic`).
    pub const NAMES: [&'static str; 2] = ["kinematic", "dynamic"];

    /// Its name (`kinematic` or `dynamic`).
    pub fn name(self) -> &'static str {
        match self {
            Model::Kinematic => Self::NAMES[0],
            Model::Dynamic => Self::NAMES[1],
        }
    }

    /// What it is, in a sentence (for `--help`).
    pub fn description(self) -> &'static str {
        match self {
            Model::Kinematic => {
                "the paper's hybrid kinematic leg (docs/model.md): the commanded angles are \
                 the actual ones, no gravity, no slip, no coasting"
            }
            Model::Dynamic => {
                "the kinetic model (docs/dynamics.md): servo torque and speed limits, the \
                 carriage's mass and friction, a foot that slips"
            }
        }
    }

    /// Whether this is the kinematic model (the gait file then omits `model`).
    pub fn is_kinematic(&self) -> bool {
        *self == Model::Kinematic
    }
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A model name that is not `kinematic` or `dynamic`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("unknown model; give `kinematic` (the paper's) or `dynamic` (the kinetic model)")]
pub struct UnknownModel;

impl FromStr for Model {
    type Err = UnknownModel;
    fn from_str(s: &str) -> Result<Self, UnknownModel> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or(UnknownModel)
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
    /// The leg model (default kinematic, the paper's).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Model::is_kinematic"))]
    pub model: Model,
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
    /// The bench the dynamic model simulates (`None`: [`Bench::NOMINAL`]); its link lengths
    /// must equal `leg`'s. Ignored by the kinematic model.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub bench: Option<Bench>,
    /// The robot: its legs and controller (default, and absent from files: the paper's one
    /// leg). Both legs of a two-leg robot have the geometry `leg`.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Robot::is_one_leg"))]
    pub robot: Robot,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            model: Model::Kinematic,
            duration: 10.0,
            dt: 1e-3,
            pulse_period: 1.0,
            pulse_width: 0.1,
            leg: LegGeometry::default(),
            energy_weight: 1.0,
            bench: None,
            robot: Robot::ONE_LEG,
        }
    }
}

impl Settings {
    /// The spec's defaults on `model` (with the nominal bench for the dynamic one).
    pub fn for_model(model: Model) -> Self {
        Self {
            model,
            ..Self::default()
        }
    }

    /// The bench the dynamic model simulates: `bench`, or [`Bench::NOMINAL`].
    pub fn bench(&self) -> Bench {
        self.bench.unwrap_or(Bench::NOMINAL)
    }

    /// Uses `bench` for the dynamic model and its link lengths as the leg geometry (so the
    /// two agree, as [`Settings::validate`] requires).
    pub fn with_bench(mut self, bench: Bench) -> Self {
        self.leg = LegGeometry {
            l1: bench.links.l1,
            l2: bench.links.l2,
            hip_height: bench.links.hip_height,
        };
        self.bench = Some(bench);
        self
    }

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
        self.robot.validate()?;
        if self.model == Model::Dynamic {
            let bench = self.bench();
            if let Err(e) = bench.validate() {
                return Err(GaitError::Bench(e));
            }
            let links = &bench.links;
            for (field, leg, links) in [
                ("leg.l1", self.leg.l1, links.l1),
                ("leg.l2", self.leg.l2, links.l2),
                ("leg.hip_height", self.leg.hip_height, links.hip_height),
            ] {
                if leg.to_bits() != links.to_bits() {
                    return bad(
                        field,
                        leg,
                        "must equal the bench's link length (bench.links.l1, l2, hip_height) \
                         with the dynamic model: give the bench file and leave `leg` out, or set both",
                    );
                }
            }
        }
        Ok(steps)
    }
}
