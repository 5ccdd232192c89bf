//! The free-flyer part of [`super::Integrator::SymplecticSe3`]: Crocoddyl's
//! (Pinocchio's) Lie-group symplectic Euler step written in our Z-Y-X
//! Euler coordinates, once, over a [`Real`] scalar, so that the value
//! (`f64`), its first derivatives ([`crate::math::Dual`]) and its second
//! derivatives ([`crate::math::Jet`]) come from the same operations (the
//! values bit for bit).
//!
//! The step is `Ψ(θ, ν⁺)` after `ν⁺ = N(θ, ṗ, θ̇, p̈, θ̈)`:
//!
//! * [`nu_plus`]: the local twist `ν = [Rᵀ ṗ; E(θ) θ̇]`, its time derivative
//!   `a = [Rᵀ p̈ − ω × Rᵀ ṗ; E θ̈ + Ė θ̇]`, and `ν⁺ = ν + h a`;
//! * [`psi`]: `M⁺ = M exp6(h ν⁺)`, i.e. `R⁺ = R exp3(h ω⁺)`, `p⁺ = p + R
//!   V(h ω⁺) h v⁺`, then the Z-Y-X angles of `R⁺` on the branch nearest the
//!   current angles, `ṗ⁺ = R⁺ v⁺`, `θ̇⁺ = E(θ⁺)⁻¹ ω⁺`.
//!
//! `R` and `E(θ)` (Z-Y-X rates to the base-frame angular velocity) are
//! [`crate::math::zyx`]'s.

use crate::math::zyx::Zyx;
use crate::math::{M3, Real, V3, cross, dot, mat_tr_vec, mat_vec};
use std::f64::consts::PI;

/// `|cos(pitch⁺)|` below which the step refuses (the Z-Y-X rates of
/// `ω⁺` need `1 / cos(pitch⁺)`).
pub const EULER_SINGULAR_COS: f64 = 1e-6;

/// `ν⁺ = [v⁺; ω⁺]` of the base from `y = [θ; ṗ; θ̇; p̈; θ̈]` (`θ = (rz, ry,
/// rx)`, world `ṗ`, `p̈`).
pub(crate) fn nu_plus<S: Real>(h: f64, y: &[S; 15]) -> [S; 6] {
    let th = [y[0], y[1], y[2]];
    let pd = [y[3], y[4], y[5]];
    let [dz, dy, dx] = [y[6], y[7], y[8]];
    let pdd = [y[9], y[10], y[11]];
    let [az, ay, ax] = [y[12], y[13], y[14]];
    let angles = Zyx::new(th);
    let r = angles.rotation();
    let Zyx { sy, cy, sx, cx, .. } = angles;
    // ω = E θ̇, ω̇ = E θ̈ + Ė θ̇
    let w = angles.body_rate([dz, dy, dx]);
    let ea = angles.body_rate([az, ay, ax]);
    let edot = [
        (cy * dz * dy).scale(-1.0),
        w[2] * dx - sy * sx * dz * dy,
        (sy * cx * dz * dy + w[1] * dx).scale(-1.0),
    ];
    let v = mat_tr_vec(&r, &pd);
    let rp = mat_tr_vec(&r, &pdd);
    let wxv = cross(&w, &v);
    let mut out = [S::c(0.0); 6];
    for i in 0..3 {
        out[i] = v[i] + (rp[i] - wxv[i]).scale(h);
        out[3 + i] = w[i] + (ea[i] + edot[i]).scale(h);
    }
    out
}

/// `Σ c_k s^k` with its first and second derivatives in `s`.
fn series(c: &[f64], s: f64) -> (f64, f64, f64) {
    let (mut f, mut d1, mut d2) = (0.0, 0.0, 0.0);
    for (k, &ck) in c.iter().enumerate().rev() {
        let k = k as f64;
        f = f * s + ck;
        if k >= 1.0 {
            d1 = d1 * s + k * ck;
        }
        if k >= 2.0 {
            d2 = d2 * s + k * (k - 1.0) * ck;
        }
    }
    (f, d1, d2)
}

/// `(f, f_t, f_tt)` in `t = √s` to `(f, f_s, f_ss)`.
fn in_s(t: f64, (f, ft, ftt): (f64, f64, f64)) -> (f64, f64, f64) {
    (f, ft / (2.0 * t), (ftt - ft / t) / (4.0 * t * t))
}

