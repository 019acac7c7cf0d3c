//! CMA-ME (Fontaine et al. 2020) and CMA-MAE (Fontaine & Nikolaidis 2023):
//! several CMA-ES emitters, each ranking its samples by how much they
//! improve the map of elites rather than by cost, so each climbs towards
//! empty or improvable cells.
//!
//! CMA-ME's improvement emitters, as pyribs's defaults
//! (`EvolutionStrategyEmitter` with `ranker = "2imp"`,
//! `selection_rule = "filter"`, `restart_rule = "no_improvement"`): samples
//! that filled a new cell come first (lowest cost first), then those that
//! improved an elite (largest improvement first), then the rest; the parents
//! are the samples that entered the archive; an emitter restarts from a
//! random elite when none did, or when its CMA-ES has converged.
//!
//! With a learning rate below 1 it is CMA-MAE (pyribs's `ranker = "imp"`,
//! `selection_rule = "mu"`, `restart_rule = "basic"`): samples ranked by
//! their improvement over the cell's threshold alone, the best half the
//! parents, restarts only on convergence (or when no sample is feasible).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::bounds::{genome_to_unit, validate_bounds};
use crate::map_elites::check_batch;
use crate::qd::{QdGeneration, QdState};
use crate::{
    Archive, ArchiveConfig, Bound, CmaEs, CmaEsConfig, Evaluation, GaError, GenerationStats,
    Individual, InsertStatus, Insertion, Strategy,
};

/// Settings of CMA-MAE (by default) or, with `learning_rate = 1`, CMA-ME. Every field
/// has a default, so a TOML table may give only the fields it changes;
/// unknown fields are an error.
///
/// | field | default | why |
/// | --- | --- | --- |
/// | `archive` | a 20 × 20 grid over `[0, 1]²` | a placeholder: give the problem's measures' ranges |
/// | `emitters` | 5 | five searches in different corners of the map; with 12 genes 55 genomes per generation, about the GA's 50 |
/// | `population` | `None` = `4 + floor(3 ln n)` per emitter (11 for 12 genes) | Hansen's default λ |
/// | `initial_sigma` | 0.1 | a tenth of the unit box: an emitter explores around its elite rather than across the whole map; the best of 0.1, 0.2 and 0.3 on the 10- and 20-gene projected sphere (crate README) |
/// | `learning_rate` | 0.5 (CMA-MAE) | on the projected sphere (10 to 20 genes, 10 000 to 100 000 evaluations) a higher QD score than CMA-ME (α = 1) in every setting measured, by 2 to 14 %; pyribs's 0.01 anneals too slowly for these budgets (crate README) |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CmaMeConfig {
    /// The map.
    pub archive: ArchiveConfig,
    /// CMA-ES emitters, `>= 1`; each samples `population` genomes per
    /// generation (at most [`MAX_POPULATION`](crate::MAX_POPULATION) in all).
    pub emitters: usize,
    /// Genomes per emitter per generation λ, `>= 2`; `None` for
    /// `4 + floor(3 ln n)`.
    pub population: Option<usize>,
    /// Each emitter's initial step size in the unit-scaled space, finite and
    /// `> 0`; every restart starts with it again.
    pub initial_sigma: f64,
    /// The archive's learning rate α in `(0, 1]`: 1 is CMA-ME; below 1,
    /// CMA-MAE, whose empty cells' threshold is the archive's `qd_offset`
    /// (pyribs's `threshold_min`), so set that to the worst cost worth
    /// keeping.
    pub learning_rate: f64,
}

impl Default for CmaMeConfig {
    fn default() -> Self {
        Self {
            archive: ArchiveConfig::default(),
            emitters: 5,
            population: None,
            initial_sigma: 0.1,
            learning_rate: 0.5,
        }
    }
}

