//! `cpgwalk simulate`: a gait file's rollout as CSV (the core format) and/or an MCAP log.

use std::io::{self, BufWriter, Write};
use std::path::Path;

use anyhow::Result;
use gait::csv::CsvSink;
use gait::file::GaitFile;
use gait::{Costs, Trace};

use crate::args::SimulateArgs;
use crate::failure::bad_input;
use crate::{mcap_log, output};

/// Reads and validates a gait file; every problem is bad input naming the file.
pub fn load_gait(path: &Path) -> Result<GaitFile> {
    let text = crate::output::read_capped(path, crate::output::MAX_INPUT_BYTES)
        .map_err(|e| bad_input(format!("cannot read gait file {}: {e}", path.display())))?;
    GaitFile::from_json(&text).map_err(|e| bad_input(format!("gait file {}: {e}", path.display())))
}

/// Writes the MCAP log of a rollout atomically.
pub fn write_mcap(path: &Path, trace: &Trace, gait: &GaitFile) -> Result<()> {
    output::write_atomic(path, |w| mcap_log::write_rollout(w, trace, gait))
}

/// `cpgwalk simulate`.
pub fn run(args: SimulateArgs) -> Result<()> {
    let mut inputs = vec![("--params", args.params.as_path())];
    inputs.extend(args.model.bench.as_deref().map(|p| ("--bench", p)));
    inputs.extend(args.model.robot.as_deref().map(|p| ("--robot", p)));
    let csv_out = args.csv.as_deref().filter(|p| *p != Path::new("-"));
    let mut outputs: Vec<(&str, &Path)> = csv_out.map(|p| ("--csv", p)).into_iter().collect();
    outputs.extend(args.mcap.as_deref().map(|p| ("--mcap", p)));
    output::refuse_overwriting_inputs(&outputs, &inputs)?;
    if let (Some(csv), Some(mcap)) = (csv_out, args.mcap.as_deref()) {
        output::refuse_overwriting_inputs(&[("--mcap", mcap)], &[("--csv", csv)])?;
    }
    let mut gait = load_gait(&args.params)?;
    let recorded = gait.costs;
    if let Some(d) = args.duration {
        gait.settings.duration = d;
    }
    let file_settings = gait.settings;
    crate::model::apply(&args.model, &mut gait.settings)?;
    let simulated = |s: &gait::Settings| (s.model, s.bench(), s.leg, s.robot);
    let model_changed = simulated(&gait.settings) != simulated(&file_settings);
    let sim = gait.simulator().map_err(|e| match args.duration {
        Some(d) => bad_input(format!("--duration {d}: {e}")),
        None => bad_input(format!("{}: {e}", args.params.display())),
    })?;
    let to_stdout =
        args.csv.as_deref() == Some(Path::new("-")) || (args.csv.is_none() && args.mcap.is_none());
    let csv_file = args.csv.as_deref().filter(|_| !to_stdout);

    let costs = if args.mcap.is_none() && csv_file.is_none() {
        // CSV to stdout only: stream the rows, keep nothing.
        let two_legs = !gait.settings.robot.is_one_leg();
        let out = BufWriter::new(io::stdout().lock());
        let mut sink = CsvSink::with_columns(out, sim.is_dynamic(), two_legs)?;
        let costs = sim.rollout(&gait.genome, &mut sink)?;
        sink.finish()?;
        costs
    } else {
        // One rollout kept in memory serves every output.
        let mut trace = sim.trace_buffer();
        let costs = sim.rollout(&gait.genome, &mut trace)?;
        if to_stdout && args.csv.is_some() {
            let mut out = BufWriter::new(io::stdout().lock());
            gait::csv::write_trace(&mut out, &trace)?;
            out.flush()?;
        }
        if let Some(path) = csv_file {
            output::write_atomic(path, |w| Ok(gait::csv::write_trace(w, &trace)?))?;
        }
        if let Some(path) = &args.mcap {
            let logged = GaitFile {
                costs: Some(costs),
                ..gait.clone()
            };
            write_mcap(path, &trace, &logged)?;
        }
        costs
    };
    report(
        &costs,
        recorded.as_ref(),
        args.duration.is_some() || model_changed,
    )?;
    Ok(())
}

fn report(costs: &Costs, recorded: Option<&Costs>, duration_changed: bool) -> Result<()> {
    let mut err = io::stderr().lock();
    writeln!(
        err,
        "J1 = {}  J2 = {}  energy = {}  violation = {}  distance = {} m",
        costs.j1, costs.j2, costs.energy, costs.violation, costs.distance
    )?;
    match recorded {
        Some(r) if !duration_changed => {
            let same = [r.j1, r.j2, r.energy, r.violation, r.distance]
                .iter()
                .zip([
                    costs.j1,
                    costs.j2,
                    costs.energy,
                    costs.violation,
                    costs.distance,
                ])
                .all(|(a, b)| a.to_bits() == b.to_bits());
            if same {
                writeln!(
                    err,
                    "the costs recorded in the file are reproduced bit for bit"
                )?;
            } else {
                writeln!(
                    err,
                    "warning: the file records other costs (J1 = {}, J2 = {}, violation = {}); \
                     was it written by another model version?",
                    r.j1, r.j2, r.violation
                )?;
            }
        }
        _ => {}
    }
    Ok(())
}
