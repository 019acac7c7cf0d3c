//! System identification (`crates/identify`) for Python: `cpgwalk.identify`, the fit of the
//! kinetic model's bench parameters to bench logs, as `cpgwalk identify` does it.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{Kind, invalid, io_error, raise};

/// An identification error as the exception a Python user expects: `GaitIOError` for a log
/// that cannot be read, `OptimizerStateError` for the optimiser's own failure, else
/// `InvalidParameterError` naming the argument at fault.
fn identify_error(e: &::identify::IdentifyError) -> PyErr {
    use ::identify::IdentifyError as E;
    match e {
        E::ReadLog { path, source } => io_error(source, &path.display().to_string()),
        E::Search(_) => raise(Kind::State, e.to_string(), &[]),
        E::NoParams { .. } | E::UnknownParam { .. } | E::RepeatedParam(_) => {
            invalid(e.to_string(), Some("params"))
        }
        E::Evaluations(_) => invalid(format!("evaluations {e}"), Some("evaluations")),
        E::Replay(_) => invalid(e.to_string(), Some("start")),
        _ => invalid(e.to_string(), Some("logs")),
    }
}

/// Fits the kinetic model's bench parameters to bench logs (``cpgwalk run --log``'s MCAP
/// files) as ``cpgwalk identify`` does: each log replayed on the mock bench, the joint angles
/// and the body position compared, staged CMA-ES over ``params`` (default the servos' gain,
/// stall torque, no-load speed and frame, the rail's friction and the foot's).
///
/// ``start`` is a bench file's text (TOML; its ``[randomize]`` table widens the search boxes)
/// or ``None`` for the logs' protocol's mock plant; ``holdout`` logs are only predicted.
/// Returns the fitted bench file's text (TOML) and the report as a dict (the CLI's
/// ``BENCH.report.json``: ``params``, ``cost_start``, ``cost_fitted``, each log's residuals).
#[pyfunction]
#[pyo3(signature = (logs, params=None, start=None, evaluations=::identify::DEFAULT_EVALUATIONS, seed=::identify::DEFAULT_SEED, holdout=Vec::new(), threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn identify<'py>(
    py: Python<'py>,
    logs: Vec<PathBuf>,
    params: Option<Vec<String>>,
    start: Option<&str>,
    evaluations: u64,
    seed: u64,
    holdout: Vec<PathBuf>,
    threads: Option<usize>,
) -> PyResult<(String, Bound<'py, PyAny>)> {
    let chosen = ::identify::parse_params(params.as_deref()).map_err(|e| identify_error(&e))?;
    ::identify::check_evaluations(evaluations).map_err(|e| identify_error(&e))?;
    let threads = match threads {
        Some(0) => return Err(invalid("threads 0: give at least 1", Some("threads"))),
        Some(n) => n.min(ga::MAX_THREADS),
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let (start_bench, ranges) = match start {
        None => (None, None),
        Some(text) => {
            let (b, r) = ::dynamics::Bench::from_toml_with_ranges(text).map_err(|e| {
                let field = match &e {
                    ::dynamics::BenchFileError::Invalid(b) => Some(b.field),
                    ::dynamics::BenchFileError::Parse(_) => None,
                };
                invalid(format!("start: {e}"), field.or(Some("start")))
            })?;
            (Some(b), r)
        }
    };
    let (text, json) = py
        .detach(|| {
            let logs = ::identify::Logs::read(&logs, &holdout)?;
            let fitting = ::identify::Fitting {
                params: chosen,
                start: start_bench.unwrap_or_else(|| logs.default_start()),
                ranges,
                start_name: None,
                evaluations,
                seed,
                threads,
            };
            let fitted = ::identify::identify(&logs, &fitting, &mut ::identify::Quiet)?;
            let text = fitted
                .bench_file(&logs, &fitting)
                .map_err(|e| ::identify::IdentifyError::Search(e.to_string()))?;
            let json = serde_json::to_string(&fitted.report)
                .map_err(|e| ::identify::IdentifyError::Search(e.to_string()))?;
            Ok::<_, ::identify::IdentifyError>((text, json))
        })
        .map_err(|e| identify_error(&e))?;
    let report = py.import("json")?.call_method1("loads", (json,))?;
    let _: &Bound<'_, PyDict> = report.cast()?;
    Ok((text, report))
}