impl CmaMeConfig {
    /// Checks every setting.
    ///
    /// # Errors
    /// [`GaError::PopulationTooSmall`], [`GaError::PopulationTooLarge`],
    /// [`GaError::InvalidParameter`] or [`GaError::InvalidArchive`].
    pub fn validate(&self) -> Result<(), GaError> {
        if self.emitters == 0 {
            return Err(GaError::InvalidParameter {
                name: "emitters",
                value: 0.0,
                expected: "at least 1 emitter",
            });
        }
        self.emitter_config().validate()?;
        let lambda = self.population.unwrap_or(2);
        check_batch(self.emitters.saturating_mul(lambda))?;
        let rate = self.learning_rate;
        if !(rate > 0.0 && rate <= 1.0) {
            return Err(GaError::InvalidParameter {
                name: "learning_rate",
                value: rate,
                expected: "a number in (0, 1]",
            });
        }
        self.archive.validate()
    }

    /// The settings of each emitter's CMA-ES: no restarts of its own (the
    /// emitter restarts it at an elite), the default tolerances.
    fn emitter_config(&self) -> CmaEsConfig {
        CmaEsConfig {
            population: self.population,
            initial_sigma: self.initial_sigma,
            max_restarts: 0,
            ..CmaEsConfig::default()
        }
    }

    /// Whether this is CMA-MAE.
    fn annealing(&self) -> bool {
        self.learning_rate < 1.0
    }
}

/// CMA-ME's (or CMA-MAE's) whole state: its emitters and archive.
/// Serialisable (see [`AnyStrategy::to_json`](crate::AnyStrategy::to_json));
/// a deserialised CMA-ME continues exactly as the original.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmaMe {
    config: CmaMeConfig,
    bounds: Vec<Bound>,
    /// Picks the elites emitters restart at.
    rng: ChaCha8Rng,
    /// Each a CMA-ES used as a distribution (its own seeded RNG samples).
    emitters: Vec<CmaEs>,
    /// Emitter restarts so far.
    restarts: u64,
    /// The emitters' batches, concatenated, valid while `asked`.
    pending: Vec<Vec<f64>>,
    asked: bool,
    state: QdState,
}

