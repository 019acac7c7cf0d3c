//! Scores the example genome 20 times (a fixed workload for instruction counting):
//! `valgrind --tool=callgrind target/release/examples/score_many`.

use gait::{Genome, Settings, Simulator};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sim = Simulator::new(Settings::default())?;
    let mut j1 = 0.0;
    for _ in 0..20 {
        j1 += sim.score(&std::hint::black_box(Genome::EXAMPLE))?.j1;
    }
    println!("{j1}");
    Ok(())
}
