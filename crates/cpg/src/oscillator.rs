//! The kinds of CPG a joint can have ([`CpgKind`]) and one joint's oscillator of any kind
//! ([`Oscillator`]), which [`LegCpg`](crate::LegCpg) steps.
//!
//! Every kind is driven by the joint's pulse train and takes the same feedback inputs
//! ([`NeuronInput`]); its output is the joint's angle reference. Each has six genes, the
//! first always the pulse amplitude `A`, so a genome has twelve whatever the kind:
//!
//! | kind | genes | the pulse and the feedback enter |
//! | --- | --- | --- |
//! | Rowat-Selverston | `A, A_f, tau_s, tau_m, sigma_f, sigma_s` | `I_inj` (pulse, gate, load); `q` (slow); the membrane (stretch) |
//! | Matsuoka | `A, tau_r, tau_a, beta, gain, offset` | `feed` (pulse, gate, load, stretch); the tonic input (minus slow) |
//! | Hopf | `A, mu, gamma, omega0, offset, scale` | `F` (pulse, gate, load, stretch, minus slow) |
//!
//! The Matsuoka oscillator has its mutual inhibition at [`MATSUOKA_W`] and its tonic input at
//! [`MATSUOKA_S`]: its output scales with `s` (so `gain` covers it), and `w = 2` with
//! `beta > 1` and `tau_a > tau_r` oscillates (Matsuoka 1985); its output is
//! `offset + gain (y_1 - y_2)`. The Hopf oscillator's coupling `eps` is [`HOPF_EPS`]: `eps F`
//! only ever appears as a product, and `F` already scales with `A`.

use core::fmt;
use core::str::FromStr;

use lanes::Lane;

use crate::error::ParamError;
use crate::hopf::{Hopf, HopfError, HopfLanes, HopfState};
use crate::matsuoka::{Matsuoka, MatsuokaError, MatsuokaLanes, MatsuokaState};
use crate::neuron::{NeuronInput, NeuronLanes, NeuronState, RowatSelverston};

/// The Matsuoka oscillator's mutual inhibition weight `w` in a genome.
pub const MATSUOKA_W: f64 = 2.0;
/// The Matsuoka oscillator's tonic input `s` in a genome.
pub const MATSUOKA_S: f64 = 1.0;
/// The Hopf oscillator's input coupling `eps` in a genome.
pub const HOPF_EPS: f64 = 1.0;

/// Which oscillator drives each joint.
///
/// ```
/// use cpg::CpgKind;
/// assert_eq!("matsuoka".parse::<CpgKind>(), Ok(CpgKind::Matsuoka));
/// assert_eq!(CpgKind::default(), CpgKind::RowatSelverston);
/// assert_eq!(CpgKind::Hopf.gene_names()[3], "omega0");
/// assert!("van-der-pol".parse::<CpgKind>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum CpgKind {
    /// The paper's Rowat-Selverston neuron ([`RowatSelverston`]).
    #[default]
    RowatSelverston,
    /// The Matsuoka oscillator in Kimura's reflex form ([`Matsuoka`]).
    Matsuoka,
    /// The adaptive-frequency Hopf oscillator ([`Hopf`]).
    Hopf,
}

impl CpgKind {
    /// Every kind.
    pub const ALL: [CpgKind; 3] = [Self::RowatSelverston, Self::Matsuoka, Self::Hopf];

    /// Every kind's [`name`](Self::name), in [`ALL`](Self::ALL)'s order.
    pub const NAMES: [&'static str; 3] = [
        Self::ALL[0].name(),
        Self::ALL[1].name(),
        Self::ALL[2].name(),
    ];

    /// The kind's name in files and on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Self::RowatSelverston => "rowat-selverston",
            Self::Matsuoka => "matsuoka",
            Self::Hopf => "hopf",
        }
    }

    /// The names of one joint's six genes in genome order (the first is the pulse amplitude).
    pub const fn gene_names(self) -> [&'static str; 6] {
        match self {
            Self::RowatSelverston => ["A", "A_f", "tau_s", "tau_m", "sigma_f", "sigma_s"],
            Self::Matsuoka => ["A", "tau_r", "tau_a", "beta", "gain", "offset"],
            Self::Hopf => ["A", "mu", "gamma", "omega0", "offset", "scale"],
        }
    }
}

impl fmt::Display for CpgKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a [`CpgKind`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("unknown CPG kind; expected one of rowat-selverston, matsuoka, hopf")]
pub struct UnknownCpgKind;

