//! Variation operators of the GA: crossover and mutation.
//!
//! They all work in the unit-scaled space `[0, 1]^n` (see [`Bound::to_unit`](crate::Bound::to_unit)),
//! so log-scale genes are recombined and mutated in log space, and every
//! child they produce lies inside `[0, 1]^n`.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::GaError;

/// How two parents are recombined into two children.
///
/// In TOML: `crossover = { kind = "sbx", eta = 3.0 }` or
/// `crossover = { kind = "blx", alpha = 0.5 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Crossover {
    /// Simulated binary crossover (Deb & Agrawal 1995), bounded variant; each
    /// gene is recombined with probability 1/2.
    ///
    /// Default `eta = 3`: children spread well beyond their parents (NSGA-II's
    /// usual 15 keeps them close). On the gait problem the wider spread keeps
    /// the search from settling on gaits that barely step (see the crate README
    /// for the measurement); a larger `eta` exploits more, a smaller explores more.
    Sbx {
        /// Distribution index, finite and `>= 0`.
        #[serde(default = "default_sbx_eta")]
        eta: f64,
    },
    /// Blend crossover BLX-α (Eshelman & Schaffer 1993): each child gene is
    /// uniform in the parents' interval widened by `alpha` times its length on
    /// both sides, cut to the bounds.
    ///
    /// Default `alpha = 0.5`, the value its authors recommend: it keeps the
    /// population's spread from shrinking on average.
    Blx {
        /// Widening factor, finite and `>= 0`.
        #[serde(default = "default_blx_alpha")]
        alpha: f64,
    },
}

/// The default SBX distribution index, `3`.
#[must_use]
pub const fn default_sbx_eta() -> f64 {
    3.0
}

/// The default BLX-α widening factor, `0.5`.
#[must_use]
pub const fn default_blx_alpha() -> f64 {
    0.5
}

impl Default for Crossover {
    fn default() -> Self {
        Self::Sbx {
            eta: default_sbx_eta(),
        }
    }
}

/// How a child is perturbed, gene by gene.
///
/// In TOML: `mutation = { kind = "polynomial", eta = 5.0 }` or
/// `mutation = { kind = "gaussian", sigma = 0.1 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Mutation {
    /// Bounded polynomial mutation (Deb & Deb 2014).
    ///
    /// Default `eta = 5`: mostly moderate steps, an occasional large one, never
    /// outside the bounds (NSGA-II's usual 20 makes smaller steps; see the
    /// crate README for why the gait problem wants larger ones).
    Polynomial {
        /// Distribution index, finite and `>= 0`.
        #[serde(default = "default_polynomial_eta")]
        eta: f64,
    },
    /// Adds `sigma * N(0, 1)` in the unit-scaled space, mirrored back at the
    /// bounds.
    ///
    /// Default `sigma = 0.1`, a tenth of each gene's range.
    Gaussian {
        /// Standard deviation in unit-scaled space, finite and `> 0`.
        #[serde(default = "default_gaussian_sigma")]
        sigma: f64,
    },
}

/// The default polynomial mutation distribution index, `5`.
#[must_use]
pub const fn default_polynomial_eta() -> f64 {
    5.0
}

/// The default Gaussian mutation step, `0.1` of the range.
#[must_use]
pub const fn default_gaussian_sigma() -> f64 {
    0.1
}

impl Default for Mutation {
    fn default() -> Self {
        Self::Polynomial {
            eta: default_polynomial_eta(),
        }
    }
}

