//! The real-coded genetic algorithm: generational, with elitism, tournament
//! selection, SBX or BLX-α crossover and polynomial or Gaussian mutation, all
//! in the unit-scaled space.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::bounds::{genome_to_unit, unit_to_genome, validate_bounds};
use crate::record::Record;
use crate::{
    Bound, ConstraintHandling, Crossover, Evaluation, GaError, GenerationStats, Individual,
    Mutation, Selection, Strategy,
};

/// Settings of the GA. Every field has a default, so a TOML table may give
/// only the fields it changes; unknown fields are an error.
///
/// | field | default | why |
/// | --- | --- | --- |
/// | `population` | 50 | about 4 × the 12 gait genes: enough spread for SBX to recombine, few enough simulations per generation |
/// | `elitism` | 2 | the best never gets lost, while 48 of 50 slots still explore |
/// | `selection` | binary tournament | mild pressure, keeps diversity (see [`Selection`]) |
/// | `crossover` | SBX, `eta = 3` | wide children: keeps exploring past the gait problem's trap of barely-stepping gaits (see [`Crossover`]) |
/// | `crossover_probability` | 0.9 | most children recombine; 10 % are mutated copies |
/// | `mutation` | polynomial, `eta = 5` | moderate steps, bounded (see [`Mutation`]) |
/// | `mutation_probability` | 0.25 per gene | three of the 12 gait genes mutated per child on average; `None` means 1 / n |
/// | `constraints` | Deb's feasibility rules | no weight to tune (see [`ConstraintHandling`]) |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaConfig {
    /// Individuals per generation, `>= 2`.
    pub population: usize,
    /// Best individuals copied unchanged into the next generation,
    /// `< population`. They are not re-evaluated, so every generation after
    /// the first asks for `population - elitism` genomes.
    pub elitism: usize,
    /// Parent selection.
    pub selection: Selection,
    /// Crossover operator.
    pub crossover: Crossover,
    /// Probability that a pair of parents is recombined, in `[0, 1]`.
    pub crossover_probability: f64,
    /// Mutation operator.
    pub mutation: Mutation,
    /// Per-gene mutation probability in `[0, 1]`; `None` means `1 / n`.
    pub mutation_probability: Option<f64>,
    /// Constraint handling used for ranking.
    pub constraints: ConstraintHandling,
}

impl Default for GaConfig {
    fn default() -> Self {
        Self {
            population: 50,
            elitism: 2,
            selection: Selection::default(),
            crossover: Crossover::default(),
            crossover_probability: 0.9,
            mutation: Mutation::default(),
            mutation_probability: Some(0.25),
            constraints: ConstraintHandling::default(),
        }
    }
}

fn check_probability(name: &'static str, p: f64) -> Result<(), GaError> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(GaError::InvalidParameter {
            name,
            value: p,
            expected: "a probability in [0, 1]",
        })
    }
}

impl GaConfig {
    /// Checks every setting.
    ///
    /// # Errors
    /// [`GaError::PopulationTooSmall`], [`GaError::PopulationTooLarge`], [`GaError::ElitismTooLarge`],
    /// [`GaError::TournamentSize`] or [`GaError::InvalidParameter`].
    pub fn validate(&self) -> Result<(), GaError> {
        if self.population < 2 {
            return Err(GaError::PopulationTooSmall {
                population: self.population,
            });
        }
        if self.population > crate::MAX_POPULATION {
            return Err(GaError::PopulationTooLarge {
                population: self.population,
                max: crate::MAX_POPULATION,
            });
        }
        if self.elitism >= self.population {
            return Err(GaError::ElitismTooLarge {
                elitism: self.elitism,
                population: self.population,
            });
        }
        self.selection.validate(self.population)?;
        self.crossover.validate()?;
        self.mutation.validate()?;
        check_probability("crossover_probability", self.crossover_probability)?;
        if let Some(p) = self.mutation_probability {
            check_probability("mutation_probability", p)?;
        }
        self.constraints.validate()
    }
}

/// The genetic algorithm's whole state. Serialisable (see
/// [`AnyStrategy::to_json`](crate::AnyStrategy::to_json)); a deserialised GA
/// continues exactly as the original.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ga {
    config: GaConfig,
    bounds: Vec<Bound>,
    rng: ChaCha8Rng,
    /// The evaluated population, elites first.
    population: Vec<Individual>,
    /// The batch handed out by `ask`, valid while `asked`.
    pending: Vec<Vec<f64>>,
    asked: bool,
    record: Record,
}

