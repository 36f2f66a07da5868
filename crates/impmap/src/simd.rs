//! Four-lane `f64` arithmetic for the batched engine ([`crate::sim::batch`]) and the one
//! `sin`/`cos` every planar kinematics evaluation uses, scalar ([`sin_cos`]) or four lanes at a
//! time ([`sin_cos4`]).
//!
//! [`F4`] is a plain `[f64; 4]` whose operations are element-wise and always inlined, so a
//! caller compiled for AVX2 gets 256-bit instructions and a baseline x86-64 caller two 128-bit
//! SSE2 ones, from the same source. Rust never contracts a multiply and an add into a fused
//! multiply–add, so both compile to the same IEEE operations in the same order: every lane
//! of every path is bit for bit the scalar computation.
//!
//! [`sin_cos`] reduces the argument by `π/2` in three parts (Cody–Waite; exact products for
//! `|x| ≤ 2¹⁹`) and evaluates the minimax polynomials of `sin` and `cos` on `[−π/4, π/4]`;
//! it is within one unit in the last place of the standard library for `|x| ≤ 10³` and within
//! two up to the limit (the sign of a zero result is not kept). Beyond
//! `|x| > 2¹⁹` \[rad\], or for non-finite `x`, it returns [`f64::sin_cos`] of the standard
//! library. [`sin_cos4`] is the same algorithm on four lanes and returns, lane for lane,
//! exactly what [`sin_cos`] returns.

// The polynomial and π/2 constants are written with all their published digits; each rounds
// to the intended double.
#![allow(clippy::excessive_precision)]

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Four `f64` lanes, one per cell of a batch; element-wise arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(32))]
pub struct F4(pub [f64; 4]);

/// A lane mask: `true` where a condition holds.
pub type M4 = [bool; 4];

impl F4 {
    /// All lanes `v`.
    #[inline(always)]
    #[must_use]
    pub const fn splat(v: f64) -> Self {
        Self([v; 4])
    }
    /// `f(aᵢ)` on every lane.
    #[inline(always)]
    #[must_use]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self([f(self.0[0]), f(self.0[1]), f(self.0[2]), f(self.0[3])])
    }
    /// `f(aᵢ, bᵢ)` on every lane.
    #[inline(always)]
    #[must_use]
    pub fn zip(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (a, b) = (self.0, b.0);
        Self([f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])])
    }
    /// `p(aᵢ, bᵢ)` on every lane.
    #[inline(always)]
    #[must_use]
    pub fn test(self, b: Self, p: impl Fn(f64, f64) -> bool) -> M4 {
        let (a, b) = (self.0, b.0);
        [p(a[0], b[0]), p(a[1], b[1]), p(a[2], b[2]), p(a[3], b[3])]
    }
    /// `aᵢ` where `m`, else `bᵢ`.
    #[inline(always)]
    #[must_use]
    pub fn select(m: M4, a: Self, b: Self) -> Self {
        let (x, y) = (a.0, b.0);
        Self([
            if m[0] { x[0] } else { y[0] },
            if m[1] { x[1] } else { y[1] },
            if m[2] { x[2] } else { y[2] },
            if m[3] { x[3] } else { y[3] },
        ])
    }
    /// `√aᵢ`.
    #[inline(always)]
    #[must_use]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    /// `|aᵢ|`.
    #[inline(always)]
    #[must_use]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }
    /// `max(aᵢ, bᵢ)` for inputs that are not NaN (then equal to [`f64::max`]).
    #[inline(always)]
    #[must_use]
    pub fn max(self, b: Self) -> Self {
        self.zip(b, |a, b| if b > a { b } else { a })
    }
    /// `min(aᵢ, bᵢ)` for inputs that are not NaN (then equal to [`f64::min`]).
    #[inline(always)]
    #[must_use]
    pub fn min(self, b: Self) -> Self {
        self.zip(b, |a, b| if b < a { b } else { a })
    }
    /// `true` on the lanes whose value is finite.
    #[inline(always)]
    #[must_use]
    pub fn finite(self) -> M4 {
        // |a| < ∞ is false for ±∞ and NaN.
        self.test(F4::splat(f64::INFINITY), |a, inf| a.abs() < inf)
    }
}

/// `true` if any lane of `m` is.
#[inline(always)]
#[must_use]
pub fn any(m: M4) -> bool {
    m[0] | m[1] | m[2] | m[3]
}

/// `aᵢ ∧ bᵢ`.
#[inline(always)]
#[must_use]
pub fn and(a: M4, b: M4) -> M4 {
    [a[0] & b[0], a[1] & b[1], a[2] & b[2], a[3] & b[3]]
}

