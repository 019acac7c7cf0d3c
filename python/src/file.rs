//! The gait file (JSON) through `gait::file`, so the format is exactly the CLI's: `Gait`,
//! `load_gait` and `save_gait`.

use std::path::PathBuf;

use gait::file::{GaitFile, Provenance};
use pyo3::prelude::*;
use pyo3::types::PyAny;

use crate::errors::{file_error, invalid, io_error};
use crate::model::{PyCosts, PyGenome, PySettings, settings_or_default};
use crate::trace::PyTrace;

/// A gait: a genome, the settings it runs with (the robot's included), and optionally its
/// recorded costs and provenance (seed, generations, cost, ...), as in a gait file.
#[pyclass(name = "Gait", module = "cpgwalk._cpgwalk", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyGait {
    /// The file's contents.
    pub inner: GaitFile,
}

/// The provenance from a mapping, checked by the gait file's own rules (unknown keys and
/// wrong types are errors).
fn provenance_from(py: Python<'_>, m: &Bound<'_, PyAny>) -> PyResult<Provenance> {
    let text: String = py
        .import("json")?
        .call_method1("dumps", (m,))
        .map_err(|e| invalid(format!("provenance is not JSON-serialisable: {e}"), None))?
        .extract()?;
    serde_json::from_str(&text).map_err(|e| {
        let full = e.to_string();
        let message = full
            .rfind(" at line ")
            .map_or(full.as_str(), |i| &full[..i]);
        invalid(format!("provenance: {message}"), Some("provenance"))
    })
}

impl PyGait {
    /// Reads and validates a gait file.
    pub fn load(path: &std::path::Path) -> PyResult<Self> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| io_error(&e, &shown))?;
        let inner = GaitFile::from_json(&text).map_err(|e| file_error(&e, Some(&shown)))?;
        Ok(Self { inner })
    }

    /// Writes the gait file.
    pub fn write(&self, path: &std::path::Path) -> PyResult<()> {
        let shown = path.display().to_string();
        std::fs::write(path, self.inner.to_json()).map_err(|e| io_error(&e, &shown))
    }
}

#[pymethods]
impl PyGait {
    /// A gait from its parts (`provenance` is a mapping with the gait file's provenance keys:
    /// `cpgwalk_version`, `seed`, `generations`, `evaluations`, `cost`, `constraints`,
    /// `strategy`, `command`, `created_unix`).
    #[new]
    #[pyo3(signature = (genome, settings = None, costs = None, provenance = None))]
    fn new(
        py: Python<'_>,
        genome: &Bound<'_, PyAny>,
        settings: Option<PyRef<'_, PySettings>>,
        costs: Option<PyRef<'_, PyCosts>>,
        provenance: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let genome = crate::trace::genome_arg(genome)?;
        let mut inner = GaitFile::new(genome, settings_or_default(settings.as_deref()));
        inner.costs = costs.as_deref().map(Into::into);
        inner.provenance = provenance.map(|p| provenance_from(py, p)).transpose()?;
        Ok(Self { inner })
    }

    /// Parses and validates a gait file's text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let inner = GaitFile::from_json(text).map_err(|e| file_error(&e, None))?;
        Ok(Self { inner })
    }

    /// The gait file's text (pretty JSON, shortest round-trip floats, trailing newline).
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// Writes the gait file to `path`.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.write(&path)
    }

    /// Simulates the gait with its settings.
    fn simulate(&self, py: Python<'_>) -> PyResult<PyTrace> {
        let genome = PyGenome {
            inner: self.inner.genome,
        }
        .into_pyobject(py)?;
        let settings = PySettings {
            inner: self.inner.settings,
        }
        .into_pyobject(py)?;
        crate::trace::simulate(py, genome.as_any(), Some(settings.borrow()), None)
    }

    /// The genome.
    #[getter]
    fn genome(&self) -> PyGenome {
        PyGenome {
            inner: self.inner.genome,
        }
    }

    /// The settings.
    #[getter]
    fn settings(&self) -> PySettings {
        PySettings {
            inner: self.inner.settings,
        }
    }

    /// The costs recorded in the file, if any.
    #[getter]
    fn costs(&self) -> Option<PyCosts> {
        self.inner.costs.map(Into::into)
    }

    /// The provenance recorded in the file, if any, as a dict.
    #[getter]
    fn provenance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(p) = &self.inner.provenance else {
            return Ok(None);
        };
        let text = serde_json::to_string(p).map_err(|e| invalid(e.to_string(), None))?;
        Ok(Some(py.import("json")?.call_method1("loads", (text,))?))
    }

    fn __repr__(&self) -> String {
        let costs = self
            .inner
            .costs
            .map_or_else(String::new, |c| format!(", j1={:?}", c.j1));
        format!("Gait(genome={:?}{costs})", self.inner.genome.to_array())
    }
}

/// Reads a gait file (the CLI's JSON format). Raises `GaitIOError` (an `OSError`) if it
/// cannot be read, `GaitFileError` (a `ValueError`, with `line` and `column`) if it is not a
/// gait file, `InvalidParameterError` naming the field if a value cannot be simulated.
#[pyfunction]
pub fn load_gait(path: PathBuf) -> PyResult<PyGait> {
    PyGait::load(&path)
}

/// Writes a gait file (the CLI's JSON format) with `genome`, `settings` (default: the
/// spec's) and optionally `costs` and `provenance`.
#[pyfunction]
#[pyo3(signature = (path, genome, settings = None, costs = None, provenance = None))]
pub fn save_gait(
    py: Python<'_>,
    path: PathBuf,
    genome: &Bound<'_, PyAny>,
    settings: Option<PyRef<'_, PySettings>>,
    costs: Option<PyRef<'_, PyCosts>>,
    provenance: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    PyGait::new(py, genome, settings, costs, provenance)?.write(&path)
}
