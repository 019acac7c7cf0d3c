//! `simulate`: one rollout of the gait simulator kept as numpy columns, with its costs and
//! metrics.

use gait::{Genome, MetricsSink, Sample, SampleSink, Settings, Simulator, Trace};
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::errors::gait_error;
use crate::model::{PyCosts, PyGenome, PyMetrics, PySettings, check_genome, genes_from_array};
use crate::robot::PyRobot;

/// The kinematic model's columns of a trace, in the CSV format's order (`gait::columns`).
pub fn columns() -> Vec<&'static str> {
    gait::columns::names(false).collect()
}

/// A two-leg robot's second leg's columns (`leg2.theta2`, ..., `leg2.stance`), after the
/// others.
pub fn second_leg_columns() -> Vec<&'static str> {
    gait::columns::SECOND_LEG_COLUMNS
        .iter()
        .map(|c| c.name)
        .collect()
}

/// The second leg's stance column, a boolean array like `stance`.
const SECOND_STANCE: &str = "leg2.stance";

/// The prefix of the second leg's columns.
const SECOND_PREFIX: &str = "leg2.";

/// The dynamic model's extra columns, after `stance`.
pub fn dynamic_columns() -> Vec<&'static str> {
    gait::columns::DYNAMIC_COLUMNS
        .iter()
        .map(|c| c.name)
        .collect()
}

/// A genome argument: a `Genome`, or 12 genes of the Rowat-Selverston genome in genome order
/// (a genome of another kind is a `Genome(..., cpg=...)`).
pub fn genome_arg(obj: &Bound<'_, PyAny>) -> PyResult<Genome> {
    if let Ok(g) = obj.cast::<PyGenome>() {
        return Ok(g.get().inner);
    }
    let genes: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract()?;
    let genome = genes_from_array(&genes, gait::CpgKind::RowatSelverston)?;
    check_genome(&genome)?;
    Ok(genome)
}

/// Keeps every sample and the metrics.
struct TraceAndMetrics {
    trace: Trace,
    metrics: MetricsSink,
}

impl SampleSink for TraceAndMetrics {
    fn push(&mut self, sample: &Sample) {
        self.trace.push(sample);
        self.metrics.push(sample);
    }
}

/// A read-only numpy copy of a column.
fn column<'py, T: numpy::Element>(py: Python<'py>, v: &[T]) -> PyResult<Py<PyArray1<T>>> {
    let a = PyArray1::from_slice(py, v);
    let kwargs = PyDict::new(py);
    kwargs.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kwargs))?;
    Ok(a.unbind())
}

/// Every sample of a rollout (`k = 0..N`) as read-only numpy arrays, one per CSV column
/// (`t, theta2, theta3, theta2_cmd, theta3_cmd, V2, q2, V3, q3, x_b, x_foot, y_foot, stance`,
/// with the dynamic model `dx_b, dtheta2, dtheta3, f_normal, f_tangential, tau2, tau3`, and
/// for a two-leg robot the second leg's `leg2.theta2, ..., leg2.stance`: the unprefixed
/// columns are then the first leg's, `x_b` the carriage's), with the costs and gait metrics.
#[pyclass(name = "Trace", module = "cpgwalk._cpgwalk", frozen)]
pub struct PyTrace {
    rust: Trace,
    names: Vec<&'static str>,
    float_columns: Vec<Py<PyArray1<f64>>>,
    stance: Py<PyArray1<bool>>,
    /// The second leg's stance as booleans (a two-leg robot's).
    second_stance: Option<Py<PyArray1<bool>>>,
    costs: PyCosts,
    metrics: PyMetrics,
    genome: Genome,
    settings: Settings,
}

impl PyTrace {
    fn float(&self, py: Python<'_>, i: usize) -> Py<PyArray1<f64>> {
        self.float_columns[i].clone_ref(py)
    }
}

#[pymethods]
impl PyTrace {
    /// The column names, in CSV order (the dynamic model's after `stance`, then a second
    /// leg's).
    #[getter]
    fn columns(&self, py: Python<'_>) -> PyResult<Py<PyTuple>> {
        Ok(PyTuple::new(py, &self.names)?.unbind())
    }

