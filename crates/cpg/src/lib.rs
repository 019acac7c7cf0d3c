#![no_std]
#![doc = include_str!("../README.md")]

#[cfg(feature = "std")]
extern crate std;

mod error;
mod feedback;
mod hopf;
mod leg;
mod matsuoka;
mod neuron;
mod oscillator;
mod pulse;
mod rk4;

pub use error::{NeuronParam, ParamError};
pub use feedback::{CONTACT_LOAD, Feedback, FeedbackError, JointFeedback, LAW_NAMES, Senses};
pub use hopf::{Hopf, HopfError, HopfLanes, HopfParam, HopfState};
pub use joints::{Joint, JointAngles, Joints};
pub use leg::{LegCpg, LegCpgLanes};
pub use matsuoka::{Matsuoka, MatsuokaError, MatsuokaLanes, MatsuokaParam, MatsuokaState};
pub use neuron::{NeuronInput, NeuronLanes, NeuronState, RowatSelverston};
pub use oscillator::{
    CpgKind, HOPF_EPS, HopfBatch, MATSUOKA_S, MATSUOKA_W, MatsuokaBatch, Oscillator,
    OscillatorBatch, OscillatorError, RowatSelverstonBatch, UnknownCpgKind,
};
pub use pulse::{PulseError, PulseTrain, whole_steps};
pub use rk4::rk4_step;
