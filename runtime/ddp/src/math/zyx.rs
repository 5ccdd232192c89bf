//! The floating root's Z-Y-X Euler angles `θ = (rz, ry, rx)` (yaw, pitch,
//! roll; the fixed convention `R = Rz(rz) Ry(ry) Rx(rx)`), written once
//! over any [`Real`]: the rotation, its unit quaternion, and `E(θ)`, the
//! map from the angles' rates to the body-frame angular velocity,
//!
//! ```text
//! ω = E(θ) θ̇ = Rxᵀ Ryᵀ e_z ṙz + Rxᵀ e_y ṙy + e_x ṙx,
//! ```
//!
//! with its inverse (singular where `cos ry = 0`). Used by the SE(3) step,
//! the free-flyer regularization and the CLI's Pinocchio export.

use super::{M3, Real, V3};

/// The sines and cosines of Z-Y-X Euler angles, computed once for
/// [`Zyx::rotation`], [`Zyx::body_rate`] and [`Zyx::euler_rates`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zyx<S> {
    /// `sin rz`.
    pub sz: S,
    /// `cos rz`.
    pub cz: S,
    /// `sin ry`.
    pub sy: S,
    /// `cos ry`.
    pub cy: S,
    /// `sin rx`.
    pub sx: S,
    /// `cos rx`.
    pub cx: S,
}

impl<S: Real> Zyx<S> {
    /// At `[rz, ry, rx]`.
    #[inline(always)]
    pub fn new([rz, ry, rx]: V3<S>) -> Self {
        Zyx {
            sz: rz.sin(),
            cz: rz.cos(),
            sy: ry.sin(),
            cy: ry.cos(),
            sx: rx.sin(),
            cx: rx.cos(),
        }
    }

    /// At pitch `ry` and roll `rx`, yaw 0: all that [`Zyx::body_rate`] and
    /// [`Zyx::euler_rates`] read.
    #[inline(always)]
    pub fn tilt(ry: S, rx: S) -> Self {
        Zyx {
            sz: S::c(0.0),
            cz: S::c(1.0),
            sy: ry.sin(),
            cy: ry.cos(),
            sx: rx.sin(),
            cx: rx.cos(),
        }
    }

    /// `R = Rz(rz) Ry(ry) Rx(rx)`, row-major.
    #[inline(always)]
    pub fn rotation(&self) -> M3<S> {
        let Zyx {
            sz,
            cz,
            sy,
            cy,
            sx,
            cx,
        } = *self;
        [
            [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [sy.scale(-1.0), cy * sx, cy * cx],
        ]
    }

    /// `ω = E(θ) θ̇` in the body frame from the rates `[ṙz, ṙy, ṙx]`:
    /// `[ṙx − sy ṙz, cy sx ṙz + cx ṙy, cy cx ṙz − sx ṙy]`.
    #[inline(always)]
    pub fn body_rate(&self, [dz, dy, dx]: V3<S>) -> V3<S> {
        let Zyx { sy, cy, sx, cx, .. } = *self;
        [dx - sy * dz, cy * sx * dz + cx * dy, cy * cx * dz - sx * dy]
    }

    /// `θ̇ = E(θ)⁻¹ ω`: `ṙz = (sx ω_y + cx ω_z) / cy`, `ṙy = cx ω_y − sx
    /// ω_z`, `ṙx = ω_x + sy ṙz` (not finite where `cos ry = 0`).
    #[inline(always)]
    pub fn euler_rates(&self, [wx, wy, wz]: V3<S>) -> V3<S> {
        let Zyx { sy, cy, sx, cx, .. } = *self;
        let dz = (sx * wy + cx * wz) * cy.recip();
        let dy = cx * wy - sx * wz;
        let dx = wx + sy * dz;
        [dz, dy, dx]
    }
}

/// `R = Rz(rz) Ry(ry) Rx(rx)`, row-major.
pub fn rotation_zyx<S: Real>(rz: S, ry: S, rx: S) -> M3<S> {
    Zyx::new([rz, ry, rx]).rotation()
}

/// The unit quaternion `[qx, qy, qz, qw]` of `Rz(rz) Ry(ry) Rx(rx)`
/// (`qz ⊗ qy ⊗ qx`, `qw ≥ 0` at zero angles), the order Pinocchio's
/// free-flyer `q` stores.
pub fn quaternion_zyx<S: Real>(rz: S, ry: S, rx: S) -> [S; 4] {
    let half = |a: S| {
        let h = a.scale(0.5);
        (h.sin(), h.cos())
    };
    let ((sz, cz), (sy, cy), (sx, cx)) = (half(rz), half(ry), half(rx));
    [
        cz * cy * sx - sz * sy * cx,
        cz * sy * cx + sz * cy * sx,
        sz * cy * cx - cz * sy * sx,
        cz * cy * cx + sz * sy * sx,
    ]
}

#[cfg(test)]
mod tests {
    use super::super::jet::{Dual, Jet};
    use super::*;

    fn mat_mul(a: &M3<f64>, b: &M3<f64>) -> M3<f64> {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    }