/// `[(sin t)/t, (1 − cos t)/t², (t − sin t)/t³]` as functions of `s = t²`,
/// each with its first and second derivatives in `s` (series below 1).
pub(crate) fn exp_coefficients(s: f64) -> [(f64, f64, f64); 3] {
    if s < 1.0 {
        // (−1)^k / (2k + 1 + m)!, m = 0, 1, 2, k = 0..9
        let mut c = [[0.0; 10]; 3];
        for (m, cm) in c.iter_mut().enumerate() {
            let mut fact = 1.0;
            for i in 1..=(m + 1) {
                fact *= i as f64;
            }
            // fact = (m + 1)!; term k has (2k + m + 1)!
            for (k, ck) in cm.iter_mut().enumerate() {
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                *ck = sign / fact;
                let n = 2 * k + m + 1;
                fact *= ((n + 1) * (n + 2)) as f64;
            }
        }
        return [series(&c[0], s), series(&c[1], s), series(&c[2], s)];
    }
    let t = s.sqrt();
    let (st, ct) = t.sin_cos();
    let (t2, t3) = (t * t, t * t * t);
    let t4 = t2 * t2;
    let t5 = t4 * t;
    let a = (
        st / t,
        ct / t - st / t2,
        -st / t - 2.0 * ct / t2 + 2.0 * st / t3,
    );
    let b = (
        (1.0 - ct) / t2,
        st / t2 - 2.0 * (1.0 - ct) / t3,
        ct / t2 - 4.0 * st / t3 + 6.0 * (1.0 - ct) / t4,
    );
    let c = (
        (t - st) / t3,
        -2.0 / t3 - ct / t3 + 3.0 * st / t4,
        6.0 / t4 + st / t3 + 6.0 * ct / t4 - 12.0 * st / t5,
    );
    [in_s(t, a), in_s(t, b), in_s(t, c)]
}

