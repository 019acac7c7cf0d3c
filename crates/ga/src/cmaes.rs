//! CMA-ES, the (μ/μ_w, λ) covariance matrix adaptation evolution strategy
//! (Hansen's 2016 tutorial settings), in the unit-scaled space `[0, 1]^n`,
//! with optional IPOP restarts.
//!
//! Bounds: a sample that leaves the unit cube is mirrored back in (which is
//! also the genome handed out), and the distribution is updated with the
//! mirrored point, its step length in the `C^{-1/2}` metric cut to
//! `sqrt(n) + 2n/(n+2)` (Hansen's rule for injected solutions), so that
//! repaired points cannot blow up the step-size or covariance.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::bounds::{unit_to_genome, validate_bounds};
use crate::operators::{mirror_unit, standard_normal};
use crate::record::Record;
use crate::{
    Bound, ConstraintHandling, Evaluation, GaError, GenerationStats, Individual, Strategy,
};

/// Settings of CMA-ES. Every field has a default, so a TOML table may give
/// only the fields it changes; unknown fields are an error.
///
/// | field | default | why |
/// | --- | --- | --- |
/// | `population` | `None` = `4 + floor(3 ln n)` (11 for 12 genes) | Hansen's default λ, tuned for unimodal functions; restarts grow it for rugged ones |
/// | `initial_sigma` | 0.3 | a third of the unit box, so the first samples cover most of it |
/// | `constraints` | Deb's feasibility rules | CMA-ES only needs a ranking, and these rules need no weight |
/// | `max_restarts` | 8 | IPOP restarts start only once a run has converged, so they cost nothing before; they rescue multimodal problems |
/// | `population_growth` | 2 | λ doubles at each restart (IPOP-CMA-ES) |
/// | `tol_x` | 1e-12 | converged when every coordinate's step is below this (unit space) |
/// | `tol_fun` | 1e-12 | converged when recent best costs differ by less than this |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CmaEsConfig {
    /// Offspring per generation λ, `>= 2`; `None` for `4 + floor(3 ln n)`.
    pub population: Option<usize>,
    /// Initial step size in the unit-scaled space, finite and `> 0`.
    pub initial_sigma: f64,
    /// Constraint handling used for ranking.
    pub constraints: ConstraintHandling,
    /// How many times to restart with a larger population once a run has
    /// converged (0: never).
    pub max_restarts: u32,
    /// Factor λ is multiplied by at each restart, in `[1, 10]`.
    pub population_growth: f64,
    /// Restart when `sigma * sqrt(C_ii)` is below this for every `i`, `>= 0`.
    pub tol_x: f64,
    /// Restart when the best cost of the last `10 + ceil(30 n / λ)`
    /// generations and all costs of the latest lie within this range, `>= 0`.
    pub tol_fun: f64,
}

impl Default for CmaEsConfig {
    fn default() -> Self {
        Self {
            population: None,
            initial_sigma: 0.3,
            constraints: ConstraintHandling::default(),
            max_restarts: 8,
            population_growth: 2.0,
            tol_x: 1e-12,
            tol_fun: 1e-12,
        }
    }
}

impl CmaEsConfig {
    /// Checks every setting.
    ///
    /// # Errors
    /// [`GaError::PopulationTooSmall`], [`GaError::PopulationTooLarge`] or
    /// [`GaError::InvalidParameter`].
    pub fn validate(&self) -> Result<(), GaError> {
        if let Some(population) = self.population.filter(|&p| p < 2) {
            return Err(GaError::PopulationTooSmall { population });
        }
        if let Some(population) = self.population.filter(|&p| p > crate::MAX_POPULATION) {
            return Err(GaError::PopulationTooLarge {
                population,
                max: crate::MAX_POPULATION,
            });
        }
        let checks = [
            (
                "initial_sigma",
                self.initial_sigma,
                self.initial_sigma > 0.0,
                "a finite number > 0",
            ),
            (
                "population_growth",
                self.population_growth,
                (1.0..=10.0).contains(&self.population_growth),
                "a number in [1, 10]",
            ),
            (
                "tol_x",
                self.tol_x,
                self.tol_x >= 0.0,
                "a finite number >= 0",
            ),
            (
                "tol_fun",
                self.tol_fun,
                self.tol_fun >= 0.0,
                "a finite number >= 0",
            ),
        ];
        for (name, value, ok, expected) in checks {
            if !(ok && value.is_finite()) {
                return Err(GaError::InvalidParameter {
                    name,
                    value,
                    expected,
                });
            }
        }
        self.constraints.validate()
    }

