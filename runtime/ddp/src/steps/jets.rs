//! Forward-mode numbers for the SE(3) step ([`super::se3`]): the [`Real`]
//! scalar trait over `f64`, first-order [`Dual`] and second-order [`Jet`]
//! numbers (value, gradient, the Hessian's upper triangle). The values of every
//! operation are the `f64` operations themselves, so a step's value is the
//! same bit for bit whichever number computes it. Plain arrays: nothing
//! allocates.

// a product's derivative is a sum; triangles are walked by index
#![allow(clippy::suspicious_arithmetic_impl, clippy::needless_range_loop)]

use std::ops::{Add, Mul, Sub};

/// A scalar the step is written over: `f64`, [`Dual`] or [`Jet`].
pub(crate) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self>
{
    /// A constant.
    fn c(v: f64) -> Self;
    /// The value.
    fn val(&self) -> f64;
    /// `s · self`.
    fn scale(self, s: f64) -> Self;
    /// `φ(self)` given `(φ, φ', φ'')` at the value.
    fn map(self, d: (f64, f64, f64)) -> Self;
    /// `φ(a, b)` given `φ`, `(φ_a, φ_b)`, `(φ_aa, φ_ab, φ_bb)` at the values.
    fn map2(a: Self, b: Self, f: f64, d1: (f64, f64), d2: (f64, f64, f64)) -> Self;
    fn sin(self) -> Self {
        let (s, c) = self.val().sin_cos();
        self.map((s, c, -s))
    }
    fn cos(self) -> Self {
        let (s, c) = self.val().sin_cos();
        self.map((c, -s, -c))
    }
    fn sqrt(self) -> Self {
        let r = self.val().sqrt();
        self.map((r, 0.5 / r, -0.25 / (r * self.val())))
    }
    fn recip(self) -> Self {
        let v = self.val();
        self.map((1.0 / v, -1.0 / (v * v), 2.0 / (v * v * v)))
    }
    /// `atan2(y, x) + offset`.
    fn atan2(y: Self, x: Self, offset: f64) -> Self {
        let (yv, xv) = (y.val(), x.val());
        let r2 = xv * xv + yv * yv;
        let r4 = r2 * r2;
        Self::map2(
            y,
            x,
            yv.atan2(xv) + offset,
            (xv / r2, -yv / r2),
            (
                -2.0 * xv * yv / r4,
                (yv * yv - xv * xv) / r4,
                2.0 * xv * yv / r4,
            ),
        )
    }
}

impl Real for f64 {
    fn c(v: f64) -> Self {
        v
    }
    fn val(&self) -> f64 {
        *self
    }
    fn scale(self, s: f64) -> Self {
        self * s
    }
    fn map(self, d: (f64, f64, f64)) -> Self {
        d.0
    }
    fn map2(_: Self, _: Self, f: f64, _: (f64, f64), _: (f64, f64, f64)) -> Self {
        f
    }
}

/// First-order forward-mode numbers over `N` inputs (value, gradient).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual<const N: usize> {
    pub v: f64,
    pub g: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// Input `i` at value `v`.
    pub fn var(v: f64, i: usize) -> Self {
        let mut g = [0.0; N];
        g[i] = 1.0;
        Dual { v, g }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        for a in 0..N {
            self.g[a] += o.g[a];
        }
        self
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self + o.scale(-1.0)
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Dual {
            v: self.v * o.v,
            g: std::array::from_fn(|a| self.g[a] * o.v + self.v * o.g[a]),
        }
    }
}

impl<const N: usize> Real for Dual<N> {
    fn c(v: f64) -> Self {
        Dual { v, g: [0.0; N] }
    }
    fn val(&self) -> f64 {
        self.v
    }
    fn scale(mut self, s: f64) -> Self {
        self.v *= s;
        for a in 0..N {
            self.g[a] *= s;
        }
        self
    }
    fn map(self, d: (f64, f64, f64)) -> Self {
        Dual {
            v: d.0,
            g: std::array::from_fn(|a| d.1 * self.g[a]),
        }
    }
    fn map2(a: Self, b: Self, f: f64, d1: (f64, f64), _: (f64, f64, f64)) -> Self {
        Dual {
            v: f,
            g: std::array::from_fn(|i| d1.0 * a.g[i] + d1.1 * b.g[i]),
        }
    }
}

/// Second-order forward-mode numbers over `N` inputs: value, gradient and
/// the Hessian's upper triangle, row by row (`P = N (N + 1) / 2` entries;
/// [`Jet::hess`] reads it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Jet<const N: usize, const P: usize> {
    pub v: f64,
    pub g: [f64; N],
    h: [f64; P],
}

/// A jet over nine inputs.
pub(crate) type Jet9 = Jet<9, 45>;

