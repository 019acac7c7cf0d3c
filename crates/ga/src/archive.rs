//! The archive of the quality-diversity strategies: a map from the measure
//! (behaviour descriptor) space to cells, each holding its best genome, the
//! *elite* (as in pyribs's `GridArchive` and `CVTArchive`).
//!
//! cpgwalk minimises, so an elite is the lowest-cost feasible genome whose
//! measures fall in its cell. Infeasible and invalid evaluations never enter.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{Evaluation, GaError, MAX_MEASURES};

/// The most cells an archive may have: 100 000.
///
/// Why: every elite is held in memory and written into every checkpoint (a
/// few hundred bytes each for the 12 gait genes), as for
/// [`MAX_POPULATION`](crate::MAX_POPULATION); a map of gaits that a robot
/// searches in a few trials needs hundreds to thousands of cells, not millions.
pub const MAX_ARCHIVE_CELLS: usize = 100_000;

/// The most uniform samples a CVT archive's k-means may draw: 1 000 000.
///
/// Why: k-means costs `samples × cells × iterations` distance computations at
/// construction; pyribs draws 100 000 by default.
pub const MAX_CVT_SAMPLES: usize = 1_000_000;

/// How the measure space is cut into cells, and the QD score's offset.
///
/// In TOML (a field left out takes its default):
///
/// ```toml
/// archive = { kind = "grid", ranges = [[0.0, 1.0], [0.0, 2.0]], cells = [20, 20] }
/// # or
/// archive = { kind = "cvt", ranges = [[0.0, 1.0], [0.0, 2.0]], cells = 400 }
/// ```
///
/// Measures outside `ranges` are clipped to the box (so they land in an edge
/// cell), as pyribs does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ArchiveConfig {
    /// A regular grid: `cells[d]` equal intervals over `ranges[d]` in each
    /// measure dimension `d`.
    Grid {
        /// `[low, high]` of each measure, finite with `low < high`.
        ranges: Vec<[f64; 2]>,
        /// Intervals per measure, each `>= 1`, their product at most
        /// [`MAX_ARCHIVE_CELLS`].
        cells: Vec<usize>,
        /// See [`Archive::qd_score`]; default 0.
        #[serde(default)]
        qd_offset: f64,
    },
    /// A centroidal Voronoi tessellation (Vassiliades et al. 2018): `cells`
    /// centroids placed by Lloyd's k-means over `samples` uniform points of
    /// the box, each cell the measures nearest its centroid. Distances are
    /// taken with each measure scaled by its range, so measures of different
    /// units weigh alike.
    Cvt {
        /// `[low, high]` of each measure, finite with `low < high`.
        ranges: Vec<[f64; 2]>,
        /// Number of centroids, in `[1, MAX_ARCHIVE_CELLS]`.
        cells: usize,
        /// Uniform samples k-means clusters, in `[cells, MAX_CVT_SAMPLES]`;
        /// `None` (default) for `50 × cells` (at most `MAX_CVT_SAMPLES`):
        /// fewer leave cells of visibly unequal size. k-means then takes
        /// about 0.2 s for 200 cells, 5 s for 1 000.
        #[serde(default)]
        samples: Option<usize>,
        /// Most Lloyd iterations, in `[0, 1000]` (default 50); it stops
        /// earlier once no sample changes cell.
        #[serde(default = "default_cvt_iterations")]
        iterations: usize,
        /// Seed of the samples (default 0): the same seed gives the same
        /// centroids whatever the strategy's seed, so runs share one map.
        #[serde(default)]
        seed: u64,
        /// See [`Archive::qd_score`]; default 0.
        #[serde(default)]
        qd_offset: f64,
    },
}

/// The default number of Lloyd iterations of a CVT archive, 50.
#[must_use]
pub const fn default_cvt_iterations() -> usize {
    50
}

