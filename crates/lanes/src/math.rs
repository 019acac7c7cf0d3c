//! `tanh`, `exp`, `sin_cos`, `atan2` and `sqrt`, generic over [`Lane`], from IEEE basic operations.
//!
//! Each reduces its argument exactly (or to well below an ulp) and evaluates a polynomial by
//! Estrin's scheme (a shorter dependency chain than Horner's for the same operations), every
//! `a * b + c` of it a fused [`Lane::mul_add`] (one rounding, one instruction). Every
//! branch of a piecewise formula is computed and one is chosen per lane with
//! [`Lane::select`], so lanes never diverge in control flow.

// The constants are fdlibm's, written as it publishes them (more digits than an f64 holds;
// each parses to the published bit pattern).
#![allow(clippy::excessive_precision)]

use crate::{Lane, ROUNDER};

/// Rounds to the nearest integer (ties to even) for `|x| < 2^51`.
#[inline(always)]
fn round<L: Lane>(x: L) -> L {
    (x + ROUNDER) - ROUNDER
}

// ln 2 split so that k * LN2_HI is exact for |k| < 2^11 (fdlibm's constants).
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
const INV_LN2: f64 = core::f64::consts::LOG2_E;

/// `exp(r) - 1` for `|r| <= ln2 / 2` by its Taylor series to `r^13` (the next term is below
/// `2^-56` relative there).
#[inline(always)]
fn expm1_small<L: Lane>(r: L) -> L {
    const C: [f64; 12] = [
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    // No closure for the pairs: in a wide kernel LLVM may leave a closure out of line, and
    // every intrinsic in it becomes a call.
    let b0 = r.mul_add_c(C[3], C[2]).mul_add(r2, r.mul_add_c(C[1], C[0]));
    let b1 = r.mul_add_c(C[7], C[6]).mul_add(r2, r.mul_add_c(C[5], C[4]));
    let b2 = r
        .mul_add_c(C[11], C[10])
        .mul_add(r2, r.mul_add_c(C[9], C[8]));
    let p = b2.mul_add(r8, b1.mul_add(r4, b0));
    r2.mul_add(p, r)
}

/// Hyperbolic tangent, lane by lane. Within 3 ulp of libm's `tanh` for all finite inputs;
/// odd, `tanh(±0) = ±0`, `±1` beyond `|x| = 20`, NaN for NaN.
///
/// `tanh x = sign(x) · (−m / (m + 2))` with `m = expm1(−2|x|)`, and `m = 2^k (expm1 r + 1) − 1`
/// after reducing `−2|x| = k ln 2 + r`.
///
/// ```
/// assert_eq!(lanes::tanh(0.0_f64), 0.0);
/// assert!((lanes::tanh(0.5_f64) - 0.46211715726000974).abs() < 1e-16);
/// ```
#[inline(always)]
pub fn tanh<L: Lane>(x: L) -> L {
    let u = x.abs() * 2.0;
    // Beyond 40, exp(-u) < 2^-57 and the result rounds to 1; the clamp keeps 2^k normal.
    // NaN compares false and stays NaN.
    let forty = x.splat(40.0);
    let t = -L::select(u.gt(forty), forty, u);
    let k = round(t * INV_LN2);
    let r = k.mul_add(x.splat(-LN2_LO), k.mul_add(x.splat(-LN2_HI), t));
    let p = expm1_small(r);
    let scale = k.exp2_int();
    let m = scale.mul_add(p, scale - 1.0);
    let y = -m / (m + 2.0);
    y.copysign(x)
}

/// `e^x`, lane by lane. Within 1 ulp of libm's `exp` for `x` in `[-708, 709]`; `0` below
/// `-708` (where `e^x` nears the subnormals: flushed to zero), `+∞` above `709` (`e^x`
/// overflows at 709.78; the values between are not needed), `exp(±0) = 1`, NaN for NaN.
///
/// `x = k ln 2 + r` with `|r| <= ln2 / 2`, then `e^x = 2^k (expm1 r + 1)` with one rounding.
///
/// ```
/// assert_eq!(lanes::exp(0.0_f64), 1.0);
/// assert!((lanes::exp(-1.0_f64) - 0.36787944117144233).abs() < 1e-16);
/// assert_eq!(lanes::exp(-1e3_f64), 0.0);
/// ```
#[inline(always)]
pub fn exp<L: Lane>(x: L) -> L {
    let (lo, hi) = (x.splat(-708.0), x.splat(709.0));
    let (under, over) = (x.lt(lo), x.gt(hi));
    // Clamped so that 2^k stays normal; NaN compares false and stays NaN.
    let t = L::select(under, lo, L::select(over, hi, x));
    let k = round(t * INV_LN2);
    let r = k.mul_add(x.splat(-LN2_LO), k.mul_add(x.splat(-LN2_HI), t));
    let scale = k.exp2_int();
    let y = scale.mul_add(expm1_small(r), scale);
    L::select(
        under,
        x.splat(0.0),
        L::select(over, x.splat(f64::INFINITY), y),
    )
}

// pi/2 in three pieces (fdlibm's rem_pio2): PIO2_1 and PIO2_2 have 33 significant bits, so
// q * PIO2_1 and q * PIO2_2 are exact for |q| < 2^20.
const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;

/// `c[0] + c[1] z + ... + c[6] z^6` by Estrin's scheme.
#[inline(always)]
fn estrin7<L: Lane>(c: &[f64; 7], z: L) -> L {
    let z2 = z * z;
    let z4 = z2 * z2;
    let low = z.mul_add_c(c[3], c[2]).mul_add(z2, z.mul_add_c(c[1], c[0]));
    let high = z2.mul_add(z.splat(c[6]), z.mul_add_c(c[5], c[4]));
    high.mul_add(z4, low)
}

/// `sin r` for `|r| <= pi/4`: Taylor series to `r^15`.
#[inline(always)]
fn sin_small<L: Lane>(r: L, r2: L) -> L {
    const S: [f64; 7] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5_040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
    ];
    // sin r has the sign of r on this interval; copysign also keeps sin(-0) = -0.
    (r * r2).mul_add(estrin7(&S, r2), r).copysign(r)
}

