//! The command line, as clap sees it. Nothing here is used beyond parsing: each command turns
//! its arguments into the domain's settings once, in its own module.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Evolve, simulate and inspect Central Pattern Generator gaits of a one- or two-leg test bench.
#[derive(Debug, Parser)]
#[command(name = "cpgwalk", version, about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evolve CPG parameters with a genetic algorithm (or CMA-ES, or NSGA-II) on the leg model.
    Evolve(EvolveArgs),
    /// Simulate a gait file and write its rollout as CSV and/or MCAP.
    Simulate(SimulateArgs),
    /// Score a gait on the dynamic model over its nominal bench and N randomised benches
    /// (the bench file's `[randomize]` ranges): distance, energy, violation, their spread.
    Evaluate(EvaluateArgs),
    /// Print costs and gait metrics of a gait file or an MCAP log, or summarise a Pareto front.
    Inspect(InspectArgs),
    /// Print the full default evolve configuration (TOML), to start a `--config` file from.
    Config(ConfigArgs),
    /// Run a gait on the bench (a serial device, or the in-process mock) in a fixed-rate loop.
    Run(RunArgs),
    /// Emulate the bench's board (Firmata) or servo bus (Dynamixel) on a pseudo-terminal.
    Emulate(EmulateArgs),
    /// Export the bench to another tool: `mjcf`, the dynamic model's bench as a MuJoCo model.
    Export(ExportArgs),
    /// Fit the kinetic model's bench parameters (servos, rail and foot friction) to bench logs:
    /// replay their commands through the model and match the logged body position and joint
    /// angles; write the fitted bench file and a report (`docs/identify.md`).
    Identify(IdentifyArgs),
    /// Evolve a repertoire of gaits with quality diversity (CMA-MAE or MAP-Elites): an
    /// archive of the best gait in each cell of a map of gait descriptors (duty factor,
    /// stride frequency, ...), written as DIR/archive.csv; `inspect DIR` summarises it.
    Repertoire(RepertoireArgs),
    /// Adapt on the bench: Intelligent Trial and Error over a repertoire (a Gaussian process
    /// with the repertoire's simulated performance as its prior picks each trial), until a
    /// trial reaches the stopping fraction of the best prediction or the trials are spent.
    Adapt(AdaptArgs),
    /// Transfer to the bench: probe trials, identification of the bench from their logs,
    /// evolution on the identified bench (randomised as far as the fit is uncertain),
    /// validation trials, in rounds until a gait keeps its promise or the trials are spent;
    /// writes DIR/best.json (on the identified bench) and DIR/report.json (`docs/transfer.md`).
    Transfer(TransferArgs),
}