impl FromStr for CpgKind {
    type Err = UnknownCpgKind;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or(UnknownCpgKind)
    }
}

/// A parameter of some kind of oscillator that cannot be simulated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum OscillatorError {
    /// A Rowat-Selverston parameter.
    #[error(transparent)]
    RowatSelverston(#[from] ParamError),
    /// A Matsuoka parameter.
    #[error(transparent)]
    Matsuoka(#[from] MatsuokaError),
    /// A Hopf parameter.
    #[error(transparent)]
    Hopf(#[from] HopfError),
}

impl OscillatorError {
    /// The name of the parameter at fault, as the kind's genes name it.
    pub fn param_name(&self) -> &'static str {
        use crate::hopf::HopfError as H;
        use crate::matsuoka::MatsuokaError as M;
        match *self {
            Self::RowatSelverston(
                ParamError::NotFinite { param, .. } | ParamError::NotPositive { param, .. },
            ) => param.name(),
            Self::Matsuoka(
                M::NotFinite { param, .. }
                | M::NotPositive { param, .. }
                | M::Negative { param, .. },
            ) => param.name(),
            Self::Hopf(
                H::NotFinite { param, .. }
                | H::NotPositive { param, .. }
                | H::Negative { param, .. },
            ) => param.name(),
        }
    }
}

/// One joint's oscillator, of any [`CpgKind`], with its state.
///
/// ```
/// use cpg::{CpgKind, Oscillator};
/// let mut osc = Oscillator::from_genes(CpgKind::Hopf, [1.0, 10.0, 6.0, 0.3, 0.5])?;
/// assert_eq!(osc.output(), 0.3 + 0.5); // on the limit cycle at x = sqrt(mu)
/// osc.step(0.0, 1e-3);
/// assert!(osc.output() < 0.8);
/// # Ok::<(), cpg::OscillatorError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Oscillator {
    /// A Rowat-Selverston neuron.
    RowatSelverston {
        /// The neuron.
        cell: RowatSelverston,
        /// Its state.
        state: NeuronState,
    },
    /// A Matsuoka oscillator; its output is `offset + ` the oscillator's.
    Matsuoka {
        /// The oscillator.
        cell: Matsuoka,
        /// Its state.
        state: MatsuokaState,
        /// Added to the output (rad).
        offset: f64,
    },
    /// An adaptive-frequency Hopf oscillator.
    Hopf {
        /// The oscillator.
        cell: Hopf,
        /// Its state.
        state: HopfState,
    },
}

impl From<RowatSelverston> for Oscillator {
    /// The neuron at rest.
    fn from(cell: RowatSelverston) -> Self {
        Self::RowatSelverston {
            cell,
            state: NeuronState::default(),
        }
    }
}

impl Oscillator {
    /// The oscillator of `kind` from the five genes after `A` (see
    /// [`CpgKind::gene_names`]), at its documented start: the neuron at rest,
    /// [`MatsuokaState::START`], [`Hopf::start`].
    ///
    /// # Errors
    /// The kind's own error for an invalid parameter, naming it.
    pub fn from_genes(kind: CpgKind, g: [f64; 5]) -> Result<Self, OscillatorError> {
        Ok(match kind {
            CpgKind::RowatSelverston => RowatSelverston::new(g[0], g[1], g[2], g[3], g[4])?.into(),
            CpgKind::Matsuoka => Self::Matsuoka {
                cell: Matsuoka::new(g[0], g[1], g[2], MATSUOKA_W, MATSUOKA_S, g[3])?,
                state: MatsuokaState::START,
                offset: offset(g[4])?,
            },
            CpgKind::Hopf => {
                let cell = Hopf::new(g[0], g[1], g[2], HOPF_EPS, g[3], g[4])?;
                Self::Hopf {
                    cell,
                    state: cell.start(),
                }
            }
        })
    }

    /// The oscillator's kind.
    pub fn kind(&self) -> CpgKind {
        match self {
            Self::RowatSelverston { .. } => CpgKind::RowatSelverston,
            Self::Matsuoka { .. } => CpgKind::Matsuoka,
            Self::Hopf { .. } => CpgKind::Hopf,
        }
    }

    /// One RK4 step of `dt` open loop, driven by the pulse `level`.
    #[inline(always)]
    pub fn step(&mut self, level: f64, dt: f64) {
        match self {
            Self::RowatSelverston { cell, state } => *state = cell.step(*state, level, dt),
            Self::Matsuoka { cell, state, .. } => *state = cell.step(*state, 0.0, level, dt),
            Self::Hopf { cell, state } => *state = cell.step(*state, level, dt),
        }
    }

