//! x86_64 backends: [`Avx2<K>`] (`K` vectors of 4 lanes) and [`Avx512<K>`] (`K` vectors of 8).
//!
//! # Safety
//! The intrinsics below need AVX2 and FMA, or AVX-512F. A value of these types can only be made by
//! `from_fn`, which takes a token, or from an existing value; a token can only be made where
//! the instruction set was detected at run time (or enabled at compile time). So holding a
//! value proves the instructions exist, which is what every `unsafe` block here relies on.
//! Call the model code from a `#[target_feature]` function so the intrinsics inline.
#![allow(unsafe_code)]

use core::arch::x86_64::*;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use crate::{Lane, LaneMask, ROUNDER};

/// The bits subtracted from `k + ROUNDER` to leave `k + 1023`.
const EXP2_OFFSET: i64 = (ROUNDER.to_bits() - 1023) as i64;

/// Proof that this machine runs the FMA instructions (the scalar `vfmadd…sd` included).
/// Build it with [`FmaToken::detect`].
///
/// It builds no lane type: it is for a `#[target_feature(enable = "fma")]` copy of scalar
/// (`f64`) code, in which [`Lane::mul_add`] on `f64` (with the `std` feature) compiles to the
/// instruction instead of a call to the C library's `fma` (the same, correctly rounded bits).
///
/// ```
/// if let Some(token) = lanes::FmaToken::detect() {
///     // Calling a `#[target_feature(enable = "fma")]` function is sound with it in hand.
///     let _ = token;
/// }
/// ```
#[derive(Debug, Clone, Copy)]
pub struct FmaToken(());

impl FmaToken {
    /// The token, if this machine has FMA (detected at run time with the `std` feature, else
    /// from the compile-time target features).
    #[inline]
    pub fn detect() -> Option<Self> {
        #[cfg(feature = "std")]
        let found = std::is_x86_feature_detected!("fma");
        #[cfg(not(feature = "std"))]
        let found = cfg!(target_feature = "fma");
        found.then_some(Self(()))
    }
}

impl From<Avx2Token> for FmaToken {
    /// AVX2 tokens prove FMA too.
    fn from(_: Avx2Token) -> Self {
        Self(())
    }
}

/// Proof that this machine runs AVX2 and FMA. Build it with [`Avx2Token::detect`].
#[derive(Debug, Clone, Copy)]
pub struct Avx2Token(());

impl Avx2Token {
    /// The token, if this machine has AVX2 and FMA (detected at run time with the `std`
    /// feature, else from the compile-time target features).
    pub fn detect() -> Option<Self> {
        #[cfg(feature = "std")]
        let found = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
        #[cfg(not(feature = "std"))]
        let found = cfg!(all(target_feature = "avx2", target_feature = "fma"));
        found.then_some(Self(()))
    }
}

/// Proof that this machine runs AVX-512F. Build it with [`Avx512Token::detect`].
#[derive(Debug, Clone, Copy)]
pub struct Avx512Token(());

impl Avx512Token {
    /// The token, if this machine has AVX-512F (detected at run time with the `std` feature,
    /// else from the compile-time target features).
    pub fn detect() -> Option<Self> {
        #[cfg(feature = "std")]
        let found = std::is_x86_feature_detected!("avx512f");
        #[cfg(not(feature = "std"))]
        let found = cfg!(target_feature = "avx512f");
        found.then_some(Self(()))
    }
}

/// `4 K` lanes in `K` AVX2 registers (with FMA).
#[derive(Debug, Clone, Copy)]
pub struct Avx2<const K: usize>([__m256d; K]);

/// A per-lane condition of [`Avx2<K>`]: the sign bit of each lane.
#[derive(Debug, Clone, Copy)]
pub struct Avx2Mask<const K: usize>([__m256d; K]);

/// `8 K` lanes in `K` AVX-512 registers.
#[derive(Debug, Clone, Copy)]
pub struct Avx512<const K: usize>([__m512d; K]);

/// A per-lane condition of [`Avx512<K>`]: one mask register per vector.
#[derive(Debug, Clone, Copy)]
pub struct Avx512Mask<const K: usize>([__mmask8; K]);

