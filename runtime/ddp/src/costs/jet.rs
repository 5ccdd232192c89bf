//! Second-order forward-mode numbers over `N` inputs (value, gradient,
//! Hessian), for the exact derivatives of small closed-form residuals (the
//! free-flyer's SE(3) logarithm in [`super::FreeFlyerStateReg`]). Plain
//! arrays: nothing allocates.

use std::ops::{Add, Mul, Sub};

/// `f`, `∇f` and `∇²f` at a point, over `N` inputs; `H = N` carries the
/// Hessian, `H = 0` the gradient alone (Gauss–Newton needs no more). Only
/// the lower triangle `h[a][b]`, `b ≤ a`, is computed: read it through
/// [`Jet::hess`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Jet<const N: usize, const H: usize = N> {
    pub v: f64,
    pub g: [f64; N],
    h: [[f64; H]; H],
}

impl<const N: usize, const H: usize> Jet<N, H> {
    /// A constant.
    pub fn c(v: f64) -> Self {
        Jet {
            v,
            g: [0.0; N],
            h: [[0.0; H]; H],
        }
    }

    /// Input `i` at value `v` for `i < N`, else the constant `v` (`N = 0`:
    /// values only).
    pub fn input(v: f64, i: usize) -> Self {
        let mut j = Self::c(v);
        if let Some(g) = j.g.get_mut(i) {
            *g = 1.0;
        }
        j
    }

    /// `∂²f/∂x_a∂x_b` (zero when the jet carries no Hessian).
    pub fn hess(&self, a: usize, b: usize) -> f64 {
        let (a, b) = if a >= b { (a, b) } else { (b, a) };
        if a < H { self.h[a][b] } else { 0.0 }
    }

    /// `φ(self)` for `φ` with value, first and second derivative `(f, d1,
    /// d2)` at `self.v`.
    pub fn map(self, (f, d1, d2): (f64, f64, f64)) -> Self {
        let mut out = Self::c(f);
        for a in 0..N {
            out.g[a] = d1 * self.g[a];
        }
        for a in 0..H {
            for b in 0..=a {
                out.h[a][b] = d1 * self.h[a][b] + d2 * self.g[a] * self.g[b];
            }
        }
        out
    }

    /// `s · self`.
    pub fn scale(mut self, s: f64) -> Self {
        self.v *= s;
        for a in 0..N {
            self.g[a] *= s;
        }
        for a in 0..H {
            for b in 0..=a {
                self.h[a][b] *= s;
            }
        }
        self
    }

    pub fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.map((s, c, -s))
    }

    pub fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.map((c, -s, -c))
    }
}

impl<const N: usize, const H: usize> Add for Jet<N, H> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        for a in 0..N {
            self.g[a] += o.g[a];
        }
        for a in 0..H {
            for b in 0..=a {
                self.h[a][b] += o.h[a][b];
            }
        }
        self
    }
}

impl<const N: usize, const H: usize> Sub for Jet<N, H> {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self.v -= o.v;
        for a in 0..N {
            self.g[a] -= o.g[a];
        }
        for a in 0..H {
            for b in 0..=a {
                self.h[a][b] -= o.h[a][b];
            }
        }
        self
    }
}

impl<const N: usize, const H: usize> Mul for Jet<N, H> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut out = Self::c(self.v * o.v);
        for a in 0..N {
            out.g[a] = self.g[a] * o.v + self.v * o.g[a];
        }
        for a in 0..H {
            for b in 0..=a {
                out.h[a][b] = self.h[a][b] * o.v
                    + self.v * o.h[a][b]
                    + self.g[a] * o.g[b]
                    + self.g[b] * o.g[a];
            }
        }
        out
    }
}

