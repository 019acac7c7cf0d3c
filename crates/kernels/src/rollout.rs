//! The batched rollout bodies and their per-instruction-set entry points.

use cpg::{CpgKind, HopfBatch, LegCpg, LegCpgLanes, OscillatorBatch, RowatSelverstonBatch, Senses};
use dynamics::{Bench, DynamicsLanes};
use joints::{JointAngles, Joints};
use kinematics::{LegGeometry, LegLanes};
use lanes::{Lane, LaneMask};

use crate::costs::{CostLanes, Costs};
use crate::descriptors::{Descriptors, TallyLanes};
use crate::kernel::{Backend, Kernel};

/// The most lanes any kernel has.
pub const MAX_LANES: usize = 32;

/// The plant a batch steps.
#[derive(Debug, Clone, Copy, PartialEq)]
// Copy and held by value: boxing would allocate.
#[allow(clippy::large_enum_variant)]
pub enum Plant {
    /// The kinematic leg.
    Kinematic,
    /// The kinetic model of `bench`, `substeps` internal steps per `dt`.
    Dynamic {
        /// The bench (validated at `dt` by the caller).
        bench: Bench,
        /// Internal steps per `dt`.
        substeps: u32,
    },
}

/// What a rollout needs of the simulator's settings (`gait::Simulator` builds it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spec {
    /// The leg's geometry (the kinematic plant's, and the foot's of the dynamic one).
    pub leg: LegGeometry,
    /// The plant.
    pub plant: Plant,
    /// The time step (s).
    pub dt: f64,
    /// Steps per rollout (samples `k = 0..=steps`).
    pub steps: u64,
    /// J2's weight on the energy.
    pub energy_weight: f64,
    /// The joints' upper bounds as constraints, if the robot has them.
    pub joint_max: Option<JointAngles>,
    /// The hips' offsets on the carriage of a two-leg robot (m; unused for one leg).
    pub hip_x: [f64; 2],
}

/// One genome of a two-leg robot as its batch needs it: the first leg's CPGs, the second's
/// (pulses lagged by the phase), and the synaptic weight between them.
#[derive(Debug, Clone, Copy)]
pub struct LegPair {
    /// The first leg's CPGs.
    pub first: LegCpg,
    /// The second leg's CPGs.
    pub second: LegCpg,
    /// Each neuron gets `coupling · V` of the other leg's neuron of its joint.
    pub coupling: f64,
}

/// A lane whose state stopped being finite, at this step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Diverged {
    /// The step at which it stopped being finite.
    pub step: u64,
}

/// One lane's result.
pub type Outcome = Result<Costs, Diverged>;

type Out = [Outcome; MAX_LANES];

/// Scores `cpgs` (at most `kernel.lanes()`, lane `i` is `cpgs[i]`) as one batch on `kernel`,
/// writing `out[i]` for each; lanes past `cpgs.len()` repeat its last CPGs and their results
/// are dropped.
///
/// Returns `false`, writing nothing, where no kernel batches these CPGs: Matsuoka CPGs, a
/// batch of mixed kinds, Hopf CPGs on a kernel other than [`Kernel::for_other_kinds`], or
/// CPGs that do not share one timing; the caller scores them one by one.
pub fn score(kernel: Kernel, spec: &Spec, cpgs: &[LegCpg], out: &mut [Outcome]) -> bool {
    score_tallied(kernel, spec, cpgs, out, None)
}

/// [`score`] that also tallies each lane's gait descriptors in the same pass, writing
/// `descriptors[i]` beside `out[i]` (meaningful where `out[i]` is `Ok`); the costs are the
/// same bits as [`score`]'s.
pub fn score_described(
    kernel: Kernel,
    spec: &Spec,
    cpgs: &[LegCpg],
    out: &mut [Outcome],
    descriptors: &mut [Descriptors],
) -> bool {
    let mut tally = TallyLanes::new(spec.dt, cpgs.len());
    let done = score_tallied(kernel, spec, cpgs, out, Some(&mut tally));
    if done {
        tally.write(descriptors);
    }
    done
}