    /// λ for `n` genes.
    fn lambda(&self, n: usize) -> usize {
        self.population
            .unwrap_or_else(|| 4 + libm::floor(3.0 * libm::log(n as f64)) as usize)
    }
}

/// Strategy constants derived from `n` and λ.
struct Params {
    mu: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
}

impl Params {
    fn new(n: usize, lambda: usize) -> Self {
        let nf = n as f64;
        let mu = (lambda / 2).max(1);
        let raw: Vec<f64> = (1..=mu)
            .map(|i| libm::log((lambda as f64 + 1.0) / 2.0) - libm::log(i as f64))
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Self {
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
        }
    }
}

/// The CMA-ES whole state. Serialisable (see
/// [`AnyStrategy::to_json`](crate::AnyStrategy::to_json)); a deserialised
/// CMA-ES continues exactly as the original.
///
/// Matrices are stored row-major as `n * n` vectors.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmaEs {
    config: CmaEsConfig,
    bounds: Vec<Bound>,
    rng: ChaCha8Rng,
    /// Offspring per generation in the current (re)start.
    lambda: usize,
    /// Restarts done so far.
    restarts: u32,
    /// Whether the next `ask` starts a fresh distribution.
    fresh: bool,
    /// Generations since the last (re)start.
    local_generation: u64,
    mean: Vec<f64>,
    sigma: f64,
    cov: Vec<f64>,
    /// Eigenvectors of `cov` (columns), row-major.
    eigvecs: Vec<f64>,
    /// Square roots of the eigenvalues of `cov`.
    axis: Vec<f64>,
    path_sigma: Vec<f64>,
    path_c: Vec<f64>,
    /// Best cost of each recent generation, for `tol_fun`.
    recent_best: Vec<f64>,
    /// The batch in unit space and as genomes, valid while `asked`.
    pending_unit: Vec<Vec<f64>>,
    pending: Vec<Vec<f64>>,
    asked: bool,
    population: Vec<Individual>,
    record: Record,
}

