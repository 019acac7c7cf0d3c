//! `cpgwalk evaluate`: a gait on the dynamic model over its nominal bench and N randomised
//! ones (`dynamics::BenchRanges`, the bench file's `[randomize]` table), summarised as a table
//! and, with `--json`, every bench's parameters and costs. The benches depend only on the
//! seed, the ranges and the nominal bench, so two gaits evaluated with the same flags meet the
//! same benches.

use std::io::{self, Write};
use std::time::Instant;

use anyhow::{Context, Result};
use dynamics::Bench;
use gait::randomized::{DrawError, EvaluationReport, RandomizedBenches};
use gait::{Costs, Simulator};
use rayon::prelude::*;

use crate::args::EvaluateArgs;
use crate::failure::bad_input;

pub use gait::randomized::{DEFAULT_SEED, MAX_BENCHES};

/// The `--threads` flag: at least one, at most `ga::MAX_THREADS`, by default all cores.
pub fn threads_flag(threads: Option<usize>) -> Result<usize> {
    match threads {
        Some(0) => Err(bad_input("--threads 0: give at least 1 thread")),
        Some(n) if n > ga::MAX_THREADS => Err(bad_input(format!(
            "--threads {n}: at most {} threads (each is an OS thread; more than the \
             machine's cores only adds switching)",
            ga::MAX_THREADS
        ))),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

/// `cpgwalk evaluate`.
pub fn run(args: EvaluateArgs) -> Result<()> {
    let started = Instant::now();
    if args.benches > MAX_BENCHES {
        return Err(bad_input(format!(
            "--benches {}: at most {MAX_BENCHES} randomised benches (each is a full rollout \
             and a record in the JSON file)",
            args.benches
        )));
    }
    if args.benches == 0 {
        return Err(bad_input(
            "--benches 0: give at least 1 randomised bench (the nominal one is always run)",
        ));
    }
    let threads = threads_flag(args.threads)?;
    let gait = crate::simulate::load_gait(&args.params)?;
    let (nominal_bench, ranges) = match &args.bench {
        Some(path) => crate::model::load_bench_with_ranges(path)?,
        None => (Bench::NOMINAL, None),
    };
    let ranges = ranges.unwrap_or_default();
    let seed = args.seed.unwrap_or(DEFAULT_SEED);
    let settings = gait.settings;
    let nominal_sim = gait::randomized::dynamic(&settings, nominal_bench)
        .map_err(|e| bad_input(format!("{}: {e}", args.params.display())))?;
    // The draws come in bench order from one stream, before any thread runs (the same
    // draws as `evolve --randomize` with the same seed).
    let where_ = || match &args.bench {
        Some(p) => format!("the [randomize] ranges of {}", p.display()),
        None => "the default [randomize] ranges".to_owned(),
    };
    let drawn = RandomizedBenches::draw(&settings, &nominal_bench, &ranges, seed, args.benches)
        .map_err(|e| match e {
            DrawError::Range { index, error } => bad_input(format!(
                "randomised bench {index} from {}: {error}",
                where_()
            )),
            DrawError::Simulator { index, error } => bad_input(format!(
                "randomised bench {index} from {}: {error} (a servo frame must be a whole \
                 number of internal steps)",
                where_()
            )),
        })?;

    let genome = gait.genome;
    let nominal = nominal_sim
        .score(&genome)
        .with_context(|| "the nominal bench".to_owned())?;
    let score = |(i, sim): (usize, &Simulator)| {
        sim.score(&genome)
            .with_context(|| format!("randomised bench {i}"))
    };
    let sims = &drawn.simulators;
    // Each result lands in its bench's slot: the numbers do not depend on the threads.
    let costs: Vec<Costs> = if threads == 1 {
        sims.iter().enumerate().map(score).collect::<Result<_>>()?
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("cpgwalk-evaluate-{i}"))
            .build()
            .with_context(|| format!("cannot start {threads} threads"))?;
        pool.install(|| {
            sims.par_iter()
                .enumerate()
                .map(score)
                .collect::<Result<_>>()
        })?
    };
    let report = EvaluationReport::new(
        args.params.display().to_string(),
        args.bench.as_ref().map(|p| p.display().to_string()),
        seed,
        ranges,
        (nominal_bench, nominal),
        &drawn.benches,
        &costs,
    );
    print_table(&report)?;
    if let Some(path) = &args.json {
        crate::output::write_atomic(path, |w| {
            serde_json::to_writer_pretty(&mut *w, &report)?;
            w.write_all(b"\n")?;
            Ok(())
        })?;
    }
    let wall = started.elapsed().as_secs_f64();
    if !args.quiet {
        eprintln!(
            "{} rollouts in {wall:.2} s on {threads} thread{}",
            args.benches + 1,
            if threads == 1 { "" } else { "s" }
        );
    }
    Ok(())
}

fn print_table(r: &EvaluationReport) -> Result<()> {
    let mut out = io::stdout().lock();
    let g = &r.ranges;
    writeln!(
        out,
        "{} on the dynamic model: the nominal bench ({}) and {} randomised benches (seed {})",
        r.gait,
        r.bench_file.as_deref().unwrap_or("Bench::NOMINAL"),
        r.benches,
        r.seed
    )?;
    let mut ranges = String::from("ranges:");
    for (param, r) in dynamics::BenchRanges::params() {
        let [lo, hi] = (r.range)(g);
        let how = match r.spread {
            dynamics::Spread::Uniform => "",
            dynamics::Spread::LogUniform => " (log-uniform)",
            dynamics::Spread::Choice => "",
        };
        let unit = if param.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", param.unit)
        };
        let span = if r.spread == dynamics::Spread::Choice {
            format!("{lo} or {hi}")
        } else {
            format!("{lo}–{hi}")
        };
        ranges.push_str(&format!(" {} {span}{unit}{how},", param.name));
    }
    ranges.pop();
    writeln!(out, "{ranges}")?;
    writeln!(out)?;
    writeln!(
        out,
        "{:<22} {:>12} {:>12} {:>12} {:>9}",
        "", "distance (m)", "energy", "violation", "feasible"
    )?;
    let c = &r.nominal.costs;
    let yes = |f: bool| if f { "yes" } else { "no" };
    writeln!(
        out,
        "{:<22} {:>12.4} {:>12.1} {:>12.4} {:>9}",
        "nominal",
        c.distance,
        c.energy,
        c.violation,
        yes(r.nominal.feasible)
    )?;
    let Some(s) = &r.summary else {
        return Ok(());
    };
    writeln!(
        out,
        "{:<22} {:>12.4} {:>12.1} {:>12.4} {:>8.1}%",
        "mean",
        s.distance.mean,
        s.energy_mean,
        s.violation_mean,
        100.0 * s.feasible_fraction
    )?;
    let w = &r.randomized[s.worst_bench];
    writeln!(
        out,
        "{:<22} {:>12.4} {:>12.1} {:>12.4} {:>9}",
        format!("worst (bench {})", s.worst_bench),
        w.costs.distance,
        w.costs.energy,
        w.costs.violation,
        yes(w.feasible)
    )?;
    let d = &s.distance;
    for (name, q) in [
        ("5 % quantile", d.q05),
        ("25 % quantile", d.q25),
        ("median", d.q50),
        ("75 % quantile", d.q75),
        ("95 % quantile", d.q95),
        ("best", d.best),
    ] {
        writeln!(out, "{name:<22} {q:>12.4}")?;
    }
    let spread = d
        .spread
        .map_or("undefined (the median is not positive)".to_owned(), |x| {
            format!("{:.1} %", 100.0 * x)
        });
    writeln!(
        out,
        "spread = (q95 − q5) / median = {spread}; two clusters: {}; {}",
        yes(d.two_clusters),
        if d.bistable {
            format!(
                "bistable (spread above {:.0} % or two clusters)",
                100.0 * gait::randomized::BISTABLE_SPREAD
            )
        } else {
            "not bistable".to_owned()
        }
    )?;
    match s.kept {
        Some(k) => writeln!(out, "kept = worst / nominal = {k:.3}")?,
        None => writeln!(
            out,
            "kept = worst / nominal: undefined (the nominal distance is not positive)"
        )?,
    }
    Ok(())
}
