//! Intelligent Trial and Error (Cully, Clune, Tarapore and Mouret 2015, "Robots that can
//! adapt like animals"): adaptation on the robot by a search of a map of gaits made in
//! simulation.
//!
//! Each point of the map is a gait with its descriptor (in the unit box) and the performance
//! the simulation gave it (higher is better). A Gaussian process over the descriptor space has
//! that simulated performance as its prior mean and a Matérn 5/2 kernel; every trial on the
//! robot is an observation. The next gait tried is the map's point with the highest upper
//! confidence bound `μ + κσ`; the search stops when a trial reaches `stop_fraction` of the
//! highest posterior mean over the map (Cully's 90 %), or when the caller's budget is spent.
//!
//! Performance is scaled by the largest magnitude of the map's prior, so the kernel's unit
//! signal variance and the defaults (Cully's: length scale 0.4, noise 10⁻³, κ = 0.05) mean the
//! same whatever the performance's units. Everything is deterministic (ties go to the lower
//! index) and the whole state serialises, so a resumed search asks for the same gaits.
//!
//! The Gaussian process is written out here over `nalgebra` (a Cholesky factor of the
//! observations' kernel matrix, a few dozen trials at most) rather than taken from a crate:
//! the model is the textbook one with fixed hyperparameters, which no crate makes shorter,
//! and its tests check it against the closed forms of one and two observations.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::GaError;

/// The most points a map may have.
pub const MAX_ITE_POINTS: usize = 1_000_000;
/// The most observations a search may hold (its kernel matrix is that squared).
pub const MAX_ITE_OBSERVATIONS: usize = 2_000;

/// Intelligent Trial and Error's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IteConfig {
    /// The Matérn 5/2 kernel's length scale, in the unit descriptor box (Cully: 0.4).
    pub length_scale: f64,
    /// The observations' noise variance, in the scaled performance's units squared (Cully:
    /// 0.001).
    pub noise: f64,
    /// The upper confidence bound's weight of the posterior standard deviation (Cully: 0.05).
    pub kappa: f64,
    /// The search stops when a trial reaches this fraction of the highest posterior mean
    /// (Cully: 0.9). Above 1 only a trial that beats every prediction by that factor stops
    /// it: the budget decides.
    pub stop_fraction: f64,
}

impl Default for IteConfig {
    fn default() -> Self {
        Self {
            length_scale: 0.4,
            noise: 1e-3,
            kappa: 0.05,
            stop_fraction: 0.9,
        }
    }
}

impl IteConfig {
    /// Checks every setting.
    ///
    /// # Errors
    /// [`GaError::InvalidParameter`] naming the setting out of range.
    pub fn validate(&self) -> Result<(), GaError> {
        let check = |name: &'static str, value: f64, ok: bool, expected: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(GaError::InvalidParameter {
                    name,
                    value,
                    expected,
                })
            }
        };
        let l = self.length_scale;
        check(
            "length_scale",
            l,
            l.is_finite() && l > 0.0 && l <= 100.0,
            "a length in the unit descriptor box, 0 < length_scale <= 100",
        )?;
        let n = self.noise;
        check(
            "noise",
            n,
            n.is_finite() && (1e-12..=1.0).contains(&n),
            "a variance 1e-12 <= noise <= 1 (the performance is scaled to about 1)",
        )?;
        let k = self.kappa;
        check(
            "kappa",
            k,
            k.is_finite() && (0.0..=100.0).contains(&k),
            "0 <= kappa <= 100",
        )?;
        let s = self.stop_fraction;
        check(
            "stop_fraction",
            s,
            s.is_finite() && s > 0.0 && s <= 1e6,
            "a fraction 0 < stop_fraction <= 1 (above 1, up to 1e6: no early stop)",
        )
    }
}

/// One trial's result: the map's point tried and the performance measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observation {
    /// The point's index in the map.
    pub point: usize,
    /// The performance measured (the caller's units; higher is better).
    pub performance: f64,
}

/// The posterior at one point of the map, in the caller's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posterior {
    /// The mean.
    pub mean: f64,
    /// The standard deviation.
    pub sd: f64,
}

/// A search of a map by Intelligent Trial and Error: see the module's docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ite {
    config: IteConfig,
    /// Every point's descriptor, in the unit box.
    points: Vec<Vec<f64>>,
    /// Every point's simulated performance.
    prior: Vec<f64>,
    /// The trials so far, in order.
    observations: Vec<Observation>,
}

