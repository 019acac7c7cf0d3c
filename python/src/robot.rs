//! `Robot`: a robot as data (`gait::Robot`, its legs on the carriage and its controller),
//! from a robot file (`robots/*.toml`, through `gait::RobotFile`) or from keywords, with the
//! file's leg geometry if it gives one.

use std::io::Read;
use std::path::PathBuf;

use gait::{
    Controller, Coupling, Joint, JointAngles, LegGeometry, Mount, Name, Phase, Robot, RobotError,
    RobotFile,
};
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping, PyString, PyTuple};

use crate::errors::{Kind, invalid, io_error, raise};

/// The largest robot file read (bytes), as the CLI's cap on its input files.
pub const MAX_ROBOT_FILE_BYTES: u64 = 16 << 20;

/// The longest robot or leg name, in bytes (`gait`'s `MAX_NAME`, which it does not export).
const MAX_NAME: usize = 24;

/// A robot: its legs on the carriage (each hip at `x_b + hip_x`), how the second leg's CPGs
/// are timed (`phase`) and coupled (`coupling`) to the first's, and optionally the leg
/// geometry its file gives. Both legs of a two-leg robot have the one geometry.
#[pyclass(name = "Robot", module = "cpgwalk._cpgwalk", frozen, eq)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyRobot {
    /// The robot (validated).
    pub robot: Robot,
    /// The robot file's `[geometry]` (`L1`, `L2`, hip height), if it gives one.
    pub geometry: Option<LegGeometry>,
}

impl PyRobot {
    /// The paper's one-leg robot, without a geometry of its own.
    pub const ONE_LEG: Self = Self {
        robot: Robot::ONE_LEG,
        geometry: None,
    };

    /// Parses a robot file's text; `path` (if any) prefixes the messages and is the
    /// `GaitFileError`'s `path`.
    pub fn parse(text: &str, path: Option<&str>) -> PyResult<Self> {
        let file = RobotFile::parse(text).map_err(|e| robot_file_error(&e, path))?;
        Ok(Self {
            robot: file.robot,
            geometry: file.geometry,
        })
    }

    /// The same robot without its geometry (what `Settings.robot` gives back: the settings
    /// hold the geometry).
    pub fn without_geometry(robot: Robot) -> Self {
        Self {
            robot,
            geometry: None,
        }
    }
}

/// The field of a robot file a `RobotError` is about (the robot file's keys).
fn robot_error_field(e: &RobotError) -> String {
    match e {
        RobotError::LegCount(_) | RobotError::DuplicateName(_) => "legs".into(),
        RobotError::HipX { leg, .. } | RobotError::OneLegHip { leg, .. } => {
            format!("legs.{leg}.hip_x")
        }
        RobotError::Phase(_) => "controller.phase".into(),
        RobotError::JointMax { joint, .. } => format!("joint_max.{joint}"),
    }
}

/// An invalid robot as `InvalidParameterError` naming the robot file's key.
pub fn robot_error(e: &RobotError, path: Option<&str>) -> PyErr {
    invalid(prefixed(path, &e.to_string()), Some(&robot_error_field(e)))
}

fn prefixed(path: Option<&str>, message: &str) -> String {
    match path {
        Some(p) => format!("robot file {p}: {message}"),
        None => message.to_string(),
    }
}

/// `line N, column M` of a TOML error message, if it has them.
fn toml_location(message: &str) -> Option<(u64, u64)> {
    let rest = &message[message.find("line ")? + 5..];
    let (line, rest) = rest.split_once(", column ")?;
    let column: String = rest.chars().take_while(char::is_ascii_digit).collect();
    Some((line.trim().parse().ok()?, column.parse().ok()?))
}