/// `cos r` for `|r| <= pi/4`: Taylor series to `r^16`.
#[inline(always)]
fn cos_small<L: Lane>(r2: L) -> L {
    const C: [f64; 7] = [
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
    ];
    (r2 * r2).mul_add(estrin7(&C, r2), r2.mul_add_c(-0.5, 1.0))
}

/// `(sin x, cos x)`, lane by lane. Within 2 ulp of libm (absolute error below `2^-53` near the
/// zeros) for `|x| <= 1e5`; the reduction by `pi/2` loses accuracy beyond about `1e6`. NaN or
/// infinite inputs give NaN.
///
/// `x = q pi/2 + r` with `|r| <= pi/4`, then the quadrant `q mod 4` picks and signs the two
/// kernels.
///
/// ```
/// let (s, c) = lanes::sin_cos(1.0_f64);
/// assert!((s - 1.0_f64.sin()).abs() < 1e-16 && (c - 1.0_f64.cos()).abs() < 1e-16);
/// ```
#[inline(always)]
pub fn sin_cos<L: Lane>(x: L) -> (L, L) {
    let q = round(x * FRAC_2_PI);
    let r = q.mul_add(x.splat(-PIO2_1), x);
    let r = q.mul_add(x.splat(-PIO2_2), r);
    let r = q.mul_add(x.splat(-PIO2_2T), r);
    let r2 = r * r;
    let s = sin_small(r, r2);
    let c = cos_small(r2);
    // The quadrant as m = q - 4 round(q / 4) in -2..=2 (q / 4 is exact): quadrants 0, 1, 2,
    // 3 are m = 0, 1, ±2, -1, and give (s, c), (c, -s), (-s, -c), (-c, s).
    let m = q - round(q * 0.25) * 4.0;
    let one = x.splat(1.0);
    let two = x.splat(2.0);
    let odd = m.abs().eq(one);
    let half_turn = m.abs().eq(two);
    let sin_neg = m.lt(x.splat(0.0)) | half_turn;
    let cos_neg = m.eq(one) | half_turn;
    let sin = L::select(odd, c, s);
    let cos = L::select(odd, s, c);
    (L::select(sin_neg, -sin, sin), L::select(cos_neg, -cos, cos))
}

