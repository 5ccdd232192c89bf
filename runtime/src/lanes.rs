//! Lane vectors for generated derivative code: [`LANES`] tangent directions
//! of one value side by side, so one instruction advances them all.
//!
//! The generated code calls only these functions. On x86-64 with AVX and FMA
//! enabled at compile time (`-C target-cpu=native` on such a machine) a
//! [`V`] is one 256-bit register and every function one instruction;
//! elsewhere it is `[f64; 4]` and the functions are element loops that the
//! compiler vectorizes as far as the target allows. Both give the same
//! numbers up to fused-multiply-add rounding.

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_ops_are_elementwise() {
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
}
