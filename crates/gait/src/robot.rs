//! The robot and its controller as data: how many legs, where their hips sit on the carriage,
//! and how the second leg's CPGs are timed and coupled to the first's (`docs/two-legs.md`).
//!
//! Every leg has the joints of [`joints::Joint::ALL`] and the settings' one
//! [`LegGeometry`](kinematics::LegGeometry). The carriage position `x_b` is its reference
//! point; leg `i`'s hip is at `x_b + hip_x`. The one-leg robot ([`Robot::ONE_LEG`], the
//! paper's) is the default everywhere, with its hip at `x_b`; its genome is the paper's 12
//! genes. A second leg adds the genes its [`Controller`] evolves ([`Robot::leg_genes`]).
//!
//! With `std`, [`Robot::from_toml`] reads the robot file (`robots/one-leg.toml`,
//! `robots/two-legs.toml`).

use core::fmt;

use joints::{Joint, JointAngles};

/// The most legs a robot has.
pub const MAX_LEGS: usize = 2;

/// The longest leg or robot name, in bytes.
pub const MAX_NAME: usize = 24;

/// A short name (a leg's, a robot's), held inline so that [`Robot`] is `Copy` and needs no
/// allocation.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Name {
    bytes: [u8; MAX_NAME],
    len: u8,
}

impl Name {
    /// The name, or `None` if it is empty, longer than [`MAX_NAME`] bytes or not made of
    /// ASCII letters, digits, `-` and `_` (it becomes part of column and channel names).
    pub fn new(name: &str) -> Option<Self> {
        let ok = |c: u8| c.is_ascii_alphanumeric() || c == b'-' || c == b'_';
        if name.is_empty() || name.len() > MAX_NAME || !name.bytes().all(ok) {
            return None;
        }
        let mut bytes = [0; MAX_NAME];
        bytes[..name.len()].copy_from_slice(name.as_bytes());
        Some(Self {
            bytes,
            len: name.len() as u8,
        })
    }

    /// The name as text.
    pub fn as_str(&self) -> &str {
        // Only ASCII is ever stored.
        core::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("")
    }

    const fn literal(name: &str) -> Self {
        let mut bytes = [0; MAX_NAME];
        let src = name.as_bytes();
        let mut i = 0;
        while i < src.len() && i < MAX_NAME {
            bytes[i] = src[i];
            i += 1;
        }
        Self {
            bytes,
            len: i as u8,
        }
    }
}

impl fmt::Debug for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One leg on the carriage.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Mount {
    /// The leg's name (`front`, `rear`, …): the prefix of its columns and channels.
    pub name: Name,
    /// Where its hip sits on the carriage, along the rail from `x_b` (m, `+` ahead).
    pub hip_x: f64,
}

/// When the second leg's pulse trains start, as a fraction of the pulse period after the
/// first leg's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// A fixed offset in `[0, 1)`.
    Fixed(f64),
    /// An evolved gene, `legs.phase`, in `[0, 1)`.
    Evolved,
}

/// How each leg's neurons hear the other leg's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Coupling {
    /// Not at all: the legs are coordinated by their pulse phases only.
    #[default]
    None,
    /// A synaptic current `w V_other` into each neuron from the same joint's neuron of the
    /// other leg (the value before the step), with one evolved weight `w`, the gene
    /// `legs.coupling`.
    Synaptic,
}

/// How a robot's legs are driven: one CPG per joint per leg, all with the genome's 12 CPG
/// genes (the legs are alike), the second leg's pulses offset by `phase`, and `coupling`
/// between the legs' neurons.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Controller {
    /// The second leg's pulse phase after the first's.
    #[cfg_attr(feature = "serde", serde(with = "phase_serde"))]
    pub phase: Phase,
    /// The coupling between the legs' neurons.
    #[cfg_attr(feature = "serde", serde(default))]
    pub coupling: Coupling,
}

impl Controller {
    /// The one-leg controller's value (nothing to time or couple).
    pub const ONE_LEG: Self = Self {
        phase: Phase::Fixed(0.0),
        coupling: Coupling::None,
    };
}

