//! One face or four at once: the arithmetic that the model's face formulas
//! (docs/model.md §2 and §3: `mu(I)`, the stress, the segregation flux) are
//! written in, so that each formula is written once and runs on a scalar
//! `f64` (wall faces, the Jacobian, machines without AVX2) and on four
//! interior faces in one AVX2 register ([`F4`], the right-hand side's face
//! loop). Both do the same IEEE operations in the same order, so a face
//! gets the same bits either way (`fv::tests::chunked_face_loops_equal_face_by_face`).
//!
//! Why not leave the four-wide loop to the compiler: whether LLVM vectorises
//! a loop is its cost model's decision, and for this loop it flipped on
//! rewrites that made the scalar code cheaper (a division by a constant
//! turned into a product, docs/performance.md). And a register of
//! four faces can skip the branch of `mu(I)` that none of its faces is on.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number, or four: what the face formulas need.
pub trait Real: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    /// A comparison's result, lane by lane.
    type Mask: Copy;
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `self * b + c` with one rounding (a fused multiply-add).
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// `self <= o`, lane by lane.
    fn le(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    fn all(m: Self::Mask) -> bool;
    fn any(m: Self::Mask) -> bool;
    /// 1, -1 or 0 (at 0, unlike `f64::signum`).
    fn sign(self) -> Self;
    /// For a positive normal `x`: `(e, m)` with `x = 2^e m`,
    /// `m` in `[sqrt(1/2), sqrt(2))`, `e` as a float (`rheology::ln`).
    fn exponent_mantissa(self) -> (Self, Self);
}

