//! MAP-Elites (Mouret & Clune 2015): keep the best genome of every cell of a
//! map of behaviours, and breed new genomes from elites picked uniformly from
//! the map.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::bounds::{genome_to_unit, unit_to_genome, validate_bounds};
use crate::operators::{mirror_unit, standard_normal};
use crate::qd::{QdGeneration, QdState};
use crate::{
    Archive, ArchiveConfig, Bound, Evaluation, GaError, GenerationStats, Individual, Strategy,
};

/// How MAP-Elites makes a child from elites, in the unit-scaled space (log
/// genes in log space), mirrored back into the bounds.
///
/// In TOML: `variation = { kind = "iso_line", iso_sigma = 0.01, line_sigma = 0.2 }`
/// or `variation = { kind = "gaussian", sigma = 0.05 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Variation {
    /// `x + sigma N(0, I)` of one elite `x` (pyribs's `GaussianEmitter`).
    Gaussian {
        /// Standard deviation, finite and `> 0`.
        sigma: f64,
    },
    /// Iso+line variation (Vassiliades & Mouret 2018, pyribs's
    /// `IsoLineEmitter`): `x + iso_sigma N(0, I) + line_sigma N(0, 1) (y − x)`
    /// of two elites `x`, `y`: it steps along the line between elites, which
    /// in a map of good genomes often runs through other good genomes.
    IsoLine {
        /// Isotropic standard deviation, finite and `>= 0`.
        iso_sigma: f64,
        /// Standard deviation along the line, finite and `>= 0`.
        line_sigma: f64,
    },
}

impl Default for Variation {
    /// Iso+line with `iso_sigma = 0.01`, `line_sigma = 0.2`, the values of
    /// Vassiliades & Mouret and pyribs's defaults.
    fn default() -> Self {
        Self::IsoLine {
            iso_sigma: 0.01,
            line_sigma: 0.2,
        }
    }
}

