//! A gait evaluated on its nominal bench and N randomised ones (`cpgwalk evaluate`): the
//! benches drawn and their simulators built ([`RandomizedBenches`]), and the results with
//! their summary ([`EvaluationReport`], the `--json` file; [`Summary`]: the distance's
//! quantiles and spread, whether it is bistable, the worst bench, the share kept). Scoring is the caller's (one bench a task, in
//! any order: each result has its bench's slot), so the numbers do not depend on threads.

use std::string::String;
use std::vec::Vec;

use dynamics::{Bench, BenchError, BenchRanges, DRAWS};
use serde::Serialize;

use crate::costs::Costs;
use crate::error::GaitError;
use crate::rollout::Simulator;
use crate::settings::{Model, Settings};

/// The most randomised benches one evaluation may take: each is a full rollout (about 5–12 ms
/// of one core for the paper's 10 s) and a record in the JSON file (about 500 bytes), so the
/// limit is minutes of work and tens of MB.
pub const MAX_BENCHES: usize = 100_000;

/// The seed when none is given: fixed, so that every gait meets the same benches (and apart
/// from [`crate::robust::Randomize::DEFAULT_SEED`], so evaluation is on held-out benches).
pub const DEFAULT_SEED: u64 = 1;

/// The randomised parameters of one bench (`dynamics::BenchRanges::params`, in the order of
/// the draws), written as a map by their field in the bench file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drawn(pub Bench);

impl Serialize for Drawn {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(DRAWS))?;
        for (param, _) in BenchRanges::params() {
            map.serialize_entry(param.name, &(param.get)(&self.0))?;
        }
        map.end()
    }
}

/// Why the randomised benches cannot be had.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DrawError {
    /// The ranges make a drawn bench invalid.
    #[error("randomised bench {index}: {error}")]
    Range {
        /// The bench's index.
        index: usize,
        /// Why.
        error: BenchError,
    },
    /// The simulator refuses a drawn bench (its servo frame not a whole number of internal
    /// steps).
    #[error("randomised bench {index}: {error}")]
    Simulator {
        /// The bench's index.
        index: usize,
        /// Why.
        error: GaitError,
    },
}

/// The drawn benches of an evaluation, each with the simulator of the gait's settings on it
/// (the dynamic model).
#[derive(Debug, Clone)]
pub struct RandomizedBenches {
    /// The benches, in draw order.
    pub benches: Vec<Bench>,
    /// Their simulators, in the same order.
    pub simulators: Vec<Simulator>,
}

impl RandomizedBenches {
    /// `n` benches drawn from `ranges` around `nominal` with `seed` (the same draws as
    /// `evolve --randomize` with that seed: [`crate::robust::draw_benches`]), each with a
    /// simulator of `settings` on the dynamic model.
    ///
    /// # Errors
    /// The first bench that cannot be drawn or simulated, as a [`DrawError`].
    pub fn draw(
        settings: &Settings,
        nominal: &Bench,
        ranges: &BenchRanges,
        seed: u64,
        n: usize,
    ) -> Result<Self, DrawError> {
        let benches = crate::robust::draw_benches(nominal, ranges, seed, n)
            .map_err(|(index, error)| DrawError::Range { index, error })?;
        let simulators = benches
            .iter()
            .enumerate()
            .map(|(index, b)| {
                dynamic(settings, *b).map_err(|error| DrawError::Simulator { index, error })
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            benches,
            simulators,
        })
    }
}

/// The simulator of `settings` on the dynamic model on `bench`.
///
/// # Errors
/// The settings are invalid on that bench.
pub fn dynamic(settings: &Settings, bench: Bench) -> Result<Simulator, GaitError> {
    let mut settings = *settings;
    settings.model = Model::Dynamic;
    Simulator::new(settings.with_bench(bench))
}

/// One randomised bench and the gait's costs on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BenchResult {
    /// The bench's index, in draw order.
    pub index: usize,
    /// Its randomised parameters.
    pub params: Drawn,
    /// The gait's costs on it.
    pub costs: Costs,
    /// Whether the costs are feasible.
    pub feasible: bool,
}

/// The distance's statistics over the randomised benches (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DistanceSummary {
    /// The mean.
    pub mean: f64,
    /// The shortest.
    pub worst: f64,
    /// The 5 % quantile.
    pub q05: f64,
    /// The 25 % quantile.
    pub q25: f64,
    /// The median.
    pub q50: f64,
    /// The 75 % quantile.
    pub q75: f64,
    /// The 95 % quantile.
    pub q95: f64,
    /// The longest.
    pub best: f64,
    /// `(q95 − q05) / q50`, how far the distance spreads around its median (issue 29: a
    /// robust gait keeps it within [`BISTABLE_SPREAD`]); `None` when the median is not
    /// positive.
    pub spread: Option<f64>,
    /// Whether the distances fall in two clusters ([`two_clusters`]).
    pub two_clusters: bool,
    /// Whether the gait's distance is bimodal over the benches (issue 29): its
    /// [`spread`](Self::spread) above [`BISTABLE_SPREAD`], or [`two_clusters`](Self::two_clusters).
    pub bistable: bool,
}

