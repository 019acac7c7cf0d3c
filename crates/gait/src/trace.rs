//! A rollout kept in memory, one column per quantity.

use std::vec::Vec;

use crate::costs::{CostAccumulator, Costs};
use crate::metrics::{GaitMetrics, MetricsSink};
use crate::rollout::SampleSink;
use crate::walker::Sample;

/// Every sample of a rollout as columns (the CSV format's columns, in its order). Used by the
/// MCAP writer, `inspect` and the Python bindings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Time (s).
    pub t: Vec<f64>,
    /// Actual hip angle `theta2` (rad).
    pub theta2: Vec<f64>,
    /// Actual knee angle `theta3` (rad).
    pub theta3: Vec<f64>,
    /// Commanded hip angle (rad).
    pub theta2_cmd: Vec<f64>,
    /// Commanded knee angle (rad).
    pub theta3_cmd: Vec<f64>,
    /// Hip neuron `V`.
    pub v2: Vec<f64>,
    /// Hip neuron `q`.
    pub q2: Vec<f64>,
    /// Knee neuron `V`.
    pub v3: Vec<f64>,
    /// Knee neuron `q`.
    pub q3: Vec<f64>,
    /// Body position (m).
    pub x_b: Vec<f64>,
    /// Foot x (m).
    pub x_foot: Vec<f64>,
    /// Foot y (m).
    pub y_foot: Vec<f64>,
    /// Foot on the ground.
    pub stance: Vec<bool>,
}

impl Trace {
    /// An empty trace with room for `n` samples.
    pub fn with_capacity(n: usize) -> Self {
        let c = || Vec::with_capacity(n);
        Self {
            t: c(),
            theta2: c(),
            theta3: c(),
            theta2_cmd: c(),
            theta3_cmd: c(),
            v2: c(),
            q2: c(),
            v3: c(),
            q3: c(),
            x_b: c(),
            x_foot: c(),
            y_foot: c(),
            stance: Vec::with_capacity(n),
        }
    }

    /// Every float column, in the CSV's order (`t`, `theta2`, `theta3`, `theta2_cmd`,
    /// `theta3_cmd`, `V2`, `q2`, `V3`, `q3`, `x_b`, `x_foot`, `y_foot`); `stance` is the rest.
    pub fn float_columns(&self) -> [&[f64]; 12] {
        [
            &self.t,
            &self.theta2,
            &self.theta3,
            &self.theta2_cmd,
            &self.theta3_cmd,
            &self.v2,
            &self.q2,
            &self.v3,
            &self.q3,
            &self.x_b,
            &self.x_foot,
            &self.y_foot,
        ]
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Sample `i` of the trace, or `None` past the end of any column.
    pub fn sample(&self, i: usize) -> Option<Sample> {
        use cpg::{HipKnee, NeuronState};
        use kinematics::{JointAngles, Point};
        let at = |c: &Vec<f64>| c.get(i).copied();
        Some(Sample {
            k: i as u64,
            t: at(&self.t)?,
            angles: JointAngles {
                hip: at(&self.theta2)?,
                knee: at(&self.theta3)?,
            },
            commanded: JointAngles {
                hip: at(&self.theta2_cmd)?,
                knee: at(&self.theta3_cmd)?,
            },
            neurons: HipKnee {
                hip: NeuronState {
                    v: at(&self.v2)?,
                    q: at(&self.q2)?,
                },
                knee: NeuronState {
                    v: at(&self.v3)?,
                    q: at(&self.q3)?,
                },
            },
            x_b: at(&self.x_b)?,
            foot: Point {
                x: at(&self.x_foot)?,
                y: at(&self.y_foot)?,
            },
            stance: *self.stance.get(i)?,
        })
    }
}

impl Trace {
    /// The costs of the recorded samples (`k = 1..N`), summed as the simulator does: a trace
    /// read back from a log reproduces the rollout's costs exactly.
    pub fn costs(&self, energy_weight: f64) -> Costs {
        let mut acc = CostAccumulator::new(self.x_b.first().copied().unwrap_or(0.0), energy_weight);
        for i in 1..self.len() {
            if let Some(s) = self.sample(i) {
                acc.add(&kinematics::LegPose {
                    angles: s.angles,
                    x_b: s.x_b,
                    stance: s.stance,
                });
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
        self.t.push(s.t);
        self.theta2.push(s.angles.hip);
        self.theta3.push(s.angles.knee);
        self.theta2_cmd.push(s.commanded.hip);
        self.theta3_cmd.push(s.commanded.knee);
        self.v2.push(s.neurons.hip.v);
        self.q2.push(s.neurons.hip.q);
        self.v3.push(s.neurons.knee.v);
        self.q3.push(s.neurons.knee.q);
        self.x_b.push(s.x_b);
        self.x_foot.push(s.foot.x);
        self.y_foot.push(s.foot.y);
        self.stance.push(s.stance);
    }
}