fn score_tallied(
    kernel: Kernel,
    spec: &Spec,
    cpgs: &[LegCpg],
    out: &mut [Outcome],
    tally: Option<&mut TallyLanes>,
) -> bool {
    let Some(first) = cpgs.first() else {
        return true;
    };
    if cpgs.len() > kernel.lanes || cpgs.iter().any(|c| c.kind() != first.kind()) {
        return false;
    }
    let mut all = [Ok(Costs::default()); MAX_LANES];
    let done = match first.kind() {
        CpgKind::RowatSelverston => rowat_selverston(kernel, spec, cpgs, &mut all, tally),
        CpgKind::Hopf if Some(kernel) == Kernel::for_other_kinds() => {
            other::<Hopf>(kernel, spec, cpgs, &mut all, tally)
        }
        _ => false,
    };
    if done {
        for (slot, result) in out.iter_mut().zip(&all[..cpgs.len()]) {
            *slot = *result;
        }
    }
    done
}

/// [`score`] for a two-leg robot: lane `i` is `pairs[i]`, both legs' CPGs stepped together
/// and coupled as `gait`'s two-leg walker steps them, on the two-leg plant (the kinematic
/// carrier rule or the two-leg kinetic model). Rowat-Selverston CPGs on the narrow kernel
/// of an instruction set only ([`Kernel::narrow`]): `false`, writing nothing, for any other
/// kernel or kind, which the caller scores one by one.
pub fn score_two_legs(kernel: Kernel, spec: &Spec, pairs: &[LegPair], out: &mut [Outcome]) -> bool {
    score_two_legs_tallied(kernel, spec, pairs, out, None)
}

/// [`score_two_legs`] that also tallies each lane's gait descriptors in the same pass, as
/// [`score_described`] does.
pub fn score_two_legs_described(
    kernel: Kernel,
    spec: &Spec,
    pairs: &[LegPair],
    out: &mut [Outcome],
    descriptors: &mut [Descriptors],
) -> bool {
    let mut tally = TallyLanes::new(spec.dt, pairs.len());
    let done = score_two_legs_tallied(kernel, spec, pairs, out, Some(&mut tally));
    if done {
        tally.write(descriptors);
    }
    done
}

fn score_two_legs_tallied(
    kernel: Kernel,
    spec: &Spec,
    pairs: &[LegPair],
    out: &mut [Outcome],
    tally: Option<&mut TallyLanes>,
) -> bool {
    let Some(first) = pairs.first() else {
        return true;
    };
    let kind = first.first.kind();
    if kernel.narrow() != kernel
        || kind != CpgKind::RowatSelverston
        || pairs.len() > kernel.lanes
        || pairs
            .iter()
            .any(|p| p.first.kind() != kind || p.second.kind() != kind)
    {
        return false;
    }
    let mut all = [Ok(Costs::default()); MAX_LANES];
    type K = RowatSelverston;
    #[allow(unsafe_code)]
    let done = match kernel.backend {
        #[cfg(any(cpgwalk_all_kernels, not(target_arch = "x86_64")))]
        Backend::Portable => two_legs::<lanes::Lanes<4>, K>((), spec, pairs, &mut all, tally),
        // SAFETY (both arms): the token proves this machine has the instruction set the
        // function is compiled for.
        #[cfg(target_arch = "x86_64")]
        Backend::Avx2(t) => unsafe {
            x86::avx2_two_legs::<lanes::Avx2<1>, K>(t, spec, pairs, &mut all, tally)
        },
        #[cfg(target_arch = "x86_64")]
        Backend::Avx512(t) => unsafe {
            x86::avx512_two_legs::<lanes::Avx512<1>, K>(t, spec, pairs, &mut all, tally)
        },
        #[allow(unreachable_patterns)]
        _ => false,
    };
    if done {
        for (slot, result) in out.iter_mut().zip(&all[..pairs.len()]) {
            *slot = *result;
        }
    }
    done
}

/// A kind of CPG as a batch steps it: its oscillators' batch at any lane type.
trait Kind {
    type Batch<L: Lane>: OscillatorBatch<L>;
}

