//! The Rowat-Selverston neuron: a two-variable CPG cell.
//!
//! ```text
//! tau_m dV/dt = -F(V, sigma_f) - q + I_inj
//! tau_s dq/dt = -q + sigma_s V
//! F(V, sigma_f) = V - A_f tanh(sigma_f V / A_f)
//! ```
//!
//! `V` is the fast (membrane) variable and the cell's output; `q` the slow current.

use lanes::Lane;

use crate::error::{NeuronParam, ParamError};

/// The state of one neuron: membrane potential `v` (the output, used as a joint angle in
/// radians) and slow current `q`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NeuronState {
    /// Membrane potential `V`.
    pub v: f64,
    /// Slow current `q`.
    pub q: f64,
}

/// Validated parameters of a Rowat-Selverston neuron.
///
/// Build it with [`RowatSelverston::new`], which rejects parameters the dynamics cannot
/// use (non-finite values, `tau_m <= 0`, `tau_s <= 0`, `A_f <= 0`).
///
/// ```
/// use cpg::{NeuronState, RowatSelverston};
/// // A_f, tau_s, tau_m, sigma_f, sigma_s: an endogenous oscillator.
/// let cell = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0)?;
/// let mut state = NeuronState::default();
/// for _ in 0..1000 {
///     state = cell.step(state, 1.0, 1e-3); // 1 s of a constant 1.0 input
/// }
/// assert!(state.v.is_finite());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct RowatSelverston {
    a_f: f64,
    tau_s: f64,
    tau_m: f64,
    sigma_f: f64,
    sigma_s: f64,
    // Precomputed reciprocals: the hot loop multiplies instead of dividing.
    #[cfg_attr(feature = "serde", serde(skip))]
    inv_a_f: f64,
    #[cfg_attr(feature = "serde", serde(skip))]
    inv_tau_m: f64,
    #[cfg_attr(feature = "serde", serde(skip))]
    inv_tau_s: f64,
}

impl RowatSelverston {
    /// Validates and builds a neuron from `A_f`, `tau_s`, `tau_m`, `sigma_f`, `sigma_s`.
    ///
    /// # Errors
    /// [`ParamError::NotFinite`] for NaN or infinite values; [`ParamError::NotPositive`] when
    /// `A_f`, `tau_s` or `tau_m` is not strictly positive.
    pub fn new(
        a_f: f64,
        tau_s: f64,
        tau_m: f64,
        sigma_f: f64,
        sigma_s: f64,
    ) -> Result<Self, ParamError> {
        let all = [
            (NeuronParam::AF, a_f),
            (NeuronParam::TauS, tau_s),
            (NeuronParam::TauM, tau_m),
            (NeuronParam::SigmaF, sigma_f),
            (NeuronParam::SigmaS, sigma_s),
        ];
        for (param, value) in all {
            if !value.is_finite() {
                return Err(ParamError::NotFinite { param, value });
            }
        }
        for (param, value) in [
            (NeuronParam::AF, a_f),
            (NeuronParam::TauS, tau_s),
            (NeuronParam::TauM, tau_m),
        ] {
            if value <= 0.0 {
                return Err(ParamError::NotPositive { param, value });
            }
        }
        Ok(Self {
            a_f,
            tau_s,
            tau_m,
            sigma_f,
            sigma_s,
            inv_a_f: 1.0 / a_f,
            inv_tau_m: 1.0 / tau_m,
            inv_tau_s: 1.0 / tau_s,
        })
    }

    /// `A_f`.
    pub fn a_f(&self) -> f64 {
        self.a_f
    }
    /// `tau_s` (s).
    pub fn tau_s(&self) -> f64 {
        self.tau_s
    }
    /// `tau_m` (s).
    pub fn tau_m(&self) -> f64 {
        self.tau_m
    }
    /// `sigma_f`.
    pub fn sigma_f(&self) -> f64 {
        self.sigma_f
    }
    /// `sigma_s`.
    pub fn sigma_s(&self) -> f64 {
        self.sigma_s
    }

    /// The fast current `F(V, sigma_f) = V - A_f tanh(sigma_f V / A_f)`.
    #[inline]
    pub fn fast_current(&self, v: f64) -> f64 {
        self.lanes().fast_current(v)
    }

    /// The right-hand side `[dV/dt, dq/dt]` at `[V, q]` under the injected current `i_inj`.
    #[inline]
    pub fn derivative(&self, x: &[f64; 2], i_inj: f64) -> [f64; 2] {
        let (dv, dq) = self.lanes().derivative(x[0], x[1], i_inj);
        [dv, dq]
    }