/// The next base coordinates `[Δp; θ⁺; ṗ⁺; θ̇⁺]` (`p⁺ = p + Δp`) from `y =
/// [θ; v⁺; ω⁺]`; `Err(cos(pitch⁺))` at the Euler singularity.
pub(crate) fn psi<S: Real>(h: f64, y: &[S; 9]) -> Result<[S; 12], f64> {
    let th = [y[0], y[1], y[2]];
    let vp = [y[3], y[4], y[5]];
    let wp = [y[6], y[7], y[8]];
    let r = Zyx::new(th).rotation();
    let phi = [wp[0].scale(h), wp[1].scale(h), wp[2].scale(h)];
    let s = dot(&phi, &phi);
    let [ca, cb, cc] = exp_coefficients(s.val());
    let (a, b, c) = (s.map(ca), s.map(cb), s.map(cc));
    // exp3(φ) = I + A [φ]× + B (φφᵀ − s I)
    let diag = S::c(1.0) - b * s;
    let mut re = [[S::c(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            re[i][j] = b * phi[i] * phi[j];
        }
        re[i][i] = re[i][i] + diag;
    }
    let (ap0, ap1, ap2) = (a * phi[0], a * phi[1], a * phi[2]);
    re[0][1] = re[0][1] - ap2;
    re[0][2] = re[0][2] + ap1;
    re[1][0] = re[1][0] + ap2;
    re[1][2] = re[1][2] - ap0;
    re[2][0] = re[2][0] - ap1;
    re[2][1] = re[2][1] + ap0;
    // t = V(φ) h v⁺ = u + B φ × u + C φ × (φ × u)
    let u = [vp[0].scale(h), vp[1].scale(h), vp[2].scale(h)];
    let pu = cross(&phi, &u);
    let ppu = cross(&phi, &pu);
    let t: V3<S> = std::array::from_fn(|i| u[i] + b * pu[i] + c * ppu[i]);
    let dp = mat_vec(&r, &t);
    let rn: M3<S> = std::array::from_fn(|i| {
        std::array::from_fn(|j| r[i][0] * re[0][j] + r[i][1] * re[1][j] + r[i][2] * re[2][j])
    });
    let cy = (rn[2][1] * rn[2][1] + rn[2][2] * rn[2][2]).sqrt();
    if cy.val() < EULER_SINGULAR_COS {
        return Err(cy.val());
    }
    let (sign, off) = branch(&rn, [th[0].val(), th[1].val(), th[2].val()]);
    let m = |x: S| x.scale(sign);
    let yaw = S::atan2(m(rn[1][0]), m(rn[0][0]), off[0]);
    let pitch = S::atan2(rn[2][0].scale(-1.0), m(cy), off[1]);
    let roll = S::atan2(m(rn[2][1]), m(rn[2][2]), off[2]);
    let [dz, dy, dx] = Zyx::tilt(pitch, roll).euler_rates(wp);
    let pd = mat_vec(&rn, &vp);
    Ok([
        dp[0], dp[1], dp[2], yaw, pitch, roll, pd[0], pd[1], pd[2], dz, dy, dx,
    ])
}

/// The Z-Y-X branch of `r` nearest `cur`: the sign of `cos(pitch)` and the
/// multiples of 2π added to each angle.
fn branch<S: Real>(r: &M3<S>, cur: [f64; 3]) -> (f64, [f64; 3]) {
    let v = |i: usize, j: usize| r[i][j].val();
    let cy = (v(2, 1) * v(2, 1) + v(2, 2) * v(2, 2)).sqrt();
    let mut best = (f64::INFINITY, 1.0, [0.0; 3]);
    for sign in [1.0, -1.0] {
        let raw = [
            (sign * v(1, 0)).atan2(sign * v(0, 0)),
            (-v(2, 0)).atan2(sign * cy),
            (sign * v(2, 1)).atan2(sign * v(2, 2)),
        ];
        let off: [f64; 3] =
            std::array::from_fn(|i| 2.0 * PI * ((cur[i] - raw[i]) / (2.0 * PI)).round());
        let d: f64 = (0..3).map(|i| (raw[i] + off[i] - cur[i]).powi(2)).sum();
        if d < best.0 {
            best = (d, sign, off);
        }
    }
    (best.1, best.2)
}

/// The base's next `[q⁺; v⁺]` (12 entries: `p⁺, θ⁺, ṗ⁺, θ̇⁺`) from its `q`,
/// `v`, `q̈` (6 each); `Err(cos(pitch⁺))` at the Euler singularity.
pub(crate) fn base_step(h: f64, q: &[f64], v: &[f64], qdd: &[f64]) -> Result<[f64; 12], f64> {
    let y: [f64; 15] = std::array::from_fn(|i| match i {
        0..3 => q[3 + i],
        3..9 => v[i - 3],
        _ => qdd[i - 9],
    });
    let nu = nu_plus(h, &y);
    let z: [f64; 9] = std::array::from_fn(|i| if i < 3 { q[3 + i] } else { nu[i - 3] });
    let mut o = psi(h, &z)?;
    for i in 0..3 {
        o[i] += q[i];
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_coefficients_match_finite_differences_on_both_sides_of_the_switch() {
        for s in [0.3, 0.999, 1.0, 2.5, 7.0] {
            let e = 1e-5;
            let (f, fp, fm) = (
                exp_coefficients(s),
                exp_coefficients(s + e),
                exp_coefficients(s - e),
            );
            let t = f64::sqrt(s);
            let exact = [t.sin() / t, (1.0 - t.cos()) / s, (t - t.sin()) / (s * t)];
            for k in 0..3 {
                assert!((f[k].0 - exact[k]).abs() < 1e-14, "value {k} at {s}");
                let d1 = (fp[k].0 - fm[k].0) / (2.0 * e);
                let d2 = (fp[k].1 - fm[k].1) / (2.0 * e);
                assert!((f[k].1 - d1).abs() < 1e-8, "d1 {k} at {s}");
                assert!((f[k].2 - d2).abs() < 1e-8, "d2 {k} at {s}");
            }
        }
    }

    /// The jet work of one SE(3) node's curvature (`lie_curvature`): Ψ's
    /// and N's Hessians by `Jet9`, the θ–q̈ block by six `Dual<3>` passes.
    /// `cargo test -p rbdgen-ddp --release -- --ignored se3_curvature_jets_timing --nocapture`
    #[test]
    #[ignore = "timing; run in --release"]
    fn se3_curvature_jets_timing() {
        use crate::math::jet::{Dual, Jet9};
        use std::hint::black_box;
        let h = 0.02;
        let y: [f64; 15] = std::array::from_fn(|i| 0.3 * (1.7 * i as f64 + 0.4).sin());
        let nu = nu_plus(h, &y);
        let z: [f64; 9] = std::array::from_fn(|i| if i < 3 { y[i] } else { nu[i - 3] });
        let node = |y: &[f64; 15], z: &[f64; 9]| {
            let o = psi(h, &std::array::from_fn(|i| Jet9::var(z[i], i))).unwrap();
            let y9: [Jet9; 15] = std::array::from_fn(|i| {
                if i < 9 {
                    Jet9::var(y[i], i)
                } else {
                    Jet9::c(y[i])
                }
            });
            let n9 = nu_plus(h, &y9);
            let mut acc = o[4].hess(1, 2) + n9[2].hess(0, 8);
            for j in 0..6 {
                let yj: [Dual<3>; 15] = std::array::from_fn(|i| match i {
                    0..3 => Dual::var(y[i], i),
                    _ => Dual::c(if i == 9 + j { 1.0 } else { 0.0 }),
                });
                acc += nu_plus(h, &yj)[j].g[1];
            }
            acc
        };
        let reps = 20_000;
        let mut times = Vec::new();
        for _ in 0..7 {
            let t = std::time::Instant::now();
            let mut acc = 0.0;
            for _ in 0..reps {
                acc += node(black_box(&y), black_box(&z));
            }
            black_box(acc);
            times.push(t.elapsed().as_secs_f64() / reps as f64 * 1e6);
        }
        times.sort_by(f64::total_cmp);
        println!(
            "SE(3) curvature jets per node: median {:.3} µs, min {:.3} µs",
            times[3], times[0]
        );
    }

    #[test]
    fn branch_is_nearest_to_the_current_angles() {
        // pitch beyond π/2: the second branch; yaw near 2π: unwrapped
        let cur = [2.0 * PI - 0.1, 2.0, 0.4];
        let r = Zyx::new(cur).rotation();
        let (sign, off) = branch(&r, cur);
        assert_eq!(sign, -1.0);
        let z = [r[1][0] * sign, r[0][0] * sign];
        let yaw = z[0].atan2(z[1]) + off[0];
        assert!((yaw - cur[0]).abs() < 1e-12);
    }
}
