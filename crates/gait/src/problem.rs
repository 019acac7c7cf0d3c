//! The gait as an optimisation problem for `ga`: 12 bounded genes and the feedback genes the
//! search box lists (`GeneLayout`), J1 or J2 (or the two objectives J1 and energy, for
//! NSGA-II), and the constraints `theta2 > 0`, `theta3 > 0` as a violation; optionally scored
//! over randomised benches (`robust`), the costs aggregated.

use std::format;
use std::string::{String, ToString};
use std::vec;
use std::vec::Vec;

use crate::costs::Costs;
use crate::descriptors::Descriptor;
use crate::error::GaitError;
use crate::genome::{GeneLayout, Genome};
use crate::robust::{Aggregate, Randomize};
use crate::rollout::Simulator;
use crate::search_box::SearchBox;
use crate::settings::Settings;
use kernels::Kernel;

/// Which cost the optimiser minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// `J1 = -sum x_b`: distance only.
    #[default]
    J1,
    /// `J2 = J1 + w_E sum (theta2^2 + theta3^2)`: distance and energy.
    J2,
}

impl Objective {
    /// Every cost, in the order they are listed to users.
    pub const ALL: [Self; 2] = [Self::J1, Self::J2];

    /// Its name in files, on the command line and in Python (`"j1"`, `"j2"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::J1 => "j1",
            Self::J2 => "j2",
        }
    }

    /// Other spellings accepted for it (`"J1"`, `"J2"`).
    pub const fn aliases(self) -> &'static [&'static str] {
        match self {
            Self::J1 => &["J1"],
            Self::J2 => &["J2"],
        }
    }

    /// One line on what it is.
    pub const fn description(self) -> &'static str {
        match self {
            Self::J1 => "distance only: J1 = -sum x_b",
            Self::J2 => "distance and energy: J2 = J1 + w_E sum(theta2^2 + theta3^2)",
        }
    }

    /// The cost called `name` (its [`name`](Self::name) or an [alias](Self::aliases)).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == name || c.aliases().contains(&name))
    }

    /// The optimiser a run of this cost uses when none is named, in the CLI and in Python:
    /// NSGA-II for J2 (the weighted cost's GA search ends on the standing pose, the front's
    /// lowest-J2 gait walks: `docs/reproduction.md`), the GA for J1.
    pub const fn default_strategy(self) -> ga::StrategyKind {
        match self {
            Self::J1 => ga::StrategyKind::Ga,
            Self::J2 => ga::StrategyKind::Nsga2,
        }
    }
}

/// The optimiser `kind` with the defaults the CLI and Python run: `ga`'s, and for NSGA-II
/// the gait's ([`nsga2_config`]).
pub fn strategy_config(kind: ga::StrategyKind) -> ga::StrategyConfig {
    match kind {
        ga::StrategyKind::Ga => ga::StrategyConfig::Ga(ga::GaConfig::default()),
        ga::StrategyKind::CmaEs => ga::StrategyConfig::CmaEs(ga::CmaEsConfig::default()),
        ga::StrategyKind::Nsga2 => ga::StrategyConfig::Nsga2(nsga2_config()),
        ga::StrategyKind::MapElites => ga::StrategyConfig::MapElites(Default::default()),
        ga::StrategyKind::CmaMe => ga::StrategyConfig::CmaMe(Default::default()),
    }
}

/// A gait problem: the simulator, the cost, whether constraints apply, and the search box as
/// `ga` bounds (the time constants on a log scale).
///
/// ```
/// use ga::Problem;
/// use gait::{GaitProblem, Genome, Objective, SearchBox, Settings};
/// let problem = GaitProblem::new(Settings::default(), &SearchBox::default(), Objective::J1, true)?;
/// let e = problem.evaluate(&Genome::EXAMPLE.to_array());
/// assert!(e.cost.is_finite());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct GaitProblem {
    simulator: Simulator,
    objective: Objective,
    constraints: bool,
    bounds: Vec<ga::Bound>,
    layout: GeneLayout,
    kernel: Option<Kernel>,
    two_objectives: bool,
    /// The randomised benches' simulators (beside the nominal one), and their aggregate.
    randomized: Vec<Simulator>,
    aggregate: Aggregate,
    /// The descriptors every evaluation carries as its measures (none: no measures).
    pub(crate) descriptors: Vec<Descriptor>,
}