/// A robot file error: `GaitFileError` (with `line`, `column` and `path`) for text that is
/// not TOML or not a robot file's keys, else `InvalidParameterError` naming the key
/// (`legs.rear.hip_x`, `controller.phase`, `geometry.l1`, ...).
pub fn robot_file_error(e: &gait::RobotFileError, path: Option<&str>) -> PyErr {
    use gait::RobotFileError as E;
    let message = prefixed(path, &e.to_string());
    match e {
        E::Toml(text) => Python::attach(|py| {
            let mut attrs: Vec<(&str, Py<PyAny>)> = Vec::new();
            if let Some((line, column)) = toml_location(text) {
                for (k, v) in [("line", line), ("column", column)] {
                    attrs.extend(v.into_py_any(py).ok().map(|v| (k, v)));
                }
            }
            attrs.extend(
                path.and_then(|p| p.into_py_any(py).ok())
                    .map(|p| ("path", p)),
            );
            raise(Kind::GaitFile, message, &attrs)
        }),
        E::Joints { leg } => invalid(message, Some(&format!("legs.{leg}.joints"))),
        E::NoController => invalid(message, Some("controller")),
        E::Geometry { field, .. } => invalid(message, Some(&format!("geometry.{field}"))),
        E::Robot(r) => robot_error(r, path),
    }
}

/// A name argument (a robot's or a leg's), checked as `gait::Name` checks it.
fn name_arg(name: &str, field: &str) -> PyResult<Name> {
    Name::new(name).ok_or_else(|| {
        invalid(
            format!(
                "{field} = {name:?} is not a name: give 1 to {} ASCII letters, digits, '-' or '_'",
                MAX_NAME
            ),
            Some(field),
        )
    })
}

/// The `phase` argument: a fraction of the pulse period or `"evolve"`.
fn phase_arg(phase: &Bound<'_, PyAny>) -> PyResult<Phase> {
    if let Ok(s) = phase.cast::<PyString>() {
        let s = s.to_str()?;
        return if s == "evolve" {
            Ok(Phase::Evolved)
        } else {
            Err(invalid(
                format!(
                    "phase = {s:?}: give \"evolve\" or a fixed fraction of the pulse period in [0, 1)"
                ),
                Some("controller.phase"),
            ))
        };
    }
    phase.extract::<f64>().map(Phase::Fixed).map_err(|_| {
        invalid(
            format!(
                "phase = {phase}: give \"evolve\" or a fixed fraction of the pulse period in [0, 1)"
            ),
            Some("controller.phase"),
        )
    })
}

/// The `coupling` argument: `"none"` or `"synaptic"`.
fn coupling_arg(coupling: &str) -> PyResult<Coupling> {
    match coupling {
        "none" => Ok(Coupling::None),
        "synaptic" => Ok(Coupling::Synaptic),
        _ => Err(invalid(
            format!("coupling = {coupling:?}: give \"none\" or \"synaptic\""),
            Some("controller.coupling"),
        )),
    }
}

/// The `legs` argument: a sequence of `(name, hip_x)` pairs.
fn legs_arg(legs: &Bound<'_, PyAny>) -> PyResult<Vec<Mount>> {
    let shape = || {
        invalid(
            "legs must be a sequence of (name, hip_x) pairs, e.g. [(\"front\", 0.06), (\"rear\", -0.06)]",
            Some("legs"),
        )
    };
    let pairs: Vec<(String, f64)> = legs.extract().map_err(|_| shape())?;
    if pairs.len() > gait::MAX_LEGS {
        // Counted before anything is built, whatever the sequence's length.
        return Err(robot_error(&RobotError::LegCount(pairs.len()), None));
    }
    pairs
        .iter()
        .enumerate()
        .map(|(i, (name, hip_x))| {
            Ok(Mount {
                name: name_arg(name, &format!("legs[{i}].name"))?,
                hip_x: *hip_x,
            })
        })
        .collect()
}

