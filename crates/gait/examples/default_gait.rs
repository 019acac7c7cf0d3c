//! Prints the rollout of a fixed genome (`Genome::EXAMPLE`) at the default settings as CSV on
//! stdout, one row per sample k = 0..N: `cargo run --release -p cpgwalk-gait --example
//! default_gait --features std`.

use std::io::{self, BufWriter};

use gait::csv::CsvSink;
use gait::{Genome, Settings, Simulator};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sim = Simulator::new(Settings::default())?;
    let mut sink = CsvSink::new(BufWriter::new(io::stdout().lock()), false)?;
    let costs = sim.rollout(&Genome::EXAMPLE, &mut sink)?;
    sink.finish()?;
    eprintln!(
        "J1 = {}  J2 = {}  violation = {}  distance = {} m",
        costs.j1, costs.j2, costs.violation, costs.distance
    );
    Ok(())
}
