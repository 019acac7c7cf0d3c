//! The limits on every size and value that reaches an allocation, a loop or the model's
//! arithmetic, each with its reason. Inputs are checked against them where they enter
//! (gait files, the evolve configuration, flags, checkpoints, Python arguments), so an
//! absurd value is reported as bad input naming its field instead of aborting on an
//! allocation, running forever or ending in a non-finite cost.
//!
//! | limit | value | why |
//! | --- | --- | --- |
//! | [`MAX_STEPS`] | 1 000 000 steps per rollout | a kept trace preallocates every sample (12 floats and a flag, ~100 MB at the limit), a GA generation costs population × steps; 100 × the paper's 10 s at 1 ms |
//! | [`MIN_DT`] | 1 µs | below it no CPG or leg time scale is resolved any better, and `duration / dt` only grows |
//! | [`MAX_LENGTH`] | 1 000 m | segment lengths and the hip height are squared and summed; a bench leg is decimetres |
//! | [`MAX_ENERGY_WEIGHT`] | 10⁶ | `w_E` times the energy sum (at most ~10¹³ within the gene limits) stays far from overflow |
//! | [`MAX_GENERATIONS`] | 100 000 | every generation's statistics are kept in the optimiser's state and rewritten into each checkpoint; a run must have an end |
//! | [`GENE_LIMITS`] | per gene, below | the neuron's state stays bounded and its energy sum finite |
//! | [`MAX_RK4_RATE`] | `dt · rate <= 2.5` | RK4 is stable on the neuron's linearisation only inside this radius |
//!
//! The population limit is the optimiser's own, [`ga::MAX_POPULATION`] (when the `ga`
//! feature is on). The bench run's duration limit is the CLI's (`cpgwalk run --duration`).

/// The most steps (`duration / dt`) one rollout may take.
pub const MAX_STEPS: u64 = 1_000_000;

/// The smallest integration step `dt` (s).
pub const MIN_DT: f64 = 1e-6;

/// The longest segment length or hip height (m).
pub const MAX_LENGTH: f64 = 1e3;

/// The largest magnitude of the J2 energy weight `w_E`.
pub const MAX_ENERGY_WEIGHT: f64 = 1e6;

/// The largest synaptic weight between two legs' neurons, `|legs.coupling|` (the search box
/// spans ±1; beyond ±10 the other leg's output would swamp the pulse many times over).
pub const MAX_COUPLING: f64 = 10.0;

/// The most generations an evolve configuration may ask for (`stop.max_generations`).
pub const MAX_GENERATIONS: u64 = 100_000;

/// The largest `dt` times the bound on the neuron's fastest rate that RK4 may integrate
/// (see [`neuron_rate`]). RK4's stability region contains the left half-disk of radius 2.5
/// (it reaches 2.78 on the negative real axis and 2.83 on the imaginary one).
pub const MAX_RK4_RATE: f64 = 2.5;

/// The range one gene may take, whatever the search box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneLimit {
    /// The gene's name in gait files (`A`, `A_f`, `tau_s`, `tau_m`, `sigma_f`, `sigma_s`).
    pub name: &'static str,
    /// The smallest value.
    pub min: f64,
    /// The largest value.
    pub max: f64,
    /// Whether `min` itself is excluded (time constants and `A_f` must be `> 0`).
    pub min_exclusive: bool,
}

impl GeneLimit {
    /// Whether `x` is within the limit (NaN is not).
    pub fn contains(&self, x: f64) -> bool {
        let above_min = if self.min_exclusive {
            x > self.min
        } else {
            x >= self.min
        };
        above_min && x <= self.max
    }
}

/// The limits of one joint's six genes, in genome order (`A`, `A_f`, `tau_s`, `tau_m`,
/// `sigma_f`, `sigma_s`). With them the neuron's state stays within a few `|A| + A_f` and
/// the energy sum over [`MAX_STEPS`] below ~10¹³: `A` and `A_f` up to 1 000 (the search box
/// goes to 1.5 and 0.8), time constants up to 10⁶ s, `sigma_f` within ±1 000, and
/// `0 <= sigma_s <= 10⁶` (the spec's `sigma_s >= 0`; below −1 the neuron's linear part is a
/// saddle and the state grows without bound).
pub const GENE_LIMITS: [GeneLimit; 6] = [
    GeneLimit {
        name: "A",
        min: -1e3,
        max: 1e3,
        min_exclusive: false,
    },
    GeneLimit {
        name: "A_f",
        min: 0.0,
        max: 1e3,
        min_exclusive: true,
    },
    GeneLimit {
        name: "tau_s",
        min: 0.0,
        max: 1e6,
        min_exclusive: true,
    },
    GeneLimit {
        name: "tau_m",
        min: 0.0,
        max: 1e6,
        min_exclusive: true,
    },
    GeneLimit {
        name: "sigma_f",
        min: -1e3,
        max: 1e3,
        min_exclusive: false,
    },
    GeneLimit {
        name: "sigma_s",
        min: 0.0,
        max: 1e6,
        min_exclusive: false,
    },
];

