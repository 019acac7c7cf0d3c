//! `cpgwalk`: evolve CPG gaits, simulate and inspect them. The clap structs in `args` only
//! describe the command line; each command converts them once into the domain's settings.

mod adapt;
mod args;
mod bench_evolve;
mod bench_report;
mod bench_session;
mod config;
mod emulate;
mod evaluate;
mod evolve;
mod evolve_report;
mod failure;
mod identify;
mod inspect;
mod live;
mod mcap_log;
mod model;
mod mujoco_bench;
mod output;
mod pareto;
mod repertoire;
mod run;
mod simulate;
mod transfer;

use std::process::ExitCode;

use clap::Parser;

use crate::args::{Cli, Command};
use crate::failure::exit_code;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Evolve(a) => evolve::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Evaluate(a) => evaluate::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Config(a) => config::print_default(a),
        Command::Run(a) => run::run(a),
        Command::Emulate(a) => emulate::run(a),
        Command::Export(a) => model::export(a),
        Command::Identify(a) => identify::run(a),
        Command::Repertoire(a) => repertoire::run(a),
        Command::Adapt(a) => adapt::run(a),
        Command::Transfer(a) => transfer::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            let code = exit_code(&err);
            if code != failure::BROKEN_PIPE {
                eprintln!("error: {err:#}");
            }
            ExitCode::from(code)
        }
    }
}
