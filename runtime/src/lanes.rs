//! Lane vectors for generated derivative code: several tangent directions
//! of one value side by side, so one instruction advances them all.
//!
//! The generated code calls only these functions, from [`w4`] (four lanes)
//! or [`w8`] (eight), whichever the generator chose for the target
//! (eight where AVX-512 is enabled at compile time). On x86-64 with AVX and
//! FMA enabled (`-C target-cpu=native` on such a machine) a [`w4::V`] is one
//! 256-bit register and a [`w8::V`] one 512-bit register (AVX-512F) or two
//! 256-bit ones; elsewhere they are `f64` arrays and the functions element
//! loops the compiler vectorizes as far as the target allows. All give the
//! same numbers up to fused-multiply-add rounding.

/// Four lanes.
pub mod w4 {
    /// Lanes per vector.
    pub const LANES: usize = 4;

    #[cfg(all(target_arch = "x86_64", target_feature = "avx", target_feature = "fma"))]
    mod imp {
        use std::arch::x86_64::*;

        /// A lane vector.
        pub type V = __m256d;

        /// The vector with lane `k` equal to `a[k]`.
        #[inline(always)]
        pub fn vpack(a: [f64; 4]) -> V {
            // SAFETY: AVX is enabled at compile time (cfg above).
            unsafe { _mm256_setr_pd(a[0], a[1], a[2], a[3]) }
        }

        /// `s * v`.
        #[inline(always)]
        pub fn vmul(s: f64, v: V) -> V {
            // SAFETY: AVX is enabled at compile time.
            unsafe { _mm256_mul_pd(_mm256_set1_pd(s), v) }
        }

        /// `s * v + w`, fused.
        #[inline(always)]
        pub fn vfma(s: f64, v: V, w: V) -> V {
            // SAFETY: AVX and FMA are enabled at compile time.
            unsafe { _mm256_fmadd_pd(_mm256_set1_pd(s), v, w) }
        }

        /// `w - s * v`, fused.
        #[inline(always)]
        pub fn vfnma(s: f64, v: V, w: V) -> V {
            // SAFETY: AVX and FMA are enabled at compile time.
            unsafe { _mm256_fnmadd_pd(_mm256_set1_pd(s), v, w) }
        }

        /// `a + b`.
        #[inline(always)]
        pub fn vadd(a: V, b: V) -> V {
            // SAFETY: AVX is enabled at compile time.
            unsafe { _mm256_add_pd(a, b) }
        }

        /// `a - b`.
        #[inline(always)]
        pub fn vsub(a: V, b: V) -> V {
            // SAFETY: AVX is enabled at compile time.
            unsafe { _mm256_sub_pd(a, b) }
        }

        /// `-a`.
        #[inline(always)]
        pub fn vneg(a: V) -> V {
            // SAFETY: AVX is enabled at compile time.
            unsafe { _mm256_sub_pd(_mm256_setzero_pd(), a) }
        }

        /// The four lanes.
        #[inline(always)]
        pub fn vlanes(a: V) -> [f64; 4] {
            let mut o = [0.0; 4];
            // SAFETY: AVX is enabled at compile time; `o` holds four f64.
            unsafe { _mm256_storeu_pd(o.as_mut_ptr(), a) };
            o
        }
    }

    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx", target_feature = "fma")))]
    mod imp {
        /// A lane vector.
        pub type V = [f64; 4];

        /// The vector with lane `k` equal to `a[k]`.
        #[inline(always)]
        pub fn vpack(a: [f64; 4]) -> V {
            a
        }

        /// `s * v`.
        #[inline(always)]
        pub fn vmul(s: f64, v: V) -> V {
            v.map(|x| s * x)
        }

        /// `s * v + w` (fused where the target has FMA).
        #[inline(always)]
        pub fn vfma(s: f64, v: V, w: V) -> V {
            std::array::from_fn(|k| crate::linalg::fma(s, v[k], w[k]))
        }

        /// `w - s * v` (fused where the target has FMA).
        #[inline(always)]
        pub fn vfnma(s: f64, v: V, w: V) -> V {
            std::array::from_fn(|k| crate::linalg::fma(-s, v[k], w[k]))
        }

        /// `a + b`.
        #[inline(always)]
        pub fn vadd(a: V, b: V) -> V {
            std::array::from_fn(|k| a[k] + b[k])
        }