fn check(name: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<(), GaError> {
    if ok {
        Ok(())
    } else {
        Err(GaError::InvalidParameter {
            name,
            value,
            expected,
        })
    }
}

impl Crossover {
    /// Checks the operator's parameter.
    ///
    /// # Errors
    /// [`GaError::InvalidParameter`] for a NaN, infinite or negative parameter.
    pub fn validate(&self) -> Result<(), GaError> {
        match *self {
            Self::Sbx { eta } => check(
                "crossover.eta",
                eta,
                eta.is_finite() && eta >= 0.0,
                "a finite number >= 0",
            ),
            Self::Blx { alpha } => check(
                "crossover.alpha",
                alpha,
                alpha.is_finite() && alpha >= 0.0,
                "a finite number >= 0",
            ),
        }
    }

    /// Recombines unit-space parents `p1`, `p2` into `c1`, `c2` (same length).
    pub fn apply<R: Rng + ?Sized>(
        &self,
        p1: &[f64],
        p2: &[f64],
        c1: &mut [f64],
        c2: &mut [f64],
        rng: &mut R,
    ) {
        match *self {
            Self::Sbx { eta } => sbx(eta, p1, p2, c1, c2, rng),
            Self::Blx { alpha } => {
                for i in 0..p1.len() {
                    let (lo, hi) = (p1[i].min(p2[i]), p1[i].max(p2[i]));
                    let spread = alpha * (hi - lo);
                    let (lo, hi) = ((lo - spread).max(0.0), (hi + spread).min(1.0));
                    c1[i] = lo + rng.random::<f64>() * (hi - lo);
                    c2[i] = lo + rng.random::<f64>() * (hi - lo);
                }
            }
        }
    }
}

/// The spread factor of bounded SBX for one side, from a uniform draw `u`.
fn sbx_beta_q(u: f64, beta: f64, eta: f64) -> f64 {
    let alpha = 2.0 - libm::pow(beta, -(eta + 1.0));
    if u <= 1.0 / alpha {
        libm::pow(u * alpha, 1.0 / (eta + 1.0))
    } else {
        libm::pow(1.0 / (2.0 - u * alpha), 1.0 / (eta + 1.0))
    }
}

fn sbx<R: Rng + ?Sized>(
    eta: f64,
    p1: &[f64],
    p2: &[f64],
    c1: &mut [f64],
    c2: &mut [f64],
    rng: &mut R,
) {
    for i in 0..p1.len() {
        c1[i] = p1[i];
        c2[i] = p2[i];
        if !rng.random_bool(0.5) {
            continue;
        }
        let (lo, hi) = (p1[i].min(p2[i]), p1[i].max(p2[i]));
        let gap = hi - lo;
        if gap <= 1e-14 {
            continue;
        }
        let u: f64 = rng.random();
        let below = sbx_beta_q(u, 1.0 + 2.0 * lo / gap, eta);
        let above = sbx_beta_q(u, 1.0 + 2.0 * (1.0 - hi) / gap, eta);
        let a = (0.5 * ((lo + hi) - below * gap)).clamp(0.0, 1.0);
        let b = (0.5 * ((lo + hi) + above * gap)).clamp(0.0, 1.0);
        if rng.random_bool(0.5) {
            (c1[i], c2[i]) = (b, a);
        } else {
            (c1[i], c2[i]) = (a, b);
        }
    }
}

impl Mutation {
    /// Checks the operator's parameter.
    ///
    /// # Errors
    /// [`GaError::InvalidParameter`] for a NaN, infinite or out-of-range parameter.
    pub fn validate(&self) -> Result<(), GaError> {
        match *self {
            Self::Polynomial { eta } => check(
                "mutation.eta",
                eta,
                eta.is_finite() && eta >= 0.0,
                "a finite number >= 0",
            ),
            Self::Gaussian { sigma } => check(
                "mutation.sigma",
                sigma,
                sigma.is_finite() && sigma > 0.0,
                "a finite number > 0",
            ),
        }
    }

    /// Mutates each gene of the unit-space `child` with probability `rate`.
    pub fn apply<R: Rng + ?Sized>(&self, child: &mut [f64], rate: f64, rng: &mut R) {
        for gene in child.iter_mut() {
            if !rng.random_bool(rate) {
                continue;
            }
            *gene = match *self {
                Self::Polynomial { eta } => polynomial(*gene, eta, rng.random()),
                Self::Gaussian { sigma } => mirror_unit(*gene + sigma * standard_normal(rng)),
            };
        }
    }
}

/// Bounded polynomial mutation of `y` in `[0, 1]` from a uniform draw `u`.
fn polynomial(y: f64, eta: f64, u: f64) -> f64 {
    let power = 1.0 / (eta + 1.0);
    let step = if u < 0.5 {
        let xy = 1.0 - y;
        let val = 2.0 * u + (1.0 - 2.0 * u) * libm::pow(xy, eta + 1.0);
        libm::pow(val, power) - 1.0
    } else {
        let xy = y;
        let val = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * libm::pow(xy, eta + 1.0);
        1.0 - libm::pow(val, power)
    };
    (y + step).clamp(0.0, 1.0)
}

/// Folds any real into `[0, 1]` by mirroring at 0 and 1 (period 2).
#[must_use]
pub(crate) fn mirror_unit(u: f64) -> f64 {
    if (0.0..=1.0).contains(&u) {
        return u;
    }
    if !u.is_finite() {
        return 0.5;
    }
    let t = u.rem_euclid(2.0);
    (if t > 1.0 { 2.0 - t } else { t }).clamp(0.0, 1.0)
}

/// One standard normal draw (Box–Muller, one value per call so the RNG is the
/// only state).
pub(crate) fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random();
    (-2.0 * libm::log(u1)).sqrt() * libm::cos(core::f64::consts::TAU * u2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_folds_into_unit() {
        assert_eq!(mirror_unit(0.25), 0.25);
        assert!((mirror_unit(1.25) - 0.75).abs() < 1e-15);
        assert!((mirror_unit(-0.25) - 0.25).abs() < 1e-15);
        assert!((mirror_unit(2.5) - 0.5).abs() < 1e-15);
        assert_eq!(mirror_unit(f64::NAN), 0.5);
    }

    #[test]
    fn polynomial_stays_inside() {
        for &y in &[0.0, 0.3, 1.0] {
            for &u in &[0.0, 0.1, 0.49, 0.5, 0.9, 0.999_999] {
                let m = polynomial(y, 20.0, u);
                assert!((0.0..=1.0).contains(&m), "{y} {u} -> {m}");
            }
        }
    }
}
