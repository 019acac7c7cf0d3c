//! `Genome`, `Settings`, `Costs` and `Metrics`: thin, immutable wrappers of the `gait` types.

use gait::{
    Costs, CpgKind, GENE_NAMES, GaitMetrics, Genome, JointGenes, LegGeometry, Model, Settings,
    Simulator, cpg_gene_names,
};
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping, PyTuple};

use crate::errors::{gait_error, invalid};
use crate::robot::PyRobot;

/// The six gene names of one joint of the Rowat-Selverston genome, in genome order.
pub const JOINT_GENES: [&str; 6] = CpgKind::RowatSelverston.gene_names();

/// The kind of CPG a Python argument names (`"rowat-selverston"`, `"matsuoka"`, `"hopf"`).
pub fn cpg_kind(name: &str) -> PyResult<CpgKind> {
    name.parse().map_err(|_| {
        invalid(
            format!(
                "cpg = {name:?} is not a kind of CPG; the kinds are {:?}",
                CpgKind::NAMES
            ),
            Some("genome.cpg"),
        )
    })
}

/// Checks that the simulator can run `genome` (every gene finite, `A_f`, `tau_s`, `tau_m` > 0;
/// the genes between two legs, if any, within their ranges).
pub fn check_genome(genome: &Genome) -> PyResult<()> {
    let sim = Simulator::new(Settings::default()).map_err(|e| gait_error(&e))?;
    sim.cpg(genome).map_err(|e| gait_error(&e))?;
    if !genome.legs.is_none() {
        // The simulator's own check, on a robot that reads both genes.
        let settings = Settings {
            robot: robot_reading_every_leg_gene()?,
            ..Settings::default()
        };
        let sim = Simulator::new(settings).map_err(|e| gait_error(&e))?;
        sim.robot_cpgs(genome).map_err(|e| gait_error(&e))?;
    }
    Ok(())
}

/// A two-leg robot whose controller evolves the phase and couples the legs: the one that
/// reads both genes of `gait::InterLeg`.
fn robot_reading_every_leg_gene() -> PyResult<gait::Robot> {
    let name =
        |n: &str| gait::Name::new(n).ok_or_else(|| invalid(format!("{n:?} is not a name"), None));
    let mount = |n: &str, hip_x: f64| -> PyResult<gait::Mount> {
        Ok(gait::Mount {
            name: name(n)?,
            hip_x,
        })
    };
    let controller = gait::Controller {
        phase: gait::Phase::Evolved,
        coupling: gait::Coupling::Synaptic,
    };
    let legs = [mount("front", 0.06)?, mount("rear", -0.06)?];
    gait::Robot::new(name("two-legs")?, &legs, controller).map_err(|e| gait_error(&e.into()))
}

/// The genes between two legs from `Genome(legs={"phase": .., "coupling": ..})`, each
/// optional (0 if left out).
fn legs_from_mapping(m: &Bound<'_, PyAny>) -> PyResult<gait::InterLeg> {
    let m = m.cast::<PyMapping>().map_err(|_| {
        invalid(
            "genome.legs must be a mapping {\"phase\": .., \"coupling\": ..}",
            Some("genome.legs"),
        )
    })?;
    let mut legs = gait::InterLeg::NONE;
    for key in m.keys()?.iter() {
        let key: String = key.extract()?;
        let field = format!("genome.legs.{key}");
        let slot = match key.as_str() {
            "phase" => &mut legs.phase,
            "coupling" => &mut legs.coupling,
            _ => {
                return Err(invalid(
                    format!("{field} is not a gene between the legs; they are phase and coupling"),
                    Some(&field),
                ));
            }
        };
        let value = m.get_item(&key)?;
        *slot = value
            .extract::<f64>()
            .map_err(|_| invalid(format!("{field} = {value} is not a number"), Some(&field)))?;
    }
    Ok(legs)
}

fn legs_dict<'py>(py: Python<'py>, legs: &gait::InterLeg) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("phase", legs.phase)?;
    d.set_item("coupling", legs.coupling)?;
    Ok(d)
}

/// Reads a flat array of genes of a kind, checking its shape is `(12,)`.
pub fn genes_from_array(
    genes: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    cpg: CpgKind,
) -> PyResult<Genome> {
    let shape = genes.shape();
    let values: Vec<f64> = genes.as_array().iter().copied().collect();
    match (shape, <[f64; 12]>::try_from(values.as_slice())) {
        ([12], Ok(g)) => Ok(Genome::of_kind(cpg, g)),
        _ => Err(invalid(
            format!("a genome array must have shape (12,), got {shape:?}"),
            None,
        )),
    }
}

