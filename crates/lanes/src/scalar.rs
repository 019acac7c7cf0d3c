//! `f64` as a one-lane [`Lane`]: the scalar model.

use crate::{Lane, LaneMask, ROUNDER, exp2_bits};

const SIGN: u64 = 1 << 63;

impl LaneMask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
}

impl Lane for f64 {
    type Mask = bool;
    type Token = ();
    const LANES: usize = 1;

    #[inline(always)]
    fn from_fn(_: (), mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn splat(self, x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn ge(self, other: Self) -> bool {
        self >= other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn sign_bit(self) -> bool {
        self.to_bits() & SIGN != 0
    }
    #[inline(always)]
    fn select(mask: bool, yes: Self, no: Self) -> Self {
        if mask { yes } else { no }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::from_bits(self.to_bits() & !SIGN)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::from_bits((self.to_bits() & !SIGN) | (sign.to_bits() & SIGN))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        // With `std`: LLVM's `llvm.fma.f64`, correctly rounded like libm's `fma`, so the same
        // bits. In code compiled for FMA (a `#[target_feature(enable = "fma")]` function, see
        // `FmaToken`) it is one `vfmadd` instruction; elsewhere a call to the C library's
        // `fma`. Without `std` (no_std builds): libm's `fma`, which picks the instruction at
        // run time behind a function pointer.
        #[cfg(feature = "std")]
        {
            f64::mul_add(self, b, c)
        }
        #[cfg(not(feature = "std"))]
        {
            libm::fma(self, b, c)
        }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // With `std`: `f64::sqrt` (LLVM's `llvm.sqrt.f64`, correctly rounded like libm's, so
        // the same bits), which compiles to `vsqrtsd` in code built for AVX or FMA. libm's
        // `sqrt` is the legacy-SSE `sqrtsd` as inline assembly, which in such code pays the
        // SSE/AVX transition penalty once the upper register halves are in use.
        #[cfg(feature = "std")]
        {
            f64::sqrt(self)
        }
        #[cfg(not(feature = "std"))]
        {
            libm::sqrt(self)
        }
    }
    #[inline(always)]
    fn exp2_int(self) -> Self {
        f64::from_bits(exp2_bits((self + ROUNDER).to_bits()))
    }
}
