//! The simulator: validated settings, and the rollout of a genome that streams samples to a
//! sink and accumulates the costs.

use cpg::{CpgKind, LegCpg, Oscillator, PulseTrain};
use dynamics::{DynamicLeg, DynamicTwoLegs, DynamicsError};
use joints::{Joint, Joints};
use kinematics::Leg;

use kernels::Plant;

use crate::costs::{CostAccumulator, Costs};
use crate::error::GaitError;
use crate::genome::{Genome, JointGenes};
use crate::limits;
use crate::robot::{Coupling, Phase};
use crate::settings::{Model, Settings};
use crate::walker::{RobotCpgs, Sample, Walker};
use kernels::{DescriptorTally, Descriptors};
use kinematics::LegPose;

/// Where a rollout sends its samples. Implement it to keep a trace; `()` keeps nothing.
///
/// The rollout calls it through `&mut dyn SampleSink`, so the model's loop is compiled once
/// for every sink ([`Simulator::score`] has its own copy, which builds no samples).
pub trait SampleSink {
    /// Receives sample `k` (called for `k = 0..=N` in order).
    fn push(&mut self, sample: &Sample);
}

/// The sink that keeps nothing ([`Simulator::score`] skips building the samples instead).
impl SampleSink for () {
    #[inline]
    fn push(&mut self, _: &Sample) {}
}

impl<S: SampleSink + ?Sized> SampleSink for &mut S {
    #[inline]
    fn push(&mut self, sample: &Sample) {
        (**self).push(sample);
    }
}

/// How the rollout loop treats samples. The loop is compiled for two of them only: no
/// samples (cost-only scoring, which skips building them, so it pays only for the costs)
/// and any [`SampleSink`] behind a `dyn` reference.
pub(crate) trait Samples {
    /// Whether samples are built at all.
    const KEEP: bool;
    /// Receives a sample (only called when `KEEP`).
    fn push(&mut self, sample: &Sample);
    /// Receives every sample's poses, whether or not `KEEP` (the descriptors' tally).
    #[inline(always)]
    fn tally(&mut self, _first: &LegPose, _second: Option<&LegPose>) {}
}

/// Cost-only scoring that tallies the gait descriptors in the same pass.
pub(crate) struct Tallied<'a>(pub(crate) &'a mut DescriptorTally);

impl Samples for Tallied<'_> {
    const KEEP: bool = false;
    #[inline(always)]
    fn push(&mut self, _: &Sample) {}
    #[inline(always)]
    fn tally(&mut self, first: &LegPose, second: Option<&LegPose>) {
        match second {
            None => self.0.push(first.stance, first.x_b),
            Some(s) => self.0.push_two(first.stance, s.stance, first.x_b),
        }
    }
}

/// Cost-only scoring.
pub(crate) struct NoSamples;

impl Samples for NoSamples {
    const KEEP: bool = false;
    #[inline(always)]
    fn push(&mut self, _: &Sample) {}
}

/// Samples to a sink object.
pub(crate) struct ToSink<'a>(&'a mut dyn SampleSink);

impl Samples for ToSink<'_> {
    const KEEP: bool = true;
    #[inline(always)]
    fn push(&mut self, sample: &Sample) {
        self.0.push(sample);
    }
}

/// The one gait simulator. The GA scores with it; the CLI, Python and the bench run it.
///
/// ```
/// use gait::{Genome, Settings, Simulator};
/// let sim = Simulator::new(Settings::default())?;
/// let costs = sim.score(&Genome::EXAMPLE)?;
/// assert!(costs.j1.is_finite());
/// assert_eq!(costs.j1, sim.score(&Genome::EXAMPLE)?.j1); // deterministic to the bit
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Simulator {
    settings: Settings,
    steps: u64,
    timing: PulseTrain,
    plant: Plant,
}