const fn limit(name: &'static str, min: f64, max: f64, min_exclusive: bool) -> GeneLimit {
    GeneLimit {
        name,
        min,
        max,
        min_exclusive,
    }
}

/// The limits of one joint's six genes of a kind of CPG, in genome order: [`GENE_LIMITS`]
/// for the Rowat-Selverston neuron. Matsuoka: `A`, `gain` and `offset` within ±1 000, time
/// constants in `(0, 10⁶]`, `0 <= beta <= 1 000`. Hopf: `A`, `offset` and `scale` within
/// ±1 000, `mu`, `gamma` and `omega0` in `(0, 1 000]`.
pub const fn gene_limits(cpg: cpg::CpgKind) -> [GeneLimit; 6] {
    match cpg {
        cpg::CpgKind::RowatSelverston => GENE_LIMITS,
        cpg::CpgKind::Matsuoka => [
            limit("A", -1e3, 1e3, false),
            limit("tau_r", 0.0, 1e6, true),
            limit("tau_a", 0.0, 1e6, true),
            limit("beta", 0.0, 1e3, false),
            limit("gain", -1e3, 1e3, false),
            limit("offset", -1e3, 1e3, false),
        ],
        cpg::CpgKind::Hopf => [
            limit("A", -1e3, 1e3, false),
            limit("mu", 0.0, 1e3, true),
            limit("gamma", 0.0, 1e3, true),
            limit("omega0", 0.0, 1e3, true),
            limit("offset", -1e3, 1e3, false),
            limit("scale", -1e3, 1e3, false),
        ],
    }
}

/// A bound on the fastest rate of one joint's oscillator (1/s) and the gene (its index in
/// the kind's genes) that contributes most to it: [`neuron_rate`] for the Rowat-Selverston
/// neuron; for Matsuoka `(1 + beta + w)/tau_r + 2/tau_a` (every entry of the Jacobian, the
/// rectifier's slope at most 1); for Hopf `2 gamma mu + omega0`, the rates on the limit cycle.
pub fn oscillator_rate(cpg: cpg::CpgKind, g: [f64; 6]) -> (f64, usize) {
    match cpg {
        cpg::CpgKind::RowatSelverston => {
            let (rate, gene) = neuron_rate(g[2], g[3], g[4], g[5]);
            let index = match gene {
                "tau_s" => 2,
                "tau_m" => 3,
                _ => 5,
            };
            (rate, index)
        }
        cpg::CpgKind::Matsuoka => {
            let fast = (1.0 + libm::fabs(g[3]) + cpg::MATSUOKA_W) / g[1];
            let slow = 2.0 / g[2];
            (fast + slow, if fast >= slow { 1 } else { 2 })
        }
        cpg::CpgKind::Hopf => {
            let radial = 2.0 * g[2] * g[1];
            let turn = libm::fabs(g[3]);
            (radial + turn, if radial >= turn { 2 } else { 3 })
        }
    }
}

/// A bound on the magnitude of the eigenvalues of the Rowat-Selverston neuron's Jacobian,
/// over every slope of its `tanh` (1/s), and the gene that contributes most to it
/// (`"tau_m"`, `"tau_s"` or `"sigma_s"`).
///
/// The Jacobian is `[[(sigma_f s − 1)/tau_m, −1/tau_m], [sigma_s/tau_s, −1/tau_s]]` with
/// `s` in `[0, 1]`; its eigenvalues are at most `|trace| + sqrt(|det|)` in magnitude, with
/// `|trace| <= (|sigma_f| + 1)/tau_m + 1/tau_s` and
/// `|det| <= (1 + sigma_s + |sigma_f|)/(tau_m tau_s)`.
pub fn neuron_rate(tau_s: f64, tau_m: f64, sigma_f: f64, sigma_s: f64) -> (f64, &'static str) {
    let fast = (libm::fabs(sigma_f) + 1.0) / tau_m;
    let slow = 1.0 / tau_s;
    let coupled = libm::sqrt((1.0 + libm::fabs(sigma_s) + libm::fabs(sigma_f)) / (tau_m * tau_s));
    let culprit = if fast >= slow && fast >= coupled {
        "tau_m"
    } else if slow >= coupled {
        "tau_s"
    } else {
        "sigma_s"
    };
    (fast + slow + coupled, culprit)
}

/// The most randomised benches a genome is scored on (`randomize.benches`, `--randomize`):
/// each is a full rollout of every genome in every generation.
pub const MAX_RANDOMIZED_BENCHES: usize = 64;