/// `cpgwalk transfer` (`docs/transfer.md`).
#[derive(Debug, Args)]
pub struct TransferArgs {
    /// The bench and its trials.
    #[command(flatten)]
    pub bench: BenchArgs,
    /// The bench file the probes are evolved on and the fits start from [default: the
    /// protocol's nominal bench, as the mock models it].
    #[arg(long, value_name = "FILE", conflicts_with = "resume")]
    pub start_bench: Option<PathBuf>,
    /// Trials in all, probes and validations (a resumed run's budget, which a larger N
    /// extends).
    #[arg(long, value_name = "N", default_value_t = 30)]
    pub trials: u64,
    /// Gaits evolved on the start bench and trialled as probes.
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub probes: usize,
    /// Gaits evolved on each identified bench and validated.
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub candidates: usize,
    /// Trials of each probe and candidate.
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub repeats: usize,
    /// Randomised benches each candidate is scored on while it evolves.
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub benches: usize,
    /// The randomisation's half-width in the fit's standard deviations.
    #[arg(long, value_name = "K", default_value_t = 2.0)]
    pub sigmas: f64,
    /// The GA's population in each evolution.
    #[arg(long, default_value_t = 50)]
    pub pop: usize,
    /// The GA's generations in each evolution.
    #[arg(long, default_value_t = 100)]
    pub generations: u64,
    /// Each identification's evaluations.
    #[arg(long, value_name = "N", default_value_t = identify::DEFAULT_EVALUATIONS)]
    pub identify_evaluations: u64,
    /// Stop once a validated gait keeps this fraction of its prediction and walks as far as
    /// every probe [default: only the trial budget stops it].
    #[arg(long, value_name = "F")]
    pub keep_target: Option<f64>,
    /// The cost the evolutions minimise [default: j1].
    #[arg(long, value_parser = cost_parser())]
    pub cost: Option<gait::Objective>,
    /// Evaluation threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// RNG seed of the evolutions, the fits and the mock's noise; when absent one is drawn
    /// and recorded.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (default: `runs/<UTC timestamp>`).
    #[arg(long, value_name = "DIR", conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Overwrite the run already in `--out`.
    #[arg(long, requires = "out")]
    pub force: bool,
    /// Continue the transfer in DIR (its trials-checkpoint.json), on `--device`: the fits and
    /// evolutions run again (they are deterministic) and the recorded trials answer them.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// No progress output and no summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `cpgwalk adapt` (`docs/repertoire.md`).
#[derive(Debug, Args)]
pub struct AdaptArgs {
    /// The repertoire: a `cpgwalk repertoire` run's folder (its archive.csv and best.json)
    /// [with `--resume`, the run's].
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with = "resume",
        required_unless_present = "resume"
    )]
    pub repertoire: Option<PathBuf>,
    /// The bench and its trials.
    #[command(flatten)]
    pub bench: BenchArgs,
    /// Trials in all (a resumed run's budget, which a larger N extends) [default: 12].
    #[arg(long, value_name = "N")]
    pub trials: Option<u64>,
    /// Stop when a trial reaches this fraction of the best posterior prediction (Cully et
    /// al.'s 0.9; above 1, only the budget stops it) [with --resume, the run's, as are
    /// --kappa and --length-scale].
    #[arg(long, value_name = "F", default_value_t = 0.9)]
    pub stop_fraction: f64,
    /// The upper confidence bound's weight of the posterior standard deviation.
    #[arg(long, value_name = "K", default_value_t = 0.05)]
    pub kappa: f64,
    /// The Matérn 5/2 kernel's length scale, in the unit descriptor box (the best of
    /// docs/repertoire.md's study; Cully et al. used 0.4 on a 6-D map).
    #[arg(long, value_name = "L", default_value_t = bench_host::adapt::MAP_LENGTH_SCALE)]
    pub length_scale: f64,
    /// The cost trials are ranked by [default: j1].
    #[arg(long, value_parser = cost_parser())]
    pub cost: Option<gait::Objective>,
    /// RNG seed (the mock's noise; provenance); when absent one is drawn and recorded.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (default: `runs/<UTC timestamp>`).
    #[arg(long, value_name = "DIR", conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Overwrite the run already in `--out`.
    #[arg(long, requires = "out")]
    pub force: bool,
    /// Continue the adaptation in DIR (its trials-checkpoint.json), on `--device`.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// No progress output and no summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `cpgwalk repertoire`.
