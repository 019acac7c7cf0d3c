//! The batched rollout: genomes stepped together in SIMD lanes for cost-only scoring.
//!
//! [`Simulator::score_batch`] cuts a slice of genomes into batches of [`Kernel::lanes`],
//! steps each batch as one [`LegCpgLanes`] and one [`LegLanes`], and returns per genome the
//! same bits [`Simulator::score`] does: both run the same generic code, and its lane math
//! (`lanes`) uses only operations IEEE 754 rounds identically in scalar and vector registers.
//! The instruction set is chosen at run time ([`Kernel::detect`]); a kernel for AVX2 or
//! AVX-512 holds the `lanes` token that proves the machine has it.
//!
//! Rowat-Selverston CPGs run on the kernel asked for; Hopf CPGs on one kernel per machine
//! whatever the kernel asked for ([`Kernel::for_other_kinds`]: each kind's rollout is
//! compiled once per lane type, so one bounds the code and its build time), with the same
//! bits. Matsuoka CPGs are scored one genome at a time: batched, a step in which any lane
//! crosses the rectifier's kink is split for every lane, and a batch measured slower than the
//! scalar rollout (11.3 against 4.7 ms per 10 s rollout in one binary, `docs/feedback.md`).

use core::fmt;
use core::str::FromStr;

use cpg::{CpgKind, HopfBatch, LegCpg, LegCpgLanes, OscillatorBatch, RowatSelverstonBatch, Senses};
use dynamics::{Bench, DynamicsLanes};
use joints::Joints;
use kinematics::LegLanes;
use lanes::{Lane, LaneMask, Lanes};

use crate::costs::{CostLanes, Costs};
use crate::error::GaitError;
use crate::genome::Genome;
use crate::rollout::{Plant, Simulator};

/// The instruction set a batched kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Isa {
    /// The target's baseline (SSE2 on x86_64, NEON on aarch64): runs everywhere.
    Portable,
    /// x86_64 AVX2: four f64 lanes per instruction.
    Avx2,
    /// x86_64 AVX-512F: eight f64 lanes per instruction.
    Avx512,
}

impl Isa {
    /// Its name in kernel names (`portable`, `avx2`, `avx512`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Portable => "portable",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
        }
    }

    /// The lane counts compiled in for it.
    pub fn lane_counts(self) -> &'static [usize] {
        match self {
            Self::Portable => &[1, 2, 4, 8, 16],
            Self::Avx2 => &[4, 8, 16],
            Self::Avx512 => &[8, 16, 32],
        }
    }

    /// Whether this machine can run it (detected at run time with `std`, else from the
    /// compile-time target features).
    pub fn is_available(self) -> bool {
        Backend::of(self).is_some()
    }
}

/// An instruction set with the proof that this machine has it.
#[derive(Debug, Clone, Copy)]
enum Backend {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2(lanes::Avx2Token),
    #[cfg(target_arch = "x86_64")]
    Avx512(lanes::Avx512Token),
}

impl Backend {
    fn of(isa: Isa) -> Option<Self> {
        match isa {
            Isa::Portable => Some(Self::Portable),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => lanes::Avx2Token::detect().map(Self::Avx2),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => lanes::Avx512Token::detect().map(Self::Avx512),
            #[cfg(not(target_arch = "x86_64"))]
            _ => None,
        }
    }

    fn isa(self) -> Isa {
        match self {
            Self::Portable => Isa::Portable,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2(_) => Isa::Avx2,
            #[cfg(target_arch = "x86_64")]
            Self::Avx512(_) => Isa::Avx512,
        }
    }
}

/// A batched kernel: how many genomes a batch steps together, and on which instruction set.
///
/// Only kernels this machine can run can be built.
///
/// ```
/// use gait::{Genome, Kernel, Settings, Simulator};
/// let sim = Simulator::new(Settings::default())?;
/// let kernel = Kernel::detect();
/// let genomes = [Genome::EXAMPLE; 3];
/// let mut out = [Ok(Default::default()); 3];
/// sim.score_batch(kernel, &genomes, &mut out);
/// assert_eq!(out[2]?, sim.score(&Genome::EXAMPLE)?); // the same bits as the scalar path
/// assert_eq!("portable-x4".parse::<Kernel>()?.lanes(), 4);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Kernel {
    lanes: usize,
    backend: Backend,
}