/// `¬aᵢ`.
#[inline(always)]
#[must_use]
pub fn not(a: M4) -> M4 {
    [!a[0], !a[1], !a[2], !a[3]]
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, b: F4) -> F4 {
                let (a, b) = (self.0, b.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
        impl $tr<f64> for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, b: f64) -> F4 {
                self $op F4::splat(b)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        self.map(|a| -a)
    }
}

/// Largest `|x|` \[rad\] [`sin_cos`] reduces itself; beyond it the standard library's.
pub const SIN_COS_REDUCED_LIMIT: f64 = 524_288.0; // 2¹⁹

// π/2 in three parts; the first two have 33 significant bits, so k·P1 and k·P2 are exact for
// |k| < 2²⁰.
const P1: f64 = 1.570_796_326_734_125_614_17;
const P2: f64 = 6.077_100_506_303_965_976_6e-11;
const P3: f64 = 2.022_266_248_795_950_631_54e-21;
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
// Adding and subtracting 1.5·2⁵² rounds to the nearest integer (ties to even) for |y| < 2⁵¹.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

// Minimax coefficients of sin(r) = r + r³ (S1 + r² S2 + …) and
// cos(r) = 1 − r²/2 + r⁴ (C1 + r² C2 + …) on [−π/4, π/4].
const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// Lane-wise arithmetic of one lane type: `f64` (one lane), [`F4`] (four, any CPU) and, on
/// x86-64, the AVX register type that only code compiled for AVX2 may use. Every operation is
/// the IEEE operation of the scalar code (comparisons are ordered: false with a NaN), so the
/// three give the same bits.
pub(crate) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// A per-lane condition.
    type Mask: Copy;
    fn c(v: f64) -> Self;
    fn load(a: F4) -> Self;
    fn store(self) -> F4;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `if b > a { b } else { a }`.
    fn max(self, b: Self) -> Self;
    /// `if b < a { b } else { a }`.
    fn min(self, b: Self) -> Self;
    fn gt(a: Self, b: Self) -> Self::Mask;
    fn lt(a: Self, b: Self) -> Self::Mask;
    fn le(a: Self, b: Self) -> Self::Mask;
    fn ge(a: Self, b: Self) -> Self::Mask;
    fn eq(a: Self, b: Self) -> Self::Mask;
    fn is_nan(a: Self) -> Self::Mask;
    fn finite(a: Self) -> Self::Mask {
        Self::lt(a.abs(), Self::c(f64::INFINITY))
    }
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    fn andnot(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    fn sel(m: Self::Mask, a: Self, b: Self) -> Self;
    fn any(m: Self::Mask) -> bool;
    fn all(m: Self::Mask) -> bool;
    fn mask(m: M4) -> Self::Mask;
    fn bits(m: Self::Mask) -> M4;
    /// The last lane's value in every lane (`f64`: itself).
    fn splat_last(self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn c(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn load(a: F4) -> Self {
        a.0[0]
    }
    #[inline(always)]
    fn store(self) -> F4 {
        F4::splat(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        if b > self {
            b
        } else {
            self
        }
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        if b < self {
            b
        } else {
            self
        }
    }
    #[inline(always)]
    fn gt(a: Self, b: Self) -> bool {
        a > b
    }
    #[inline(always)]
    fn lt(a: Self, b: Self) -> bool {
        a < b
    }
    #[inline(always)]
    fn le(a: Self, b: Self) -> bool {
        a <= b
    }
    #[inline(always)]
    fn ge(a: Self, b: Self) -> bool {
        a >= b
    }
    #[inline(always)]
    fn eq(a: Self, b: Self) -> bool {
        a == b
    }
    #[inline(always)]
    fn is_nan(a: Self) -> bool {
        a.is_nan()
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn andnot(a: bool, b: bool) -> bool {
        !a & b
    }
    #[inline(always)]
    fn sel(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn mask(m: M4) -> bool {
        m[0]
    }
    #[inline(always)]
    fn bits(m: bool) -> M4 {
        [m; 4]
    }
    #[inline(always)]
    fn splat_last(self) -> Self {
        self
    }
}

impl Real for F4 {
    type Mask = M4;
    #[inline(always)]
    fn c(v: f64) -> Self {
        F4::splat(v)
    }
    #[inline(always)]
    fn load(a: F4) -> Self {
        a
    }
    #[inline(always)]
    fn store(self) -> F4 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F4::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F4::abs(self)
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        F4::max(self, b)
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        F4::min(self, b)
    }
    #[inline(always)]
    fn gt(a: Self, b: Self) -> M4 {
        a.test(b, |x, y| x > y)
    }
    #[inline(always)]
    fn lt(a: Self, b: Self) -> M4 {
        a.test(b, |x, y| x < y)
    }
    #[inline(always)]
    fn le(a: Self, b: Self) -> M4 {
        a.test(b, |x, y| x <= y)
    }
    #[inline(always)]
    fn ge(a: Self, b: Self) -> M4 {
        a.test(b, |x, y| x >= y)
    }
    #[inline(always)]
    fn eq(a: Self, b: Self) -> M4 {
        a.test(b, |x, y| x == y)
    }
    #[inline(always)]
    fn is_nan(a: Self) -> M4 {
        a.test(a, |x, _| x.is_nan())
    }
    #[inline(always)]
    fn or(a: M4, b: M4) -> M4 {
        [a[0] | b[0], a[1] | b[1], a[2] | b[2], a[3] | b[3]]
    }
    #[inline(always)]
    fn and(a: M4, b: M4) -> M4 {
        and(a, b)
    }
    #[inline(always)]
    fn andnot(a: M4, b: M4) -> M4 {
        and(not(a), b)
    }
    #[inline(always)]
    fn sel(m: M4, a: Self, b: Self) -> Self {
        F4::select(m, a, b)
    }
    #[inline(always)]
    fn any(m: M4) -> bool {
        any(m)
    }
    #[inline(always)]
    fn all(m: M4) -> bool {
        m[0] & m[1] & m[2] & m[3]
    }
    #[inline(always)]
    fn mask(m: M4) -> M4 {
        m
    }
    #[inline(always)]
    fn bits(m: M4) -> M4 {
        m
    }
    #[inline(always)]
    fn splat_last(self) -> Self {
        F4::splat(self.0[3])
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::Avx;

/// Four lanes in one AVX register. Its operations are AVX instructions: only code compiled
/// with AVX2 enabled, and run after checking that the processor has it, may use the type.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Real, F4, M4};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    #[derive(Clone, Copy)]
    pub(crate) struct Avx(__m256d);

    // SAFETY (every `unsafe` block of this module): the type is only created inside functions
    // compiled for AVX2 and called after the processor reported AVX2; the loads and stores
    // are of `F4`, aligned to 32 bytes.
    macro_rules! op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for Avx {
                type Output = Avx;
                #[inline(always)]
                fn $f(self, b: Avx) -> Avx {
                    Avx(unsafe { $intr(self.0, b.0) })
                }
            }
        };
    }
    op!(Add, add, _mm256_add_pd);
    op!(Sub, sub, _mm256_sub_pd);
    op!(Mul, mul, _mm256_mul_pd);
    op!(Div, div, _mm256_div_pd);

    impl Neg for Avx {
        type Output = Avx;
        #[inline(always)]
        fn neg(self) -> Avx {
            Avx(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Real for Avx {
        type Mask = __m256d;
        #[inline(always)]
        fn c(v: f64) -> Self {
            Avx(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn load(a: F4) -> Self {
            Avx(unsafe { _mm256_load_pd(a.0.as_ptr()) })
        }
        #[inline(always)]
        fn store(self) -> F4 {
            let mut out = F4::default();
            unsafe { _mm256_store_pd(out.0.as_mut_ptr(), self.0) };
            out
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Avx(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            Avx(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn max(self, b: Self) -> Self {
            // MAXPD(x, y) is `x > y ? x : y`.
            Avx(unsafe { _mm256_max_pd(b.0, self.0) })
        }
        #[inline(always)]
        fn min(self, b: Self) -> Self {
            // MINPD(x, y) is `x < y ? x : y`.
            Avx(unsafe { _mm256_min_pd(b.0, self.0) })
        }
        #[inline(always)]
        fn gt(a: Self, b: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(a.0, b.0) }
        }
        #[inline(always)]
        fn lt(a: Self, b: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(a.0, b.0) }
        }
        #[inline(always)]
        fn le(a: Self, b: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(a.0, b.0) }
        }
        #[inline(always)]
        fn ge(a: Self, b: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(a.0, b.0) }
        }
        #[inline(always)]
        fn eq(a: Self, b: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(a.0, b.0) }
        }
        #[inline(always)]
        fn is_nan(a: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_UNORD_Q>(a.0, a.0) }
        }
        #[inline(always)]
        fn or(a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_or_pd(a, b) }
        }
        #[inline(always)]
        fn and(a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_and_pd(a, b) }
        }
        #[inline(always)]
        fn andnot(a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_andnot_pd(a, b) }
        }
        #[inline(always)]
        fn sel(m: __m256d, a: Self, b: Self) -> Self {
            Avx(unsafe { _mm256_blendv_pd(b.0, a.0, m) })
        }
        #[inline(always)]
        fn any(m: __m256d) -> bool {
            unsafe { _mm256_movemask_pd(m) != 0 }
        }
        #[inline(always)]
        fn all(m: __m256d) -> bool {
            unsafe { _mm256_movemask_pd(m) == 0b1111 }
        }
        #[inline(always)]
        fn mask(m: M4) -> __m256d {
            let b = |v: bool| f64::from_bits(if v { u64::MAX } else { 0 });
            Self::load(F4([b(m[0]), b(m[1]), b(m[2]), b(m[3])])).0
        }
        #[inline(always)]
        fn bits(m: __m256d) -> M4 {
            let k = unsafe { _mm256_movemask_pd(m) };
            [k & 1 != 0, k & 2 != 0, k & 4 != 0, k & 8 != 0]
        }
        #[inline(always)]
        fn splat_last(self) -> Self {
            Avx(unsafe { _mm256_permute4x64_pd::<0b1111_1111>(self.0) })
        }
    }
}

/// `(sin x, cos x)` for `|x| ≤` [`SIN_COS_REDUCED_LIMIT`], one operation sequence for every
/// lane type.
#[inline(always)]
pub(crate) fn sin_cos_kernel<T: Real>(x: T) -> (T, T) {
    let c = T::c;
    let rounder = c(ROUNDER);
    // k = round(x · 2/π), r = x − k π/2.
    let k = (x * c(TWO_OVER_PI) + rounder) - rounder;
    let r = ((x - k * c(P1)) - k * c(P2)) - k * c(P3);
    // The quadrant k mod 4 as 0.0 … 3.0, without integer conversions.
    let quarter = k * c(0.25);
    let mut fl = (quarter + rounder) - rounder;
    fl = T::sel(T::gt(fl, quarter), fl - c(1.0), fl);
    let quadrant = k - fl * c(4.0);
    let z = r * r;
    let w = z * z;
    // sin r = r + r³ (S1 + z (S2 + z S3 + z² (S4 + …))), arranged as the reference kernels.
    let sr = c(S2) + z * (c(S3) + z * c(S4)) + z * w * (c(S5) + z * c(S6));
    let v = z * r;
    let s = r + v * (c(S1) + z * sr);
    // cos r = 1 − z/2 + z² C(z), with the rounding of 1 − z/2 carried separately.
    let cr = z * (c(C1) + z * (c(C2) + z * c(C3))) + w * w * (c(C4) + z * (c(C5) + z * c(C6)));
    let hz = c(0.5) * z;
    let one_minus = c(1.0) - hz;
    let co = one_minus + (((c(1.0) - one_minus) - hz) + z * cr);
    // Quadrants 1 and 3 swap sin and cos; sin is negative in 2 and 3, cos in 1 and 2.
    let odd = T::or(T::eq(quadrant, c(1.0)), T::eq(quadrant, c(3.0)));
    let sin_abs = T::sel(odd, co, s);
    let cos_abs = T::sel(odd, s, co);
    let sin_neg = T::gt(quadrant, c(1.5));
    let cos_neg = T::or(T::eq(quadrant, c(1.0)), T::eq(quadrant, c(2.0)));
    (
        T::sel(sin_neg, -sin_abs, sin_abs),
        T::sel(cos_neg, -cos_abs, cos_abs),
    )
}

/// `(sin x, cos x)` of `x` \[rad\], to about one unit in the last place (see the module docs);
/// the standard library's [`f64::sin_cos`] beyond [`SIN_COS_REDUCED_LIMIT`] or for a
/// non-finite `x`.
#[inline]
#[must_use]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= SIN_COS_REDUCED_LIMIT {
        sin_cos_kernel(x)
    } else {
        x.sin_cos()
    }
}

