//! `cpgwalk evaluate`: a gait on the dynamic model over its nominal bench and N randomised
//! ones (`dynamics::BenchRanges`, the bench file's `[randomize]` table), summarised as a table
//! and, with `--json`, every bench's parameters and costs. The benches depend only on the
//! seed, the ranges and the nominal bench, so two gaits evaluated with the same flags meet the
//! same benches.

use std::io::{self, Write};
use std::time::Instant;

use anyhow::{Context, Result};
use dynamics::{Bench, BenchRanges};
use gait::{Costs, Model, Simulator};
use rayon::prelude::*;
use serde::Serialize;

use crate::args::EvaluateArgs;
use crate::failure::bad_input;

/// The most randomised benches one evaluation may take (`--benches`): each is a full
/// rollout (about 5–12 ms of one core for the paper's 10 s) and a record in the JSON file
/// (about 500 bytes), so the limit is minutes of work and tens of MB.
pub const MAX_BENCHES: usize = 100_000;

/// The seed when `--seed` is not given: fixed, so that every gait meets the same benches.
pub const DEFAULT_SEED: u64 = 1;

/// The randomised parameters of one bench (`dynamics::BenchRanges::params`, in the order of
/// the draws), written as a map by their field in the bench file.
#[derive(Debug, Clone, Copy)]
struct Drawn(Bench);

impl Serialize for Drawn {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(dynamics::DRAWS))?;
        for (param, _) in BenchRanges::params() {
            map.serialize_entry(param.name, &(param.get)(&self.0))?;
        }
        map.end()
    }
}

/// One randomised bench and the gait's costs on it.
#[derive(Debug, Serialize)]
struct BenchResult {
    index: usize,
    params: Drawn,
    costs: Costs,
    feasible: bool,
}

/// The distance's statistics over the randomised benches (m).
#[derive(Debug, Serialize)]
struct DistanceSummary {
    mean: f64,
    worst: f64,
    q05: f64,
    q25: f64,
    q50: f64,
    q75: f64,
    best: f64,
}