impl PartialEq for Kernel {
    fn eq(&self, other: &Self) -> bool {
        (self.lanes, self.isa()) == (other.lanes, other.isa())
    }
}

impl Eq for Kernel {}

/// A kernel that cannot be built here.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KernelError {
    /// Not one of the lane counts compiled in for the instruction set.
    #[error("{isa} has no {lanes}-lane kernel; use one of {counts:?}")]
    Lanes {
        /// The instruction set's name.
        isa: &'static str,
        /// The lane count asked for.
        lanes: usize,
        /// The lane counts it has.
        counts: &'static [usize],
    },
    /// The machine lacks the instruction set.
    #[error("this machine has no {0} instructions; use `portable-x4` or `auto`")]
    Unavailable(&'static str),
    /// The name does not parse.
    #[error(
        "unknown kernel name; give `auto`, `scalar` where a scalar path is offered, or \
         ISA-xLANES: portable-x1|2|4|8|16, avx2-x4|8|16, avx512-x8|16|32"
    )]
    Name,
}

impl Kernel {
    /// The kernel stepping `lanes` genomes together on `isa`.
    ///
    /// # Errors
    /// A lane count not in [`Isa::lane_counts`], or an instruction set this machine lacks.
    pub fn new(lanes: usize, isa: Isa) -> Result<Self, KernelError> {
        if !isa.lane_counts().contains(&lanes) {
            return Err(KernelError::Lanes {
                isa: isa.name(),
                lanes,
                counts: isa.lane_counts(),
            });
        }
        let backend = Backend::of(isa).ok_or(KernelError::Unavailable(isa.name()))?;
        Ok(Self { lanes, backend })
    }

    /// The kernel Hopf CPGs run on, whatever kernel is asked for: AVX2 × 8 on x86_64
    /// machines with AVX2 (AVX-512 ones too), portable × 4 on other architectures; `None`
    /// (one genome at a time) on x86_64 without AVX2.
    pub fn for_other_kinds() -> Option<Self> {
        let (lanes, isa) = if cfg!(target_arch = "x86_64") {
            (8, Isa::Avx2)
        } else {
            (4, Isa::Portable)
        };
        Self::new(lanes, isa).ok()
    }

    /// The fastest kernel for this machine (measured on the 2-core development machine,
    /// see `docs/performance.md`).
    pub fn detect() -> Self {
        [(Isa::Avx512, 32), (Isa::Avx2, 16)]
            .into_iter()
            .find_map(|(isa, lanes)| Self::new(lanes, isa).ok())
            .unwrap_or(Self {
                lanes: 4,
                backend: Backend::Portable,
            })
    }

    /// Every kernel this machine can run.
    pub fn all_available() -> impl Iterator<Item = Self> {
        [Isa::Portable, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter_map(Backend::of)
            .flat_map(|backend| {
                backend
                    .isa()
                    .lane_counts()
                    .iter()
                    .map(move |&lanes| Self { lanes, backend })
            })
    }

    /// A choice of how rollouts run, by name: `"scalar"` is `None` (one genome at a time,
    /// [`Simulator::score`]), anything else a kernel ([`Kernel::from_str`]: `auto` or
    /// ISA-xLANES).
    ///
    /// # Errors
    /// As [`Kernel::from_str`].
    pub fn choice(name: &str) -> Result<Option<Self>, KernelError> {
        match name {
            "scalar" => Ok(None),
            name => name.parse().map(Some),
        }
    }

    /// The name of a choice: `"scalar"` for `None`, else the kernel's (`"avx2-x8"`).
    pub fn choice_name(kernel: Option<Self>) -> impl fmt::Display {
        ChoiceName(kernel)
    }

    /// Genomes per batch.
    pub fn lanes(&self) -> usize {
        self.lanes
    }

    /// The instruction set.
    pub fn isa(&self) -> Isa {
        self.backend.isa()
    }
}

impl fmt::Display for Kernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}-x{}", self.isa().name(), self.lanes)
    }
}

