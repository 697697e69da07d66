//! The vector lanes `cpu_simd` computes in, one type per path, every one compiled
//! in every x86-64 build: `wide::f32x8` (the SSE2 baseline: two halves), and two
//! of our own over `core::arch`, since `wide` picks its instructions by `cfg` at
//! compile time and so emits the baseline's even inside a `#[target_feature]`
//! function: [`F32x8Avx2`] (one AVX register) and [`F32x16`] (one AVX-512
//! register; the locked `wide` 0.7 stops at eight lanes).
//!
//! The two `core::arch` types are only ever made on the paths `cpu_simd` takes
//! once it has found their instructions at run time (`Width::supported`), inside
//! functions compiled with them (`#[target_feature]`): that is what makes their
//! `unsafe` blocks sound.
//!
//! All three follow `wide`'s semantics lane for lane, so every path computes the
//! same values: a comparison gives an all-ones or all-zeros lane, `blend` takes
//! the sign bit of its mask, `max`/`min` return `self` where `rhs` is NaN, `-x`
//! is `0 − x`, and `ln`/`exp` are `wide`'s own on each 8-lane part.

use std::ops::{Add, Div, Mul, MulAssign, Neg, Sub};

use wide::{f32x8, CmpGe, CmpGt, CmpLe};

/// What `cpu_simd` needs of a vector of f32 lanes.
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + MulAssign
{
    /// Lanes in one vector.
    const N: usize;
    /// The name reports give the width.
    const NAME: &'static str;
    fn splat(x: f32) -> Self;
    /// Lane i is `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f32) -> Self;
    fn lane(self, i: usize) -> f32;
    /// The comparisons give masks: each lane all ones where it holds, all zeros
    /// where not (cpu-simd's `or_zero` ands with them).
    fn cmp_ge(self, rhs: Self) -> Self;
    fn cmp_gt(self, rhs: Self) -> Self;
    fn cmp_le(self, rhs: Self) -> Self;
    /// Per lane: `t` where this mask's lane is set, else `f`.
    fn blend(self, t: Self, f: Self) -> Self;
    /// Whether every lane of this mask is set.
    fn all(self) -> bool;
    /// Both masks' lanes.
    fn and(self, rhs: Self) -> Self;
    fn max(self, rhs: Self) -> Self;
    fn min(self, rhs: Self) -> Self;
    /// `max(splat(lo))` for a `lo` that is not NaN, the same bits (a NaN lane
    /// gives `lo`) in one instruction: `max` also tests `rhs` for NaN, a test
    /// the compiler does not fold away for a constant.
    fn at_least(self, lo: f32) -> Self;
    /// `min(splat(hi))` for a `hi` that is not NaN, as `at_least`.
    fn at_most(self, hi: f32) -> Self;
    fn sqrt(self) -> Self;
    fn ln(self) -> Self;
    fn exp(self) -> Self;
    /// x, y and z of `Self::N` points (xyzw each, `points.len() == N`) as lanes:
    /// lane i of each from point i.
    #[inline(always)]
    fn from_points(points: &[[f32; 4]]) -> [Self; 3] {
        [0, 1, 2].map(|c| Self::from_fn(|i| points[i][c]))
    }
}

impl Lanes for f32x8 {
    const N: usize = 8;
    const NAME: &'static str = "f32x8";