struct RowatSelverston;
struct Hopf;

impl Kind for RowatSelverston {
    type Batch<L: Lane> = RowatSelverstonBatch<L>;
}
impl Kind for Hopf {
    type Batch<L: Lane> = HopfBatch<L>;
}

/// [`rollout`] for Rowat-Selverston CPGs on the kernel's lane type.
#[allow(unsafe_code)]
fn rowat_selverston(
    kernel: Kernel,
    spec: &Spec,
    cpgs: &[LegCpg],
    out: &mut Out,
    tally: Option<&mut TallyLanes>,
) -> bool {
    type K = RowatSelverston;
    match (kernel.backend, kernel.lanes) {
        #[cfg(any(cpgwalk_all_kernels, not(target_arch = "x86_64")))]
        (Backend::Portable, 4) => rollout::<lanes::Lanes<4>, K>((), spec, cpgs, out, tally),
        #[cfg(cpgwalk_all_kernels)]
        (Backend::Portable, 1) => rollout::<lanes::Lanes<1>, K>((), spec, cpgs, out, tally),
        #[cfg(cpgwalk_all_kernels)]
        (Backend::Portable, 2) => rollout::<lanes::Lanes<2>, K>((), spec, cpgs, out, tally),
        #[cfg(cpgwalk_all_kernels)]
        (Backend::Portable, 8) => rollout::<lanes::Lanes<8>, K>((), spec, cpgs, out, tally),
        #[cfg(cpgwalk_all_kernels)]
        (Backend::Portable, 16) => rollout::<lanes::Lanes<16>, K>((), spec, cpgs, out, tally),
        // SAFETY (every arm below): the token proves this machine has the instruction set
        // the function is compiled for.
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx2(t), 4) => unsafe {
            x86::avx2::<lanes::Avx2<1>, K>(t, spec, cpgs, out, tally)
        },
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx2(t), 16) => unsafe {
            x86::avx2::<lanes::Avx2<4>, K>(t, spec, cpgs, out, tally)
        },
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx512(t), 8) => unsafe {
            x86::avx512::<lanes::Avx512<1>, K>(t, spec, cpgs, out, tally)
        },
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx512(t), 32) => unsafe {
            x86::avx512::<lanes::Avx512<4>, K>(t, spec, cpgs, out, tally)
        },
        // Cannot happen: `Kernel::new` builds only the lane counts above.
        _ => false,
    }
}

/// [`rollout`] for the other batched kinds: on [`Kernel::for_other_kinds`] only.
#[allow(unsafe_code)]
fn other<K: Kind>(
    kernel: Kernel,
    spec: &Spec,
    cpgs: &[LegCpg],
    out: &mut Out,
    tally: Option<&mut TallyLanes>,
) -> bool {
    match (kernel.backend, kernel.lanes) {
        #[cfg(not(target_arch = "x86_64"))]
        (Backend::Portable, 4) => rollout::<lanes::Lanes<4>, K>((), spec, cpgs, out, tally),
        // SAFETY: the token proves this machine has the instruction set the function is
        // compiled for.
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx2(t), 4) => unsafe {
            x86::avx2::<lanes::Avx2<1>, K>(t, spec, cpgs, out, tally)
        },
        _ => false,
    }
}

