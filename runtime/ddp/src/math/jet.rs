//! Forward-mode numbers: the [`Real`] scalar trait, implemented by `f64`
//! (values), [`Dual`] (first order) and [`Jet`] (second order). The value
//! of every operation is the `f64` operation itself, so values are
//! bit-identical whichever number computes them. Plain arrays: nothing
//! allocates.

// a product's derivative is a sum; triangles are walked by index
#![allow(clippy::suspicious_arithmetic_impl, clippy::needless_range_loop)]

use std::ops::{Add, Mul, Sub};

/// A scalar closed forms are written over: `f64`, [`Dual`] or [`Jet`].
pub trait Real: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    /// A constant.
    fn c(v: f64) -> Self;
    /// Input `i` at value `v` (`f64`: the value alone).
    fn var(v: f64, i: usize) -> Self;
    /// The value.
    fn val(&self) -> f64;
    /// `s · self`.
    fn scale(self, s: f64) -> Self;
    /// `φ(self)` given `(φ, φ', φ'')` at the value.
    fn map(self, d: (f64, f64, f64)) -> Self;
    /// `φ(a, b)` given `φ`, `(φ_a, φ_b)`, `(φ_aa, φ_ab, φ_bb)` at the values.
    fn map2(a: Self, b: Self, f: f64, d1: (f64, f64), d2: (f64, f64, f64)) -> Self;
    /// `sin`.
    fn sin(self) -> Self {
        let (s, c) = self.val().sin_cos();
        self.map((s, c, -s))
    }
    /// `cos`.
    fn cos(self) -> Self {
        let (s, c) = self.val().sin_cos();
        self.map((c, -s, -c))
    }
    /// `√self`.
    fn sqrt(self) -> Self {
        let r = self.val().sqrt();
        self.map((r, 0.5 / r, -0.25 / (r * self.val())))
    }
    /// `1 / self`.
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
    fn var(v: f64, _: usize) -> Self {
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

/// Forward-mode numbers over `N` inputs: the value, the gradient and, when
/// `P = N (N + 1) / 2`, the Hessian's upper triangle row by row (read it
/// with [`Jet::hess`]); `P = 0` carries the gradient alone ([`Dual`]).
/// Any other `P` fails to compile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet<const N: usize, const P: usize> {
    /// The value.
    pub v: f64,
    /// The gradient.
    pub g: [f64; N],
    h: [f64; P],
}

/// First-order forward-mode numbers over `N` inputs (value, gradient).
pub type Dual<const N: usize> = Jet<N, 0>;

/// A jet with its Hessian over six inputs.
pub type Jet6 = Jet<6, 21>;

/// A jet with its Hessian over nine inputs.
pub type Jet9 = Jet<9, 45>;

impl<const N: usize, const P: usize> Jet<N, P> {
    /// `P` is 0 or `N (N + 1) / 2`, checked where a jet is made.
    const SHAPE: () = assert!(
        P == 0 || 2 * P == N * (N + 1),
        "Jet<N, P>: P must be 0 (gradient only) or N (N + 1) / 2 (Hessian)"
    );

