//! The adaptive-frequency Hopf oscillator (Righetti, Buchli & Ijspeert 2006).
//!
//! ```text
//! dx/dt     = gamma (mu - r^2) x - omega y + eps F
//! dy/dt     = gamma (mu - r^2) y + omega x
//! domega/dt = -eps F y / r            (r = sqrt(x^2 + y^2); 0 where r = 0)
//! output    = offset + scale x
//! ```
//!
//! Without input the state converges to the circle `r = sqrt(mu)` (at the rate `2 gamma mu`)
//! and turns at `omega` rad/s; a periodic input `F` with `eps > 0` pulls `omega` to the
//! input's frequency, which the oscillator then keeps after the input stops.

use core::fmt;

use lanes::Lane;

/// The state of one Hopf oscillator: the point `(x, y)` (the output is `x`) and the learned
/// frequency `omega` (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HopfState {
    /// `x`, the output variable.
    pub x: f64,
    /// `y`, the quadrature variable.
    pub y: f64,
    /// The learned angular frequency `omega` (rad/s).
    pub omega: f64,
}

/// Which Hopf parameter an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum HopfParam {
    /// `mu`, the squared radius of the limit cycle.
    Mu,
    /// `gamma`, the rate of attraction to the limit cycle.
    Gamma,
    /// `omega0`, the initial angular frequency (rad/s).
    Omega0,
    /// `eps`, the coupling (and learning) strength of the input.
    Eps,
    /// `offset`, the output at `x = 0` (rad).
    Offset,
    /// `scale`, from `x` to the output angle (rad).
    Scale,
}

impl HopfParam {
    /// The parameter's name as written in the equations (`"mu"`, `"omega0"`, …).
    ///
    /// ```
    /// assert_eq!(cpg::HopfParam::Omega0.name(), "omega0");
    /// ```
    pub const fn name(self) -> &'static str {
        match self {
            Self::Mu => "mu",
            Self::Gamma => "gamma",
            Self::Omega0 => "omega0",
            Self::Eps => "eps",
            Self::Offset => "offset",
            Self::Scale => "scale",
        }
    }
}

impl fmt::Display for HopfParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A Hopf parameter that cannot be simulated.
///
/// ```
/// use cpg::{Hopf, HopfError, HopfParam};
/// let e = Hopf::new(1.0, 0.0, 6.0, 0.5, 0.0, 0.3).unwrap_err();
/// assert_eq!(e, HopfError::NotPositive { param: HopfParam::Gamma, value: 0.0 });
/// assert_eq!(e.to_string(), "gamma = 0 must be > 0; give a positive value");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum HopfError {
    /// The value is NaN or infinite.
    #[error("{param} = {value} is not a finite number; give a finite value")]
    NotFinite {
        /// The offending parameter.
        param: HopfParam,
        /// Its value.
        value: f64,
    },
    /// `mu`, `gamma` or `omega0` is not strictly positive.
    #[error("{param} = {value} must be > 0; give a positive value")]
    NotPositive {
        /// The offending parameter.
        param: HopfParam,
        /// Its value.
        value: f64,
    },
    /// `eps` is negative.
    #[error(
        "{param} = {value} must be >= 0 (it is a coupling strength); give a non-negative value"
    )]
    Negative {
        /// The offending parameter.
        param: HopfParam,
        /// Its value.
        value: f64,
    },
}

/// Validated parameters of an adaptive-frequency Hopf oscillator.
///
/// Build it with [`Hopf::new`], which rejects parameters the dynamics cannot use (non-finite
/// values, `mu <= 0`, `gamma <= 0`, `omega0 <= 0`, `eps < 0`).
///
/// ```
/// use cpg::Hopf;
/// // mu, gamma, omega0 (1 Hz), eps, offset, scale.
/// let osc = Hopf::new(1.0, 10.0, core::f64::consts::TAU, 0.0, 0.1, 0.3)?;
/// let mut state = osc.start();
/// for _ in 0..1000 {
///     state = osc.step(state, 0.0, 1e-3); // one period without input
/// }
/// assert!((state.x - 1.0).abs() < 1e-9 && state.y.abs() < 1e-9);
/// assert!((osc.output(&state) - 0.4).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Hopf {
    mu: f64,
    gamma: f64,
    omega0: f64,
    eps: f64,
    offset: f64,
    scale: f64,
}