impl Ite {
    /// A search of the map whose points have descriptors `points` (each in `[0, 1]` per
    /// dimension) and simulated performances `prior` (higher is better).
    ///
    /// # Errors
    /// An invalid setting, no points, points of different dimensions or outside the unit box,
    /// a prior that is not one finite number per point.
    pub fn new(points: Vec<Vec<f64>>, prior: Vec<f64>, config: IteConfig) -> Result<Self, GaError> {
        let ite = Self {
            config,
            points,
            prior,
            observations: Vec::new(),
        };
        ite.validate()?;
        Ok(ite)
    }

    /// Checks the whole state (after it was read from a checkpoint).
    ///
    /// # Errors
    /// As [`Ite::new`], and observations of points the map does not have or that are not
    /// finite.
    pub fn validate(&self) -> Result<(), GaError> {
        let bad = |m: String| Err(GaError::Adaptation(m));
        self.config.validate()?;
        let n = self.points.len();
        if n == 0 || n > MAX_ITE_POINTS {
            return bad(format!(
                "the map has {n} points: it needs from 1 to {MAX_ITE_POINTS}"
            ));
        }
        if self.prior.len() != n {
            return bad(format!(
                "{} prior performances for {n} points: one per point",
                self.prior.len()
            ));
        }
        let dims = self.points[0].len();
        if dims == 0 {
            return bad("the points have no descriptor".into());
        }
        for (i, p) in self.points.iter().enumerate() {
            if p.len() != dims {
                return bad(format!(
                    "point {i} has {} descriptors, point 0 has {dims}",
                    p.len()
                ));
            }
            if !p.iter().all(|x| (0.0..=1.0).contains(x)) {
                return bad(format!(
                    "point {i}'s descriptor {p:?} is outside the unit box [0, 1]^{dims}"
                ));
            }
        }
        if let Some(i) = self.prior.iter().position(|p| !p.is_finite()) {
            return bad(format!(
                "point {i}'s prior performance {} is not finite",
                self.prior[i]
            ));
        }
        if self.observations.len() > MAX_ITE_OBSERVATIONS {
            return bad(format!(
                "{} observations: at most {MAX_ITE_OBSERVATIONS}",
                self.observations.len()
            ));
        }
        for (k, o) in self.observations.iter().enumerate() {
            if o.point >= n || !o.performance.is_finite() {
                return bad(format!(
                    "observation {k} (point {}, performance {}) is not of a point of the map \
                     with a finite performance",
                    o.point, o.performance
                ));
            }
        }
        Ok(())
    }

    /// The settings.
    pub fn config(&self) -> &IteConfig {
        &self.config
    }

    /// The number of points in the map.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the map is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The points' simulated performances.
    pub fn prior(&self) -> &[f64] {
        &self.prior
    }

    /// The trials so far.
    pub fn observations(&self) -> &[Observation] {
        &self.observations
    }

    /// Books a trial of point `point` that measured `performance`.
    ///
    /// # Errors
    /// A point the map does not have, a performance that is not finite, too many trials.
    pub fn tell(&mut self, point: usize, performance: f64) -> Result<(), GaError> {
        if point >= self.points.len() || !performance.is_finite() {
            return Err(GaError::Adaptation(format!(
                "a trial of point {point} measured {performance}: a point of the map's {} and \
                 a finite performance (a failed trial: tell the worst performance it could \
                 have)",
                self.points.len()
            )));
        }
        if self.observations.len() >= MAX_ITE_OBSERVATIONS {
            return Err(GaError::Adaptation(format!(
                "at most {MAX_ITE_OBSERVATIONS} trials"
            )));
        }
        self.observations.push(Observation { point, performance });
        Ok(())
    }

    /// The best trial so far.
    pub fn best(&self) -> Option<Observation> {
        self.observations
            .iter()
            .copied()
            .reduce(|a, b| if b.performance > a.performance { b } else { a })
    }

    /// The scale performance is divided by: the largest magnitude of the prior (1 when the
    /// prior is all zero).
    fn scale(&self) -> f64 {
        let m = self.prior.iter().fold(0.0_f64, |m, p| m.max(p.abs()));
        if m > 0.0 { m } else { 1.0 }
    }

    /// The Matérn 5/2 kernel between two points (unit signal variance).
    fn kernel(&self, a: &[f64], b: &[f64]) -> f64 {
        let d2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        let r = 5.0_f64.sqrt() * d2.sqrt() / self.config.length_scale;
        (1.0 + r + r * r / 3.0) * (-r).exp()
    }

