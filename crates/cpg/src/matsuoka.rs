//! The Matsuoka oscillator in Kimura's reflex form: two mutually inhibiting neurons (extensor
//! and flexor) with self-adaptation.
//!
//! ```text
//! tau_r du_1/dt = -u_1 - beta v_1 - w y_2 + s + drive + feed
//! tau_r du_2/dt = -u_2 - beta v_2 - w y_1 + s + drive - feed
//! tau_a dv_i/dt = -v_i + y_i
//! y_i = max(0, u_i)
//! output = gain (y_1 - y_2)
//! ```
//!
//! `u_i` are the membrane potentials, `v_i` the self-inhibition (adaptation) states; `s` is
//! the tonic input, `drive` an extra tonic term common to both neurons (a pulse level), and
//! `feed` a signed sensory input that excites neuron 1 and inhibits neuron 2.

use core::fmt;

use lanes::{Lane, LaneMask};

/// The state of one Matsuoka oscillator: membrane potentials `u` and adaptation states `v` of
/// neuron 1 (extensor) and neuron 2 (flexor).
///
/// Its [`Default`] is [`MatsuokaState::START`]: a state with `u_1 = u_2` and `v_1 = v_2` stays
/// symmetric under a zero `feed` (the two neurons compute the same bits), and then settles at
/// the symmetric equilibrium instead of oscillating, so the start breaks the symmetry.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MatsuokaState {
    /// Membrane potentials `[u_1, u_2]`.
    pub u: [f64; 2],
    /// Adaptation states `[v_1, v_2]`.
    pub v: [f64; 2],
}

impl MatsuokaState {
    /// The documented start: `u = [0.1, 0]`, `v = [0, 0]` (neuron 1 slightly ahead).
    ///
    /// ```
    /// use cpg::MatsuokaState;
    /// assert_eq!(MatsuokaState::START, MatsuokaState { u: [0.1, 0.0], v: [0.0, 0.0] });
    /// assert_eq!(MatsuokaState::default(), MatsuokaState::START);
    /// ```
    pub const START: Self = Self {
        u: [0.1, 0.0],
        v: [0.0, 0.0],
    };
}

impl Default for MatsuokaState {
    /// [`MatsuokaState::START`].
    fn default() -> Self {
        Self::START
    }
}

/// Which Matsuoka parameter an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MatsuokaParam {
    /// `tau_r`, the rise time constant of the membrane potentials (s).
    TauR,
    /// `tau_a`, the adaptation time constant (s).
    TauA,
    /// `beta`, the self-inhibition (adaptation) weight.
    Beta,
    /// `w`, the mutual inhibition weight.
    W,
    /// `s`, the tonic input.
    S,
    /// `gain`, from `y_1 - y_2` to the output angle (rad).
    Gain,
    /// `offset`, added to the output in a genome's oscillator (`cpg::Oscillator`; rad).
    Offset,
}

impl MatsuokaParam {
    /// The parameter's name as written in the equations (`"tau_r"`, `"beta"`, …).
    ///
    /// ```
    /// assert_eq!(cpg::MatsuokaParam::TauA.name(), "tau_a");
    /// ```
    pub const fn name(self) -> &'static str {
        match self {
            Self::TauR => "tau_r",
            Self::TauA => "tau_a",
            Self::Beta => "beta",
            Self::W => "w",
            Self::S => "s",
            Self::Gain => "gain",
            Self::Offset => "offset",
        }
    }
}

