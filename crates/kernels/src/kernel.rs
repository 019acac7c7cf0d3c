//! Which kernels exist: an instruction set, its lane counts, and the proof that this machine
//! has it.

use core::fmt;
use core::str::FromStr;

/// The instruction set a batched kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Isa {
    /// The target's baseline (SSE2 on x86_64, NEON on aarch64): runs everywhere. On x86_64
    /// it has no kernel unless built with `--cfg cpgwalk_all_kernels`: there it calls the C
    /// library's `fma` per lane and is no faster than the scalar path (`docs/performance.md`).
    Portable,
    /// x86_64 AVX2 + FMA: four f64 lanes per instruction.
    Avx2,
    /// x86_64 AVX-512F: eight f64 lanes per instruction.
    Avx512,
}

/// The portable lane counts compiled in: all of them for benchmarks, else one where it is
/// the only SIMD there is, none on x86_64.
#[cfg(cpgwalk_all_kernels)]
const PORTABLE_LANES: &[usize] = &[1, 2, 4, 8, 16];
#[cfg(all(not(cpgwalk_all_kernels), not(target_arch = "x86_64")))]
const PORTABLE_LANES: &[usize] = &[4];
#[cfg(all(not(cpgwalk_all_kernels), target_arch = "x86_64"))]
const PORTABLE_LANES: &[usize] = &[];

impl Isa {
    /// Every instruction set, narrowest first.
    pub const ALL: [Self; 3] = [Self::Portable, Self::Avx2, Self::Avx512];

    /// Its name in kernel names (`portable`, `avx2`, `avx512`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Portable => "portable",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
        }
    }

    /// The lane counts compiled in for it, narrowest first: per instruction set one wide
    /// kernel (the fastest per rollout, `docs/performance.md`) and one of a single register
    /// per value for a short last batch.
    pub fn lane_counts(self) -> &'static [usize] {
        match self {
            Self::Portable => PORTABLE_LANES,
            Self::Avx2 => &[4, 16],
            Self::Avx512 => &[8, 32],
        }
    }

    /// Whether this machine can run it (detected at run time with `lanes`' `std`, else from
    /// the compile-time target features) and it has a kernel compiled in.
    pub fn is_available(self) -> bool {
        !self.lane_counts().is_empty() && Backend::of(self).is_some()
    }
}

/// An instruction set with the proof that this machine has it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Backend {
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
/// use kernels::{Isa, Kernel};
/// if let Some(kernel) = Kernel::detect() {
///     assert!(kernel.isa().lane_counts().contains(&kernel.lanes()));
///     assert_eq!(kernel.to_string().parse::<Kernel>()?, kernel);
/// }
/// assert!("avx2-x5".parse::<Kernel>().is_err());
/// # Ok::<(), kernels::KernelError>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Kernel {
    pub(crate) lanes: usize,
    pub(crate) backend: Backend,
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
    #[error("this machine has no {0} instructions; use `auto` or `scalar`")]
    Unavailable(&'static str),
    /// No batched kernel runs on this machine (x86_64 without AVX2): `auto` is the scalar
    /// path there, but a kernel was asked for by name.
    #[error("no batched kernel runs on this machine (it has no AVX2); use `scalar`")]
    NoneAvailable,
    /// The name does not parse.
    #[error(
        "unknown kernel name; give `auto`, `scalar` where a scalar path is offered, or \
         ISA-xLANES: avx2-x4|16, avx512-x8|32 (portable-x4 off x86_64)"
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

    /// The kernel Hopf CPGs run on, whatever kernel is asked for: AVX2 × 4 (the AVX2 tail
    /// kernel's lane type, one register per value: the cheapest to compile) on x86_64
    /// machines with AVX2 (AVX-512 ones too), portable × 4 off x86_64; `None` (one genome at
    /// a time) on x86_64 without AVX2.
    pub fn for_other_kinds() -> Option<Self> {
        let (lanes, isa) = if cfg!(target_arch = "x86_64") {
            (4, Isa::Avx2)
        } else {
            (4, Isa::Portable)
        };
        Self::new(lanes, isa).ok()
    }

    /// The fastest kernel for this machine (measured on the 2-core development machine,
    /// `docs/performance.md`), or `None` where there is none (x86_64 without AVX2: the
    /// scalar path is as fast as a portable kernel there).
    pub fn detect() -> Option<Self> {
        [(Isa::Avx512, 32), (Isa::Avx2, 16), (Isa::Portable, 4)]
            .into_iter()
            .find_map(|(isa, lanes)| Self::new(lanes, isa).ok())
    }

    /// Every kernel this machine can run.
    pub fn all_available() -> impl Iterator<Item = Self> {
        Isa::ALL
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

    /// A choice of how rollouts run, by name: `"scalar"` is `None` (one genome at a time),
    /// `"auto"` is [`Kernel::detect`] (`None` where no kernel runs), anything else a kernel
    /// by its name, ISA-xLANES.
    ///
    /// # Errors
    /// As [`Kernel::from_str`].
    pub fn choice(name: &str) -> Result<Option<Self>, KernelError> {
        match name {
            "scalar" => Ok(None),
            "auto" => Ok(Self::detect()),
            name => name.parse().map(Some),
        }
    }

    /// The name of a choice: `"scalar"` for `None`, else the kernel's (`"avx2-x16"`).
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

    /// The widest kernel of this one's instruction set.
    pub fn wide(self) -> Self {
        let lanes = self.isa().lane_counts().last().copied();
        Self {
            lanes: lanes.unwrap_or(self.lanes),
            ..self
        }
    }

    /// The narrowest kernel of this one's instruction set, one register per value: the one
    /// two-leg batches run on (a two-leg step is twice a leg's work, so one register hides
    /// more of the CPGs' latency than for one leg; the wide lane types would double the
    /// kernels' compile time).
    pub fn narrow(self) -> Self {
        let lanes = self.isa().lane_counts().first().copied();
        Self {
            lanes: lanes.unwrap_or(self.lanes),
            ..self
        }
    }

    /// The kernel a batch of `left` genomes runs on: this one, or where fewer genomes are
    /// left than it has lanes, the narrowest of its instruction set that holds them (fewer
    /// padded lanes; the bits do not depend on the width).
    pub fn for_batch(self, left: usize) -> Self {
        if left >= self.lanes {
            return self;
        }
        let lanes = self
            .isa()
            .lane_counts()
            .iter()
            .copied()
            .find(|&n| n >= left)
            .unwrap_or(self.lanes);
        Self { lanes, ..self }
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

    /// `auto` ([`Kernel::detect`]; an error where no kernel runs) or `ISA-xLANES`, e.g.
    /// `avx2-x16`.
    fn from_str(s: &str) -> Result<Self, KernelError> {
        if s == "auto" {
            return Self::detect().ok_or(KernelError::NoneAvailable);
        }
        let (isa, lanes) = s.split_once("-x").ok_or(KernelError::Name)?;
        let isa = Isa::ALL
            .into_iter()
            .find(|i| i.name() == isa)
            .ok_or(KernelError::Name)?;
        Self::new(lanes.parse().map_err(|_| KernelError::Name)?, isa)
    }
}