    /// One RK4 step of `dt` with feedback (see the module's table for where each input
    /// enters); for Rowat-Selverston [`RowatSelverston::step_fed`].
    #[inline(always)]
    pub fn step_fed(&mut self, input: &NeuronInput<f64>, dt: f64) {
        let output = self.output();
        match self {
            Self::RowatSelverston { cell, state } => *state = cell.step_fed(*state, input, dt),
            Self::Matsuoka { cell, state, .. } => {
                let feed = input.i_inj + input.stretch * (input.theta - output);
                *state = cell.step(*state, -input.slow_in, feed, dt);
            }
            Self::Hopf { cell, state } => {
                let f = input.i_inj + input.stretch * (input.theta - output) - input.slow_in;
                *state = cell.step(*state, f, dt);
            }
        }
    }

    /// The output, the joint's angle reference (rad).
    #[inline(always)]
    pub fn output(&self) -> f64 {
        match self {
            Self::RowatSelverston { state, .. } => state.v,
            Self::Matsuoka {
                cell,
                state,
                offset,
            } => offset + cell.output(state),
            Self::Hopf { cell, state } => cell.output(state),
        }
    }

    /// The state as the traces record it: `v` the output and `q` a second state variable
    /// (Rowat-Selverston: the slow current `q`; Matsuoka: the adaptation difference
    /// `v_1 - v_2`; Hopf: `y`).
    #[inline(always)]
    pub fn trace_state(&self) -> NeuronState {
        let q = match self {
            Self::RowatSelverston { state, .. } => state.q,
            Self::Matsuoka { state, .. } => state.v[0] - state.v[1],
            Self::Hopf { state, .. } => state.y,
        };
        NeuronState {
            v: self.output(),
            q,
        }
    }

    /// Whether every state variable is finite.
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        match self {
            Self::RowatSelverston { state, .. } => (state.v + state.q).is_finite(),
            Self::Matsuoka { state, .. } => {
                (state.u[0] + state.u[1] + state.v[0] + state.v[1]).is_finite()
            }
            Self::Hopf { state, .. } => (state.x + state.y + state.omega).is_finite(),
        }
    }
}

/// One joint's [`Oscillator`]s of one kind stepped together, one per lane of `L`, with
/// their states: lane for lane the same bits as stepping each [`Oscillator`] alone. One
/// implementation per kind ([`RowatSelverstonBatch`], [`MatsuokaBatch`], [`HopfBatch`]), so a
/// batched rollout is compiled for the kinds it steps only.
///
/// ```
/// use cpg::{CpgKind, MatsuokaBatch, Oscillator, OscillatorBatch};
/// use lanes::{Lane, Lanes};
/// let a = Oscillator::from_genes(CpgKind::Matsuoka, [0.05, 0.6, 2.5, 0.4, 0.5])?;
/// let b = Oscillator::from_genes(CpgKind::Matsuoka, [0.08, 0.4, 2.0, 0.3, 0.2])?;
/// let pair = [a, b];
/// let mut both = MatsuokaBatch::<Lanes<2>>::gather((), |i| pair[i]).expect("all Matsuoka");
/// let mut one = b;
/// for k in 0..300 {
///     let level = if k < 50 { 0.7 } else { 0.0 };
///     both.step(Lanes([level; 2]), 1e-3);
///     one.step(level, 1e-3);
/// }
/// assert_eq!(both.output().lane(1), one.output());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub trait OscillatorBatch<L: Lane>: Copy {
    /// The kind every lane is.
    const KIND: CpgKind;

    /// Lane `i` is `oscillator(i)` in its current state; `None` unless every lane is of
    /// [`KIND`](Self::KIND).
    fn gather(token: L::Token, oscillator: impl Fn(usize) -> Oscillator) -> Option<Self>;

    /// One RK4 step of `dt` open loop, driven by the pulse `level`: [`Oscillator::step`] per
    /// lane.
    fn step(&mut self, level: L, dt: f64);

    /// One RK4 step of `dt` with feedback: [`Oscillator::step_fed`] per lane.
    fn step_fed(&mut self, input: &NeuronInput<L>, dt: f64);

    /// The outputs, the joint's angle references (rad): [`Oscillator::output`] per lane.
    fn output(&self) -> L;

    /// The second state variable as the traces record it ([`Oscillator::trace_state`]'s `q`).
    fn trace_q(&self) -> L;

    /// Per lane, whether every state variable is finite ([`Oscillator::is_finite`]).
    fn is_finite(&self) -> L::Mask;
}

