//! The genome: the 12 CPG genes `{A, A_f, tau_s, tau_m, sigma_f, sigma_s}` for the hip and
//! the knee, and the CPGs' sensory feedback (`cpg::Feedback`; none is the paper's open loop),
//! whose 9 genes an evolution searches only where its search box says so.

pub use cpg::{Feedback, JointFeedback};

/// The six genes of one joint's CPG. Serialised with the paper's names
/// (`A`, `A_f`, `tau_s`, `tau_m`, `sigma_f`, `sigma_s`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct JointGenes {
    /// Pulse amplitude `A`.
    #[cfg_attr(feature = "serde", serde(rename = "A"))]
    pub a: f64,
    /// Fast-current amplitude scale `A_f` (> 0).
    #[cfg_attr(feature = "serde", serde(rename = "A_f"))]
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

/// The names of the 12 genes in genome order (hip first, then knee).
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
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Genome {
    /// Hip (joint 2) genes.
    pub hip: JointGenes,
    /// Knee (joint 3) genes.
    pub knee: JointGenes,
    /// The CPGs' sensory feedback; absent from a file: none (open loop).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Feedback::is_none")
    )]
    pub feedback: Feedback,
}

impl Genome {
    /// A fixed example genome inside the default search box: a feasible walker found by
    /// `cpgwalk evolve --pop 50 --generations 100 --seed 1` with the GA's first defaults
    /// (SBX 15, polynomial 20, 1/n; rounded to 4 digits). At the
    /// default settings it walks 0.548 m in 10 s in 11 steps, with J1 = -3289.7 (used by the
    /// examples, docs and tests).
    pub const EXAMPLE: Genome = Genome {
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
    };

    /// The 12 genes in genome order (hip `A, A_f, tau_s, tau_m, sigma_f, sigma_s`, then knee).
    pub fn to_array(&self) -> [f64; 12] {
        let (h, k) = (self.hip.to_array(), self.knee.to_array());
        core::array::from_fn(|i| if i < 6 { h[i] } else { k[i - 6] })
    }

    /// The open-loop genome from 12 genes in genome order.
    pub fn from_array(g: [f64; 12]) -> Self {
        Self {
            hip: JointGenes::from_array(core::array::from_fn(|i| g[i])),
            knee: JointGenes::from_array(core::array::from_fn(|i| g[i + 6])),
            feedback: Feedback::NONE,
        }
    }

    /// The open-loop genome from a slice of 12 genes, or `None` if it has another length.
    pub fn from_slice(g: &[f64]) -> Option<Self> {
        <[f64; 12]>::try_from(g).ok().map(Self::from_array)
    }

    /// The 9 feedback genes in [`FEEDBACK_GENE_NAMES`] order (the reset phase −1 for none).
    pub fn feedback_genes(&self) -> [f64; 9] {
        let (h, k) = (
            self.feedback.joints.hip.to_array(),
            self.feedback.joints.knee.to_array(),
        );
        core::array::from_fn(|i| match i {
            0..4 => h[i],
            4..8 => k[i - 4],
            _ => self.feedback.reset.unwrap_or(-1.0),
        })
    }

    /// The genes of a [`GeneLayout`]: the 12 CPG genes, then its feedback genes.
    pub fn genes(&self, layout: &GeneLayout) -> ([f64; 21], usize) {
        let mut out = [0.0; 21];
        out[..12].copy_from_slice(&self.to_array());
        let fb = self.feedback_genes();
        for (slot, &i) in out[12..].iter_mut().zip(layout.feedback()) {
            *slot = fb[i as usize];
        }
        (out, 12 + layout.feedback().len())
    }

    /// The genome from the genes of a [`GeneLayout`] (the feedback genes it does not list
    /// are 0, no reset), or `None` for another number of genes.
    pub fn from_genes(genes: &[f64], layout: &GeneLayout) -> Option<Self> {
        if genes.len() != layout.len() {
            return None;
        }
        let mut genome = Self::from_slice(&genes[..12])?;
        let mut fb = [0.0; 9];
        fb[8] = -1.0;
        for (&i, &g) in layout.feedback().iter().zip(&genes[12..]) {
            fb[i as usize] = g;
        }
        let joint = |o: usize| JointFeedback::from_array(core::array::from_fn(|i| fb[o + i]));
        genome.feedback = Feedback {
            joints: cpg::Joints {
                hip: joint(0),
                knee: joint(4),
            },
            reset: (fb[8] >= 0.0).then_some(fb[8]),
        };
        Some(genome)
    }
}

/// The names of the 9 feedback genes (`cpg::Feedback`): each joint's `gate`, `load`, `slow`
/// and `stretch` gains, then the reset phase.
pub const FEEDBACK_GENE_NAMES: [&str; 9] = [
    "hip.gate",
    "hip.load",
    "hip.slow",
    "hip.stretch",
    "knee.gate",
    "knee.load",
    "knee.slow",
    "knee.stretch",
    "reset",
];

/// Which genes an evolution searches: always the 12 CPG genes, then the feedback genes it
/// lists (indices into [`FEEDBACK_GENE_NAMES`], in that order). The open-loop layout lists
/// none: the paper's 12 genes.
///
/// ```
/// use gait::{GeneLayout, Genome};
/// let layout = GeneLayout::from_feedback(&[0, 8]).unwrap(); // hip.gate and the reset
/// assert_eq!(layout.names().collect::<Vec<_>>()[12..], ["hip.gate", "reset"]);
/// let mut genes = Genome::EXAMPLE.to_array().to_vec();
/// genes.extend([0.5, 0.25]);
/// let g = Genome::from_genes(&genes, &layout).unwrap();
/// assert_eq!((g.feedback.joints.hip.gate, g.feedback.reset), (0.5, Some(0.25)));
/// assert_eq!(&g.genes(&layout).0[..14], &genes[..]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GeneLayout {
    feedback: [u8; 9],
    count: u8,
}

impl GeneLayout {
    /// The paper's 12 genes, no feedback.
    pub const OPEN_LOOP: Self = Self {
        feedback: [0; 9],
        count: 0,
    };

    /// The 12 CPG genes and these feedback genes; `None` unless they are distinct indices
    /// below 9 in increasing order.
    pub fn from_feedback(indices: &[u8]) -> Option<Self> {
        let increasing = indices.windows(2).all(|w| w[0] < w[1]);
        if indices.len() > 9 || !increasing || indices.iter().any(|&i| i >= 9) {
            return None;
        }
        let mut feedback = [0; 9];
        feedback[..indices.len()].copy_from_slice(indices);
        Some(Self {
            feedback,
            count: indices.len() as u8,
        })
    }

    /// The feedback genes' indices into [`FEEDBACK_GENE_NAMES`].
    pub fn feedback(&self) -> &[u8] {
        &self.feedback[..self.count as usize]
    }

    /// The number of genes (12 + the feedback genes).
    pub fn len(&self) -> usize {
        12 + self.count as usize
    }

    /// Never empty (the 12 CPG genes are always there).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The genes' names in order.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        GENE_NAMES.iter().copied().chain(
            self.feedback()
                .iter()
                .map(|&i| FEEDBACK_GENE_NAMES[i as usize]),
        )
    }
}