impl Default for ArchiveConfig {
    /// A 20 × 20 grid over `[0, 1]²`, QD offset 0: a placeholder to replace
    /// with the problem's own measure ranges.
    fn default() -> Self {
        Self::Grid {
            ranges: vec![[0.0, 1.0]; 2],
            cells: vec![20, 20],
            qd_offset: 0.0,
        }
    }
}

fn invalid(field: &'static str, reason: String) -> GaError {
    GaError::InvalidArchive { field, reason }
}

impl ArchiveConfig {
    /// The measure ranges.
    #[must_use]
    pub fn ranges(&self) -> &[[f64; 2]] {
        match self {
            Self::Grid { ranges, .. } | Self::Cvt { ranges, .. } => ranges,
        }
    }

    /// The number of measures.
    #[must_use]
    pub fn dimensions(&self) -> usize {
        self.ranges().len()
    }

    /// The QD score's offset.
    #[must_use]
    pub fn qd_offset(&self) -> f64 {
        match self {
            Self::Grid { qd_offset, .. } | Self::Cvt { qd_offset, .. } => *qd_offset,
        }
    }

    /// The number of cells.
    #[must_use]
    pub fn cell_count(&self) -> usize {
        match self {
            Self::Grid { cells, .. } => cells
                .iter()
                .try_fold(1usize, |a, &c| a.checked_mul(c))
                .unwrap_or(usize::MAX),
            Self::Cvt { cells, .. } => *cells,
        }
    }