    /// `∂²/∂a∂b` (zero for a [`Dual`]).
    pub fn hess(&self, a: usize, b: usize) -> f64 {
        if P == 0 {
            return 0.0;
        }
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
        if P > 0 {
            let mut k = 0;
            for a in 0..N {
                for b in a..N {
                    h[k] =
                        self.h[k] * o.v + self.v * o.h[k] + self.g[a] * o.g[b] + self.g[b] * o.g[a];
                    k += 1;
                }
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
        let () = Self::SHAPE;
        Jet {
            v,
            g: [0.0; N],
            h: [0.0; P],
        }
    }
    fn var(v: f64, i: usize) -> Self {
        let mut j = Self::c(v);
        j.g[i] = 1.0;
        j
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
        if P > 0 {
            let mut k = 0;
            for a in 0..N {
                for b in a..N {
                    h[k] = d1 * self.h[k] + d2 * self.g[a] * self.g[b];
                    k += 1;
                }
            }
        }
        Jet { v: f, g, h }
    }
    fn map2(a: Self, b: Self, f: f64, d1: (f64, f64), d2: (f64, f64, f64)) -> Self {
        let g = std::array::from_fn(|i| d1.0 * a.g[i] + d1.1 * b.g[i]);
        let mut h = [0.0; P];
        if P > 0 {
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
        }
        Jet { v: f, g, h }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type J3 = Jet<3, 6>;

    /// Every operation of [`Real`] at least once: `+ - *`, constants,
    /// `scale`, `sin`, `cos`, `sqrt`, `recip`, `atan2` (with an offset) and
    /// `map` / `map2` directly (`exp`, `a^b`).
    fn f<S: Real>([x, y, z]: [S; 3]) -> S {
        let exp = |s: S| {
            let e = s.val().exp();
            s.map((e, e, e))
        };
        let pow = |a: S, b: S| {
            let (av, bv) = (a.val(), b.val());
            let p = av.powf(bv);
            let l = av.ln();
            S::map2(
                a,
                b,
                p,
                (bv * p / av, p * l),
                (
                    bv * (bv - 1.0) * p / (av * av),
                    p * (1.0 + bv * l) / av,
                    p * l * l,
                ),
            )
        };
        let r = (S::c(1.0) + y * y + z * z).sqrt();
        S::atan2(x * y, S::c(1.0) + x * x, 0.3) * r * x.recip() - (x.sin() * z.cos()).scale(0.5)
            + exp(z.scale(-0.7) * y)
            + pow(r, x - z)
    }

    fn grad(p: [f64; 3]) -> [f64; 3] {
        f(std::array::from_fn(|i| Dual::<3>::var(p[i], i))).g
    }

    #[test]
    fn values_are_the_f64_operations_bit_for_bit() {
        for p in [[0.7, -1.3, 0.4], [-1.1, 0.6, -0.9]] {
            let want = f(p);
            let d = f(std::array::from_fn(|i| Dual::<3>::var(p[i], i)));
            let j = f(std::array::from_fn(|i| J3::var(p[i], i)));
            assert_eq!(d.v.to_bits(), want.to_bits());
            assert_eq!(j.v.to_bits(), want.to_bits());
            assert_eq!(d.g, j.g, "the gradients are the same operations");
            assert_eq!(d.hess(0, 1), 0.0, "a dual carries no Hessian");
        }
    }

    #[test]
    fn gradient_and_hessian_match_finite_differences() {
        let e = 1e-5;
        for p in [[0.7, -1.3, 0.4], [-1.1, 0.6, -0.9]] {
            let j = f(std::array::from_fn(|i| J3::var(p[i], i)));
            for a in 0..3 {
                let (mut pp, mut pm) = (p, p);
                pp[a] += e;
                pm[a] -= e;
                let fd = (f(pp) - f(pm)) / (2.0 * e);
                assert!((j.g[a] - fd).abs() < 1e-8 * (1.0 + fd.abs()), "∂{a}");
                let (gp, gm) = (grad(pp), grad(pm));
                for b in 0..3 {
                    let fd = (gp[b] - gm[b]) / (2.0 * e);
                    assert!(
                        (j.hess(a, b) - fd).abs() < 1e-7 * (1.0 + fd.abs()),
                        "∂²{a}{b}: {} vs {fd}",
                        j.hess(a, b)
                    );
                    assert_eq!(j.hess(a, b), j.hess(b, a));
                }
            }
        }
    }

    #[test]
    fn inputs_and_constants() {
        let x = Jet9::var(2.0, 4);
        assert_eq!(x.v, 2.0);
        assert!((0..9).all(|i| x.g[i] == if i == 4 { 1.0 } else { 0.0 }));
        assert!((0..9).all(|a| (0..9).all(|b| x.hess(a, b) == 0.0)));
        let c = Jet9::c(3.0);
        assert_eq!((c.v, c.g), (3.0, [0.0; 9]));
        // x² has ∂²/∂x₄² = 2 and nothing else
        let s = x * x;
        assert!(
            (0..9)
                .all(|a| (0..9).all(|b| s.hess(a, b) == if a == 4 && b == 4 { 2.0 } else { 0.0 }))
        );
        assert_eq!(f64::var(1.5, 7), 1.5);
    }
}
