//! Gait metrics from a rollout's samples: steps, step length, duty factor, stride frequency
//! and angle ranges; for a two-leg robot the second leg's steps and duty factor and the
//! phase lag between the legs' touchdowns. Computed by a [`SampleSink`] so they need no
//! stored trace.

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
    /// A two-leg robot's second leg (the fields above are then the first leg's, `distance`
    /// the carriage's); `None` for one leg.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub second_leg: Option<LegMetrics>,
}

/// One leg's metrics beside the first leg's, and how the two legs are timed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LegMetrics {
    /// Its stance phases in which the carriage moved forward by more than 0.1 mm.
    pub steps: u64,
    /// Fraction of samples it is in stance.
    pub duty_factor: f64,
    /// Fraction of samples both feet are on the ground.
    pub double_support: f64,
    /// The phase lag of its touchdowns after the first leg's, as a fraction of the first
    /// leg's stride (the time between its touchdowns): the circular mean over every
    /// touchdown that falls within a stride of the first leg, in `[0, 1)`; `None` without
    /// one. A foot already down at the first sample is not a touchdown. `0.5` is an alternating gait, `0` the legs in step.
    pub phase_lag: Option<f64>,
    /// How consistent the lag is: the length of the mean phase vector, 1 for the same lag
    /// at every stride, near 0 for lags all round the cycle.
    pub phase_locking: f64,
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
    second: Option<SecondLeg>,
}

/// The second leg's running counts.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SecondLeg {
    stance: bool,
    stance_samples: u64,
    both_samples: u64,
    phase_start_x: f64,
    steps: u64,
    /// The first leg's last touchdown time, once it has touched down.
    first_touchdown: Option<f64>,
    /// The second leg's touchdowns since then (times), up to [`PENDING`].
    pending: [f64; PENDING],
    pending_len: usize,
    /// Sums of `cos` and `sin` of `2π lag` and their count.
    cos: f64,
    sin: f64,
    lags: u64,
}

/// The second leg's touchdowns kept within one of the first leg's strides (more are a
/// chattering contact, not steps; they are not counted).
const PENDING: usize = 8;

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
            second: None,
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
            second_leg: self.second.map(|l| {
                let mut steps = l.steps;
                if l.stance && self.x - l.phase_start_x > MIN_STEP {
                    steps += 1;
                }
                let r = if l.lags > 0 {
                    libm::sqrt(l.cos * l.cos + l.sin * l.sin) / l.lags as f64
                } else {
                    0.0
                };
                let lag = libm::atan2(l.sin, l.cos) / core::f64::consts::TAU;
                LegMetrics {
                    steps,
                    duty_factor: per(l.stance_samples as f64, self.samples as f64),
                    double_support: per(l.both_samples as f64, self.samples as f64),
                    phase_lag: (l.lags > 0).then_some(if lag < 0.0 { lag + 1.0 } else { lag }),
                    phase_locking: r,
                }
            }),
        }
    }
}

impl SecondLeg {
    fn new() -> Self {
        Self {
            stance: false,
            stance_samples: 0,
            both_samples: 0,
            phase_start_x: 0.0,
            steps: 0,
            first_touchdown: None,
            pending: [0.0; PENDING],
            pending_len: 0,
            cos: 0.0,
            sin: 0.0,
            lags: 0,
        }
    }

    /// The first leg touched down at `t`: the second leg's touchdowns since its last one
    /// get their lags as fractions of this stride.
    fn first_touched_down(&mut self, t: f64) {
        if let Some(t0) = self.first_touchdown {
            let stride = t - t0;
            if stride > 0.0 {
                for &t2 in &self.pending[..self.pending_len] {
                    let angle = core::f64::consts::TAU * (t2 - t0) / stride;
                    self.cos += libm::cos(angle);
                    self.sin += libm::sin(angle);
                    self.lags += 1;
                }
            }
        }
        self.first_touchdown = Some(t);
        self.pending_len = 0;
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
        if let Some(l) = &s.second {
            let x = s.x_b;
            // A foot on the ground at the first sample did not touch down: no lag from it.
            let later = self.samples > 0;
            let second = self.second.get_or_insert_with(SecondLeg::new);
            if later && s.stance && !self.stance {
                second.first_touched_down(s.t);
            }
            if l.stance && !second.stance {
                second.phase_start_x = x;
                if later && second.first_touchdown.is_some() && second.pending_len < PENDING {
                    second.pending[second.pending_len] = s.t;
                    second.pending_len += 1;
                }
            }
            if !l.stance && second.stance && x - second.phase_start_x > MIN_STEP {
                second.steps += 1;
            }
            second.stance = l.stance;
            second.stance_samples += u64::from(l.stance);
            second.both_samples += u64::from(l.stance && s.stance);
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