impl fmt::Display for MatsuokaParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A Matsuoka parameter that cannot be simulated.
///
/// ```
/// use cpg::{Matsuoka, MatsuokaError, MatsuokaParam};
/// let e = Matsuoka::new(0.1, 0.2, -1.0, 2.5, 1.0, 1.0).unwrap_err();
/// assert_eq!(e, MatsuokaError::Negative { param: MatsuokaParam::Beta, value: -1.0 });
/// assert_eq!(e.to_string(), "beta = -1 must be >= 0 (it is a weight); give a non-negative value");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum MatsuokaError {
    /// The value is NaN or infinite.
    #[error("{param} = {value} is not a finite number; give a finite value")]
    NotFinite {
        /// The offending parameter.
        param: MatsuokaParam,
        /// Its value.
        value: f64,
    },
    /// A time constant is not strictly positive.
    #[error("{param} = {value} must be > 0 (it divides the dynamics); give a positive value")]
    NotPositive {
        /// The offending parameter.
        param: MatsuokaParam,
        /// Its value.
        value: f64,
    },
    /// A weight (`beta`, `w`) is negative.
    #[error("{param} = {value} must be >= 0 (it is a weight); give a non-negative value")]
    Negative {
        /// The offending parameter.
        param: MatsuokaParam,
        /// Its value.
        value: f64,
    },
}

/// Validated parameters of a Matsuoka oscillator (Kimura's reflex form).
///
/// Build it with [`Matsuoka::new`], which rejects parameters the dynamics cannot use
/// (non-finite values, `tau_r <= 0`, `tau_a <= 0`, `beta < 0`, `w < 0`).
///
/// With `feed = drive = 0` and `s > 0` it oscillates when `1 + tau_r/tau_a < w < 1 + beta`
/// (the active equilibrium's antisymmetric mode is then an unstable focus), at roughly
/// `omega = sqrt((tau_r + tau_a) beta / (tau_r w) - 1) / tau_a` rad/s (Matsuoka 2011's
/// estimate: 1.125 Hz for the example below, which runs at 1.12 Hz; it overestimates for
/// larger `tau_a / tau_r`). For smaller `w` both neurons settle active at
/// `u_i = v_i = s / (1 + beta + w)`; for `w > 1 + beta` one neuron silences the other.
///
/// ```
/// use cpg::{Matsuoka, MatsuokaState};
/// // tau_r, tau_a, beta, w, s, gain: about a 1.1 Hz rhythm.
/// let osc = Matsuoka::new(0.1, 0.2, 2.5, 2.5, 1.0, 0.5)?;
/// let mut state = MatsuokaState::START;
/// let (mut lo, mut hi) = (0.0f64, 0.0f64);
/// for _ in 0..5000 {
///     state = osc.step(state, 0.0, 0.0, 1e-3); // 5 s, no drive, no feedback
///     lo = lo.min(osc.output(&state));
///     hi = hi.max(osc.output(&state));
/// }
/// assert!(lo < -0.05 && hi > 0.05); // the output swings both ways
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Matsuoka {
    tau_r: f64,
    tau_a: f64,
    beta: f64,
    w: f64,
    s: f64,
    gain: f64,
    // Precomputed reciprocals: the hot loop multiplies instead of dividing.
    #[cfg_attr(feature = "serde", serde(skip))]
    inv_tau_r: f64,
    #[cfg_attr(feature = "serde", serde(skip))]
    inv_tau_a: f64,
}

impl Matsuoka {
    /// Validates and builds an oscillator from `tau_r`, `tau_a` (s), `beta`, `w`, `s` and
    /// `gain` (rad).
    ///
    /// # Errors
    /// [`MatsuokaError::NotFinite`] for NaN or infinite values (checked first, in argument
    /// order); [`MatsuokaError::NotPositive`] when `tau_r` or `tau_a` is not strictly
    /// positive; [`MatsuokaError::Negative`] when `beta` or `w` is negative.
    pub fn new(
        tau_r: f64,
        tau_a: f64,
        beta: f64,
        w: f64,
        s: f64,
        gain: f64,
    ) -> Result<Self, MatsuokaError> {
        use MatsuokaParam as P;
        let all = [
            (P::TauR, tau_r),
            (P::TauA, tau_a),
            (P::Beta, beta),
            (P::W, w),
            (P::S, s),
            (P::Gain, gain),
        ];
        for (param, value) in all {
            if !value.is_finite() {
                return Err(MatsuokaError::NotFinite { param, value });
            }
        }
        for (param, value) in [(P::TauR, tau_r), (P::TauA, tau_a)] {
            if value <= 0.0 {
                return Err(MatsuokaError::NotPositive { param, value });
            }
        }
        for (param, value) in [(P::Beta, beta), (P::W, w)] {
            if value < 0.0 {
                return Err(MatsuokaError::Negative { param, value });
            }
        }
        Ok(Self {
            tau_r,
            tau_a,
            beta,
            w,
            s,
            gain,
            inv_tau_r: 1.0 / tau_r,
            inv_tau_a: 1.0 / tau_a,
        })
    }