/// The genes of one joint from a mapping `{"A": .., "A_f": .., ...}` with all six names.
/// The feedback of `Genome(feedback=...)`: `{"hip": {law: gain}, "knee": {...}, "reset": x}`,
/// every part optional (a missing gain is 0, no `reset` none), validated.
fn feedback_from_mapping(m: &Bound<'_, PyAny>) -> PyResult<gait::Feedback> {
    let m = m.cast::<PyMapping>().map_err(|_| {
        invalid(
            "genome.feedback must be a mapping {\"hip\": {...}, \"knee\": {...}, \"reset\": ...}",
            Some("genome.feedback"),
        )
    })?;
    let mut f = gait::Feedback::NONE;
    for key in m.keys()?.iter() {
        let key: String = key.extract()?;
        let value = m.get_item(&key)?;
        let field = format!("genome.feedback.{key}");
        match key.as_str() {
            "reset" => {
                if !value.is_none() {
                    f.reset = Some(value.extract::<f64>().map_err(|_| {
                        invalid(format!("{field} = {value} is not a number"), Some(&field))
                    })?);
                }
            }
            "hip" | "knee" => {
                let joint: gait::Joint = key.parse().map_err(|_| invalid(&field, Some(&field)))?;
                let gains = value.cast::<PyMapping>().map_err(|_| {
                    invalid(format!("{field} must be a mapping of gains"), Some(&field))
                })?;
                let mut g = [0.0; cpg::LAW_NAMES.len()];
                for law in gains.keys()?.iter() {
                    let law: String = law.extract()?;
                    let i = cpg::LAW_NAMES
                        .iter()
                        .position(|n| *n == law)
                        .ok_or_else(|| {
                            invalid(
                                format!(
                                    "{field}.{law} is not a feedback law; the laws are {:?}",
                                    cpg::LAW_NAMES
                                ),
                                Some(&format!("{field}.{law}")),
                            )
                        })?;
                    let v = gains.get_item(&law)?;
                    g[i] = v.extract::<f64>().map_err(|_| {
                        invalid(format!("{field}.{law} = {v} is not a number"), Some(&field))
                    })?;
                }
                f.joints[joint] = gait::JointFeedback::from_array(g);
            }
            _ => {
                return Err(invalid(
                    format!("{field} is not part of the feedback (hip, knee, reset)"),
                    Some(&field),
                ));
            }
        }
    }
    Ok(f)
}

fn joint_from_mapping(joint: &str, m: &Bound<'_, PyAny>, cpg: CpgKind) -> PyResult<JointGenes> {
    let names = cpg.gene_names();
    let m = m.cast::<PyMapping>().map_err(|_| {
        invalid(
            format!("genome.{joint} must be a mapping of the genes {names:?}"),
            Some(&format!("genome.{joint}")),
        )
    })?;
    for key in m.keys()?.iter() {
        let key: String = key.extract()?;
        if !names.contains(&key.as_str()) {
            return Err(invalid(
                format!(
                    "genome.{joint}.{key} is not a gene of a {cpg} CPG; its genes are {names:?}"
                ),
                Some(&format!("genome.{joint}.{key}")),
            ));
        }
    }
    let mut g = [0.0; 6];
    for (slot, name) in g.iter_mut().zip(names) {
        let field = format!("genome.{joint}.{name}");
        let value = m.get_item(name).map_err(|_| {
            invalid(
                format!("{field} is missing; give all six genes {names:?}"),
                Some(&field),
            )
        })?;
        *slot = value
            .extract::<f64>()
            .map_err(|_| invalid(format!("{field} = {value} is not a number"), Some(&field)))?;
    }
    Ok(JointGenes::from_array(g))
}

fn joint_dict<'py>(py: Python<'py>, g: &JointGenes, cpg: CpgKind) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in cpg.gene_names().iter().zip(g.to_array()) {
        d.set_item(name, value)?;
    }
    Ok(d)
}

fn joint_repr(g: &JointGenes, cpg: CpgKind) -> String {
    let parts: Vec<String> = cpg
        .gene_names()
        .iter()
        .zip(g.to_array())
        .map(|(n, v)| format!("{n}={v:?}"))
        .collect();
    format!("dict({})", parts.join(", "))
}