/// `K` results of `$body` for `$i` in `0..K` (each `unsafe` block: see the module's safety
/// note). No closure stands between the intrinsics and the `#[target_feature]` function they
/// must inline into, and for the register counts the kernels use (1 and 4) no loop either:
/// straight-line code. A loop per operation (as a `while` over `0..K`) left LLVM's loop
/// passes thousands of tiny loops in each wide kernel, most of the kernels crate's compile
/// time (`docs/performance.md`, the build); other counts still loop.
macro_rules! each {
    ($k:expr, |$i:ident| $body:expr) => {{
        let mut out = [unsafe { core::mem::zeroed() }; $k];
        if $k == 1 {
            let $i = 0;
            out[0] = unsafe { $body };
        } else if $k == 4 {
            {
                let $i = 0;
                out[0] = unsafe { $body };
            }
            {
                let $i = 1;
                out[1] = unsafe { $body };
            }
            {
                let $i = 2;
                out[2] = unsafe { $body };
            }
            {
                let $i = 3;
                out[3] = unsafe { $body };
            }
        } else {
            let mut $i = 0;
            while $i < $k {
                out[$i] = unsafe { $body };
                $i += 1;
            }
        }
        out
    }};
}

/// `f` of each pair of `K` values, without a loop for 1 and 4 (see [`each!`]): for the masks'
/// bit operations, which need no intrinsic.
#[inline(always)]
fn zip_with<T: Copy, const K: usize>(a: [T; K], b: [T; K], f: impl Fn(T, T) -> T) -> [T; K] {
    let mut out = a;
    match K {
        1 => out[0] = f(a[0], b[0]),
        4 => {
            out[0] = f(a[0], b[0]);
            out[1] = f(a[1], b[1]);
            out[2] = f(a[2], b[2]);
            out[3] = f(a[3], b[3]);
        }
        _ => {
            for (o, (&x, &y)) in out.iter_mut().zip(a.iter().zip(&b)) {
                *o = f(x, y);
            }
        }
    }
    out
}

/// Whether `f` holds for any of `K` values, without a loop for 1 and 4 (see [`each!`]).
#[inline(always)]
fn any_of<T: Copy, const K: usize>(xs: [T; K], f: impl Fn(T) -> bool) -> bool {
    match K {
        1 => f(xs[0]),
        4 => f(xs[0]) | f(xs[1]) | f(xs[2]) | f(xs[3]),
        _ => xs.iter().any(|&x| f(x)),
    }
}

macro_rules! arithmetic {
    ($ty:ident, $add:ident, $sub:ident, $mul:ident, $div:ident, $set1:ident) => {
        arithmetic!(@op $ty, Add, add, $add, $set1);
        arithmetic!(@op $ty, Sub, sub, $sub, $set1);
        arithmetic!(@op $ty, Mul, mul, $mul, $set1);
        arithmetic!(@op $ty, Div, div, $div, $set1);
    };
    (@op $ty:ident, $trait:ident, $method:ident, $intrinsic:ident, $set1:ident) => {
        impl<const K: usize> $trait for $ty<K> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                Self(each!(K, |i| $intrinsic(self.0[i], rhs.0[i])))
            }
        }
        impl<const K: usize> $trait<f64> for $ty<K> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: f64) -> Self {
                Self(each!(K, |i| $intrinsic(self.0[i], $set1(rhs))))
            }
        }
    };
}

arithmetic!(
    Avx2,
    _mm256_add_pd,
    _mm256_sub_pd,
    _mm256_mul_pd,
    _mm256_div_pd,
    _mm256_set1_pd
);
arithmetic!(
    Avx512,
    _mm512_add_pd,
    _mm512_sub_pd,
    _mm512_mul_pd,
    _mm512_div_pd,
    _mm512_set1_pd
);

// ---- AVX2 ----

#[inline(always)]
fn sign256() -> __m256d {
    // SAFETY: see the module's note (only reached from methods of existing values).
    unsafe { _mm256_set1_pd(-0.0) }
}

impl<const K: usize> Neg for Avx2<K> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(each!(K, |i| _mm256_xor_pd(self.0[i], sign256())))
    }
}