/// What [`Kernel::choice_name`] displays.
struct ChoiceName(Option<Kernel>);

impl fmt::Display for ChoiceName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(k) => k.fmt(f),
            None => f.write_str("scalar"),
        }
    }
}

impl FromStr for Kernel {
    type Err = KernelError;

    /// `auto` ([`Kernel::detect`]) or `ISA-xLANES`, e.g. `avx2-x8`.
    fn from_str(s: &str) -> Result<Self, KernelError> {
        if s == "auto" {
            return Ok(Self::detect());
        }
        let (isa, lanes) = s.split_once("-x").ok_or(KernelError::Name)?;
        let isa = [Isa::Portable, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .find(|i| i.name() == isa)
            .ok_or(KernelError::Name)?;
        Self::new(lanes.parse().map_err(|_| KernelError::Name)?, isa)
    }
}

/// The most lanes any kernel has.
const MAX_LANES: usize = 32;

impl Simulator {
    /// The costs of each genome (`out[i]` for `genomes[i]`), stepping [`Kernel::lanes`]
    /// genomes together. Lane for lane the same bits as [`Simulator::score`], errors
    /// included; a short last batch is padded with copies of a valid genome.
    ///
    /// Allocates nothing. `out[i]` is written for `i < min(genomes.len(), out.len())`; extra
    /// genomes or slots are left alone.
    pub fn score_batch(
        &self,
        kernel: Kernel,
        genomes: &[Genome],
        out: &mut [Result<Costs, GaitError>],
    ) {
        let n = genomes.len().min(out.len());
        if !self.settings().robot.is_one_leg() {
            // Two legs have no batched kernel yet: one genome at a time (`docs/two-legs.md`).
            for (slot, g) in out.iter_mut().zip(&genomes[..n]) {
                *slot = self.score(g);
            }
            return;
        }
        let all = |kind: CpgKind| genomes[..n].iter().all(|g| g.cpg == kind);
        let rowat_selverston = all(CpgKind::RowatSelverston);
        let batched = if rowat_selverston {
            Some(kernel)
        } else if all(CpgKind::Hopf) {
            Kernel::for_other_kinds()
        } else {
            None
        };
        // Matsuoka, mixed kinds, or no kernel for Hopf: one genome at a time.
        let Some(kernel) = batched else {
            for (slot, g) in out.iter_mut().zip(&genomes[..n]) {
                *slot = self.score(g);
            }
            return;
        };
        let mut start = 0;
        while start < n {
            // A short last batch runs on the narrowest kernel of the instruction set that
            // holds it (fewer padded lanes; the bits do not depend on the width).
            let left = n - start;
            let lanes = if left >= kernel.lanes || !rowat_selverston {
                kernel.lanes
            } else {
                let counts = kernel.isa().lane_counts();
                counts
                    .iter()
                    .copied()
                    .find(|&n| n >= left)
                    .unwrap_or(kernel.lanes)
            };
            let end = (start + lanes).min(n);
            let batch = Kernel {
                lanes,
                backend: kernel.backend,
            };
            self.score_one_batch(batch, &genomes[start..end], &mut out[start..end]);
            start = end;
        }
    }