/// The reference point of the gait front's hypervolume in (J1, energy): `J1 = 0` (a gait
/// that does not move) and an energy sum of `10 000` (far above the standing pose's 2 034 at
/// the default settings). [`nsga2_config`] records the hypervolume against it.
pub const PARETO_REFERENCE: [f64; 2] = [0.0, 1e4];

/// NSGA-II set up for the gait: population 50 (the standard budget, 50 × 100 generations),
/// the GA's gait-tuned operators (SBX `eta = 3`, polynomial mutation `eta = 5`, `0.25` per
/// gene), a warm-up of 40 generations on J1 alone (walkers first: without it the front's
/// far end stays short and its lowest-J2 gait is often the standing pose) and the
/// hypervolume recorded against [`PARETO_REFERENCE`]. What `cpgwalk evolve --strategy nsga2`,
/// `--cost j2` and Python's `strategy="nsga2"` run; measured against the literature settings
/// and other warm-ups in `crates/ga/README.md`.
pub fn nsga2_config() -> ga::Nsga2Config {
    ga::Nsga2Config {
        population: 50,
        crossover: ga::Crossover::Sbx { eta: 3.0 },
        crossover_probability: 0.9,
        mutation: ga::Mutation::Polynomial { eta: 5.0 },
        mutation_probability: Some(0.25),
        reference_point: Some(PARETO_REFERENCE.to_vec()),
        warmup_generations: 40,
    }
}

impl GaitProblem {
    /// Builds the problem.
    ///
    /// # Errors
    /// Invalid settings (the box is checked by the optimiser when it is built).
    pub fn new(
        settings: Settings,
        search_box: &SearchBox,
        objective: Objective,
        constraints: bool,
    ) -> Result<Self, GaitError> {
        Ok(Self {
            simulator: Simulator::new(settings)?,
            objective,
            constraints,
            bounds: Self::bounds_of(search_box),
            layout: search_box.layout(),
            kernel: Kernel::detect(),
            two_objectives: false,
            randomized: Vec::new(),
            aggregate: Aggregate::Mean,
            descriptors: Vec::new(),
        })
    }

    /// Scores every genome on the nominal bench and `randomize.benches` drawn ones
    /// (`robust::draw_benches`), its costs their `randomize.aggregate`. The kinetic model
    /// only (a kinematic problem has no bench: [`GaitError::RandomizeKinematic`]).
    ///
    /// # Errors
    /// The kinematic model, or a drawn bench the simulator refuses.
    pub fn with_randomized_benches(mut self, randomize: &Randomize) -> Result<Self, GaitError> {
        if randomize.benches == 0 {
            return Ok(self);
        }
        let settings = *self.simulator.settings();
        if !self.simulator.is_dynamic() {
            return Err(GaitError::RandomizeKinematic {
                benches: randomize.benches,
            });
        }
        // Before anything is drawn: each bench is held, and a huge count would be allocated.
        Randomize::check_benches(randomize.benches)?;
        let benches = crate::robust::draw_benches(
            &settings.bench(),
            &randomize.ranges,
            randomize.seed,
            randomize.benches,
        )
        .map_err(|(_, e)| GaitError::Bench(e))?;
        self.randomized = benches
            .into_iter()
            .map(|b| Simulator::new(settings.with_bench(b)))
            .collect::<Result<_, _>>()?;
        self.aggregate = randomize.aggregate;
        Ok(self)
    }

    /// The genes a genome of this problem has.
    pub fn layout(&self) -> &GeneLayout {
        &self.layout
    }

    /// The genome of a row of genes (`None` for another number of genes).
    pub fn genome(&self, genes: &[f64]) -> Option<Genome> {
        Genome::from_genes(genes, &self.layout)
    }

