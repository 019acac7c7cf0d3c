//! Sensory feedback into the CPGs: what a leg senses and the laws that feed it back.
//!
//! Five laws per joint, each with its own gain (0 is off), and a phase reset for the leg:
//!
//! ```text
//! I_inj = level · (1 + gate · (2c − 1)) + load_gain · load + speed_gain · ẋ_b + stretch · (θ − V)
//! tau_s dq/dt = −q + sigma_s V + slow · load
//! c = 1 when load > CONTACT_LOAD (the foot is on the ground), else 0
//! touchdown (c rises) with a reset phase φ: the pulse train jumps to φ of its period
//! ```
//!
//! - **contact gating** (`gate`, in `[-1, 1]`; Amrollah & Henaff feed contact into the same
//!   neurons): at 1 the pulse passes doubled in stance and not at all in flight, at −1 the
//!   reverse;
//! - **load current** (`load`): the foot's load adds to the injected current;
//! - **load into the slow current** (`slow`): load shifts the slow variable, so stance
//!   lengthens or shortens the oscillator's phase;
//! - **stretch reflex** (`stretch`): the joint's measured angle `θ` pulls the command `V`
//!   towards it (`stretch > 0`, yielding) or away from it (`< 0`, resisting);
//! - **body speed** (`speed`): the body's speed along the rail `ẋ_b` (m/s; the IR sensor's
//!   on the bench) adds to the injected current, so the leg's drive follows how fast the
//!   body goes;
//! - **phase reset at touchdown** (`reset`): the pulse timing restarts at a fixed phase.
//!
//! `load` is the foot's load as a fraction of the body's weight (the FSRs on the bench, the
//! contact force in simulation; the kinematic model's stance is 1). With every gain 0 and no
//! reset the CPGs are the open-loop ones, bit for bit (`crates/gait/tests/feedback.rs`).

use joints::Joints;
use lanes::Lane;

/// The load (fraction of the body's weight) above which the foot is in contact.
pub const CONTACT_LOAD: f64 = 0.05;

/// What a leg's CPGs sense before one step, one value per lane of `L`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Senses<L> {
    /// The foot's load as a fraction of the body's weight (0 in flight, ≈ 1 standing).
    pub load: L,
    /// The measured joint angles θ (rad).
    pub angles: Joints<L>,
    /// The body's speed along the rail `ẋ_b` (m/s, forward positive).
    pub speed: L,
}

impl Senses<f64> {
    /// Nothing sensed: no load, both angles 0, the body still.
    pub const NONE: Self = Self {
        load: 0.0,
        angles: Joints {
            hip: 0.0,
            knee: 0.0,
        },
        speed: 0.0,
    };
}

/// One joint's feedback gains (all 0: none).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct JointFeedback {
    /// Contact gating of the pulse, in `[-1, 1]`.
    pub gate: f64,
    /// Load into the injected current.
    pub load: f64,
    /// Load into the slow current.
    pub slow: f64,
    /// Stretch reflex: `(θ − V)` into the injected current.
    pub stretch: f64,
    /// The body's speed `ẋ_b` (m/s) into the injected current.
    pub speed: f64,
}

impl JointFeedback {
    /// No feedback.
    pub const NONE: Self = Self {
        gate: 0.0,
        load: 0.0,
        slow: 0.0,
        stretch: 0.0,
        speed: 0.0,
    };

    /// The gains in gene order ([`LAW_NAMES`]): `[gate, load, slow, stretch, speed]`.
    pub fn to_array(&self) -> [f64; 5] {
        [self.gate, self.load, self.slow, self.stretch, self.speed]
    }

    /// The gains from gene order.
    pub fn from_array([gate, load, slow, stretch, speed]: [f64; 5]) -> Self {
        Self {
            gate,
            load,
            slow,
            stretch,
            speed,
        }
    }
}

/// A leg's feedback: each joint's gains and the phase reset at touchdown.
///
/// ```
/// use cpg::{Feedback, JointFeedback, Joints};
/// assert!(Feedback::NONE.is_none());
/// let gated = Feedback {
///     joints: Joints { hip: JointFeedback { gate: 0.5, ..JointFeedback::NONE }, knee: JointFeedback::NONE },
///     reset: Some(0.25),
/// };
/// assert!(gated.validate().is_ok() && !gated.is_none());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(from = "FeedbackFields", into = "FeedbackFields")
)]
pub struct Feedback {
    /// The gains of each joint.
    pub joints: Joints<JointFeedback>,
    /// The phase (fraction of the pulse period, `[0, 1)`) the pulse trains jump to at
    /// touchdown; `None`: no reset.
    pub reset: Option<f64>,
}

/// [`Feedback`] as files write it: `{"hip": {...}, "knee": {...}, "reset": phase}`, every
/// part optional. (A `flatten`ed `Joints` would need `alloc`.)
#[cfg(feature = "serde")]
#[derive(Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct FeedbackFields {
    hip: JointFeedback,
    knee: JointFeedback,
    #[serde(skip_serializing_if = "Option::is_none")]
    reset: Option<f64>,
}

#[cfg(feature = "serde")]
impl From<FeedbackFields> for Feedback {
    fn from(f: FeedbackFields) -> Self {
        Self {
            joints: Joints {
                hip: f.hip,
                knee: f.knee,
            },
            reset: f.reset,
        }
    }
}