        /// `a - b`.
        #[inline(always)]
        pub fn vsub(a: V, b: V) -> V {
            std::array::from_fn(|k| a[k] - b[k])
        }

        /// `-a`.
        #[inline(always)]
        pub fn vneg(a: V) -> V {
            a.map(|x| -x)
        }

        /// The four lanes.
        #[inline(always)]
        pub fn vlanes(a: V) -> [f64; 4] {
            a
        }
    }

    pub use imp::*;

    /// The vector stored at `w[k..k + 4]`.
    #[inline(always)]
    pub fn vld(w: &[f64], k: usize) -> V {
        let a: &[f64; LANES] = w[k..k + LANES]
            .try_into()
            .expect("a slice of LANES elements");
        vpack(*a)
    }

    /// Stores `v` at `w[k..k + 4]`.
    #[inline(always)]
    pub fn vst(w: &mut [f64], k: usize, v: V) {
        w[k..k + LANES].copy_from_slice(&vlanes(v));
    }
}

/// Eight lanes.
pub mod w8 {
    /// Lanes per vector.
    pub const LANES: usize = 8;

    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    mod imp {
        use std::arch::x86_64::*;

        /// A lane vector.
        pub type V = __m512d;

        /// The vector with lane `k` equal to `a[k]`.
        #[inline(always)]
        pub fn vpack(a: [f64; 8]) -> V {
            // SAFETY: AVX-512F is enabled at compile time (cfg above).
            unsafe { _mm512_loadu_pd(a.as_ptr()) }
        }

        /// `s * v`.
        #[inline(always)]
        pub fn vmul(s: f64, v: V) -> V {
            // SAFETY: AVX-512F is enabled at compile time.
            unsafe { _mm512_mul_pd(_mm512_set1_pd(s), v) }
        }

        /// `s * v + w`, fused.
        #[inline(always)]
        pub fn vfma(s: f64, v: V, w: V) -> V {
            // SAFETY: AVX-512F is enabled at compile time.
            unsafe { _mm512_fmadd_pd(_mm512_set1_pd(s), v, w) }
        }

        /// `w - s * v`, fused.
        #[inline(always)]
        pub fn vfnma(s: f64, v: V, w: V) -> V {
            // SAFETY: AVX-512F is enabled at compile time.
            unsafe { _mm512_fnmadd_pd(_mm512_set1_pd(s), v, w) }
        }

        /// `a + b`.
        #[inline(always)]
        pub fn vadd(a: V, b: V) -> V {
            // SAFETY: AVX-512F is enabled at compile time.
            unsafe { _mm512_add_pd(a, b) }
        }

        /// `a - b`.
        #[inline(always)]
        pub fn vsub(a: V, b: V) -> V {
            // SAFETY: AVX-512F is enabled at compile time.
            unsafe { _mm512_sub_pd(a, b) }
        }

        /// `-a`.
        #[inline(always)]
        pub fn vneg(a: V) -> V {
            // SAFETY: AVX-512F is enabled at compile time.
            unsafe { _mm512_sub_pd(_mm512_setzero_pd(), a) }
        }

        /// The eight lanes.
        #[inline(always)]
        pub fn vlanes(a: V) -> [f64; 8] {
            let mut o = [0.0; 8];
            // SAFETY: AVX-512F is enabled at compile time; `o` holds eight f64.
            unsafe { _mm512_storeu_pd(o.as_mut_ptr(), a) };
            o
        }
    }

    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    mod imp {
        use super::super::w4;

        /// A lane vector: two four-lane halves.
        pub type V = [w4::V; 2];

        /// The vector with lane `k` equal to `a[k]`.
        #[inline(always)]
        pub fn vpack(a: [f64; 8]) -> V {
            [
                w4::vpack([a[0], a[1], a[2], a[3]]),
                w4::vpack([a[4], a[5], a[6], a[7]]),
            ]
        }

        /// `s * v`.
        #[inline(always)]
        pub fn vmul(s: f64, v: V) -> V {
            v.map(|h| w4::vmul(s, h))
        }

        /// `s * v + w` (fused where the target has FMA).
        #[inline(always)]
        pub fn vfma(s: f64, v: V, w: V) -> V {
            [w4::vfma(s, v[0], w[0]), w4::vfma(s, v[1], w[1])]
        }

        /// `w - s * v` (fused where the target has FMA).
        #[inline(always)]
        pub fn vfnma(s: f64, v: V, w: V) -> V {
            [w4::vfnma(s, v[0], w[0]), w4::vfnma(s, v[1], w[1])]
        }

        /// `a + b`.
        #[inline(always)]
        pub fn vadd(a: V, b: V) -> V {
            [w4::vadd(a[0], b[0]), w4::vadd(a[1], b[1])]
        }

        /// `a - b`.
        #[inline(always)]
        pub fn vsub(a: V, b: V) -> V {
            [w4::vsub(a[0], b[0]), w4::vsub(a[1], b[1])]
        }

        /// `-a`.
        #[inline(always)]
        pub fn vneg(a: V) -> V {
            a.map(w4::vneg)
        }

        /// The eight lanes.
        #[inline(always)]
        pub fn vlanes(a: V) -> [f64; 8] {
            let (l, h) = (w4::vlanes(a[0]), w4::vlanes(a[1]));
            [l[0], l[1], l[2], l[3], h[0], h[1], h[2], h[3]]
        }
    }