/// The part `pick` takes out of each of the first `lanes` oscillators, as a function of the
/// lane; `None` unless every one of them has it (is of the kind `pick` matches). The
/// [`OscillatorBatch::gather`]s build their lanes from it.
fn every_lane<T: Copy>(
    lanes: usize,
    oscillator: impl Fn(usize) -> Oscillator,
    pick: impl Fn(Oscillator) -> Option<T>,
) -> Option<impl Fn(usize) -> T> {
    let first = pick(oscillator(0))?;
    if (1..lanes).any(|i| pick(oscillator(i)).is_none()) {
        return None;
    }
    // Every lane has the part: the fallback is never taken.
    Some(move |i: usize| pick(oscillator(i)).unwrap_or(first))
}

/// Rowat-Selverston neurons with their states, one per lane.
#[derive(Debug, Clone, Copy)]
pub struct RowatSelverstonBatch<L> {
    cells: NeuronLanes<L>,
    v: L,
    q: L,
}

impl<L: Lane> OscillatorBatch<L> for RowatSelverstonBatch<L> {
    const KIND: CpgKind = CpgKind::RowatSelverston;

    fn gather(token: L::Token, oscillator: impl Fn(usize) -> Oscillator) -> Option<Self> {
        let at = every_lane(L::LANES, oscillator, |o| match o {
            Oscillator::RowatSelverston { cell, state } => Some((cell, state)),
            _ => None,
        })?;
        Some(Self {
            cells: NeuronLanes::from_fn(token, |i| at(i).0),
            v: L::from_fn(token, |i| at(i).1.v),
            q: L::from_fn(token, |i| at(i).1.q),
        })
    }

    #[inline(always)]
    fn step(&mut self, level: L, dt: f64) {
        (self.v, self.q) = self.cells.step(self.v, self.q, level, dt);
    }

    #[inline(always)]
    fn step_fed(&mut self, input: &NeuronInput<L>, dt: f64) {
        (self.v, self.q) = self.cells.step_fed(self.v, self.q, input, dt);
    }

    #[inline(always)]
    fn output(&self) -> L {
        self.v
    }

    #[inline(always)]
    fn trace_q(&self) -> L {
        self.q
    }

    #[inline(always)]
    fn is_finite(&self) -> L::Mask {
        (self.v + self.q).is_finite()
    }
}

/// Matsuoka oscillators with their states and output offsets, one per lane.
#[derive(Debug, Clone, Copy)]
pub struct MatsuokaBatch<L> {
    cells: MatsuokaLanes<L>,
    u: [L; 2],
    v: [L; 2],
    offset: L,
}

impl<L: Lane> OscillatorBatch<L> for MatsuokaBatch<L> {
    const KIND: CpgKind = CpgKind::Matsuoka;

    fn gather(token: L::Token, oscillator: impl Fn(usize) -> Oscillator) -> Option<Self> {
        let at = every_lane(L::LANES, oscillator, |o| match o {
            Oscillator::Matsuoka {
                cell,
                state,
                offset,
            } => Some((cell, state, offset)),
            _ => None,
        })?;
        Some(Self {
            cells: MatsuokaLanes::from_fn(token, |i| at(i).0),
            u: [0, 1].map(|n| L::from_fn(token, |i| at(i).1.u[n])),
            v: [0, 1].map(|n| L::from_fn(token, |i| at(i).1.v[n])),
            offset: L::from_fn(token, |i| at(i).2),
        })
    }

    #[inline(always)]
    fn step(&mut self, level: L, dt: f64) {
        (self.u, self.v) = self.cells.step(self.u, self.v, level.splat(0.0), level, dt);
    }

    #[inline(always)]
    fn step_fed(&mut self, input: &NeuronInput<L>, dt: f64) {
        let feed = input.i_inj + input.stretch * (input.theta - self.output());
        (self.u, self.v) = self.cells.step(self.u, self.v, -input.slow_in, feed, dt);
    }

    #[inline(always)]
    fn output(&self) -> L {
        self.offset + self.cells.output(self.u)
    }

    #[inline(always)]
    fn trace_q(&self) -> L {
        self.v[0] - self.v[1]
    }