    #[inline(always)]
    fn splat(x: f32) -> Self {
        f32x8::splat(x)
    }

    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
        f32x8::from(std::array::from_fn::<f32, 8, _>(f))
    }

    #[inline(always)]
    fn lane(self, i: usize) -> f32 {
        self.to_array()[i]
    }

    #[inline(always)]
    fn cmp_ge(self, rhs: Self) -> Self {
        CmpGe::cmp_ge(self, rhs)
    }

    #[inline(always)]
    fn cmp_gt(self, rhs: Self) -> Self {
        CmpGt::cmp_gt(self, rhs)
    }

    #[inline(always)]
    fn cmp_le(self, rhs: Self) -> Self {
        CmpLe::cmp_le(self, rhs)
    }

    #[inline(always)]
    fn blend(self, t: Self, f: Self) -> Self {
        f32x8::blend(self, t, f)
    }

    #[inline(always)]
    fn all(self) -> bool {
        f32x8::all(self)
    }

    #[inline(always)]
    fn and(self, rhs: Self) -> Self {
        self & rhs
    }

    #[inline(always)]
    fn max(self, rhs: Self) -> Self {
        f32x8::max(self, rhs)
    }

    #[inline(always)]
    fn min(self, rhs: Self) -> Self {
        f32x8::min(self, rhs)
    }

    #[inline(always)]
    fn at_least(self, lo: f32) -> Self {
        debug_assert!(!lo.is_nan());
        // `max` is `rhs.is_nan().blend(self, fast_max(self, rhs))` under AVX,
        // and maxps gives its second operand where either is NaN.
        if cfg!(target_feature = "avx") {
            self.fast_max(f32x8::splat(lo))
        } else {
            f32x8::max(self, f32x8::splat(lo))
        }
    }

    #[inline(always)]
    fn at_most(self, hi: f32) -> Self {
        debug_assert!(!hi.is_nan());
        if cfg!(target_feature = "avx") {
            self.fast_min(f32x8::splat(hi))
        } else {
            f32x8::min(self, f32x8::splat(hi))
        }
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        f32x8::sqrt(self)
    }

    #[inline(always)]
    fn ln(self) -> Self {
        f32x8::ln(self)
    }

    #[inline(always)]
    fn exp(self) -> Self {
        f32x8::exp(self)
    }

    /// A 4 × 4 transpose in each 128-bit half: eight 16-byte loads and eight
    /// shuffles, where building each lane from a scalar store stalls on store
    /// forwarding (the loads were 30% of a one-light cpu-simd run).
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    #[inline(always)]
    fn from_points(points: &[[f32; 4]]) -> [Self; 3] {
        use std::arch::x86_64::*;
        let p: &[[f32; 4]; 8] = points.try_into().expect("eight points");
        // SAFETY: AVX is enabled at compile time (the cfg above), and every load
        // reads one whole [f32; 4] of `p`.
        unsafe {
            let row = |i: usize| _mm_loadu_ps(p[i].as_ptr());
            // Point i in the low half, point i + 4 in the high half.
            let pair =
                |i: usize| _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(row(i)), row(i + 4));
            let (r0, r1, r2, r3) = (pair(0), pair(1), pair(2), pair(3));
            // Per half: x0 x1 y0 y1 | x2 x3 y2 y3 | z0 z1 w0 w1 | z2 z3 w2 w3.
            let (t0, t1) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpacklo_ps(r2, r3));
            let (t2, t3) = (_mm256_unpackhi_ps(r0, r1), _mm256_unpackhi_ps(r2, r3));
            let lanes = |v: __m256| f32x8::from(std::mem::transmute::<__m256, [f32; 8]>(v));
            [
                lanes(_mm256_shuffle_ps::<0x44>(t0, t1)),
                lanes(_mm256_shuffle_ps::<0xEE>(t0, t1)),
                lanes(_mm256_shuffle_ps::<0x44>(t2, t3)),
            ]
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx2::F32x8Avx2;
#[cfg(target_arch = "x86_64")]
pub use avx512::F32x16;

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, MulAssign, Neg, Sub};

    use wide::f32x8;

    use super::Lanes;

    /// Sixteen f32 lanes in one AVX-512 register. Every intrinsic used needs
    /// only AVX-512F and DQ, and the type is made only where those were found
    /// at run time (the module docs): so each `unsafe` block below is sound.
    #[derive(Clone, Copy)]
    #[repr(transparent)]
    pub struct F32x16(__m512);

    impl F32x16 {
        #[inline(always)]
        fn halves(self) -> [f32x8; 2] {
            // SAFETY: both are 64 bytes of f32 lanes, every bit pattern valid.
            unsafe { std::mem::transmute::<__m512, [f32x8; 2]>(self.0) }
        }

        #[inline(always)]
        fn from_halves(h: [f32x8; 2]) -> F32x16 {
            // SAFETY: as in `halves`.
            F32x16(unsafe { std::mem::transmute::<[f32x8; 2], __m512>(h) })
        }

        #[inline(always)]
        fn mask(self) -> __mmask16 {
            // SAFETY: AVX-512DQ (found at run time); the sign bit of each lane.
            unsafe { _mm512_movepi32_mask(_mm512_castps_si512(self.0)) }
        }

        #[inline(always)]
        fn from_mask(k: __mmask16) -> F32x16 {
            // SAFETY: AVX-512DQ; all ones where k is set.
            F32x16(unsafe { _mm512_castsi512_ps(_mm512_movm_epi32(k)) })
        }

        #[inline(always)]
        fn cmp<const P: i32>(self, rhs: F32x16) -> F32x16 {
            // SAFETY: AVX-512F.
            F32x16::from_mask(unsafe { _mm512_cmp_ps_mask::<P>(self.0, rhs.0) })
        }

        /// `wide`'s NaN rule for max and min: `self` where `rhs` is NaN.
        #[inline(always)]
        fn unless_rhs_nan(self, rhs: F32x16, r: __m512) -> F32x16 {
            // SAFETY: AVX-512F.
            unsafe {
                let nan = _mm512_cmp_ps_mask::<_CMP_UNORD_Q>(rhs.0, rhs.0);
                F32x16(_mm512_mask_blend_ps(nan, r, self.0))
            }
        }
    }

    macro_rules! binary {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for F32x16 {
                type Output = F32x16;
                #[inline(always)]
                fn $method(self, rhs: F32x16) -> F32x16 {
                    // SAFETY: AVX-512F.
                    F32x16(unsafe { $intrinsic(self.0, rhs.0) })
                }
            }
        };
    }
    binary!(Add, add, _mm512_add_ps);
    binary!(Sub, sub, _mm512_sub_ps);
    binary!(Mul, mul, _mm512_mul_ps);
    binary!(Div, div, _mm512_div_ps);

    impl Neg for F32x16 {
        type Output = F32x16;
        #[inline(always)]
        fn neg(self) -> F32x16 {
            F32x16::splat(0.0) - self
        }
    }

    impl MulAssign for F32x16 {
        #[inline(always)]
        fn mul_assign(&mut self, rhs: F32x16) {
            *self = *self * rhs;
        }
    }

    impl Lanes for F32x16 {
        const N: usize = 16;
        const NAME: &'static str = "f32x16 (AVX-512)";

        #[inline(always)]
        fn splat(x: f32) -> Self {
            // SAFETY: AVX-512F.
            F32x16(unsafe { _mm512_set1_ps(x) })
        }

        #[inline(always)]
        fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
            let a: [f32; 16] = std::array::from_fn(f);
            // SAFETY: AVX-512F; an unaligned load of 16 f32 from `a`.
            F32x16(unsafe { _mm512_loadu_ps(a.as_ptr()) })
        }

        #[inline(always)]
        fn lane(self, i: usize) -> f32 {
            // SAFETY: 64 bytes of f32 lanes.
            let lanes = unsafe { std::mem::transmute::<__m512, [f32; 16]>(self.0) };
            lanes[i]
        }

        #[inline(always)]
        fn cmp_ge(self, rhs: Self) -> Self {
            self.cmp::<_CMP_GE_OQ>(rhs)
        }

        #[inline(always)]
        fn cmp_gt(self, rhs: Self) -> Self {
            self.cmp::<_CMP_GT_OQ>(rhs)
        }

        #[inline(always)]
        fn cmp_le(self, rhs: Self) -> Self {
            self.cmp::<_CMP_LE_OQ>(rhs)
        }

        #[inline(always)]
        fn blend(self, t: Self, f: Self) -> Self {
            // SAFETY: AVX-512F.
            F32x16(unsafe { _mm512_mask_blend_ps(self.mask(), f.0, t.0) })
        }

        #[inline(always)]
        fn all(self) -> bool {
            self.mask() == 0xffff
        }

        #[inline(always)]
        fn and(self, rhs: Self) -> Self {
            // SAFETY: AVX-512DQ.
            F32x16(unsafe { _mm512_and_ps(self.0, rhs.0) })
        }

        #[inline(always)]
        fn max(self, rhs: Self) -> Self {
            // SAFETY: AVX-512F.
            let m = unsafe { _mm512_max_ps(self.0, rhs.0) };
            self.unless_rhs_nan(rhs, m)
        }

        #[inline(always)]
        fn min(self, rhs: Self) -> Self {
            // SAFETY: AVX-512F.
            let m = unsafe { _mm512_min_ps(self.0, rhs.0) };
            self.unless_rhs_nan(rhs, m)
        }

        #[inline(always)]
        fn at_least(self, lo: f32) -> Self {
            // SAFETY: AVX-512F. The second operand where either is NaN.
            F32x16(unsafe { _mm512_max_ps(self.0, _mm512_set1_ps(lo)) })
        }

        #[inline(always)]
        fn at_most(self, hi: f32) -> Self {
            // SAFETY: AVX-512F.
            F32x16(unsafe { _mm512_min_ps(self.0, _mm512_set1_ps(hi)) })
        }

        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: AVX-512F.
            F32x16(unsafe { _mm512_sqrt_ps(self.0) })
        }

        #[inline(always)]
        fn ln(self) -> Self {
            let [a, b] = self.halves();
            F32x16::from_halves([a.ln(), b.ln()])
        }

        #[inline(always)]
        fn exp(self) -> Self {
            let [a, b] = self.halves();
            F32x16::from_halves([a.exp(), b.exp()])
        }

        /// Two halves by the AVX transpose (AVX-512F implies AVX).
        #[inline(always)]
        fn from_points(points: &[[f32; 4]]) -> [Self; 3] {
            use super::avx2::F32x8Avx2;
            let (lo, hi) = points.split_at(8);
            let (lo, hi) = (F32x8Avx2::from_points(lo), F32x8Avx2::from_points(hi));
            // SAFETY: two 32-byte vectors of f32 lanes are one 64-byte vector.
            // Written out: a closure would be compiled without AVX-512.
            let [x, y, z] = [[lo[0], hi[0]], [lo[1], hi[1]], [lo[2], hi[2]]];
            unsafe {
                [
                    F32x16(std::mem::transmute::<[F32x8Avx2; 2], __m512>(x)),
                    F32x16(std::mem::transmute::<[F32x8Avx2; 2], __m512>(y)),
                    F32x16(std::mem::transmute::<[F32x8Avx2; 2], __m512>(z)),
                ]
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, MulAssign, Neg, Sub};

    use wide::f32x8;

    use super::Lanes;

    /// Eight f32 lanes in one AVX register, with `wide::f32x8`'s semantics under
    /// AVX. Every intrinsic used needs only AVX, and the type is made only where
    /// AVX2 and FMA were found at run time (the module docs): so each `unsafe`
    /// block below is sound.
    #[derive(Clone, Copy)]
    #[repr(transparent)]
    pub struct F32x8Avx2(__m256);

    impl F32x8Avx2 {
        #[inline(always)]
        fn wide(self) -> f32x8 {
            // SAFETY: both are 32 bytes of f32 lanes, every bit pattern valid.
            unsafe { std::mem::transmute::<__m256, f32x8>(self.0) }
        }

        #[inline(always)]
        fn from_wide(v: f32x8) -> F32x8Avx2 {
            // SAFETY: as in `wide`.
            F32x8Avx2(unsafe { std::mem::transmute::<f32x8, __m256>(v) })
        }

        #[inline(always)]
        fn cmp<const P: i32>(self, rhs: F32x8Avx2) -> F32x8Avx2 {
            // SAFETY: AVX; all ones where the comparison holds.
            F32x8Avx2(unsafe { _mm256_cmp_ps::<P>(self.0, rhs.0) })
        }

        /// `wide`'s NaN rule for max and min: `self` where `rhs` is NaN.
        #[inline(always)]
        fn unless_rhs_nan(self, rhs: F32x8Avx2, r: __m256) -> F32x8Avx2 {
            // SAFETY: AVX.
            unsafe {
                let nan = _mm256_cmp_ps::<_CMP_UNORD_Q>(rhs.0, rhs.0);
                F32x8Avx2(_mm256_blendv_ps(r, self.0, nan))
            }
        }
    }

    macro_rules! binary {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for F32x8Avx2 {
                type Output = F32x8Avx2;
                #[inline(always)]
                fn $method(self, rhs: F32x8Avx2) -> F32x8Avx2 {
                    // SAFETY: AVX.
                    F32x8Avx2(unsafe { $intrinsic(self.0, rhs.0) })
                }
            }
        };
    }
    binary!(Add, add, _mm256_add_ps);
    binary!(Sub, sub, _mm256_sub_ps);
    binary!(Mul, mul, _mm256_mul_ps);
    binary!(Div, div, _mm256_div_ps);

    impl Neg for F32x8Avx2 {
        type Output = F32x8Avx2;
        #[inline(always)]
        fn neg(self) -> F32x8Avx2 {
            F32x8Avx2::splat(0.0) - self
        }
    }

    impl MulAssign for F32x8Avx2 {
        #[inline(always)]
        fn mul_assign(&mut self, rhs: F32x8Avx2) {
            *self = *self * rhs;
        }
    }

    impl Lanes for F32x8Avx2 {
        const N: usize = 8;
        const NAME: &'static str = "f32x8 (AVX2)";

        #[inline(always)]
        fn splat(x: f32) -> Self {
            // SAFETY: AVX.
            F32x8Avx2(unsafe { _mm256_set1_ps(x) })
        }

        #[inline(always)]
        fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
            let a: [f32; 8] = std::array::from_fn(f);
            // SAFETY: AVX; an unaligned load of 8 f32 from `a`.
            F32x8Avx2(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }

        #[inline(always)]
        fn lane(self, i: usize) -> f32 {
            // SAFETY: 32 bytes of f32 lanes.
            let lanes = unsafe { std::mem::transmute::<__m256, [f32; 8]>(self.0) };
            lanes[i]
        }

        #[inline(always)]
        fn cmp_ge(self, rhs: Self) -> Self {
            self.cmp::<_CMP_GE_OQ>(rhs)
        }

        #[inline(always)]
        fn cmp_gt(self, rhs: Self) -> Self {
            self.cmp::<_CMP_GT_OQ>(rhs)
        }

        #[inline(always)]
        fn cmp_le(self, rhs: Self) -> Self {
            self.cmp::<_CMP_LE_OQ>(rhs)
        }

        #[inline(always)]
        fn blend(self, t: Self, f: Self) -> Self {
            // SAFETY: AVX; by the sign bit of each lane of the mask.
            F32x8Avx2(unsafe { _mm256_blendv_ps(f.0, t.0, self.0) })
        }

        #[inline(always)]
        fn all(self) -> bool {
            // SAFETY: AVX; the sign bit of each lane.
            unsafe { _mm256_movemask_ps(self.0) == 0xff }
        }

        #[inline(always)]
        fn and(self, rhs: Self) -> Self {
            // SAFETY: AVX.
            F32x8Avx2(unsafe { _mm256_and_ps(self.0, rhs.0) })
        }

        #[inline(always)]
        fn max(self, rhs: Self) -> Self {
            // SAFETY: AVX.
            let m = unsafe { _mm256_max_ps(self.0, rhs.0) };
            self.unless_rhs_nan(rhs, m)
        }

        #[inline(always)]
        fn min(self, rhs: Self) -> Self {
            // SAFETY: AVX.
            let m = unsafe { _mm256_min_ps(self.0, rhs.0) };
            self.unless_rhs_nan(rhs, m)
        }

        #[inline(always)]
        fn at_least(self, lo: f32) -> Self {
            // SAFETY: AVX. maxps gives its second operand where either is NaN.
            F32x8Avx2(unsafe { _mm256_max_ps(self.0, _mm256_set1_ps(lo)) })
        }

        #[inline(always)]
        fn at_most(self, hi: f32) -> Self {
            // SAFETY: AVX.
            F32x8Avx2(unsafe { _mm256_min_ps(self.0, _mm256_set1_ps(hi)) })
        }

        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: AVX.
            F32x8Avx2(unsafe { _mm256_sqrt_ps(self.0) })
        }

        #[inline(always)]
        fn ln(self) -> Self {
            F32x8Avx2::from_wide(self.wide().ln())
        }

        #[inline(always)]
        fn exp(self) -> Self {
            F32x8Avx2::from_wide(self.wide().exp())
        }

        /// A 4 × 4 transpose in each 128-bit half: eight 16-byte loads and eight
        /// shuffles, where building each lane from a scalar store stalls on
        /// store forwarding (docs/measurements.md).
        #[inline(always)]
        fn from_points(points: &[[f32; 4]]) -> [Self; 3] {
            let p: &[[f32; 4]; 8] = points.try_into().expect("eight points");
            // SAFETY: AVX, and every load reads one whole [f32; 4] of `p`. Written
            // out, without closures: a closure is compiled without the AVX of the
            // tile job it runs in.
            unsafe {
                // Point i in the low half, point i + 4 in the high half.
                macro_rules! pair {
                    ($i:expr) => {
                        _mm256_insertf128_ps::<1>(
                            _mm256_castps128_ps256(_mm_loadu_ps(p[$i].as_ptr())),
                            _mm_loadu_ps(p[$i + 4].as_ptr()),
                        )
                    };
                }
                let (r0, r1, r2, r3) = (pair!(0), pair!(1), pair!(2), pair!(3));
                // Per half: x0 x1 y0 y1 | x2 x3 y2 y3 | z0 z1 w0 w1 | z2 z3 w2 w3.
                let (t0, t1) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpacklo_ps(r2, r3));
                let (t2, t3) = (_mm256_unpackhi_ps(r0, r1), _mm256_unpackhi_ps(r2, r3));
                [
                    F32x8Avx2(_mm256_shuffle_ps::<0x44>(t0, t1)),
                    F32x8Avx2(_mm256_shuffle_ps::<0xEE>(t0, t1)),
                    F32x8Avx2(_mm256_shuffle_ps::<0x44>(t2, t3)),
                ]
            }
        }
    }
}

