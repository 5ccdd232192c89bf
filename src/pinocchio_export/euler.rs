//! The Z-Y-X Euler angles of our floating root (`R = Rz(rz) Ry(ry) Rx(rx)`)
//! in Pinocchio's free-flyer terms: the quaternion and the base-frame
//! angular velocity.

/// `R = Rz(rz) Ry(ry) Rx(rx)`, row-major.
pub fn rotation_zyx(rz: f64, ry: f64, rx: f64) -> [[f64; 3]; 3] {
    let (sz, cz) = rz.sin_cos();
    let (sy, cy) = ry.sin_cos();
    let (sx, cx) = rx.sin_cos();
    [
        [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
        [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
        [-sy, cy * sx, cy * cx],
    ]
}

/// The unit quaternion `[qx, qy, qz, qw]` of `Rz(rz) Ry(ry) Rx(rx)`
/// (`qz ⊗ qy ⊗ qx`), the order Pinocchio's free-flyer `q` stores.
pub fn quaternion_zyx(rz: f64, ry: f64, rx: f64) -> [f64; 4] {
    let (sz, cz) = (0.5 * rz).sin_cos();
    let (sy, cy) = (0.5 * ry).sin_cos();
    let (sx, cx) = (0.5 * rx).sin_cos();
    [
        cz * cy * sx - sz * sy * cx,
        cz * sy * cx + sz * cy * sx,
        sz * cy * cx - cz * sy * sx,
        cz * cy * cx + sz * sy * sx,
    ]
}

/// `ω` in the base frame from the Z-Y-X Euler rates `[ṙz, ṙy, ṙx]`:
/// `ω_local = Rxᵀ Ryᵀ e_z ṙz + Rxᵀ e_y ṙy + e_x ṙx`.
pub fn local_angular_velocity(ry: f64, rx: f64, rates: [f64; 3]) -> [f64; 3] {
    let (sy, cy) = ry.sin_cos();
    let (sx, cx) = rx.sin_cos();
    let [dz, dy, dx] = rates;
    [dx - sy * dz, cx * dy + sx * cy * dz, cx * cy * dz - sx * dy]
}

pub(crate) fn transpose_times(r: &[[f64; 3]; 3], p: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| (0..3).map(|i| r[i][j] * p[i]).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    }

    /// The rotation of a unit quaternion `[x, y, z, w]` (textbook formula).
    fn quat_matrix(q: [f64; 4]) -> [[f64; 3]; 3] {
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

    #[test]
    fn local_angular_velocity_is_the_rotation_rate() {
        // Rᵀ Ṙ = [ω_local]×, Ṙ by central differences along the Euler rates
        let h = 1e-6;
        for [rz, ry, rx] in ANGLES {
            let rates = [0.7, -1.3, 0.4];
            let at = |t: f64| rotation_zyx(rz + t * rates[0], ry + t * rates[1], rx + t * rates[2]);
            let (p, m) = (at(h), at(-h));
            let rd: [[f64; 3]; 3] =
                std::array::from_fn(|i| std::array::from_fn(|j| (p[i][j] - m[i][j]) / (2.0 * h)));
            let r = rotation_zyx(rz, ry, rx);
            let rt: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
            let w = mat_mul(&rt, &rd);
            let want = [w[2][1], w[0][2], w[1][0]];
            let got = local_angular_velocity(ry, rx, rates);
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-8, "{k}: {got:?} vs {want:?}");
            }
        }
    }
}
