//! The leg model a command simulates: `--model kinematic|dynamic`, `--bench FILE` and
//! `--robot FILE` onto the settings (evolve, simulate, inspect), the bench file reader they
//! share with the mock bench's `--plant`, the robot file reader, and `cpgwalk export mjcf`.

use std::io::Write;
use std::path::Path;

use anyhow::Result;
use gait::{Model, Settings};

use crate::args::{ExportArgs, ExportFormat, ModelArgs};
use crate::failure::bad_input;

/// Reads and validates a bench file (TOML, `dynamics::Bench`); every problem is bad input
/// naming the file and the field.
pub fn load_bench(path: &Path) -> Result<dynamics::Bench> {
    Ok(load_bench_with_ranges(path)?.0)
}

/// [`load_bench`], and the file's `[randomize]` table (`cpgwalk evaluate`'s ranges), if any.
pub fn load_bench_with_ranges(
    path: &Path,
) -> Result<(dynamics::Bench, Option<dynamics::BenchRanges>)> {
    let text = crate::output::read_capped(path, crate::output::MAX_INPUT_BYTES).map_err(|e| {
        bad_input(format!(
            "cannot read the bench file {}: {e}",
            path.display()
        ))
    })?;
    dynamics::Bench::from_toml_with_ranges(&text)
        .map_err(|e| bad_input(format!("bench file {}: {e}", path.display())))
}

/// Reads and validates a robot file (TOML, `gait::RobotFile`); every problem is bad input
/// naming the file.
pub fn load_robot(path: &Path) -> Result<gait::RobotFile> {
    let text = crate::output::read_capped(path, crate::output::MAX_INPUT_BYTES).map_err(|e| {
        bad_input(format!(
            "cannot read the robot file {}: {e}",
            path.display()
        ))
    })?;
    gait::RobotFile::parse(&text)
        .map_err(|e| bad_input(format!("robot file {}: {e}", path.display())))
}

/// Applies `--model`, `--bench` and `--robot` to `settings`. A dynamic model always records its bench
/// (the nominal one unless `--bench` or the file gives one), so that every file it writes
/// says what it simulated.
pub fn apply(flags: &ModelArgs, settings: &mut Settings) -> Result<()> {
    apply_with_ranges(flags, settings).map(|_| ())
}

/// [`apply`], returning the `[randomize]` ranges of `--bench`'s file if it has them (what
/// `evolve --randomize` draws from), the file read once.
pub fn apply_with_ranges(
    flags: &ModelArgs,
    settings: &mut Settings,
) -> Result<Option<dynamics::BenchRanges>> {
    if let Some(model) = flags.model {
        settings.model = model;
    }
    if let Some(path) = &flags.robot {
        let file = load_robot(path)?;
        settings.robot = file.robot;
        if let Some(geometry) = file.geometry {
            settings.leg = geometry;
        }
    }
    let mut ranges = None;
    if let Some(path) = &flags.bench {
        if settings.model != Model::Dynamic {
            return Err(bad_input(
                "--bench describes the dynamic model's bench; add --model dynamic",
            ));
        }
        let (bench, file_ranges) = load_bench_with_ranges(path)?;
        *settings = settings.with_bench(bench);
        ranges = file_ranges;
    } else if settings.model == Model::Dynamic && settings.bench.is_none() {
        settings.bench = Some(dynamics::Bench::NOMINAL);
    }
    Ok(ranges)
}

/// `cpgwalk export mjcf`: the bench as a MuJoCo model, to stdout or `--out FILE`; with a
/// two-leg `--robot`, both legs on one carriage (`dynamics::mjcf_two_legs`).
pub fn export(args: ExportArgs) -> Result<()> {
    let bench = match &args.bench {
        Some(path) => load_bench(path)?,
        None => dynamics::Bench::NOMINAL,
    };
    let robot = match &args.robot {
        Some(path) => load_robot(path)?.robot,
        None => gait::Robot::ONE_LEG,
    };
    // Validated as `simulate` validates it: a bench the model cannot step (e.g. a servo frame
    // that is not a whole number of internal steps) is not exported either.
    let settings = Settings {
        robot,
        ..Settings::for_model(Model::Dynamic)
    }
    .with_bench(bench);
    gait::Simulator::new(settings).map_err(|e| {
        let source = args.bench.as_ref().map_or_else(
            || "the nominal bench".to_owned(),
            |p| format!("bench file {}", p.display()),
        );
        bad_input(format!("{source}: {e} (`simulate` refuses it too)"))
    })?;
    let text = match (args.format, robot.legs()) {
        (ExportFormat::Mjcf, [front, rear]) => {
            dynamics::mjcf_two_legs(&bench, [front.hip_x, rear.hip_x]).map_err(|e| {
                bad_input(format!(
                    "cannot export the two-leg robot {}: {e}",
                    robot.name().as_str()
                ))
            })?
        }
        (ExportFormat::Mjcf, _) => dynamics::mjcf(&bench),
    };
    match &args.out {
        Some(path) => crate::output::write_bytes_atomic(path, text.as_bytes())?,
        None => std::io::stdout().lock().write_all(text.as_bytes())?,
    }
    Ok(())
}