    /// Scores at most `kernel.lanes` genomes as one batch.
    fn score_one_batch(
        &self,
        kernel: Kernel,
        batch: &[Genome],
        results: &mut [Result<Costs, GaitError>],
    ) {
        let mut cpgs = [None; MAX_LANES];
        for ((genome, result), cpg) in batch.iter().zip(results.iter_mut()).zip(&mut cpgs) {
            match self.cpg(genome) {
                Ok(c) => *cpg = Some(c),
                Err(e) => *result = Err(e),
            }
        }
        // Lanes without a valid genome repeat a valid one; their results are dropped.
        let Some(fill) = cpgs.iter().flatten().next().copied() else {
            return;
        };
        let lanes = cpgs.map(|c| c.unwrap_or(fill));
        let mut costs = [Ok(Costs::default()); MAX_LANES];
        run(kernel, self, &lanes[..kernel.lanes], &mut costs);
        for ((result, cpg), cost) in results.iter_mut().zip(&cpgs).zip(costs) {
            if cpg.is_some() {
                *result = cost;
            }
        }
    }
}

type Out = [Result<Costs, GaitError>; MAX_LANES];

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

/// Runs [`rollout`] with the kernel's lane type, compiled for its instruction set, for the
/// kind of the first lane's CPGs (lanes of another kind, and Matsuoka CPGs, are scored one
/// by one).
#[allow(unsafe_code)]
fn run(kernel: Kernel, sim: &Simulator, cpgs: &[LegCpg], out: &mut Out) {
    match cpgs.first().map(LegCpg::kind) {
        Some(CpgKind::RowatSelverston) => run_rowat_selverston(kernel, sim, cpgs, out),
        Some(CpgKind::Hopf) => run_other::<Hopf>(kernel, sim, cpgs, out),
        Some(CpgKind::Matsuoka) => score_one_by_one(sim, cpgs, out),
        None => {}
    }
}

/// [`run`] for Rowat-Selverston CPGs: every lane count.
#[allow(unsafe_code)]
fn run_rowat_selverston(kernel: Kernel, sim: &Simulator, cpgs: &[LegCpg], out: &mut Out) {
    type K = RowatSelverston;
    match (kernel.backend, kernel.lanes) {
        (Backend::Portable, 1) => rollout::<Lanes<1>, K>((), sim, cpgs, out),
        (Backend::Portable, 2) => rollout::<Lanes<2>, K>((), sim, cpgs, out),
        (Backend::Portable, 4) => rollout::<Lanes<4>, K>((), sim, cpgs, out),
        (Backend::Portable, 8) => rollout::<Lanes<8>, K>((), sim, cpgs, out),
        (Backend::Portable, _) => rollout::<Lanes<16>, K>((), sim, cpgs, out),
        // SAFETY (every arm below): the token proves this machine has the instruction set
        // the function is compiled for.
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx2(t), 4) => unsafe { x86::avx2::<lanes::Avx2<1>, K>(t, sim, cpgs, out) },
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx2(t), 8) => unsafe { x86::avx2::<lanes::Avx2<2>, K>(t, sim, cpgs, out) },
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx2(t), _) => unsafe { x86::avx2::<lanes::Avx2<4>, K>(t, sim, cpgs, out) },
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx512(t), 8) => unsafe { x86::avx512::<lanes::Avx512<1>, K>(t, sim, cpgs, out) },
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx512(t), 16) => unsafe {
            x86::avx512::<lanes::Avx512<2>, K>(t, sim, cpgs, out)
        },
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx512(t), _) => unsafe { x86::avx512::<lanes::Avx512<4>, K>(t, sim, cpgs, out) },
    }
}

/// [`run`] for Hopf CPGs: on [`Kernel::for_other_kinds`] only (a batch on another
/// kernel is scored one by one).
#[allow(unsafe_code)]
fn run_other<K: Kind>(kernel: Kernel, sim: &Simulator, cpgs: &[LegCpg], out: &mut Out) {
    match (kernel.backend, kernel.lanes) {
        #[cfg(not(target_arch = "x86_64"))]
        (Backend::Portable, 4) => rollout::<Lanes<4>, K>((), sim, cpgs, out),
        // SAFETY: the token proves this machine has the instruction set the function is
        // compiled for.
        #[cfg(target_arch = "x86_64")]
        (Backend::Avx2(t), 8) => unsafe { x86::avx2::<lanes::Avx2<2>, K>(t, sim, cpgs, out) },
        _ => score_one_by_one(sim, cpgs, out),
    }
}