    /// `tau_r` (s).
    pub fn tau_r(&self) -> f64 {
        self.tau_r
    }
    /// `tau_a` (s).
    pub fn tau_a(&self) -> f64 {
        self.tau_a
    }
    /// `beta`.
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// `w`.
    pub fn w(&self) -> f64 {
        self.w
    }
    /// `s`.
    pub fn s(&self) -> f64 {
        self.s
    }
    /// `gain` (rad).
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The right-hand side `[du_1, du_2, dv_1, dv_2]/dt` at `x = [u_1, u_2, v_1, v_2]`.
    ///
    /// ```
    /// use cpg::Matsuoka;
    /// let osc = Matsuoka::new(0.1, 0.2, 2.5, 2.5, 1.0, 0.5)?;
    /// // From rest, the tonic input raises both potentials at s / tau_r.
    /// assert_eq!(osc.derivative(&[0.0; 4], 0.0, 0.0), [10.0, 10.0, 0.0, 0.0]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline]
    pub fn derivative(&self, x: &[f64; 4], drive: f64, feed: f64) -> [f64; 4] {
        let (du, dv) = self
            .lanes()
            .derivative([x[0], x[1]], [x[2], x[3]], self.s + drive, feed);
        [du[0], du[1], dv[0], dv[1]]
    }

    /// Advances `state` by one classic RK4 step of `dt` seconds, with `drive` and `feed` held
    /// constant over the step. This is [`MatsuokaLanes::step`] at one lane (`f64`), so it
    /// gives the same bits as a batched rollout.
    ///
    /// ```
    /// use cpg::{Matsuoka, MatsuokaState};
    /// let osc = Matsuoka::new(0.1, 0.2, 2.5, 2.5, 1.0, 0.5)?;
    /// let next = osc.step(MatsuokaState::START, 0.0, 0.2, 1e-3);
    /// assert!(next.u[0] > 0.1 && next.v[0] > 0.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline(always)]
    pub fn step(&self, state: MatsuokaState, drive: f64, feed: f64, dt: f64) -> MatsuokaState {
        let (u, v) = self.lanes().step(state.u, state.v, drive, feed, dt);
        MatsuokaState { u, v }
    }

    /// The output `gain (max(0, u_1) - max(0, u_2))` (rad), the joint angle reference.
    ///
    /// ```
    /// use cpg::{Matsuoka, MatsuokaState};
    /// let osc = Matsuoka::new(0.1, 0.2, 2.5, 2.5, 1.0, 0.5)?;
    /// let state = MatsuokaState { u: [0.4, -0.3], v: [0.0; 2] };
    /// assert_eq!(osc.output(&state), 0.2);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline(always)]
    pub fn output(&self, state: &MatsuokaState) -> f64 {
        self.lanes().output(state.u)
    }

    /// This oscillator as one lane.
    #[inline(always)]
    fn lanes(&self) -> MatsuokaLanes<f64> {
        MatsuokaLanes::from_oscillators((), &[*self])
    }
}

/// `max(0, u)` per lane (`0` for NaN and `-0`), through a comparison mask.
#[inline(always)]
fn firing<L: Lane>(u: L) -> L {
    L::select(u.gt(u.splat(0.0)), u, u.splat(0.0))
}

