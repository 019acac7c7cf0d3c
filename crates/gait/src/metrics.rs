//! Gait metrics from a rollout's samples: steps, step length, duty factor, stride frequency
//! and angle ranges. Computed by a [`SampleSink`] so they need no stored trace.

use crate::rollout::SampleSink;
use crate::walker::Sample;

/// What a researcher reads off a gait.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaitMetrics {
    /// Samples seen.
    pub samples: u64,
    /// Simulated time from the first to the last sample (s).
    pub duration: f64,
    /// Distance travelled, last `x_b` minus first (m).
    pub distance: f64,
    /// Stance phases in which the body moved forward by more than 0.1 mm: the steps.
    pub steps: u64,
    /// Mean forward body travel per step (m); 0 without steps.
    pub mean_step_length: f64,
    /// Fraction of samples in stance.
    pub duty_factor: f64,
    /// Steps per second of simulated time (Hz).
    pub stride_frequency: f64,
    /// Smallest and largest actual hip angle `theta2` (rad).
    pub theta2_range: (f64, f64),
    /// Smallest and largest actual knee angle `theta3` (rad).
    pub theta3_range: (f64, f64),
}

/// Accumulates [`GaitMetrics`] sample by sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsSink {
    samples: u64,
    stance_samples: u64,
    t0: f64,
    t: f64,
    x0: f64,
    x: f64,
    stance: bool,
    phase_start_x: f64,
    steps: u64,
    step_travel: f64,
    theta2: (f64, f64),
    theta3: (f64, f64),
}

/// A stance phase counts as a step when the body moves forward by more than this (m).
const MIN_STEP: f64 = 1e-4;

impl Default for MetricsSink {
    fn default() -> Self {
        Self {
            samples: 0,
            stance_samples: 0,
            t0: 0.0,
            t: 0.0,
            x0: 0.0,
            x: 0.0,
            stance: false,
            phase_start_x: 0.0,
            steps: 0,
            step_travel: 0.0,
            theta2: (f64::INFINITY, f64::NEG_INFINITY),
            theta3: (f64::INFINITY, f64::NEG_INFINITY),
        }
    }
}

impl MetricsSink {
    fn close_phase(&mut self) {
        let travel = self.x - self.phase_start_x;
        if travel > MIN_STEP {
            self.steps += 1;
            self.step_travel += travel;
        }
    }

    /// The metrics of the samples seen so far.
    pub fn metrics(&self) -> GaitMetrics {
        let mut open = *self;
        if open.stance {
            open.close_phase();
        }
        let duration = self.t - self.t0;
        let per = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        GaitMetrics {
            samples: self.samples,
            duration,
            distance: self.x - self.x0,
            steps: open.steps,
            mean_step_length: per(open.step_travel, open.steps as f64),
            duty_factor: per(self.stance_samples as f64, self.samples as f64),
            stride_frequency: per(open.steps as f64, duration),
            theta2_range: self.theta2,
            theta3_range: self.theta3,
        }
    }
}

impl SampleSink for MetricsSink {
    fn push(&mut self, s: &Sample) {
        if self.samples == 0 {
            self.t0 = s.t;
            self.x0 = s.x_b;
        }
        if s.stance && !self.stance {
            self.phase_start_x = s.x_b;
        }
        self.x = s.x_b;
        if !s.stance && self.stance {
            self.close_phase();
        }
        self.stance = s.stance;
        self.samples += 1;
        self.stance_samples += u64::from(s.stance);
        self.t = s.t;
        let (h, k) = (s.angles.hip, s.angles.knee);
        self.theta2 = (self.theta2.0.min(h), self.theta2.1.max(h));
        self.theta3 = (self.theta3.0.min(k), self.theta3.1.max(k));
    }
}