/// Bits of `sqrt(1/2)` and of 1.0, for [`Real::exponent_mantissa`].
const SQRT_HALF: u64 = 0x3fe6_a09e_667f_3bcd;
const ONE: u64 = 0x3ff0_0000_0000_0000;
/// `2^52 + 1023`: a float with the exponent field in its low bits, less this, is the exponent.
const EXP_BIAS: f64 = 4_503_599_627_370_496.0 + 1023.0;

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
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
    fn mul_add(self, b: Self, c: Self) -> Self {
        f64::mul_add(self, b, c)
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn sign(self) -> Self {
        if self > 0.0 {
            1.0
        } else if self < 0.0 {
            -1.0
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn exponent_mantissa(self) -> (Self, Self) {
        // Shift the bits so that the exponent field counts from sqrt(1/2).
        let t = self.to_bits().wrapping_add(ONE - SQRT_HALF);
        let e = f64::from_bits(0x4330_0000_0000_0000 | (t >> 52)) - EXP_BIAS;
        (e, f64::from_bits((t & 0x000f_ffff_ffff_ffff) + SQRT_HALF))
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx2::F4;

/// Whether every value is finite: a count without an early exit, which
/// the compiler vectorises (the check runs after every right-hand side).
pub fn all_finite(v: &[f64]) -> bool {
    v.iter().filter(|x| !x.is_finite()).count() == 0
}

/// Whether this CPU has AVX2 and FMA, which [`F4`] and the face loops
/// compiled with `#[target_feature(enable = "avx2,fma")]` need (cached by
/// the standard library after the first call).
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! Four lanes in an AVX2 register. Every method is `inline(always)` and
    //! is to be used only inside functions compiled with
    //! `#[target_feature(enable = "avx2,fma")]` on a CPU that has both
    //! (checked by the caller with [`avx2_fma`](super::avx2_fma)): the
    //! intrinsics are then inlined into them as single instructions. (No
    //! closures around them: a closure is compiled without the features, and
    //! its intrinsics become calls.)
    use super::{Real, EXP_BIAS, ONE, SQRT_HALF};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    #[derive(Clone, Copy)]
    pub struct F4(pub __m256d);

    impl F4 {
        /// `s[0..4]`.
        #[inline(always)]
        pub fn load(s: &[f64]) -> F4 {
            assert!(s.len() >= 4);
            // SAFETY: four readable f64 (checked); unaligned load.
            F4(unsafe { _mm256_loadu_pd(s.as_ptr()) })
        }
        /// Writes the four lanes to `s[0..4]`.
        #[inline(always)]
        pub fn store(self, s: &mut [f64]) {
            assert!(s.len() >= 4);
            // SAFETY: four writable f64 (checked); unaligned store.
            unsafe { _mm256_storeu_pd(s.as_mut_ptr(), self.0) }
        }
        /// The even and the odd elements of `s[0..8]`: `(s0, s2, s4, s6)`
        /// and `(s1, s3, s5, s7)` (the velocities and the concentrations
        /// of four cells of the interleaved state).
        #[inline(always)]
        pub fn deinterleave(s: &[f64]) -> (F4, F4) {
            let (a, b) = (F4::load(&s[0..4]), F4::load(&s[4..8]));
            // SAFETY: register operations only (AVX2: the caller's contract).
            unsafe {
                // (a0, b0, a2, b2) and (a1, b1, a3, b3), then lanes 0 2 1 3.
                let lo = _mm256_unpacklo_pd(a.0, b.0);
                let hi = _mm256_unpackhi_pd(a.0, b.0);
                (F4(_mm256_permute4x64_pd(lo, 0b11_01_10_00)), F4(_mm256_permute4x64_pd(hi, 0b11_01_10_00)))
            }
        }
    }

    impl F4 {
        /// `out[0..8] = base[0..8] + (a0, b0, a1, b1, a2, b2, a3, b3)`: the
        /// inverse of [`F4::deinterleave`], added (four cells' rates into
        /// the interleaved state).
        #[inline(always)]
        pub fn interleave_add(a: F4, b: F4, base: &[f64], out: &mut [f64]) {
            // SAFETY: register operations only (AVX2: the caller's contract).
            let (lo, hi) = unsafe {
                // (a0, a2, a1, a3) and (b0, b2, b1, b3), then pairs.
                let (pa, pb) = (_mm256_permute4x64_pd(a.0, 0b11_01_10_00), _mm256_permute4x64_pd(b.0, 0b11_01_10_00));
                (F4(_mm256_unpacklo_pd(pa, pb)), F4(_mm256_unpackhi_pd(pa, pb)))
            };
            (F4::load(&base[0..4]) + lo).store(&mut out[0..4]);
            (F4::load(&base[4..8]) + hi).store(&mut out[4..8]);
        }
    }

    macro_rules! binop {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for F4 {
                type Output = F4;
                #[inline(always)]
                fn $f(self, o: F4) -> F4 {
                    // SAFETY: register operation (AVX: the caller's contract).
                    F4(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    binop!(Add, add, _mm256_add_pd);
    binop!(Sub, sub, _mm256_sub_pd);
    binop!(Mul, mul, _mm256_mul_pd);
    binop!(Div, div, _mm256_div_pd);

    impl Neg for F4 {
        type Output = F4;
        #[inline(always)]
        fn neg(self) -> F4 {
            // SAFETY: register operation. Flips the sign bit, as f64's `-x`.
            F4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Real for F4 {
        type Mask = __m256d;
        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: register operation.
            F4(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: register operation (IEEE square root, as f64::sqrt).
            F4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: register operation: clears the sign bit, as f64::abs.
            F4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            // SAFETY: register operation (FMA: the caller's contract).
            F4(unsafe { _mm256_fmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn le(self, o: Self) -> __m256d {
            // SAFETY: register operation (ordered: false for NaN, as `<=`).
            unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn select(m: __m256d, a: Self, b: Self) -> Self {
            // SAFETY: register operation.
            F4(unsafe { _mm256_blendv_pd(b.0, a.0, m) })
        }
        #[inline(always)]
        fn all(m: __m256d) -> bool {
            // SAFETY: register operation.
            unsafe { _mm256_movemask_pd(m) == 0b1111 }
        }
        #[inline(always)]
        fn any(m: __m256d) -> bool {
            // SAFETY: register operation.
            unsafe { _mm256_movemask_pd(m) != 0 }
        }
        #[inline(always)]
        fn sign(self) -> Self {
            // SAFETY: register operations: 1 where > 0, -1 where < 0, else 0.
            unsafe {
                let z = _mm256_setzero_pd();
                let pos = _mm256_and_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, z), _mm256_set1_pd(1.0));
                let neg = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, z), _mm256_set1_pd(-1.0));
                F4(_mm256_or_pd(pos, neg))
            }
        }
        #[inline(always)]
        fn exponent_mantissa(self) -> (Self, Self) {
            // SAFETY: register operations; the same integer steps as f64's.
            unsafe {
                let t = _mm256_add_epi64(_mm256_castpd_si256(self.0), _mm256_set1_epi64x((ONE - SQRT_HALF) as i64));
                let field = _mm256_or_si256(_mm256_set1_epi64x(0x4330_0000_0000_0000), _mm256_srli_epi64::<52>(t));
                let e = _mm256_sub_pd(_mm256_castsi256_pd(field), _mm256_set1_pd(EXP_BIAS));
                let frac = _mm256_and_si256(t, _mm256_set1_epi64x(0x000f_ffff_ffff_ffff));
                let m = _mm256_add_epi64(frac, _mm256_set1_epi64x(SQRT_HALF as i64));
                (F4(e), F4(_mm256_castsi256_pd(m)))
            }
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        /// Every operation gives, lane by lane, the bits of the scalar one.
        #[test]
        fn lanes_equal_scalars() {
            if !super::super::avx2_fma() {
                return;
            }
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            unsafe { check() }
        }

        #[target_feature(enable = "avx2,fma")]
        unsafe fn check() {
            let xs = [3.7e-9, -0.25, 0.0, 1.0, 2.5e3, -7.0, 0.005, 1e-300];
            let ys = [1.1, 0.25, -0.0, 1.0, 3.0, 2.0, 0.004999, 4.0];
            for k in 0..2 {
                let (x, y) = (F4::load(&xs[4 * k..]), F4::load(&ys[4 * k..]));
                let mut out = [0.0; 4];
                let ops: [(&str, F4, fn(f64, f64) -> f64); 10] = [
                    ("mul_add", x.mul_add(y, x), |a, b| a.mul_add(b, a)),
                    ("+", x + y, |a, b| a + b),
                    ("-", x - y, |a, b| a - b),
                    ("*", x * y, |a, b| a * b),
                    ("/", x / y, |a, b| a / b),
                    ("neg", -x, |a, _| -a),
                    ("sqrt", x.abs().sqrt(), |a, _| a.abs().sqrt()),
                    ("sign", x.sign(), |a, _| Real::sign(a)),
                    ("select", F4::select(x.le(y), x, y), |a, b| if a <= b { a } else { b }),
                    ("e m", { let (e, m) = y.abs().exponent_mantissa(); e * F4::splat(10.0) + m }, |_, b| {
                        let (e, m) = b.abs().exponent_mantissa();
                        e * 10.0 + m
                    }),
                ];
                for (name, v, f) in ops {
                    v.store(&mut out);
                    for j in 0..4 {
                        let want = f(xs[4 * k + j], ys[4 * k + j]);
                        let same = out[j].to_bits() == want.to_bits() || (out[j].is_nan() && want.is_nan());
                        assert!(same, "{name} lane {j}: {} against {want}", out[j]);
                    }
                }
            }
            let s: Vec<f64> = (0..8).map(|i| i as f64).collect();
            let (even, odd) = F4::deinterleave(&s);
            let (mut e, mut o) = ([0.0; 4], [0.0; 4]);
            even.store(&mut e);
            odd.store(&mut o);
            assert_eq!((e, o), ([0.0, 2.0, 4.0, 6.0], [1.0, 3.0, 5.0, 7.0]));
            assert!(F4::all(x4(1.0).le(x4(1.0))) && !F4::any(x4(2.0).le(x4(1.0))));
        }

        #[inline(always)]
        fn x4(v: f64) -> F4 {
            F4::splat(v)
        }
    }
}