impl Hopf {
    /// Validates and builds an oscillator from `mu`, `gamma`, `omega0` (rad/s), `eps`,
    /// `offset` (rad) and `scale` (rad).
    ///
    /// # Errors
    /// [`HopfError::NotFinite`] for NaN or infinite values (checked first, in argument
    /// order); [`HopfError::NotPositive`] when `mu`, `gamma` or `omega0` is not strictly
    /// positive; [`HopfError::Negative`] when `eps` is negative.
    pub fn new(
        mu: f64,
        gamma: f64,
        omega0: f64,
        eps: f64,
        offset: f64,
        scale: f64,
    ) -> Result<Self, HopfError> {
        use HopfParam as P;
        let all = [
            (P::Mu, mu),
            (P::Gamma, gamma),
            (P::Omega0, omega0),
            (P::Eps, eps),
            (P::Offset, offset),
            (P::Scale, scale),
        ];
        for (param, value) in all {
            if !value.is_finite() {
                return Err(HopfError::NotFinite { param, value });
            }
        }
        for (param, value) in [(P::Mu, mu), (P::Gamma, gamma), (P::Omega0, omega0)] {
            if value <= 0.0 {
                return Err(HopfError::NotPositive { param, value });
            }
        }
        if eps < 0.0 {
            return Err(HopfError::Negative {
                param: P::Eps,
                value: eps,
            });
        }
        Ok(Self {
            mu,
            gamma,
            omega0,
            eps,
            offset,
            scale,
        })
    }

    /// `mu`.
    pub fn mu(&self) -> f64 {
        self.mu
    }
    /// `gamma` (1/s).
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
    /// `omega0` (rad/s).
    pub fn omega0(&self) -> f64 {
        self.omega0
    }
    /// `eps`.
    pub fn eps(&self) -> f64 {
        self.eps
    }
    /// `offset` (rad).
    pub fn offset(&self) -> f64 {
        self.offset
    }
    /// `scale` (rad).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The documented start: on the limit cycle at `x = sqrt(mu)`, `y = 0`, turning at
    /// `omega = omega0`.
    ///
    /// ```
    /// use cpg::{Hopf, HopfState};
    /// let osc = Hopf::new(4.0, 10.0, 6.0, 0.5, 0.0, 0.3)?;
    /// assert_eq!(osc.start(), HopfState { x: 2.0, y: 0.0, omega: 6.0 });
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline]
    pub fn start(&self) -> HopfState {
        let (x, y, omega) = self.lanes().start();
        HopfState { x, y, omega }
    }

    /// The right-hand side `[dx, dy, domega]/dt` at `s = [x, y, omega]` under the input `f`.
    ///
    /// ```
    /// use cpg::Hopf;
    /// let osc = Hopf::new(1.0, 10.0, 6.0, 0.5, 0.0, 0.3)?;
    /// // On the cycle the radial term vanishes: a pure rotation at omega.
    /// assert_eq!(osc.derivative(&[0.0, 1.0, 6.0], 0.0), [-6.0, 0.0, 0.0]);
    /// // At the origin the input moves x but not the frequency.
    /// assert_eq!(osc.derivative(&[0.0, 0.0, 6.0], 2.0), [1.0, 0.0, 0.0]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline]
    pub fn derivative(&self, s: &[f64; 3], f: f64) -> [f64; 3] {
        let (dx, dy, dw) = self.lanes().derivative(s[0], s[1], s[2], self.eps * f);
        [dx, dy, dw]
    }

    /// Advances `state` by one classic RK4 step of `dt` seconds, with `input` (`F`) held
    /// constant over the step. This is [`HopfLanes::step`] at one lane (`f64`), so it gives
    /// the same bits as a batched rollout.
    ///
    /// ```
    /// use cpg::Hopf;
    /// let osc = Hopf::new(1.0, 10.0, 6.0, 0.5, 0.0, 0.3)?;
    /// let next = osc.step(osc.start(), 1.0, 1e-3);
    /// assert!(next.x > 0.0 && next.y > 0.0);
    /// assert!(next.omega < 6.0); // F > 0 while y > 0 lowers omega
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline(always)]
    pub fn step(&self, state: HopfState, input: f64, dt: f64) -> HopfState {
        let (x, y, omega) = self.lanes().step(state.x, state.y, state.omega, input, dt);
        HopfState { x, y, omega }
    }

    /// The output `offset + scale x` (rad), the joint angle reference.
    ///
    /// ```
    /// use cpg::{Hopf, HopfState};
    /// let osc = Hopf::new(1.0, 10.0, 6.0, 0.5, 0.1, 0.5)?;
    /// assert_eq!(osc.output(&HopfState { x: -1.0, y: 0.0, omega: 6.0 }), -0.4);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline(always)]
    pub fn output(&self, state: &HopfState) -> f64 {
        self.lanes().output(state.x)
    }

    /// This oscillator as one lane.
    #[inline(always)]
    fn lanes(&self) -> HopfLanes<f64> {
        HopfLanes::from_oscillators((), &[*self])
    }
}