    /// With `true`, every evaluation carries the two objectives (J1, energy)
    /// ([`ga::Evaluation::multi`], the energy the unweighted sum
    /// `sum (theta2^2 + theta3^2)`), with the same violation, for NSGA-II: the trade-off of
    /// distance against energy instead of one weighted cost. Its `cost` is then J1, whatever
    /// the [`Objective`]. The default is `false`: one objective, J1 or J2.
    #[must_use]
    pub fn with_energy_objective(mut self, two_objectives: bool) -> Self {
        self.two_objectives = two_objectives;
        self
    }

    /// Whether evaluations carry the two objectives (J1, energy).
    pub fn has_energy_objective(&self) -> bool {
        self.two_objectives
    }

    /// Scores batches with `kernel` ([`Simulator::score_batch`]), or genome by genome with
    /// [`Simulator::score`] for `None`. Both give the same bits, so the choice changes the
    /// speed of a run and nothing else. The default is [`Kernel::detect`].
    #[must_use]
    pub fn with_kernel(mut self, kernel: Option<Kernel>) -> Self {
        self.kernel = kernel;
        self
    }

    /// The batched kernel it scores with (`None`: the scalar path).
    pub fn kernel(&self) -> Option<Kernel> {
        self.kernel
    }

    /// The search box as `ga` bounds in genome order (log scale where the box says so): the
    /// 12 CPG genes, then the feedback genes it searches, then the legs' genes.
    pub fn bounds_of(search_box: &SearchBox) -> Vec<ga::Bound> {
        let mut rest: Vec<_> = search_box.feedback.ranges().map(|(_, r)| r).collect();
        rest.extend(search_box.legs.ranges());
        search_box
            .to_array()
            .iter()
            .chain(&rest)
            .map(|r| {
                if r.log {
                    ga::Bound::log(r.min, r.max)
                } else {
                    ga::Bound::linear(r.min, r.max)
                }
            })
            .collect()
    }

    /// The simulator it scores with.
    pub fn simulator(&self) -> &Simulator {
        &self.simulator
    }

    /// The cost minimised.
    pub fn objective(&self) -> Objective {
        self.objective
    }

    /// Whether the constraints apply.
    pub fn constraints(&self) -> bool {
        self.constraints
    }

    /// The evaluation of a genome: its cost, and its violation when constraints apply (else
    /// 0). A genome that cannot be simulated (wrong length, invalid genes, divergence) is
    /// [`ga::Evaluation::INVALID`], which ranks below every valid one.
    pub fn evaluation(&self, genes: &[f64]) -> ga::Evaluation {
        let Some(genome) = self.genome(genes) else {
            return ga::Evaluation::INVALID;
        };
        if !self.descriptors.is_empty() {
            let nominal = self.simulator.score_described(&genome).ok();
            return self.described(nominal, |sim| sim.score(&genome).ok());
        }
        let per_bench = self.simulators().map(|sim| sim.score(&genome).ok());
        self.evaluation_of(self.combine(per_bench).as_ref())
    }

    /// The simulators a genome is scored on: the nominal bench's, then the randomised ones.
    pub(crate) fn simulators(&self) -> impl Iterator<Item = &Simulator> {
        core::iter::once(&self.simulator).chain(&self.randomized)
    }

    /// A genome's costs from its costs on each of [`simulators`](Self::simulators): the
    /// nominal bench's alone, or their aggregate; `None` if a bench could not run it.
    pub(crate) fn combine(
        &self,
        per_bench: impl IntoIterator<Item = Option<Costs>>,
    ) -> Option<Costs> {
        let mut per_bench = per_bench.into_iter();
        if self.randomized.is_empty() {
            return per_bench.next().flatten();
        }
        let costs: Vec<Costs> = per_bench.collect::<Option<_>>()?;
        Some(self.aggregate.of(&costs))
    }

