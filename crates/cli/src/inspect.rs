//! `cpgwalk inspect`: costs and gait metrics of a gait file or of an MCAP rollout log, a
//! summary of a bench log (`cpgwalk run --log`, bench evolution's trials), or a summary of an
//! NSGA-II run's Pareto front (`pareto.csv`, or the run's directory). Every line goes through
//! `output::say!`, so a closed stdout (`| head`) ends it quietly.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Result;
use bench_host::log_summary::LogSummary;
use gait::{Costs, GaitMetrics, MetricsSink};
use mcap_read::{Ending, McapLog};

use crate::args::InspectArgs;
use crate::failure::bad_input;
use crate::mcap_log;
use crate::output::say;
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
        let bad = |e: anyhow::Error| bad_input(format!("MCAP log {}: {e:#}", path.display()));
        // A bench log may be cut short by a crash; a rollout log must be whole.
        let mcap = McapLog::open(&bytes, Ending::MayBeCut).map_err(|e| bad(e.into()))?;
        if let Some(start) = mcap.metadata("cpgwalk.bench") {
            // A closed stdout is no fault of the log.
            return bench_log(path, &mcap, start).map_err(|e| {
                if crate::failure::exit_code(&e) == crate::failure::BROKEN_PIPE {
                    e
                } else {
                    bad(e)
                }
            });
        }
        let log = mcap_log::read_rollout(&mcap).map_err(bad)?;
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
    print(path, source, &costs, &metrics)?;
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
    say!("{} (Pareto front of J1 against energy)", file.display())?;
    say!("  gaits             {}", members.len())?;
    let Some(first) = members.first() else {
        say!("  (no feasible gait was found)")?;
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
    say!("  J1                [{j1_lo:.6}, {j1_hi:.6}]")?;
    say!("  energy term       [{e_lo:.6}, {e_hi:.6}]")?;
    say!("  distance          [{d_lo:.6}, {d_hi:.6}] m")?;
    let points: Vec<[f64; 2]> = members.iter().map(|m| [m.j1, m.energy]).collect();
    let reference = gait::PARETO_REFERENCE;
    say!(
        "  hypervolume       {:.6e} against (J1, energy) = ({}, {})",
        ga::pareto::hypervolume_2d(&points, reference),
        reference[0],
        reference[1]
    )?;
    let j2 = |m: &crate::pareto::Member| m.j1 + w_e * m.energy;
    let best = members
        .iter()
        .filter(|m| !j2(m).is_nan())
        .fold(first, |b, m| if j2(m) < j2(b) { m } else { b });
    say!("  lowest J2 at w_E = {w_e} ({source}):")?;
    say!(
        "    J2 = {:.6}  J1 = {:.6}  energy = {:.6}  distance = {:.6} m",
        j2(best),
        best.j1,
        best.energy,
        best.distance
    )?;
    let genes: Vec<String> = front
        .layout
        .names()
        .zip(&best.genes)
        .map(|(n, g)| format!("{n}={g}"))
        .collect();
    say!("    genes: {}", genes.join(" "))?;
    Ok(())
}

fn print(path: &Path, source: &str, c: &Costs, m: &GaitMetrics) -> std::io::Result<()> {
    say!("{} ({source})", path.display())?;
    say!("  J1                {:.6}", c.j1)?;
    say!("  J2                {:.6}", c.j2)?;
    say!("  energy term       {:.6}", c.energy)?;
    say!(
        "  violation         {:.6} ({})",
        c.violation,
        if c.feasible() {
            "feasible"
        } else {
            "infeasible"
        }
    )?;
    say!(
        "  distance          {:.6} m in {:.3} s",
        c.distance,
        m.duration
    )?;
    say!("  steps             {}", m.steps)?;
    say!("  mean step length  {:.6} m", m.mean_step_length)?;
    say!("  duty factor       {:.4}", m.duty_factor)?;
    say!("  stride frequency  {:.4} Hz", m.stride_frequency)?;
    say!(
        "  theta2 range      [{:.4}, {:.4}] rad",
        m.theta2_range.0,
        m.theta2_range.1
    )?;
    say!(
        "  theta3 range      [{:.4}, {:.4}] rad",
        m.theta3_range.0,
        m.theta3_range.1
    )?;
    if let Some(l) = &m.second_leg {
        say!("  second leg")?;
        say!("    steps           {}", l.steps)?;
        say!("    duty factor     {:.4}", l.duty_factor)?;
        say!("    double support  {:.4}", l.double_support)?;
        match l.phase_lag {
            Some(lag) => say!(
                "    phase lag       {lag:.4} of the first leg's stride (locking {:.3})",
                l.phase_locking
            )?,
            None => say!("    phase lag       - (no touchdown within a stride of the first leg)")?,
        }
    }
    Ok(())
}

/// The summary of a bench log: what ran (its start metadata), how long and how many cycles,
/// its channels, the warnings and faults of `/log`, the result metadata (absent if the run
/// did not end cleanly), and the distance walked by the IR body estimate.
fn bench_log(path: &Path, log: &McapLog<'_>, start: &BTreeMap<String, String>) -> Result<()> {
    let summary = LogSummary::read(log)?;
    let field = |key: &str| start.get(key).map_or("?", String::as_str);
    say!("{} (bench log)", path.display())?;
    say!(
        "  run               {} on the {} protocol at {} Hz, plant {}, feedback {}",
        field("device"),
        field("protocol"),
        field("rate_hz"),
        start.get("plant").map_or("device", String::as_str),
        start.get("feedback").map_or("off", String::as_str)
    )?;
    if let Some(legs) = start.get("legs") {
        say!("  legs              {legs}")?;
    }
    say!(
        "  cycles            {} in {:.3} s",
        summary.cycles,
        summary.duration_s
    )?;
    let listed: Vec<String> = (summary.channels.iter())
        .map(|(t, n)| format!("{t} ({n})"))
        .collect();
    say!("  channels          {}", listed.join(", "))?;
    match summary.body_m {
        Some((a, b)) => say!(
            "  body (IR)         {a:.4} m at the first estimate, {b:.4} m at the last: {:.4} m walked",
            b - a
        )?,
        None => say!("  body (IR)         no estimate in the log")?,
    }
    match log.metadata("cpgwalk.bench_result") {
        Some(result) => {
            say!(
                "  result            {}{}",
                result.get("outcome").map_or("?", String::as_str),
                result
                    .get("message")
                    .filter(|m| !m.is_empty())
                    .map(|m| format!(": {m}"))
                    .unwrap_or_default()
            )?;
            for (key, value) in result {
                if key != "outcome" && key != "message" {
                    say!("    {key:<20} {value}")?;
                }
            }
        }
        None => say!("  result            none: the run did not end cleanly")?,
    }
    for e in &summary.events {
        let kind = if e.error { "error" } else { "warning" };
        say!("  {:.3} s {kind}: {}", e.time_s, e.text)?;
    }
    if let Some(at) = log.cut_at() {
        say!(
            "  note: the log has no footer (a run that did not end cleanly); it is read up to byte {at}, the end of its last whole record"
        )?;
    }
    if let Some(e) = &summary.damaged {
        say!("  note: the messages stop at a record the reader refused: {e}")?;
    }
    Ok(())
}