/// The scalar rollout ([`Simulator::rollout`]'s loop) compiled with FMA, so that `f64`'s
/// fused multiply-adds are `vfmadd` instructions instead of calls to the C library's `fma`
/// (the same, correctly rounded bits).
#[cfg(all(target_arch = "x86_64", feature = "std"))]
#[allow(unsafe_code)]
#[inline]
pub(crate) fn rollout_fma<S: crate::rollout::SampleSink>(
    token: lanes::FmaToken,
    sim: &Simulator,
    cpg: crate::walker::RobotCpgs,
    sink: S,
) -> Result<Costs, GaitError> {
    // SAFETY: the token proves this machine has FMA, what the function is compiled for.
    unsafe { x86::scalar_fma(token, sim, cpg, sink) }
}

/// [`rollout`] compiled with AVX2 or AVX-512F enabled, so the intrinsics inline; the scalar
/// rollout compiled with FMA.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Kind, LegCpg, Out, Simulator, rollout};
    use lanes::{Avx2Token, Avx512Token, Lane};

    /// [`Simulator::rollout_loop`] with FMA enabled (`f64::mul_add` becomes `vfmadd…sd`).
    #[cfg(feature = "std")]
    #[target_feature(enable = "fma")]
    pub(super) fn scalar_fma<S: crate::rollout::SampleSink>(
        _: lanes::FmaToken,
        sim: &Simulator,
        cpg: crate::walker::RobotCpgs,
        sink: S,
    ) -> Result<crate::costs::Costs, crate::error::GaitError> {
        sim.rollout_loop(cpg, sink)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn avx2<L: Lane<Token = Avx2Token>, K: Kind>(
        t: Avx2Token,
        sim: &Simulator,
        cpgs: &[LegCpg],
        out: &mut Out,
    ) {
        rollout::<L, K>(t, sim, cpgs, out);
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn avx512<L: Lane<Token = Avx512Token>, K: Kind>(
        t: Avx512Token,
        sim: &Simulator,
        cpgs: &[LegCpg],
        out: &mut Out,
    ) {
        rollout::<L, K>(t, sim, cpgs, out);
    }
}

/// Steps the CPGs run ahead of the leg in [`rollout`].
const BLOCK: usize = 32;

/// [`Simulator::rollout`] without samples, for the CPG pairs of one simulator at once (lane
/// `i` is `cpgs[i]`, its result `out[i]`), on the simulator's plant.
#[inline(always)]
fn rollout<L: Lane, K: Kind>(token: L::Token, sim: &Simulator, cpgs: &[LegCpg], out: &mut Out) {
    let batch = LegCpgLanes::<L, K::Batch<L>>::new(token, cpgs);
    // Closed loop when any lane has feedback (the others' zero gains give their open-loop
    // bits); open loop on the fast paths.
    let fed = cpgs.iter().any(LegCpg::has_feedback);
    let cpg = match (batch, sim.plant()) {
        (Some(cpg), Plant::Kinematic) => cpg,
        (Some(cpg), Plant::Dynamic { bench, substeps }) => {
            return rollout_dynamic::<L, K::Batch<L>>(
                token, sim, cpg, cpgs, out, bench, *substeps, fed,
            );
        }
        // CPGs of another kind in the batch; else cannot happen (one simulator's CPGs share dt
        // and timing): score them one by one.
        (None, _) => return score_one_by_one(sim, cpgs, out),
    };
    if fed {
        rollout_kinematic_fed(token, sim, cpg, cpgs.len(), out);
    } else {
        rollout_kinematic(token, sim, cpg, cpgs.len(), out);
    }
}

/// Each CPG pair through the scalar rollout.
fn score_one_by_one(sim: &Simulator, cpgs: &[LegCpg], out: &mut Out) {
    for (slot, c) in out.iter_mut().zip(cpgs) {
        *slot = sim.score_cpg(crate::walker::RobotCpgs::one(*c));
    }
}

/// The kinematic leg's batched rollout.
#[inline(always)]
fn rollout_kinematic<L: Lane, O: OscillatorBatch<L>>(
    token: L::Token,
    sim: &Simulator,
    mut cpg: LegCpgLanes<L, O>,
    count: usize,
    out: &mut Out,
) {
    let mut leg = LegLanes::<L>::new(token, sim.settings().leg);
    let v = cpg.output();
    let mut costs = CostLanes::new(leg.step(v.hip, v.knee).x_b, 0.0)
        .with_joint_max(sim.settings().robot.joint_max());
    // The first step at which each lane's state stopped being finite (0: never).
    let mut diverged = [0_u64; MAX_LANES];
    let lanes = L::LANES.min(count);
    // The CPGs run a block of steps ahead of the leg: the two are independent chains of
    // dependent operations, and stepping them in separate loops lets the processor overlap
    // the leg's steps with each other instead of waiting on each CPG step's latency.
    let mut commands = [(v.hip, v.knee); BLOCK];
    let mut left = sim.steps();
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
        }
        left -= n as u64;
    }
    finish(sim, &costs, &diverged[..lanes], out);
}