    /// The costs of each row of genes (`None` where the row is not a genome of the right
    /// length or cannot be simulated), scored with the problem's kernel in one batched call
    /// ([`Simulator::score_batch`]), or genome by genome without one.
    pub fn costs_of(&self, rows: &[Vec<f64>]) -> Vec<Option<Costs>> {
        let parsed: Vec<Option<Genome>> = rows.iter().map(|g| self.genome(g)).collect();
        // Rows of the wrong length stay None; the rest are scored together, on each bench.
        let valid: Vec<Genome> = parsed.iter().flatten().copied().collect();
        let per_bench: Vec<Vec<Option<Costs>>> = self
            .simulators()
            .map(|sim| match self.kernel {
                None => valid.iter().map(|g| sim.score(g).ok()).collect(),
                Some(kernel) => {
                    let mut costs = vec![Ok(Costs::default()); valid.len()];
                    sim.score_batch(kernel, &valid, &mut costs);
                    costs.into_iter().map(Result::ok).collect()
                }
            })
            .collect();
        let mut scored = (0..valid.len()).map(|i| self.combine(per_bench.iter().map(|b| b[i])));
        parsed
            .iter()
            .map(|g| g.and_then(|_| scored.next().flatten()))
            .collect()
    }

    /// The evaluation of a rollout's costs (`None`: it could not run).
    pub(crate) fn evaluation_of(&self, costs: Option<&Costs>) -> ga::Evaluation {
        match costs {
            Some(c) if self.two_objectives => {
                let violation = if self.constraints { c.violation } else { 0.0 };
                ga::Evaluation::multi([c.j1, c.energy], violation)
            }
            Some(c) => {
                let cost = match self.objective {
                    Objective::J1 => c.j1,
                    Objective::J2 => c.j2,
                };
                let violation = if self.constraints { c.violation } else { 0.0 };
                ga::Evaluation::constrained(cost, violation)
            }
            None => ga::Evaluation::INVALID,
        }
    }
}

impl ga::Problem for GaitProblem {
    fn bounds(&self) -> &[ga::Bound] {
        &self.bounds
    }

    fn evaluate(&self, genome: &[f64]) -> ga::Evaluation {
        self.evaluation(genome)
    }

    /// The chunk in one batched call ([`GaitProblem::costs_of`]; with descriptors,
    /// [`Simulator::score_batch_described`] on the nominal bench).
    fn evaluate_batch(&self, genomes: &[Vec<f64>], out: &mut [ga::Evaluation]) {
        if !self.descriptors.is_empty() {
            for (e, slot) in self
                .described_batch(genomes)
                .into_iter()
                .zip(out.iter_mut())
            {
                *slot = e;
            }
            return;
        }
        for (costs, slot) in self.costs_of(genomes).iter().zip(out.iter_mut()) {
            *slot = self.evaluation_of(costs.as_ref());
        }
    }
}

/// Everything an evolution run needs besides its seed and thread count: the cost, whether
/// constraints apply, the simulation settings, the search box, the optimiser and when to
/// stop. The CLI reads it from TOML (`cpgwalk config` prints the defaults) and the Python
/// package builds it from keyword arguments, so both run the same job.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvolveConfig {
    /// The cost minimised (default J1).
    pub cost: Objective,
    /// Impose `theta2 > 0`, `theta3 > 0` (default true).
    pub constraints: bool,
    /// The simulation settings.
    pub settings: Settings,
    /// The genes' ranges.
    pub search_box: SearchBox,
    /// The optimiser and its settings (default: the GA with its defaults).
    pub strategy: ga::StrategyConfig,
    /// When to stop (default: 100 generations).
    pub stop: ga::StopCriteria,
    /// Scoring over randomised benches (default none; the kinetic model only).
    #[serde(skip_serializing_if = "Randomize::is_off")]
    pub randomize: Randomize,
    /// The gait descriptors every evaluation carries as its measures, by name (default
    /// none); a quality-diversity strategy maps gaits by them
    /// ([`EvolveConfig::with_descriptors`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub descriptors: Vec<Descriptor>,
}

impl Default for EvolveConfig {
    fn default() -> Self {
        Self {
            cost: Objective::J1,
            constraints: true,
            settings: Settings::default(),
            search_box: SearchBox::default(),
            strategy: ga::StrategyConfig::default(),
            stop: ga::StopCriteria::default(),
            randomize: Randomize::default(),
            descriptors: Vec::new(),
        }
    }
}

impl EvolveConfig {
    /// Sets the optimiser to `named` (with the defaults both the CLI and Python run,
    /// [`strategy_config`]); when none is named and the configuration's source did not name
    /// one either (`source_names_one`), the cost picks it ([`Objective::default_strategy`]:
    /// NSGA-II for J2). Set the cost first.
    pub fn name_strategy(&mut self, named: Option<ga::StrategyKind>, source_names_one: bool) {
        let kind = match named {
            Some(kind) => kind,
            None if !source_names_one => self.cost.default_strategy(),
            None => return,
        };
        self.strategy = strategy_config(kind);
    }

