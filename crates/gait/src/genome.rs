//! The genome: the kind of CPG (`cpg::CpgKind`; the paper's Rowat-Selverston neuron by
//! default), its 12 genes (for the neuron `{A, A_f, tau_s, tau_m, sigma_f, sigma_s}` for the
//! hip and the knee), and the CPGs' sensory feedback (`cpg::Feedback`; none is the paper's
//! open loop), whose 9 genes an evolution searches only where its search box says so.

pub use cpg::{CpgKind, Feedback, JointFeedback};

/// The six genes of one joint's CPG, in the order of its kind's
/// [`CpgKind::gene_names`]. The fields carry the Rowat-Selverston names, the paper's kind;
/// for another kind they hold its genes in the same order (`a` is always the pulse
/// amplitude `A`), and files name them by kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointGenes {
    /// Pulse amplitude `A`.
    pub a: f64,
    /// Fast-current amplitude scale `A_f` (> 0).
    pub a_f: f64,
    /// Slow time constant `tau_s` (s, > 0).
    pub tau_s: f64,
    /// Membrane time constant `tau_m` (s, > 0).
    pub tau_m: f64,
    /// Fast conductance `sigma_f`.
    pub sigma_f: f64,
    /// Slow conductance `sigma_s`.
    pub sigma_s: f64,
}

impl JointGenes {
    /// The genes in genome order: `[A, A_f, tau_s, tau_m, sigma_f, sigma_s]`.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.a,
            self.a_f,
            self.tau_s,
            self.tau_m,
            self.sigma_f,
            self.sigma_s,
        ]
    }

    /// The genes from genome order.
    pub fn from_array(g: [f64; 6]) -> Self {
        let [a, a_f, tau_s, tau_m, sigma_f, sigma_s] = g;
        Self {
            a,
            a_f,
            tau_s,
            tau_m,
            sigma_f,
            sigma_s,
        }
    }
}

/// The names of the 12 genes of the Rowat-Selverston genome in genome order (hip first, then
/// knee); [`GeneLayout::names`] for any kind.
pub const GENE_NAMES: [&str; 12] = [
    "hip.A",
    "hip.A_f",
    "hip.tau_s",
    "hip.tau_m",
    "hip.sigma_f",
    "hip.sigma_s",
    "knee.A",
    "knee.A_f",
    "knee.tau_s",
    "knee.tau_m",
    "knee.sigma_f",
    "knee.sigma_s",
];

/// The CPG parameters of both joints: the paper's `p_2` (hip) and `p_3` (knee).
///
/// ```
/// use gait::Genome;
/// let g = Genome::EXAMPLE;
/// assert_eq!(Genome::from_array(g.to_array()), g);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "file::GenomeFields", into = "file::GenomeFields")
)]
pub struct Genome {
    /// The kind of CPG both joints have.
    pub cpg: CpgKind,
    /// Hip (joint 2) genes.
    pub hip: JointGenes,
    /// Knee (joint 3) genes.
    pub knee: JointGenes,
    /// The CPGs' sensory feedback; absent from a file: none (open loop).
    pub feedback: Feedback,
    /// The genes between a two-leg robot's legs (`crate::Robot::leg_genes`); absent from a
    /// file, and unused by one leg: none.
    pub legs: InterLeg,
}

/// The genes between two legs: the second leg's pulse phase after the first's (a fraction
/// of the period in `[0, 1)`) and the synaptic weight between the legs' neurons
/// (`crate::Coupling::Synaptic`). A controller that fixes the phase or has no coupling
/// ignores the gene.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct InterLeg {
    /// `legs.phase`.
    pub phase: f64,
    /// `legs.coupling`.
    pub coupling: f64,
}

impl InterLeg {
    /// No phase offset, no coupling: what a one-leg genome has.
    pub const NONE: Self = Self {
        phase: 0.0,
        coupling: 0.0,
    };

    /// Whether both genes are zero (files leave them out).
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }

    fn to_array(self) -> [f64; 2] {
        [self.phase, self.coupling]
    }
}