#[derive(Debug, Args)]
pub struct RepertoireArgs {
    /// The leg model and its bench.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The gait descriptors that map the gaits, comma-separated, of duty_factor,
    /// stride_frequency, step_length, and for two legs second_duty_factor, phase_lag.
    #[arg(
        long,
        value_name = "NAMES",
        default_value = "duty_factor,stride_frequency"
    )]
    pub descriptors: String,
    /// The quality-diversity optimiser: cma_me (CMA-MAE at its default learning rate 0.5,
    /// the best of crates/ga/README.md's QD table) or map_elites.
    #[arg(long, value_name = "KIND", default_value = "cma_me")]
    pub strategy: String,
    /// Rollouts in all (the run stops after the generation that reaches it) [default:
    /// 100000; with --resume, the checkpoint's].
    #[arg(long, value_name = "N")]
    pub evaluations: Option<u64>,
    /// The archive's cells per descriptor: a grid over each descriptor's documented range.
    #[arg(long, value_name = "N", default_value_t = 20)]
    pub cells: usize,
    /// RNG seed; when absent one is drawn, printed and recorded.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Evaluation threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// A TOML file with the simulation settings and search box (see `cpgwalk config`);
    /// its optimiser and stop settings are replaced by the flags'.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Output directory (default: `runs/<UTC timestamp>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Continue the repertoire saved in DIR (its checkpoint.json); `--evaluations` may
    /// extend it.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["descriptors", "strategy", "cells", "seed", "config", "out", "model", "bench", "robot"])]
    pub resume: Option<PathBuf>,
    /// How rollouts run (as for `evolve`): auto, scalar or ISA-xLANES; the same bits.
    #[arg(long, value_name = "KERNEL", default_value = "auto")]
    pub kernel: String,
    /// No progress output and no summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `--model` and `--bench`: which leg model a command simulates.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// The leg model [default: the file's, else kinematic, the paper's].
    #[arg(long, value_parser = model_parser())]
    pub model: Option<gait::Model>,
    /// A bench file (TOML, docs/dynamics.md) for `--model dynamic`: masses, servos, contact,
    /// rail [default: the nominal bench]. Its link lengths become the leg's.
    #[arg(long, value_name = "FILE")]
    pub bench: Option<PathBuf>,
    /// A robot file (TOML, docs/two-legs.md): its legs on the carriage and their
    /// controller, e.g. robots/two-legs.toml [default: the file's, else one leg, the paper's].
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
}

/// `cpgwalk export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The format.
    #[arg(value_enum)]
    pub format: ExportFormat,
    /// The bench file (TOML) to export [default: the nominal bench].
    #[arg(long, value_name = "FILE")]
    pub bench: Option<PathBuf>,
    /// A robot file (TOML, docs/two-legs.md): with two legs, both on the one carriage at
    /// their `hip_x`, each leg the bench's links and servos [default: one leg, the paper's].
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Write to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// What `cpgwalk export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// MuJoCo's MJCF (XML): the same bodies, joints, servos and contact as the dynamic model.
    Mjcf,
}

