//! The replay of a log on a candidate bench, the residuals and the cost.

use std::time::Duration;

use bench_io::JointActuator;
use bench_io::mock::{MockBench, MockConfig, Plant, SensorParams};
use dynamics::Bench;

use crate::log::{Channels, Log};
use crate::{W_BODY, W_HIP, W_KNEE};

/// The controller's running median (`bench_io::controller`'s `Median`: the upper median of
/// the last `window` values pushed).
pub(crate) struct Median {
    window: usize,
    ring: Vec<f64>,
    scratch: Vec<f64>,
    next: usize,
}

impl Median {
    pub(crate) fn new(window: usize) -> Self {
        let window = window.max(1);
        Self {
            window,
            ring: Vec::with_capacity(window),
            scratch: Vec::with_capacity(window),
            next: 0,
        }
    }

    pub(crate) fn push(&mut self, x: f64) -> f64 {
        if self.ring.len() < self.window {
            self.ring.push(x);
        } else if let Some(slot) = self.ring.get_mut(self.next) {
            *slot = x;
        }
        self.next = (self.next + 1) % self.window;
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.ring);
        self.scratch.sort_unstable_by(f64::total_cmp);
        self.scratch
            .get(self.scratch.len() / 2)
            .copied()
            .unwrap_or(f64::NAN)
    }
}

/// Why a replay failed.
#[derive(Debug)]
pub(crate) enum ReplayError {
    /// The bench cannot be simulated (its validation, its frame).
    Model(String),
    /// A logged command the calibration refuses.
    Command { cycle: usize, error: String },
    /// The model's state went non-finite at this cycle: the bench cannot be replayed (a
    /// diverged replay is no fit, never a perfect one).
    Diverged { cycle: usize },
}

/// One log replayed on one bench: the residuals' sums.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fit {
    /// Body: cycles compared, the squared residuals about their mean, that mean (the offset).
    pub(crate) nx: usize,
    pub(crate) sse_x: f64,
    pub(crate) offset_x: f64,
    pub(crate) nh: usize,
    pub(crate) sse_hip: f64,
    pub(crate) nk: usize,
    pub(crate) sse_knee: f64,
    /// The predicted distance walked (same cycles as [`Log::logged_distance`]).
    pub(crate) distance: Option<f64>,
}

/// Replays `log`'s commands on `bench`.
pub(crate) fn replay(log: &Log, bench: &Bench) -> Result<Fit, ReplayError> {
    let mut config = MockConfig::for_protocol(log.protocol, 0);
    config.sensors = SensorParams::noiseless();
    config.plant = Plant::Dynamic(*bench);
    config.initial_x_b_m = log.x0;
    let mut mock =
        MockBench::new(log.cal, config).map_err(|e| ReplayError::Model(e.to_string()))?;
    // Power-up, as `run` does it: the safe pose, then torque on.
    mock.write_angles(log.cal.safe_pose.angles())
        .and_then(|()| mock.enable_torque())
        .map_err(|e| ReplayError::Model(e.to_string()))?;
    let mut now = log.cycles.first().map_or(0, |c| c.t_ns);
    let mut median = Median::new(log.median_window);
    let mut x_est = f64::NAN;
    let mut held = log.x0;
    let (mut sum_d, mut sum_d2) = (0.0, 0.0);
    let mut fit = Fit::default();
    // The predicted body estimate summed over the two ends' cycles where the log has one.
    let mut ends = [(0.0, 0usize); 2];
    for (k, c) in log.cycles.iter().enumerate() {
        if c.t_ns > now {
            mock.advance(Duration::from_nanos(c.t_ns - now));
            now = c.t_ns;
        }
        let q = mock.measured_angles();
        if !(q.hip.is_finite() && q.knee.is_finite() && mock.x_b().is_finite()) {
            return Err(ReplayError::Diverged { cycle: k });
        }
        if c.ir_new {
            held = mock.x_b();
        }
        if c.ir {
            x_est = median.push(held);
        }
        if c.x_body.is_finite() {
            let d = x_est - c.x_body;
            sum_d += d;
            sum_d2 += d * d;
            fit.nx += 1;
        }
        if c.measured.hip.is_finite() {
            let r = q.hip - c.measured.hip;
            fit.sse_hip += r * r;
            fit.nh += 1;
        }
        if c.measured.knee.is_finite() {
            let r = q.knee - c.measured.knee;
            fit.sse_knee += r * r;
            fit.nk += 1;
        }
        if let Some(ranges) = &log.ends {
            for (end, range) in ends.iter_mut().zip(ranges) {
                if range.contains(&k) && c.x_body.is_finite() {
                    end.0 += x_est;
                    end.1 += 1;
                }
            }
        }
        mock.write_angles(c.cmd).map_err(|e| ReplayError::Command {
            cycle: k,
            error: e.to_string(),
        })?;
    }
    if fit.nx > 0 {
        let n = fit.nx as f64;
        fit.offset_x = sum_d / n;
        // Σ (d − d̄)² = Σ d² − n d̄², never below 0 by rounding.
        fit.sse_x = (sum_d2 - n * fit.offset_x * fit.offset_x).max(0.0);
    }
    fit.distance = log
        .ends
        .as_ref()
        .map(|_| ends[1].0 / ends[1].1 as f64 - ends[0].0 / ends[0].1 as f64);
    Ok(fit)
}

/// Every log replayed on one bench, and the cost.
pub(crate) struct Score {
    pub(crate) fits: Vec<Fit>,
    pub(crate) cost: f64,
}

/// The cost of `fits` of `logs`: Σ over channels of weight × pooled NMSE (channels without
/// data left out). NaN when a prediction went non-finite.
pub(crate) fn cost(logs: &[Log], fits: &[Fit]) -> f64 {
    let mut sse = Channels::default();
    let mut ss = Channels::default();
    for (log, fit) in logs.iter().zip(fits) {
        sse.x += fit.sse_x;
        sse.hip += fit.sse_hip;
        sse.knee += fit.sse_knee;
        if fit.nx > 0 {
            ss.x += log.ss.x;
        }
        if fit.nh > 0 {
            ss.hip += log.ss.hip;
        }
        if fit.nk > 0 {
            ss.knee += log.ss.knee;
        }
    }
    let term = |w: f64, sse: f64, ss: f64| if ss > 0.0 { w * sse / ss } else { 0.0 };
    term(W_BODY, sse.x, ss.x) + term(W_HIP, sse.hip, ss.hip) + term(W_KNEE, sse.knee, ss.knee)
}

pub(crate) fn score(logs: &[Log], bench: &Bench) -> Result<Score, (usize, ReplayError)> {
    let fits = logs
        .iter()
        .enumerate()
        .map(|(i, log)| replay(log, bench).map_err(|e| (i, e)))
        .collect::<Result<Vec<_>, _>>()?;
    let cost = cost(logs, &fits);
    Ok(Score { fits, cost })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_is_the_controllers() {
        let mut m = Median::new(3);
        assert_eq!(m.push(1.0), 1.0);
        // Two values: the upper one.
        assert_eq!(m.push(3.0), 3.0);
        assert_eq!(m.push(2.0), 2.0);
        assert_eq!(m.push(10.0), 3.0);
        assert_eq!(m.push(11.0), 10.0);
    }
}