    #[inline(always)]
    fn is_finite(&self) -> L::Mask {
        (self.u[0] + self.u[1] + self.v[0] + self.v[1]).is_finite()
    }
}

/// Adaptive-frequency Hopf oscillators with their states, one per lane.
#[derive(Debug, Clone, Copy)]
pub struct HopfBatch<L> {
    cells: HopfLanes<L>,
    x: L,
    y: L,
    omega: L,
}

impl<L: Lane> OscillatorBatch<L> for HopfBatch<L> {
    const KIND: CpgKind = CpgKind::Hopf;

    fn gather(token: L::Token, oscillator: impl Fn(usize) -> Oscillator) -> Option<Self> {
        let at = every_lane(L::LANES, oscillator, |o| match o {
            Oscillator::Hopf { cell, state } => Some((cell, state)),
            _ => None,
        })?;
        Some(Self {
            cells: HopfLanes::from_fn(token, |i| at(i).0),
            x: L::from_fn(token, |i| at(i).1.x),
            y: L::from_fn(token, |i| at(i).1.y),
            omega: L::from_fn(token, |i| at(i).1.omega),
        })
    }

    #[inline(always)]
    fn step(&mut self, level: L, dt: f64) {
        (self.x, self.y, self.omega) = self.cells.step(self.x, self.y, self.omega, level, dt);
    }

    #[inline(always)]
    fn step_fed(&mut self, input: &NeuronInput<L>, dt: f64) {
        let f = input.i_inj + input.stretch * (input.theta - self.output()) - input.slow_in;
        (self.x, self.y, self.omega) = self.cells.step(self.x, self.y, self.omega, f, dt);
    }

    #[inline(always)]
    fn output(&self) -> L {
        self.cells.output(self.x)
    }

    #[inline(always)]
    fn trace_q(&self) -> L {
        self.y
    }

    #[inline(always)]
    fn is_finite(&self) -> L::Mask {
        (self.x + self.y + self.omega).is_finite()
    }
}

/// A finite offset.
fn offset(value: f64) -> Result<f64, MatsuokaError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MatsuokaError::NotFinite {
            param: crate::matsuoka::MatsuokaParam::Offset,
            value,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for k in CpgKind::ALL {
            assert_eq!(k.name().parse::<CpgKind>(), Ok(k));
            assert_eq!(k.gene_names()[0], "A");
        }
    }

    #[test]
    fn rowat_selverston_steps_as_the_neuron() {
        let cell = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0).unwrap();
        let mut osc = Oscillator::from(cell);
        let mut state = NeuronState::default();
        for k in 0..2000 {
            let level = if k % 1000 < 100 { 0.8 } else { 0.0 };
            osc.step(level, 1e-3);
            state = cell.step(state, level, 1e-3);
        }
        assert_eq!(osc.trace_state(), state);
    }

    #[test]
    fn open_and_fed_steps_agree_without_feedback() {
        let none = |level| NeuronInput {
            i_inj: level,
            stretch: 0.0,
            theta: 0.0,
            slow_in: 0.0,
        };
        let kinds = [
            (CpgKind::Matsuoka, [0.05, 0.6, 2.5, 0.4, 0.5]),
            (CpgKind::Hopf, [0.25, 10.0, 6.0, 0.5, 0.4]),
        ];
        for (kind, genes) in kinds {
            let mut open = Oscillator::from_genes(kind, genes).unwrap();
            let mut fed = open;
            for k in 0..3000 {
                let level = if k % 1000 < 100 { 0.7 } else { 0.0 };
                open.step(level, 1e-3);
                fed.step_fed(&none(level), 1e-3);
            }
            assert_eq!(open.output().to_bits(), fed.output().to_bits(), "{kind}");
        }
    }

    #[test]
    fn invalid_genes_name_the_parameter() {
        let e = Oscillator::from_genes(CpgKind::Matsuoka, [0.05, 0.6, -1.0, 0.4, 0.5]);
        assert_eq!(e.unwrap_err().param_name(), "beta");
        let e = Oscillator::from_genes(CpgKind::Matsuoka, [0.05, 0.6, 2.5, 0.4, f64::NAN]);
        assert_eq!(e.unwrap_err().param_name(), "offset");
        let e = Oscillator::from_genes(CpgKind::Hopf, [0.25, 10.0, 0.0, 0.5, 0.4]);
        assert_eq!(e.unwrap_err().param_name(), "omega0");
    }
}