/// The `joint_max` argument: a mapping `{"hip": .., "knee": ..}` of upper bounds (rad).
fn joint_max_arg(value: &Bound<'_, PyAny>) -> PyResult<JointAngles> {
    let map: std::collections::BTreeMap<String, f64> = value.extract().map_err(|_| {
        invalid(
            "joint_max must be a mapping {\"hip\": .., \"knee\": ..} of angles (rad)",
            Some("joint_max"),
        )
    })?;
    if let Some(key) = map
        .keys()
        .find(|k| Joint::ALL.iter().all(|j| j.name() != k.as_str()))
    {
        return Err(invalid(
            format!("joint_max.{key} is not a joint; they are hip and knee"),
            Some(&format!("joint_max.{key}")),
        ));
    }
    let bound = |j: Joint| {
        map.get(j.name()).copied().ok_or_else(|| {
            invalid(
                format!("joint_max.{j} is missing; give every joint's bound"),
                Some(&format!("joint_max.{j}")),
            )
        })
    };
    Ok(JointAngles::new(bound(Joint::Hip)?, bound(Joint::Knee)?))
}

/// The `geometry` argument: a mapping with `l1`, `l2` and `hip_height` (m).
pub fn geometry_arg(geometry: &Bound<'_, PyAny>) -> PyResult<LegGeometry> {
    let m = geometry.cast::<PyMapping>().map_err(|_| {
        invalid(
            "geometry must be a mapping {\"l1\": .., \"l2\": .., \"hip_height\": ..} (m)",
            Some("geometry"),
        )
    })?;
    let names = ["l1", "l2", "hip_height"];
    for key in m.keys()?.iter() {
        let key: String = key.extract()?;
        if !names.contains(&key.as_str()) {
            return Err(invalid(
                format!("geometry.{key} is not a length of the leg; they are {names:?}"),
                Some(&format!("geometry.{key}")),
            ));
        }
    }
    let mut values = [0.0; 3];
    for (slot, name) in values.iter_mut().zip(names) {
        let field = format!("geometry.{name}");
        let v = m
            .get_item(name)
            .map_err(|_| invalid(format!("{field} is missing; give {names:?}"), Some(&field)))?;
        *slot = v
            .extract()
            .map_err(|_| invalid(format!("{field} = {v} is not a number"), Some(&field)))?;
    }
    let g = LegGeometry {
        l1: values[0],
        l2: values[1],
        hip_height: values[2],
    };
    g.validate().map_err(|e| {
        let field = format!("geometry.{}", e.field);
        invalid(
            format!(
                "{field} = {} must be a positive finite length in metres",
                e.value
            ),
            Some(&field),
        )
    })?;
    Ok(g)
}

fn geometry_dict<'py>(py: Python<'py>, g: &LegGeometry) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("l1", g.l1)?;
    d.set_item("l2", g.l2)?;
    d.set_item("hip_height", g.hip_height)?;
    Ok(d)
}