/// `cpgwalk evolve`.
#[derive(Debug, Args)]
pub struct EvolveArgs {
    /// Population size (GA, NSGA-II) or offspring per generation (CMA-ES) [config default: 50].
    #[arg(long)]
    pub pop: Option<usize>,
    /// Evaluation threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Generations to run, the first included [config default: 100].
    #[arg(long)]
    pub generations: Option<u64>,
    /// The cost to minimise [config default: j1].
    #[arg(long, value_parser = cost_parser())]
    pub cost: Option<gait::Objective>,
    /// Drop the constraints theta2 > 0, theta3 > 0 (on by default).
    #[arg(long)]
    pub no_constraints: bool,
    /// The optimiser [config default: ga for `--cost j1`, nsga2 for `--cost j2`]. NSGA-II
    /// runs on J1 against energy: it writes the Pareto front (pareto.csv), and best.json is
    /// the front's gait with the lowest J2 at the configured energy weight.
    #[arg(long, value_parser = strategy_parser())]
    pub strategy: Option<ga::StrategyKind>,
    /// RNG seed; when absent one is drawn, printed and recorded.
    #[arg(long)]
    pub seed: Option<u64>,
    /// A TOML file with model, pulse, search box, optimiser and stop settings (see
    /// `cpgwalk config`); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Output directory (default: `runs/<UTC timestamp>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite the run already in `--out` (without it, an `--out` holding another run's
    /// files is refused).
    #[arg(long, requires = "out")]
    pub force: bool,
    /// Continue the run saved in DIR (its checkpoint.json); `--generations` may extend it.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["pop", "cost", "no_constraints", "strategy", "seed", "config", "out", "model", "bench", "feedback", "randomize", "aggregate", "cpg", "init"])]
    pub resume: Option<PathBuf>,
    /// The leg model and its bench.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The kind of CPG at each joint, searched over its default ranges (`docs/feedback.md`;
    /// the config's `[search_box] cpg = ...` with its own ranges instead). Default: the
    /// config's, else rowat-selverston (the paper's).
    #[arg(long, value_name = "KIND", value_parser = clap::builder::PossibleValuesParser::new(gait::CpgKind::NAMES))]
    pub cpg: Option<String>,
    /// Evolve sensory feedback too: the laws (comma-separated, of gate, load, slow, stretch,
    /// speed, reset) whose gains are searched, for both joints, over their default ranges
    /// (`docs/feedback.md`; the config's `[search_box.feedback]` sets other ranges).
    #[arg(long, value_name = "LAWS", value_delimiter = ',', value_parser = clap::builder::PossibleValuesParser::new(gait::FEEDBACK_LAWS))]
    pub feedback: Option<Vec<String>>,
    /// Score each genome on the nominal bench and N randomised ones (the kinetic model; the
    /// bench file's `[randomize]` ranges or the defaults), the cost their `--aggregate`.
    #[arg(long, value_name = "N")]
    pub randomize: Option<usize>,
    /// How the costs over the randomised benches become one: mean, worst or qNN (the NN %
    /// quantile towards the worst).
    #[arg(long, value_name = "HOW", requires = "randomize")]
    pub aggregate: Option<gait::robust::Aggregate>,
    /// How rollouts run: `auto` (the fastest batched SIMD kernel this machine has),
    /// `scalar` (one genome at a time, the path `simulate` uses), or ISA-xLANES
    /// (avx2-x4|16, avx512-x8|32; portable-x4 off x86_64). Every choice gives the same
    /// bits, so only the speed differs.
    #[arg(long, value_name = "KERNEL", default_value = "auto")]
    pub kernel: String,
    /// No progress output and no summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Evolve on the bench instead of the model: every evaluation a trial (`--device`).
    #[command(flatten)]
    pub trials: Box<TrialArgs>,
}

/// `cpgwalk evolve --device`: evolution on the bench, each evaluation a trial
/// (`docs/bench-evolution.md`).
#[derive(Debug, Args)]
pub struct TrialArgs {
    /// The bench and its trials.
    #[command(flatten)]
    pub bench: BenchArgs,
    /// Trials in all (the initial gaits', the candidates' and the re-evaluations') [default:
    /// 100; with `--resume`, the run's, which a larger N extends].
    #[arg(long, value_name = "N", requires = "device")]
    pub evaluations: Option<u64>,
    /// Start from gaits evolved in simulation: a gait file, a run directory (its best.json,
    /// and its pareto.csv's gaits) or a pareto.csv. The search is a box of `--radius` around
    /// the best of them [default: the whole search box].
    #[arg(long, value_name = "FILE|DIR", requires = "device")]
    pub init: Option<PathBuf>,
    /// Half the width of the search box around the initial gait, as a fraction of each
    /// gene's range (in the unit-scaled space: log genes by factors).
    #[arg(long, value_name = "R", default_value_t = 0.15, requires = "device")]
    pub radius: f64,
}