/// [`sin_cos`] of every lane of `x` \[rad\]: lane for lane, exactly the scalar result.
#[inline(always)]
#[must_use]
pub fn sin_cos4(x: F4) -> (F4, F4) {
    sin_cos_lanes(x)
}

/// [`sin_cos`] on every lane of any lane type.
#[inline(always)]
pub(crate) fn sin_cos_lanes<T: Real>(x: T) -> (T, T) {
    let (s, c) = sin_cos_kernel(x);
    let inside = T::le(x.abs(), T::c(SIN_COS_REDUCED_LIMIT));
    if T::all(inside) {
        (s, c)
    } else {
        let (s, c) = sin_cos4_outside(x.store(), s.store(), c.store(), T::bits(inside));
        (T::load(s), T::load(c))
    }
}

/// The lanes of `x` outside the reduced range from the standard library, the others from
/// `(s, c)`; kept out of line so the common path stays in vector registers.
#[cold]
#[inline(never)]
fn sin_cos4_outside(x: F4, mut s: F4, mut c: F4, inside: M4) -> (F4, F4) {
    for (i, &ok) in inside.iter().enumerate() {
        if !ok {
            (s.0[i], c.0[i]) = x.0[i].sin_cos();
        }
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between `a` and the reference `b`.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = if b == 0.0 {
            f64::MIN_POSITIVE
        } else {
            let e = b.abs().log2().floor();
            2f64.powf(e - 52.0)
        };
        (a - b).abs() / ulp
    }

    /// A deterministic pseudo-random sequence in `[0, 1)` (xorshift64*).
    fn uniform(seed: &mut u64) -> f64 {
        *seed ^= *seed >> 12;
        *seed ^= *seed << 25;
        *seed ^= *seed >> 27;
        (seed.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Against the standard library over `|x|` from 1e-300 to 1e6 (log-uniform) and densely
    /// over the joint range `[−8, 8]`: at most 1 ulp off up to `|x| = 1e3`, at most 2 beyond
    /// (the reduction's rounding), and more than 90 % exact.
    #[test]
    fn sin_cos_is_within_one_ulp_of_std() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let (mut worst, mut worst_far, mut exact, mut n) = (0.0f64, 0.0f64, 0usize, 0usize);
        for i in 0..400_000 {
            let x = if i % 2 == 0 {
                let mag = 10f64.powf(-300.0 + 306.0 * uniform(&mut seed));
                if uniform(&mut seed) < 0.5 {
                    -mag
                } else {
                    mag
                }
            } else {
                -8.0 + 16.0 * uniform(&mut seed)
            };
            let (s, c) = sin_cos(x);
            let (rs, rc) = x.sin_cos();
            for (a, b) in [(s, rs), (c, rc)] {
                let u = ulps(a, b);
                if x.abs() <= 1e3 {
                    worst = worst.max(u);
                } else {
                    worst_far = worst_far.max(u);
                }
                exact += usize::from(u == 0.0);
                n += 1;
            }
        }
        assert!(worst <= 1.0, "worst {worst} ulp for |x| <= 1e3");
        assert!(worst_far <= 2.0, "worst {worst_far} ulp for 1e3 < |x| <= 1e6");
        assert!(exact as f64 > 0.9 * n as f64, "{exact} of {n} exact");
    }

    /// Identities the reduction must respect: quadrant boundaries, symmetry,
    /// and the fallback outside the reduced range and for non-finite input.
    #[test]
    fn sin_cos_edges() {
        use std::f64::consts::{FRAC_PI_2, PI};
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for k in -40..=40 {
            let x = k as f64 * FRAC_PI_2;
            let (s, c) = sin_cos(x);
            let (rs, rc) = x.sin_cos();
            assert!((s - rs).abs() <= 1e-15 && (c - rc).abs() <= 1e-15, "{x}");
        }
        for x in [0.3, 1.0, 2.5, PI - 0.1, 7.0, 1234.5] {
            let (s, c) = sin_cos(x);
            let (sn, cn) = sin_cos(-x);
            assert_eq!((sn, cn), (-s, c));
            assert!((s * s + c * c - 1.0).abs() <= 4.0 * f64::EPSILON);
        }
        for x in [1e7, -3e12, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(x);
            let (rs, rc) = x.sin_cos();
            assert!(s.to_bits() == rs.to_bits() && c.to_bits() == rc.to_bits(), "{x}");
        }
    }

    /// Four lanes give, bit for bit, the scalar result of each lane, including lanes that fall
    /// back to the standard library.
    #[test]
    fn four_lanes_equal_scalar() {
        let mut seed = 7u64;
        for _ in 0..50_000 {
            let x = F4(std::array::from_fn(|i| match i {
                3 if uniform(&mut seed) < 0.01 => 1e9 * uniform(&mut seed),
                _ => -50.0 + 100.0 * uniform(&mut seed),
            }));
            let (s, c) = sin_cos4(x);
            for i in 0..4 {
                let (rs, rc) = sin_cos(x.0[i]);
                assert_eq!(s.0[i].to_bits(), rs.to_bits());
                assert_eq!(c.0[i].to_bits(), rc.to_bits());
            }
        }
    }
}