    /// The posterior at every point of the map, in the caller's units.
    pub fn posterior(&self) -> Vec<Posterior> {
        let scale = self.scale();
        let obs = &self.observations;
        // Without a trial, or should the factorisation fail, the prior itself.
        let prior_only = || {
            self.prior
                .iter()
                .map(|&p| Posterior { mean: p, sd: scale })
                .collect()
        };
        if obs.is_empty() {
            return prior_only();
        }
        let n = obs.len();
        let at = |o: &Observation| &self.points[o.point];
        let k = DMatrix::from_fn(n, n, |i, j| {
            self.kernel(at(&obs[i]), at(&obs[j])) + if i == j { self.config.noise } else { 0.0 }
        });
        // K + σ²I is positive definite for σ² > 0 (the kernel is positive semi-definite).
        let Some(chol) = k.cholesky() else {
            return prior_only();
        };
        let residual = DVector::from_iterator(
            n,
            obs.iter()
                .map(|o| (o.performance - self.prior[o.point]) / scale),
        );
        let alpha = chol.solve(&residual);
        self.points
            .iter()
            .zip(&self.prior)
            .map(|(p, &prior)| {
                let kx = DVector::from_iterator(n, obs.iter().map(|o| self.kernel(p, at(o))));
                let mean = prior / scale + kx.dot(&alpha);
                let v = chol.solve(&kx);
                let var = (1.0 - kx.dot(&v)).max(0.0);
                Posterior {
                    mean: mean * scale,
                    sd: var.sqrt() * scale,
                }
            })
            .collect()
    }

    /// The point to try next: the highest `μ + κσ` (the lowest index of a tie).
    pub fn next(&self) -> usize {
        let kappa = self.config.kappa;
        let mut best = (0, f64::NEG_INFINITY);
        for (i, p) in self.posterior().iter().enumerate() {
            let ucb = p.mean + kappa * p.sd;
            if ucb > best.1 {
                best = (i, ucb);
            }
        }
        best.0
    }