/// The summary over the randomised benches.
#[derive(Debug, Serialize)]
struct Summary {
    distance: DistanceSummary,
    /// The index of the bench with the shortest distance.
    worst_bench: usize,
    energy_mean: f64,
    violation_mean: f64,
    feasible_fraction: f64,
    /// `worst / nominal` distance; `None` when the nominal distance is not positive.
    kept: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Nominal {
    bench: Bench,
    costs: Costs,
    feasible: bool,
}

/// The `--json` file.
#[derive(Debug, Serialize)]
struct Report {
    gait: String,
    bench_file: Option<String>,
    seed: u64,
    benches: usize,
    ranges: BenchRanges,
    nominal: Nominal,
    summary: Option<Summary>,
    randomized: Vec<BenchResult>,
}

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

/// The `q`-quantile of sorted values, interpolating linearly between order statistics
/// (position `q (n − 1)`, NumPy's default).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil().min((sorted.len() - 1) as f64) as usize;
    let frac = pos - lo as f64;
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

fn summarise(results: &[BenchResult], nominal: &Costs) -> Option<Summary> {
    let n = results.len();
    if n == 0 {
        return None;
    }
    let mut d: Vec<f64> = results.iter().map(|r| r.costs.distance).collect();
    d.sort_by(f64::total_cmp);
    // The first bench of the shortest distance (a fixed rule for ties).
    let worst_bench = results
        .iter()
        .min_by(|a, b| a.costs.distance.total_cmp(&b.costs.distance))
        .map_or(0, |r| r.index);
    let mean = |f: fn(&Costs) -> f64| results.iter().map(|r| f(&r.costs)).sum::<f64>() / n as f64;
    let worst = d[0];
    Some(Summary {
        distance: DistanceSummary {
            mean: mean(|c| c.distance),
            worst,
            q05: quantile(&d, 0.05),
            q25: quantile(&d, 0.25),
            q50: quantile(&d, 0.50),
            q75: quantile(&d, 0.75),
            best: d[n - 1],
        },
        worst_bench,
        energy_mean: mean(|c| c.energy),
        violation_mean: mean(|c| c.violation),
        feasible_fraction: results.iter().filter(|r| r.feasible).count() as f64 / n as f64,
        kept: (nominal.distance > 0.0).then(|| worst / nominal.distance),
    })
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
    let mut settings = gait.settings;
    settings.model = Model::Dynamic;
    let simulator = |bench: Bench| Simulator::new(settings.with_bench(bench));
    let nominal_sim = simulator(nominal_bench)
        .map_err(|e| bad_input(format!("{}: {e}", args.params.display())))?;
    // The draws come in bench order from one stream, before any thread runs (the same
    // draws as `evolve --randomize` with the same seed: `gait::robust::draw_benches`).
    let where_ = || match &args.bench {
        Some(p) => format!("the [randomize] ranges of {}", p.display()),
        None => "the default [randomize] ranges".to_owned(),
    };
    let benches = gait::robust::draw_benches(&nominal_bench, &ranges, seed, args.benches)
        .map_err(|(i, e)| bad_input(format!("randomised bench {i} from {}: {e}", where_())))?;
    let mut sims = Vec::with_capacity(args.benches);
    let mut drawn = Vec::with_capacity(args.benches);
    for (i, bench) in benches.into_iter().enumerate() {
        let sim = simulator(bench).map_err(|e| {
            bad_input(format!(
                "randomised bench {i} from {}: {e} (a servo frame must be a whole number of \
                 internal steps)",
                where_()
            ))
        })?;
        sims.push(sim);
        drawn.push(Drawn(bench));
    }

    let genome = gait.genome;
    let nominal = nominal_sim
        .score(&genome)
        .with_context(|| "the nominal bench".to_owned())?;
    let score = |(i, sim): (usize, &Simulator)| {
        sim.score(&genome)
            .with_context(|| format!("randomised bench {i}"))
    };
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
    let randomized: Vec<BenchResult> = costs
        .into_iter()
        .zip(drawn)
        .enumerate()
        .map(|(index, (costs, params))| BenchResult {
            index,
            params,
            costs,
            feasible: costs.feasible(),
        })
        .collect();
    let summary = summarise(&randomized, &nominal);
    let report = Report {
        gait: args.params.display().to_string(),
        bench_file: args.bench.as_ref().map(|p| p.display().to_string()),
        seed,
        benches: args.benches,
        ranges,
        nominal: Nominal {
            bench: nominal_bench,
            costs: nominal,
            feasible: nominal.feasible(),
        },
        summary,
        randomized,
    };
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

fn print_table(r: &Report) -> Result<()> {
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
    writeln!(
        out,
        "ranges: servo.kp {}–{} N·m/rad (log-uniform), contact.friction {}–{}, \
         carriage.viscous {}–{} N·s/m, carriage.mass {}–{} kg, servo.frame {} or {} s",
        g.servo_kp[0],
        g.servo_kp[1],
        g.contact_friction[0],
        g.contact_friction[1],
        g.carriage_viscous[0],
        g.carriage_viscous[1],
        g.carriage_mass[0],
        g.carriage_mass[1],
        g.servo_frame[0],
        g.servo_frame[1]
    )?;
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
    for (name, q) in [
        ("5 % quantile", s.distance.q05),
        ("25 % quantile", s.distance.q25),
        ("median", s.distance.q50),
        ("75 % quantile", s.distance.q75),
        ("best", s.distance.best),
    ] {
        writeln!(out, "{name:<22} {q:>12.4}")?;
    }
    match s.kept {
        Some(k) => writeln!(out, "kept = worst / nominal = {k:.3}")?,
        None => writeln!(
            out,
            "kept = worst / nominal: undefined (the nominal distance is not positive)"
        )?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.25), 2.0);
        assert!((quantile(&v, 0.05) - 1.2).abs() < 1e-15);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert_eq!(quantile(&[7.0], 0.05), 7.0);
    }
}