/// The 12 CPG parameters (six genes for the hip and six for the knee) of a kind of CPG, the
/// CPGs' sensory feedback, and the genes between a two-leg robot's legs.
#[pyclass(name = "Genome", module = "cpgwalk._cpgwalk", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyGenome {
    /// The genome.
    pub inner: Genome,
}

#[pymethods]
impl PyGenome {
    /// A genome from the genes of each joint, by name:
    /// `Genome(hip=dict(A=.., A_f=.., tau_s=.., tau_m=.., sigma_f=.., sigma_s=..), knee=...)`;
    /// with `cpg="matsuoka"` or `"hopf"`, that kind's genes (`CPG_GENE_NAMES`). `legs` are
    /// the genes between a two-leg robot's legs, `{"phase": .., "coupling": ..}` (each
    /// optional, 0 if left out; a one-leg robot ignores them): the second leg's pulse phase
    /// in `[0, 1)` and the synaptic weight between the legs' neurons.
    #[new]
    #[pyo3(signature = (hip, knee, feedback=None, cpg="rowat-selverston", legs=None))]
    fn new(
        hip: &Bound<'_, PyAny>,
        knee: &Bound<'_, PyAny>,
        feedback: Option<&Bound<'_, PyAny>>,
        cpg: &str,
        legs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let cpg = cpg_kind(cpg)?;
        let inner = Genome {
            cpg,
            hip: joint_from_mapping("hip", hip, cpg)?,
            knee: joint_from_mapping("knee", knee, cpg)?,
            feedback: match feedback {
                Some(f) if !f.is_none() => feedback_from_mapping(f)?,
                _ => gait::Feedback::NONE,
            },
            legs: match legs {
                Some(l) if !l.is_none() => legs_from_mapping(l)?,
                _ => gait::InterLeg::NONE,
            },
        };
        check_genome(&inner)?;
        Ok(Self { inner })
    }

    /// A copy with the genes between the legs changed (`None`: keep the current value).
    #[pyo3(signature = (phase=None, coupling=None))]
    fn with_legs(&self, phase: Option<f64>, coupling: Option<f64>) -> PyResult<Self> {
        let mut inner = self.inner;
        inner.legs.phase = phase.unwrap_or(inner.legs.phase);
        inner.legs.coupling = coupling.unwrap_or(inner.legs.coupling);
        check_genome(&inner)?;
        Ok(Self { inner })
    }

    /// The fixed example genome of the docs and golden tests (`gait::Genome::EXAMPLE`).
    #[staticmethod]
    fn example() -> Self {
        Self {
            inner: Genome::EXAMPLE,
        }
    }

    /// A genome from a run's genes, named by `names` in their order (an `Evaluator`'s
    /// `gene_names`, or the genes of a `pareto.csv` header): the 12 genes of a kind of CPG,
    /// then any feedback and two-leg genes.
    #[staticmethod]
    fn from_genes(genes: Vec<f64>, names: Vec<String>) -> PyResult<Self> {
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let layout = gait::GeneLayout::from_names(&refs).ok_or_else(|| {
            invalid(
                format!(
                    "{:?} are not the genes of a run: the 12 of a kind of CPG (GENE_NAMES, \
                     CPG_GENE_NAMES), then feedback and two-leg genes in their order",
                    names.join(",")
                ),
                Some("names"),
            )
        })?;
        let inner = Genome::from_genes(&genes, &layout).ok_or_else(|| {
            invalid(
                format!("{} genes for {} names", genes.len(), layout.len()),
                Some("genes"),
            )
        })?;
        check_genome(&inner)?;
        Ok(Self { inner })
    }

    /// A genome from 12 genes in genome order (`GENE_NAMES`, or `CPG_GENE_NAMES[cpg]`).
    #[staticmethod]
    #[pyo3(signature = (genes, cpg="rowat-selverston"))]
    fn from_array(genes: PyArrayLikeDyn<'_, f64, AllowTypeChange>, cpg: &str) -> PyResult<Self> {
        let inner = genes_from_array(&genes, cpg_kind(cpg)?)?;
        check_genome(&inner)?;
        Ok(Self { inner })
    }

