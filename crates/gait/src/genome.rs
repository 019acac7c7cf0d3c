//! The 12-gene genome: `{A, A_f, tau_s, tau_m, sigma_f, sigma_s}` for the hip and the knee.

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
    };

    /// The 12 genes in genome order (hip `A, A_f, tau_s, tau_m, sigma_f, sigma_s`, then knee).
    pub fn to_array(&self) -> [f64; 12] {
        let (h, k) = (self.hip.to_array(), self.knee.to_array());
        core::array::from_fn(|i| if i < 6 { h[i] } else { k[i - 6] })
    }

    /// The genome from 12 genes in genome order.
    pub fn from_array(g: [f64; 12]) -> Self {
        Self {
            hip: JointGenes::from_array(core::array::from_fn(|i| g[i])),
            knee: JointGenes::from_array(core::array::from_fn(|i| g[i + 6])),
        }
    }

    /// The genome from a slice of 12 genes, or `None` if it has another length.
    pub fn from_slice(g: &[f64]) -> Option<Self> {
        <[f64; 12]>::try_from(g).ok().map(Self::from_array)
    }
}