/// Matsuoka oscillators stepped together, one per lane of `L` (structure of arrays).
///
/// Its [`step`](Self::step) is the only implementation of the oscillator's RK4 step:
/// [`Matsuoka::step`] calls it with `L = f64`, so a batch and a single oscillator agree to
/// the bit. States are passed as `u = [u_1, u_2]` and `v = [v_1, v_2]`, each lane one
/// oscillator.
///
/// ```
/// use cpg::{Matsuoka, MatsuokaLanes, MatsuokaState};
/// use lanes::{Lane, Lanes};
/// let a = Matsuoka::new(0.1, 0.2, 2.5, 2.5, 1.0, 0.5)?;
/// let b = Matsuoka::new(0.05, 0.6, 2.0, 2.0, 1.5, 0.3)?;
/// let batch = MatsuokaLanes::<Lanes<2>>::from_oscillators((), &[a, b]);
/// let (u, v) = batch.start();
/// let (u, v) = batch.step(u, v, Lanes([0.0, 0.3]), Lanes([0.1, -0.2]), 1e-3);
/// let one = b.step(MatsuokaState::START, 0.3, -0.2, 1e-3);
/// assert_eq!([u[0].lane(1), u[1].lane(1)], one.u);
/// assert_eq!([v[0].lane(1), v[1].lane(1)], one.v);
/// assert_eq!(batch.output(u).lane(1), b.output(&one));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct MatsuokaLanes<L> {
    beta: L,
    w: L,
    s: L,
    gain: L,
    inv_tau_r: L,
    inv_tau_a: L,
}

impl<L: Lane> MatsuokaLanes<L> {
    /// Lane `i` is `oscillators[i]`; lanes past the end of `oscillators` repeat its last one.
    ///
    /// # Panics
    /// If `oscillators` is empty.
    #[inline(always)]
    pub fn from_oscillators(token: L::Token, oscillators: &[Matsuoka]) -> Self {
        let last = oscillators.len() - 1;
        Self::from_fn(token, |i| oscillators[i.min(last)])
    }

    /// Lane `i` is `oscillator(i)`.
    #[inline(always)]
    pub fn from_fn(token: L::Token, oscillator: impl Fn(usize) -> Matsuoka) -> Self {
        let field = |f: fn(&Matsuoka) -> f64| L::from_fn(token, |i| f(&oscillator(i)));
        Self {
            beta: field(|o| o.beta),
            w: field(|o| o.w),
            s: field(|o| o.s),
            gain: field(|o| o.gain),
            inv_tau_r: field(|o| o.inv_tau_r),
            inv_tau_a: field(|o| o.inv_tau_a),
        }
    }

    /// [`MatsuokaState::START`] in every lane, as `(u, v)`.
    #[inline(always)]
    pub fn start(&self) -> ([L; 2], [L; 2]) {
        let start = MatsuokaState::START;
        let z = self.gain;
        (start.u.map(|x| z.splat(x)), start.v.map(|x| z.splat(x)))
    }

    /// `(du/dt, dv/dt)` per lane, with the total tonic input `tonic = s + drive` and the
    /// feedback `feed` (`+feed` into neuron 1, `-feed` into neuron 2).
    #[inline(always)]
    pub fn derivative(&self, u: [L; 2], v: [L; 2], tonic: L, feed: L) -> ([L; 2], [L; 2]) {
        let y = [firing(u[0]), firing(u[1])];
        let input = [tonic + feed, tonic - feed];
        let du = |i: usize, j: usize| {
            (input[i] - u[i] - self.beta * v[i] - self.w * y[j]) * self.inv_tau_r
        };
        let dv = |i: usize| (y[i] - v[i]) * self.inv_tau_a;
        ([du(0, 1), du(1, 0)], [dv(0), dv(1)])
    }

