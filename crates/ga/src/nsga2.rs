//! NSGA-II (Deb, Pratap, Agarwal & Meyarivan 2002): elitist multi-objective
//! search by fast non-dominated sorting and crowding distance, with Deb's
//! constrained dominance, binary tournaments on (rank, crowding), and the
//! GA's crossover and mutation operators in the unit-scaled space.
//!
//! Besides its population it keeps an archive of every feasible
//! non-dominated solution told so far (the front a user picks from), and, with
//! a reference point, the archive's hypervolume in every generation's
//! statistics.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::bounds::{genome_to_unit, unit_to_genome, validate_bounds};
use crate::pareto::{
    crowding_distance, dominates, hypervolume_2d, lexicographic, non_dominated_sort,
};
use crate::record::Record;
use crate::{
    Bound, ConstraintHandling, Crossover, Evaluation, GaError, GenerationStats, Individual,
    Mutation, Strategy,
};

/// Settings of NSGA-II. Every field has a default, so a TOML table may give
/// only the fields it changes; unknown fields are an error.
///
/// | field | default | why |
/// | --- | --- | --- |
/// | `population` | 100 | Deb et al.'s setting for two objectives: enough members to spread along a front |
/// | `crossover` | SBX, `eta = 15` | the usual NSGA-II index (pymoo's default; Deb et al. used 20): children near their parents, for a precise front |
/// | `crossover_probability` | 0.9 | Deb et al.'s setting |
/// | `mutation` | polynomial, `eta = 20` | Deb et al.'s setting: small steps |
/// | `mutation_probability` | `None` = `1 / n` | one gene per child on average, Deb et al.'s setting |
/// | `reference_point` | none | no per-generation hypervolume unless asked for (it depends on the problem's scale) |
/// | `warmup_generations` | 0 | none: NSGA-II from the start |
///
/// With these, population 100 and 250 generations reach the ZDT1–ZDT3 fronts
/// with an IGD of a few `1e-3` (see the crate README). For a problem with a
/// broad trap, such as the gait, the GA's wider operators (SBX `eta = 3`,
/// polynomial `eta = 5`, `0.25` per gene) may explore better: measure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Nsga2Config {
    /// Members of the population, and offspring per generation, `>= 2`.
    pub population: usize,
    /// Crossover operator.
    pub crossover: Crossover,
    /// Probability that a pair of parents is recombined, in `[0, 1]`.
    pub crossover_probability: f64,
    /// Mutation operator.
    pub mutation: Mutation,
    /// Per-gene mutation probability in `[0, 1]`; `None` means `1 / n`.
    pub mutation_probability: Option<f64>,
    /// The reference point of the hypervolume recorded in every
    /// generation's [`GenerationStats::hypervolume`]: two finite
    /// coordinates, worse than every solution of interest in both objectives
    /// (for the gait's (J1, energy), `[0, 10000]`). `None`: not recorded.
    pub reference_point: Option<Vec<f64>>,
    /// The first `warmup_generations` generations rank by the first objective alone,
    /// under Deb's feasibility rules (tournaments and survivors as a single-objective
    /// `(μ + λ)` search), before NSGA-II's ranking takes over. Every evaluation still goes
    /// to the front archive. For a problem whose first objective is hard and whose
    /// trade-off has a trap at its other end (the gait: walking far is hard, standing
    /// still costs the least energy), it first finds good solutions of the hard
    /// objective, whose trade-off NSGA-II then spreads. Left out of the JSON when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub warmup_generations: u64,
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_zero(n: &u64) -> bool {
    *n == 0
}