    /// Fits the search box's genes between the legs to the settings' robot (its controller
    /// says which there are, `LegsBox::for_robot`) when the robot was just named
    /// (`robot_named`) or the box has none (a configuration written without them).
    pub fn fit_legs_box(&mut self, robot_named: bool) {
        if robot_named || self.search_box.legs.is_empty() {
            self.search_box.legs = crate::LegsBox::for_robot(&self.settings.robot);
        }
    }

    /// Sets the population: the GA's or NSGA-II's population, or CMA-ES's offspring count λ.
    pub fn set_population(&mut self, population: usize) {
        match &mut self.strategy {
            ga::StrategyConfig::Ga(c) => c.population = population,
            ga::StrategyConfig::CmaEs(c) => c.population = Some(population),
            ga::StrategyConfig::Nsga2(c) => c.population = population,
            ga::StrategyConfig::MapElites(c) => c.batch_size = population,
            ga::StrategyConfig::CmaMe(c) => c.population = Some(population),
        }
    }

    /// The strategy's name (`"ga"`, `"cma_es"` or `"nsga2"`: [`ga::StrategyKind::name`]).
    pub fn strategy_name(&self) -> &'static str {
        self.strategy.kind().name()
    }

    /// Checks that the configuration can run, within every limit of [`crate::limits`]:
    /// the settings, the search box (each end within the gene's
    /// [`GENE_LIMITS`](crate::limits::GENE_LIMITS)), the optimiser (a population within
    /// [`ga::MAX_POPULATION`]) and the stop criteria (`max_generations` set, at most
    /// [`MAX_GENERATIONS`](crate::limits::MAX_GENERATIONS)). The CLI checks its files, flags
    /// and resumed checkpoints with this, and Python its keyword arguments.
    ///
    /// # Errors
    /// A [`ConfigError`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let cpg = self.search_box.cpg;
        let names = crate::cpg_gene_names(cpg);
        let limits = crate::limits::gene_limits(cpg);
        for (range, name) in self.search_box.to_array().iter().zip(names) {
            // Checked here, before the optimiser sees the bounds, so that the error names the
            // gene of this kind.
            if range.min > range.max || (range.log && range.min <= 0.0) {
                return Err(ConfigError::SearchBoxRange {
                    gene: name,
                    min: range.min,
                    max: range.max,
                    log: range.log,
                });
            }
        }
        // The randomised benches before the problem is built, which draws them.
        self.validate_randomize()?;
        self.problem().map_err(ConfigError::Gait)?;
        for (i, (range, name)) in self.search_box.to_array().iter().zip(names).enumerate() {
            let limit = limits[i % 6];
            for (end, value) in [("min", range.min), ("max", range.max)] {
                if !(limit.min..=limit.max).contains(&value) {
                    return Err(ConfigError::SearchBox {
                        gene: name,
                        end,
                        value,
                        min: limit.min,
                        max: limit.max,
                    });
                }
            }
        }
        self.validate_feedback_box()?;
        self.validate_legs_box()?;
        self.strategy(0).map_err(ConfigError::Strategy)?;
        self.validate_descriptors()?;
        match self.stop.max_generations {
            Some(g) if g <= crate::limits::MAX_GENERATIONS => {}
            value => return Err(ConfigError::Generations { value }),
        }
        self.stop.validate().map_err(ConfigError::Stop)
    }

    /// The randomised benches, checked before any is drawn: their number within
    /// [`Randomize::MAX_BENCHES`], each range within its bench field's limits
    /// ([`dynamics::BenchRanges::validate`]) and, on the dynamic model, each servo frame a
    /// whole number of the model's internal steps; every error names the field as the
    /// configuration has it (`randomize.ranges.servo_kp`), not a drawn value.
    fn validate_randomize(&self) -> Result<(), ConfigError> {
        let r = &self.randomize;
        Randomize::check_benches(r.benches).map_err(|e| ConfigError::Randomize(e.to_string()))?;
        let range_field = |field: &str| {
            std::format!(
                "randomize.ranges.{}",
                field.strip_prefix("randomize.").unwrap_or(field)
            )
        };
        r.ranges.validate().map_err(|e| {
            ConfigError::Randomize(std::format!(
                "{} = {} {}",
                range_field(e.field),
                dynamics::Shortest(e.value),
                e.expected
            ))
        })?;
        let dt = self.settings.dt;
        // A bad dt is the settings' error, named there.
        if r.benches > 0
            && self.settings.model == crate::Model::Dynamic
            && dt.is_finite()
            && dt > 0.0
        {
            let internal = dt / f64::from(dynamics::substeps_for(dt));
            for frame in r.ranges.servo_frame {
                if cpg::whole_steps(frame, internal).is_none_or(|n| n == 0) {
                    return Err(ConfigError::Randomize(std::format!(
                        "{} = {}: each frame must be a whole number of the model's internal steps of {} s (dt / {})",
                        range_field("servo_frame"),
                        dynamics::Shortest(frame),
                        dynamics::Shortest(internal),
                        dynamics::substeps_for(dt)
                    )));
                }
            }
        }
        Ok(())
    }

    /// The legs' genes: the ones the robot's controller evolves (`LegsBox::for_robot`), with
    /// the phase within `[0, 1)` and the weight within `±limits::MAX_COUPLING`.
    fn validate_legs_box(&self) -> Result<(), ConfigError> {
        let robot = &self.settings.robot;
        let wanted = robot.leg_genes();
        if self.search_box.legs.genes() != wanted {
            return Err(ConfigError::LegsBox(format!(
                "search_box.legs searches {:?} but robot {} evolves {:?} ({}): leave search_box.legs out to take the robot's",
                gene_list(self.search_box.legs.genes()),
                robot.name(),
                gene_list(wanted),
                "phase = \"evolve\" evolves legs.phase, coupling = \"synaptic\" legs.coupling"
            )));
        }
        let limits = [
            (0.0, 0.999),
            (-crate::limits::MAX_COUPLING, crate::limits::MAX_COUPLING),
        ];
        let ranges = [self.search_box.legs.phase, self.search_box.legs.coupling];
        for ((range, (lo, hi)), name) in ranges.iter().zip(limits).zip(crate::LEG_GENE_NAMES) {
            if let Some(r) = range
                && !(r.min.is_finite()
                    && r.max.is_finite()
                    && lo <= r.min
                    && r.min <= r.max
                    && r.max <= hi)
            {
                return Err(ConfigError::LegsBox(format!(
                    "search_box.{name} = {}..{} must be a range within [{lo}, {hi}]",
                    r.min, r.max
                )));
            }
        }
        Ok(())
    }

    /// The feedback ranges: finite, `min ≤ max`, the gates within `[-1, 1]` and the reset
    /// phase within `[0, 1)`.
    fn validate_feedback_box(&self) -> Result<(), ConfigError> {
        for (i, r) in self.search_box.feedback.ranges() {
            let gene = FEEDBACK_BOX_FIELDS[i as usize];
            let name = crate::FEEDBACK_GENE_NAMES[i as usize];
            let (min, max) = if name == "reset" {
                (0.0, 0.999_999)
            } else if name.ends_with(".gate") {
                (-1.0, 1.0)
            } else {
                (-1e6, 1e6)
            };
            if r.min > r.max {
                return Err(ConfigError::SearchBoxRange {
                    gene,
                    min: r.min,
                    max: r.max,
                    log: r.log,
                });
            }
            for (end, value) in [("min", r.min), ("max", r.max)] {
                if !(min..=max).contains(&value) || r.log {
                    return Err(ConfigError::SearchBox {
                        gene,
                        end,
                        value,
                        min,
                        max,
                    });
                }
            }
        }
        Ok(())
    }

    /// Checks that an optimiser restored from a checkpoint belongs to this configuration:
    /// the same search box (its genes and their bounds) and a state within the limits.
    ///
    /// # Errors
    /// [`ConfigError::Checkpoint`] saying what does not match.
    pub fn validate_strategy(&self, strategy: &ga::AnyStrategy) -> Result<(), ConfigError> {
        use ga::Strategy;
        let expected = GaitProblem::bounds_of(&self.search_box);
        let got = strategy.bounds();
        if got.len() != expected.len() {
            return Err(ConfigError::Checkpoint(format!(
                "the optimiser has {} genes but a gait has {}",
                got.len(),
                expected.len()
            )));
        }
        if got != expected.as_slice() {
            return Err(ConfigError::Checkpoint(
                "the optimiser's gene bounds differ from the configuration's search_box".into(),
            ));
        }
        let same = match (strategy, &self.strategy) {
            (ga::AnyStrategy::Ga(s), ga::StrategyConfig::Ga(c)) => Some(s.config() == c),
            (ga::AnyStrategy::CmaEs(s), ga::StrategyConfig::CmaEs(c)) => Some(s.config() == c),
            (ga::AnyStrategy::Nsga2(s), ga::StrategyConfig::Nsga2(c)) => Some(s.config() == c),
            (ga::AnyStrategy::MapElites(s), ga::StrategyConfig::MapElites(c)) => {
                Some(s.config() == c)
            }
            (ga::AnyStrategy::CmaMe(s), ga::StrategyConfig::CmaMe(c)) => Some(s.config() == c),
            _ => None,
        };
        match same {
            None => {
                return Err(ConfigError::Checkpoint(format!(
                    "the optimiser's state is not a {} as the configuration says",
                    self.strategy_name()
                )));
            }
            Some(false) => {
                return Err(ConfigError::Checkpoint(
                    "the optimiser's settings differ from the configuration's strategy".into(),
                ));
            }
            Some(true) => {}
        }
        strategy.validate_state().map_err(ConfigError::Strategy)
    }

    /// The problem this configuration describes.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn problem(&self) -> Result<GaitProblem, GaitError> {
        GaitProblem::new(self.settings, &self.search_box, self.cost, self.constraints)?
            .with_energy_objective(self.is_pareto())
            .with_randomized_benches(&self.randomize)
            .map(|p| p.with_descriptors(self.descriptors.clone()))
    }

    /// Whether the run searches the trade-off of J1 against energy (NSGA-II): its problem
    /// has the two objectives ([`GaitProblem::with_energy_objective`]) and its result is a
    /// front.
    pub fn is_pareto(&self) -> bool {
        matches!(self.strategy, ga::StrategyConfig::Nsga2(_))
    }

    /// The gait a run picks from `strategy`: for NSGA-II the front member with the lowest
    /// `J2 = J1 + w_E energy` at the configured `settings.energy_weight`
    /// ([`ga::pareto::lowest_weighted_sum`]); otherwise, or while NSGA-II's front is empty
    /// (no feasible gait found yet), the optimiser's best ([`ga::Strategy::best`]: for
    /// NSGA-II the least infeasible). `None` before the first generation.
    pub fn pick<'a>(&self, strategy: &'a ga::AnyStrategy) -> Option<&'a ga::Individual> {
        use ga::Strategy;
        strategy
            .front()
            .and_then(|front| {
                ga::pareto::lowest_weighted_sum(front, &[1.0, self.settings.energy_weight])
            })
            .or_else(|| strategy.best())
    }

    /// A fresh optimiser over the search box, seeded with `seed`.
    ///
    /// # Errors
    /// Invalid strategy settings or bounds (e.g. `min > max`, a population below 2).
    pub fn strategy(&self, seed: u64) -> Result<ga::AnyStrategy, ga::GaError> {
        let bounds = GaitProblem::bounds_of(&self.search_box);
        self.strategy.build(bounds, seed)
    }
}

