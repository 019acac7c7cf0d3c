//! The gait descriptors of one rollout, tallied sample by sample beside its costs: duty
//! factor, stride frequency and step length of the first leg; for two legs the second leg's
//! duty factor and the phase lag of its touchdowns. The same definitions, and the same bits,
//! as `gait::MetricsSink` computes over a trace (`crates/gait/src/metrics.rs`).

use lanes::{Lane, LaneMask};

use crate::rollout::MAX_LANES;

/// A stance phase counts as a step when the body moves forward by more than this (m).
const MIN_STEP: f64 = 1e-4;

/// The second leg's touchdowns kept within one of the first leg's strides.
const PENDING: usize = 8;

/// What one rollout's samples say of its gait.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Descriptors {
    /// Fraction of samples the first leg is in stance, in `[0, 1]`.
    pub duty_factor: f64,
    /// The first leg's steps (stance phases in which the body moved forward by more than
    /// 0.1 mm) per second of simulated time (Hz).
    pub stride_frequency: f64,
    /// The body's mean forward travel per step (m); 0 without steps.
    pub step_length: f64,
    /// Fraction of samples the second leg is in stance (`None` for one leg).
    pub second_duty_factor: Option<f64>,
    /// The circular mean phase lag of the second leg's touchdowns after the first leg's, as
    /// a fraction of the first leg's stride, in `[0, 1)`; `None` for one leg or without a
    /// touchdown of the second leg within a stride of the first.
    pub phase_lag: Option<f64>,
}

/// Running counts for [`Descriptors`], fed samples `k = 0..=N` in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescriptorTally {
    dt: f64,
    samples: u64,
    stance_samples: u64,
    stance: bool,
    x: f64,
    phase_start_x: f64,
    steps: u64,
    step_travel: f64,
    second: Option<SecondLeg>,
}

/// The second leg's counts, as `gait::MetricsSink` keeps them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SecondLeg {
    stance: bool,
    stance_samples: u64,
    first_touchdown: Option<f64>,
    pending: [f64; PENDING],
    pending_len: usize,
    cos: f64,
    sin: f64,
    lags: u64,
}

impl DescriptorTally {
    /// No samples yet, sample `k` at time `k · dt` (s).
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            samples: 0,
            stance_samples: 0,
            stance: false,
            x: 0.0,
            phase_start_x: 0.0,
            steps: 0,
            step_travel: 0.0,
            second: None,
        }
    }

    /// Adds the next sample of a one-leg robot: the foot's stance and the body's `x_b`.
    #[inline]
    pub fn push(&mut self, stance: bool, x_b: f64) {
        if stance && !self.stance {
            self.phase_start_x = x_b;
        }
        self.x = x_b;
        if !stance && self.stance {
            self.close_phase();
        }
        self.stance = stance;
        self.samples += 1;
        self.stance_samples += u64::from(stance);
    }

    /// Adds the next sample of a two-leg robot: each foot's stance and the carriage's `x_b`.
    #[inline]
    pub fn push_two(&mut self, stance: bool, second: bool, x_b: f64) {
        let later = self.samples > 0;
        let t = self.samples as f64 * self.dt;
        let touched_down = stance && !self.stance;
        let leg = self.second.get_or_insert_with(SecondLeg::new);
        if later && touched_down {
            leg.first_touched_down(t);
        }
        if second
            && !leg.stance
            && later
            && leg.first_touchdown.is_some()
            && leg.pending_len < PENDING
        {
            leg.pending[leg.pending_len] = t;
            leg.pending_len += 1;
        }
        leg.stance = second;
        leg.stance_samples += u64::from(second);
        self.push(stance, x_b);
    }

    fn close_phase(&mut self) {
        let travel = self.x - self.phase_start_x;
        if travel > MIN_STEP {
            self.steps += 1;
            self.step_travel += travel;
        }
    }

    /// The descriptors of the samples so far (a stance phase still open counts as closed).
    pub fn descriptors(&self) -> Descriptors {
        let mut open = *self;
        if open.stance {
            open.close_phase();
        }
        let per = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        // The first sample is at t = 0, the last at (samples - 1) dt.
        let duration = self.samples.saturating_sub(1) as f64 * self.dt;
        Descriptors {
            duty_factor: per(self.stance_samples as f64, self.samples as f64),
            stride_frequency: per(open.steps as f64, duration),
            step_length: per(open.step_travel, open.steps as f64),
            second_duty_factor: self
                .second
                .map(|l| per(l.stance_samples as f64, self.samples as f64)),
            phase_lag: self.second.and_then(|l| {
                let lag = libm::atan2(l.sin, l.cos) / core::f64::consts::TAU;
                (l.lags > 0).then_some(if lag < 0.0 { lag + 1.0 } else { lag })
            }),
        }
    }
}

impl SecondLeg {
    fn new() -> Self {
        Self {
            stance: false,
            stance_samples: 0,
            first_touchdown: None,
            pending: [0.0; PENDING],
            pending_len: 0,
            cos: 0.0,
            sin: 0.0,
            lags: 0,
        }
    }

    /// The first leg touched down at `t`: the second leg's touchdowns since its last one get
    /// their lags as fractions of this stride.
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

/// One [`DescriptorTally`] per lane of a batch.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TallyLanes {
    pub(crate) tallies: [DescriptorTally; MAX_LANES],
    lanes: usize,
}

impl TallyLanes {
    /// Tallies for the first `lanes` lanes.
    pub(crate) fn new(dt: f64, lanes: usize) -> Self {
        Self {
            tallies: [DescriptorTally::new(dt); MAX_LANES],
            lanes: lanes.min(MAX_LANES),
        }
    }

    /// Each tallied lane's descriptors into `out` (lane `i` into `out[i]`).
    pub(crate) fn write(&self, out: &mut [Descriptors]) {
        for (slot, t) in out.iter_mut().zip(&self.tallies[..self.lanes]) {
            *slot = t.descriptors();
        }
    }

    /// Adds each lane's sample of a one-leg robot.
    #[inline(always)]
    pub(crate) fn push<L: Lane>(&mut self, stance: L::Mask, x_b: L) {
        for (i, t) in self.tallies[..self.lanes.min(L::LANES)]
            .iter_mut()
            .enumerate()
        {
            t.push(stance.lane(i), x_b.lane(i));
        }
    }

    /// Adds each lane's sample of a two-leg robot.
    #[inline(always)]
    pub(crate) fn push_two<L: Lane>(&mut self, stance: [L::Mask; 2], x_b: L) {
        for (i, t) in self.tallies[..self.lanes.min(L::LANES)]
            .iter_mut()
            .enumerate()
        {
            t.push_two(stance[0].lane(i), stance[1].lane(i), x_b.lane(i));
        }
    }
}