impl Simulator {
    /// Validates the settings.
    ///
    /// # Errors
    /// [`GaitError::Setting`] naming the first invalid field.
    pub fn new(settings: Settings) -> Result<Self, GaitError> {
        let steps = settings.validate()?;
        let timing = PulseTrain::from_seconds(
            0.0,
            settings.pulse_period,
            settings.pulse_width,
            settings.dt,
        )
        .map_err(|_| GaitError::Setting {
            field: "pulse_period",
            value: settings.pulse_period,
            expected: "must be a positive whole number of dt steps",
        })?;
        let plant = match settings.model {
            Model::Kinematic => Plant::Kinematic,
            Model::Dynamic => {
                let bench = settings.bench();
                let substeps = dynamics::substeps_for(settings.dt);
                let built = if settings.robot.is_one_leg() {
                    DynamicLeg::new((), &bench, settings.dt, substeps).map(|_| ())
                } else {
                    DynamicTwoLegs::new((), &bench, hip_x(&settings), settings.dt, substeps)
                        .map(|_| ())
                };
                built.map_err(|e| match e {
                    DynamicsError::Bench(e) => GaitError::Bench(e),
                    DynamicsError::Step { dt, .. } => GaitError::Setting {
                        field: "dt",
                        value: dt,
                        expected: "must be a positive finite number of seconds",
                    },
                    DynamicsError::Frame { frame, .. } => GaitError::Setting {
                        field: "bench.servo.frame",
                        value: frame,
                        expected: "must be a whole number of the dynamic model's internal \
                                   steps (dt / substeps, 1/8 ms at dt = 1 ms)",
                    },
                    DynamicsError::Latency { latency, .. } => GaitError::Setting {
                        field: "bench.servo.latency",
                        value: latency,
                        expected: "must be a whole number of the dynamic model's internal \
                                   steps (1/8 ms at dt = 1 ms) and at most 15 servo frames",
                    },
                    DynamicsError::OneSidedTwoLegs => GaitError::TwoLegsOneSided,
                    DynamicsError::HipX { value } => GaitError::Setting {
                        field: "robot.legs.hip_x",
                        value,
                        expected: "must be finite",
                    },
                })?;
                Plant::Dynamic { bench, substeps }
            }
        };
        Ok(Self {
            settings,
            steps,
            timing,
            plant,
        })
    }