/// `Σ a_i b_i`.
pub(crate) fn dot<const N: usize, const H: usize>(
    a: &[Jet<N, H>; 3],
    b: &[Jet<N, H>; 3],
) -> Jet<N, H> {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
pub(crate) fn cross<const N: usize, const H: usize>(
    a: &[Jet<N, H>; 3],
    b: &[Jet<N, H>; 3],
) -> [Jet<N, H>; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The rotation `R = Rz(yaw) Ry(pitch) Rx(roll)` (intrinsic Z-Y-X, the
/// fixed convention of the floating root), row-major.
pub(crate) fn rotation_zyx<const N: usize, const H: usize>(
    yaw: Jet<N, H>,
    pitch: Jet<N, H>,
    roll: Jet<N, H>,
) -> [[Jet<N, H>; 3]; 3] {
    let (cz, sz) = (yaw.cos(), yaw.sin());
    let (cy, sy) = (pitch.cos(), pitch.sin());
    let (cx, sx) = (roll.cos(), roll.sin());
    [
        [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
        [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
        [sy.scale(-1.0), cy * sx, cy * cx],
    ]
}

/// `θ / sin θ` as a function of `c = cos θ` with its first and second
/// derivatives in `c` (smooth at `c = 1`, where a series is used).
fn theta_over_sin(c: f64) -> (f64, f64, f64) {
    let u = 1.0 - c;
    if u < 1e-5 {
        (
            1.0 + u / 3.0 + 2.0 * u * u / 15.0 + 2.0 * u * u * u / 35.0,
            -(1.0 / 3.0 + 4.0 * u / 15.0 + 6.0 * u * u / 35.0),
            4.0 / 15.0 + 12.0 * u / 35.0,
        )
    } else {
        let w = 1.0 - c * c;
        let g = c.clamp(-1.0, 1.0).acos() / w.sqrt();
        let d1 = (c * g - 1.0) / w;
        (g, d1, (g + 3.0 * c * d1) / w)
    }
}

/// `log₃(R)`: the rotation vector `θ a` of a rotation matrix (row-major),
/// exact with its derivatives for rotations below π.
pub(crate) fn log3<const N: usize, const H: usize>(r: &[[Jet<N, H>; 3]; 3]) -> [Jet<N, H>; 3] {
    let c = (r[0][0] + r[1][1] + r[2][2] - Jet::c(1.0)).scale(0.5);
    let g = c.map(theta_over_sin(c.v));
    let half = |a: Jet<N, H>, b: Jet<N, H>| (a - b).scale(0.5);
    [
        g * half(r[2][1], r[1][2]),
        g * half(r[0][2], r[2][0]),
        g * half(r[1][0], r[0][1]),
    ]
}

/// `β(θ²)` of `V⁻¹(ω) = I − ½ ω^ + β ω^²` (the SE(3) logarithm's
/// translation part), `β = (1 − (θ/2) cot(θ/2)) / θ²`, with its first and
/// second derivatives in `s = θ²`: its Bernoulli series to `s⁶` below 1 rad, the closed
/// form above (exact below 2π).
pub(crate) fn beta(s: f64) -> (f64, f64, f64) {
    if s < 1.0 {
        // |B_2n| / (2n)!, n = 1..7
        let k = [
            1.0 / 12.0,
            1.0 / 720.0,
            1.0 / 30240.0,
            1.0 / 1209600.0,
            1.0 / 47900160.0,
            691.0 / (2730.0 * 479001600.0),
            7.0 / (6.0 * 87178291200.0),
        ];
        let (mut f, mut d1, mut d2) = (0.0, 0.0, 0.0);
        for (n, &c) in k.iter().enumerate().rev() {
            let n = n as f64;
            f = f * s + c;
            if n >= 1.0 {
                d1 = d1 * s + n * c;
            }
            if n >= 2.0 {
                d2 = d2 * s + n * (n - 1.0) * c;
            }
        }
        return (f, d1, d2);
    }
    let t = s.sqrt();
    let cot = 1.0 / (0.5 * t).tan();
    let csc2 = 1.0 + cot * cot;
    let f = 1.0 / s - cot / (2.0 * t);
    // derivatives in θ, then in s = θ²
    let f1 = -2.0 / (s * t) + csc2 / (4.0 * t) + cot / (2.0 * s);
    let f2 = 6.0 / (s * s) - csc2 * cot / (4.0 * t) - csc2 / (2.0 * s) - cot / (s * t);
    (f, f1 / (2.0 * t), (f2 - f1 / t) / (4.0 * s))
}
