//! The exception hierarchy and the conversions of the Rust errors into it.
//!
//! Every class derives from `CpgwalkError` and from the built-in exception a Python user
//! expects (`ValueError` for bad parameters and malformed files, `OSError` for files that
//! cannot be read or written, `RuntimeError` for misuse of the ask/tell protocol). The
//! messages are the Rust errors' own, which name the field at fault.

use gait::GaitError;
use gait::file::FileError;
use pyo3::IntoPyObjectExt;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

/// The classes, defined in Python so that they can have two bases each.
const CLASSES: &std::ffi::CStr = cr#"
class CpgwalkError(Exception):
    """Base class of every error cpgwalk raises."""


class InvalidParameterError(CpgwalkError, ValueError):
    """A genome, setting or option that cannot be used.

    ``field`` names it as in gait files (``"genome.knee.tau_m"``, ``"settings.dt"``) when
    the error is about one field, else it is ``None``.
    """

    field = None


class DivergedError(InvalidParameterError):
    """The simulation stopped being finite at ``step`` (genes far outside the search box)."""

    step = None


class GaitFileError(CpgwalkError, ValueError):
    """A gait file that is not valid JSON or not a gait file's shape.

    ``line`` and ``column`` (1-based) locate the problem; ``path`` is the file, if any.
    """

    line = None
    column = None
    path = None


class CheckpointError(CpgwalkError, ValueError):
    """An optimiser checkpoint that cannot be read or is inconsistent."""


class GaitIOError(CpgwalkError, OSError):
    """A file that cannot be read or written (``errno``, ``strerror``, ``filename``)."""


class OptimizerStateError(CpgwalkError, RuntimeError):
    """The ask/tell protocol was misused (``tell`` with nothing asked), or a thread pool
    could not be started."""
"#;

/// The exception classes, in the order of [`Kind`].
const NAMES: [&str; 7] = [
    "CpgwalkError",
    "InvalidParameterError",
    "DivergedError",
    "GaitFileError",
    "CheckpointError",
    "GaitIOError",
    "OptimizerStateError",
];

/// Which exception class to raise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `CpgwalkError`.
    Base = 0,
    /// `InvalidParameterError` (a `ValueError`).
    InvalidParameter = 1,
    /// `DivergedError` (an `InvalidParameterError`).
    Diverged = 2,
    /// `GaitFileError` (a `ValueError`).
    GaitFile = 3,
    /// `CheckpointError` (a `ValueError`).
    Checkpoint = 4,
    /// `GaitIOError` (an `OSError`).
    Io = 5,
    /// `OptimizerStateError` (a `RuntimeError`).
    State = 6,
}

static CLASS_CELLS: [PyOnceLock<Py<PyType>>; 7] = [
    PyOnceLock::new(),
    PyOnceLock::new(),
    PyOnceLock::new(),
    PyOnceLock::new(),
    PyOnceLock::new(),
    PyOnceLock::new(),
    PyOnceLock::new(),
];

/// Defines the classes and adds them to the module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let namespace = PyDict::new(py);
    namespace.set_item("__name__", "cpgwalk._cpgwalk")?;
    py.run(CLASSES, Some(&namespace), None)?;
    for (name, cell) in NAMES.iter().zip(&CLASS_CELLS) {
        let class = namespace
            .get_item(name)?
            .ok_or_else(|| PyValueError::new_err(format!("exception class {name} missing")))?
            .cast_into::<PyType>()?;
        m.add(*name, &class)?;
        let _ = cell.get_or_init(py, || class.unbind());
    }
    Ok(())
}