impl CmaEs {
    /// A CMA-ES over `bounds`, all of whose randomness comes from a ChaCha8
    /// RNG seeded with `seed`. The first mean is drawn uniformly in the unit
    /// cube.
    ///
    /// # Errors
    /// Any error of [`CmaEsConfig::validate`] or
    /// [`validate_bounds`](crate::validate_bounds).
    pub fn new(config: CmaEsConfig, bounds: Vec<Bound>, seed: u64) -> Result<Self, GaError> {
        config.validate()?;
        validate_bounds(&bounds)?;
        let lambda = config.lambda(bounds.len());
        Ok(Self {
            config,
            bounds,
            rng: ChaCha8Rng::seed_from_u64(seed),
            lambda,
            restarts: 0,
            fresh: true,
            local_generation: 0,
            mean: Vec::new(),
            sigma: 0.0,
            cov: Vec::new(),
            eigvecs: Vec::new(),
            axis: Vec::new(),
            path_sigma: Vec::new(),
            path_c: Vec::new(),
            recent_best: Vec::new(),
            pending_unit: Vec::new(),
            pending: Vec::new(),
            asked: false,
            population: Vec::new(),
            record: Record::default(),
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &CmaEsConfig {
        &self.config
    }

    /// The current step size (unit-scaled space).
    #[must_use]
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The current distribution mean as a genome (empty before the first ask).
    #[must_use]
    pub fn mean(&self) -> Vec<f64> {
        unit_to_genome(&self.bounds, &self.mean)
    }

    /// Offspring per generation in the current (re)start.
    #[must_use]
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// IPOP restarts done so far.
    #[must_use]
    pub fn restarts(&self) -> u32 {
        self.restarts
    }

    /// Checks a deserialised state: settings, bounds and vector sizes.
    ///
    /// # Errors
    /// The configuration errors, or [`GaError::Checkpoint`].
    pub fn validate_state(&self) -> Result<(), GaError> {
        self.config.validate()?;
        validate_bounds(&self.bounds)?;
        let n = self.bounds.len();
        let sizes_ok = self.fresh
            || (self.mean.len() == n
                && self.cov.len() == n * n
                && self.eigvecs.len() == n * n
                && self.axis.len() == n
                && self.path_sigma.len() == n
                && self.path_c.len() == n);
        let batch_ok = self.pending_unit.len() == self.pending.len()
            && self
                .pending
                .iter()
                .chain(&self.pending_unit)
                .all(|g| g.len() == n);
        if self.lambda > crate::MAX_POPULATION {
            return Err(GaError::PopulationTooLarge {
                population: self.lambda,
                max: crate::MAX_POPULATION,
            });
        }
        if !sizes_ok || !batch_ok || self.lambda < 2 {
            return Err(GaError::Checkpoint(format!(
                "CMA-ES state does not fit {n} genes and lambda = {}",
                self.lambda
            )));
        }
        Ok(())
    }

    /// Starts a fresh distribution: random mean, initial sigma, identity
    /// covariance.
    fn start(&mut self) {
        let n = self.bounds.len();
        let mean = (0..n).map(|_| self.rng.random::<f64>()).collect();
        self.start_at(mean);
    }

    /// Starts a fresh distribution at `mean` (unit space, `n` values in
    /// `[0, 1]`): initial sigma, identity covariance.
    pub(crate) fn start_at(&mut self, mean: Vec<f64>) {
        let n = self.bounds.len();
        self.mean = mean;
        self.sigma = self.config.initial_sigma;
        let identity = DMatrix::<f64>::identity(n, n);
        self.cov = row_major(&identity);
        self.eigvecs = row_major(&identity);
        self.axis = vec![1.0; n];
        self.path_sigma = vec![0.0; n];
        self.path_c = vec![0.0; n];
        self.recent_best.clear();
        self.local_generation = 0;
        self.fresh = false;
    }

    /// `C^{-1/2} y = B D^{-1} B^T y`.
    fn inv_sqrt_c(&self, b: &DMatrix<f64>, y: &DVector<f64>) -> DVector<f64> {
        let mut t = b.tr_mul(y);
        t.iter_mut().zip(&self.axis).for_each(|(t, d)| *t /= d);
        b * t
    }

    /// Updates mean, paths, covariance and step size from the ranked batch.
    ///
    /// Only valid samples are recombined: with fewer than μ valid ones the
    /// leading weights are renormalised over them; with none, the
    /// distribution stays as it is.
    fn update(&mut self, order: &[usize], evaluations: &[Evaluation]) {
        let mu = Params::new(self.bounds.len(), self.lambda).mu;
        let valid = order
            .iter()
            .take(mu)
            .filter(|&&i| evaluations[i].is_valid())
            .count();
        self.update_with_parents(order, valid);
    }

    /// [`update`](Self::update) recombining the first `parents` of `order`
    /// (at most μ; the leading weights renormalised over fewer).
    fn update_with_parents(&mut self, order: &[usize], parents: usize) {
        let n = self.bounds.len();
        let mut p = Params::new(n, self.lambda);
        let valid = parents.min(p.mu);
        if valid == 0 {
            self.local_generation += 1;
            return;
        }
        if valid < p.mu {
            p.weights.truncate(valid);
            let sum: f64 = p.weights.iter().sum();
            p.weights.iter_mut().for_each(|w| *w /= sum);
            p.mu_eff = 1.0 / p.weights.iter().map(|w| w * w).sum::<f64>();
            p.mu = valid;
        }
        let b = DMatrix::from_row_slice(n, n, &self.eigvecs);
        let mean_old = DVector::from_column_slice(&self.mean);
        let cap = (n as f64).sqrt() + 2.0 * n as f64 / (n as f64 + 2.0);
        let mut steps = Vec::with_capacity(p.mu);
        for &i in order.iter().take(p.mu) {
            let x = DVector::from_column_slice(&self.pending_unit[i]);
            let mut y = (x - &mean_old) / self.sigma;
            let norm = self.inv_sqrt_c(&b, &y).norm();
            if norm > cap {
                y *= cap / norm;
            }
            steps.push(y);
        }
        let mut y_w = DVector::zeros(n);
        for (w, y) in p.weights.iter().zip(&steps) {
            y_w.axpy(*w, y, 1.0);
        }
        let mean = &mean_old + &y_w * self.sigma;
        self.mean = mean.iter().map(|m| m.clamp(0.0, 1.0)).collect();

        let whitened = self.inv_sqrt_c(&b, &y_w);
        let mut ps = DVector::from_column_slice(&self.path_sigma);
        ps = ps * (1.0 - p.c_sigma) + whitened * (p.c_sigma * (2.0 - p.c_sigma) * p.mu_eff).sqrt();
        let generation = self.local_generation as f64 + 1.0;
        let ps_norm = ps.norm();
        let correction = (1.0 - libm::pow(1.0 - p.c_sigma, 2.0 * generation)).sqrt();
        let h_sigma = ps_norm / correction / p.chi_n < 1.4 + 2.0 / (n as f64 + 1.0);
        let h = if h_sigma { 1.0 } else { 0.0 };
        let mut pc = DVector::from_column_slice(&self.path_c);
        pc = pc * (1.0 - p.c_c) + &y_w * (h * (p.c_c * (2.0 - p.c_c) * p.mu_eff).sqrt());

        let c_old = DMatrix::from_row_slice(n, n, &self.cov);
        let mut c = &c_old * (1.0 - p.c_1 - p.c_mu);
        c += (&pc * pc.transpose() + &c_old * ((1.0 - h) * p.c_c * (2.0 - p.c_c))) * p.c_1;
        for (w, y) in p.weights.iter().zip(&steps) {
            c += (y * y.transpose()) * (p.c_mu * w);
        }
        let c = (&c + c.transpose()) * 0.5;
        self.sigma *= libm::exp((p.c_sigma / p.d_sigma) * (ps_norm / p.chi_n - 1.0));
        self.path_sigma = ps.iter().copied().collect();
        self.path_c = pc.iter().copied().collect();
        self.cov = row_major(&c);
        if c.iter().all(|v| v.is_finite()) {
            let eigen = SymmetricEigen::new(c);
            let largest = eigen.eigenvalues.iter().fold(0.0_f64, |a, &v| a.max(v));
            let floor = (largest * 1e-20).max(f64::MIN_POSITIVE);
            self.eigvecs = row_major(&eigen.eigenvectors);
            self.axis = eigen
                .eigenvalues
                .iter()
                .map(|&v| v.max(floor).sqrt())
                .collect();
        }
        self.local_generation += 1;
    }

    /// Whether the current run has converged or broken down.
    fn should_restart(&self, evaluations: &[Evaluation], best_cost: f64) -> bool {
        self.converged() || self.flat(evaluations, best_cost)
    }

    /// Whether the distribution has broken down (non-finite numbers), shrunk
    /// below `tol_x`, or become ill-conditioned or too wide.
    fn converged(&self) -> bool {
        let n = self.bounds.len();
        let numbers_ok = self.sigma.is_finite()
            && self
                .cov
                .iter()
                .chain(&self.mean)
                .chain(&self.axis)
                .all(|v| v.is_finite());
        if !numbers_ok {
            return true;
        }
        let tol_x =
            (0..n).all(|i| self.sigma * self.cov[i * n + i].max(0.0).sqrt() < self.config.tol_x);
        let (lo, hi) = self
            .axis
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &d| {
                (lo.min(d), hi.max(d))
            });
        let ill_conditioned = hi / lo > 1e7;
        let too_wide = self.sigma * hi > 1e3;
        tol_x || ill_conditioned || too_wide
    }

    /// Whether recent best costs and the latest costs lie within `tol_fun`.
    fn flat(&self, evaluations: &[Evaluation], best_cost: f64) -> bool {
        let n = self.bounds.len();
        let window = 10 + (30 * n).div_ceil(self.lambda);
        self.recent_best.len() >= window && best_cost.is_finite() && {
            let range = |it: &mut dyn Iterator<Item = f64>| {
                it.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                })
            };
            let (a, b) = range(&mut self.recent_best.iter().copied());
            let (c, d) = range(&mut evaluations.iter().map(|e| e.cost));
            b - a < self.config.tol_fun && d - c < self.config.tol_fun
        }
    }

