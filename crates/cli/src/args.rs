//! The command line, as clap sees it. Nothing here is used beyond parsing: each command turns
//! its arguments into the domain's settings once, in its own module.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Evolve, simulate and inspect Central Pattern Generator gaits of a one-leg test bench.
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
    /// Evolve CPG parameters with a genetic algorithm (or CMA-ES) on the leg model.
    Evolve(EvolveArgs),
    /// Simulate a gait file and write its rollout as CSV and/or MCAP.
    Simulate(SimulateArgs),
    /// Print costs and gait metrics of a gait file or an MCAP log.
    Inspect(InspectArgs),
    /// Print the full default evolve configuration (TOML), to start a `--config` file from.
    Config(ConfigArgs),
}

/// The cost to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CostArg {
    /// Distance only: J1 = -sum x_b.
    J1,
    /// Distance and energy: J2 = J1 + w_E sum(theta2^2 + theta3^2).
    J2,
}

/// The optimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StrategyArg {
    /// The real-coded genetic algorithm (default).
    Ga,
    /// CMA-ES with IPOP restarts.
    CmaEs,
}

/// `cpgwalk evolve`.
#[derive(Debug, Args)]
pub struct EvolveArgs {
    /// Population size (GA) or offspring per generation (CMA-ES) [config default: 50].
    #[arg(long)]
    pub pop: Option<usize>,
    /// Evaluation threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Generations to run, the first included [config default: 100].
    #[arg(long)]
    pub generations: Option<u64>,
    /// The cost to minimise [config default: j1].
    #[arg(long, value_enum)]
    pub cost: Option<CostArg>,
    /// Drop the constraints theta2 > 0, theta3 > 0 (on by default).
    #[arg(long)]
    pub no_constraints: bool,
    /// The optimiser [config default: ga].
    #[arg(long, value_enum)]
    pub strategy: Option<StrategyArg>,
    /// RNG seed; when absent one is drawn, printed and recorded.
    #[arg(long)]
    pub seed: Option<u64>,
    /// A TOML file with model, pulse, search box, optimiser and stop settings (see
    /// `cpgwalk config`); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Output directory [default: runs/<UTC timestamp>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Continue the run saved in DIR (its checkpoint.json); `--generations` may extend it.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["pop", "cost", "no_constraints", "strategy", "seed", "config", "out"])]
    pub resume: Option<PathBuf>,
    /// No progress output and no summary.
    #[arg(long, short)]
    pub quiet: bool,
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
}

/// `cpgwalk inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// A gait file (.json) or an MCAP log (.mcap).
    pub file: PathBuf,
}

/// `cpgwalk config`.
#[derive(Debug, Args)]
pub struct ConfigArgs {}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn verify_cli() {
        super::Cli::command().debug_assert();
    }
}