impl CmaMe {
    /// CMA-ME over `bounds`, all of whose randomness comes from ChaCha8 RNGs
    /// seeded from `seed` (each emitter's from the strategy's, at creation).
    /// Each emitter starts at a uniform random point of the bounds.
    ///
    /// # Errors
    /// Any error of [`CmaMeConfig::validate`] or
    /// [`validate_bounds`](crate::validate_bounds).
    pub fn new(config: CmaMeConfig, bounds: Vec<Bound>, seed: u64) -> Result<Self, GaError> {
        config.validate()?;
        validate_bounds(&bounds)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let emitter = config.emitter_config();
        let emitters = (0..config.emitters)
            .map(|_| CmaEs::new(emitter.clone(), bounds.clone(), rng.random()))
            .collect::<Result<Vec<_>, _>>()?;
        let total: usize = emitters.iter().map(CmaEs::lambda).sum();
        check_batch(total)?;
        let state = QdState::new(&config.archive)?;
        Ok(Self {
            config,
            bounds,
            rng,
            emitters,
            restarts: 0,
            pending: Vec::new(),
            asked: false,
            state,
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &CmaMeConfig {
        &self.config
    }

    /// The map of elites.
    #[must_use]
    pub fn archive(&self) -> &Archive {
        &self.state.archive
    }

    /// The archive after every completed generation, oldest first.
    #[must_use]
    pub fn qd_history(&self) -> &[QdGeneration] {
        &self.state.history
    }

    /// Emitter restarts so far (all emitters).
    #[must_use]
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// Checks a deserialised state: settings, bounds, emitters, archive and
    /// genome sizes.
    ///
    /// # Errors
    /// The configuration errors, or [`GaError::Checkpoint`].
    pub fn validate_state(&self) -> Result<(), GaError> {
        self.config.validate()?;
        validate_bounds(&self.bounds)?;
        let n = self.bounds.len();
        self.state.validate(&self.config.archive, n)?;
        let expected = self.config.emitter_config();
        if self.emitters.len() != self.config.emitters {
            return Err(GaError::Checkpoint(format!(
                "{} emitters in the state, {} configured",
                self.emitters.len(),
                self.config.emitters
            )));
        }
        for e in &self.emitters {
            e.validate_state()?;
            if e.config() != &expected || e.bounds() != self.bounds.as_slice() {
                return Err(GaError::Checkpoint(
                    "an emitter's settings or bounds differ from the strategy's".into(),
                ));
            }
        }
        let total: usize = self.emitters.iter().map(CmaEs::lambda).sum();
        let batch_ok = !self.asked || self.pending.len() == total;
        if !batch_ok || self.pending.iter().any(|g| g.len() != n) {
            return Err(GaError::Checkpoint(format!(
                "the pending batch does not fit {total} genomes of {n} genes"
            )));
        }
        Ok(())
    }

    /// The order in which an emitter ranks its samples (best first) and how
    /// many of them are parents.
    fn ranking(&self, insertions: &[Insertion]) -> (Vec<usize>, usize) {
        let mut order: Vec<usize> = (0..insertions.len()).collect();
        let stage = |s: InsertStatus| match s {
            InsertStatus::New => 0,
            InsertStatus::Improved => 1,
            InsertStatus::NotAdded => 2,
        };
        if self.config.annealing() {
            order.sort_by(|&a, &b| insertions[b].value.total_cmp(&insertions[a].value));
            let half = insertions.len() / 2;
            let parents = order
                .iter()
                .take(half)
                .filter(|&&i| insertions[i].value.is_finite())
                .count();
            (order, parents)
        } else {
            order.sort_by(|&a, &b| {
                let (x, y) = (&insertions[a], &insertions[b]);
                stage(x.status)
                    .cmp(&stage(y.status))
                    .then(y.value.total_cmp(&x.value))
            });
            let added = insertions
                .iter()
                .filter(|i| i.status != InsertStatus::NotAdded)
                .count();
            (order, added)
        }
    }
}

impl Strategy for CmaMe {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn ask(&mut self) -> &[Vec<f64>] {
        self.state.record.start_clock();
        if !self.asked {
            self.pending.clear();
            let mut unit = Vec::with_capacity(self.bounds.len());
            for emitter in &mut self.emitters {
                // A fresh emitter restarts at a random elite; with none yet,
                // its CMA-ES draws a uniform random mean itself.
                if emitter.is_fresh()
                    && let Some(elite) = self.state.archive.random_elite(&mut self.rng)
                {
                    genome_to_unit(&self.bounds, &elite.genome, &mut unit);
                    emitter.start_at(unit.clone());
                }
                self.pending.extend_from_slice(emitter.ask());
            }
            self.asked = true;
        }
        &self.pending
    }

    fn tell(&mut self, evaluations: &[Evaluation]) -> Result<&GenerationStats, GaError> {
        crate::strategy::check_told(self.asked, self.pending.len(), evaluations)?;
        self.state.check(evaluations)?;
        let genomes = std::mem::take(&mut self.pending);
        let insertions = self
            .state
            .tell(genomes, evaluations, self.config.learning_rate);
        let mut start = 0;
        for i in 0..self.emitters.len() {
            let lambda = self.emitters[i].lambda();
            let (order, parents) = self.ranking(&insertions[start..start + lambda]);
            if self.emitters[i].adapt(&order, parents) {
                self.restarts += 1;
            }
            start += lambda;
        }
        self.asked = false;
        Ok(self.state.finish(&self.bounds, evaluations))
    }

    fn best(&self) -> Option<&Individual> {
        self.state.record.best.as_ref()
    }

    fn generation(&self) -> u64 {
        self.state.record.generation
    }

    fn evaluations(&self) -> u64 {
        self.state.record.evaluations
    }

    fn stats(&self) -> &[GenerationStats] {
        &self.state.record.history
    }

    fn population(&self) -> &[Individual] {
        &self.state.population
    }

    fn generations_since_improvement(&self) -> u64 {
        self.state.record.generations_since_improvement()
    }
}

impl From<CmaMe> for crate::AnyStrategy {
    fn from(s: CmaMe) -> Self {
        Self::CmaMe(s)
    }
}