/// Why an evolve configuration cannot run, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The settings (or the problem they make) are invalid.
    #[error("{0}")]
    Gait(GaitError),
    /// The legs' genes searched do not fit the robot.
    #[error("{0}")]
    LegsBox(String),
    /// A search-box bound is outside the gene's limits.
    #[error(
        "search_box.{gene}.{end} = {} is outside [{}, {}], the range the model can simulate",
        dynamics::Shortest(*value), dynamics::Shortest(*min), dynamics::Shortest(*max)
    )]
    SearchBox {
        /// The gene (`hip.A`, …).
        gene: &'static str,
        /// `"min"` or `"max"`.
        end: &'static str,
        /// The bound's value.
        value: f64,
        /// The gene's lower limit.
        min: f64,
        /// The gene's upper limit.
        max: f64,
    },
    /// A search-box range that cannot be searched.
    #[error(
        "search_box.{gene} = {}..{}{}: give min <= max{}",
        dynamics::Shortest(*min), dynamics::Shortest(*max),
        if *log { " on a log scale" } else { "" },
        if *log { ", both > 0" } else { "" }
    )]
    SearchBoxRange {
        /// The gene (`hip.A`, …).
        gene: &'static str,
        /// The lower bound.
        min: f64,
        /// The upper bound.
        max: f64,
        /// Whether the range is searched on a log scale.
        log: bool,
    },
    /// The optimiser's settings or state are invalid.
    #[error("{}", describe_ga_error(.0))]
    Strategy(ga::GaError),
    /// The stop criteria are invalid.
    #[error("stop: {0}")]
    Stop(ga::GaError),
    /// `stop.max_generations` is missing or above the limit.
    #[error(
        "stop.max_generations = {}: a run needs an end of at most {max} generations (every generation's statistics are kept and checkpointed); set it, e.g. with --generations",
        value.map_or_else(|| "none".into(), |g| g.to_string()),
        max = crate::limits::MAX_GENERATIONS
    )]
    Generations {
        /// The value given.
        value: Option<u64>,
    },
    /// The randomised benches cannot be drawn.
    #[error("{0}")]
    Randomize(String),
    /// A checkpoint that is not JSON or not a checkpoint's shape.
    #[error("not a cpgwalk checkpoint: {0}")]
    CheckpointJson(String),
    /// A checkpoint's optimiser does not belong to its configuration.
    #[error("the checkpoint is inconsistent: {0}")]
    Checkpoint(String),
    /// The descriptors do not fit the robot or the strategy's archive.
    #[error("descriptors: {0}")]
    Descriptors(String),
}