    /// The 12 genes in genome order (`GENE_NAMES`).
    fn to_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.to_array())
    }

    /// The kind of CPG (`"rowat-selverston"`, `"matsuoka"` or `"hopf"`).
    #[getter]
    fn cpg(&self) -> &'static str {
        self.inner.cpg.name()
    }

    /// The hip genes by name.
    #[getter]
    fn hip<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        joint_dict(py, &self.inner.hip, self.inner.cpg)
    }

    /// The knee genes by name.
    #[getter]
    fn knee<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        joint_dict(py, &self.inner.knee, self.inner.cpg)
    }

    /// The sensory feedback's gains, `{"hip": {law: gain}, "knee": {...}, "reset": phase or
    /// None}` with every law of `cpg::LAW_NAMES` (`gate`, `load`, `slow`, `stretch`, `speed`),
    /// as in gait files; `None` for an open-loop genome.
    #[getter]
    fn feedback<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let f = &self.inner.feedback;
        if f.is_none() {
            return Ok(None);
        }
        let d = PyDict::new(py);
        for (joint, gains) in f.joints.iter() {
            let g = PyDict::new(py);
            for (law, value) in cpg::LAW_NAMES.iter().zip(gains.to_array()) {
                g.set_item(law, value)?;
            }
            d.set_item(joint.name(), g)?;
        }
        d.set_item("reset", f.reset)?;
        Ok(Some(d))
    }

    /// The genes between a two-leg robot's legs, `{"phase": .., "coupling": ..}` (both 0 for
    /// a one-leg genome), as `legs` in gait files.
    #[getter]
    fn legs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        legs_dict(py, &self.inner.legs)
    }

    /// `{"hip": {...}, "knee": {...}}` (and `"cpg"` for a kind other than Rowat-Selverston,
    /// `"feedback"` when there is any, `"legs"` unless both of its genes are 0), the gait
    /// file's shape.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if self.inner.cpg != CpgKind::RowatSelverston {
            d.set_item("cpg", self.inner.cpg.name())?;
        }
        d.set_item("hip", self.hip(py)?)?;
        d.set_item("knee", self.knee(py)?)?;
        if let Some(f) = self.feedback(py)? {
            d.set_item("feedback", f)?;
        }
        if !self.inner.legs.is_none() {
            d.set_item("legs", self.legs(py)?)?;
        }
        Ok(d)
    }

    /// One gene by its full name (`"hip.tau_m"`, or `"legs.phase"`, `"legs.coupling"`).
    fn __getitem__(&self, name: &str) -> PyResult<f64> {
        let names = cpg_gene_names(self.inner.cpg);
        match (names.iter().position(|n| *n == name), name) {
            (Some(i), _) => Ok(self.inner.to_array()[i]),
            (None, "legs.phase") => Ok(self.inner.legs.phase),
            (None, "legs.coupling") => Ok(self.inner.legs.coupling),
            (None, _) => Err(PyKeyError::new_err(format!(
                "{name:?} is not a gene name of a {} genome; the names are {names:?} and {:?}",
                self.inner.cpg,
                gait::LEG_GENE_NAMES
            ))),
        }
    }

    fn __len__(&self) -> usize {
        GENE_NAMES.len()
    }

    fn __repr__(&self) -> String {
        let f = &self.inner.feedback;
        let feedback = if f.is_none() {
            String::new()
        } else {
            format!(", feedback={f:?}")
        };
        let cpg = if self.inner.cpg == CpgKind::RowatSelverston {
            String::new()
        } else {
            format!(", cpg={:?}", self.inner.cpg.name())
        };
        let l = &self.inner.legs;
        let legs = if l.is_none() {
            String::new()
        } else {
            format!(
                ", legs=dict(phase={:?}, coupling={:?})",
                l.phase, l.coupling
            )
        };
        format!(
            "Genome(hip={}, knee={}{feedback}{cpg}{legs})",
            joint_repr(&self.inner.hip, self.inner.cpg),
            joint_repr(&self.inner.knee, self.inner.cpg)
        )
    }

    /// Pickles as `Genome(hip, knee, feedback, cpg, legs)`: every gene, the feedback's and
    /// the legs' included.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let class = py.get_type::<Self>().into_any();
        let args = PyTuple::new(
            py,
            [
                self.hip(py)?.into_any(),
                self.knee(py)?.into_any(),
                self.feedback(py)?.into_pyobject(py)?.into_any(),
                self.inner.cpg.name().into_pyobject(py)?.into_any(),
                self.legs(py)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [class, args.into_any()])
    }
}