impl<const N: usize, const P: usize> Jet<N, P> {
    /// Input `i` at value `v`.
    pub fn var(v: f64, i: usize) -> Self {
        let mut j = Self::c(v);
        j.g[i] = 1.0;
        j
    }

    /// `∂²/∂a∂b`.
    pub fn hess(&self, a: usize, b: usize) -> f64 {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        // row a starts after Σ_(r<a) (N − r) = a (2N + 1 − a) / 2 entries
        self.h[a * (2 * N + 1 - a) / 2 + b - a]
    }
}

impl<const N: usize, const P: usize> Add for Jet<N, P> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        for a in 0..N {
            self.g[a] += o.g[a];
        }
        for k in 0..P {
            self.h[k] += o.h[k];
        }
        self
    }
}

impl<const N: usize, const P: usize> Sub for Jet<N, P> {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self.v -= o.v;
        for a in 0..N {
            self.g[a] -= o.g[a];
        }
        for k in 0..P {
            self.h[k] -= o.h[k];
        }
        self
    }
}

impl<const N: usize, const P: usize> Mul for Jet<N, P> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let g = std::array::from_fn(|a| self.g[a] * o.v + self.v * o.g[a]);
        let mut h = [0.0; P];
        let mut k = 0;
        for a in 0..N {
            for b in a..N {
                h[k] = self.h[k] * o.v + self.v * o.h[k] + self.g[a] * o.g[b] + self.g[b] * o.g[a];
                k += 1;
            }
        }
        Jet {
            v: self.v * o.v,
            g,
            h,
        }
    }
}

impl<const N: usize, const P: usize> Real for Jet<N, P> {
    fn c(v: f64) -> Self {
        Jet {
            v,
            g: [0.0; N],
            h: [0.0; P],
        }
    }
    fn val(&self) -> f64 {
        self.v
    }
    fn scale(mut self, s: f64) -> Self {
        self.v *= s;
        for a in 0..N {
            self.g[a] *= s;
        }
        for k in 0..P {
            self.h[k] *= s;
        }
        self
    }
    fn map(self, (f, d1, d2): (f64, f64, f64)) -> Self {
        let g = std::array::from_fn(|a| d1 * self.g[a]);
        let mut h = [0.0; P];
        let mut k = 0;
        for a in 0..N {
            for b in a..N {
                h[k] = d1 * self.h[k] + d2 * self.g[a] * self.g[b];
                k += 1;
            }
        }
        Jet { v: f, g, h }
    }
    fn map2(a: Self, b: Self, f: f64, d1: (f64, f64), d2: (f64, f64, f64)) -> Self {
        let g = std::array::from_fn(|i| d1.0 * a.g[i] + d1.1 * b.g[i]);
        let mut h = [0.0; P];
        let mut k = 0;
        for i in 0..N {
            for j in i..N {
                h[k] = d1.0 * a.h[k]
                    + d1.1 * b.h[k]
                    + d2.0 * a.g[i] * a.g[j]
                    + d2.1 * (a.g[i] * b.g[j] + b.g[i] * a.g[j])
                    + d2.2 * b.g[i] * b.g[j];
                k += 1;
            }
        }
        Jet { v: f, g, h }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f(x, y) = atan2(x y, 1 + x²) · sqrt(1 + y²) / x` by jets vs its
    /// derivatives by central differences.
    #[test]
    fn jets_and_duals_match_finite_differences() {
        fn f<S: Real>(x: S, y: S) -> S {
            S::atan2(x * y, S::c(1.0) + x * x, 0.0) * (S::c(1.0) + y * y).sqrt() * x.recip()
                - (x.sin() * y.cos()).scale(0.5)
        }
        let (x, y) = (0.7, -1.3);
        let j = f(Jet::<2, 3>::var(x, 0), Jet::<2, 3>::var(y, 1));
        let d = f(Dual::<2>::var(x, 0), Dual::<2>::var(y, 1));
        assert_eq!(j.v, f(x, y));
        assert_eq!(d.v, f(x, y));
        assert_eq!(d.g, j.g);
        let e = 1e-5;
        let grad = |x: f64, y: f64| f(Dual::<2>::var(x, 0), Dual::<2>::var(y, 1)).g;
        let fd = [
            (f(x + e, y) - f(x - e, y)) / (2.0 * e),
            (f(x, y + e) - f(x, y - e)) / (2.0 * e),
        ];
        for i in 0..2 {
            assert!((j.g[i] - fd[i]).abs() < 1e-8, "gradient {i}");
        }
        let (gxp, gxm) = (grad(x + e, y), grad(x - e, y));
        let (gyp, gym) = (grad(x, y + e), grad(x, y - e));
        for i in 0..2 {
            assert!((j.hess(i, 0) - (gxp[i] - gxm[i]) / (2.0 * e)).abs() < 1e-7);
            assert!((j.hess(i, 1) - (gyp[i] - gym[i]) / (2.0 * e)).abs() < 1e-7);
        }
    }
}