/// The feedback genes' fields in the search box, in `FEEDBACK_GENE_NAMES` order.
/// The names of the legs' genes in `on`.
fn gene_list(on: [bool; 2]) -> Vec<&'static str> {
    crate::LEG_GENE_NAMES
        .into_iter()
        .zip(on)
        .filter_map(|(n, on)| on.then_some(n))
        .collect()
}

const FEEDBACK_BOX_FIELDS: [&str; crate::genome::FEEDBACK_GENES] = [
    "feedback.hip.gate",
    "feedback.hip.load",
    "feedback.hip.slow",
    "feedback.hip.stretch",
    "feedback.hip.speed",
    "feedback.knee.gate",
    "feedback.knee.load",
    "feedback.knee.slow",
    "feedback.knee.stretch",
    "feedback.knee.speed",
    "feedback.reset",
];

/// The gene a `ga` error names by its index (a bound's).
fn ga_error_gene(e: &ga::GaError) -> Option<usize> {
    use ga::GaError as E;
    match e {
        E::NonFiniteBound { gene, .. }
        | E::InvertedBound { gene, .. }
        | E::NonPositiveLogBound { gene, .. } => Some(*gene),
        _ => None,
    }
}

/// The search-box field a `ga` error is about, if it names a gene by its index: `gene 3` is
/// `search_box.hip.tau_m`. The CLI and Python name it so (Python in the error's `field`).
pub fn ga_error_field(e: &ga::GaError) -> Option<String> {
    let name = crate::GENE_NAMES.get(ga_error_gene(e)?)?;
    Some(std::format!("search_box.{name}"))
}

/// A `ga` error's message with its gene index turned into the gene's field
/// ([`ga_error_field`]: `gene 3` → `search_box.hip.tau_m`), as the CLI and Python say it.
pub fn describe_ga_error(e: &ga::GaError) -> String {
    let text = e.to_string();
    match (ga_error_gene(e), ga_error_field(e)) {
        (Some(gene), Some(field)) => text.replacen(&std::format!("gene {gene}"), &field, 1),
        _ => text,
    }
}