impl<const K: usize> BitAnd for Avx2Mask<K> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        Self(each!(K, |i| _mm256_and_pd(self.0[i], rhs.0[i])))
    }
}

impl<const K: usize> BitOr for Avx2Mask<K> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        Self(each!(K, |i| _mm256_or_pd(self.0[i], rhs.0[i])))
    }
}

impl<const K: usize> Not for Avx2Mask<K> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        // Only the sign bits carry the mask; flipping them is enough.
        Self(each!(K, |i| _mm256_xor_pd(self.0[i], sign256())))
    }
}

impl<const K: usize> LaneMask for Avx2Mask<K> {
    #[inline(always)]
    fn any(self) -> bool {
        any_of(each!(K, |i| _mm256_movemask_pd(self.0[i])), |m| m != 0)
    }
    #[inline(always)]
    fn all(self) -> bool {
        !any_of(each!(K, |i| _mm256_movemask_pd(self.0[i])), |m| m != 0b1111)
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        (unsafe { _mm256_movemask_pd(self.0[i / 4]) } >> (i % 4)) & 1 == 1
    }
}

impl<const K: usize> Lane for Avx2<K> {
    type Mask = Avx2Mask<K>;
    type Token = Avx2Token;
    const LANES: usize = 4 * K;

    #[inline(always)]
    fn from_fn(_: Avx2Token, mut f: impl FnMut(usize) -> f64) -> Self {
        let lanes: [[f64; 4]; K] = core::array::from_fn(|i| core::array::from_fn(|j| f(4 * i + j)));
        Self(each!(K, |i| _mm256_loadu_pd(lanes[i].as_ptr())))
    }
    #[inline(always)]
    fn splat(self, x: f64) -> Self {
        Self(each!(K, |_i| _mm256_set1_pd(x)))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        let mut out = [0.0; 4];
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0[i / 4]) };
        out[i % 4]
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Avx2Mask<K> {
        Avx2Mask(each!(K, |i| _mm256_cmp_pd::<_CMP_LT_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn le(self, other: Self) -> Avx2Mask<K> {
        Avx2Mask(each!(K, |i| _mm256_cmp_pd::<_CMP_LE_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn gt(self, other: Self) -> Avx2Mask<K> {
        Avx2Mask(each!(K, |i| _mm256_cmp_pd::<_CMP_GT_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn ge(self, other: Self) -> Avx2Mask<K> {
        Avx2Mask(each!(K, |i| _mm256_cmp_pd::<_CMP_GE_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Avx2Mask<K> {
        Avx2Mask(each!(K, |i| _mm256_cmp_pd::<_CMP_EQ_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn sign_bit(self) -> Avx2Mask<K> {
        Avx2Mask(self.0)
    }
    #[inline(always)]
    fn select(mask: Avx2Mask<K>, yes: Self, no: Self) -> Self {
        Self(each!(K, |i| _mm256_blendv_pd(no.0[i], yes.0[i], mask.0[i])))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(each!(K, |i| _mm256_andnot_pd(sign256(), self.0[i])))
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        Self(each!(K, |i| _mm256_or_pd(
            _mm256_andnot_pd(sign256(), self.0[i]),
            _mm256_and_pd(sign256(), sign.0[i]),
        )))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Self(each!(K, |i| _mm256_fmadd_pd(self.0[i], b.0[i], c.0[i])))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(each!(K, |i| _mm256_sqrt_pd(self.0[i])))
    }
    #[inline(always)]
    fn exp2_int(self) -> Self {
        Self(each!(K, |i| {
            let shifted = _mm256_castpd_si256(_mm256_add_pd(self.0[i], _mm256_set1_pd(ROUNDER)));
            let biased = _mm256_sub_epi64(shifted, _mm256_set1_epi64x(EXP2_OFFSET));
            _mm256_castsi256_pd(_mm256_slli_epi64::<52>(biased))
        }))
    }
}

// ---- AVX-512 ----

#[inline(always)]
fn sign512() -> __m512i {
    // SAFETY: see the module's note (only reached from methods of existing values).
    unsafe { _mm512_set1_epi64(i64::MIN) }
}

impl<const K: usize> Neg for Avx512<K> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(each!(K, |i| _mm512_castsi512_pd(_mm512_xor_si512(
            _mm512_castpd_si512(self.0[i]),
            sign512(),
        ))))
    }
}

impl<const K: usize> BitAnd for Avx512Mask<K> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        Self(zip_with(self.0, rhs.0, |a, b| a & b))
    }
}

impl<const K: usize> BitOr for Avx512Mask<K> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        Self(zip_with(self.0, rhs.0, |a, b| a | b))
    }
}

impl<const K: usize> Not for Avx512Mask<K> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Self(zip_with(self.0, self.0, |a, _| !a))
    }
}

impl<const K: usize> LaneMask for Avx512Mask<K> {
    #[inline(always)]
    fn any(self) -> bool {
        any_of(self.0, |m| m != 0)
    }
    #[inline(always)]
    fn all(self) -> bool {
        !any_of(self.0, |m| m != 0xff)
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        (self.0[i / 8] >> (i % 8)) & 1 == 1
    }
}

impl<const K: usize> Lane for Avx512<K> {
    type Mask = Avx512Mask<K>;
    type Token = Avx512Token;
    const LANES: usize = 8 * K;

    #[inline(always)]
    fn from_fn(_: Avx512Token, mut f: impl FnMut(usize) -> f64) -> Self {
        let lanes: [[f64; 8]; K] = core::array::from_fn(|i| core::array::from_fn(|j| f(8 * i + j)));
        Self(each!(K, |i| _mm512_loadu_pd(lanes[i].as_ptr())))
    }
    #[inline(always)]
    fn splat(self, x: f64) -> Self {
        Self(each!(K, |_i| _mm512_set1_pd(x)))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        let mut out = [0.0; 8];
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0[i / 8]) };
        out[i % 8]
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Avx512Mask<K> {
        Avx512Mask(each!(K, |i| _mm512_cmp_pd_mask::<_CMP_LT_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn le(self, other: Self) -> Avx512Mask<K> {
        Avx512Mask(each!(K, |i| _mm512_cmp_pd_mask::<_CMP_LE_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn gt(self, other: Self) -> Avx512Mask<K> {
        Avx512Mask(each!(K, |i| _mm512_cmp_pd_mask::<_CMP_GT_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn ge(self, other: Self) -> Avx512Mask<K> {
        Avx512Mask(each!(K, |i| _mm512_cmp_pd_mask::<_CMP_GE_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Avx512Mask<K> {
        Avx512Mask(each!(K, |i| _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(
            self.0[i], other.0[i]
        )))
    }
    #[inline(always)]
    fn sign_bit(self) -> Avx512Mask<K> {
        Avx512Mask(each!(K, |i| _mm512_cmplt_epi64_mask(
            _mm512_castpd_si512(self.0[i]),
            _mm512_setzero_si512(),
        )))
    }
    #[inline(always)]
    fn select(mask: Avx512Mask<K>, yes: Self, no: Self) -> Self {
        Self(each!(K, |i| _mm512_mask_blend_pd(
            mask.0[i], no.0[i], yes.0[i]
        )))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(each!(K, |i| _mm512_castsi512_pd(_mm512_andnot_si512(
            sign512(),
            _mm512_castpd_si512(self.0[i]),
        ))))
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        Self(each!(K, |i| _mm512_castsi512_pd(_mm512_or_si512(
            _mm512_andnot_si512(sign512(), _mm512_castpd_si512(self.0[i])),
            _mm512_and_si512(sign512(), _mm512_castpd_si512(sign.0[i])),
        ))))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Self(each!(K, |i| _mm512_fmadd_pd(self.0[i], b.0[i], c.0[i])))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(each!(K, |i| _mm512_sqrt_pd(self.0[i])))
    }
    #[inline(always)]
    fn exp2_int(self) -> Self {
        Self(each!(K, |i| {
            let shifted = _mm512_castpd_si512(_mm512_add_pd(self.0[i], _mm512_set1_pd(ROUNDER)));
            let biased = _mm512_sub_epi64(shifted, _mm512_set1_epi64(EXP2_OFFSET));
            _mm512_castsi512_pd(_mm512_slli_epi64::<52>(biased))
        }))
    }
}
