//! Scoring a gait over randomised benches: the draws (`dynamics::BenchRanges`) and the
//! aggregate that turns a gait's costs on each bench into one.
//!
//! `cpgwalk evaluate` and `cpgwalk evolve --randomize` draw their benches here, so a seed
//! names the same benches in both; evolution and evaluation keep apart by their seeds
//! ([`Randomize::DEFAULT_SEED`] differs from `evaluate`'s).

use core::fmt;
use core::str::FromStr;
use std::string::String;
use std::vec::Vec;

use dynamics::{Bench, BenchError, BenchRanges, DRAWS, FIRST_DRAWS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::costs::Costs;

/// `n` benches drawn from `ranges` around `nominal`, in order, from a ChaCha8 generator
/// seeded with `seed`. Each bench takes [`DRAWS`] uniform numbers: its first
/// [`FIRST_DRAWS`] (issue 15's five parameters) from the generator's stream 0, bench after
/// bench as before issue 29, and the rest (issue 29's contact, frame phase and start pose)
/// from its stream 1, so that a seed's benches keep their first five parameters whatever is
/// appended (`dynamics::BenchRanges`).
///
/// # Errors
/// The index of the first bench the ranges make invalid, and why.
pub fn draw_benches(
    nominal: &Bench,
    ranges: &BenchRanges,
    seed: u64,
    n: usize,
) -> Result<Vec<Bench>, (usize, BenchError)> {
    let mut first = ChaCha8Rng::seed_from_u64(seed);
    let mut later = ChaCha8Rng::seed_from_u64(seed);
    later.set_stream(1);
    (0..n)
        .map(|i| {
            let u: [f64; DRAWS] = core::array::from_fn(|d| {
                if d < FIRST_DRAWS {
                    first.random::<f64>()
                } else {
                    later.random::<f64>()
                }
            });
            ranges.sample(nominal, u).map_err(|e| (i, e))
        })
        .collect()
}

/// How a gait's costs on several benches become one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Aggregate {
    /// The mean of each cost.
    Mean,
    /// The worst bench for each cost (the highest J1, J2, energy and violation, the
    /// shortest distance).
    Worst,
    /// The `q` quantile towards the worst (`q = 0.9`: 90 % of the benches do at least as
    /// well), linearly interpolated, per cost.
    Quantile(f64),
}

impl Aggregate {
    /// Each cost aggregated over `costs` (one per bench; empty gives the default costs).
    pub fn of(self, costs: &[Costs]) -> Costs {
        let pick = |f: fn(&Costs) -> f64, worst_high: bool| -> f64 {
            let mut v: Vec<f64> = costs.iter().map(f).collect();
            if v.is_empty() {
                return 0.0;
            }
            match self {
                Aggregate::Mean => v.iter().sum::<f64>() / v.len() as f64,
                Aggregate::Worst | Aggregate::Quantile(_) => {
                    v.sort_by(f64::total_cmp);
                    if !worst_high {
                        v.reverse();
                    }
                    let q = match self {
                        Aggregate::Quantile(q) => q,
                        _ => 1.0,
                    };
                    let at = q * (v.len() - 1) as f64;
                    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
                    v[lo] + (v[hi] - v[lo]) * (at - lo as f64)
                }
            }
        };
        Costs {
            j1: pick(|c| c.j1, true),
            j2: pick(|c| c.j2, true),
            energy: pick(|c| c.energy, true),
            violation: pick(|c| c.violation, true),
            distance: pick(|c| c.distance, false),
        }
    }
}

impl fmt::Display for Aggregate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Aggregate::Mean => f.write_str("mean"),
            Aggregate::Worst => f.write_str("worst"),
            Aggregate::Quantile(q) => write!(f, "q{}", q * 100.0),
        }
    }
}

/// An aggregate that is not `mean`, `worst` or `qNN`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "aggregate {0:?} is not one of mean, worst or qNN (a quantile towards the worst, 0 < NN ≤ 100, e.g. q90)"
)]
pub struct AggregateError(pub String);

impl FromStr for Aggregate {
    type Err = AggregateError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "mean" => Ok(Self::Mean),
            "worst" => Ok(Self::Worst),
            _ => s
                .strip_prefix('q')
                .and_then(|p| p.parse::<f64>().ok())
                .filter(|p| *p > 0.0 && *p <= 100.0)
                .map(|p| Self::Quantile(p / 100.0))
                .ok_or_else(|| AggregateError(s.into())),
        }
    }
}

