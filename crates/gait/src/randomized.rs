//! A gait evaluated on its nominal bench and N randomised ones (`cpgwalk evaluate`): the
//! benches drawn and their simulators built ([`RandomizedBenches`]), and the results with
//! their summary ([`EvaluationReport`], the `--json` file; [`Summary`]: the distance's
//! quantiles, the worst bench, the share kept). Scoring is the caller's (one bench a task, in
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
    /// The longest.
    pub best: f64,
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
        Some(Self {
            distance: DistanceSummary {
                mean: mean(|c| c.distance),
                worst,
                q05: quantile(&d, 0.05),
                q25: quantile(&d, 0.25),
                q50: quantile(&d, 0.50),
                q75: quantile(&d, 0.75),
                best: d[n - 1],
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