    /// One RK4 step of `dt` per lane, `drive` and `feed` held over the step.
    ///
    /// The rectifier `max(0, u)` has a kink at `u = 0`, and a classic RK4 step across it is
    /// only second order. So where a lane's step crosses it (a `u_i` changes sign), the step
    /// is split at the crossing: its time is estimated from the classic step by linear
    /// interpolation, refined by one Newton step on `u_i`, and the lane takes two RK4 steps,
    /// to the crossing and from it. Steps that cross nothing are the classic step, whose
    /// arithmetic is [`rk4_step`](crate::rk4_step)'s in the same order. (Two crossings in
    /// one step, which needs a half period shorter than `dt`, are split at the first only.)
    #[inline(always)]
    pub fn step(&self, u: [L; 2], v: [L; 2], drive: L, feed: L, dt: f64) -> ([L; 2], [L; 2]) {
        let tonic = self.s + drive;
        let h = tonic.splat(dt);
        let (u1, v1) = self.rk4(u, v, tonic, feed, h);
        let zero = tonic.splat(0.0);
        let one = tonic.splat(1.0);
        let crosses = |a: L, b: L| {
            let (pa, pb) = (a.gt(zero), b.gt(zero));
            (pa & !pb) | (!pa & pb)
        };
        let c = [crosses(u[0], u1[0]), crosses(u[1], u1[1])];
        if !(c[0] | c[1]).any() {
            return (u1, v1);
        }
        // The fraction of the step at each neuron's crossing (1: none), the first taken.
        let fraction = |i: usize| L::select(c[i], u[i] / (u[i] - u1[i]), one);
        let (f0, f1) = (fraction(0), fraction(1));
        let first = f0.le(f1);
        let pick = |x: [L; 2]| L::select(first, x[0], x[1]);
        let crossing = c[0] | c[1];
        let clamp = |f: L| L::select(f.lt(zero), zero, L::select(f.gt(one), one, f));
        let mut f = clamp(L::select(first, f0, f1));
        // One Newton step on u_i(f dt) = 0 from the interpolated crossing.
        let (ua, va) = self.rk4(u, v, tonic, feed, h * f);
        let (du, _) = self.derivative(ua, va, tonic, feed);
        let slope = pick(du) * dt;
        let newton = f - pick(ua) / slope;
        let usable = crossing & !slope.eq(zero) & newton.gt(zero) & newton.lt(one);
        f = L::select(usable, newton, f);
        let (ua, va) = self.rk4(u, v, tonic, feed, h * f);
        let (ub, vb) = self.rk4(ua, va, tonic, feed, h * (one - f));
        let keep =
            |split: [L; 2], whole: [L; 2]| [0, 1].map(|i| L::select(crossing, split[i], whole[i]));
        (keep(ub, u1), keep(vb, v1))
    }