    /// Whether the search is done: a trial reached `stop_fraction` of the highest posterior
    /// mean (when that mean is not above 0, a trial that reached it).
    pub fn done(&self) -> bool {
        let Some(best) = self.best() else {
            return false;
        };
        let top = self
            .posterior()
            .iter()
            .fold(f64::NEG_INFINITY, |m, p| m.max(p.mean));
        let target = if top > 0.0 {
            self.config.stop_fraction * top
        } else {
            top
        };
        best.performance >= target
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matern(d: f64, l: f64) -> f64 {
        let r = 5.0_f64.sqrt() * d / l;
        (1.0 + r + r * r / 3.0) * (-r).exp()
    }

    fn line(n: usize) -> Vec<Vec<f64>> {
        (0..n).map(|i| vec![i as f64 / (n - 1) as f64]).collect()
    }

    #[test]
    fn without_trials_the_posterior_is_the_prior_and_the_best_prior_is_tried_first() {
        let prior = vec![1.0, 3.0, 2.0, 3.0];
        let ite = Ite::new(line(4), prior.clone(), IteConfig::default()).unwrap();
        let post = ite.posterior();
        assert_eq!(post.iter().map(|p| p.mean).collect::<Vec<_>>(), prior);
        assert!(post.iter().all(|p| p.sd == 3.0));
        assert_eq!(ite.next(), 1, "a tie goes to the lower index");
        assert!(!ite.done());
    }

    #[test]
    fn one_observation_matches_the_closed_form() {
        let c = IteConfig::default();
        let prior = vec![2.0, 1.0, 0.5, -1.0, 0.0];
        let mut ite = Ite::new(line(5), prior.clone(), c).unwrap();
        ite.tell(0, 0.5).unwrap();
        let s = 2.0; // the prior's largest magnitude
        let r = (0.5 - 2.0) / s;
        for (i, p) in ite.posterior().iter().enumerate() {
            let k = matern(i as f64 / 4.0, c.length_scale);
            let mean = prior[i] + s * k * r / (1.0 + c.noise);
            let sd = s * (1.0 - k * k / (1.0 + c.noise)).sqrt();
            assert!((p.mean - mean).abs() < 1e-12, "{i}: {} vs {mean}", p.mean);
            assert!((p.sd - sd).abs() < 1e-12, "{i}: {} vs {sd}", p.sd);
        }
    }

    #[test]
    fn two_observations_match_the_closed_form() {
        let c = IteConfig {
            length_scale: 0.3,
            noise: 0.01,
            ..IteConfig::default()
        };
        let pts = vec![
            vec![0.1, 0.2],
            vec![0.5, 0.5],
            vec![0.9, 0.4],
            vec![0.3, 0.8],
        ];
        let prior = vec![1.0, 0.8, 0.2, 0.6];
        let mut ite = Ite::new(pts.clone(), prior.clone(), c).unwrap();
        ite.tell(0, 0.3).unwrap();
        ite.tell(2, 0.9).unwrap();
        let dist = |a: &[f64], b: &[f64]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let k01 = matern(dist(&pts[0], &pts[2]), 0.3);
        let (a, b, d) = (1.0 + c.noise, k01, 1.0 + c.noise);
        let det = a * d - b * b;
        let inv = [[d / det, -b / det], [-b / det, a / det]];
        let y = [0.3 - 1.0, 0.9 - 0.2]; // the scale is 1
        for (i, p) in ite.posterior().iter().enumerate() {
            let kx = [
                matern(dist(&pts[i], &pts[0]), 0.3),
                matern(dist(&pts[i], &pts[2]), 0.3),
            ];
            let w = [
                inv[0][0] * kx[0] + inv[0][1] * kx[1],
                inv[1][0] * kx[0] + inv[1][1] * kx[1],
            ];
            let mean = prior[i] + w[0] * y[0] + w[1] * y[1];
            let var = 1.0 - (w[0] * kx[0] + w[1] * kx[1]);
            assert!((p.mean - mean).abs() < 1e-12, "{i}");
            assert!((p.sd - var.max(0.0).sqrt()).abs() < 1e-9, "{i}");
        }
    }

    #[test]
    fn a_disappointing_trial_moves_the_search_away_and_a_good_one_stops_it() {
        // Two bumps in the prior; the better one fails on the "robot".
        let n = 21;
        let pts = line(n);
        let prior: Vec<f64> = pts
            .iter()
            .map(|p| {
                let x = p[0];
                (-(x - 0.2).powi(2) / 0.005).exp() + 0.8 * (-(x - 0.8).powi(2) / 0.005).exp()
            })
            .collect();
        let robot = |i: usize| {
            if pts[i][0] < 0.5 {
                0.1 * prior[i]
            } else {
                prior[i]
            }
        };
        let mut ite = Ite::new(pts.clone(), prior.clone(), IteConfig::default()).unwrap();
        let first = ite.next();
        assert_eq!(first, 4, "the prior's best, x = 0.2");
        ite.tell(first, robot(first)).unwrap();
        assert!(!ite.done());
        let mut tried = vec![first];
        while !ite.done() && tried.len() < 10 {
            let i = ite.next();
            ite.tell(i, robot(i)).unwrap();
            tried.push(i);
        }
        assert!(ite.done(), "tried {tried:?}");
        let best = ite.best().unwrap();
        assert!(pts[best.point][0] > 0.5, "{tried:?}");
        assert!(tried.len() <= 4, "{tried:?}");
    }

    #[test]
    fn the_state_round_trips_and_bad_input_is_refused() {
        let mut ite = Ite::new(line(3), vec![1.0, 2.0, 3.0], IteConfig::default()).unwrap();
        ite.tell(2, 1.5).unwrap();
        let json = serde_json::to_string(&ite).unwrap();
        let back: Ite = serde_json::from_str(&json).unwrap();
        back.validate().unwrap();
        assert_eq!(back, ite);
        assert_eq!(back.next(), ite.next());
        assert!(ite.tell(3, 1.0).is_err());
        assert!(ite.tell(0, f64::NAN).is_err());
        assert!(Ite::new(vec![vec![1.5]], vec![1.0], IteConfig::default()).is_err());
        assert!(Ite::new(line(2), vec![1.0], IteConfig::default()).is_err());
        assert!(Ite::new(Vec::new(), Vec::new(), IteConfig::default()).is_err());
        let bad = IteConfig {
            stop_fraction: 0.0,
            ..IteConfig::default()
        };
        assert!(matches!(
            Ite::new(line(2), vec![1.0, 2.0], bad),
            Err(GaError::InvalidParameter {
                name: "stop_fraction",
                ..
            })
        ));
    }
}
