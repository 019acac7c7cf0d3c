//! The GA's default search box for the 12 genes.

use crate::genome::Genome;

/// The range one gene is searched over. `log` asks the optimiser to sample and mutate it on a
/// log scale (the time constants, which span more than a decade).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct GeneRange {
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Search on a log scale (needs `min > 0`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub log: bool,
}

impl GeneRange {
    const fn linear(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            log: false,
        }
    }
    const fn log(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            log: true,
        }
    }

    /// Whether `x` lies in `[min, max]`.
    pub fn contains(&self, x: f64) -> bool {
        (self.min..=self.max).contains(&x)
    }
}

/// The ranges of one joint's six genes.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[allow(
    non_snake_case,
    reason = "the genes keep the paper's names, as in gait files"
)]
pub struct JointBox {
    /// Pulse amplitude (default 0..1.5: a negative `A` only mirrors the response).
    pub A: GeneRange,
    /// `A_f` (default 0.1..0.8; a pure amplitude scale of `V`).
    pub A_f: GeneRange,
    /// `tau_s` (default 0.1..5 s, log scale; sets the slow period).
    pub tau_s: GeneRange,
    /// `tau_m` (default 0.05..1 s, log scale; below 0.05 RK4 at 1 ms loses accuracy).
    pub tau_m: GeneRange,
    /// `sigma_f` (default 0..5: quiescent, damped, oscillating and plateau regimes).
    pub sigma_f: GeneRange,
    /// `sigma_s` (default 0..20; sets the frequency).
    pub sigma_s: GeneRange,
}

impl Default for JointBox {
    fn default() -> Self {
        Self {
            A: GeneRange::linear(0.0, 1.5),
            A_f: GeneRange::linear(0.1, 0.8),
            tau_s: GeneRange::log(0.1, 5.0),
            tau_m: GeneRange::log(0.05, 1.0),
            sigma_f: GeneRange::linear(0.0, 5.0),
            sigma_s: GeneRange::linear(0.0, 20.0),
        }
    }
}

impl JointBox {
    /// The ranges in genome order.
    pub fn to_array(&self) -> [GeneRange; 6] {
        [
            self.A,
            self.A_f,
            self.tau_s,
            self.tau_m,
            self.sigma_f,
            self.sigma_s,
        ]
    }
}

/// The search box of the whole genome (the spec's defaults for both joints).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SearchBox {
    /// Hip ranges.
    pub hip: JointBox,
    /// Knee ranges.
    pub knee: JointBox,
}

impl SearchBox {
    /// The 12 ranges in genome order.
    pub fn to_array(&self) -> [GeneRange; 12] {
        let (h, k) = (self.hip.to_array(), self.knee.to_array());
        core::array::from_fn(|i| if i < 6 { h[i] } else { k[i - 6] })
    }

    /// Whether every gene of `genome` lies in its range.
    pub fn contains(&self, genome: &Genome) -> bool {
        let g = genome.to_array();
        self.to_array().iter().zip(g).all(|(r, x)| r.contains(x))
    }

    /// The genome at the given unit coordinates `u` in `[0, 1]^12` (linear or log per gene).
    pub fn genome_at(&self, u: &[f64; 12]) -> Genome {
        let r = self.to_array();
        Genome::from_array(core::array::from_fn(|i| {
            let GeneRange { min, max, log } = r[i];
            if log {
                libm::exp(libm::log(min) + u[i] * (libm::log(max) - libm::log(min)))
            } else {
                min + u[i] * (max - min)
            }
        }))
    }

    /// The midpoint genome (handy as a neutral starting point).
    pub fn centre(&self) -> Genome {
        self.genome_at(&[0.5; 12])
    }
}