    /// Checks every setting.
    ///
    /// # Errors
    /// [`GaError::InvalidArchive`] naming the field.
    pub fn validate(&self) -> Result<(), GaError> {
        let ranges = self.ranges();
        if ranges.is_empty() || ranges.len() > MAX_MEASURES {
            return Err(invalid(
                "ranges",
                format!(
                    "{} measure ranges given: give 1 to {MAX_MEASURES}, one [low, high] per measure",
                    ranges.len()
                ),
            ));
        }
        for (d, &[lo, hi]) in ranges.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(invalid(
                    "ranges",
                    format!("measure {d} has [{lo}, {hi}]: expected finite low < high"),
                ));
            }
        }
        if !self.qd_offset().is_finite() {
            return Err(invalid(
                "qd_offset",
                format!("{} is not a finite number", self.qd_offset()),
            ));
        }
        let total = self.cell_count();
        if total == 0 || total > MAX_ARCHIVE_CELLS {
            return Err(invalid(
                "cells",
                format!(
                    "{total} cells: expected 1 to {MAX_ARCHIVE_CELLS} (every elite is kept in memory and in checkpoints)"
                ),
            ));
        }
        match self {
            Self::Grid { cells, .. } => {
                if cells.len() != ranges.len() {
                    return Err(invalid(
                        "cells",
                        format!(
                            "{} cell counts for {} measure ranges: give one count per range",
                            cells.len(),
                            ranges.len()
                        ),
                    ));
                }
                if cells.contains(&0) {
                    return Err(invalid("cells", "a count is 0: each must be >= 1".into()));
                }
            }
            Self::Cvt {
                cells, iterations, ..
            } => {
                let samples = self.cvt_samples();
                if samples < *cells || samples > MAX_CVT_SAMPLES {
                    return Err(invalid(
                        "samples",
                        format!("{samples}: expected cells ({cells}) to {MAX_CVT_SAMPLES}"),
                    ));
                }
                if *iterations > 1000 {
                    return Err(invalid(
                        "iterations",
                        format!("{iterations}: expected 0 to 1000"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// A CVT archive's number of k-means samples (0 for a grid).
    fn cvt_samples(&self) -> usize {
        match self {
            Self::Grid { .. } => 0,
            Self::Cvt { cells, samples, .. } => {
                samples.unwrap_or_else(|| cells.saturating_mul(50).min(MAX_CVT_SAMPLES))
            }
        }
    }
}

/// One cell's best genome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Elite {
    /// Its cell, in `0..cells` (row-major over the grid's dimensions, or the
    /// CVT centroid's index).
    pub cell: usize,
    /// The genes, in problem units.
    pub genome: Vec<f64>,
    /// Its evaluation (feasible), measures included.
    pub evaluation: Evaluation,
    /// The cell's acceptance threshold: the cost a newcomer must beat to
    /// count as an improvement. The elite's cost at learning rate 1; below
    /// 1 (CMA-MAE) it starts at `qd_offset` and trails above the elite's
    /// cost once a genome has beaten it (until then it may lie below an
    /// elite that costs more than `qd_offset`).
    #[serde(with = "crate::float_serde")]
    pub threshold: f64,
}

/// What an insertion did to the archive, as pyribs's `add` reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InsertStatus {
    /// It did not beat its cell's threshold (or was infeasible or invalid).
    NotAdded,
    /// It beat the threshold of an occupied cell.
    Improved,
    /// It beat the threshold of an empty cell.
    New,
}

/// The outcome of [`Archive::insert`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Insertion {
    /// Whether it beat its cell's threshold.
    pub status: InsertStatus,
    /// By how much it beat the threshold (`threshold - cost`, negative if it
    /// did not; for an empty cell at learning rate 1, `-cost`, as pyribs
    /// measures a new cell's improvement from zero). `-inf` for an
    /// infeasible or invalid evaluation. Larger is better.
    pub value: f64,
    /// Whether it became its cell's elite (it was feasible and the cell was
    /// empty or held a costlier elite). The same as `status != NotAdded` at
    /// learning rate 1.
    pub stored: bool,
    /// Its cell (`None` for an infeasible or invalid evaluation, or measures
    /// of the wrong count).
    pub cell: Option<usize>,
}

/// An archive's figures at one moment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArchiveStats {
    /// Cells holding an elite.
    pub elites: usize,
    /// Cells in all.
    pub cells: usize,
    /// `elites / cells`, in `[0, 1]`.
    pub coverage: f64,
    /// [`Archive::qd_score`].
    #[serde(with = "crate::float_serde")]
    pub qd_score: f64,
    /// The lowest elite cost, NaN while the archive is empty.
    #[serde(with = "crate::float_serde")]
    pub best_cost: f64,
}

/// The map of elites: a grid or CVT over the measure space, at most one
/// elite per cell. Serialisable; a deserialised archive is checked (every
/// elite in its own cell, its measures mapping to that cell).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "ArchiveState", into = "ArchiveState")]
pub struct Archive {
    config: ArchiveConfig,
    /// CVT centroids in the unit box (each measure scaled by its range;
    /// empty for a grid).
    centroids: Vec<Vec<f64>>,
    /// The elites, in the order their cells were first filled.
    elites: Vec<Elite>,
    /// For each cell, the index of its elite in `elites`.
    occupant: Vec<Option<usize>>,
}

/// What is serialised of an [`Archive`] (the cell index is rebuilt).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArchiveState {
    config: ArchiveConfig,
    centroids: Vec<Vec<f64>>,
    elites: Vec<Elite>,
}

impl From<Archive> for ArchiveState {
    fn from(a: Archive) -> Self {
        Self {
            config: a.config,
            centroids: a.centroids,
            elites: a.elites,
        }
    }
}

impl TryFrom<ArchiveState> for Archive {
    type Error = GaError;

    fn try_from(state: ArchiveState) -> Result<Self, GaError> {
        state.config.validate()?;
        let cells = state.config.cell_count();
        let dims = state.config.dimensions();
        let is_cvt = matches!(state.config, ArchiveConfig::Cvt { .. });
        let centroids_ok = if is_cvt {
            state.centroids.len() == cells
                && state
                    .centroids
                    .iter()
                    .all(|c| c.len() == dims && c.iter().all(|v| (0.0..=1.0).contains(v)))
        } else {
            state.centroids.is_empty()
        };
        if !centroids_ok {
            return Err(GaError::Checkpoint(format!(
                "the archive's centroids do not fit {cells} cells of {dims} measures"
            )));
        }
        let mut archive = Self {
            config: state.config,
            centroids: state.centroids,
            elites: Vec::with_capacity(state.elites.len()),
            occupant: vec![None; cells],
        };
        for elite in state.elites {
            let measures = elite.evaluation.measures.as_slice();
            let fits = elite.evaluation.is_feasible()
                && measures.len() == dims
                && elite.cell < cells
                && archive.cell_of(measures) == elite.cell
                && archive.occupant[elite.cell].is_none()
                && (elite.threshold >= elite.evaluation.cost
                    || elite.threshold == archive.config.qd_offset());
            if !fits {
                return Err(GaError::Checkpoint(format!(
                    "archive elite of cell {} is infeasible, in the wrong cell, a duplicate or below its threshold",
                    elite.cell
                )));
            }
            archive.occupant[elite.cell] = Some(archive.elites.len());
            archive.elites.push(elite);
        }
        Ok(archive)
    }
}

