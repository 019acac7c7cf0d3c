//! The GA's search box: the kind of CPG, the ranges of its 12 genes (defaults per kind) and
//! of the feedback genes searched.

use crate::genome::{CpgKind, Genome};

/// The range one gene is searched over. `log` asks the optimiser to sample and mutate it on a
/// log scale (the time constants, which span more than a decade).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct GeneRange {
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Search on a log scale (needs `min > 0`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub log: bool,
}

impl GeneRange {
    /// A range searched linearly.
    pub const fn linear(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            log: false,
        }
    }
    /// A range searched on a log scale.
    pub const fn log(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            log: true,
        }
    }

    /// Whether `x` lies in `[min, max]`.
    pub fn contains(&self, x: f64) -> bool {
        (self.min..=self.max).contains(&x)
    }
}

/// The ranges of one joint's six genes. The fields carry the Rowat-Selverston genes' names;
/// for another kind of CPG they hold its genes' ranges in the same order (see
/// [`CpgKind::gene_names`]), and configuration files name them by kind.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(
    non_snake_case,
    reason = "the genes keep the paper's names, as in gait files"
)]
pub struct JointBox {
    /// Pulse amplitude (default 0..1.5: a negative `A` only mirrors the response).
    pub A: GeneRange,
    /// `A_f` (default 0.1..0.8; a pure amplitude scale of `V`).
    pub A_f: GeneRange,
    /// `tau_s` (default 0.1..5 s, log scale; sets the slow period).
    pub tau_s: GeneRange,
    /// `tau_m` (default 0.05..1 s, log scale; below 0.05 RK4 at 1 ms loses accuracy).
    pub tau_m: GeneRange,
    /// `sigma_f` (default 0..5: quiescent, damped, oscillating and plateau regimes).
    pub sigma_f: GeneRange,
    /// `sigma_s` (default 0..20; sets the frequency).
    pub sigma_s: GeneRange,
}

impl Default for JointBox {
    fn default() -> Self {
        Self {
            A: GeneRange::linear(0.0, 1.5),
            A_f: GeneRange::linear(0.1, 0.8),
            tau_s: GeneRange::log(0.1, 5.0),
            tau_m: GeneRange::log(0.05, 1.0),
            sigma_f: GeneRange::linear(0.0, 5.0),
            sigma_s: GeneRange::linear(0.0, 20.0),
        }
    }
}

impl JointBox {
    /// The default ranges of a kind of CPG: [`JointBox::default`] for Rowat-Selverston;
    /// Matsuoka `A` 0..3, `tau_r` 0.02..0.5 s and `tau_a` 0.05..2 s (log scale), `beta` 1..5
    /// (with `w = 2` it oscillates for `beta > 1`), `gain` 0..2, `offset` 0..1.5 rad; Hopf
    /// `A` 0..3, `mu` 0.01..1, `gamma` 0.5..50 /s and `omega0` 1..30 rad/s (log scale),
    /// `offset` and `scale` 0..1.5 rad.
    pub fn default_for(cpg: CpgKind) -> Self {
        let [a, b, c, d, e, f] = match cpg {
            CpgKind::RowatSelverston => return Self::default(),
            CpgKind::Matsuoka => [
                GeneRange::linear(0.0, 3.0),
                GeneRange::log(0.02, 0.5),
                GeneRange::log(0.05, 2.0),
                GeneRange::linear(1.0, 5.0),
                GeneRange::linear(0.0, 2.0),
                GeneRange::linear(0.0, 1.5),
            ],
            CpgKind::Hopf => [
                GeneRange::linear(0.0, 3.0),
                GeneRange::log(0.01, 1.0),
                GeneRange::log(0.5, 50.0),
                GeneRange::log(1.0, 30.0),
                GeneRange::linear(0.0, 1.5),
                GeneRange::linear(0.0, 1.5),
            ],
        };
        Self::from_array([a, b, c, d, e, f])
    }

    /// The ranges from genome order.
    pub fn from_array([a, a_f, tau_s, tau_m, sigma_f, sigma_s]: [GeneRange; 6]) -> Self {
        Self {
            A: a,
            A_f: a_f,
            tau_s,
            tau_m,
            sigma_f,
            sigma_s,
        }
    }