/// A trial session's bench and trials (`evolve --device`, `adapt`).
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The bench: the serial device (a pty from `cpgwalk emulate`), or `mock` for the
    /// in-process mock bench in simulated time. Every evaluation is then a trial through the
    /// controller `cpgwalk run` uses, scored from the bench's sensors.
    #[arg(long, value_name = "PATH|mock")]
    pub device: Option<String>,
    /// The wire protocol (with `--device mock`, which servos the mock models) [default:
    /// firmata; with `--resume`, the run's].
    #[arg(long, value_parser = protocol_parser(), requires = "device")]
    pub protocol: Option<bench_io::Protocol>,
    /// The bench calibration (TOML) [default: the stock bench].
    #[arg(long, value_name = "FILE", requires = "device")]
    pub calibration: Option<PathBuf>,
    /// Control rate of the trials (Hz).
    #[arg(long, value_name = "HZ", default_value_t = 100.0, requires = "device")]
    pub rate: f64,
    /// How long each trial walks (s), between its ramp in and its ramp out [default: 5;
    /// `transfer`: 3].
    #[arg(long, value_name = "S", requires = "device")]
    pub trial_duration: Option<f64>,
    /// How the carriage gets back to its start between trials: `auto` (the trial's own walk
    /// played backwards, confirmed by the IR reading) or `operator` (asks at the terminal).
    #[arg(long, value_enum, default_value = "auto", requires = "device")]
    pub reset: ResetMode,
    /// How close to its start (m, by the IR reading) a reset must bring the carriage.
    #[arg(long, value_name = "M", default_value_t = 0.05, requires = "device")]
    pub reset_tolerance: f64,
    /// With `--device mock`: the mock's own dynamics bench (a bench that disagrees with the
    /// model) [default: the nominal bench].
    #[arg(long, value_name = "FILE", requires = "device")]
    pub mock_bench: Option<PathBuf>,
}

/// How a bench evolution resets the carriage between trials.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum ResetMode {
    /// The trial's walk played backwards until the IR reading is back at the start.
    Auto,
    /// The operator moves the carriage back and presses Enter.
    Operator,
}

/// `cpgwalk simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The gait file (e.g. a run's best.json).
    #[arg(long, value_name = "FILE")]
    pub params: PathBuf,
    /// Write the rollout as CSV to FILE, or to stdout with `-` [default: `-` when no
    /// `--mcap` is given].
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the rollout as an MCAP log to FILE.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Simulated time in seconds, instead of the file's.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// The leg model and its bench, instead of the file's.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `cpgwalk evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// The gait file (e.g. a run's best.json); it runs on the dynamic model whatever its
    /// settings say, with its duration, step and pulses.
    #[arg(long, value_name = "FILE")]
    pub params: PathBuf,
    /// How many randomised benches, besides the nominal one (at most 100 000).
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub benches: usize,
    /// The seed of the benches' draws: the same seed, ranges and nominal bench give the same
    /// benches, whatever the gait [default: 1].
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// The nominal bench (TOML, docs/dynamics.md) and, in its `[randomize]` table, the ranges
    /// of the randomised ones [default: Bench::NOMINAL and the default ranges; a gait file's
    /// own bench is not used, so that every gait meets the same benches].
    #[arg(long, value_name = "FILE")]
    pub bench: Option<PathBuf>,
    /// Also write every bench's parameters and costs, and the summary, as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Rollout threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No timing line on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `cpgwalk inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// A gait file (.json), an MCAP log (.mcap), a Pareto front (pareto.csv) or an NSGA-II
    /// run's directory (its pareto.csv).
    pub file: PathBuf,
    /// For a front: the energy weight w_E whose lowest-J2 member to show [default: the run
    /// directory's config.toml, else 1].
    #[arg(long, value_name = "W")]
    pub energy_weight: Option<f64>,
    /// For a gait file: the leg model and its bench to simulate it on, instead of the file's.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `cpgwalk config`.
#[derive(Debug, Args)]
pub struct ConfigArgs {}

/// `--cost`: one of `gait::Objective`'s names (or aliases), each with its description.
fn cost_parser() -> impl clap::builder::TypedValueParser<Value = gait::Objective> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser as _};
    PossibleValuesParser::new(gait::Objective::ALL.map(|c| {
        PossibleValue::new(c.name())
            .help(c.description())
            .aliases(c.aliases())
    }))
    .map(|name| gait::Objective::from_name(&name).unwrap_or_default())
}