/// The simulation settings, with the spec's defaults (10 s at 1 ms, pulses every 1 s lasting
/// 0.1 s, `L1 = L2 = 0.10 m`, `h = 0.18 m`, `w_E = 1`, the one-leg robot).
#[pyclass(name = "Settings", module = "cpgwalk._cpgwalk", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct PySettings {
    /// The settings (validated).
    pub inner: Settings,
}

impl PySettings {
    /// Validated settings.
    pub fn checked(inner: Settings) -> PyResult<Self> {
        Simulator::new(inner).map_err(|e| gait_error(&e))?;
        Ok(Self { inner })
    }
}

/// The settings argument of a function: the given ones or the defaults.
pub fn settings_or_default(settings: Option<&PySettings>) -> Settings {
    settings.map_or_else(Settings::default, |s| s.inner)
}

/// Puts `robot` on `settings`: its legs and controller, and its geometry (if it has one) as
/// the leg geometry.
fn put_robot(settings: &mut Settings, robot: &PyRobot) {
    settings.robot = robot.robot;
    if let Some(g) = robot.geometry {
        settings.leg = g;
    }
}

/// The settings and robot arguments of a function (`simulate`, `Evaluator`, `Optimizer`):
/// the settings given (or the defaults) with `robot` on them as `Settings.replace(robot=...)`
/// puts it (its geometry, if it has one, becomes the leg geometry), validated.
pub fn settings_with_robot(
    settings: Option<&PySettings>,
    robot: Option<&PyRobot>,
) -> PyResult<Settings> {
    let mut s = settings_or_default(settings);
    match robot {
        Some(r) => {
            put_robot(&mut s, r);
            Ok(PySettings::checked(s)?.inner)
        }
        None => Ok(s),
    }
}

