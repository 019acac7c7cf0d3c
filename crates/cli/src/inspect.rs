//! `cpgwalk inspect`: costs and gait metrics of a gait file or of an MCAP rollout log, or a
//! summary of an NSGA-II run's Pareto front (`pareto.csv`, or the run's directory).

use std::path::Path;

use anyhow::Result;
use gait::{Costs, GaitMetrics, MetricsSink};

use crate::args::InspectArgs;
use crate::failure::bad_input;
use crate::mcap_log;
use crate::simulate::load_gait;

/// `cpgwalk inspect`.
pub fn run(args: InspectArgs) -> Result<()> {
    let path = args.file.as_path();
    if let Some(w) = args.energy_weight
        && !(w.is_finite() && w.abs() <= gait::limits::MAX_ENERGY_WEIGHT)
    {
        return Err(bad_input(format!(
            "--energy-weight {w}: expected a finite weight of at most {} in magnitude",
            gait::limits::MAX_ENERGY_WEIGHT
        )));
    }
    let is_csv = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if path.is_dir() && path.join(crate::repertoire::ARCHIVE_FILE).exists() {
        return crate::repertoire::inspect(path);
    }
    if path.is_dir() || is_csv {
        return front(path, args.energy_weight);
    }
    let is_mcap = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let (costs, metrics, source) = if is_mcap {
        let bytes = crate::output::read_bytes_capped(path, crate::output::MAX_LOG_BYTES)
            .map_err(|e| bad_input(format!("cannot read {}: {e}", path.display())))?;
        let log = mcap_log::read_rollout(&bytes)
            .map_err(|e| bad_input(format!("MCAP log {}: {e:#}", path.display())))?;
        let w_e = log.gait.as_ref().map_or(1.0, |g| g.settings.energy_weight);
        let joint_max = log.gait.as_ref().and_then(|g| g.settings.robot.joint_max());
        (
            log.trace.costs(w_e, joint_max),
            log.trace.metrics(),
            "MCAP log",
        )
    } else {
        let mut gait = load_gait(path)?;
        crate::model::apply(&args.model, &mut gait.settings)?;
        let sim = gait
            .simulator()
            .map_err(|e| bad_input(format!("{}: {e}", path.display())))?;
        let mut sink = MetricsSink::default();
        let costs = sim.rollout(&gait.genome, &mut sink)?;
        (costs, sink.metrics(), "gait file, simulated")
    };
    print(path, source, &costs, &metrics);
    Ok(())
}

/// The summary of a front: `path` is a `pareto.csv` or a run directory holding one (whose
/// `config.toml` gives the energy weight unless `energy_weight` does).
fn front(path: &Path, energy_weight: Option<f64>) -> Result<()> {
    let (file, dir) = if path.is_dir() {
        (path.join("pareto.csv"), Some(path))
    } else {
        (path.to_path_buf(), None)
    };
    let text = crate::output::read_capped(&file, crate::output::MAX_CHECKPOINT_BYTES)
        .map_err(|e| bad_input(format!("cannot read {}: {e}", file.display())))?;
    let front = crate::pareto::parse(&text)
        .map_err(|e| bad_input(format!("Pareto front {}: {e:#}", file.display())))?;
    let members = &front.members;
    let configured = dir
        .map(|d| d.join("config.toml"))
        .filter(|c| c.exists())
        .map(|c| crate::config::load(&c).map(|(cfg, _)| cfg.settings.energy_weight))
        .transpose()?;
    let (w_e, source) = match (energy_weight, configured) {
        (Some(w), _) => (w, "--energy-weight"),
        (None, Some(w)) => (w, "the run's config.toml"),
        (None, None) => (1.0, "default"),
    };
    println!("{} (Pareto front of J1 against energy)", file.display());
    println!("  gaits             {}", members.len());
    let Some(first) = members.first() else {
        println!("  (no feasible gait was found)");
        return Ok(());
    };
    let range = |f: fn(&crate::pareto::Member) -> f64| {
        members
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (j1_lo, j1_hi) = range(|m| m.j1);
    let (e_lo, e_hi) = range(|m| m.energy);
    let (d_lo, d_hi) = range(|m| m.distance);
    println!("  J1                [{j1_lo:.6}, {j1_hi:.6}]");
    println!("  energy term       [{e_lo:.6}, {e_hi:.6}]");
    println!("  distance          [{d_lo:.6}, {d_hi:.6}] m");
    let points: Vec<[f64; 2]> = members.iter().map(|m| [m.j1, m.energy]).collect();
    let reference = gait::PARETO_REFERENCE;
    println!(
        "  hypervolume       {:.6e} against (J1, energy) = ({}, {})",
        ga::pareto::hypervolume_2d(&points, reference),
        reference[0],
        reference[1]
    );
    let j2 = |m: &crate::pareto::Member| m.j1 + w_e * m.energy;
    let best = members
        .iter()
        .filter(|m| !j2(m).is_nan())
        .fold(first, |b, m| if j2(m) < j2(b) { m } else { b });
    println!("  lowest J2 at w_E = {w_e} ({source}):");
    println!(
        "    J2 = {:.6}  J1 = {:.6}  energy = {:.6}  distance = {:.6} m",
        j2(best),
        best.j1,
        best.energy,
        best.distance
    );
    let genes: Vec<String> = front
        .layout
        .names()
        .zip(&best.genes)
        .map(|(n, g)| format!("{n}={g}"))
        .collect();
    println!("    genes: {}", genes.join(" "));
    Ok(())
}

fn print(path: &Path, source: &str, c: &Costs, m: &GaitMetrics) {
    println!("{} ({source})", path.display());
    println!("  J1                {:.6}", c.j1);
    println!("  J2                {:.6}", c.j2);
    println!("  energy term       {:.6}", c.energy);
    println!(
        "  violation         {:.6} ({})",
        c.violation,
        if c.feasible() {
            "feasible"
        } else {
            "infeasible"
        }
    );
    println!(
        "  distance          {:.6} m in {:.3} s",
        c.distance, m.duration
    );
    println!("  steps             {}", m.steps);
    println!("  mean step length  {:.6} m", m.mean_step_length);
    println!("  duty factor       {:.4}", m.duty_factor);
    println!("  stride frequency  {:.4} Hz", m.stride_frequency);
    println!(
        "  theta2 range      [{:.4}, {:.4}] rad",
        m.theta2_range.0, m.theta2_range.1
    );
    println!(
        "  theta3 range      [{:.4}, {:.4}] rad",
        m.theta3_range.0, m.theta3_range.1
    );
    if let Some(l) = &m.second_leg {
        println!("  second leg");
        println!("    steps           {}", l.steps);
        println!("    duty factor     {:.4}", l.duty_factor);
        println!("    double support  {:.4}", l.double_support);
        match l.phase_lag {
            Some(lag) => println!(
                "    phase lag       {lag:.4} of the first leg's stride (locking {:.3})",
                l.phase_locking
            ),
            None => {
                println!("    phase lag       - (no touchdown within a stride of the first leg)")
            }
        }
    }
}