    /// Whether the next `ask` starts a fresh distribution.
    pub(crate) fn is_fresh(&self) -> bool {
        self.fresh
    }

    /// Closes the batch from `ask` as an emitter of [`CmaMe`](crate::CmaMe)
    /// does: updates the distribution from the first `parents` of `order`
    /// (best first), and marks it for a fresh start (`is_fresh`) when it
    /// has converged or `parents` is 0. Returns whether it did.
    pub(crate) fn adapt(&mut self, order: &[usize], parents: usize) -> bool {
        self.update_with_parents(order, parents);
        self.pending.clear();
        self.pending_unit.clear();
        self.asked = false;
        let restart = parents == 0 || self.converged();
        self.fresh = restart;
        restart
    }
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let mut out = Vec::with_capacity(m.len());
    for row in m.row_iter() {
        out.extend(row.iter().copied());
    }
    out
}

impl Strategy for CmaEs {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn ask(&mut self) -> &[Vec<f64>] {
        self.record.start_clock();
        if !self.asked {
            if self.fresh {
                self.start();
            }
            let n = self.bounds.len();
            let b = DMatrix::from_row_slice(n, n, &self.eigvecs);
            self.pending.clear();
            self.pending_unit.clear();
            for _ in 0..self.lambda {
                let z = DVector::from_iterator(
                    n,
                    self.axis
                        .iter()
                        .map(|d| d * standard_normal(&mut self.rng))
                        .collect::<Vec<_>>(),
                );
                let y = &b * z;
                let x: Vec<f64> = self
                    .mean
                    .iter()
                    .zip(y.iter())
                    .map(|(m, y)| mirror_unit(m + self.sigma * y))
                    .collect();
                self.pending.push(unit_to_genome(&self.bounds, &x));
                self.pending_unit.push(x);
            }
            self.asked = true;
        }
        &self.pending
    }

