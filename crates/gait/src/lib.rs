#![no_std]
#![doc = include_str!("../README.md")]

#[cfg(feature = "std")]
extern crate std;

mod batch;
pub mod columns;
/// The costs, from the kernels crate (which sums them in its batches too).
mod costs {
    pub use kernels::{CostAccumulator, CostLanes, Costs};
}
mod descriptors;
mod error;
#[cfg(feature = "serde")]
mod gene_fields;
mod genome;
pub mod limits;
mod metrics;
mod robot;
mod rollout;
mod search_box;
mod settings;
mod walker;

#[cfg(feature = "ga")]
pub mod archive_file;
#[cfg(feature = "ga")]
mod checkpoint;
#[cfg(feature = "std")]
pub mod csv;
#[cfg(feature = "std")]
pub mod file;
#[cfg(feature = "ga")]
mod history;
#[cfg(feature = "ga")]
mod measures;
#[cfg(feature = "ga")]
mod problem;
#[cfg(feature = "ga")]
pub mod randomized;
#[cfg(feature = "ga")]
pub mod repertoire;
#[cfg(feature = "ga")]
pub mod robust;
#[cfg(feature = "ga")]
pub mod run;
#[cfg(feature = "std")]
mod trace;

#[cfg(feature = "ga")]
pub use checkpoint::{ResumedRun, RunCheckpoint};
pub use costs::{CostAccumulator, CostLanes, Costs};
pub use descriptors::{Descriptor, DescriptorTally, Descriptors};
pub use error::GaitError;
pub use genome::{
    CpgKind, FEEDBACK_GENE_NAMES, FEEDBACK_GENES, Feedback, GENE_NAMES, GeneLayout, Genome,
    InterLeg, JointFeedback, JointGenes, MAX_GENES, cpg_gene_names,
};
#[cfg(feature = "ga")]
pub use history::{HISTORY_COLUMNS, history_csv, history_header, history_row};
pub use kernels::{Isa, Kernel, KernelError};
#[cfg(feature = "ga")]
pub use measures::default_archive;
pub use metrics::{GaitMetrics, LegMetrics, MetricsSink};
#[cfg(feature = "ga")]
pub use problem::{
    ConfigError, EvolveConfig, GaitProblem, Objective, PARETO_REFERENCE, describe_ga_error,
    ga_error_field, nsga2_config, strategy_config,
};
pub use robot::{
    Controller, Coupling, LEG_GENE_NAMES, LEG_GENE_RANGES, MAX_LEGS, MAX_NAME, Mount, Name, Phase,
    Robot, RobotError,
};
#[cfg(feature = "std")]
pub use robot::{RobotFile, RobotFileError};
pub use rollout::{SampleSink, Simulator};
pub use search_box::{FEEDBACK_LAWS, FeedbackBox, GeneRange, JointBox, LawBox, LegsBox, SearchBox};
pub use settings::{Model, Settings, UnknownModel};
#[cfg(feature = "std")]
pub use trace::{Trace, TraceError};
pub use walker::{DynamicState, LegSample, RobotCpgs, Sample, Walker};

pub use cpg::NeuronState;
pub use dynamics::{Bench, BenchRanges};
pub use joints::{Joint, JointAngles, Joints};
pub use kinematics::{LegGeometry, Point};