// atan(0.5), atan(1), pi/2 and pi, each as hi + lo (fdlibm's s_atan constants).
const ATAN_HALF_HI: f64 = 4.636_476_090_008_060_935_15e-1;
const ATAN_HALF_LO: f64 = 2.269_877_745_296_168_709_24e-17;
const ATAN_ONE_HI: f64 = core::f64::consts::FRAC_PI_4;
const ATAN_ONE_LO: f64 = 3.061_616_997_868_383_017_93e-17;
const PIO2_HI: f64 = core::f64::consts::FRAC_PI_2;
const PIO2_LO: f64 = 6.123_233_995_736_766_035_87e-17;
const PI_HI: f64 = core::f64::consts::PI;
const PI_LO: f64 = 1.224_646_799_147_353_207_17e-16;
/// fdlibm's minimax coefficients for `atan z = z - z (z^2 T(z^2))`, `|z| <= 7/16`.
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-1,
    -1.999_999_999_987_648_324_76e-1,
    1.428_571_427_250_346_637_11e-1,
    -1.111_111_040_546_235_578_80e-1,
    9.090_887_133_436_506_561_96e-2,
    -7.691_876_205_044_829_994_95e-2,
    6.661_073_137_387_531_206_69e-2,
    -5.833_570_133_790_573_486_45e-2,
    4.976_877_994_615_932_360_17e-2,
    -3.653_157_274_421_691_552_70e-2,
    1.628_582_011_536_578_236_23e-2,
];

/// `atan(num / den)` for `0 <= num <= den`: the ratio's interval centre `c` (0, 1/2 or 1) is
/// split off with `atan t = atan c + atan((t - c) / (1 + c t))`, computed with one division
/// as `(num - c den) / (den + c num)`, and the rest is fdlibm's polynomial.
#[inline(always)]
fn atan_ratio<L: Lane>(num: L, den: L) -> L {
    let zero = num.splat(0.0);
    let one = num.splat(1.0);
    // t >= 7/16 and t >= 11/16, tested without dividing (a rounding of den * 7 moves the
    // boundary by an ulp, where both neighbouring formulas are accurate).
    let mid = (num * 16.0).ge(den * 7.0);
    let high = (num * 16.0).ge(den * 11.0);
    // z = (a num - b den) / (b num + a den): num / den, (2 num - den) / (num + 2 den),
    // (num - den) / (num + den).
    let a = L::select(mid, L::select(high, one, num.splat(2.0)), one);
    let b = L::select(mid, one, zero);
    let hi = L::select(
        mid,
        L::select(high, num.splat(ATAN_ONE_HI), num.splat(ATAN_HALF_HI)),
        zero,
    );
    let lo = L::select(
        mid,
        L::select(high, num.splat(ATAN_ONE_LO), num.splat(ATAN_HALF_LO)),
        zero,
    );
    let z = a.mul_add(num, -(b * den)) / b.mul_add(num, a * den);
    let z2 = z * z;
    let w = z2 * z2;
    let w2 = w * w;
    let w4 = w2 * w2;
    // fdlibm's two parts, by Estrin's scheme: s1 = z2 (AT0 + AT2 w + ... + AT10 w^5),
    // s2 = w (AT1 + AT3 w + ... + AT9 w^4).
    let even = w.mul_add_c(AT[10], AT[8]).mul_add(
        w4,
        w.mul_add_c(AT[6], AT[4])
            .mul_add(w2, w.mul_add_c(AT[2], AT[0])),
    );
    let odd = w4.mul_add(
        w.splat(AT[9]),
        w.mul_add_c(AT[7], AT[5])
            .mul_add(w2, w.mul_add_c(AT[3], AT[1])),
    );
    let s = z2.mul_add(even, w * odd);
    hi - (z.mul_add(s, -lo) - z)
}

/// The angle of the point `(x, y)`, in `[-pi, pi]`, lane by lane. Within 2 ulp of libm's
/// `atan2` for finite inputs (including the signed zeros); NaN if either input is NaN.
///
/// ```
/// assert_eq!(lanes::atan2(1.0_f64, 1.0), std::f64::consts::FRAC_PI_4);
/// assert_eq!(lanes::atan2(0.0_f64, -1.0), std::f64::consts::PI);
/// ```
#[inline(always)]
pub fn atan2<L: Lane>(y: L, x: L) -> L {
    let (ax, ay) = (x.abs(), y.abs());
    let steep = ay.gt(ax);
    let num = L::select(steep, ax, ay);
    let den = L::select(steep, ay, ax);
    // Both zero: angle 0 (then pi if x is -0).
    let zero = x.splat(0.0);
    let a = L::select(den.eq(zero), zero, atan_ratio(num, den));
    let a = L::select(steep, (x.splat(PIO2_HI) - a) + PIO2_LO, a);
    let a = L::select(x.sign_bit(), (x.splat(PI_HI) - a) + PI_LO, a);
    a.copysign(y)
}

/// The correctly rounded square root, lane by lane (IEEE 754 makes every correct
/// implementation give the same bits).
#[inline(always)]
pub fn sqrt<L: Lane>(x: L) -> L {
    x.sqrt()
}