#[pymethods]
impl PyRobot {
    /// A robot from its parts; `Robot()` is the paper's one-leg robot.
    ///
    /// - `legs`: `(name, hip_x)` pairs, one or two, each hip `hip_x` m from the carriage's
    ///   `x_b` along the rail (`None`: the one leg `("leg", 0.0)`);
    /// - `phase`: when the second leg's pulse trains start after the first's, a fixed
    ///   fraction of the pulse period in `[0, 1)` or `"evolve"` (the gene `legs.phase`);
    /// - `coupling`: `"none"` or `"synaptic"` (the evolved weight `legs.coupling`);
    /// - `name`: the robot's name (default `"one-leg"` without `legs`, else `"robot"`);
    /// - `geometry`: `{"l1": .., "l2": .., "hip_height": ..}` (m), or `None`;
    /// - `joint_max`: `{"hip": .., "knee": ..}` (rad), each joint's upper bound, a constraint
    ///   the costs check as they check `theta > 0` (a gait that leaves `[0, joint_max]` is
    ///   infeasible), or `None`: bounded below only, as in the paper.
    ///
    /// A one-leg robot ignores `phase` and `coupling` (there is nothing to time or couple).
    #[new]
    #[pyo3(signature = (legs = None, phase = None, coupling = "none", name = None, geometry = None, joint_max = None))]
    fn new(
        legs: Option<&Bound<'_, PyAny>>,
        phase: Option<&Bound<'_, PyAny>>,
        coupling: &str,
        name: Option<&str>,
        geometry: Option<&Bound<'_, PyAny>>,
        joint_max: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let joint_max = joint_max
            .filter(|m| !m.is_none())
            .map(joint_max_arg)
            .transpose()?;
        let geometry = geometry
            .filter(|g| !g.is_none())
            .map(geometry_arg)
            .transpose()?;
        let controller = Controller {
            phase: match phase {
                Some(p) if !p.is_none() => phase_arg(p)?,
                _ => Phase::Fixed(0.0),
            },
            coupling: coupling_arg(coupling)?,
        };
        let robot = match legs.filter(|l| !l.is_none()) {
            None => {
                let name = name_arg(name.unwrap_or("one-leg"), "name")?;
                Robot::new(name, Robot::ONE_LEG.legs(), controller)
            }
            Some(legs) => {
                let mounts = legs_arg(legs)?;
                Robot::new(
                    name_arg(name.unwrap_or("robot"), "name")?,
                    &mounts,
                    controller,
                )
            }
        }
        .and_then(|r| match joint_max {
            Some(max) => r.with_joint_max(max),
            None => Ok(r),
        })
        .map_err(|e| robot_error(&e, None))?;
        Ok(Self { robot, geometry })
    }

    /// The paper's robot: one leg, its hip at `x_b` (the default of every setting).
    #[staticmethod]
    fn one_leg() -> Self {
        Self::ONE_LEG
    }