/// `--strategy`: one of `ga::StrategyKind`'s names (or aliases), each with its description.
fn strategy_parser() -> impl clap::builder::TypedValueParser<Value = ga::StrategyKind> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser as _};
    PossibleValuesParser::new(ga::StrategyKind::ALL.map(|k| {
        PossibleValue::new(k.name())
            .help(k.description())
            .aliases(k.aliases())
    }))
    .map(|name| ga::StrategyKind::from_name(&name).unwrap_or(ga::StrategyKind::Ga))
}

/// `--protocol`: one of `bench_io::Protocol`'s names, each with its description as help.
fn protocol_parser() -> impl clap::builder::TypedValueParser<Value = bench_io::Protocol> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser as _};
    PossibleValuesParser::new(
        bench_io::Protocol::ALL.map(|p| PossibleValue::new(p.name()).help(p.description())),
    )
    .map(|name| bench_io::Protocol::from_name(&name).unwrap_or(bench_io::Protocol::Firmata))
}

/// `--model` and `--plant`: the names of `gait::Model`.
pub fn model_parser() -> impl clap::builder::TypedValueParser<Value = gait::Model> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser as _};
    PossibleValuesParser::new(
        gait::Model::ALL.map(|m| PossibleValue::new(m.name()).help(m.description())),
    )
    .map(|name| name.parse().unwrap_or_default())
}

/// The mock bench's plant (`cpgwalk emulate`, `cpgwalk run --device mock`).
#[derive(Debug, Args)]
pub struct PlantArgs {
    /// What the mock bench's servos drive [default: dynamic; kinematic for a two-leg robot,
    /// the mock's dynamic plant having one leg].
    #[arg(long, value_parser = model_parser())]
    pub plant: Option<gait::Model>,
    /// A dynamics bench file (TOML, see docs/dynamics.md) for the dynamic plant [default:
    /// the nominal bench].
    #[arg(long, value_name = "FILE")]
    pub bench: Option<PathBuf>,
}

/// `cpgwalk run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The serial device (e.g. /dev/ttyACM0, /dev/ttyUSB0, a pty from `cpgwalk emulate`), or
    /// `mock` for the in-process mock bench in simulated time.
    #[arg(long, value_name = "PATH|mock")]
    pub device: String,
    /// The gait file (e.g. a run's best.json).
    #[arg(long, value_name = "FILE")]
    pub params: PathBuf,
    /// The wire protocol (and, with `--device mock`, which servos the mock models).
    #[arg(long, value_parser = protocol_parser(), default_value = "firmata")]
    pub protocol: bench_io::Protocol,
    /// Control rate (Hz); the period must be a whole number of the gait's dt.
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    pub rate: f64,
    /// How long to walk (s), after the leg has been brought to the gait's start pose.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub duration: f64,
    /// Write every cycle (references, sensors raw and converted, mode, timing) to an MCAP log.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Serve the log's channels live over the Foxglove WebSocket protocol on HOST:PORT
    /// [`--live` alone: 127.0.0.1:8765]; in Foxglove, "Open connection" to ws://HOST:PORT.
    #[arg(
        long,
        value_name = "HOST:PORT",
        num_args = 0..=1,
        default_missing_value = crate::live::DEFAULT_ADDR,
        value_parser = crate::live::parse_addr,
    )]
    pub live: Option<std::net::SocketAddr>,
    /// The bench calibration (TOML; see `crates/bench-io/README.md`) [default: the stock bench].
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    /// The robot on the bench (TOML, e.g. robots/two-legs.toml): one leg or two
    /// [default: the gait file's robot]. Its legs must be the gait's.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Seed of the mock bench's noise (with `--device mock`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// With `--device mock`: the mock's plant.
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Stop when no new sensor data has come for this many periods [default: 0.25 s worth].
    #[arg(long, value_name = "PERIODS")]
    pub watchdog: Option<u32>,
    /// Stop when the IR reading has not changed for this long (s); 0 turns the check off.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub stuck_after: f64,
}