    /// Advances `state` by one classic RK4 step of `dt` seconds, with `i_inj` held constant
    /// over the step. This is [`NeuronLanes::step`] at one lane (`f64`), so it gives the
    /// same bits as a batched rollout.
    #[inline(always)]
    pub fn step(&self, state: NeuronState, i_inj: f64, dt: f64) -> NeuronState {
        let (v, q) = self.lanes().step(state.v, state.q, i_inj, dt);
        NeuronState { v, q }
    }

    /// [`step`](Self::step) with feedback: [`NeuronLanes::step_fed`] at one lane.
    #[inline(always)]
    pub fn step_fed(&self, state: NeuronState, input: &NeuronInput<f64>, dt: f64) -> NeuronState {
        let (v, q) = self.lanes().step_fed(state.v, state.q, input, dt);
        NeuronState { v, q }
    }

    /// This neuron as one lane.
    #[inline(always)]
    fn lanes(&self) -> NeuronLanes<f64> {
        NeuronLanes::from_neurons((), &[*self])
    }
}

/// Rowat-Selverston neurons stepped together, one per lane of `L` (structure of arrays).
///
/// Its [`step`](Self::step) is the only implementation of the neuron's RK4 step:
/// [`RowatSelverston::step`] calls it with `L = f64`, so a batch and a single neuron agree to
/// the bit.
///
/// ```
/// use cpg::{NeuronLanes, NeuronState, RowatSelverston};
/// use lanes::{Lane, Lanes};
/// let a = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0)?;
/// let b = RowatSelverston::new(1.5, 0.4, 0.05, 1.0, 2.0)?;
/// let batch = NeuronLanes::<Lanes<2>>::from_neurons((), &[a, b]);
/// let zero = Lanes([0.0; 2]);
/// let (v, q) = batch.step(zero, zero, Lanes([1.0, 0.7]), 1e-3);
/// let one = b.step(NeuronState::default(), 0.7, 1e-3);
/// assert_eq!((v.lane(1), q.lane(1)), (one.v, one.q));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct NeuronLanes<L> {
    a_f: L,
    inv_a_f: L,
    sigma_f: L,
    sigma_s: L,
    inv_tau_m: L,
    inv_tau_s: L,
}

impl<L: Lane> NeuronLanes<L> {
    /// Lane `i` is `cells[i]`; lanes past the end of `cells` repeat its last cell.
    ///
    /// # Panics
    /// If `cells` is empty.
    #[inline(always)]
    pub fn from_neurons(token: L::Token, cells: &[RowatSelverston]) -> Self {
        let last = cells.len() - 1;
        Self::from_fn(token, |i| cells[i.min(last)])
    }

    /// Lane `i` is `cell(i)`.
    #[inline(always)]
    pub fn from_fn(token: L::Token, cell: impl Fn(usize) -> RowatSelverston) -> Self {
        let field = |f: fn(&RowatSelverston) -> f64| L::from_fn(token, |i| f(&cell(i)));
        Self {
            a_f: field(|c| c.a_f),
            inv_a_f: field(|c| c.inv_a_f),
            sigma_f: field(|c| c.sigma_f),
            sigma_s: field(|c| c.sigma_s),
            inv_tau_m: field(|c| c.inv_tau_m),
            inv_tau_s: field(|c| c.inv_tau_s),
        }
    }

    /// `F(V, sigma_f) = V - A_f tanh(sigma_f V / A_f)` per lane.
    #[inline(always)]
    pub fn fast_current(&self, v: L) -> L {
        v - self.a_f * lanes::tanh(self.sigma_f * v * self.inv_a_f)
    }

    /// `(dV/dt, dq/dt)` per lane.
    #[inline(always)]
    pub fn derivative(&self, v: L, q: L, i_inj: L) -> (L, L) {
        (
            (-self.fast_current(v) - q + i_inj) * self.inv_tau_m,
            (-q + self.sigma_s * v) * self.inv_tau_s,
        )
    }

    /// One classic RK4 step of `dt` per lane, `i_inj` held over the step; the arithmetic is
    /// [`rk4_step`](crate::rk4_step)'s, in the same order.
    #[inline(always)]
    pub fn step(&self, v: L, q: L, i_inj: L, dt: f64) -> (L, L) {
        let half = 0.5 * dt;
        let (k1v, k1q) = self.derivative(v, q, i_inj);
        let (k2v, k2q) = self.derivative(v + k1v * half, q + k1q * half, i_inj);
        let (k3v, k3q) = self.derivative(v + k2v * half, q + k2q * half, i_inj);
        let (k4v, k4q) = self.derivative(v + k3v * dt, q + k3q * dt, i_inj);
        let sixth = dt / 6.0;
        (
            v + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * sixth,
            q + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * sixth,
        )
    }
}