    fn tell(&mut self, evaluations: &[Evaluation]) -> Result<&GenerationStats, GaError> {
        crate::strategy::check_told(self.asked, self.pending.len(), evaluations)?;
        let handling = self.config.constraints;
        let order = handling.ranking(evaluations);
        self.update(&order, evaluations);
        let best_cost = order.first().map_or(f64::NAN, |&i| evaluations[i].cost);
        let window = 10 + (30 * self.bounds.len()).div_ceil(self.lambda);
        self.recent_best.push(best_cost);
        if self.recent_best.len() > window {
            self.recent_best.remove(0);
        }
        if self.restarts < self.config.max_restarts && self.should_restart(evaluations, best_cost) {
            self.restarts += 1;
            // IPOP grows λ geometrically; it never grows past MAX_POPULATION.
            let grown = (self.lambda as f64 * self.config.population_growth)
                .ceil()
                .min(crate::MAX_POPULATION as f64);
            self.lambda = (grown as usize).max(self.lambda);
            self.fresh = true;
        }
        self.population.clear();
        self.pending_unit.clear();
        for (genome, &evaluation) in self.pending.drain(..).zip(evaluations) {
            self.record.offer(handling, &genome, evaluation);
            self.population.push(Individual { genome, evaluation });
        }
        self.asked = false;
        let members = self
            .population
            .iter()
            .map(|i| (i.genome.as_slice(), &i.evaluation));
        Ok(self
            .record
            .finish_generation(&self.bounds, handling, evaluations, members))
    }

    fn best(&self) -> Option<&Individual> {
        self.record.best.as_ref()
    }

    fn generation(&self) -> u64 {
        self.record.generation
    }

    fn evaluations(&self) -> u64 {
        self.record.evaluations
    }

    fn stats(&self) -> &[GenerationStats] {
        &self.record.history
    }

    fn population(&self) -> &[Individual] {
        &self.population
    }

    fn generations_since_improvement(&self) -> u64 {
        self.record.generations_since_improvement()
    }
}

impl From<CmaEs> for crate::AnyStrategy {
    fn from(s: CmaEs) -> Self {
        Self::CmaEs(s)
    }
}