/// [`rollout`] compiled with AVX2 or AVX-512F enabled, so the intrinsics inline.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Kind, LegCpg, LegPair, Out, Spec, TallyLanes, rollout, two_legs};
    use lanes::{Avx2Token, Avx512Token, Lane};

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn avx2<L: Lane<Token = Avx2Token>, K: Kind>(
        t: Avx2Token,
        spec: &Spec,
        cpgs: &[LegCpg],
        out: &mut Out,
        tally: Option<&mut TallyLanes>,
    ) -> bool {
        rollout::<L, K>(t, spec, cpgs, out, tally)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn avx2_two_legs<L: Lane<Token = Avx2Token>, K: Kind>(
        t: Avx2Token,
        spec: &Spec,
        pairs: &[LegPair],
        out: &mut Out,
        tally: Option<&mut TallyLanes>,
    ) -> bool {
        two_legs::<L, K>(t, spec, pairs, out, tally)
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn avx512_two_legs<L: Lane<Token = Avx512Token>, K: Kind>(
        t: Avx512Token,
        spec: &Spec,
        pairs: &[LegPair],
        out: &mut Out,
        tally: Option<&mut TallyLanes>,
    ) -> bool {
        two_legs::<L, K>(t, spec, pairs, out, tally)
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn avx512<L: Lane<Token = Avx512Token>, K: Kind>(
        t: Avx512Token,
        spec: &Spec,
        cpgs: &[LegCpg],
        out: &mut Out,
        tally: Option<&mut TallyLanes>,
    ) -> bool {
        rollout::<L, K>(t, spec, cpgs, out, tally)
    }
}

/// Steps the CPGs run ahead of the leg in [`rollout_kinematic`].
const BLOCK: usize = 32;

/// The rollout without samples of the CPG pairs of one simulator at once (lane `i` is
/// `cpgs[i]`, its result `out[i]`), on the spec's plant; `false` if they cannot be one batch.
#[inline(always)]
fn rollout<L: Lane, K: Kind>(
    token: L::Token,
    spec: &Spec,
    cpgs: &[LegCpg],
    out: &mut Out,
    tally: Option<&mut TallyLanes>,
) -> bool {
    // `None`: CPGs of another kind, or not sharing one timing (cannot happen for one
    // simulator's CPGs).
    let Some(cpg) = LegCpgLanes::<L, K::Batch<L>>::new(token, cpgs) else {
        return false;
    };
    // Closed loop when any lane has feedback (the others' zero gains give their open-loop
    // bits); open loop on the fast paths.
    let fed = cpgs.iter().any(LegCpg::has_feedback);
    match spec.plant {
        Plant::Kinematic if fed => rollout_kinematic_fed(token, spec, cpg, cpgs.len(), out, tally),
        Plant::Kinematic => rollout_kinematic(token, spec, cpg, cpgs.len(), out, tally),
        Plant::Dynamic { bench, substeps } => {
            return rollout_dynamic::<L, K::Batch<L>>(
                token,
                spec,
                cpg,
                cpgs.len(),
                out,
                &bench,
                substeps,
                fed,
                tally,
            );
        }
    }
    true
}

/// The kinematic leg's batched rollout.
#[inline(always)]
fn rollout_kinematic<L: Lane, O: OscillatorBatch<L>>(
    token: L::Token,
    spec: &Spec,
    mut cpg: LegCpgLanes<L, O>,
    count: usize,
    out: &mut Out,
    mut tally: Option<&mut TallyLanes>,
) {
    let mut leg = LegLanes::<L>::new(token, spec.leg);
    let v = cpg.output();
    let start = leg.step(v.hip, v.knee);
    if let Some(t) = tally.as_deref_mut() {
        t.push::<L>(start.stance, start.x_b);
    }
    let mut costs = CostLanes::new(start.x_b, 0.0).with_joint_max(spec.joint_max);
    // The first step at which each lane's state stopped being finite (0: never).
    let mut diverged = [0_u64; MAX_LANES];
    let lanes = L::LANES.min(count);
    // The CPGs run a block of steps ahead of the leg: the two are independent chains of
    // dependent operations, and stepping them in separate loops lets the processor overlap
    // the leg's steps with each other instead of waiting on each CPG step's latency.
    let mut commands = [(v.hip, v.knee); BLOCK];
    let mut left = spec.steps;
    while left > 0 {
        let n = left.min(BLOCK as u64) as usize;
        for command in &mut commands[..n] {
            cpg.step();
            let v = cpg.output();
            let finite = cpg.is_finite();
            if !finite.all() {
                mark_diverged(finite, cpg.steps(), &mut diverged[..lanes]);
            }
            *command = (v.hip, v.knee);
        }
        if diverged[..lanes].iter().all(|&at| at != 0) {
            break;
        }
        for &(hip, knee) in &commands[..n] {
            let pose = leg.step(hip, knee);
            costs.add(pose.hip, pose.knee, pose.x_b);
            if let Some(t) = tally.as_deref_mut() {
                t.push::<L>(pose.stance, pose.x_b);
            }
        }
        left -= n as u64;
    }
    finish(spec, &costs, &diverged[..lanes], out);
}

/// The kinematic leg's batched rollout with feedback: step by step, each CPG step fed what
/// the leg sensed at the sample before (its stance as the load, its actual angles).
#[inline(always)]
fn rollout_kinematic_fed<L: Lane, O: OscillatorBatch<L>>(
    token: L::Token,
    spec: &Spec,
    mut cpg: LegCpgLanes<L, O>,
    count: usize,
    out: &mut Out,
    mut tally: Option<&mut TallyLanes>,
) {
    let mut leg = LegLanes::<L>::new(token, spec.leg);
    let v = cpg.output();
    let mut pose = leg.step(v.hip, v.knee);
    if let Some(t) = tally.as_deref_mut() {
        t.push::<L>(pose.stance, pose.x_b);
    }
    let mut costs = CostLanes::new(pose.x_b, 0.0).with_joint_max(spec.joint_max);
    let mut diverged = [0_u64; MAX_LANES];
    let lanes = L::LANES.min(count);
    let (one, zero) = (pose.x_b.splat(1.0), pose.x_b.splat(0.0));
    let dt = pose.x_b.splat(spec.dt);
    let mut speed = zero;
    for _ in 0..spec.steps {
        let senses = Senses {
            load: L::select(pose.stance, one, zero),
            angles: Joints {
                hip: pose.hip,
                knee: pose.knee,
            },
            speed,
        };
        cpg.step_fed(&senses);
        let v = cpg.output();
        let finite = cpg.is_finite();
        if !finite.all() && mark_diverged(finite, cpg.steps(), &mut diverged[..lanes]) {
            break;
        }
        let x_b = pose.x_b;
        pose = leg.step(v.hip, v.knee);
        speed = (pose.x_b - x_b) / dt;
        costs.add(pose.hip, pose.knee, pose.x_b);
        if let Some(t) = tally.as_deref_mut() {
            t.push::<L>(pose.stance, pose.x_b);
        }
    }
    finish(spec, &costs, &diverged[..lanes], out);
}

/// Records `step` for each lane that is not finite and had not diverged before; whether
/// every lane has now diverged.
#[inline(always)]
fn mark_diverged<M: LaneMask>(finite: M, step: u64, diverged: &mut [u64]) -> bool {
    for (i, at) in diverged.iter_mut().enumerate() {
        if !finite.lane(i) && *at == 0 {
            *at = step;
        }
    }
    diverged.iter().all(|&at| at != 0)
}

/// Each lane's costs, or its divergence.
fn finish<L: Lane>(spec: &Spec, costs: &CostLanes<L>, diverged: &[u64], out: &mut Out) {
    for (i, (slot, &at)) in out.iter_mut().zip(diverged).enumerate() {
        *slot = match at {
            0 => Ok(costs.costs(i, spec.energy_weight)),
            step => Err(Diverged { step }),
        };
    }
}

/// The dynamic model's batched rollout: step by step, as the scalar rollout with the
/// dynamic plant (each dynamic step is 8 internal steps at 1 ms, so the CPGs need not run
/// ahead); `fed`, each CPG step fed what the leg sensed at the sample before (the normal
/// force over the weight, the actual angles). `false` if the bench does not build at `dt`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rollout_dynamic<L: Lane, O: OscillatorBatch<L>>(
    token: L::Token,
    spec: &Spec,
    mut cpg: LegCpgLanes<L, O>,
    count: usize,
    out: &mut Out,
    bench: &Bench,
    substeps: u32,
    fed: bool,
    mut tally: Option<&mut TallyLanes>,
) -> bool {
    let Ok(mut leg) = DynamicsLanes::<L>::new(token, bench, spec.dt, substeps) else {
        // Cannot happen (the simulator validated the bench at this dt).
        return false;
    };
    let start = leg.q();
    // Sample 0 is the start pose at rest, before any contact force: no foot in stance.
    let airborne = start[0].lt(start[0]);
    if let Some(t) = tally.as_deref_mut() {
        t.push::<L>(airborne, start[0]);
    }
    let mut costs =
        CostLanes::new(start[0], dynamics::MAX_STOP_OVERTRAVEL).with_joint_max(spec.joint_max);
    let mut diverged = [0_u64; MAX_LANES];
    let lanes = L::LANES.min(count);
    // `fsr_gain / weight`: the sensed load per newton (`1 / weight` at the nominal gain).
    let inv_weight = bench.load_per_newton();
    let mut senses = Senses {
        load: start[0].splat(0.0),
        angles: Joints {
            hip: start[1],
            knee: start[2],
        },
        speed: start[0].splat(0.0),
    };
    for _ in 0..spec.steps {
        if fed {
            cpg.step_fed(&senses);
        } else {
            cpg.step();
        }
        let v = cpg.output();
        let step = leg.step(v.hip, v.knee);
        if fed {
            senses = Senses {
                load: step.normal * inv_weight,
                angles: Joints {
                    hip: step.q[1],
                    knee: step.q[2],
                },
                speed: step.v[0],
            };
        }
        let finite = cpg.is_finite() & leg.is_finite();
        if !finite.all() && mark_diverged(finite, cpg.steps(), &mut diverged[..lanes]) {
            break;
        }
        costs.add(step.q[1], step.q[2], step.q[0]);
        if let Some(t) = tally.as_deref_mut() {
            t.push::<L>(step.stance, step.q[0]);
        }
    }
    finish(spec, &costs, &diverged[..lanes], out);
    true
}

/// Each leg's CPGs, coupled (`w` times the other leg's outputs before the step), on each leg's
/// senses or open loop. A function, not a closure: called from both plants' loops, a closure
/// was left out of line, where every intrinsic in it became a call.
#[inline(always)]
fn step_pair<L: Lane, O: OscillatorBatch<L>>(
    a: &mut LegCpgLanes<L, O>,
    b: &mut LegCpgLanes<L, O>,
    w: L,
    senses: Option<[Senses<L>; 2]>,
) {
    let (va, vb) = (a.output(), b.output());
    let into_a = Joints {
        hip: w * vb.hip,
        knee: w * vb.knee,
    };
    let into_b = Joints {
        hip: w * va.hip,
        knee: w * va.knee,
    };
    match senses {
        Some([sa, sb]) => {
            a.step_fed_coupled(&sa, into_a);
            b.step_fed_coupled(&sb, into_b);
        }
        None => {
            a.step_coupled(into_a);
            b.step_coupled(into_b);
        }
    }
}

/// The two-leg batched rollout, step by step as `gait`'s two-leg walker: both legs' CPGs
/// stepped on each other's outputs before the step (`LegCpg::step_pair`) and, when any lane
/// has feedback, on what each leg sensed at the sample before; then the plant on their new
/// outputs. `false` if the pairs cannot be one batch.
#[inline(always)]
fn two_legs<L: Lane, K: Kind>(
    token: L::Token,
    spec: &Spec,
    pairs: &[LegPair],
    out: &mut Out,
    mut tally: Option<&mut TallyLanes>,
) -> bool {
    let mut firsts = [pairs[0].first; MAX_LANES];
    let mut seconds = [pairs[0].second; MAX_LANES];
    for (i, p) in pairs.iter().enumerate() {
        firsts[i] = p.first;
        seconds[i] = p.second;
    }
    let n = pairs.len();
    let (Some(mut a), Some(mut b)) = (
        LegCpgLanes::<L, K::Batch<L>>::new(token, &firsts[..n]),
        LegCpgLanes::<L, K::Batch<L>>::new(token, &seconds[..n]),
    ) else {
        return false;
    };
    let last = n - 1;
    let w = L::from_fn(token, |i| pairs[i.min(last)].coupling);
    let fed = pairs.iter().any(|p| p.first.has_feedback());
    let lanes = L::LANES.min(n);
    let mut diverged = [0_u64; MAX_LANES];
    match spec.plant {
        Plant::Kinematic => {
            let mut legs = kinematics::TwoLegLanes::<L>::new(token, spec.leg, spec.hip_x);
            let (va, vb) = (a.output(), b.output());
            let [mut pa, mut pb] = legs.step([(va.hip, va.knee), (vb.hip, vb.knee)]);
            if let Some(t) = tally.as_deref_mut() {
                t.push_two::<L>([pa.stance, pb.stance], pa.x_b);
            }
            let mut costs = CostLanes::new(pa.x_b, 0.0).with_joint_max(spec.joint_max);
            let (one, zero) = (pa.x_b.splat(1.0), pa.x_b.splat(0.0));
            let dt = pa.x_b.splat(spec.dt);
            let mut speed = zero;
            for _ in 0..spec.steps {
                let senses = fed.then(|| {
                    let sense = |p: &kinematics::PoseLanes<L>| Senses {
                        load: L::select(p.stance, one, zero),
                        angles: Joints {
                            hip: p.hip,
                            knee: p.knee,
                        },
                        speed,
                    };
                    [sense(&pa), sense(&pb)]
                });
                step_pair(&mut a, &mut b, w, senses);
                let ok = a.is_finite() & b.is_finite();
                if !ok.all() && mark_diverged(ok, a.steps(), &mut diverged[..lanes]) {
                    break;
                }
                let (va, vb) = (a.output(), b.output());
                let x_b = pa.x_b;
                [pa, pb] = legs.step([(va.hip, va.knee), (vb.hip, vb.knee)]);
                speed = (pa.x_b - x_b) / dt;
                costs.add(pa.hip, pa.knee, pa.x_b);
                costs.add_joints(pb.hip, pb.knee);
                if let Some(t) = tally.as_deref_mut() {
                    t.push_two::<L>([pa.stance, pb.stance], pa.x_b);
                }
            }
            finish(spec, &costs, &diverged[..lanes], out);
        }
        Plant::Dynamic { bench, substeps } => {
            let Ok(mut legs) = dynamics::TwoLegDynamicsLanes::<L>::new(
                token, &bench, spec.hip_x, spec.dt, substeps,
            ) else {
                return false;
            };
            let q = legs.q();
            // Sample 0 is the start pose at rest, before any contact force: no foot in stance.
            let airborne = q[0].lt(q[0]);
            if let Some(t) = tally.as_deref_mut() {
                t.push_two::<L>([airborne, airborne], q[0]);
            }
            let mut costs =
                CostLanes::new(q[0], dynamics::MAX_STOP_OVERTRAVEL).with_joint_max(spec.joint_max);
            let inv_weight = 1.0 / legs.weight();
            let zero = q[0].splat(0.0);
            let rest = |hip: L, knee: L| Senses {
                load: zero,
                angles: Joints { hip, knee },
                speed: zero,
            };
            let mut senses = [rest(q[1], q[2]), rest(q[3], q[4])];
            for _ in 0..spec.steps {
                step_pair(&mut a, &mut b, w, fed.then_some(senses));
                let (va, vb) = (a.output(), b.output());
                let [sa, sb] = legs.step([(va.hip, va.knee), (vb.hip, vb.knee)]);
                let q = legs.q();
                if fed {
                    let sense = |s: &dynamics::StepLanes<L>, hip: L, knee: L| Senses {
                        load: s.normal * inv_weight,
                        angles: Joints { hip, knee },
                        speed: s.v[0],
                    };
                    senses = [sense(&sa, q[1], q[2]), sense(&sb, q[3], q[4])];
                }
                let ok = a.is_finite() & b.is_finite() & legs.is_finite();
                if !ok.all() && mark_diverged(ok, a.steps(), &mut diverged[..lanes]) {
                    break;
                }
                costs.add(q[1], q[2], q[0]);
                costs.add_joints(q[3], q[4]);
                if let Some(t) = tally.as_deref_mut() {
                    t.push_two::<L>([sa.stance, sb.stance], q[0]);
                }
            }
            finish(spec, &costs, &diverged[..lanes], out);
        }
    }
    true
}