    /// The ranges in genome order.
    pub fn to_array(&self) -> [GeneRange; 6] {
        [
            self.A,
            self.A_f,
            self.tau_s,
            self.tau_m,
            self.sigma_f,
            self.sigma_s,
        ]
    }
}

/// The search box of the whole genome (the spec's defaults for both joints).
///
/// In a file the kind is `cpg` (absent: Rowat-Selverston), and each joint's ranges are named
/// by the kind's genes; a range left out keeps the kind's default.
///
/// ```
/// use gait::{CpgKind, SearchBox};
/// let b = SearchBox::for_cpg(CpgKind::Hopf);
/// assert_eq!(b.layout().names().nth(3), Some("hip.omega0"));
/// assert_eq!(b.centre().cpg, CpgKind::Hopf);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "file::SearchBoxFields", into = "file::SearchBoxFields")
)]
pub struct SearchBox {
    /// The kind of CPG searched.
    pub cpg: CpgKind,
    /// Hip ranges.
    pub hip: JointBox,
    /// Knee ranges.
    pub knee: JointBox,
    /// The feedback genes searched, with their ranges (none by default: the open loop).
    pub feedback: FeedbackBox,
    /// The genes between two legs searched (none by default: one leg).
    pub legs: LegsBox,
}

/// The ranges of a two-leg robot's genes between its legs (`crate::InterLeg`); a gene
/// without a range is not searched. [`LegsBox::for_robot`] is the box a robot's controller
/// asks for.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LegsBox {
    /// `legs.phase`, the second leg's pulse phase, within `[0, 1)`.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub phase: Option<GeneRange>,
    /// `legs.coupling`, the synaptic weight between the legs' neurons.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub coupling: Option<GeneRange>,
}

impl LegsBox {
    /// The genes `robot`'s controller evolves ([`crate::Robot::leg_genes`]) over
    /// [`crate::LEG_GENE_RANGES`]; empty for one leg.
    pub fn for_robot(robot: &crate::Robot) -> Self {
        let [phase, coupling] = robot.leg_genes();
        let [(p0, p1), (c0, c1)] = crate::LEG_GENE_RANGES;
        Self {
            phase: phase.then_some(GeneRange::linear(p0, p1)),
            coupling: coupling.then_some(GeneRange::linear(c0, c1)),
        }
    }

    /// Which genes it searches, `[phase, coupling]`.
    pub fn genes(&self) -> [bool; 2] {
        [self.phase.is_some(), self.coupling.is_some()]
    }

    /// Whether it searches none.
    pub fn is_empty(&self) -> bool {
        self.genes() == [false, false]
    }

    /// The searched genes' ranges in gene order.
    pub fn ranges(&self) -> impl Iterator<Item = GeneRange> + '_ {
        [self.phase, self.coupling].into_iter().flatten()
    }
}

/// The ranges of one joint's feedback gains; a gain without a range is not searched (0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LawBox {
    /// Contact gating, within `[-1, 1]`.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub gate: Option<GeneRange>,
    /// Load into the injected current.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub load: Option<GeneRange>,
    /// Load into the slow current.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub slow: Option<GeneRange>,
    /// The stretch reflex.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub stretch: Option<GeneRange>,
    /// The body's speed into the injected current.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub speed: Option<GeneRange>,
}

/// Which feedback genes an evolution searches, and over what (`cpg::Feedback`).
///
/// ```
/// use gait::{FeedbackBox, SearchBox};
/// let b = SearchBox { feedback: FeedbackBox::with_laws(&["gate", "reset"]).unwrap(), ..SearchBox::default() };
/// assert_eq!(b.layout().names().skip(12).collect::<Vec<_>>(), ["hip.gate", "knee.gate", "reset"]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FeedbackBox {
    /// The hip's gains.
    pub hip: LawBox,
    /// The knee's gains.
    pub knee: LawBox,
    /// The phase reset at touchdown (a phase in `[0, 1)`); no range: no reset.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub reset: Option<GeneRange>,
}