    /// The model simulated (`"kinematic"` or `"dynamic"`).
    #[getter]
    fn model(&self) -> &'static str {
        self.settings.model.name()
    }

    /// Time `k dt` (s).
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 0)
    }
    /// Actual hip angle (rad).
    #[getter]
    fn theta2(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 1)
    }
    /// Actual knee angle (rad).
    #[getter]
    fn theta3(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 2)
    }
    /// Commanded hip angle, the hip CPG output `V2` (rad).
    #[getter]
    fn theta2_cmd(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 3)
    }
    /// Commanded knee angle, the knee CPG output `V3` (rad).
    #[getter]
    fn theta3_cmd(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 4)
    }
    /// Hip neuron `V`.
    #[getter(V2)]
    fn v2(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 5)
    }
    /// Hip neuron `q`.
    #[getter]
    fn q2(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 6)
    }
    /// Knee neuron `V`.
    #[getter(V3)]
    fn v3(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 7)
    }
    /// Knee neuron `q`.
    #[getter]
    fn q3(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 8)
    }
    /// Body (hip) position on the rail (m).
    #[getter]
    fn x_b(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 9)
    }
    /// Foot x (m).
    #[getter]
    fn x_foot(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 10)
    }
    /// Foot y (m).
    #[getter]
    fn y_foot(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.float(py, 11)
    }
    /// Whether the foot is on the ground.
    #[getter]
    fn stance(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.stance.clone_ref(py)
    }
    /// Whether the trace has a second leg's columns (`leg2.*`: a two-leg robot's).
    #[getter]
    fn has_two_legs(&self) -> bool {
        self.second_stance.is_some()
    }
    /// A two-leg robot's second leg's columns without their `leg2.` prefix (`theta2`,
    /// `theta3`, `theta2_cmd`, `theta3_cmd`, `V2`, `q2`, `V3`, `q3`, `x_foot`, `y_foot`, and
    /// `stance` as booleans); `None` for one leg.
    #[getter]
    fn second_leg<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        if self.second_stance.is_none() {
            return Ok(None);
        }
        let d = PyDict::new(py);
        for name in &self.names {
            if let Some(short) = name.strip_prefix(SECOND_PREFIX) {
                d.set_item(short, self.__getitem__(py, name)?)?;
            }
        }
        Ok(Some(d))
    }
    /// J1, J2, energy, violation and distance.
    #[getter]
    fn costs(&self) -> PyCosts {
        self.costs.clone()
    }
    /// Steps, step length, duty factor, stride frequency, angle ranges.
    #[getter]
    fn metrics(&self) -> PyMetrics {
        self.metrics.clone()
    }
    /// The genome simulated.
    #[getter]
    fn genome(&self) -> PyGenome {
        PyGenome { inner: self.genome }
    }
    /// The settings simulated with.
    #[getter]
    fn settings(&self) -> PySettings {
        PySettings {
            inner: self.settings,
        }
    }

    /// A column by name (`trace["x_b"]`, `trace["leg2.theta2"]`); the stance columns are
    /// booleans.
    fn __getitem__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        if name == gait::columns::STANCE {
            return Ok(self.stance.clone_ref(py).into_any());
        }
        if let (SECOND_STANCE, Some(s)) = (name, &self.second_stance) {
            return Ok(s.clone_ref(py).into_any());
        }
        let floats = self.names.iter().filter(|c| **c != gait::columns::STANCE);
        match floats.clone().position(|c| *c == name) {
            Some(i) => Ok(self.float(py, i).into_any()),
            None => Err(PyKeyError::new_err(format!(
                "{name:?} is not a column of this trace; its columns are {:?}",
                self.names
            ))),
        }
    }

    /// The number of samples (`N + 1`).
    fn __len__(&self) -> usize {
        self.rust.len()
    }

    /// `{column: array}` for every column.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for name in &self.names {
            d.set_item(name, self.__getitem__(py, name)?)?;
        }
        Ok(d)
    }

    /// The trace in the CLI's CSV format (header, one row per sample, shortest round-trip
    /// floats), as a string.
    fn to_csv(&self) -> PyResult<String> {
        let mut out = Vec::with_capacity(self.rust.len() * 200);
        let err = |e: std::io::Error| crate::errors::invalid(e.to_string(), None);
        gait::csv::write_trace(&mut out, &self.rust).map_err(err)?;
        String::from_utf8(out).map_err(|e| crate::errors::invalid(e.to_string(), None))
    }

    fn __repr__(&self) -> String {
        let legs = if self.second_stance.is_some() {
            ", two legs"
        } else {
            ""
        };
        format!(
            "Trace({} samples{legs}, distance={:?} m, J1={:?})",
            self.rust.len(),
            self.costs.distance,
            self.costs.j1
        )
    }
}

/// Simulates `genome` (a `Genome` or 12 genes) with `settings` (default: the spec's) on
/// `robot` (default: the settings' robot; a `Robot` given here is put on the settings as
/// `settings.replace(robot=robot)` does) and returns every sample, the costs and the
/// metrics. Raises `InvalidParameterError` for a gene the simulator cannot use and
/// `DivergedError` if the state stops being finite.
#[pyfunction]
#[pyo3(signature = (genome, settings = None, *, robot = None))]
pub fn simulate(
    py: Python<'_>,
    genome: &Bound<'_, PyAny>,
    settings: Option<PyRef<'_, PySettings>>,
    robot: Option<PyRef<'_, PyRobot>>,
) -> PyResult<PyTrace> {
    let genome = genome_arg(genome)?;
    let settings = crate::model::settings_with_robot(settings.as_deref(), robot.as_deref())?;
    let sim = Simulator::new(settings).map_err(|e| gait_error(&e))?;
    let (result, sink) = py.detach(move || {
        let mut sink = TraceAndMetrics {
            trace: sim.trace_buffer(),
            metrics: MetricsSink::default(),
        };
        let result = sim.rollout(&genome, &mut sink);
        (result, sink)
    });
    let costs = result.map_err(|e| gait_error(&e))?;
    let t = &sink.trace;
    let float_columns = t
        .float_columns()
        .map(|(_, c)| column(py, c))
        .collect::<PyResult<Vec<_>>>()?;
    let stance = column(py, t.stance())?;
    let second_stance = match t.column(SECOND_STANCE) {
        Some(c) => Some(column(
            py,
            &c.iter().map(|&x| x != 0.0).collect::<Vec<_>>(),
        )?),
        None => None,
    };
    Ok(PyTrace {
        names: gait::columns::names_for(t.is_dynamic(), t.has_two_legs()).collect(),
        float_columns,
        stance,
        second_stance,
        costs: costs.into(),
        metrics: sink.metrics.metrics().into(),
        genome,
        settings,
        rust: sink.trace,
    })
}
