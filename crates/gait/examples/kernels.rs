//! Times cost-only scoring of 64 random genomes of the default box with the scalar path and
//! with every batched kernel this machine has, one thread:
//! `cargo run --release -p cpgwalk-gait --features std --example kernels`.
//! With a kernel name (`... --example kernels avx512-x32`) it only runs that kernel, 20 times
//! over (a fixed workload for a profiler). `MODEL=dynamic` times the dynamic model.

use std::time::Instant;

use gait::{Costs, Genome, Kernel, SearchBox, Settings, Simulator};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = std::env::var("MODEL").unwrap_or_else(|_| "kinematic".into());
    let sim = Simulator::new(Settings::for_model(model.parse()?))?;
    let mut state = 0x2545_F491_4F6C_DD1D_u64;
    let genomes: Vec<Genome> = (0..64)
        .map(|_| {
            let u: [f64; 12] = std::array::from_fn(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            });
            SearchBox::default().genome_at(&u)
        })
        .collect();
    let genomes: Vec<Genome> = if std::env::var("EXAMPLE").is_ok() {
        vec![Genome::EXAMPLE; 64]
    } else {
        genomes
    };
    let rounds = 5;
    if let Some(name) = std::env::args().nth(1) {
        let kernel: Kernel = name.parse()?;
        let mut out = vec![Ok(Costs::default()); genomes.len()];
        for _ in 0..4 * rounds {
            sim.score_batch(kernel, &genomes, &mut out);
        }
        return Ok(());
    }
    let start = Instant::now();
    let mut check = 0.0;
    for _ in 0..rounds {
        for g in &genomes {
            check += sim.score(g).map_or(0.0, |c| c.j1);
        }
    }
    let per = start.elapsed().as_secs_f64() / (rounds * genomes.len()) as f64;
    println!(
        "{:<14} {:>8.3} ms per 10 s rollout  ({check})",
        "scalar",
        per * 1e3
    );
    for kernel in Kernel::all_available() {
        let mut out = vec![Ok(Costs::default()); genomes.len()];
        let start = Instant::now();
        for _ in 0..rounds {
            sim.score_batch(kernel, &genomes, &mut out);
        }
        let per = start.elapsed().as_secs_f64() / (rounds * genomes.len()) as f64;
        let check: f64 = out.iter().map(|c| c.map_or(0.0, |c| c.j1)).sum::<f64>() * rounds as f64;
        println!(
            "{:<14} {:>8.3} ms per 10 s rollout  ({check})",
            kernel.to_string(),
            per * 1e3
        );
    }
    Ok(())
}