/// Hopf oscillators stepped together, one per lane of `L` (structure of arrays).
///
/// Its [`step`](Self::step) is the only implementation of the oscillator's RK4 step:
/// [`Hopf::step`] calls it with `L = f64`, so a batch and a single oscillator agree to the
/// bit. States are passed as `(x, y, omega)`, each lane one oscillator.
///
/// ```
/// use cpg::{Hopf, HopfLanes};
/// use lanes::{Lane, Lanes};
/// let a = Hopf::new(1.0, 10.0, 6.0, 0.5, 0.0, 0.3)?;
/// let b = Hopf::new(0.25, 5.0, 9.0, 2.0, 0.2, 0.6)?;
/// let batch = HopfLanes::<Lanes<2>>::from_oscillators((), &[a, b]);
/// let (x, y, omega) = batch.start();
/// let (x, y, omega) = batch.step(x, y, omega, Lanes([1.0, -0.5]), 1e-3);
/// let one = b.step(b.start(), -0.5, 1e-3);
/// assert_eq!((x.lane(1), y.lane(1), omega.lane(1)), (one.x, one.y, one.omega));
/// assert_eq!(batch.output(x).lane(1), b.output(&one));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct HopfLanes<L> {
    mu: L,
    gamma: L,
    omega0: L,
    eps: L,
    offset: L,
    scale: L,
}

impl<L: Lane> HopfLanes<L> {
    /// Lane `i` is `oscillators[i]`; lanes past the end of `oscillators` repeat its last one.
    ///
    /// # Panics
    /// If `oscillators` is empty.
    #[inline(always)]
    pub fn from_oscillators(token: L::Token, oscillators: &[Hopf]) -> Self {
        let last = oscillators.len() - 1;
        Self::from_fn(token, |i| oscillators[i.min(last)])
    }

    /// Lane `i` is `oscillator(i)`.
    #[inline(always)]
    pub fn from_fn(token: L::Token, oscillator: impl Fn(usize) -> Hopf) -> Self {
        let field = |f: fn(&Hopf) -> f64| L::from_fn(token, |i| f(&oscillator(i)));
        Self {
            mu: field(|o| o.mu),
            gamma: field(|o| o.gamma),
            omega0: field(|o| o.omega0),
            eps: field(|o| o.eps),
            offset: field(|o| o.offset),
            scale: field(|o| o.scale),
        }
    }

    /// [`Hopf::start`] per lane, as `(x, y, omega) = (sqrt(mu), 0, omega0)`.
    #[inline(always)]
    pub fn start(&self) -> (L, L, L) {
        (lanes::sqrt(self.mu), self.mu.splat(0.0), self.omega0)
    }

    /// `(dx/dt, dy/dt, domega/dt)` per lane, under the scaled input `eps_f = eps F`.
    ///
    /// `domega/dt = -eps F y / r` is computed as `-(eps F) (y / r)`, and is `0` where
    /// `r = sqrt(x^2 + y^2)` is `0` (not `> 0`: also where `r` is NaN), so the origin
    /// gives no `0 / 0`.
    #[inline(always)]
    pub fn derivative(&self, x: L, y: L, omega: L, eps_f: L) -> (L, L, L) {
        let r = lanes::sqrt(x * x + y * y);
        let radial = self.gamma * (self.mu - r * r);
        let turning = r.gt(r.splat(0.0));
        let sin = L::select(
            turning,
            y / L::select(turning, r, r.splat(1.0)),
            r.splat(0.0),
        );
        (
            radial * x - omega * y + eps_f,
            radial * y + omega * x,
            -eps_f * sin,
        )
    }