#[pymethods]
impl PySettings {
    /// Settings; every field is checked (the error names the first invalid one).
    ///
    /// `robot` (a `Robot`, default the one-leg robot) is what is simulated, on either model
    /// (a two-leg robot not on the dynamic model's one-sided rail). The leg lengths come, in this order of precedence,
    /// from `l1`, `l2`, `hip_height` when given, else the robot's geometry (its file's
    /// `[geometry]`) when it has one, else the bench (`bench_toml`), else the spec's.
    #[new]
    #[pyo3(signature = (
        duration = 10.0, dt = 0.001, pulse_period = 1.0, pulse_width = 0.1,
        l1 = None, l2 = None, hip_height = None, energy_weight = 1.0,
        model = "kinematic", bench_toml = None, robot = None,
    ))]
    #[allow(
        clippy::too_many_arguments,
        reason = "keyword arguments of a Python class"
    )]
    fn new(
        duration: f64,
        dt: f64,
        pulse_period: f64,
        pulse_width: f64,
        l1: Option<f64>,
        l2: Option<f64>,
        hip_height: Option<f64>,
        energy_weight: f64,
        model: &str,
        bench_toml: Option<&str>,
        robot: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<Self> {
        let model: Model = model.parse().map_err(|e: gait::UnknownModel| {
            invalid(format!("model = {model:?}: {e}"), Some("settings.model"))
        })?;
        let mut s = Settings {
            model,
            duration,
            dt,
            pulse_period,
            pulse_width,
            energy_weight,
            ..Settings::default()
        };
        if let Some(text) = bench_toml {
            if model != Model::Dynamic {
                return Err(invalid(
                    "bench_toml describes the dynamic model's bench; pass model=\"dynamic\" too"
                        .to_string(),
                    Some("settings.bench"),
                ));
            }
            s = s.with_bench(crate::dynamics::bench(Some(text))?);
        }
        if let Some(r) = &robot {
            put_robot(&mut s, r);
        }
        // Lengths not given come from the robot, the bench or the spec's defaults.
        let leg = s.leg;
        s.leg = LegGeometry {
            l1: l1.unwrap_or(leg.l1),
            l2: l2.unwrap_or(leg.l2),
            hip_height: hip_height.unwrap_or(leg.hip_height),
        };
        Self::checked(s)
    }

    /// The leg model: `"kinematic"` (the paper's) or `"dynamic"` (the kinetic model).
    #[getter]
    fn model(&self) -> &'static str {
        self.inner.model.name()
    }

    /// The robot simulated: its legs and controller (`Robot()`, the one leg, by default). Its
    /// `geometry` is `None`: the settings' `l1`, `l2` and `hip_height` are every leg's.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot::without_geometry(self.inner.robot)
    }

    /// The dynamic model's bench as a TOML bench file (the nominal bench unless one was
    /// given); `None` with the kinematic model.
    #[getter]
    fn bench_toml(&self) -> Option<String> {
        (self.inner.model == Model::Dynamic).then(|| self.inner.bench().to_toml())
    }

    /// Simulated time (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }
    /// Integration step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }
    /// Pulse period `T_pulse` (s).
    #[getter]
    fn pulse_period(&self) -> f64 {
        self.inner.pulse_period
    }
    /// Pulse width `w_pulse` (s).
    #[getter]
    fn pulse_width(&self) -> f64 {
        self.inner.pulse_width
    }
    /// Thigh length `L1` (m).
    #[getter]
    fn l1(&self) -> f64 {
        self.inner.leg.l1
    }
    /// Shank length `L2` (m).
    #[getter]
    fn l2(&self) -> f64 {
        self.inner.leg.l2
    }
    /// Hip height `h` (m).
    #[getter]
    fn hip_height(&self) -> f64 {
        self.inner.leg.hip_height
    }
    /// The energy weight `w_E` of J2.
    #[getter]
    fn energy_weight(&self) -> f64 {
        self.inner.energy_weight
    }
    /// The number of steps `N` (a trace has `N + 1` samples).
    #[getter]
    fn steps(&self) -> PyResult<u64> {
        self.inner.validate().map_err(|e| gait_error(&e))
    }

    /// A copy with some fields changed (the constructor's keywords but `bench_toml`).
    /// `robot=` puts a `Robot` on; its geometry, if it has one, replaces the leg lengths
    /// unless `l1`, `l2` or `hip_height` are given too.
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut s = self.inner;
        if let Some(changes) = changes {
            // The robot first, so that lengths given beside it win over its geometry.
            if let Some(r) = changes.get_item("robot")? {
                let robot = r.extract::<PyRef<'_, PyRobot>>().map_err(|_| {
                    invalid(
                        format!("settings.robot = {r} is not a cpgwalk.Robot"),
                        Some("settings.robot"),
                    )
                })?;
                put_robot(&mut s, &robot);
            }
            for (k, v) in changes.iter() {
                let key: String = k.extract()?;
                if key == "robot" {
                    continue;
                }
                if key == "model" {
                    let name: String = v.extract()?;
                    s.model = name.parse().map_err(|e: gait::UnknownModel| {
                        invalid(format!("model = {name:?}: {e}"), Some("settings.model"))
                    })?;
                    continue;
                }
                let value: f64 = v.extract().map_err(|_| {
                    invalid(
                        format!("settings.{key} = {v} is not a number"),
                        Some(&format!("settings.{key}")),
                    )
                })?;
                let slot = match key.as_str() {
                    "duration" => &mut s.duration,
                    "dt" => &mut s.dt,
                    "pulse_period" => &mut s.pulse_period,
                    "pulse_width" => &mut s.pulse_width,
                    "l1" => &mut s.leg.l1,
                    "l2" => &mut s.leg.l2,
                    "hip_height" => &mut s.leg.hip_height,
                    "energy_weight" => &mut s.energy_weight,
                    _ => {
                        return Err(invalid(
                            format!("{key:?} is not a setting"),
                            Some(&format!("settings.{key}")),
                        ));
                    }
                };
                *slot = value;
            }
        }
        Self::checked(s)
    }

    /// The gait file's shape: `{"duration": .., "dt": .., ..., "leg": {"l1": .., ...}}`, with
    /// `"robot"` (`{"name": .., "legs": [{"name": .., "hip_x": ..}], "controller": {...}}`)
    /// for a two-leg robot.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        let d = PyDict::new(py);
        d.set_item("duration", s.duration)?;
        d.set_item("dt", s.dt)?;
        d.set_item("pulse_period", s.pulse_period)?;
        d.set_item("pulse_width", s.pulse_width)?;
        let leg = PyDict::new(py);
        leg.set_item("l1", s.leg.l1)?;
        leg.set_item("l2", s.leg.l2)?;
        leg.set_item("hip_height", s.leg.hip_height)?;
        d.set_item("leg", leg)?;
        d.set_item("energy_weight", s.energy_weight)?;
        d.set_item("model", s.model.name())?;
        if let Some(bench) = &s.bench {
            let json = serde_json::to_string(bench)
                .map_err(|e| invalid(e.to_string(), Some("settings.bench")))?;
            let loads = py.import("json")?.getattr("loads")?;
            d.set_item("bench", loads.call1((json,))?)?;
        }
        if !s.robot.is_one_leg() {
            let json = serde_json::to_string(&s.robot)
                .map_err(|e| invalid(e.to_string(), Some("settings.robot")))?;
            let loads = py.import("json")?.getattr("loads")?;
            d.set_item("robot", loads.call1((json,))?)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        let robot = if s.robot.is_one_leg() {
            String::new()
        } else {
            format!(", robot={}", self.robot().repr())
        };
        format!(
            "Settings(model={:?}, duration={:?}, dt={:?}, pulse_period={:?}, pulse_width={:?}, \
             l1={:?}, l2={:?}, hip_height={:?}, energy_weight={:?}{robot})",
            s.model.name(),
            s.duration,
            s.dt,
            s.pulse_period,
            s.pulse_width,
            s.leg.l1,
            s.leg.l2,
            s.leg.hip_height,
            s.energy_weight
        )
    }

    /// Pickles as `Settings(...)` with every field, the bench's and the robot's included.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = &self.inner;
        let bench = match s.model {
            Model::Dynamic => s.bench.map(|b| b.to_toml()),
            Model::Kinematic => None,
        };
        let robot = (!s.robot.is_one_leg()).then(|| self.robot());
        let args = (
            s.duration,
            s.dt,
            s.pulse_period,
            s.pulse_width,
            s.leg.l1,
            s.leg.l2,
            s.leg.hip_height,
            s.energy_weight,
            s.model.name(),
            bench,
            robot,
        )
            .into_pyobject(py)?;
        PyTuple::new(py, [py.get_type::<Self>().into_any(), args.into_any()])
    }
}