impl<L: Lane> NeuronLanes<L> {
    /// `(dV/dt, dq/dt)` per lane with feedback: the stretch reflex `stretch (θ − V)` in the
    /// membrane equation, `slow_in` added to the slow current's.
    #[inline(always)]
    pub fn derivative_fed(&self, v: L, q: L, input: &NeuronInput<L>) -> (L, L) {
        (
            (-self.fast_current(v) - q + input.i_inj + input.stretch * (input.theta - v))
                * self.inv_tau_m,
            (-q + self.sigma_s * v + input.slow_in) * self.inv_tau_s,
        )
    }

    /// One classic RK4 step with feedback, the inputs held over the step; with `stretch` and
    /// `slow_in` 0 the same bits as [`step`](Self::step).
    #[inline(always)]
    pub fn step_fed(&self, v: L, q: L, input: &NeuronInput<L>, dt: f64) -> (L, L) {
        let half = 0.5 * dt;
        let (k1v, k1q) = self.derivative_fed(v, q, input);
        let (k2v, k2q) = self.derivative_fed(v + k1v * half, q + k1q * half, input);
        let (k3v, k3q) = self.derivative_fed(v + k2v * half, q + k2q * half, input);
        let (k4v, k4q) = self.derivative_fed(v + k3v * dt, q + k3q * dt, input);
        let sixth = dt / 6.0;
        (
            v + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * sixth,
            q + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * sixth,
        )
    }
}

/// The inputs of one neuron step with feedback, held over the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeuronInput<L> {
    /// The injected current (the pulse, gated, plus the load current).
    pub i_inj: L,
    /// The stretch reflex gain.
    pub stretch: L,
    /// The joint's measured angle θ (rad).
    pub theta: L,
    /// What is added to the slow current's equation (`slow · load`).
    pub slow_in: L,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_parameters_with_the_field_named() {
        let e = RowatSelverston::new(0.5, 1.0, 0.0, 1.0, 1.0).unwrap_err();
        assert_eq!(
            e,
            ParamError::NotPositive {
                param: NeuronParam::TauM,
                value: 0.0
            }
        );
        let e = RowatSelverston::new(f64::NAN, 1.0, 0.1, 1.0, 1.0).unwrap_err();
        assert!(matches!(
            e,
            ParamError::NotFinite {
                param: NeuronParam::AF,
                ..
            }
        ));
        let e = RowatSelverston::new(0.5, -1.0, 0.1, 1.0, 1.0).unwrap_err();
        assert!(matches!(
            e,
            ParamError::NotPositive {
                param: NeuronParam::TauS,
                ..
            }
        ));
        let e = RowatSelverston::new(0.0, 1.0, 0.1, 1.0, 1.0).unwrap_err();
        assert!(matches!(
            e,
            ParamError::NotPositive {
                param: NeuronParam::AF,
                ..
            }
        ));
        let e = RowatSelverston::new(0.5, 1.0, 0.1, f64::INFINITY, 1.0).unwrap_err();
        assert!(matches!(
            e,
            ParamError::NotFinite {
                param: NeuronParam::SigmaF,
                ..
            }
        ));
        let e = RowatSelverston::new(0.5, 1.0, 0.1, 1.0, f64::NEG_INFINITY).unwrap_err();
        assert!(matches!(
            e,
            ParamError::NotFinite {
                param: NeuronParam::SigmaS,
                ..
            }
        ));
    }

    #[test]
    fn rest_is_a_fixed_point_without_input() {
        let cell = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0).unwrap();
        let s = cell.step(NeuronState::default(), 0.0, 1e-3);
        assert_eq!(s, NeuronState::default());
    }

    #[test]
    fn quiescent_cell_settles_at_the_closed_form_equilibrium() {
        // With sigma_f = 0 the cell is linear: tau_m V' = -V - q + I, tau_s q' = -q + sigma_s V.
        // Equilibrium: V* = I / (1 + sigma_s), q* = sigma_s V*.
        let cell = RowatSelverston::new(0.5, 0.5, 0.1, 0.0, 3.0).unwrap();
        let mut s = NeuronState::default();
        for _ in 0..20_000 {
            s = cell.step(s, 1.2, 1e-3);
        }
        let v_star = 1.2 / 4.0;
        assert!((s.v - v_star).abs() < 1e-12, "{}", s.v);
        assert!((s.q - 3.0 * v_star).abs() < 1e-12, "{}", s.q);
    }
}