#[cfg(test)]
mod test_values {
    use super::*;

    /// Inputs with the cases `wide`'s semantics single out: signed zeros, NaN,
    /// infinities, subnormals, and ordinary values.
    pub fn inputs() -> Vec<f32> {
        let mut v = vec![
            0.0,
            -0.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-40,
            -1e-40,
            f32::MIN_POSITIVE,
            1.0,
            -1.0,
            0.5,
            3.0,
            f32::MAX,
            -f32::MAX,
            1e-20,
            7.25,
        ];
        // Then a spread of magnitudes.
        v.extend((0..48).map(|i| (i as f32 - 20.0).exp2() * if i % 3 == 0 { -1.0 } else { 1.3 }));
        v
    }

    pub fn bits(x: f32) -> u32 {
        // One NaN is as good as another.
        if x.is_nan() {
            0x7fc0_0000
        } else {
            x.to_bits()
        }
    }

    #[test]
    fn a_bound_that_is_not_nan_gives_max_and_min_against_it() {
        let a = inputs();
        for &bound in a.iter().filter(|b| !b.is_nan()) {
            for x in a.chunks_exact(8) {
                let x = f32x8::from_fn(|i| x[i]);
                let (lo, hi) = (x.at_least(bound), x.at_most(bound));
                let (max, min) = (
                    Lanes::max(x, f32x8::splat(bound)),
                    Lanes::min(x, f32x8::splat(bound)),
                );
                for i in 0..8 {
                    let at = format!("lane {}, bound {bound:e}", x.lane(i));
                    assert_eq!(bits(lo.lane(i)), bits(max.lane(i)), "at_least, {at}");
                    assert_eq!(bits(hi.lane(i)), bits(min.lane(i)), "at_most, {at}");
                }
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::test_values::{bits, inputs};
    use super::*;

    /// Whether this CPU has `what`; where it lacks it, a loud SKIP, or a panic
    /// where a skip is not allowed (CI, `LIGHTBENCH_REQUIRE_GPU`).
    fn cpu_has(found: bool, what: &str) -> bool {
        if !found {
            let set = |v: &str| std::env::var(v).is_ok_and(|x| !x.is_empty() && x != "0");
            assert!(
                !set("CI") && !set("LIGHTBENCH_REQUIRE_GPU"),
                "{what}: this CPU lacks it, and CI runs every test"
            );
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "\n*** SKIP {what}: this CPU lacks it ***\n"
            );
        }
        found
    }

    /// Each lane of an `L` result against `wide::f32x8`'s on the same lanes,
    /// eight at a time.
    fn same<L: Lanes>(
        what: &str,
        a: &[f32],
        b: &[f32],
        fl: impl Fn(L, L) -> L,
        f8: impl Fn(f32x8, f32x8) -> f32x8,
    ) {
        for chunk in 0..a.len() / L::N {
            let (x, y) = (&a[L::N * chunk..], &b[L::N * chunk..]);
            let ours = fl(L::from_fn(|i| x[i]), L::from_fn(|i| y[i]));
            for part in 0..L::N / 8 {
                let narrow = f8(
                    f32x8::from_fn(|i| x[8 * part + i]),
                    f32x8::from_fn(|i| y[8 * part + i]),
                );
                for i in 0..8 {
                    let (w, n) = (ours.lane(8 * part + i), narrow.lane(i));
                    assert_eq!(
                        bits(w),
                        bits(n),
                        "{what}({}, {}): {} {w:e}, f32x8 {n:e}",
                        x[8 * part + i],
                        y[8 * part + i],
                        L::NAME
                    );
                }
            }
        }
    }

    fn blend_larger<L: Lanes>(x: L, y: L) -> L {
        x.cmp_gt(y).blend(x, y)
    }

    fn equal_by_and<L: Lanes>(x: L, y: L) -> L {
        x.cmp_ge(y).and(y.cmp_ge(x))
    }

    fn sqrt<L: Lanes>(x: L, _: L) -> L {
        x.sqrt()
    }

    fn ln<L: Lanes>(x: L, _: L) -> L {
        x.ln()
    }

    fn exp<L: Lanes>(x: L, _: L) -> L {
        x.exp()
    }

    /// Every operation of `L` against `wide::f32x8`, over the special values.
    fn computes_what_wide_does<L: Lanes>() {
        let a = inputs();
        // Every pairing of a with a rotation of itself.
        for shift in 0..a.len() {
            let b: Vec<f32> = (0..a.len()).map(|i| a[(i + shift) % a.len()]).collect();
            same::<L>("add", &a, &b, |x, y| x + y, |x, y| x + y);
            same::<L>("sub", &a, &b, |x, y| x - y, |x, y| x - y);
            same::<L>("mul", &a, &b, |x, y| x * y, |x, y| x * y);
            same::<L>("div", &a, &b, |x, y| x / y, |x, y| x / y);
            same::<L>("max", &a, &b, Lanes::max, Lanes::max);
            same::<L>("min", &a, &b, Lanes::min, Lanes::min);
            let lo = b[0];
            if !lo.is_nan() {
                same::<L>(
                    "at_least",
                    &a,
                    &b,
                    |x, _| x.at_least(lo),
                    |x, _| x.at_least(lo),
                );
                same::<L>(
                    "at_most",
                    &a,
                    &b,
                    |x, _| x.at_most(lo),
                    |x, _| x.at_most(lo),
                );
            }
            same::<L>("ge", &a, &b, Lanes::cmp_ge, Lanes::cmp_ge);
            same::<L>("gt", &a, &b, Lanes::cmp_gt, Lanes::cmp_gt);
            same::<L>("le", &a, &b, Lanes::cmp_le, Lanes::cmp_le);
            same::<L>("blend", &a, &b, blend_larger, blend_larger);
            same::<L>("and", &a, &b, equal_by_and, equal_by_and);
        }
        same::<L>("neg", &a, &a, |x, _| -x, |x, _| -x);
        same::<L>("sqrt", &a, &a, sqrt, sqrt);
        same::<L>("ln", &a, &a, ln, ln);
        same::<L>("exp", &a, &a, exp, exp);
        let mut m = L::splat(1.0);
        m *= L::splat(3.0);
        assert_eq!(m.lane(L::N - 1), 3.0);
        let all = Lanes::cmp_ge(L::splat(1.0), L::splat(0.0));
        assert!(all.all());
        let one_off = L::from_fn(|i| if i == L::N - 2 { -1.0 } else { 1.0 });
        assert!(!Lanes::cmp_ge(one_off, L::splat(0.0)).all());
        // The transpose: lane i of x, y and z from point i.
        let points: Vec<[f32; 4]> = (0..L::N)
            .map(|i| [i as f32, 10.0 + i as f32, -(i as f32), 9.0])
            .collect();
        let [x, y, z] = L::from_points(&points);
        for (i, p) in points.iter().enumerate() {
            assert_eq!(
                [x.lane(i), y.lane(i), z.lane(i)],
                [p[0], p[1], p[2]],
                "point {i}"
            );
        }
    }

    #[test]
    fn sixteen_lanes_compute_what_eight_do() {
        let found = is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512dq");
        if cpu_has(found, "the 16-lane path (AVX-512F and DQ)") {
            computes_what_wide_does::<F32x16>();
        }
    }

    #[test]
    fn avx2_lanes_compute_what_the_baseline_does() {
        let found = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
        if cpu_has(found, "the AVX2 path") {
            computes_what_wide_does::<F32x8Avx2>();
        }
    }
}