    pub use imp::*;

    /// The vector stored at `w[k..k + 8]`.
    #[inline(always)]
    pub fn vld(w: &[f64], k: usize) -> V {
        let a: &[f64; LANES] = w[k..k + LANES]
            .try_into()
            .expect("a slice of LANES elements");
        vpack(*a)
    }

    /// Stores `v` at `w[k..k + 8]`.
    #[inline(always)]
    pub fn vst(w: &mut [f64], k: usize, v: V) {
        w[k..k + LANES].copy_from_slice(&vlanes(v));
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn four_lane_ops_are_elementwise() {
        use super::w4::*;
        let a = vpack([1.0, -2.0, 3.5, 0.25]);
        let b = vpack([0.5, 4.0, -1.0, 8.0]);
        assert_eq!(vlanes(vmul(2.0, a)), [2.0, -4.0, 7.0, 0.5]);
        assert_eq!(vlanes(vfma(2.0, a, b)), [2.5, 0.0, 6.0, 8.5]);
        assert_eq!(vlanes(vfnma(2.0, a, b)), [-1.5, 8.0, -8.0, 7.5]);
        assert_eq!(vlanes(vadd(a, b)), [1.5, 2.0, 2.5, 8.25]);
        assert_eq!(vlanes(vsub(a, b)), [0.5, -6.0, 4.5, -7.75]);
        assert_eq!(vlanes(vneg(a)), [-1.0, 2.0, -3.5, -0.25]);
        let mut w = [0.0; 7];
        vst(&mut w, 2, a);
        assert_eq!(w, [0.0, 0.0, 1.0, -2.0, 3.5, 0.25, 0.0]);
        assert_eq!(vlanes(vld(&w, 2)), vlanes(a));
    }

    #[test]
    fn eight_lane_ops_are_elementwise() {
        use super::w8::*;
        let x = [1.0, -2.0, 3.5, 0.25, 6.0, -0.5, 2.0, 9.0];
        let y = [0.5, 4.0, -1.0, 8.0, -3.0, 1.5, 0.0, -9.0];
        let (a, b) = (vpack(x), vpack(y));
        let each =
            |f: &dyn Fn(f64, f64) -> f64| -> [f64; 8] { std::array::from_fn(|k| f(x[k], y[k])) };
        assert_eq!(vlanes(vmul(2.0, a)), each(&|x, _| 2.0 * x));
        assert_eq!(vlanes(vfma(2.0, a, b)), each(&|x, y| 2.0 * x + y));
        assert_eq!(vlanes(vfnma(2.0, a, b)), each(&|x, y| y - 2.0 * x));
        assert_eq!(vlanes(vadd(a, b)), each(&|x, y| x + y));
        assert_eq!(vlanes(vsub(a, b)), each(&|x, y| x - y));
        assert_eq!(vlanes(vneg(a)), each(&|x, _| -x));
        let mut w = [0.0; 11];
        vst(&mut w, 2, a);
        assert_eq!(&w[2..10], &x);
        assert_eq!(vlanes(vld(&w, 2)), x);
    }
}