/// The names of the feedback laws `FeedbackBox::with_laws` takes.
pub const FEEDBACK_LAWS: [&str; 6] = ["gate", "load", "slow", "stretch", "speed", "reset"];

impl LawBox {
    /// The ranges in gene order (`gate`, `load`, `slow`, `stretch`, `speed`).
    pub fn to_array(&self) -> [Option<GeneRange>; 5] {
        [self.gate, self.load, self.slow, self.stretch, self.speed]
    }
}

impl FeedbackBox {
    /// The default range of each law: gate `[-1, 1]`, load current `[-1.5, 1.5]` (the
    /// pulse's scale), slow current `[-5, 5]`, stretch `[-10, 10]` per radian, body speed
    /// `[-3, 3]` per m/s (the pulse's scale at 0.5 m/s), reset phase `[0, 0.999]`.
    pub const DEFAULT_RANGES: [GeneRange; 6] = [
        GeneRange::linear(-1.0, 1.0),
        GeneRange::linear(-1.5, 1.5),
        GeneRange::linear(-5.0, 5.0),
        GeneRange::linear(-10.0, 10.0),
        GeneRange::linear(-3.0, 3.0),
        GeneRange::linear(0.0, 0.999),
    ];

    /// Both joints' `laws` (of [`FEEDBACK_LAWS`]) searched over their default ranges; `None`
    /// for a name that is not a law.
    pub fn with_laws(laws: &[&str]) -> Option<Self> {
        let mut b = Self::default();
        for law in laws {
            let i = FEEDBACK_LAWS.iter().position(|n| n == law)?;
            let r = Some(Self::DEFAULT_RANGES[i]);
            for joint in [&mut b.hip, &mut b.knee] {
                match i {
                    0 => joint.gate = r,
                    1 => joint.load = r,
                    2 => joint.slow = r,
                    3 => joint.stretch = r,
                    4 => joint.speed = r,
                    _ => {}
                }
            }
            if i == 5 {
                b.reset = r;
            }
        }
        Some(b)
    }

    /// Whether no feedback gene is searched.
    pub fn is_empty(&self) -> bool {
        self.ranges().next().is_none()
    }

    /// The searched genes: `(index into FEEDBACK_GENE_NAMES, range)` in gene order.
    pub fn ranges(&self) -> impl Iterator<Item = (u8, GeneRange)> + '_ {
        let all = [self.hip.to_array(), self.knee.to_array()];
        let gains = all.into_iter().flatten();
        gains
            .chain(core::iter::once(self.reset))
            .enumerate()
            .filter_map(|(i, r)| r.map(|r| (i as u8, r)))
    }
}

impl SearchBox {
    /// The default box of a kind of CPG ([`JointBox::default_for`]), open loop.
    pub fn for_cpg(cpg: CpgKind) -> Self {
        Self {
            cpg,
            hip: JointBox::default_for(cpg),
            knee: JointBox::default_for(cpg),
            feedback: FeedbackBox::default(),
            legs: LegsBox::default(),
        }
    }

    /// This box for another kind of CPG: that kind's default box ([`SearchBox::for_cpg`])
    /// with this box's feedback genes; this box itself for its own kind.
    pub fn with_cpg(self, cpg: CpgKind) -> Self {
        if cpg == self.cpg {
            return self;
        }
        Self {
            feedback: self.feedback,
            ..Self::for_cpg(cpg)
        }
    }

    /// The genes this box searches: the 12 CPG genes and its feedback genes.
    pub fn layout(&self) -> crate::GeneLayout {
        let mut indices = [0_u8; crate::genome::FEEDBACK_GENES];
        let mut n = 0;
        for (i, _) in self.feedback.ranges() {
            indices[n] = i;
            n += 1;
        }
        let layout = crate::GeneLayout::from_feedback(&indices[..n]).unwrap_or_default();
        layout.with_cpg(self.cpg).with_legs(self.legs.genes())
    }