/// The largest `(q95 − q05) / median` of a gait that is not [`DistanceSummary::bistable`]:
/// issue 29's criterion, 20 %.
pub const BISTABLE_SPREAD: f64 = 0.2;

/// Whether sorted distances fall in two clusters: the widest gap between neighbours with at
/// least two distances on either side is wider than either side's own range and than a
/// tenth of the largest distance's magnitude (so a spread of equal distances, or a few
/// millimetres' noise, is one cluster). E.g. 0.1, 0.2, 2.5, 2.6 are two; 1, 2, 3, 4 are one.
pub fn two_clusters(sorted: &[f64]) -> bool {
    let n = sorted.len();
    if n < 4 {
        return false;
    }
    let scale = sorted[0].abs().max(sorted[n - 1].abs());
    // The gap after index i: sorted[i + 1] - sorted[i], with i + 1 >= 2 and n - i - 1 >= 2.
    let Some(i) = (1..n - 2)
        .max_by(|&a, &b| (sorted[a + 1] - sorted[a]).total_cmp(&(sorted[b + 1] - sorted[b])))
    else {
        return false;
    };
    let gap = sorted[i + 1] - sorted[i];
    gap > 0.1 * scale && gap > sorted[i] - sorted[0] && gap > sorted[n - 1] - sorted[i + 1]
}

/// The summary over the randomised benches.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// The distance's statistics.
    pub distance: DistanceSummary,
    /// The index of the bench with the shortest distance (the first of them).
    pub worst_bench: usize,
    /// The mean energy term.
    pub energy_mean: f64,
    /// The mean violation.
    pub violation_mean: f64,
    /// The share of benches with feasible costs.
    pub feasible_fraction: f64,
    /// `worst / nominal` distance; `None` when the nominal distance is not positive.
    pub kept: Option<f64>,
}

/// The `q`-quantile of sorted values, interpolating linearly between order statistics
/// (position `q (n − 1)`, NumPy's default). `sorted` must not be empty.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil().min((sorted.len() - 1) as f64) as usize;
    let frac = pos - lo as f64;
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

impl Summary {
    /// The summary of `results` against the `nominal` bench's costs; `None` without results.
    pub fn of(results: &[BenchResult], nominal: &Costs) -> Option<Self> {
        let n = results.len();
        if n == 0 {
            return None;
        }
        let mut d: Vec<f64> = results.iter().map(|r| r.costs.distance).collect();
        d.sort_by(f64::total_cmp);
        // The first bench of the shortest distance (a fixed rule for ties).
        let worst_bench = results
            .iter()
            .min_by(|a, b| a.costs.distance.total_cmp(&b.costs.distance))
            .map_or(0, |r| r.index);
        let mean =
            |f: fn(&Costs) -> f64| results.iter().map(|r| f(&r.costs)).sum::<f64>() / n as f64;
        let worst = d[0];
        let (q05, q50, q95) = (quantile(&d, 0.05), quantile(&d, 0.50), quantile(&d, 0.95));
        let spread = (q50 > 0.0).then(|| (q95 - q05) / q50);
        let two_clusters = two_clusters(&d);
        Some(Self {
            distance: DistanceSummary {
                mean: mean(|c| c.distance),
                worst,
                q05,
                q25: quantile(&d, 0.25),
                q50,
                q75: quantile(&d, 0.75),
                q95,
                best: d[n - 1],
                spread,
                two_clusters,
                bistable: spread.is_some_and(|s| s > BISTABLE_SPREAD) || two_clusters,
            },
            worst_bench,
            energy_mean: mean(|c| c.energy),
            violation_mean: mean(|c| c.violation),
            feasible_fraction: results.iter().filter(|r| r.feasible).count() as f64 / n as f64,
            kept: (nominal.distance > 0.0).then(|| worst / nominal.distance),
        })
    }
}

/// The gait on the nominal bench.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NominalResult {
    /// The bench.
    pub bench: Bench,
    /// The gait's costs on it.
    pub costs: Costs,
    /// Whether the costs are feasible.
    pub feasible: bool,
}

/// A whole evaluation: what was evaluated, on which benches, and the results (`cpgwalk
/// evaluate --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvaluationReport {
    /// The gait file, as the user named it.
    pub gait: String,
    /// The bench file, if one was given.
    pub bench_file: Option<String>,
    /// The draws' seed.
    pub seed: u64,
    /// The number of randomised benches.
    pub benches: usize,
    /// The ranges drawn from.
    pub ranges: BenchRanges,
    /// The nominal bench's result.
    pub nominal: NominalResult,
    /// The summary over the randomised benches (`None` without any).
    pub summary: Option<Summary>,
    /// Every randomised bench's result, in draw order.
    pub randomized: Vec<BenchResult>,
}