/// `cpgwalk emulate`.
#[derive(Debug, Args)]
pub struct EmulateArgs {
    /// Which device to emulate.
    #[arg(long, value_parser = protocol_parser())]
    pub protocol: bench_io::Protocol,
    /// Seed of the emulated bench's noise (and the kinematic plant's servo phases).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The emulated bench's plant.
    #[command(flatten)]
    pub plant: PlantArgs,
    /// The bench calibration (TOML) the emulated bench is wired and scaled by.
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    /// The robot to emulate (TOML, e.g. robots/two-legs.toml): with two legs, four servos
    /// and both legs' FSRs on the kinematic plant [default: one leg].
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Serve the MuJoCo bench instead of the mock (`docs/mujoco-bench.md`): MuJoCo's plant,
    /// written outside the kinetic model, behind the same wire protocol; needs Python 3 with
    /// `mujoco` (`pip install mujoco`).
    #[arg(long)]
    pub mujoco: bool,
    /// With `--mujoco`: the MJCF, `export` (`cpgwalk export mjcf [--bench FILE]`), `bench`
    /// (the hand-written bench) or a file [default: export].
    #[arg(long, value_name = "export|bench|FILE", requires = "mujoco")]
    pub mjcf: Option<PathBuf>,
    /// With `--mujoco`: the effects file (backlash, deadband, offsets, latency, stiction,
    /// sensor noise and curves; docs/mujoco-bench.md) [default: every effect off].
    #[arg(long, value_name = "FILE", requires = "mujoco")]
    pub effects: Option<PathBuf>,
    /// With `--mujoco`: the Python interpreter [default: python3].
    #[arg(long, value_name = "PATH", requires = "mujoco")]
    pub python: Option<PathBuf>,
    /// Inject a fault at T seconds after start: `silent=T` (stop answering),
    /// `disconnect=T` (close the pty and exit), `garbage=T` (stray bytes between messages),
    /// `stuck-sensor=T` (the IR reading freezes), `boot=T` (silent until T, then boot).
    /// Repeatable.
    #[arg(long, value_name = "KIND=T")]
    pub fault: Vec<String>,
    /// Exit after this many seconds [default: run until killed].
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Trial-to-trial variation: every S seconds the emulated bench draws new parameters
    /// from the bench file's `[randomize]` ranges (or the defaults) around its own, seeded by
    /// `--seed` [default: never]. Dynamic plant only.
    #[arg(long, value_name = "S")]
    pub vary_every: Option<f64>,
}

/// `cpgwalk identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// A bench log to fit (`cpgwalk run --log`, MCAP). Repeatable.
    #[arg(long, value_name = "FILE")]
    pub log: Vec<PathBuf>,
    /// A bench log not fitted, only predicted with the start and the fitted bench (the
    /// distance walked, the residuals). Repeatable.
    #[arg(long, value_name = "FILE")]
    pub holdout: Vec<PathBuf>,
    /// The bench to start from and to write the fitted values into (TOML); its `[randomize]`
    /// table widens the search boxes [default: the logs' protocol's mock plant, the nominal
    /// bench with its servo frame].
    #[arg(long, value_name = "FILE")]
    pub start: Option<PathBuf>,
    /// The parameters to fit, comma-separated dotted names [default: servo.kp,
    /// servo.torque_limit, servo.no_load_speed, servo.frame, carriage.viscous,
    /// carriage.coulomb, contact.friction].
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub params: Option<Vec<String>>,
    /// The budget: model evaluations (each replays every fitted log) [default: 800].
    #[arg(long, value_name = "N")]
    pub evaluations: Option<u64>,
    /// The seed of CMA-ES [default: 1]. The result depends on it, not on the threads.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Evaluation threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// The fitted bench file to write (TOML); the report goes beside it as JSON
    /// (`BENCH.toml` → `BENCH.report.json`).
    #[arg(long, value_name = "BENCH.toml")]
    pub out: PathBuf,
    /// No progress on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn verify_cli() {
        super::Cli::command().debug_assert();
    }
}