    /// The rotation of a unit quaternion `[x, y, z, w]` (textbook formula).
    fn quat_matrix(q: [f64; 4]) -> M3<f64> {
        let [x, y, z, w] = q;
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    const ANGLES: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [0.3, -0.7, 1.1],
        [-2.5, 1.2, -0.4],
        [3.0, 0.1, 2.9],
    ];

    #[test]
    fn rotation_is_the_product_of_elementary_rotations() {
        for [rz, ry, rx] in ANGLES {
            let z = rotation_zyx(rz, 0.0, 0.0);
            let y = rotation_zyx(0.0, ry, 0.0);
            let x = rotation_zyx(0.0, 0.0, rx);
            let want = mat_mul(&mat_mul(&z, &y), &x);
            let got = rotation_zyx(rz, ry, rx);
            for i in 0..3 {
                for j in 0..3 {
                    assert!((got[i][j] - want[i][j]).abs() < 1e-14);
                }
            }
            // the elementary ones themselves
            let (s, c) = rz.sin_cos();
            assert!((z[0][1] + s).abs() < 1e-15 && (z[1][0] - s).abs() < 1e-15);
            assert!((z[0][0] - c).abs() < 1e-15 && z[2][2] == 1.0);
            let (s, c) = ry.sin_cos();
            assert!((y[0][2] - s).abs() < 1e-15 && (y[2][0] + s).abs() < 1e-15);
            assert!((y[2][2] - c).abs() < 1e-15 && y[1][1] == 1.0);
            let (s, c) = rx.sin_cos();
            assert!((x[2][1] - s).abs() < 1e-15 && (x[1][2] + s).abs() < 1e-15);
            assert!((x[1][1] - c).abs() < 1e-15 && x[0][0] == 1.0);
        }
    }

    #[test]
    fn quaternion_is_unit_and_gives_the_rotation() {
        for [rz, ry, rx] in ANGLES {
            let q = quaternion_zyx(rz, ry, rx);
            let n: f64 = q.iter().map(|v| v * v).sum();
            assert!((n - 1.0).abs() < 1e-14, "norm {n}");
            let (got, want) = (quat_matrix(q), rotation_zyx(rz, ry, rx));
            for i in 0..3 {
                for j in 0..3 {
                    assert!((got[i][j] - want[i][j]).abs() < 1e-14, "{i}{j}");
                }
            }
        }
        assert_eq!(quaternion_zyx(0.0, 0.0, 0.0), [0.0, 0.0, 0.0, 1.0]);
    }

    /// `Rᵀ Ṙ = [ω]×`, `Ṙ` by central differences along the Euler rates.
    #[test]
    fn body_rate_is_the_rotation_rate_and_euler_rates_invert_it() {
        let h = 1e-6;
        for [rz, ry, rx] in ANGLES {
            let rates = [0.7, -1.3, 0.4];
            let at = |t: f64| rotation_zyx(rz + t * rates[0], ry + t * rates[1], rx + t * rates[2]);
            let (p, m) = (at(h), at(-h));
            let rd: M3<f64> =
                std::array::from_fn(|i| std::array::from_fn(|j| (p[i][j] - m[i][j]) / (2.0 * h)));
            let r = rotation_zyx(rz, ry, rx);
            let rt: M3<f64> = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
            let w = mat_mul(&rt, &rd);
            let want = [w[2][1], w[0][2], w[1][0]];
            let a = Zyx::new([rz, ry, rx]);
            let got = a.body_rate(rates);
            assert_eq!(got, Zyx::tilt(ry, rx).body_rate(rates), "yaw is not read");
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-8, "{k}: {got:?} vs {want:?}");
            }
            let back = a.euler_rates(got);
            for k in 0..3 {
                assert!((back[k] - rates[k]).abs() < 1e-14, "E⁻¹ E, {k}");
            }
        }
    }

    /// The same code over jets: the rotation's first and second
    /// derivatives against central differences of the `f64` rotation.
    #[test]
    fn rotation_jets_match_finite_differences() {
        let e = 1e-5;
        let th = [0.3, -0.7, 1.1];
        let r =
            rotation_zyx::<Jet<3, 6>>(Jet::var(th[0], 0), Jet::var(th[1], 1), Jet::var(th[2], 2));
        let rd = |t: [f64; 3]| {
            rotation_zyx::<Dual<3>>(Dual::var(t[0], 0), Dual::var(t[1], 1), Dual::var(t[2], 2))
        };
        for a in 0..3 {
            let (mut p, mut m) = (th, th);
            p[a] += e;
            m[a] -= e;
            let (fp, fm) = (
                rotation_zyx(p[0], p[1], p[2]),
                rotation_zyx(m[0], m[1], m[2]),
            );
            let (gp, gm) = (rd(p), rd(m));
            for i in 0..3 {
                for j in 0..3 {
                    let fd = (fp[i][j] - fm[i][j]) / (2.0 * e);
                    assert!((r[i][j].g[a] - fd).abs() < 1e-9, "∂R{i}{j}/∂{a}");
                    for b in 0..3 {
                        let fd = (gp[i][j].g[b] - gm[i][j].g[b]) / (2.0 * e);
                        assert!((r[i][j].hess(a, b) - fd).abs() < 1e-9, "∂²R{i}{j}/∂{a}∂{b}");
                    }
                }
            }
        }
    }
}