impl Default for Nsga2Config {
    fn default() -> Self {
        Self {
            population: 100,
            crossover: Crossover::Sbx { eta: 15.0 },
            crossover_probability: 0.9,
            mutation: Mutation::Polynomial { eta: 20.0 },
            mutation_probability: None,
            reference_point: None,
            warmup_generations: 0,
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

impl Nsga2Config {
    /// Checks every setting.
    ///
    /// # Errors
    /// [`GaError::PopulationTooSmall`], [`GaError::InvalidParameter`] (an
    /// operator parameter, a probability, or a non-finite reference
    /// coordinate) or [`GaError::ReferencePointDimension`].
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
        self.crossover.validate()?;
        self.mutation.validate()?;
        check_probability("crossover_probability", self.crossover_probability)?;
        if let Some(p) = self.mutation_probability {
            check_probability("mutation_probability", p)?;
        }
        if let Some(reference) = &self.reference_point {
            if reference.len() != 2 {
                return Err(GaError::ReferencePointDimension {
                    got: reference.len(),
                });
            }
            if let Some(&bad) = reference.iter().find(|v| !v.is_finite()) {
                return Err(GaError::InvalidParameter {
                    name: "reference_point",
                    value: bad,
                    expected: "finite coordinates",
                });
            }
        }
        Ok(())
    }

    fn reference(&self) -> Option<[f64; 2]> {
        match self.reference_point.as_deref() {
            Some(&[a, b]) => Some([a, b]),
            _ => None,
        }
    }
}

/// NSGA-II's whole state. Serialisable (see
/// [`AnyStrategy::to_json`](crate::AnyStrategy::to_json)); a deserialised
/// NSGA-II continues exactly as the original.
///
/// Each generation asks for `population` offspring; `tell` merges them with
/// the parents and keeps the best `population` by (non-dominated rank under
/// [constrained dominance](crate::pareto::constrained_dominates), crowding
/// distance). Evaluations give their objectives with
/// [`Evaluation::multi`]; a single-objective [`Evaluation::new`] counts as the
/// one objective `cost`. [`best`](Strategy::best) and the statistics' cost
/// figures are about the first objective, under Deb's feasibility rules.
///
/// ```
/// use ga::{Bound, Evaluation, Nsga2, Nsga2Config, Strategy};
///
/// let config = Nsga2Config { population: 20, reference_point: Some(vec![2.0, 2.0]), ..Nsga2Config::default() };
/// let mut nsga2 = Nsga2::new(config, vec![Bound::linear(0.0, 1.0); 2], 7)?;
/// for _ in 0..30 {
///     // Schaffer-like: minimise x² and (x - 1)², feasible when y <= 0.5.
///     let evaluations: Vec<Evaluation> = nsga2
///         .ask()
///         .iter()
///         .map(|g| Evaluation::multi([g[0] * g[0], (g[0] - 1.0).powi(2)], (g[1] - 0.5).max(0.0)))
///         .collect();
///     nsga2.tell(&evaluations)?;
/// }
/// let front = nsga2.front(); // feasible, non-dominated, sorted by the first objective
/// assert!(front.len() > 10 && front.iter().all(|i| i.evaluation.is_feasible()));
/// let hv = nsga2.stats().last().and_then(|s| s.hypervolume).ok_or("no hypervolume")?;
/// assert_eq!(Some(hv), nsga2.hypervolume([2.0, 2.0]));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Nsga2 {
    config: Nsga2Config,
    bounds: Vec<Bound>,
    rng: ChaCha8Rng,
    /// The parents, best first (by rank, then crowding).
    population: Vec<Individual>,
    /// The batch handed out by `ask`, valid while `asked`.
    pending: Vec<Vec<f64>>,
    asked: bool,
    /// The number of objectives, fixed by the first valid evaluation told.
    objectives: Option<usize>,
    /// Every feasible non-dominated solution told so far, sorted by
    /// objectives (lexicographically).
    front: Vec<Individual>,
    record: Record,
}

/// NSGA-II ranks by feasibility first: `best` and the statistics use Deb's rules.
const HANDLING: ConstraintHandling = ConstraintHandling::Feasibility;

impl Nsga2 {
    /// An NSGA-II over `bounds`, all of whose randomness comes from a ChaCha8
    /// RNG seeded with `seed`.
    ///
    /// # Errors
    /// Any error of [`Nsga2Config::validate`] or
    /// [`validate_bounds`](crate::validate_bounds).
    pub fn new(config: Nsga2Config, bounds: Vec<Bound>, seed: u64) -> Result<Self, GaError> {
        config.validate()?;
        validate_bounds(&bounds)?;
        Ok(Self {
            config,
            bounds,
            rng: ChaCha8Rng::seed_from_u64(seed),
            population: Vec::new(),
            pending: Vec::new(),
            asked: false,
            objectives: None,
            front: Vec::new(),
            record: Record::default(),
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &Nsga2Config {
        &self.config
    }

    /// Every feasible non-dominated solution told so far (genes, objectives
    /// in [`Evaluation::objective_values`], violation), sorted by the first
    /// objective, then the next. A solution equal in every objective to one
    /// already in it is not added, so the first one found stays.
    #[must_use]
    pub fn front(&self) -> &[Individual] {
        &self.front
    }

    /// The number of objectives, known from the first valid evaluation told.
    #[must_use]
    pub fn objective_count(&self) -> Option<usize> {
        self.objectives
    }

    /// The hypervolume of [`front`](Self::front) against `reference`
    /// (see [`hypervolume_2d`](crate::pareto::hypervolume_2d)); `None` if the
    /// problem does not have 2 objectives. `Some(0.0)` while the front is
    /// empty.
    #[must_use]
    pub fn hypervolume(&self, reference: [f64; 2]) -> Option<f64> {
        match self.objectives {
            Some(2) | None => Some(hypervolume_2d(&self.front_points(), reference)),
            Some(_) => None,
        }
    }

    fn front_points(&self) -> Vec<[f64; 2]> {
        self.front
            .iter()
            .filter_map(|i| match *i.evaluation.objective_values() {
                [a, b] => Some([a, b]),
                _ => None,
            })
            .collect()
    }

    /// Checks a deserialised state: settings, bounds, that every genome has
    /// one gene per bound, and that the front is feasible with one objective
    /// count.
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
            .chain(&self.front)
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
        if self.front.iter().any(|i| !i.evaluation.is_feasible()) {
            return Err(GaError::Checkpoint(
                "the front holds an infeasible solution".into(),
            ));
        }
        let counts = self
            .population
            .iter()
            .chain(&self.front)
            .filter(|i| i.evaluation.is_valid())
            .map(|i| i.evaluation.objective_values().len());
        for got in counts {
            if Some(got) != self.objectives {
                return Err(GaError::Checkpoint(format!(
                    "a solution has {got} objectives, the state says {:?}",
                    self.objectives
                )));
            }
        }
        if self.config.reference_point.is_some() && self.objectives.is_some_and(|m| m != 2) {
            return Err(GaError::Checkpoint(
                "a reference point is set but the problem does not have 2 objectives".into(),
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

    /// `population` children of the parents, picked by binary tournaments on
    /// (rank, crowding distance).
    fn offspring_batch(&mut self) {
        let evaluations: Vec<Evaluation> = self.population.iter().map(|i| i.evaluation).collect();
        // The parents were chosen by generation `generation - 1`'s ranking: rank them alike.
        let warm = self.record.generation <= self.config.warmup_generations;
        let (rank, crowding) = if warm {
            warmup_rank(&evaluations)
        } else {
            rank_and_crowding(&evaluations)
        };
        let size = self.population.len();
        let wanted = self.config.population;
        let rate = self.mutation_rate();
        let n = self.bounds.len();
        let (mut p1, mut p2) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let (mut c1, mut c2) = (vec![0.0; n], vec![0.0; n]);
        let tournament = |rng: &mut ChaCha8Rng| {
            let a = rng.random_range(0..size);
            let b = rng.random_range(0..size);
            let a_wins = rank[a] < rank[b] || (rank[a] == rank[b] && crowding[a] >= crowding[b]);
            if a_wins { a } else { b }
        };
        while self.pending.len() < wanted {
            let i = tournament(&mut self.rng);
            let j = tournament(&mut self.rng);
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

    /// The objective count the batch implies, or the error for the first
    /// evaluation that disagrees.
    fn check_objectives(&self, evaluations: &[Evaluation]) -> Result<Option<usize>, GaError> {
        let mut expected = self.objectives;
        if expected.is_none() && self.config.reference_point.is_some() {
            expected = Some(2);
        }
        for (index, e) in evaluations.iter().enumerate() {
            if !e.is_valid() {
                continue;
            }
            let got = e.objective_values().len();
            match expected {
                None => expected = Some(got),
                Some(m) if m != got => {
                    return Err(GaError::ObjectiveCount {
                        index,
                        expected: m,
                        got,
                    });
                }
                Some(_) => {}
            }
        }
        Ok(
            if self.objectives.is_some() || evaluations.iter().any(Evaluation::is_valid) {
                expected
            } else {
                None
            },
        )
    }

    /// Adds a told solution to the front if it is feasible and no member is
    /// at least as good in every objective; drops the members it dominates.
    fn offer_to_front(&mut self, genome: &[f64], evaluation: Evaluation) {
        if !evaluation.is_feasible() {
            return;
        }
        let f = evaluation.objective_values();
        let covered = self.front.iter().any(|m| {
            let g = m.evaluation.objective_values();
            g == f || dominates(g, f)
        });
        if covered {
            return;
        }
        self.front
            .retain(|m| !dominates(f, m.evaluation.objective_values()));
        self.front.push(Individual {
            genome: genome.to_vec(),
            evaluation,
        });
    }
}

/// Each member's non-dominated rank (0 = first front) and crowding distance
/// within its front.
fn rank_and_crowding(evaluations: &[Evaluation]) -> (Vec<usize>, Vec<f64>) {
    let mut rank = vec![0; evaluations.len()];
    let mut crowding = vec![0.0; evaluations.len()];
    for (r, front) in non_dominated_sort(evaluations).iter().enumerate() {
        for (&i, d) in front.iter().zip(crowding_distance(evaluations, front)) {
            rank[i] = r;
            crowding[i] = d;
        }
    }
    (rank, crowding)
}

/// The warm-up's ranking: each member's place under Deb's rules on the first objective
/// (`cost`), and no crowding.
fn warmup_rank(evaluations: &[Evaluation]) -> (Vec<usize>, Vec<f64>) {
    let mut rank = vec![0; evaluations.len()];
    for (r, i) in HANDLING.ranking(evaluations).into_iter().enumerate() {
        rank[i] = r;
    }
    (rank, vec![0.0; evaluations.len()])
}

/// The indices of the `keep` survivors of `evaluations`, best first: whole
/// fronts while they fit, then the last front's most isolated members.
fn survivors(evaluations: &[Evaluation], keep: usize) -> Vec<usize> {
    let mut chosen = Vec::with_capacity(keep);
    for front in non_dominated_sort(evaluations) {
        if chosen.len() >= keep {
            break;
        }
        let crowding = crowding_distance(evaluations, &front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        // Most isolated first; ties keep index order (the sort is stable).
        order.sort_by(|&a, &b| crowding[b].total_cmp(&crowding[a]));
        let room = keep - chosen.len();
        chosen.extend(order.into_iter().take(room).map(|k| front[k]));
    }
    chosen
}

impl Strategy for Nsga2 {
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

    /// As [`Strategy::tell`]; also [`GaError::ObjectiveCount`] if a valid
    /// evaluation's number of objectives differs from the others' (or from 2
    /// when a reference point is set). The batch then stays pending.
    fn tell(&mut self, evaluations: &[Evaluation]) -> Result<&GenerationStats, GaError> {
        crate::strategy::check_told(self.asked, self.pending.len(), evaluations)?;
        self.objectives = self.check_objectives(evaluations)?;
        let mut merged = core::mem::take(&mut self.population);
        let pending = core::mem::take(&mut self.pending);
        for (genome, &evaluation) in pending.into_iter().zip(evaluations) {
            self.record.offer(HANDLING, &genome, evaluation);
            self.offer_to_front(&genome, evaluation);
            merged.push(Individual { genome, evaluation });
        }
        self.front.sort_by(|a, b| {
            lexicographic(
                a.evaluation.objective_values(),
                b.evaluation.objective_values(),
            )
        });
        let merged_evaluations: Vec<Evaluation> = merged.iter().map(|i| i.evaluation).collect();
        let order = if self.record.generation < self.config.warmup_generations {
            let mut order = HANDLING.ranking(&merged_evaluations);
            order.truncate(self.config.population);
            order
        } else {
            survivors(&merged_evaluations, self.config.population)
        };
        let mut slots: Vec<Option<Individual>> = merged.into_iter().map(Some).collect();
        self.population = order.into_iter().filter_map(|i| slots[i].take()).collect();
        self.asked = false;
        let hypervolume = self
            .config
            .reference()
            .map(|r| hypervolume_2d(&self.front_points(), r));
        let front_size = self.front.len();
        let members = self
            .population
            .iter()
            .map(|i| (i.genome.as_slice(), &i.evaluation));
        self.record
            .finish_generation(&self.bounds, HANDLING, evaluations, members);
        let last = self.record.history.len() - 1;
        let stats = &mut self.record.history[last];
        stats.front_size = Some(front_size);
        stats.hypervolume = hypervolume;
        Ok(stats)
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

impl From<Nsga2> for crate::AnyStrategy {
    fn from(s: Nsga2) -> Self {
        Self::Nsga2(s)
    }
}