/// The costs of one rollout (over the samples `k = 1..N`).
#[pyclass(name = "Costs", module = "cpgwalk._cpgwalk", frozen, eq, get_all)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyCosts {
    /// `J1 = -sum x_b`.
    pub j1: f64,
    /// `J2 = J1 + w_E * energy`.
    pub j2: f64,
    /// `sum (theta2^2 + theta3^2)`, unweighted.
    pub energy: f64,
    /// `sum (max(0, -theta2) + max(0, -theta3))`: 0 iff feasible.
    pub violation: f64,
    /// `x_b(N) - x_b(0)` (m).
    pub distance: f64,
}

impl From<Costs> for PyCosts {
    fn from(c: Costs) -> Self {
        Self {
            j1: c.j1,
            j2: c.j2,
            energy: c.energy,
            violation: c.violation,
            distance: c.distance,
        }
    }
}

impl From<&PyCosts> for Costs {
    fn from(c: &PyCosts) -> Self {
        Self {
            j1: c.j1,
            j2: c.j2,
            energy: c.energy,
            violation: c.violation,
            distance: c.distance,
        }
    }
}

#[pymethods]
impl PyCosts {
    /// Costs as recorded (e.g. read from a file); `simulate` computes them.
    #[new]
    #[pyo3(signature = (j1, j2, energy, violation, distance))]
    fn new(j1: f64, j2: f64, energy: f64, violation: f64, distance: f64) -> Self {
        Self {
            j1,
            j2,
            energy,
            violation,
            distance,
        }
    }

    /// Whether the constraints `theta2 >= 0`, `theta3 >= 0` held at every sample.
    #[getter]
    fn feasible(&self) -> bool {
        Costs::from(self).feasible()
    }

    /// The costs by name.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("j1", self.j1)?;
        d.set_item("j2", self.j2)?;
        d.set_item("energy", self.energy)?;
        d.set_item("violation", self.violation)?;
        d.set_item("distance", self.distance)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Costs(j1={:?}, j2={:?}, energy={:?}, violation={:?}, distance={:?})",
            self.j1, self.j2, self.energy, self.violation, self.distance
        )
    }
}