    /// A robot from a robot file's text (TOML: `name`, optional `[geometry]`, `[[legs]]`
    /// with `name`, `hip_x`, `joints`, and for two legs `[controller]` with `phase` and
    /// `coupling`; see `robots/`). Raises `GaitFileError` (with `line` and `column`) for
    /// text that is not TOML or has other keys, `InvalidParameterError` naming the key for
    /// a value that cannot be used.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Self::parse(text, None)
    }

    /// A robot from a robot file (`robots/two-legs.toml`, ...), as `from_toml`; raises
    /// `GaitIOError` (an `OSError`) if it cannot be read.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let shown = path.display().to_string();
        let file = std::fs::File::open(&path).map_err(|e| io_error(&e, &shown))?;
        let mut bytes = Vec::new();
        file.take(MAX_ROBOT_FILE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| io_error(&e, &shown))?;
        if bytes.len() as u64 > MAX_ROBOT_FILE_BYTES {
            return Err(invalid(
                format!(
                    "robot file {shown} is larger than {MAX_ROBOT_FILE_BYTES} bytes: a robot file is a few lines of TOML"
                ),
                None,
            ));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            raise(
                Kind::GaitFile,
                format!("robot file {shown}: not UTF-8 text: {e}"),
                &[],
            )
        })?;
        Self::parse(&text, Some(&shown))
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.robot.name().as_str().to_string()
    }

    /// The legs in order, as `(name, hip_x)` pairs: each leg's name (the prefix of the
    /// second leg's columns is `leg2.` whatever its name) and its hip's position on the
    /// carriage along the rail from `x_b` (m, `+` ahead).
    #[getter]
    fn legs(&self) -> Vec<(String, f64)> {
        self.robot
            .legs()
            .iter()
            .map(|m| (m.name.as_str().to_string(), m.hip_x))
            .collect()
    }

    /// Whether it is the one-leg robot (the paper's model, bit for bit).
    #[getter]
    fn is_one_leg(&self) -> bool {
        self.robot.is_one_leg()
    }

    /// The second leg's pulse phase after the first's: a fixed fraction of the pulse period
    /// (`0.0` for one leg), or `"evolve"` when it is the gene `legs.phase`.
    #[getter]
    fn phase(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        match self.robot.controller().phase {
            Phase::Fixed(p) => p.into_py_any(py),
            Phase::Evolved => "evolve".into_py_any(py),
        }
    }

    /// How the legs' neurons are coupled: `"none"` or `"synaptic"` (the gene
    /// `legs.coupling`, the weight of the other leg's same joint's output).
    #[getter]
    fn coupling(&self) -> &'static str {
        match self.robot.controller().coupling {
            Coupling::None => "none",
            Coupling::Synaptic => "synaptic",
        }
    }

    /// The genes this robot adds after the CPG (and feedback) genes, of `LEG_GENE_NAMES`:
    /// `("legs.phase", "legs.coupling")`, `("legs.phase",)` or `()` (one leg).
    #[getter]
    fn gene_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let names = gait::LEG_GENE_NAMES
            .into_iter()
            .zip(self.robot.leg_genes())
            .filter_map(|(n, on)| on.then_some(n));
        PyTuple::new(py, names.collect::<Vec<_>>())
    }

    /// The leg geometry of its robot file, `{"l1": .., "l2": .., "hip_height": ..}` (m), or
    /// `None` if it gives none (the settings' lengths are then used).
    #[getter]
    fn geometry<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.geometry
            .as_ref()
            .map(|g| geometry_dict(py, g))
            .transpose()
    }

    /// Each joint's upper bound, `{"hip": .., "knee": ..}` (rad), a constraint of the costs,
    /// or `None` (bounded below only, the paper's).
    #[getter]
    fn joint_max<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.robot
            .joint_max()
            .map(|max| {
                let d = PyDict::new(py);
                for (joint, value) in max.iter() {
                    d.set_item(joint.name(), value)?;
                }
                Ok(d)
            })
            .transpose()
    }

    fn __repr__(&self) -> String {
        self.repr()
    }

    /// Pickles as `Robot(legs, phase, coupling, name, geometry, joint_max)`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let class = py.get_type::<Self>().into_any();
        let args = PyTuple::new(
            py,
            [
                self.legs().into_pyobject(py)?.into_any(),
                self.phase(py)?.into_bound(py),
                self.coupling().into_pyobject(py)?.into_any(),
                self.name().into_pyobject(py)?.into_any(),
                self.geometry(py)?.into_pyobject(py)?.into_any(),
                self.joint_max(py)?.into_pyobject(py)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [class, args.into_any()])
    }
}

impl PyRobot {
    /// `Robot(legs=[...], phase=..., coupling=..., name=..., geometry=..., joint_max=...)`,
    /// Python that builds the same robot.
    pub fn repr(&self) -> String {
        let legs: Vec<String> = self
            .robot
            .legs()
            .iter()
            .map(|m| format!("('{}', {:?})", m.name, m.hip_x))
            .collect();
        let controller = if self.robot.is_one_leg() {
            String::new()
        } else {
            let phase = match self.robot.controller().phase {
                Phase::Fixed(p) => format!("{p:?}"),
                Phase::Evolved => "'evolve'".into(),
            };
            format!(", phase={phase}, coupling='{}'", self.coupling())
        };
        let geometry = self.geometry.map_or_else(String::new, |g| {
            format!(
                ", geometry={{'l1': {:?}, 'l2': {:?}, 'hip_height': {:?}}}",
                g.l1, g.l2, g.hip_height
            )
        });
        let joint_max = self.robot.joint_max().map_or_else(String::new, |m| {
            format!(", joint_max={{'hip': {:?}, 'knee': {:?}}}", m.hip, m.knee)
        });
        format!(
            "Robot(legs=[{}]{controller}, name='{}'{geometry}{joint_max})",
            legs.join(", "),
            self.robot.name()
        )
    }
}