impl EvaluationReport {
    /// The report of the costs on the `nominal` bench and on each of `drawn` (in order,
    /// `costs[i]` on `drawn[i]`), with its summary.
    pub fn new(
        gait: String,
        bench_file: Option<String>,
        seed: u64,
        ranges: BenchRanges,
        nominal: (Bench, Costs),
        drawn: &[Bench],
        costs: &[Costs],
    ) -> Self {
        let randomized: Vec<BenchResult> = drawn
            .iter()
            .zip(costs)
            .enumerate()
            .map(|(index, (bench, costs))| BenchResult {
                index,
                params: Drawn(*bench),
                costs: *costs,
                feasible: costs.feasible(),
            })
            .collect();
        let summary = Summary::of(&randomized, &nominal.1);
        Self {
            gait,
            bench_file,
            seed,
            benches: randomized.len(),
            ranges,
            nominal: NominalResult {
                bench: nominal.0,
                costs: nominal.1,
                feasible: nominal.1.feasible(),
            },
            summary,
            randomized,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;

    fn results(distances: &[f64]) -> Vec<BenchResult> {
        distances
            .iter()
            .enumerate()
            .map(|(index, &distance)| BenchResult {
                index,
                params: Drawn(Bench::NOMINAL),
                costs: Costs {
                    distance,
                    ..Costs::default()
                },
                feasible: true,
            })
            .collect()
    }

    fn summary(distances: &[f64]) -> DistanceSummary {
        let nominal = Costs {
            distance: 1.0,
            ..Costs::default()
        };
        Summary::of(&results(distances), &nominal).unwrap().distance
    }

    /// 20 distances 0.95, 0.96, ..., 1.14 (shuffled): q05 = 0.9595, q95 = 1.1305, the
    /// median 1.045, so the spread is 0.1710 / 1.045 = 0.1636: not bistable. Stretched by 1.5
    /// about the median it is 0.2455: bistable.
    #[test]
    fn the_spread_is_the_quantiles_over_the_median() {
        let mut d: Vec<f64> = (0..20).map(|i| 0.95 + 0.01 * f64::from(i)).collect();
        d.reverse();
        let s = summary(&d);
        assert!((s.q05 - 0.9595).abs() < 1e-12 && (s.q95 - 1.1305).abs() < 1e-12);
        assert!((s.spread.unwrap() - 0.171 / 1.045).abs() < 1e-12);
        assert!(!s.two_clusters && !s.bistable);
        let wide: Vec<f64> = d.iter().map(|x| 1.045 + 1.5 * (x - 1.045)).collect();
        let w = summary(&wide);
        assert!((w.spread.unwrap() - 1.5 * 0.171 / 1.045).abs() < 1e-12);
        assert!(w.bistable && !w.two_clusters);
    }

    /// Issue 29's kick-and-glide gait: most starts walk 2.5 m, a few 0.2 m. Its spread is
    /// large and the two clusters are found; the same with the short ones alone below 5 %
    /// of the draws is still two clusters (which the quantiles miss).
    #[test]
    fn two_clusters_are_bistable() {
        let mut d = vec![2.56; 16];
        d.extend([0.18, 0.2, 0.21, 0.19]);
        for (i, x) in d.iter_mut().enumerate() {
            *x += 1e-3 * i as f64;
        }
        let s = summary(&d);
        assert!(s.two_clusters && s.bistable && s.spread.unwrap() > 0.8);
        // Two short of 40: the 5 % quantile is within the long cluster.
        let mut rare = vec![2.5; 38];
        for (i, x) in rare.iter_mut().enumerate() {
            *x += 1e-3 * i as f64;
        }
        rare.extend([0.18, 0.2]);
        let r = summary(&rare);
        assert!(r.spread.unwrap() < BISTABLE_SPREAD, "{r:?}");
        assert!(r.two_clusters && r.bistable);
        // One outlier is not a cluster; nor is evenly spaced noise.
        let mut one = vec![2.5, 2.51, 2.52, 2.53, 2.54];
        one.push(0.1);
        assert!(!summary(&one).two_clusters);
        assert!(!two_clusters(&[1.0, 2.0, 3.0, 4.0]));
        assert!(two_clusters(&[0.1, 0.2, 2.5, 2.6]));
        assert!(!two_clusters(&[1.0, 1.0, 1.0, 1.0]));
        assert!(!two_clusters(&[1.0, 1.0, 1.0 + 1e-9, 1.0 + 1e-9]));
    }

    /// A gait that goes nowhere or backwards has no spread; it is bistable only by clusters.
    #[test]
    fn no_spread_without_a_positive_median() {
        let s = summary(&[-0.3, -0.2, -0.25, -0.22]);
        assert_eq!(s.spread, None);
        assert!(!s.bistable);
        let s = summary(&[-1.0, -1.01, 1.0, 1.01, 0.0]);
        assert_eq!(s.spread, None);
        assert!(!s.two_clusters, "the middle 0 joins a side: {s:?}");
    }
}
