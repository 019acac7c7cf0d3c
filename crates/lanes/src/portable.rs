//! [`Lanes<N>`]: `N` lanes in a plain array, for any target.

use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use crate::{Lane, LaneMask, ROUNDER, exp2_bits};

const SIGN: u64 = 1 << 63;

/// `N` f64 values operated on together, one per lane, in a plain array: the portable
/// [`Lane`] (LLVM vectorises the element-wise loops with whatever the target has).
///
/// ```
/// use lanes::{Lane, Lanes};
/// let a = Lanes([1.0, 2.0]);
/// let b = a.splat(0.5);
/// assert_eq!((a * b + b).0, [1.0, 1.5]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const N: usize>(pub [f64; N]);

/// A per-lane condition of [`Lanes<N>`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(transparent)]
pub struct Mask<const N: usize>(pub [bool; N]);

impl<const N: usize> LaneMask for Mask<N> {
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(false, |a, &b| a | b)
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.iter().fold(true, |a, &b| a & b)
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        self.0[i]
    }
}

impl<const N: usize> Lanes<N> {
    #[inline(always)]
    fn compare(self, other: Self, f: impl Fn(f64, f64) -> bool) -> Mask<N> {
        Mask(core::array::from_fn(|i| f(self.0[i], other.0[i])))
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self(core::array::from_fn(|i| f(self.0[i])))
    }
}

impl<const N: usize> Lane for Lanes<N> {
    type Mask = Mask<N>;
    type Token = ();
    const LANES: usize = N;

    #[inline(always)]
    fn from_fn(_: (), f: impl FnMut(usize) -> f64) -> Self {
        Self(core::array::from_fn(f))
    }
    #[inline(always)]
    fn splat(self, x: f64) -> Self {
        Self([x; N])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Mask<N> {
        self.compare(other, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, other: Self) -> Mask<N> {
        self.compare(other, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> Mask<N> {
        self.compare(other, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, other: Self) -> Mask<N> {
        self.compare(other, |a, b| a >= b)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Mask<N> {
        self.compare(other, |a, b| a == b)
    }
    #[inline(always)]
    fn sign_bit(self) -> Mask<N> {
        Mask(core::array::from_fn(|i| self.0[i].to_bits() & SIGN != 0))
    }
    #[inline(always)]
    fn select(mask: Mask<N>, yes: Self, no: Self) -> Self {
        Self(core::array::from_fn(|i| {
            if mask.0[i] { yes.0[i] } else { no.0[i] }
        }))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(|x| f64::from_bits(x.to_bits() & !SIGN))
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        Self(core::array::from_fn(|i| {
            f64::from_bits((self.0[i].to_bits() & !SIGN) | (sign.0[i].to_bits() & SIGN))
        }))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Self(core::array::from_fn(|i| {
            libm::fma(self.0[i], b.0[i], c.0[i])
        }))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(libm::sqrt)
    }
    #[inline(always)]
    fn exp2_int(self) -> Self {
        self.map(|k| f64::from_bits(exp2_bits((k + ROUNDER).to_bits())))
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const N: usize> $trait for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                Self(core::array::from_fn(|i| self.0[i] $op rhs.0[i]))
            }
        }
        impl<const N: usize> $trait<f64> for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: f64) -> Self {
                Self(core::array::from_fn(|i| self.0[i] $op rhs))
            }
        }
    };
}

binary!(Add, add, +);
binary!(Sub, sub, -);
binary!(Mul, mul, *);
binary!(Div, div, /);

impl<const N: usize> Neg for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(core::array::from_fn(|i| -self.0[i]))
    }
}

impl<const N: usize> BitAnd for Mask<N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        Self(core::array::from_fn(|i| self.0[i] & rhs.0[i]))
    }
}

impl<const N: usize> BitOr for Mask<N> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        Self(core::array::from_fn(|i| self.0[i] | rhs.0[i]))
    }
}

impl<const N: usize> Not for Mask<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Self(core::array::from_fn(|i| !self.0[i]))
    }
}