    /// One classic RK4 step of `h` (per lane) with the inputs held.
    #[inline(always)]
    fn rk4(&self, u: [L; 2], v: [L; 2], tonic: L, feed: L, h: L) -> ([L; 2], [L; 2]) {
        let half = h * 0.5;
        let ahead = |x: [L; 2], k: [L; 2], h: L| [x[0] + k[0] * h, x[1] + k[1] * h];
        let (k1u, k1v) = self.derivative(u, v, tonic, feed);
        let (k2u, k2v) = self.derivative(ahead(u, k1u, half), ahead(v, k1v, half), tonic, feed);
        let (k3u, k3v) = self.derivative(ahead(u, k2u, half), ahead(v, k2v, half), tonic, feed);
        let (k4u, k4v) = self.derivative(ahead(u, k3u, h), ahead(v, k3v, h), tonic, feed);
        let sixth = h / 6.0;
        let sum = |x: [L; 2], k1: [L; 2], k2: [L; 2], k3: [L; 2], k4: [L; 2]| {
            [0, 1].map(|i| x[i] + (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * sixth)
        };
        (sum(u, k1u, k2u, k3u, k4u), sum(v, k1v, k2v, k3v, k4v))
    }

    /// The output `gain (max(0, u_1) - max(0, u_2))` (rad) per lane.
    #[inline(always)]
    pub fn output(&self, u: [L; 2]) -> L {
        self.gain * (firing(u[0]) - firing(u[1]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OSC: (f64, f64, f64, f64, f64, f64) = (0.1, 0.2, 2.5, 2.5, 1.0, 0.5);

    #[test]
    fn rejects_bad_parameters_with_the_field_named() {
        use MatsuokaParam as P;
        let (tr, ta, b, w, s, g) = OSC;
        let cases = [
            (
                Matsuoka::new(f64::NAN, ta, b, w, s, g),
                MatsuokaError::NotFinite {
                    param: P::TauR,
                    value: f64::NAN,
                },
            ),
            (
                Matsuoka::new(tr, 0.0, b, w, s, g),
                MatsuokaError::NotPositive {
                    param: P::TauA,
                    value: 0.0,
                },
            ),
            (
                Matsuoka::new(-1.0, ta, b, w, s, g),
                MatsuokaError::NotPositive {
                    param: P::TauR,
                    value: -1.0,
                },
            ),
            (
                Matsuoka::new(tr, ta, f64::INFINITY, w, s, g),
                MatsuokaError::NotFinite {
                    param: P::Beta,
                    value: f64::INFINITY,
                },
            ),
            (
                Matsuoka::new(tr, ta, b, -0.5, s, g),
                MatsuokaError::Negative {
                    param: P::W,
                    value: -0.5,
                },
            ),
            (
                Matsuoka::new(tr, ta, b, w, f64::NEG_INFINITY, g),
                MatsuokaError::NotFinite {
                    param: P::S,
                    value: f64::NEG_INFINITY,
                },
            ),
            (
                Matsuoka::new(tr, ta, b, w, s, f64::NAN),
                MatsuokaError::NotFinite {
                    param: P::Gain,
                    value: f64::NAN,
                },
            ),
        ];
        for (got, want) in cases {
            // NaN != NaN: compare the variant, the field and the value bits.
            assert_eq!(key(&got.unwrap_err()), key(&want));
        }
        // Zero weights and a negative tonic input or gain are legal.
        assert!(Matsuoka::new(tr, ta, 0.0, 0.0, -1.0, -2.0).is_ok());
    }

    /// `(variant, param, value bits)` of an error, comparable even for NaN values.
    fn key(e: &MatsuokaError) -> (u8, MatsuokaParam, u64) {
        match *e {
            MatsuokaError::NotFinite { param, value } => (0, param, value.to_bits()),
            MatsuokaError::NotPositive { param, value } => (1, param, value.to_bits()),
            MatsuokaError::Negative { param, value } => (2, param, value.to_bits()),
        }
    }

    #[test]
    fn a_symmetric_state_stays_symmetric_without_feedback() {
        let (tr, ta, b, w, s, g) = OSC;
        let osc = Matsuoka::new(tr, ta, b, w, s, g).unwrap();
        let mut state = MatsuokaState {
            u: [0.3, 0.3],
            v: [0.1, 0.1],
        };
        for _ in 0..5000 {
            state = osc.step(state, 0.2, 0.0, 1e-3);
            assert_eq!(state.u[0].to_bits(), state.u[1].to_bits());
            assert_eq!(state.v[0].to_bits(), state.v[1].to_bits());
            assert_eq!(osc.output(&state), 0.0);
        }
    }

    #[test]
    fn output_is_the_rectified_difference() {
        let (tr, ta, b, w, s, _) = OSC;
        let osc = Matsuoka::new(tr, ta, b, w, s, 2.0).unwrap();
        let at = |u| osc.output(&MatsuokaState { u, v: [0.0; 2] });
        assert_eq!(at([0.5, 0.25]), 0.5);
        assert_eq!(at([-0.5, 0.25]), -0.5);
        assert_eq!(at([-0.5, -0.25]), 0.0);
        assert_eq!(at([-0.0, 0.0]), 0.0);
    }
}