/// The names of the genes a second leg can add, in genome order after the feedback genes.
pub const LEG_GENE_NAMES: [&str; 2] = ["legs.phase", "legs.coupling"];

/// The range of the evolved phase (`[0, 0.999]`, the reset phase's) and of the synaptic
/// weight (`[-1, 1]`: the pulse's scale per radian of the other neuron's output).
pub const LEG_GENE_RANGES: [(f64, f64); 2] = [(0.0, 0.999), (-1.0, 1.0)];

/// A robot: its legs on the carriage and its controller.
///
/// ```
/// use gait::Robot;
/// let file = r#"
/// [[legs]]
/// name = "front"
/// hip_x = 0.06
/// [[legs]]
/// name = "rear"
/// hip_x = -0.06
/// [controller]
/// phase = "evolve"
/// coupling = "synaptic"
/// "#;
/// let two = gait::RobotFile::parse(file)?.robot;
/// assert_eq!(two.legs().len(), 2);
/// assert_eq!(two.leg_genes(), [true, true]); // the phase and the coupling are evolved
/// assert!(Robot::default().is_one_leg());
/// # Ok::<(), gait::RobotFileError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    name: Name,
    legs: [Mount; MAX_LEGS],
    count: u8,
    controller: Controller,
    joint_max: Option<JointAngles>,
}

impl Default for Robot {
    fn default() -> Self {
        Self::ONE_LEG
    }
}

/// What is wrong with a robot description.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// Not one leg or two.
    #[error("a robot has 1 or 2 legs, not {0}: list them as [[legs]] tables")]
    LegCount(usize),
    /// Two legs with one name.
    #[error("two legs are named {0:?}: give each leg its own name")]
    DuplicateName(Name),
    /// A hip position that is not finite or not within ±1 m of `x_b`.
    #[error(
        "legs.{leg}.hip_x = {value} must be a finite position within ±1 m of the carriage's x_b"
    )]
    HipX {
        /// The leg.
        leg: Name,
        /// Its hip position.
        value: f64,
    },
    /// The one-leg robot's hip is not at `x_b`.
    #[error(
        "legs.{leg}.hip_x = {value}: a one-leg robot has its hip at x_b (hip_x = 0), the body position every cost and file measures"
    )]
    OneLegHip {
        /// The leg.
        leg: Name,
        /// Its hip position.
        value: f64,
    },
    /// A fixed phase outside `[0, 1)`.
    #[error(
        "controller.phase = {0} must be \"evolve\" or a fraction of the pulse period in [0, 1)"
    )]
    Phase(f64),
    /// A joint's upper bound that is not a positive finite angle.
    #[error(
        "joint_max.{joint} = {value} must be a positive finite angle in rad (the joint's range is [0, joint_max])"
    )]
    JointMax {
        /// The joint.
        joint: Joint,
        /// Its bound.
        value: f64,
    },
}

impl Robot {
    /// The paper's robot: one leg, its hip at `x_b`.
    pub const ONE_LEG: Self = Self {
        name: Name::literal("one-leg"),
        legs: [Mount {
            name: Name::literal("leg"),
            hip_x: 0.0,
        }; MAX_LEGS],
        count: 1,
        controller: Controller::ONE_LEG,
        joint_max: None,
    };

    /// A robot of these legs and controller, validated.
    ///
    /// # Errors
    /// [`RobotError`] naming what is wrong.
    pub fn new(name: Name, legs: &[Mount], controller: Controller) -> Result<Self, RobotError> {
        if legs.is_empty() || legs.len() > MAX_LEGS {
            return Err(RobotError::LegCount(legs.len()));
        }
        let mut all = [legs[0]; MAX_LEGS];
        all[..legs.len()].copy_from_slice(legs);
        let robot = Self {
            name,
            legs: all,
            count: legs.len() as u8,
            controller: if legs.len() == 1 {
                Controller::ONE_LEG
            } else {
                controller
            },
            joint_max: None,
        };
        robot.validate()?;
        Ok(robot)
    }