impl serde::Serialize for Aggregate {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for Aggregate {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Evolution over randomised benches: each genome is scored on the nominal bench and
/// `benches` drawn ones, and its cost is their `aggregate`. The kinetic model only.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Randomize {
    /// The number of drawn benches (0: none, the nominal bench only).
    pub benches: usize,
    /// The draws' seed (default [`Randomize::DEFAULT_SEED`], apart from `evaluate`'s 1 so
    /// that evaluation is on held-out benches).
    pub seed: u64,
    /// How the costs on the benches become one (default the mean).
    pub aggregate: Aggregate,
    /// The ranges drawn from (default `BenchRanges::DEFAULT`).
    pub ranges: BenchRanges,
}

impl Randomize {
    /// The default seed of the training benches.
    pub const DEFAULT_SEED: u64 = 1001;
    /// The most benches a genome is scored on (each is a full rollout per genome).
    pub const MAX_BENCHES: usize = crate::limits::MAX_RANDOMIZED_BENCHES;

    /// Checks a number of benches against [`MAX_BENCHES`](Self::MAX_BENCHES) where it
    /// enters (a flag, a configuration, a checkpoint), before anything is drawn.
    ///
    /// # Errors
    /// [`GaitError::TooManyBenches`](crate::GaitError::TooManyBenches) above the limit.
    pub fn check_benches(benches: usize) -> Result<(), crate::GaitError> {
        if benches > Self::MAX_BENCHES {
            return Err(crate::GaitError::TooManyBenches { benches });
        }
        Ok(())
    }

    /// Scores on `benches` drawn benches (checked as [`Randomize::check_benches`] does, before
    /// anything is drawn), from `ranges` if given (a bench file's `[randomize]` table).
    ///
    /// # Errors
    /// [`GaitError::TooManyBenches`](crate::GaitError::TooManyBenches) above the limit; then
    /// nothing changes.
    pub fn draw_on(
        &mut self,
        benches: usize,
        ranges: Option<BenchRanges>,
    ) -> Result<(), crate::GaitError> {
        Self::check_benches(benches)?;
        self.benches = benches;
        if let Some(ranges) = ranges {
            self.ranges = ranges;
        }
        Ok(())
    }

    /// Whether no bench is drawn.
    pub fn is_off(&self) -> bool {
        self.benches == 0
    }
}

impl Default for Randomize {
    fn default() -> Self {
        Self {
            benches: 0,
            seed: Self::DEFAULT_SEED,
            aggregate: Aggregate::Mean,
            ranges: BenchRanges::DEFAULT,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 15's draws, as `draw_benches` made them before issue 29: five numbers a bench
    /// from one stream.
    fn issue_15_benches(ranges: &BenchRanges, seed: u64, n: usize) -> Vec<Bench> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let five = ranges.first_five_only(&Bench::NOMINAL);
        (0..n)
            .map(|_| {
                let mut u = [0.0; DRAWS];
                for x in &mut u[..FIRST_DRAWS] {
                    *x = rng.random::<f64>();
                }
                five.sample(&Bench::NOMINAL, u).unwrap()
            })
            .collect()
    }

    /// A seed's benches keep issue 15's five parameters: with issue 29's ranges fixed at
    /// the nominal values they are issue 15's benches to the bit, and with the default
    /// ranges they differ from them only in issue 29's parameters.
    #[test]
    fn a_seed_keeps_its_first_five_draws() {
        let r = BenchRanges::DEFAULT;
        for seed in [1, 1001, 7] {
            let old = issue_15_benches(&r, seed, 12);
            let five = r.first_five_only(&Bench::NOMINAL);
            assert_eq!(draw_benches(&Bench::NOMINAL, &five, seed, 12).unwrap(), old);
            let new = draw_benches(&Bench::NOMINAL, &r, seed, 12).unwrap();
            for (new, old) in new.iter().zip(&old) {
                let mut back = *new;
                for (p, d) in BenchRanges::params() {
                    if d.draw >= FIRST_DRAWS {
                        (p.set)(&mut back, (p.get)(&Bench::NOMINAL));
                    }
                }
                assert_eq!(back, *old);
                assert_ne!(new, old);
            }
            // A bench set only grows: the first n benches of n + 5 are the n.
            let more = draw_benches(&Bench::NOMINAL, &r, seed, 17).unwrap();
            assert_eq!(more[..12], new[..]);
        }
    }
}