/// A two-leg robot's second leg's metrics, and how its steps are timed against the first
/// leg's.
#[pyclass(name = "LegMetrics", module = "cpgwalk._cpgwalk", frozen, get_all)]
#[derive(Debug, Clone)]
pub struct PyLegMetrics {
    /// Its stance phases in which the carriage moved forward by more than 0.1 mm.
    pub steps: u64,
    /// Fraction of samples it is in stance.
    pub duty_factor: f64,
    /// Fraction of samples both feet are on the ground.
    pub double_support: f64,
    /// The phase lag of its touchdowns after the first leg's, as a fraction of the first
    /// leg's stride, in `[0, 1)` (the circular mean over the strides; 0.5 alternates, 0 is
    /// in step); `None` if no touchdown of it falls within a stride of the first leg.
    pub phase_lag: Option<f64>,
    /// How consistent the lag is (the mean phase vector's length): 1 for the same lag at
    /// every stride, near 0 for lags all round the cycle.
    pub phase_locking: f64,
}

impl From<gait::LegMetrics> for PyLegMetrics {
    fn from(m: gait::LegMetrics) -> Self {
        Self {
            steps: m.steps,
            duty_factor: m.duty_factor,
            double_support: m.double_support,
            phase_lag: m.phase_lag,
            phase_locking: m.phase_locking,
        }
    }
}

#[pymethods]
impl PyLegMetrics {
    /// The metrics by name.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("steps", self.steps)?;
        d.set_item("duty_factor", self.duty_factor)?;
        d.set_item("double_support", self.double_support)?;
        d.set_item("phase_lag", self.phase_lag)?;
        d.set_item("phase_locking", self.phase_locking)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "LegMetrics(steps={}, duty_factor={:?}, double_support={:?}, phase_lag={}, \
             phase_locking={:?})",
            self.steps,
            self.duty_factor,
            self.double_support,
            self.phase_lag
                .map_or_else(|| "None".to_string(), |l| format!("{l:?}")),
            self.phase_locking
        )
    }
}

/// Gait metrics of a rollout: steps, step length, duty factor, stride frequency, angle
/// ranges (of the first leg, for a two-leg robot), and the second leg's `LegMetrics`.
#[pyclass(name = "Metrics", module = "cpgwalk._cpgwalk", frozen, get_all)]
#[derive(Debug, Clone)]
pub struct PyMetrics {
    /// Samples seen.
    pub samples: u64,
    /// Simulated time from the first to the last sample (s).
    pub duration: f64,
    /// Distance travelled (m).
    pub distance: f64,
    /// Stance phases that moved the body forward by more than 0.1 mm.
    pub steps: u64,
    /// Mean forward travel per step (m).
    pub mean_step_length: f64,
    /// Fraction of samples in stance.
    pub duty_factor: f64,
    /// Steps per second (Hz).
    pub stride_frequency: f64,
    /// Smallest and largest `theta2` (rad).
    pub theta2_range: (f64, f64),
    /// Smallest and largest `theta3` (rad).
    pub theta3_range: (f64, f64),
    /// A two-leg robot's second leg (steps, duty factor, double support, phase lag and
    /// locking); `None` for one leg.
    pub second_leg: Option<PyLegMetrics>,
}

impl From<GaitMetrics> for PyMetrics {
    fn from(m: GaitMetrics) -> Self {
        Self {
            samples: m.samples,
            duration: m.duration,
            distance: m.distance,
            steps: m.steps,
            mean_step_length: m.mean_step_length,
            duty_factor: m.duty_factor,
            stride_frequency: m.stride_frequency,
            theta2_range: m.theta2_range,
            theta3_range: m.theta3_range,
            second_leg: m.second_leg.map(Into::into),
        }
    }
}

#[pymethods]
impl PyMetrics {
    /// The metrics by name.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("samples", self.samples)?;
        d.set_item("duration", self.duration)?;
        d.set_item("distance", self.distance)?;
        d.set_item("steps", self.steps)?;
        d.set_item("mean_step_length", self.mean_step_length)?;
        d.set_item("duty_factor", self.duty_factor)?;
        d.set_item("stride_frequency", self.stride_frequency)?;
        d.set_item("theta2_range", self.theta2_range)?;
        d.set_item("theta3_range", self.theta3_range)?;
        let second = self
            .second_leg
            .as_ref()
            .map(|l| l.to_dict(py))
            .transpose()?;
        d.set_item("second_leg", second)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let second = self
            .second_leg
            .as_ref()
            .map_or_else(String::new, |l| format!(", second_leg={}", l.__repr__()));
        format!(
            "Metrics(steps={}, mean_step_length={:?}, duty_factor={:?}, stride_frequency={:?}, \
             distance={:?}{second})",
            self.steps,
            self.mean_step_length,
            self.duty_factor,
            self.stride_frequency,
            self.distance
        )
    }
}