    /// This robot with an upper bound on each joint's angle, a constraint the costs check as
    /// they check the paper's `theta2, theta3 >= 0` ([`Costs::violation`](crate::Costs)):
    /// a gait whose joints leave `[0, joint_max]` is infeasible. Without it (the default)
    /// the joints are bounded below only, as in the paper.
    ///
    /// ```
    /// use gait::{JointAngles, Robot};
    /// let bounded = Robot::ONE_LEG.with_joint_max(JointAngles::new(1.5, 2.5))?;
    /// assert_eq!(bounded.joint_max(), Some(JointAngles::new(1.5, 2.5)));
    /// assert!(Robot::ONE_LEG.with_joint_max(JointAngles::new(1.5, f64::NAN)).is_err());
    /// # Ok::<(), gait::RobotError>(())
    /// ```
    ///
    /// # Errors
    /// [`RobotError::JointMax`] for a bound that is not positive and finite.
    pub fn with_joint_max(mut self, joint_max: JointAngles) -> Result<Self, RobotError> {
        self.joint_max = Some(joint_max);
        self.validate()?;
        Ok(self)
    }

    /// Each joint's upper bound (rad), if the robot has one ([`with_joint_max`](Self::with_joint_max)).
    pub fn joint_max(&self) -> Option<JointAngles> {
        self.joint_max
    }

    /// Checks the hips, the names, the phase and the joints' bounds.
    ///
    /// # Errors
    /// [`RobotError`] naming what is wrong.
    pub fn validate(&self) -> Result<(), RobotError> {
        let legs = self.legs();
        for m in legs {
            if !(m.hip_x.is_finite() && libm::fabs(m.hip_x) <= 1.0) {
                return Err(RobotError::HipX {
                    leg: m.name,
                    value: m.hip_x,
                });
            }
        }
        if let [only] = legs
            && only.hip_x != 0.0
        {
            return Err(RobotError::OneLegHip {
                leg: only.name,
                value: only.hip_x,
            });
        }
        if let [a, b] = legs
            && a.name == b.name
        {
            return Err(RobotError::DuplicateName(a.name));
        }
        if let Phase::Fixed(p) = self.controller.phase
            && !(0.0..1.0).contains(&p)
        {
            return Err(RobotError::Phase(p));
        }
        if let Some(max) = self.joint_max
            && let Some((joint, &value)) = max.iter().find(|(_, m)| !(m.is_finite() && **m > 0.0))
        {
            return Err(RobotError::JointMax { joint, value });
        }
        Ok(())
    }

    /// The robot's name.
    pub fn name(&self) -> Name {
        self.name
    }

    /// The legs, in order (the first is leg 0).
    pub fn legs(&self) -> &[Mount] {
        &self.legs[..usize::from(self.count).min(MAX_LEGS)]
    }

    /// Whether this is a one-leg robot (the paper's model, bit for bit).
    pub fn is_one_leg(&self) -> bool {
        self.count <= 1
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// Which of [`LEG_GENE_NAMES`] the genome has: the phase when the controller evolves it,
    /// the coupling weight when the legs are coupled (none for one leg).
    pub fn leg_genes(&self) -> [bool; 2] {
        if self.is_one_leg() {
            return [false, false];
        }
        [
            self.controller.phase == Phase::Evolved,
            self.controller.coupling == Coupling::Synaptic,
        ]
    }
}

#[cfg(feature = "serde")]
mod phase_serde {
    use super::Phase;
    use core::fmt;
    use serde::de::{self, Visitor};

    pub(super) fn serialize<S: serde::Serializer>(p: &Phase, s: S) -> Result<S::Ok, S::Error> {
        match p {
            Phase::Fixed(x) => s.serialize_f64(*x),
            Phase::Evolved => s.serialize_str("evolve"),
        }
    }