    /// One classic RK4 step of `dt` per lane, `input` (`F`) held over the step; the
    /// arithmetic is [`rk4_step`](crate::rk4_step)'s, in the same order.
    #[inline(always)]
    pub fn step(&self, x: L, y: L, omega: L, input: L, dt: f64) -> (L, L, L) {
        let eps_f = self.eps * input;
        let half = 0.5 * dt;
        let (k1x, k1y, k1w) = self.derivative(x, y, omega, eps_f);
        let (k2x, k2y, k2w) =
            self.derivative(x + k1x * half, y + k1y * half, omega + k1w * half, eps_f);
        let (k3x, k3y, k3w) =
            self.derivative(x + k2x * half, y + k2y * half, omega + k2w * half, eps_f);
        let (k4x, k4y, k4w) = self.derivative(x + k3x * dt, y + k3y * dt, omega + k3w * dt, eps_f);
        let sixth = dt / 6.0;
        (
            x + (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * sixth,
            y + (k1y + k2y * 2.0 + k3y * 2.0 + k4y) * sixth,
            omega + (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * sixth,
        )
    }

    /// The output `offset + scale x` (rad) per lane.
    #[inline(always)]
    pub fn output(&self, x: L) -> L {
        self.offset + self.scale * x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(variant, param, value bits)` of an error, comparable even for NaN values.
    fn key(e: &HopfError) -> (u8, HopfParam, u64) {
        match *e {
            HopfError::NotFinite { param, value } => (0, param, value.to_bits()),
            HopfError::NotPositive { param, value } => (1, param, value.to_bits()),
            HopfError::Negative { param, value } => (2, param, value.to_bits()),
        }
    }

    #[test]
    fn rejects_bad_parameters_with_the_field_named() {
        use HopfError as E;
        use HopfParam as P;
        let nan = f64::NAN;
        let cases = [
            (
                Hopf::new(nan, 10.0, 6.0, 0.5, 0.0, 0.3),
                E::NotFinite {
                    param: P::Mu,
                    value: nan,
                },
            ),
            (
                Hopf::new(-1.0, 10.0, 6.0, 0.5, 0.0, 0.3),
                E::NotPositive {
                    param: P::Mu,
                    value: -1.0,
                },
            ),
            (
                Hopf::new(1.0, -2.0, 6.0, 0.5, 0.0, 0.3),
                E::NotPositive {
                    param: P::Gamma,
                    value: -2.0,
                },
            ),
            (
                Hopf::new(1.0, 10.0, 0.0, 0.5, 0.0, 0.3),
                E::NotPositive {
                    param: P::Omega0,
                    value: 0.0,
                },
            ),
            (
                Hopf::new(1.0, 10.0, f64::INFINITY, 0.5, 0.0, 0.3),
                E::NotFinite {
                    param: P::Omega0,
                    value: f64::INFINITY,
                },
            ),
            (
                Hopf::new(1.0, 10.0, 6.0, -0.1, 0.0, 0.3),
                E::Negative {
                    param: P::Eps,
                    value: -0.1,
                },
            ),
            (
                Hopf::new(1.0, 10.0, 6.0, 0.5, nan, 0.3),
                E::NotFinite {
                    param: P::Offset,
                    value: nan,
                },
            ),
            (
                Hopf::new(1.0, 10.0, 6.0, 0.5, 0.0, f64::NEG_INFINITY),
                E::NotFinite {
                    param: P::Scale,
                    value: f64::NEG_INFINITY,
                },
            ),
        ];
        for (got, want) in cases {
            assert_eq!(key(&got.unwrap_err()), key(&want));
        }
        // No coupling, a negative offset and a negative scale are legal.
        assert!(Hopf::new(1.0, 10.0, 6.0, 0.0, -0.5, -0.3).is_ok());
    }

    #[test]
    fn the_origin_is_a_fixed_point_without_input() {
        let osc = Hopf::new(1.0, 10.0, 6.0, 0.5, 0.0, 0.3).unwrap();
        let rest = HopfState {
            x: 0.0,
            y: 0.0,
            omega: 6.0,
        };
        assert_eq!(osc.step(rest, 0.0, 1e-3), rest);
        // With input, x moves off the origin; the frequency's guard keeps it finite.
        let next = osc.step(rest, 1.0, 1e-3);
        assert!(next.x > 0.0 && next.omega.is_finite());
    }

    #[test]
    fn without_coupling_the_input_is_ignored() {
        let osc = Hopf::new(1.0, 10.0, 6.0, 0.0, 0.0, 0.3).unwrap();
        let s = osc.start();
        assert_eq!(osc.step(s, 5.0, 1e-3), osc.step(s, 0.0, 1e-3));
    }
}