/// The most genes a genome has: the 12 CPG genes, every feedback gene and both
/// [`InterLeg`] genes.
pub const MAX_GENES: usize = 12 + FEEDBACK_GENES + 2;

impl Genome {
    /// A fixed example genome inside the default search box: a feasible walker found by
    /// `cpgwalk evolve --pop 50 --generations 100 --seed 1` with the GA's first defaults
    /// (SBX 15, polynomial 20, 1/n; rounded to 4 digits). At the
    /// default settings it walks 0.548 m in 10 s in 11 steps, with J1 = -3289.7 (used by the
    /// examples, docs and tests).
    pub const EXAMPLE: Genome = Genome {
        cpg: CpgKind::RowatSelverston,
        hip: JointGenes {
            a: 0.9931,
            a_f: 0.1655,
            tau_s: 0.1315,
            tau_m: 0.203,
            sigma_f: 0.6637,
            sigma_s: 0.01773,
        },
        knee: JointGenes {
            a: 0.4289,
            a_f: 0.7054,
            tau_s: 0.1099,
            tau_m: 0.05652,
            sigma_f: 3.232,
            sigma_s: 0.0008473,
        },
        feedback: Feedback::NONE,
        legs: InterLeg::NONE,
    };

    /// The 12 genes in genome order (hip `A, A_f, tau_s, tau_m, sigma_f, sigma_s`, then knee).
    pub fn to_array(&self) -> [f64; 12] {
        let (h, k) = (self.hip.to_array(), self.knee.to_array());
        core::array::from_fn(|i| if i < 6 { h[i] } else { k[i - 6] })
    }

    /// The open-loop Rowat-Selverston genome from 12 genes in genome order.
    pub fn from_array(g: [f64; 12]) -> Self {
        Self::of_kind(CpgKind::RowatSelverston, g)
    }

    /// The open-loop genome of a kind from its 12 genes in genome order.
    pub fn of_kind(cpg: CpgKind, g: [f64; 12]) -> Self {
        Self {
            cpg,
            hip: JointGenes::from_array(core::array::from_fn(|i| g[i])),
            knee: JointGenes::from_array(core::array::from_fn(|i| g[i + 6])),
            feedback: Feedback::NONE,
            legs: InterLeg::NONE,
        }
    }

    /// The open-loop Rowat-Selverston genome from a slice of 12 genes, or `None` if it has
    /// another length.
    pub fn from_slice(g: &[f64]) -> Option<Self> {
        <[f64; 12]>::try_from(g).ok().map(Self::from_array)
    }

    /// The 11 feedback genes in [`FEEDBACK_GENE_NAMES`] order (the reset phase −1 for none).
    pub fn feedback_genes(&self) -> [f64; FEEDBACK_GENES] {
        let (h, k) = (
            self.feedback.joints.hip.to_array(),
            self.feedback.joints.knee.to_array(),
        );
        core::array::from_fn(|i| match i {
            0..LAWS => h[i],
            LAWS..KNEE_END => k[i - LAWS],
            _ => self.feedback.reset.unwrap_or(-1.0),
        })
    }

    /// The genes of a [`GeneLayout`]: the 12 CPG genes, then its feedback genes, then its
    /// [`InterLeg`] genes.
    pub fn genes(&self, layout: &GeneLayout) -> ([f64; MAX_GENES], usize) {
        let mut out = [0.0; MAX_GENES];
        out[..12].copy_from_slice(&self.to_array());
        let fb = self.feedback_genes();
        let mut n = 12;
        for &i in layout.feedback() {
            out[n] = fb[i as usize];
            n += 1;
        }
        for (on, g) in layout.legs().into_iter().zip(self.legs.to_array()) {
            if on {
                out[n] = g;
                n += 1;
            }
        }
        (out, n)
    }