impl Archive {
    /// An empty archive; a CVT archive's centroids are computed here
    /// (deterministic for its `seed`).
    ///
    /// # Errors
    /// As [`ArchiveConfig::validate`].
    pub fn new(config: ArchiveConfig) -> Result<Self, GaError> {
        config.validate()?;
        let centroids = match &config {
            ArchiveConfig::Grid { .. } => Vec::new(),
            ArchiveConfig::Cvt {
                ranges,
                cells,
                iterations,
                seed,
                ..
            } => cvt_centroids(
                ranges.len(),
                *cells,
                config.cvt_samples(),
                *iterations,
                *seed,
            ),
        };
        let cells = config.cell_count();
        Ok(Self {
            config,
            centroids,
            elites: Vec::new(),
            occupant: vec![None; cells],
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &ArchiveConfig {
        &self.config
    }

    /// The number of measures.
    #[must_use]
    pub fn dimensions(&self) -> usize {
        self.config.dimensions()
    }

    /// The number of cells.
    #[must_use]
    pub fn cells(&self) -> usize {
        self.occupant.len()
    }

    /// The CVT centroids in measure units, one per cell (empty for a grid).
    #[must_use]
    pub fn centroids(&self) -> Vec<Vec<f64>> {
        let ranges = self.config.ranges();
        self.centroids
            .iter()
            .map(|c| {
                c.iter()
                    .zip(ranges)
                    .map(|(u, [lo, hi])| lo + u * (hi - lo))
                    .collect()
            })
            .collect()
    }

    /// The elites, in the order their cells were first filled.
    #[must_use]
    pub fn elites(&self) -> &[Elite] {
        &self.elites
    }

    /// The elite of `cell`, if any.
    #[must_use]
    pub fn elite(&self, cell: usize) -> Option<&Elite> {
        self.occupant
            .get(cell)
            .copied()
            .flatten()
            .map(|i| &self.elites[i])
    }

    /// The number of elites (filled cells).
    #[must_use]
    pub fn len(&self) -> usize {
        self.elites.len()
    }

    /// Whether no cell is filled.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.elites.is_empty()
    }

    /// `len() / cells()`, in `[0, 1]`.
    #[must_use]
    pub fn coverage(&self) -> f64 {
        self.len() as f64 / self.cells() as f64
    }

    /// The QD score: `Σ max(0, qd_offset − cost)` over the elites.
    ///
    /// pyribs maximises an objective and defines the score as
    /// `Σ (objective − offset)`, with an offset below every objective so each
    /// term is positive; for a cost `objective = −cost`, so with
    /// `qd_offset = −offset` the terms are `qd_offset − cost`. Choose
    /// `qd_offset` at or above the worst feasible cost (0 for the gait's J1,
    /// which is the negative distance walked, so a gait that goes nowhere
    /// scores 0). A cost above it counts 0 rather than lowering the score, so
    /// the score never decreases as the archive fills or improves.
    #[must_use]
    pub fn qd_score(&self) -> f64 {
        let offset = self.config.qd_offset();
        self.elites
            .iter()
            .map(|e| (offset - e.evaluation.cost).max(0.0))
            .sum()
    }

    /// The lowest-cost elite (the first such one filled, on ties).
    #[must_use]
    pub fn best(&self) -> Option<&Elite> {
        self.elites.iter().reduce(|a, b| {
            if b.evaluation.cost < a.evaluation.cost {
                b
            } else {
                a
            }
        })
    }

    /// Elites, coverage, QD score and best cost.
    #[must_use]
    pub fn stats(&self) -> ArchiveStats {
        ArchiveStats {
            elites: self.len(),
            cells: self.cells(),
            coverage: self.coverage(),
            qd_score: self.qd_score(),
            best_cost: self.best().map_or(f64::NAN, |e| e.evaluation.cost),
        }
    }

    /// The cell of `measures` (one per dimension, finite), clipped to the
    /// box: the grid cell containing it (the upper end of a range belongs to
    /// the last interval), or the nearest CVT centroid (the lowest index on
    /// ties).
    ///
    /// # Panics
    /// Never: extra measures are ignored and missing ones count as the
    /// range's low end; [`insert`](Self::insert) rejects a wrong count first.
    #[must_use]
    pub fn cell_of(&self, measures: &[f64]) -> usize {
        let ranges = self.config.ranges();
        let unit = |d: usize| {
            let [lo, hi] = ranges[d];
            let m = measures.get(d).copied().unwrap_or(lo);
            ((m - lo) / (hi - lo)).clamp(0.0, 1.0)
        };
        match &self.config {
            ArchiveConfig::Grid { cells, .. } => {
                let mut index = 0;
                for (d, &count) in cells.iter().enumerate() {
                    // `as` saturates, and the clamp keeps the upper end in the last cell.
                    let i = ((unit(d) * count as f64) as usize).min(count - 1);
                    index = index * count + i;
                }
                index
            }
            ArchiveConfig::Cvt { .. } => {
                let point: Vec<f64> = (0..ranges.len()).map(unit).collect();
                nearest(&self.centroids, &point)
            }
        }
    }

    /// Offers a genome and its evaluation (MAP-Elites' and CMA-ME's rule,
    /// learning rate 1): it becomes its cell's elite if it is feasible, its
    /// measures have one value per dimension, and the cell is empty or its
    /// elite costs more. Never raises an elite's cost.
    pub fn insert(&mut self, genome: &[f64], evaluation: Evaluation) -> Insertion {
        self.insert_with_learning_rate(genome, evaluation, 1.0)
    }

    /// [`insert`](Self::insert) with CMA-MAE's threshold rule (Fontaine &
    /// Nikolaidis 2023) at `learning_rate` α in `(0, 1]`: an empty cell's
    /// threshold is `qd_offset` (for α = 1, `+inf`: any feasible genome is
    /// new); a genome beating its cell's threshold `t` moves it to
    /// `(1 − α) t + α cost`. The elite itself is still the lowest cost ever
    /// seen in the cell (pyribs's separate result archive), so the statistics
    /// mean the same for every α.
    pub fn insert_with_learning_rate(
        &mut self,
        genome: &[f64],
        evaluation: Evaluation,
        learning_rate: f64,
    ) -> Insertion {
        let measures = evaluation.measures.as_slice();
        if !evaluation.is_feasible() || measures.len() != self.dimensions() {
            return Insertion {
                status: InsertStatus::NotAdded,
                value: f64::NEG_INFINITY,
                stored: false,
                cell: None,
            };
        }
        let cell = self.cell_of(measures);
        let cost = evaluation.cost;
        let plain = learning_rate >= 1.0;
        match self.occupant[cell] {
            None => {
                let offset = self.config.qd_offset();
                let (threshold, base) = if plain {
                    (f64::INFINITY, 0.0)
                } else {
                    (offset, offset)
                };
                let beats = cost < threshold;
                self.occupant[cell] = Some(self.elites.len());
                self.elites.push(Elite {
                    cell,
                    genome: genome.to_vec(),
                    evaluation,
                    threshold: if beats {
                        moved_threshold(threshold, cost, learning_rate)
                    } else {
                        threshold
                    },
                });
                Insertion {
                    status: if beats {
                        InsertStatus::New
                    } else {
                        InsertStatus::NotAdded
                    },
                    value: base - cost,
                    stored: true,
                    cell: Some(cell),
                }
            }
            Some(i) => {
                let elite = &mut self.elites[i];
                let threshold = elite.threshold;
                let beats = cost < threshold;
                if beats {
                    elite.threshold = moved_threshold(threshold, cost, learning_rate);
                }
                let stored = cost < elite.evaluation.cost;
                if stored {
                    elite.genome.clear();
                    elite.genome.extend_from_slice(genome);
                    elite.evaluation = evaluation;
                }
                Insertion {
                    status: if beats {
                        InsertStatus::Improved
                    } else {
                        InsertStatus::NotAdded
                    },
                    value: threshold - cost,
                    stored,
                    cell: Some(cell),
                }
            }
        }
    }

    /// Picks an elite uniformly at random (`None` while empty).
    pub(crate) fn random_elite<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<&Elite> {
        if self.elites.is_empty() {
            None
        } else {
            Some(&self.elites[rng.random_range(0..self.elites.len())])
        }
    }
}

/// The threshold after a genome of `cost` beat `threshold`; for an empty
/// cell at learning rate 1 (`threshold = inf`), the cost itself.
fn moved_threshold(threshold: f64, cost: f64, learning_rate: f64) -> f64 {
    if learning_rate >= 1.0 || !threshold.is_finite() {
        cost
    } else {
        // Never below the cost, whatever the rounding.
        ((1.0 - learning_rate) * threshold + learning_rate * cost).max(cost)
    }
}

/// Checks that every feasible evaluation told to a QD strategy has one
/// measure per archive dimension.
///
/// # Errors
/// [`GaError::MeasureCount`] for the first that does not.
pub(crate) fn check_measures(dimensions: usize, evaluations: &[Evaluation]) -> Result<(), GaError> {
    for (index, e) in evaluations.iter().enumerate() {
        let got = e.measures.len();
        if e.is_feasible() && got != dimensions {
            return Err(GaError::MeasureCount {
                index,
                expected: dimensions,
                got,
            });
        }
    }
    Ok(())
}

/// The index of the point of `points` nearest `x` (lowest index on ties).
fn nearest(points: &[Vec<f64>], x: &[f64]) -> usize {
    let mut best = (0, f64::INFINITY);
    for (i, p) in points.iter().enumerate() {
        let d2: f64 = p.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
        if d2 < best.1 {
            best = (i, d2);
        }
    }
    best.0
}

/// `cells` centroids by Lloyd's k-means over `samples` uniform points of the
/// unit box, started from the first `cells` samples; a centroid that loses
/// all its samples stays where it is. In the unit box.
fn cvt_centroids(
    dims: usize,
    cells: usize,
    samples: usize,
    iterations: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let points: Vec<Vec<f64>> = (0..samples)
        .map(|_| (0..dims).map(|_| rng.random::<f64>()).collect())
        .collect();
    let mut centroids: Vec<Vec<f64>> = points[..cells].to_vec();
    let mut assigned = vec![usize::MAX; samples];
    for _ in 0..iterations {
        let mut changed = false;
        for (p, a) in points.iter().zip(assigned.iter_mut()) {
            let c = nearest(&centroids, p);
            changed |= c != *a;
            *a = c;
        }
        if !changed {
            break;
        }
        let mut sums = vec![vec![0.0; dims]; cells];
        let mut counts = vec![0usize; cells];
        for (p, &a) in points.iter().zip(&assigned) {
            counts[a] += 1;
            sums[a].iter_mut().zip(p).for_each(|(s, v)| *s += v);
        }
        for ((c, s), &n) in centroids.iter_mut().zip(&sums).zip(&counts) {
            if n > 0 {
                c.iter_mut().zip(s).for_each(|(c, s)| *c = s / n as f64);
            }
        }
    }
    centroids
}
