//! A rollout kept in memory, one column per quantity.

use std::vec::Vec;

use crate::columns::{Column, DYNAMIC_COLUMNS, FLOAT_COLUMNS, SECOND_LEG_COLUMNS};
use crate::costs::{CostAccumulator, Costs};
use crate::metrics::{GaitMetrics, MetricsSink};
use crate::rollout::SampleSink;
use crate::walker::{DynamicState, LegSample, Sample};

/// Every sample of a rollout as columns ([`crate::columns`]: the CSV format's columns, in
/// its order). Used by the CSV and MCAP writers, `inspect` and the Python bindings.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    floats: Vec<Vec<f64>>,
    stance: Vec<bool>,
    dynamic: Vec<Vec<f64>>,
    second: Vec<Vec<f64>>,
}

/// The columns a [`Trace::from_columns`] was given disagree.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TraceError {
    /// A column is missing.
    #[error("the trace has no `{0}` column")]
    Missing(&'static str),
    /// Columns of different lengths.
    #[error("the trace's columns hold different sample counts ({0} `t`, {1} `{2}`)")]
    Length(usize, usize, &'static str),
}

impl Default for Trace {
    /// An empty kinematic trace.
    fn default() -> Self {
        Self::with_capacity(0, false)
    }
}

impl Trace {
    /// An empty trace with room for `n` samples; with `dynamic` the dynamic model's columns
    /// too.
    pub fn with_capacity(n: usize, dynamic: bool) -> Self {
        let c = |k: usize| (0..k).map(|_| Vec::with_capacity(n)).collect();
        Self {
            floats: c(FLOAT_COLUMNS.len()),
            stance: Vec::with_capacity(n),
            dynamic: c(if dynamic { DYNAMIC_COLUMNS.len() } else { 0 }),
            second: Vec::new(),
        }
    }

    /// [`Trace::with_capacity`] with the second leg's columns too if `two_legs`.
    pub fn with_columns(n: usize, dynamic: bool, two_legs: bool) -> Self {
        let mut t = Self::with_capacity(n, dynamic);
        if two_legs {
            t.second = (0..SECOND_LEG_COLUMNS.len())
                .map(|_| Vec::with_capacity(n))
                .collect();
        }
        t
    }

    /// Whether the trace has a second leg's columns.
    pub fn has_two_legs(&self) -> bool {
        !self.second.is_empty()
    }

    /// A trace from its columns by name (`column(name)` gives each of
    /// [`crate::columns::names`]`(dynamic)` but `stance`, and a second leg's columns if it
    /// has them: all of [`SECOND_LEG_COLUMNS`] when it has the first).
    ///
    /// # Errors
    /// A missing column, or columns of different lengths.
    pub fn from_columns(
        mut column: impl FnMut(&'static str) -> Option<Vec<f64>>,
        stance: Vec<bool>,
        dynamic: bool,
    ) -> Result<Self, TraceError> {
        // Asked once: `column` may hand each column over only once.
        let first_second = column(SECOND_LEG_COLUMNS[0].name);
        let mut take = |cols: &[Column]| {
            cols.iter()
                .map(|c| column(c.name).ok_or(TraceError::Missing(c.name)))
                .collect::<Result<Vec<_>, _>>()
        };
        let floats = take(&FLOAT_COLUMNS)?;
        let dynamic = if dynamic {
            take(&DYNAMIC_COLUMNS)?
        } else {
            Vec::new()
        };
        let second = match first_second {
            Some(first) => {
                let mut all = take(&SECOND_LEG_COLUMNS[1..])?;
                all.insert(0, first);
                all
            }
            None => Vec::new(),
        };
        let n = floats[0].len();
        let named = FLOAT_COLUMNS.iter().zip(&floats);
        let rest = DYNAMIC_COLUMNS.iter().zip(&dynamic);
        for (c, values) in named
            .chain(rest)
            .chain(SECOND_LEG_COLUMNS.iter().zip(&second))
        {
            if values.len() != n {
                return Err(TraceError::Length(n, values.len(), c.name));
            }
        }
        if stance.len() != n {
            return Err(TraceError::Length(n, stance.len(), crate::columns::STANCE));
        }
        Ok(Self {
            floats,
            stance,
            dynamic,
            second,
        })
    }

    /// Whether the trace has the dynamic model's columns.
    pub fn is_dynamic(&self) -> bool {
        !self.dynamic.is_empty()
    }

    /// Every float column with its definition, in the CSV's order (`stance` left out: see
    /// [`Trace::stance`]).
    pub fn float_columns(&self) -> impl Iterator<Item = (&'static Column, &[f64])> {
        FLOAT_COLUMNS
            .iter()
            .zip(&self.floats)
            .chain(DYNAMIC_COLUMNS.iter().zip(&self.dynamic))
            .chain(SECOND_LEG_COLUMNS.iter().zip(&self.second))
            .map(|(c, v)| (c, v.as_slice()))
    }

    /// A float column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.float_columns()
            .find_map(|(c, v)| (c.name == name).then_some(v))
    }

    /// Time (s).
    pub fn t(&self) -> &[f64] {
        &self.floats[0]
    }

    /// Actual hip angle `theta2` (rad).
    pub fn theta2(&self) -> &[f64] {
        &self.floats[1]
    }

    /// Actual knee angle `theta3` (rad).
    pub fn theta3(&self) -> &[f64] {
        &self.floats[2]
    }

    /// Commanded hip angle (rad).
    pub fn theta2_cmd(&self) -> &[f64] {
        &self.floats[3]
    }

    /// Commanded knee angle (rad).
    pub fn theta3_cmd(&self) -> &[f64] {
        &self.floats[4]
    }

    /// Hip neuron `V`.
    pub fn v2(&self) -> &[f64] {
        &self.floats[5]
    }

    /// Hip neuron `q`.
    pub fn q2(&self) -> &[f64] {
        &self.floats[6]
    }

    /// Knee neuron `V`.
    pub fn v3(&self) -> &[f64] {
        &self.floats[7]
    }

    /// Knee neuron `q`.
    pub fn q3(&self) -> &[f64] {
        &self.floats[8]
    }

    /// Body position (m).
    pub fn x_b(&self) -> &[f64] {
        &self.floats[9]
    }

    /// Foot x (m).
    pub fn x_foot(&self) -> &[f64] {
        &self.floats[10]
    }

    /// Foot y (m).
    pub fn y_foot(&self) -> &[f64] {
        &self.floats[11]
    }

    /// Foot on the ground.
    pub fn stance(&self) -> &[bool] {
        &self.stance
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.stance.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.stance.is_empty()
    }

    /// Sample `i` of the trace, or `None` past the end.
    pub fn sample(&self, i: usize) -> Option<Sample> {
        use cpg::NeuronState;
        use joints::{JointAngles, Joints};
        use kinematics::Point;
        let f = |c: usize| self.floats.get(c).and_then(|v| v.get(i)).copied();
        let d = |c: usize| {
            self.dynamic
                .get(c)
                .and_then(|v| v.get(i))
                .copied()
                .unwrap_or(f64::NAN)
        };
        let dynamic = (self.is_dynamic() && i < self.len()).then(|| DynamicState {
            dx_b: d(0),
            joint_speed: JointAngles {
                hip: d(1),
                knee: d(2),
            },
            normal: d(3),
            tangential: d(4),
            torque: JointAngles {
                hip: d(5),
                knee: d(6),
            },
        });
        Some(Sample {
            k: i as u64,
            t: f(0)?,
            angles: JointAngles {
                hip: f(1)?,
                knee: f(2)?,
            },
            commanded: JointAngles {
                hip: f(3)?,
                knee: f(4)?,
            },
            neurons: Joints {
                hip: NeuronState { v: f(5)?, q: f(6)? },
                knee: NeuronState { v: f(7)?, q: f(8)? },
            },
            x_b: f(9)?,
            foot: Point {
                x: f(10)?,
                y: f(11)?,
            },
            stance: *self.stance.get(i)?,
            dynamic,
            second: self.second_leg(i),
        })
    }

    /// The second leg's part of sample `i`, if the trace has a second leg.
    fn second_leg(&self, i: usize) -> Option<LegSample> {
        use cpg::NeuronState;
        use joints::{JointAngles, Joints};
        let f = |c: usize| self.second.get(c).and_then(|v| v.get(i)).copied();
        Some(LegSample {
            angles: JointAngles {
                hip: f(0)?,
                knee: f(1)?,
            },
            commanded: JointAngles {
                hip: f(2)?,
                knee: f(3)?,
            },
            neurons: Joints {
                hip: NeuronState { v: f(4)?, q: f(5)? },
                knee: NeuronState { v: f(6)?, q: f(7)? },
            },
            foot: kinematics::Point { x: f(8)?, y: f(9)? },
            stance: f(10)? != 0.0,
        })
    }

    /// The costs of the recorded samples (`k = 1..N`), summed as the simulator does with the
    /// J2 weight `energy_weight` and the robot's joint bounds `joint_max`
    /// ([`Robot::joint_max`](crate::Robot::joint_max)): a trace read back from a log
    /// reproduces the rollout's costs exactly.
    pub fn costs(&self, energy_weight: f64, joint_max: Option<crate::JointAngles>) -> Costs {
        let mut acc = CostAccumulator::new(
            self.x_b().first().copied().unwrap_or(0.0),
            energy_weight,
            crate::rollout::constraint_tolerance(self.is_dynamic()),
        )
        .with_joint_max(joint_max);
        for i in 1..self.len() {
            if let Some(s) = self.sample(i) {
                acc.add(&kinematics::LegPose {
                    angles: s.angles,
                    x_b: s.x_b,
                    stance: s.stance,
                });
                if let Some(l) = s.second {
                    acc.add_leg(&kinematics::LegPose {
                        angles: l.angles,
                        x_b: s.x_b,
                        stance: l.stance,
                    });
                }
            }
        }
        acc.costs()
    }

    /// The gait metrics of the recorded samples.
    pub fn metrics(&self) -> GaitMetrics {
        let mut sink = MetricsSink::default();
        for i in 0..self.len() {
            if let Some(s) = self.sample(i) {
                sink.push(&s);
            }
        }
        sink.metrics()
    }
}

impl SampleSink for Trace {
    fn push(&mut self, s: &Sample) {
        for (c, values) in FLOAT_COLUMNS.iter().zip(&mut self.floats) {
            values.push((c.get)(s));
        }
        self.stance.push(s.stance);
        for (c, values) in DYNAMIC_COLUMNS.iter().zip(&mut self.dynamic) {
            values.push((c.get)(s));
        }
        for (c, values) in SECOND_LEG_COLUMNS.iter().zip(&mut self.second) {
            values.push((c.get)(s));
        }
    }
}
