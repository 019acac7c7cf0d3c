//! `cpgwalk inspect`: costs and gait metrics of a gait file or of an MCAP rollout log.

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
    let is_mcap = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let (costs, metrics, source) = if is_mcap {
        let bytes = crate::output::read_bytes_capped(path, crate::output::MAX_LOG_BYTES)
            .map_err(|e| bad_input(format!("cannot read {}: {e}", path.display())))?;
        let log = mcap_log::read_rollout(&bytes)
            .map_err(|e| bad_input(format!("MCAP log {}: {e:#}", path.display())))?;
        let w_e = log.gait.as_ref().map_or(1.0, |g| g.settings.energy_weight);
        (log.trace.costs(w_e), log.trace.metrics(), "MCAP log")
    } else {
        let gait = load_gait(path)?;
        let sim = gait.simulator()?;
        let mut sink = MetricsSink::default();
        let costs = sim.rollout(&gait.genome, &mut sink)?;
        (costs, sink.metrics(), "gait file, simulated")
    };
    print(path, source, &costs, &metrics);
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
}