    /// The genome from the genes of a [`GeneLayout`] (the feedback genes it does not list
    /// are 0, no reset), or `None` for another number of genes.
    pub fn from_genes(genes: &[f64], layout: &GeneLayout) -> Option<Self> {
        if genes.len() != layout.len() {
            return None;
        }
        let mut genome = Self::of_kind(layout.cpg(), genes[..12].try_into().ok()?);
        let mut fb = [0.0; FEEDBACK_GENES];
        fb[RESET] = -1.0;
        for (&i, &g) in layout.feedback().iter().zip(&genes[12..]) {
            fb[i as usize] = g;
        }
        let mut rest = genes[12 + layout.feedback().len()..].iter();
        let mut legs = [0.0; 2];
        for (on, slot) in layout.legs().into_iter().zip(&mut legs) {
            if on {
                *slot = *rest.next()?;
            }
        }
        genome.legs = InterLeg {
            phase: legs[0],
            coupling: legs[1],
        };
        let joint = |o: usize| JointFeedback::from_array(core::array::from_fn(|i| fb[o + i]));
        genome.feedback = Feedback {
            joints: cpg::Joints {
                hip: joint(0),
                knee: joint(LAWS),
            },
            reset: (fb[RESET] >= 0.0).then_some(fb[RESET]),
        };
        Some(genome)
    }
}

/// The feedback laws per joint (`cpg::LAW_NAMES`).
const LAWS: usize = cpg::LAW_NAMES.len();
/// The end of the knee's gains in the feedback genes.
const KNEE_END: usize = 2 * LAWS;
/// The reset phase's index in the feedback genes.
const RESET: usize = KNEE_END;
/// The number of feedback genes: each joint's gains, then the reset phase.
pub const FEEDBACK_GENES: usize = KNEE_END + 1;

/// The names of the 11 feedback genes (`cpg::Feedback`): each joint's `gate`, `load`,
/// `slow`, `stretch` and `speed` gains (`cpg::LAW_NAMES`), then the reset phase.
pub const FEEDBACK_GENE_NAMES: [&str; FEEDBACK_GENES] = [
    "hip.gate",
    "hip.load",
    "hip.slow",
    "hip.stretch",
    "hip.speed",
    "knee.gate",
    "knee.load",
    "knee.slow",
    "knee.stretch",
    "knee.speed",
    "reset",
];

/// Which genes an evolution searches: always the 12 genes of its kind of CPG, then the
/// feedback genes it lists (indices into [`FEEDBACK_GENE_NAMES`], in that order). The
/// open-loop Rowat-Selverston layout lists none: the paper's 12 genes.
///
/// ```
/// use gait::{GeneLayout, Genome};
/// let layout = GeneLayout::from_feedback(&[0, 10]).unwrap(); // hip.gate and the reset
/// assert_eq!(layout.names().collect::<Vec<_>>()[12..], ["hip.gate", "reset"]);
/// let mut genes = Genome::EXAMPLE.to_array().to_vec();
/// genes.extend([0.5, 0.25]);
/// let g = Genome::from_genes(&genes, &layout).unwrap();
/// assert_eq!((g.feedback.joints.hip.gate, g.feedback.reset), (0.5, Some(0.25)));
/// assert_eq!(&g.genes(&layout).0[..14], &genes[..]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GeneLayout {
    cpg: CpgKind,
    feedback: [u8; FEEDBACK_GENES],
    count: u8,
    legs: [bool; 2],
}

impl GeneLayout {
    /// The paper's 12 genes, no feedback.
    pub const OPEN_LOOP: Self = Self {
        cpg: CpgKind::RowatSelverston,
        feedback: [0; FEEDBACK_GENES],
        count: 0,
        legs: [false; 2],
    };

    /// The 12 CPG genes and these feedback genes; `None` unless they are distinct indices
    /// into [`FEEDBACK_GENE_NAMES`] in increasing order.
    pub fn from_feedback(indices: &[u8]) -> Option<Self> {
        let increasing = indices.windows(2).all(|w| w[0] < w[1]);
        let n = FEEDBACK_GENES;
        if indices.len() > n || !increasing || indices.iter().any(|&i| i as usize >= n) {
            return None;
        }
        let mut feedback = [0; FEEDBACK_GENES];
        feedback[..indices.len()].copy_from_slice(indices);
        Some(Self {
            cpg: CpgKind::RowatSelverston,
            feedback,
            count: indices.len() as u8,
            legs: [false; 2],
        })
    }

