//! The two oscillators of one leg: a hip CPG and a knee CPG sharing one pulse timing.

use crate::neuron::{NeuronState, RowatSelverston};
use crate::pulse::PulseTrain;

/// A pair of values, one for the hip (joint 2) and one for the knee (joint 3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HipKnee<T> {
    /// Hip (joint 2).
    pub hip: T,
    /// Knee (joint 3).
    pub knee: T,
}

/// The hip and knee CPGs of one leg, each driven by its own pulse train; both trains share
/// one timing. Its outputs `V` are the commanded joint angles (rad).
///
/// ```
/// use cpg::{HipKnee, LegCpg, PulseTrain, RowatSelverston};
/// let cell = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0)?;
/// let timing = PulseTrain::from_seconds(0.0, 1.0, 0.1, 1e-3)?;
/// let mut cpg = LegCpg::new(
///     HipKnee { hip: cell, knee: cell },
///     HipKnee { hip: timing.with_amplitude(0.4), knee: timing.with_amplitude(0.9) },
///     1e-3,
/// );
/// let before = cpg.output();
/// cpg.step();
/// assert_eq!(cpg.steps(), 1);
/// assert!(cpg.output().hip > before.hip);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegCpg {
    neurons: HipKnee<RowatSelverston>,
    pulses: HipKnee<PulseTrain>,
    state: HipKnee<NeuronState>,
    dt: f64,
    steps: u64,
}

impl LegCpg {
    /// Two CPGs at rest (`V = q = 0`) stepping by `dt` seconds.
    pub fn new(neurons: HipKnee<RowatSelverston>, pulses: HipKnee<PulseTrain>, dt: f64) -> Self {
        Self {
            neurons,
            pulses,
            state: HipKnee::default(),
            dt,
            steps: 0,
        }
    }

    /// Advances both neurons by one RK4 step, each with its pulse level at the step's start.
    #[inline]
    pub fn step(&mut self) {
        let k = self.steps;
        self.state.hip = self
            .neurons
            .hip
            .step(self.state.hip, self.pulses.hip.level(k), self.dt);
        self.state.knee =
            self.neurons
                .knee
                .step(self.state.knee, self.pulses.knee.level(k), self.dt);
        self.steps += 1;
    }

    /// The commanded angles `V` (rad).
    #[inline]
    pub fn output(&self) -> HipKnee<f64> {
        HipKnee {
            hip: self.state.hip.v,
            knee: self.state.knee.v,
        }
    }

    /// Both neuron states.
    #[inline]
    pub fn state(&self) -> HipKnee<NeuronState> {
        self.state
    }

    /// Steps taken since rest.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The neurons.
    pub fn neurons(&self) -> &HipKnee<RowatSelverston> {
        &self.neurons
    }

    /// The pulse trains.
    pub fn pulses(&self) -> &HipKnee<PulseTrain> {
        &self.pulses
    }
}