impl Ga {
    /// A GA over `bounds`, all of whose randomness comes from a ChaCha8 RNG
    /// seeded with `seed`.
    ///
    /// # Errors
    /// Any error of [`GaConfig::validate`] or
    /// [`validate_bounds`](crate::validate_bounds).
    pub fn new(config: GaConfig, bounds: Vec<Bound>, seed: u64) -> Result<Self, GaError> {
        config.validate()?;
        validate_bounds(&bounds)?;
        Ok(Self {
            config,
            bounds,
            rng: ChaCha8Rng::seed_from_u64(seed),
            population: Vec::new(),
            pending: Vec::new(),
            asked: false,
            record: Record::default(),
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &GaConfig {
        &self.config
    }

    /// Checks a deserialised state: settings, bounds, and that every genome
    /// has one gene per bound.
    ///
    /// # Errors
    /// The configuration errors, or [`GaError::Checkpoint`].
    pub fn validate_state(&self) -> Result<(), GaError> {
        self.config.validate()?;
        validate_bounds(&self.bounds)?;
        let n = self.bounds.len();
        let genomes = self
            .population
            .iter()
            .map(|i| &i.genome)
            .chain(&self.pending);
        if genomes.clone().any(|g| g.len() != n) {
            return Err(GaError::Checkpoint(format!(
                "a genome does not have {n} genes"
            )));
        }
        if self.population.len() > self.config.population {
            return Err(GaError::Checkpoint(
                "population larger than configured".into(),
            ));
        }
        Ok(())
    }

    fn mutation_rate(&self) -> f64 {
        self.config
            .mutation_probability
            .unwrap_or(1.0 / self.bounds.len() as f64)
    }

    /// Uniform random genomes in the unit-scaled space (log-uniform for
    /// log-scale genes).
    fn initial_batch(&mut self) {
        let n = self.bounds.len();
        for _ in 0..self.config.population {
            let unit: Vec<f64> = (0..n).map(|_| self.rng.random::<f64>()).collect();
            self.pending.push(unit_to_genome(&self.bounds, &unit));
        }
    }

    /// `population - elitism` children of the current population.
    fn offspring_batch(&mut self) {
        let evaluations: Vec<Evaluation> = self.population.iter().map(|i| i.evaluation).collect();
        let mut rank = vec![0; evaluations.len()];
        for (r, i) in self
            .config
            .constraints
            .ranking(&evaluations)
            .into_iter()
            .enumerate()
        {
            rank[i] = r;
        }
        let wanted = self.config.population - self.config.elitism;
        let rate = self.mutation_rate();
        let n = self.bounds.len();
        let (mut p1, mut p2) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let (mut c1, mut c2) = (vec![0.0; n], vec![0.0; n]);
        while self.pending.len() < wanted {
            let i = self.config.selection.select(&rank, &mut self.rng);
            let j = self.config.selection.select(&rank, &mut self.rng);
            genome_to_unit(&self.bounds, &self.population[i].genome, &mut p1);
            genome_to_unit(&self.bounds, &self.population[j].genome, &mut p2);
            if self.rng.random_bool(self.config.crossover_probability) {
                self.config
                    .crossover
                    .apply(&p1, &p2, &mut c1, &mut c2, &mut self.rng);
            } else {
                c1.copy_from_slice(&p1);
                c2.copy_from_slice(&p2);
            }
            self.config.mutation.apply(&mut c1, rate, &mut self.rng);
            self.config.mutation.apply(&mut c2, rate, &mut self.rng);
            self.pending.push(unit_to_genome(&self.bounds, &c1));
            if self.pending.len() < wanted {
                self.pending.push(unit_to_genome(&self.bounds, &c2));
            }
        }
    }

    /// The `elitism` best members of the current population, best first.
    fn elites(&self) -> Vec<Individual> {
        let evaluations: Vec<Evaluation> = self.population.iter().map(|i| i.evaluation).collect();
        let ranking = self.config.constraints.ranking(&evaluations);
        ranking
            .into_iter()
            .take(self.config.elitism)
            .map(|i| self.population[i].clone())
            .collect()
    }
}

impl Strategy for Ga {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn ask(&mut self) -> &[Vec<f64>] {
        self.record.start_clock();
        if !self.asked {
            self.pending.clear();
            if self.population.is_empty() {
                self.initial_batch();
            } else {
                self.offspring_batch();
            }
            self.asked = true;
        }
        &self.pending
    }

    fn tell(&mut self, evaluations: &[Evaluation]) -> Result<&GenerationStats, GaError> {
        crate::strategy::check_told(self.asked, self.pending.len(), evaluations)?;
        let handling = self.config.constraints;
        let mut next = self.elites();
        for (genome, &evaluation) in self.pending.drain(..).zip(evaluations) {
            self.record.offer(handling, &genome, evaluation);
            next.push(Individual { genome, evaluation });
        }
        self.population = next;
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

impl From<Ga> for crate::AnyStrategy {
    fn from(s: Ga) -> Self {
        Self::Ga(s)
    }
}