    /// The 12 ranges in genome order.
    pub fn to_array(&self) -> [GeneRange; 12] {
        let (h, k) = (self.hip.to_array(), self.knee.to_array());
        core::array::from_fn(|i| if i < 6 { h[i] } else { k[i - 6] })
    }

    /// Whether every gene of `genome` lies in its range.
    pub fn contains(&self, genome: &Genome) -> bool {
        let g = genome.to_array();
        self.to_array().iter().zip(g).all(|(r, x)| r.contains(x))
    }

    /// The genome at the given unit coordinates `u` in `[0, 1]^12` (linear or log per gene).
    pub fn genome_at(&self, u: &[f64; 12]) -> Genome {
        let r = self.to_array();
        Genome::of_kind(
            self.cpg,
            core::array::from_fn(|i| {
                let GeneRange { min, max, log } = r[i];
                if log {
                    libm::exp(libm::log(min) + u[i] * (libm::log(max) - libm::log(min)))
                } else {
                    min + u[i] * (max - min)
                }
            }),
        )
    }

    /// The midpoint genome (handy as a neutral starting point).
    pub fn centre(&self) -> Genome {
        self.genome_at(&[0.5; 12])
    }
}

#[cfg(feature = "serde")]
pub(crate) mod file {
    //! The search box as configuration files write it: `cpg` (left out for
    //! Rowat-Selverston), each joint's ranges by its kind's gene names.

    use super::{CpgKind, FeedbackBox, GeneRange, JointBox, LegsBox, SearchBox};
    use crate::gene_fields::{Foreign, GeneFields, GeneNames, is_rowat_selverston};

    /// One joint's ranges by name; the ones left out keep the kind's defaults.
    type JointBoxFields = GeneFields<GeneRange>;

    /// One joint's box from its fields over `cpg`'s defaults.
    fn ranges(
        fields: JointBoxFields,
        cpg: CpgKind,
        joint: &'static str,
    ) -> Result<JointBox, ForeignGene> {
        let given =
            fields
                .into_kind(cpg)
                .map_err(|Foreign(gene)| ForeignGene { joint, gene, cpg })?;
        let mut ranges = JointBox::default_for(cpg).to_array();
        for (slot, range) in ranges.iter_mut().zip(given) {
            if let Some(r) = range {
                *slot = r;
            }
        }
        Ok(JointBox::from_array(ranges))
    }

    /// A range for a gene the search box's kind of CPG does not have.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
    #[error(
        "search_box.{joint}.{gene} is not a gene of a {cpg} CPG (its genes are {names}); set search_box.cpg to the kind the ranges are for",
        names = GeneNames(*cpg)
    )]
    pub struct ForeignGene {
        joint: &'static str,
        gene: &'static str,
        cpg: CpgKind,
    }

    /// [`SearchBox`] as files write it.
    #[derive(serde::Serialize, serde::Deserialize, Default)]
    #[serde(default, deny_unknown_fields)]
    pub(crate) struct SearchBoxFields {
        #[serde(skip_serializing_if = "is_rowat_selverston")]
        cpg: CpgKind,
        hip: JointBoxFields,
        knee: JointBoxFields,
        #[serde(skip_serializing_if = "FeedbackBox::is_empty")]
        feedback: FeedbackBox,
        #[serde(skip_serializing_if = "LegsBox::is_empty")]
        legs: LegsBox,
    }

    impl TryFrom<SearchBoxFields> for SearchBox {
        type Error = ForeignGene;

        fn try_from(f: SearchBoxFields) -> Result<Self, ForeignGene> {
            Ok(SearchBox {
                cpg: f.cpg,
                hip: ranges(f.hip, f.cpg, "hip")?,
                knee: ranges(f.knee, f.cpg, "knee")?,
                feedback: f.feedback,
                legs: f.legs,
            })
        }
    }

    impl From<SearchBox> for SearchBoxFields {
        fn from(b: SearchBox) -> Self {
            Self {
                cpg: b.cpg,
                hip: JointBoxFields::of(b.cpg, b.hip.to_array()),
                knee: JointBoxFields::of(b.cpg, b.knee.to_array()),
                feedback: b.feedback,
                legs: b.legs,
            }
        }
    }
}