    /// The same genes for another kind of CPG.
    ///
    /// ```
    /// use gait::{CpgKind, GeneLayout};
    /// let layout = GeneLayout::OPEN_LOOP.with_cpg(CpgKind::Matsuoka);
    /// assert_eq!(layout.names().nth(7), Some("knee.tau_r"));
    /// ```
    pub fn with_cpg(self, cpg: CpgKind) -> Self {
        Self { cpg, ..self }
    }

    /// The same genes and these of [`crate::LEG_GENE_NAMES`] after them (a two-leg robot's,
    /// [`crate::Robot::leg_genes`]).
    ///
    /// ```
    /// use gait::GeneLayout;
    /// let layout = GeneLayout::OPEN_LOOP.with_legs([true, true]);
    /// assert_eq!(layout.len(), 14);
    /// assert_eq!(layout.names().last(), Some("legs.coupling"));
    /// ```
    pub fn with_legs(self, legs: [bool; 2]) -> Self {
        Self { legs, ..self }
    }

    /// Which of [`crate::LEG_GENE_NAMES`] it has.
    pub fn legs(&self) -> [bool; 2] {
        self.legs
    }

    /// The kind of CPG.
    pub fn cpg(&self) -> CpgKind {
        self.cpg
    }

    /// The feedback genes' indices into [`FEEDBACK_GENE_NAMES`].
    pub fn feedback(&self) -> &[u8] {
        &self.feedback[..self.count as usize]
    }

    /// The number of genes (12 + the feedback genes + the legs' genes).
    pub fn len(&self) -> usize {
        12 + self.count as usize + self.legs.iter().filter(|&&on| on).count()
    }

    /// Never empty (the 12 CPG genes are always there).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The layout whose [`names`](Self::names) are `names` (a `pareto.csv` header's genes),
    /// or `None` if no layout has them in that order.
    ///
    /// ```
    /// use gait::GeneLayout;
    /// let layout = GeneLayout::OPEN_LOOP.with_legs([true, true]);
    /// let names: Vec<&str> = layout.names().collect();
    /// assert_eq!(GeneLayout::from_names(&names), Some(layout));
    /// assert_eq!(GeneLayout::from_names(&names[1..]), None);
    /// ```
    pub fn from_names(names: &[&str]) -> Option<Self> {
        let (cpg_names, rest) = names.split_at_checked(12)?;
        let cpg = CpgKind::ALL
            .into_iter()
            .find(|&k| cpg_gene_names(k)[..] == *cpg_names)?;
        let mut indices = [0u8; FEEDBACK_GENES];
        let mut count = 0;
        let mut legs = [false; 2];
        for &name in rest {
            if let Some(i) = FEEDBACK_GENE_NAMES.iter().position(|&f| f == name) {
                *indices.get_mut(count)? = i as u8;
                count += 1;
            } else {
                let j = crate::robot::LEG_GENE_NAMES
                    .iter()
                    .position(|&l| l == name)?;
                legs[j] = true;
            }
        }
        let layout = Self::from_feedback(&indices[..count])?
            .with_cpg(cpg)
            .with_legs(legs);
        layout.names().eq(names.iter().copied()).then_some(layout)
    }

    /// The genes' names in order.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        let legs = crate::robot::LEG_GENE_NAMES
            .into_iter()
            .zip(self.legs)
            .filter_map(|(name, on)| on.then_some(name));
        cpg_gene_names(self.cpg)
            .into_iter()
            .chain(
                self.feedback()
                    .iter()
                    .map(|&i| FEEDBACK_GENE_NAMES[i as usize]),
            )
            .chain(legs)
    }
}