/// The kinematic leg's batched rollout with feedback: step by step, each CPG step fed what
/// the leg sensed at the sample before (its stance as the load, its actual angles).
#[inline(always)]
fn rollout_kinematic_fed<L: Lane, O: OscillatorBatch<L>>(
    token: L::Token,
    sim: &Simulator,
    mut cpg: LegCpgLanes<L, O>,
    count: usize,
    out: &mut Out,
) {
    let mut leg = LegLanes::<L>::new(token, sim.settings().leg);
    let v = cpg.output();
    let mut pose = leg.step(v.hip, v.knee);
    let mut costs = CostLanes::new(pose.x_b, 0.0).with_joint_max(sim.settings().robot.joint_max());
    let mut diverged = [0_u64; MAX_LANES];
    let lanes = L::LANES.min(count);
    let (one, zero) = (pose.x_b.splat(1.0), pose.x_b.splat(0.0));
    let dt = pose.x_b.splat(sim.settings().dt);
    let mut speed = zero;
    for _ in 0..sim.steps() {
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
    }
    finish(sim, &costs, &diverged[..lanes], out);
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
fn finish<L: Lane>(sim: &Simulator, costs: &CostLanes<L>, diverged: &[u64], out: &mut Out) {
    let weight = sim.settings().energy_weight;
    for (i, (slot, &at)) in out.iter_mut().zip(diverged).enumerate() {
        *slot = match at {
            0 => Ok(costs.costs(i, weight)),
            step => Err(GaitError::Diverged { step }),
        };
    }
}

/// The dynamic model's batched rollout: step by step, as [`Simulator::rollout`] with the
/// dynamic plant (each dynamic step is 8 internal steps at 1 ms, so the CPGs need not run
/// ahead); `fed`, each CPG step fed what the leg sensed at the sample before (the normal
/// force over the weight, the actual angles).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rollout_dynamic<L: Lane, O: OscillatorBatch<L>>(
    token: L::Token,
    sim: &Simulator,
    mut cpg: LegCpgLanes<L, O>,
    cpgs: &[LegCpg],
    out: &mut Out,
    bench: &Bench,
    substeps: u32,
    fed: bool,
) {
    let Ok(mut leg) = DynamicsLanes::<L>::new(token, bench, sim.settings().dt, substeps) else {
        // Cannot happen (the simulator validated the bench at this dt).
        return score_one_by_one(sim, cpgs, out);
    };
    let start = leg.q();
    let mut costs = CostLanes::new(start[0], dynamics::MAX_STOP_OVERTRAVEL)
        .with_joint_max(sim.settings().robot.joint_max());
    let mut diverged = [0_u64; MAX_LANES];
    let lanes = L::LANES.min(cpgs.len());
    let inv_weight = 1.0 / bench.weight();
    let mut senses = Senses {
        load: start[0].splat(0.0),
        angles: Joints {
            hip: start[1],
            knee: start[2],
        },
        speed: start[0].splat(0.0),
    };
    for _ in 0..sim.steps() {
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
    }
    finish(sim, &costs, &diverged[..lanes], out);
}
