#![no_std]
//! Values stepped together in SIMD lanes, one per genome, and the model's math on them.
//!
//! [`Lane`] is what the model code is written against: arithmetic with `+ - * /`,
//! comparisons giving a [`LaneMask`], a branch-free [`Lane::select`], and the few bit-level
//! operations the math needs. Its implementations are
//!
//! - `f64` itself: one lane, the scalar model (traces, `simulate`, the bench loop); with the
//!   `std` feature its [`Lane::mul_add`] is `f64::mul_add`, one FMA instruction inside a
//!   `#[target_feature(enable = "fma")]` function (prove FMA with an [`FmaToken`]), libm's
//!   `fma` without `std`;
//! - [`Lanes<N>`]: `N` lanes in a plain array, portable (LLVM vectorises what it can);
//! - [`Avx2<K>`] and [`Avx512<K>`] (x86_64): `K` native vectors of 4 or 8 lanes, built only
//!   from an [`Avx2Token`] (AVX2 and FMA) or [`Avx512Token`] (AVX-512F), which exist only once
//!   the instruction set was detected on this machine.
//!
//! # One set of math
//! Every function here ([`tanh`], [`exp`], [`sin_cos`], [`atan2`], [`sqrt`]) is written once, generic
//! over [`Lane`], from operations IEEE 754 rounds correctly and identically in scalar and
//! vector registers (`+ - * /`, the fused multiply-add [`Lane::mul_add`], `sqrt`,
//! comparisons, sign and exponent bits). A fused multiply-add is used only where the code
//! says `mul_add` (Rust never contracts `a * b + c` by itself), and it is correctly rounded
//! whether the FMA instruction or libm's software `fma` computes it. So
//! lane `i` of a batched result is the same bits as the `f64` result for lane `i`'s input,
//! at every width and on every instruction set. `tanh`, `exp`, `sin_cos` and `atan2` are polynomial
//! approximations written here for that reason: a libm call cannot be vectorised, and a
//! vectorised libm would differ from the scalar one in the last bits.
//!
//! Accuracy against libm, measured by `tests/accuracy.rs` over the model's ranges: [`tanh`]
//! ≤ 3 ulp, [`exp`] ≤ 1 ulp for `x` in `[-708, 709]`, [`sin_cos`] ≤ 2 ulp for `|x| ≤ 1e5`, [`atan2`] ≤ 2 ulp, [`sqrt`] correctly
//! rounded.
//!
//! ```
//! use lanes::{Lane, Lanes};
//! let x = Lanes([0.0, 0.5, -1.0, 3.0]);
//! let t = lanes::tanh(x);
//! for i in 0..4 {
//!     // Lane by lane, the same bits as the scalar function.
//!     assert_eq!(t.lane(i).to_bits(), lanes::tanh(x.lane(i)).to_bits());
//!     assert!((t.lane(i) - libm::tanh(x.lane(i))).abs() <= 4.0 * f64::EPSILON);
//! }
//! ```

#[cfg(feature = "std")]
extern crate std;

use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

mod math;
mod portable;
mod scalar;
#[cfg(target_arch = "x86_64")]
mod x86;

pub use math::{atan2, exp, sin_cos, sqrt, tanh};
pub use portable::{Lanes, Mask};
#[cfg(target_arch = "x86_64")]
pub use x86::{Avx2, Avx2Mask, Avx2Token, Avx512, Avx512Mask, Avx512Token, FmaToken};

/// A per-lane condition, the result of comparing [`Lane`]s.
pub trait LaneMask:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Whether every lane is set.
    fn all(self) -> bool;
    /// Lane `i` (`i < LANES`).
    fn lane(self, i: usize) -> bool;
}

/// `LANES` f64 values operated on together.
///
/// Every operation works lane by lane and is correctly rounded IEEE 754 arithmetic, so a
/// generic function gives lane for lane the same bits at every implementation.
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// Its comparison results.
    type Mask: LaneMask;
    /// What building a value needs: `()`, or the proof that the instruction set exists.
    type Token: Copy;
    /// The number of lanes.
    const LANES: usize;

    /// Lane `i` is `f(i)`.
    fn from_fn(token: Self::Token, f: impl FnMut(usize) -> f64) -> Self;
    /// Every lane `x` (the same kind of value as `self`; `self` is only its proof of kind).
    fn splat(self, x: f64) -> Self;
    /// Lane `i` (`i < LANES`).
    fn lane(self, i: usize) -> f64;

    /// `self < other` per lane (false where either is NaN).
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other` per lane (false where either is NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// `self > other` per lane (false where either is NaN).
    fn gt(self, other: Self) -> Self::Mask;
    /// `self >= other` per lane (false where either is NaN).
    fn ge(self, other: Self) -> Self::Mask;
    /// `self == other` per lane (false where either is NaN; `-0 == +0`).
    fn eq(self, other: Self) -> Self::Mask;
    /// Where the sign bit is set (negative numbers, `-0.0`, negative NaNs).
    fn sign_bit(self) -> Self::Mask;
    /// Per lane `if mask { yes } else { no }`, without a branch.
    fn select(mask: Self::Mask, yes: Self, no: Self) -> Self;

    /// `|x|` (clears the sign bit).
    fn abs(self) -> Self;
    /// The magnitude of `self` with the sign of `sign`.
    fn copysign(self, sign: Self) -> Self;
    /// `self * b + c` with one rounding (IEEE 754 fusedMultiplyAdd): correctly rounded, so
    /// the hardware instruction and libm's software version give the same bits.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// The correctly rounded square root.
    fn sqrt(self) -> Self;
    /// `2^k` for lanes holding whole numbers `k` in `-1022..=1023`.
    fn exp2_int(self) -> Self;

    /// `self * b + c` with one rounding, for constant `b` and `c`.
    #[inline(always)]
    fn mul_add_c(self, b: f64, c: f64) -> Self {
        self.mul_add(self.splat(b), self.splat(c))
    }

    /// Where the lane is neither NaN nor infinite.
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        // |x| < inf is false for NaN and for ±inf.
        self.abs().lt(self.splat(f64::INFINITY))
    }
}

/// `1.5 * 2^52`: adding it rounds a float below `2^51` in magnitude to the nearest integer,
/// which then sits in the low mantissa bits (two's complement).
pub(crate) const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// `2^k` from the bits of `k + ROUNDER` (`k` whole, in `-1022..=1023`): the exponent field.
#[inline(always)]
pub(crate) fn exp2_bits(shifted_bits: u64) -> u64 {
    shifted_bits
        .wrapping_sub(ROUNDER.to_bits())
        .wrapping_add(1023)
        << 52
}