/// The names of the 12 genes of a kind in genome order (`hip.A`, …, `knee.…`).
pub const fn cpg_gene_names(cpg: CpgKind) -> [&'static str; 12] {
    match cpg {
        CpgKind::RowatSelverston => GENE_NAMES,
        CpgKind::Matsuoka => [
            "hip.A",
            "hip.tau_r",
            "hip.tau_a",
            "hip.beta",
            "hip.gain",
            "hip.offset",
            "knee.A",
            "knee.tau_r",
            "knee.tau_a",
            "knee.beta",
            "knee.gain",
            "knee.offset",
        ],
        CpgKind::Hopf => [
            "hip.A",
            "hip.mu",
            "hip.gamma",
            "hip.omega0",
            "hip.offset",
            "hip.scale",
            "knee.A",
            "knee.mu",
            "knee.gamma",
            "knee.omega0",
            "knee.offset",
            "knee.scale",
        ],
    }
}

#[cfg(feature = "serde")]
pub(crate) mod file {
    //! The genome as files write it: each joint's genes by its kind's names
    //! (`cpg::CpgKind::gene_names`), the kind left out for the paper's Rowat-Selverston.

    use super::{CpgKind, Feedback, Genome, InterLeg, JointGenes};
    use crate::gene_fields::{Foreign, GeneFields, GeneNames, is_rowat_selverston};

    type JointFields = GeneFields<f64>;

    /// One joint's genes from its fields: every gene of `cpg`, no other.
    fn genes(
        fields: JointFields,
        cpg: CpgKind,
        joint: &'static str,
    ) -> Result<JointGenes, GenesError> {
        let values = fields
            .into_kind(cpg)
            .map_err(|Foreign(gene)| GenesError::Foreign { joint, gene, cpg })?;
        let mut genes = [0.0; 6];
        for ((gene, value), slot) in cpg.gene_names().into_iter().zip(values).zip(&mut genes) {
            *slot = value.ok_or(GenesError::Missing { joint, gene, cpg })?;
        }
        Ok(JointGenes::from_array(genes))
    }

    /// A joint's genes that do not fit the genome's kind of CPG.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
    pub enum GenesError {
        /// A gene of the kind is missing.
        #[error("{joint}.{gene} is missing (a {cpg} CPG has the genes {})", GeneNames(*cpg))]
        Missing {
            /// `hip` or `knee`.
            joint: &'static str,
            /// The missing gene.
            gene: &'static str,
            /// The genome's kind.
            cpg: CpgKind,
        },
        /// A gene of another kind.
        #[error(
            "{joint}.{gene} is not a gene of a {cpg} CPG (its genes are {}); set `cpg` to the kind the genes are for",
            GeneNames(*cpg)
        )]
        Foreign {
            /// `hip` or `knee`.
            joint: &'static str,
            /// The gene of another kind.
            gene: &'static str,
            /// The genome's kind.
            cpg: CpgKind,
        },
    }

    /// [`Genome`] as files write it.
    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(crate) struct GenomeFields {
        #[serde(default, skip_serializing_if = "is_rowat_selverston")]
        cpg: CpgKind,
        hip: JointFields,
        knee: JointFields,
        #[serde(default, skip_serializing_if = "Feedback::is_none")]
        feedback: Feedback,
        #[serde(default, skip_serializing_if = "InterLeg::is_none")]
        legs: InterLeg,
    }

    impl TryFrom<GenomeFields> for Genome {
        type Error = GenesError;

        fn try_from(f: GenomeFields) -> Result<Self, GenesError> {
            Ok(Genome {
                cpg: f.cpg,
                hip: genes(f.hip, f.cpg, "hip")?,
                knee: genes(f.knee, f.cpg, "knee")?,
                feedback: f.feedback,
                legs: f.legs,
            })
        }
    }

    impl From<Genome> for GenomeFields {
        fn from(g: Genome) -> Self {
            Self {
                cpg: g.cpg,
                hip: JointFields::of(g.cpg, g.hip.to_array()),
                knee: JointFields::of(g.cpg, g.knee.to_array()),
                feedback: g.feedback,
                legs: g.legs,
            }
        }
    }
}