    /// The plant, for the batched kernels.
    pub(crate) fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Whether the plant is the dynamic model (its samples carry [`crate::DynamicState`],
    /// its traces and CSVs the dynamic columns).
    pub fn is_dynamic(&self) -> bool {
        matches!(self.plant, Plant::Dynamic { .. })
    }

    /// An empty trace with room for every sample of a rollout, with the columns of this
    /// simulator's model.
    #[cfg(feature = "std")]
    pub fn trace_buffer(&self) -> crate::Trace {
        let n = usize::try_from(self.steps).unwrap_or(0).saturating_add(1);
        crate::Trace::with_columns(n, self.is_dynamic(), !self.settings.robot.is_one_leg())
    }

    /// The tolerance (rad) of the constraints `theta2, theta3 >= 0` on the actual angles: 0
    /// in the kinematic model, the stops' compliance in the dynamic one.
    pub fn constraint_tolerance(&self) -> f64 {
        constraint_tolerance(self.is_dynamic())
    }

    /// The internal steps the dynamic model takes per `dt` (`None` for the kinematic model).
    pub fn substeps(&self) -> Option<u32> {
        match self.plant {
            Plant::Kinematic => None,
            Plant::Dynamic { substeps, .. } => Some(substeps),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The number of steps `N` (samples are `k = 0..=N`).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The CPG pair a genome describes, at rest.
    ///
    /// # Errors
    /// [`GaitError::Gene`] or [`GaitError::Amplitude`] naming the invalid gene,
    /// [`GaitError::GeneOutOfRange`] outside [`GENE_LIMITS`](crate::limits::GENE_LIMITS), and
    /// [`GaitError::Stiff`] for a neuron RK4 cannot follow at this `dt`,
    /// [`GaitError::Feedback`] for a feedback gain out of range.
    pub fn cpg(&self, genome: &Genome) -> Result<LegCpg, GaitError> {
        let dt = self.settings.dt;
        let oscillator = |joint, g: &JointGenes| {
            if !g.a.is_finite() {
                return Err(GaitError::Amplitude { joint, value: g.a });
            }
            let [_, rest @ ..] = g.to_array();
            let oscillator = Oscillator::from_genes(genome.cpg, rest)
                .map_err(|source| GaitError::Gene { joint, source })?;
            check_limits(genome.cpg, joint, g, dt)?;
            Ok(oscillator)
        };
        let oscillators = Joints {
            hip: oscillator(Joint::Hip, &genome.hip)?,
            knee: oscillator(Joint::Knee, &genome.knee)?,
        };
        let pulses = Joints {
            hip: self.timing.with_amplitude(genome.hip.a),
            knee: self.timing.with_amplitude(genome.knee.a),
        };
        let cpg = LegCpg::from_oscillators(oscillators, pulses, self.settings.dt);
        Ok(cpg.with_feedback(genome.feedback)?)
    }

    /// The CPGs of every leg of the robot: [`Simulator::cpg`] for the first; for a second
    /// leg the same CPGs with the pulses lagged by the controller's phase (fixed, or the
    /// genome's `legs.phase`) and the genome's `legs.coupling` as the synaptic weight when
    /// the controller couples the legs.
    ///
    /// # Errors
    /// As [`Simulator::cpg`], and [`GaitError::LegGene`] for a two-leg gene out of range.
    pub fn robot_cpgs(&self, genome: &Genome) -> Result<RobotCpgs, GaitError> {
        let first = self.cpg(genome)?;
        let robot = &self.settings.robot;
        if robot.is_one_leg() {
            return Ok(RobotCpgs::one(first));
        }
        let controller = robot.controller();
        let phase = match controller.phase {
            Phase::Fixed(p) => p,
            Phase::Evolved => genome.legs.phase,
        };
        if !(0.0..1.0).contains(&phase) {
            return Err(GaitError::LegGene {
                gene: "legs.phase",
                value: phase,
                expected: "a fraction of the pulse period in [0, 1)",
            });
        }
        let coupling = match controller.coupling {
            Coupling::None => 0.0,
            Coupling::Synaptic => genome.legs.coupling,
        };
        if !(coupling.is_finite() && libm::fabs(coupling) <= limits::MAX_COUPLING) {
            return Err(GaitError::LegGene {
                gene: "legs.coupling",
                value: coupling,
                expected: "a finite synaptic weight within ±10",
            });
        }
        let period = first.pulses().hip.period_steps();
        let lag = libm::round(phase * period as f64) as u64;
        Ok(RobotCpgs {
            first,
            second: Some((first.with_pulse_lag(lag), coupling)),
        })
    }

    /// A walker for the genome at sample 0.
    ///
    /// # Errors
    /// As [`Simulator::cpg`], and [`GaitError::LegGene`] for a two-leg gene out of range.
    pub fn walker(&self, genome: &Genome) -> Result<Walker, GaitError> {
        Ok(self.start(self.robot_cpgs(genome)?))
    }

    /// The walker of the robot's CPGs at sample 0, on this simulator's plant.
    #[inline(always)]
    fn start(&self, controls: RobotCpgs) -> Walker {
        let cpg = controls.first;
        if let Some((second, coupling)) = controls.second {
            let hip_x = hip_x(&self.settings);
            if let Plant::Dynamic { bench, substeps } = self.plant {
                // Validated in `Simulator::new`; else the kinematic legs rather than a panic.
                if let Ok(legs) = DynamicTwoLegs::new((), &bench, hip_x, self.settings.dt, substeps)
                {
                    return Walker::dynamic_two_legs(
                        cpg,
                        second,
                        legs,
                        coupling,
                        self.settings.leg,
                    );
                }
            }
            let legs = kinematics::TwoLegs::new((), self.settings.leg, hip_x);
            return Walker::two_legs(cpg, second, legs, coupling);
        }
        match self.plant {
            Plant::Kinematic => Walker::new(cpg, Leg::new(self.settings.leg)),
            Plant::Dynamic { bench, substeps } => {
                match DynamicLeg::new((), &bench, self.settings.dt, substeps) {
                    Ok(leg) => {
                        Walker::dynamic(cpg, leg, self.settings.leg, bench.load_per_newton())
                    }
                    // Validated in `Simulator::new`; a kinematic leg rather than a panic.
                    Err(_) => Walker::new(cpg, Leg::new(self.settings.leg)),
                }
            }
        }
    }

    /// Simulates `genome` for the settings' duration, sending samples `k = 0..=N` to `sink`,
    /// and returns the costs over `k = 1..N`. Allocates nothing.
    ///
    /// # Errors
    /// Invalid genes, or [`GaitError::Diverged`] if the state stops being finite (the sink has
    /// then received the samples up to the one before).
    pub fn rollout<S: SampleSink>(&self, genome: &Genome, mut sink: S) -> Result<Costs, GaitError> {
        self.rollout_to(genome, &mut sink)
    }

    /// [`Simulator::rollout`] behind the sink object. Neither generic nor `#[inline]`, so it
    /// and the loop under it are compiled once, here, and not again in every crate that
    /// calls `rollout` with a sink of its own.
    fn rollout_to(&self, genome: &Genome, sink: &mut dyn SampleSink) -> Result<Costs, GaitError> {
        self.rollout_cpg(self.robot_cpgs(genome)?, ToSink(sink))
    }

    /// [`Simulator::score`] from the robot's CPGs.
    pub(crate) fn score_cpg(&self, cpgs: RobotCpgs) -> Result<Costs, GaitError> {
        self.rollout_cpg(cpgs, NoSamples)
    }

    /// The rollout, on the FMA copy of its loop where the machine has FMA (detected at run
    /// time, once per rollout), else on the portable one: the same bits either way.
    fn rollout_cpg<S: Samples>(&self, cpg: RobotCpgs, sink: S) -> Result<Costs, GaitError> {
        #[cfg(all(target_arch = "x86_64", feature = "std"))]
        if let Some(token) = lanes::FmaToken::detect() {
            return crate::batch::rollout_fma(token, self, cpg, sink);
        }
        self.rollout_loop(cpg, sink)
    }

    /// [`Simulator::rollout`] on the portable scalar path only (its fused multiply-adds
    /// through the C library's or libm's `fma`), never the FMA copy. For the tests that show
    /// the two give the same bits.
    ///
    /// # Errors
    /// As [`Simulator::rollout`].
    #[doc(hidden)]
    pub fn rollout_portable<S: SampleSink>(
        &self,
        genome: &Genome,
        mut sink: S,
    ) -> Result<Costs, GaitError> {
        self.rollout_loop(self.robot_cpgs(genome)?, ToSink(&mut sink))
    }

    /// The rollout loop, inlined into its callers so that the FMA copy
    /// (`batch::rollout_fma`) compiles it, and the model code under it, with FMA.
    #[inline(always)]
    pub(crate) fn rollout_loop<S: Samples>(
        &self,
        cpg: RobotCpgs,
        mut sink: S,
    ) -> Result<Costs, GaitError> {
        let mut walker = self.start(cpg);
        if S::KEEP {
            sink.push(&walker.sample());
        }
        sink.tally(&walker.pose(), walker.second_pose().as_ref());
        let mut costs = CostAccumulator::new(
            walker.pose().x_b,
            self.settings.energy_weight,
            self.constraint_tolerance(),
        )
        .with_joint_max(self.settings.robot.joint_max());
        for _ in 0..self.steps {
            let pose = walker.step();
            if !walker.is_finite() {
                return Err(GaitError::Diverged { step: walker.k() });
            }
            costs.add(&pose);
            let second = walker.second_pose();
            if let Some(second) = &second {
                costs.add_leg(second);
            }
            sink.tally(&pose, second.as_ref());
            if S::KEEP {
                sink.push(&walker.sample());
            }
        }
        Ok(costs.costs())
    }

    /// The costs of `genome`, without keeping a trace.
    ///
    /// # Errors
    /// As [`Simulator::rollout`].
    // Not `#[inline]`: the loop under it is compiled here only, not again in every caller's
    // crate (a call per 10 s rollout costs nothing).
    pub fn score(&self, genome: &Genome) -> Result<Costs, GaitError> {
        self.rollout_cpg(self.robot_cpgs(genome)?, NoSamples)
    }

    /// The costs of `genome` (the same bits as [`Simulator::score`]) and its gait
    /// descriptors, tallied in the same pass (`crate::Descriptor` picks one by name). They
    /// agree with what [`MetricsSink`](crate::MetricsSink) computes over the rollout's
    /// samples.
    ///
    /// # Errors
    /// As [`Simulator::rollout`].
    pub fn score_described(&self, genome: &Genome) -> Result<(Costs, Descriptors), GaitError> {
        self.score_cpg_described(self.robot_cpgs(genome)?)
    }

    /// [`Simulator::score_described`] from the robot's CPGs.
    pub(crate) fn score_cpg_described(
        &self,
        cpgs: RobotCpgs,
    ) -> Result<(Costs, Descriptors), GaitError> {
        let mut tally = DescriptorTally::new(self.settings.dt);
        let costs = self.rollout_cpg(cpgs, Tallied(&mut tally))?;
        Ok((costs, tally.descriptors()))
    }
}

/// The hips' offsets on the carriage of a two-leg robot (the second 0 for one leg).
pub(crate) fn hip_x(settings: &Settings) -> [f64; 2] {
    let hips = settings.robot.legs();
    [hips[0].hip_x, hips.get(1).map_or(0.0, |m| m.hip_x)]
}

/// [`Simulator::constraint_tolerance`] of a model.
pub(crate) fn constraint_tolerance(dynamic: bool) -> f64 {
    if dynamic {
        dynamics::MAX_STOP_OVERTRAVEL
    } else {
        0.0
    }
}

/// The genes of one joint against [`limits::gene_limits`] and RK4's stability at `dt`.
fn check_limits(cpg: CpgKind, joint: Joint, g: &JointGenes, dt: f64) -> Result<(), GaitError> {
    let limits = limits::gene_limits(cpg);
    let genes = g.to_array();
    for (limit, value) in limits.iter().zip(genes) {
        if !limit.contains(value) {
            return Err(GaitError::GeneOutOfRange {
                joint,
                gene: limit.name,
                value,
                min: limit.min,
                max: limit.max,
            });
        }
    }
    let (rate, gene) = limits::oscillator_rate(cpg, genes);
    let scaled = dt * rate;
    if scaled.is_nan() || scaled > limits::MAX_RK4_RATE {
        return Err(GaitError::Stiff {
            joint,
            gene: limits[gene].name,
            value: genes[gene],
            rate,
            dt,
        });
    }
    Ok(())
}