    pub(super) fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Phase, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Phase;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("\"evolve\" or a fraction of the pulse period in [0, 1)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Phase, E> {
                Ok(Phase::Fixed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Phase, E> {
                Ok(Phase::Fixed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Phase, E> {
                Ok(Phase::Fixed(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Phase, E> {
                if v == "evolve" {
                    Ok(Phase::Evolved)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for Name {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Name {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Name;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("1 to 24 ASCII letters, digits, '-' or '_'")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Name, E> {
                Name::new(v).ok_or_else(|| E::invalid_value(serde::de::Unexpected::Str(v), &self))
            }
        }
        d.deserialize_str(V)
    }
}

/// [`Robot`] as files write it: `name`, the `legs` in order and the `controller` (absent for
/// one leg).
#[cfg(feature = "serde")]
impl serde::Serialize for Robot {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Robot", 4)?;
        st.serialize_field("name", &self.name)?;
        st.serialize_field("legs", self.legs())?;
        if self.is_one_leg() {
            st.skip_field("controller")?;
        } else {
            st.serialize_field("controller", &self.controller)?;
        }
        match &self.joint_max {
            Some(max) => st.serialize_field("joint_max", max)?,
            None => st.skip_field("joint_max")?,
        }
        st.end()
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Robot {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, MapAccess, SeqAccess, Visitor};
        /// Up to [`MAX_LEGS`] mounts (one more is read, to report the count).
        struct LegList([Option<Mount>; MAX_LEGS + 1], usize);
        impl<'de> serde::Deserialize<'de> for LegList {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct V;
                impl<'de> Visitor<'de> for V {
                    type Value = LegList;
                    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                        f.write_str("a list of 1 or 2 legs")
                    }
                    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<LegList, A::Error> {
                        let mut out = LegList([None; MAX_LEGS + 1], 0);
                        while let Some(m) = seq.next_element::<Mount>()? {
                            if out.1 <= MAX_LEGS {
                                out.0[out.1] = Some(m);
                            }
                            out.1 += 1;
                        }
                        Ok(out)
                    }
                }
                d.deserialize_seq(V)
            }
        }
        #[derive(serde::Deserialize)]
        #[serde(field_identifier, rename_all = "snake_case")]
        enum Field {
            Name,
            Legs,
            Controller,
            JointMax,
        }
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Robot;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a robot: name, legs, controller and joint_max")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Robot, A::Error> {
                let (mut name, mut legs, mut controller, mut joint_max) = (None, None, None, None);
                while let Some(key) = map.next_key::<Field>()? {
                    match key {
                        Field::Name => name = Some(map.next_value::<Name>()?),
                        Field::Legs => legs = Some(map.next_value::<LegList>()?),
                        Field::Controller => controller = Some(map.next_value::<Controller>()?),
                        Field::JointMax => joint_max = Some(map.next_value::<JointAngles>()?),
                    }
                }
                let legs = legs.ok_or_else(|| A::Error::missing_field("legs"))?;
                if legs.1 == 0 || legs.1 > MAX_LEGS {
                    return Err(A::Error::custom(RobotError::LegCount(legs.1)));
                }
                let mut mounts = [Robot::ONE_LEG.legs[0]; MAX_LEGS];
                for (slot, m) in mounts.iter_mut().zip(legs.0.iter().flatten()) {
                    *slot = *m;
                }
                let controller = match (legs.1, controller) {
                    (1, _) => Controller::ONE_LEG,
                    (_, Some(c)) => c,
                    (_, None) => return Err(A::Error::missing_field("controller")),
                };
                let robot = Robot::new(
                    name.unwrap_or(Name::literal("robot")),
                    &mounts[..legs.1],
                    controller,
                );
                match joint_max {
                    Some(max) => robot.and_then(|r| r.with_joint_max(max)),
                    None => robot,
                }
                .map_err(A::Error::custom)
            }
        }
        d.deserialize_struct("Robot", &["name", "legs", "controller", "joint_max"], V)
    }
}

/// A robot file: the robot and, if the file gives them, its legs' segment lengths and hip
/// height (the settings' `leg`).
#[cfg(feature = "std")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotFile {
    /// The robot.
    pub robot: Robot,
    /// The file's `[geometry]`, if any.
    pub geometry: Option<kinematics::LegGeometry>,
}

/// What is wrong with a robot file.
#[cfg(feature = "std")]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotFileError {
    /// Not TOML, or not the robot file's keys.
    #[error("not a robot file: {0}")]
    Toml(std::string::String),
    /// A leg with joints other than the vocabulary's.
    #[error("legs.{leg}.joints must be [\"hip\", \"knee\"] (the joints every leg has)")]
    Joints {
        /// The leg.
        leg: Name,
    },
    /// Two legs and no controller.
    #[error(
        "a two-leg robot needs a [controller] table (phase = \"evolve\" or a number in [0, 1), coupling = \"synaptic\" or \"none\")"
    )]
    NoController,
    /// A segment length that is not a positive finite number.
    #[error("geometry.{field} = {value} must be a positive finite length in metres")]
    Geometry {
        /// `l1`, `l2` or `hip_height`.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The robot it describes is invalid.
    #[error(transparent)]
    Robot(#[from] RobotError),
}

#[cfg(feature = "std")]
impl RobotFile {
    /// Parses a robot file (TOML):
    ///
    /// ```toml
    /// name = "two-legs"
    /// [geometry]              # optional: L1, L2 and the hip height (m), the paper's here
    /// l1 = 0.10
    /// l2 = 0.10
    /// hip_height = 0.18
    /// [[legs]]
    /// name = "front"
    /// hip_x = 0.06            # m from x_b along the rail
    /// joints = ["hip", "knee"]
    /// [[legs]]
    /// name = "rear"
    /// hip_x = -0.06
    /// joints = ["hip", "knee"]
    /// [controller]            # two legs only
    /// phase = "evolve"        # or a fixed fraction of the pulse period in [0, 1)
    /// coupling = "synaptic"   # or "none"
    /// [joint_max]             # optional: each joint's upper bound (rad), a constraint
    /// hip = 1.5
    /// knee = 1.5
    /// ```
    ///
    /// # Errors
    /// [`RobotFileError`] naming what is wrong (the TOML error with its line for a file
    /// that is not one).
    pub fn parse(text: &str) -> Result<Self, RobotFileError> {
        use std::string::{String, ToString};
        use std::vec::Vec;
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Leg {
            name: Name,
            hip_x: f64,
            #[serde(default)]
            joints: Option<Vec<String>>,
        }
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            #[serde(default)]
            name: Option<Name>,
            #[serde(default)]
            geometry: Option<kinematics::LegGeometry>,
            #[serde(default)]
            legs: Vec<Leg>,
            #[serde(default)]
            controller: Option<Controller>,
            #[serde(default)]
            joint_max: Option<JointMaxTable>,
        }
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct JointMaxTable {
            hip: f64,
            knee: f64,
        }
        let file: File = toml::from_str(text).map_err(|e| RobotFileError::Toml(e.to_string()))?;
        let vocabulary: Vec<&str> = joints::Joint::ALL.iter().map(|j| j.name()).collect();
        for leg in &file.legs {
            if let Some(j) = &leg.joints
                && j.iter().map(String::as_str).ne(vocabulary.iter().copied())
            {
                return Err(RobotFileError::Joints { leg: leg.name });
            }
        }
        if file.legs.len() == 2 && file.controller.is_none() {
            return Err(RobotFileError::NoController);
        }
        let mounts: Vec<Mount> = file
            .legs
            .iter()
            .map(|l| Mount {
                name: l.name,
                hip_x: l.hip_x,
            })
            .collect();
        let mut robot = Robot::new(
            file.name.unwrap_or(Name::literal("robot")),
            &mounts,
            file.controller.unwrap_or(Controller::ONE_LEG),
        )?;
        if let Some(max) = file.joint_max {
            robot = robot.with_joint_max(JointAngles::new(max.hip, max.knee))?;
        }
        if let Some(g) = &file.geometry {
            g.validate().map_err(|e| RobotFileError::Geometry {
                field: e.field,
                value: e.value,
            })?;
        }
        Ok(Self {
            robot,
            geometry: file.geometry,
        })
    }
}