/// The class for `kind` (the built-in `ValueError` if the module was not initialised).
fn class(py: Python<'_>, kind: Kind) -> Bound<'_, PyType> {
    match CLASS_CELLS[kind as usize].get(py) {
        Some(c) => c.bind(py).clone(),
        None => py.get_type::<PyValueError>(),
    }
}

/// An exception of class `kind` with message `message` and extra attributes.
pub fn raise(kind: Kind, message: impl Into<String>, attrs: &[(&str, Py<PyAny>)]) -> PyErr {
    Python::attach(|py| {
        let build = || -> PyResult<PyErr> {
            let value = class(py, kind).call1((message.into(),))?;
            for (name, v) in attrs {
                value.setattr(*name, v)?;
            }
            Ok(PyErr::from_value(value))
        };
        build().unwrap_or_else(|e| e)
    })
}

/// An `InvalidParameterError` with `message`, naming `field` if given.
pub fn invalid(message: impl Into<String>, field: Option<&str>) -> PyErr {
    Python::attach(|py| {
        let attrs: Vec<(&str, Py<PyAny>)> = field
            .and_then(|f| f.into_py_any(py).ok())
            .map(|f| ("field", f))
            .into_iter()
            .collect();
        raise(Kind::InvalidParameter, message, &attrs)
    })
}

/// The field a gait error is about, as written in gait files.
fn gait_field(e: &GaitError) -> Option<String> {
    match e {
        GaitError::Gene { joint, source } => {
            Some(format!("genome.{joint}.{}", source.param_name()))
        }
        GaitError::Amplitude { joint, .. } => Some(format!("genome.{joint}.A")),
        GaitError::GeneOutOfRange { joint, gene, .. } | GaitError::Stiff { joint, gene, .. } => {
            Some(format!("genome.{joint}.{gene}"))
        }
        GaitError::Setting { field, .. } => Some(format!("settings.{field}")),
        GaitError::TooManySteps { .. } => Some("settings.duration".into()),
        GaitError::Bench(e) => Some(format!("settings.bench.{}", e.field)),
        GaitError::RandomizeKinematic { .. } | GaitError::TooManyBenches { .. } => {
            Some("randomize.benches".into())
        }
        GaitError::Feedback(f) => Some(match f {
            cpg::FeedbackError::NotFinite { joint, law, .. } => {
                format!("genome.feedback.{joint}.{law}")
            }
            cpg::FeedbackError::Gate { joint, .. } => format!("genome.feedback.{joint}.gate"),
            cpg::FeedbackError::Reset(_) => "genome.feedback.reset".into(),
        }),
        GaitError::LegGene { gene, .. } => Some(format!("genome.{gene}")),
        GaitError::Robot(_) => Some("settings.robot".into()),
        GaitError::TwoLegsOneSided => Some("settings.bench.carriage.one_sided".into()),
        GaitError::Diverged { .. } => None,
    }
}

/// An evolve configuration error as `InvalidParameterError` naming the field (or
/// `CheckpointError` for a checkpoint that does not fit its configuration).
pub fn config_error(e: &gait::ConfigError) -> PyErr {
    use gait::ConfigError as C;
    match e {
        C::Gait(g) => gait_error(g),
        C::SearchBox { gene, end, .. } => {
            invalid(e.to_string(), Some(&format!("search_box.{gene}.{end}")))
        }
        C::SearchBoxRange { gene, .. } => {
            invalid(e.to_string(), Some(&format!("search_box.{gene}")))
        }
        C::Strategy(
            ga::GaError::PopulationTooSmall { .. } | ga::GaError::PopulationTooLarge { .. },
        ) => invalid(e.to_string(), Some("pop")),
        C::Strategy(g) | C::Stop(g) => ga_error(g),
        C::Generations { .. } => invalid(e.to_string(), Some("generations")),
        C::Randomize(_) => invalid(e.to_string(), Some("randomize")),
        C::LegsBox(_) => invalid(e.to_string(), Some("search_box.legs")),
        C::Descriptors(_) => invalid(e.to_string(), Some("descriptors")),
        C::Checkpoint(_) | C::CheckpointJson(_) => {
            raise(Kind::Checkpoint, format!("checkpoint error: {e}"), &[])
        }
    }
}

/// A gait error as `InvalidParameterError` (naming the field) or `DivergedError` (with `step`).
pub fn gait_error(e: &GaitError) -> PyErr {
    match e {
        GaitError::Diverged { step } => Python::attach(|py| {
            let attrs: Vec<(&str, Py<PyAny>)> = step
                .into_py_any(py)
                .ok()
                .map(|s| ("step", s))
                .into_iter()
                .collect();
            raise(Kind::Diverged, e.to_string(), &attrs)
        }),
        _ => invalid(e.to_string(), gait_field(e).as_deref()),
    }
}

/// A gait file error: `GaitFileError` with `line`/`column` (and `path`, prefixed to the
/// message, when it came from a file) for syntax and shape errors, else as [`gait_error`].
pub fn file_error(e: &FileError, path: Option<&str>) -> PyErr {
    match e {
        FileError::Json { line, column, .. } => Python::attach(|py| {
            let message = match path {
                Some(p) => format!("{p}: {e}"),
                None => e.to_string(),
            };
            let mut attrs: Vec<(&str, Py<PyAny>)> = Vec::new();
            for (k, v) in [("line", *line), ("column", *column)] {
                attrs.extend(v.into_py_any(py).ok().map(|v| (k, v)));
            }
            attrs.extend(
                path.and_then(|p| p.into_py_any(py).ok())
                    .map(|p| ("path", p)),
            );
            raise(Kind::GaitFile, message, &attrs)
        }),
        FileError::Invalid(g) => gait_error(g),
    }
}

/// A `ga` error: configuration errors are `InvalidParameterError`, checkpoint errors
/// `CheckpointError`, protocol misuse and thread pools `OptimizerStateError`. A gene is
/// named as the CLI names it, by its field (`gait::describe_ga_error`,
/// `gait::ga_error_field`: `search_box.hip.tau_m`, not `gene 3`).
pub fn ga_error(e: &ga::GaError) -> PyErr {
    use ga::GaError as E;
    let message = gait::describe_ga_error(e);
    match e {
        E::Checkpoint(_) => raise(Kind::Checkpoint, message, &[]),
        E::NothingAsked | E::ThreadPool { .. } => raise(Kind::State, message, &[]),
        E::InvalidParameter { name, .. } => invalid(message, Some(name)),
        _ => invalid(message, gait::ga_error_field(e).as_deref()),
    }
}

/// An I/O error on `path` as `GaitIOError(errno, strerror, path)`.
pub fn io_error(e: &std::io::Error, path: &str) -> PyErr {
    Python::attach(|py| {
        let errno = e.raw_os_error().unwrap_or(0);
        // Python's own strerror, without Rust's " (os error N)" suffix.
        let full = e.to_string();
        let strerror = match full.rfind(" (os error ") {
            Some(i) => full[..i].to_string(),
            None => full,
        };
        let build = || -> PyResult<PyErr> {
            let value = class(py, Kind::Io).call1((errno, strerror, path))?;
            Ok(PyErr::from_value(value))
        };
        build().unwrap_or_else(|e| e)
    })
}