#[cfg(feature = "serde")]
impl From<Feedback> for FeedbackFields {
    fn from(f: Feedback) -> Self {
        Self {
            hip: f.joints.hip,
            knee: f.joints.knee,
            reset: f.reset,
        }
    }
}

/// A feedback gain that cannot be used.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FeedbackError {
    /// A gain is NaN or infinite.
    #[error("feedback gain {joint}.{law} = {value} is not a finite number; give a finite value")]
    NotFinite {
        /// `"hip"` or `"knee"`.
        joint: &'static str,
        /// One of [`LAW_NAMES`].
        law: &'static str,
        /// Its value.
        value: f64,
    },
    /// The gate is outside `[-1, 1]` (it would invert the pulse).
    #[error(
        "feedback gain {joint}.gate = {value} is outside [-1, 1]; the gate scales the pulse by 1 ± gate"
    )]
    Gate {
        /// `"hip"` or `"knee"`.
        joint: &'static str,
        /// Its value.
        value: f64,
    },
    /// The reset phase is outside `[0, 1)`.
    #[error("feedback reset phase {0} is outside [0, 1); give a fraction of the pulse period")]
    Reset(f64),
}

/// The names of the five laws in gene order.
pub const LAW_NAMES: [&str; 5] = ["gate", "load", "slow", "stretch", "speed"];

impl Feedback {
    /// No feedback: the open-loop CPGs.
    pub const NONE: Self = Self {
        joints: Joints {
            hip: JointFeedback::NONE,
            knee: JointFeedback::NONE,
        },
        reset: None,
    };

    /// Whether this is no feedback at all: every gain `+0.0` and no reset. (A gain of
    /// `-0.0` is feedback of zero strength: it runs the closed loop, which gives the open
    /// loop's bits — what `crates/gait/tests/feedback.rs` checks.)
    pub fn is_none(&self) -> bool {
        self.reset.is_none()
            && self
                .joints
                .iter()
                .all(|(_, g)| g.to_array().iter().all(|&x| x.to_bits() == 0))
    }

    /// Checks every gain is finite, the gates within `[-1, 1]` and the reset phase in `[0, 1)`.
    ///
    /// # Errors
    /// The first gain that is not, named.
    pub fn validate(&self) -> Result<(), FeedbackError> {
        for (joint, gains) in self.joints.iter() {
            for (law, value) in LAW_NAMES.into_iter().zip(gains.to_array()) {
                if !value.is_finite() {
                    let joint = joint.name();
                    return Err(FeedbackError::NotFinite { joint, law, value });
                }
            }
            if !(-1.0..=1.0).contains(&gains.gate) {
                let joint = joint.name();
                return Err(FeedbackError::Gate {
                    joint,
                    value: gains.gate,
                });
            }
        }
        match self.reset {
            Some(phase) if !(0.0..1.0).contains(&phase) => Err(FeedbackError::Reset(phase)),
            _ => Ok(()),
        }
    }

    /// The reset phase in whole steps of a period of `period_steps` (`None`: no reset).
    pub fn reset_steps(&self, period_steps: u64) -> Option<u64> {
        self.reset.map(|phase| {
            let steps = libm::round(phase * period_steps as f64) as u64;
            steps.min(period_steps.saturating_sub(1))
        })
    }
}

/// One joint's gains, one per lane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GainLanes<L> {
    pub gate: L,
    pub load: L,
    pub slow: L,
    pub stretch: L,
    pub speed: L,
}

impl<L: Lane> GainLanes<L> {
    pub(crate) fn from_fn(token: L::Token, gains: impl Fn(usize) -> JointFeedback) -> Self {
        Self {
            gate: L::from_fn(token, |i| gains(i).gate),
            load: L::from_fn(token, |i| gains(i).load),
            slow: L::from_fn(token, |i| gains(i).slow),
            stretch: L::from_fn(token, |i| gains(i).stretch),
            speed: L::from_fn(token, |i| gains(i).speed),
        }
    }

    /// The injected current from the pulse `level`:
    /// `level (1 + gate s) + load_gain load + speed_gain speed`, with `s = ±1` the contact
    /// sign. (With the speed gain `±0` the last term adds a zero to a current that is never
    /// `-0`: the four-law bits.)
    #[inline(always)]
    pub(crate) fn current(&self, level: L, contact_sign: L, senses: &Senses<L>) -> L {
        level * (self.gate * contact_sign + 1.0)
            + self.load * senses.load
            + self.speed * senses.speed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_gain() {
        let mut f = Feedback::NONE;
        f.joints.knee.slow = f64::NAN;
        let e = f.validate().unwrap_err();
        assert!(matches!(
            e,
            FeedbackError::NotFinite {
                joint: "knee",
                law: "slow",
                ..
            }
        ));
        let mut f = Feedback::NONE;
        f.joints.hip.gate = 1.5;
        assert!(matches!(
            f.validate(),
            Err(FeedbackError::Gate { joint: "hip", .. })
        ));
        let f = Feedback {
            reset: Some(1.0),
            ..Feedback::NONE
        };
        assert_eq!(f.validate(), Err(FeedbackError::Reset(1.0)));
        assert_eq!(
            Feedback {
                reset: Some(0.9999),
                ..Feedback::NONE
            }
            .reset_steps(1000),
            Some(999)
        );
    }
}