impl Variation {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`GaError::InvalidParameter`].
    pub fn validate(&self) -> Result<(), GaError> {
        let checks: &[(&'static str, f64, bool, &'static str)] = match *self {
            Self::Gaussian { sigma } => {
                &[("variation.sigma", sigma, sigma > 0.0, "a finite number > 0")]
            }
            Self::IsoLine {
                iso_sigma,
                line_sigma,
            } => &[
                (
                    "variation.iso_sigma",
                    iso_sigma,
                    iso_sigma >= 0.0,
                    "a finite number >= 0",
                ),
                (
                    "variation.line_sigma",
                    line_sigma,
                    line_sigma >= 0.0,
                    "a finite number >= 0",
                ),
            ],
        };
        for &(name, value, ok, expected) in checks {
            if !(ok && value.is_finite()) {
                return Err(GaError::InvalidParameter {
                    name,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// Settings of MAP-Elites. Every field has a default, so a TOML table may
/// give only the fields it changes; unknown fields are an error.
///
/// | field | default | why |
/// | --- | --- | --- |
/// | `archive` | a 20 × 20 grid over `[0, 1]²` | a placeholder: give the problem's measures' ranges |
/// | `batch_size` | 50 | the GA's population: as many simulations per generation |
/// | `variation` | iso+line, 0.01 and 0.2 | see [`Variation`] |
///
/// The first batch, and every batch while the archive is empty (no feasible
/// genome yet), is uniform random in the bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapElitesConfig {
    /// The map.
    pub archive: ArchiveConfig,
    /// Genomes per generation, in `[1, MAX_POPULATION]`.
    pub batch_size: usize,
    /// How children are bred from elites.
    pub variation: Variation,
}

impl Default for MapElitesConfig {
    fn default() -> Self {
        Self {
            archive: ArchiveConfig::default(),
            batch_size: 50,
            variation: Variation::default(),
        }
    }
}

impl MapElitesConfig {
    /// Checks every setting.
    ///
    /// # Errors
    /// [`GaError::PopulationTooSmall`] for a batch of 0,
    /// [`GaError::PopulationTooLarge`], [`GaError::InvalidParameter`] or
    /// [`GaError::InvalidArchive`].
    pub fn validate(&self) -> Result<(), GaError> {
        check_batch(self.batch_size)?;
        self.variation.validate()?;
        self.archive.validate()
    }
}

/// Checks a QD strategy's batch size: `1..=MAX_POPULATION`.
pub(crate) fn check_batch(batch: usize) -> Result<(), GaError> {
    if batch == 0 {
        return Err(GaError::PopulationTooSmall { population: batch });
    }
    if batch > crate::MAX_POPULATION {
        return Err(GaError::PopulationTooLarge {
            population: batch,
            max: crate::MAX_POPULATION,
        });
    }
    Ok(())
}

/// MAP-Elites' whole state, its archive included. Serialisable (see
/// [`AnyStrategy::to_json`](crate::AnyStrategy::to_json)); a deserialised
/// MAP-Elites continues exactly as the original.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapElites {
    config: MapElitesConfig,
    bounds: Vec<Bound>,
    rng: ChaCha8Rng,
    /// The batch handed out by `ask`, valid while `asked`.
    pending: Vec<Vec<f64>>,
    asked: bool,
    state: QdState,
}

impl MapElites {
    /// MAP-Elites over `bounds`, all of whose randomness comes from a
    /// ChaCha8 RNG seeded with `seed` (a CVT archive's centroids come from
    /// the archive's own seed).
    ///
    /// # Errors
    /// Any error of [`MapElitesConfig::validate`] or
    /// [`validate_bounds`](crate::validate_bounds).
    pub fn new(config: MapElitesConfig, bounds: Vec<Bound>, seed: u64) -> Result<Self, GaError> {
        config.validate()?;
        validate_bounds(&bounds)?;
        let state = QdState::new(&config.archive)?;
        Ok(Self {
            config,
            bounds,
            rng: ChaCha8Rng::seed_from_u64(seed),
            pending: Vec::new(),
            asked: false,
            state,
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &MapElitesConfig {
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

    /// Checks a deserialised state: settings, bounds, archive and genome
    /// sizes.
    ///
    /// # Errors
    /// The configuration errors, or [`GaError::Checkpoint`].
    pub fn validate_state(&self) -> Result<(), GaError> {
        self.config.validate()?;
        validate_bounds(&self.bounds)?;
        let n = self.bounds.len();
        self.state.validate(&self.config.archive, n)?;
        if self.pending.iter().any(|g| g.len() != n) {
            return Err(GaError::Checkpoint(format!(
                "a pending genome does not have {n} genes"
            )));
        }
        Ok(())
    }

    /// One child of elites picked uniformly, in the unit space.
    fn child(&mut self, x: &mut Vec<f64>, y: &mut Vec<f64>) -> Vec<f64> {
        let archive = &self.state.archive;
        // The archive is not empty here.
        if let Some(e) = archive.random_elite(&mut self.rng) {
            genome_to_unit(&self.bounds, &e.genome, x);
        }
        match self.config.variation {
            Variation::Gaussian { sigma } => x
                .iter()
                .map(|v| mirror_unit(v + sigma * standard_normal(&mut self.rng)))
                .collect(),
            Variation::IsoLine {
                iso_sigma,
                line_sigma,
            } => {
                if let Some(e) = archive.random_elite(&mut self.rng) {
                    genome_to_unit(&self.bounds, &e.genome, y);
                }
                let line = line_sigma * standard_normal(&mut self.rng);
                x.iter()
                    .zip(y.iter())
                    .map(|(a, b)| {
                        mirror_unit(a + iso_sigma * standard_normal(&mut self.rng) + line * (b - a))
                    })
                    .collect()
            }
        }
    }
}

impl Strategy for MapElites {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn ask(&mut self) -> &[Vec<f64>] {
        self.state.record.start_clock();
        if !self.asked {
            self.pending.clear();
            let n = self.bounds.len();
            let (mut x, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for _ in 0..self.config.batch_size {
                let unit: Vec<f64> = if self.state.archive.is_empty() {
                    (0..n).map(|_| self.rng.random::<f64>()).collect()
                } else {
                    self.child(&mut x, &mut y)
                };
                self.pending.push(unit_to_genome(&self.bounds, &unit));
            }
            self.asked = true;
        }
        &self.pending
    }

    fn tell(&mut self, evaluations: &[Evaluation]) -> Result<&GenerationStats, GaError> {
        crate::strategy::check_told(self.asked, self.pending.len(), evaluations)?;
        self.state.check(evaluations)?;
        let genomes = std::mem::take(&mut self.pending);
        self.state.tell(genomes, evaluations, 1.0);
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

impl From<MapElites> for crate::AnyStrategy {
    fn from(s: MapElites) -> Self {
        Self::MapElites(s)
    }
}
