//! Tests of the node costs: task terms on a toy kinematics with exact
//! (jet) derivatives, the free-flyer state regularization against
//! Pinocchio's `log6` and finite differences, state bounds, typed errors.

use super::state::beta;
use super::*;
use crate::math::jet::{Jet, Real};
use nalgebra::{DMatrix, DVector};

const NV: usize = 2;

/// A jet with its Hessian over `x = [q; v]`.
type J4 = Jet<4, 10>;

/// A toy robot with `nv = 2`, one frame and a CoM, as jets over `x = [q;
/// v]`: `p(q)`, `ṗ = J(q) v`, `c(q)`.
fn toy(x: &[f64]) -> ([J4; 3], [J4; 3], [J4; 3]) {
    let j = |i: usize| J4::var(x[i], i);
    let (q0, q1, v0, v1) = (j(0), j(1), j(2), j(3));
    let p = [q0.sin() + q1 * q1, q0.cos() * q1, q0 * q1];
    // ṗ_i = Σ_a ∂p_i/∂q_a v_a, written out
    let pd = [
        q0.cos() * v0 + (q1 * v1).scale(2.0),
        (q0.sin() * q1 * v0).scale(-1.0) + q0.cos() * v1,
        q1 * v0 + q0 * v1,
    ];
    let c = [q0.scale(0.5) + q1.sin(), q1 * q1, q0.cos() * q1.cos()];
    (p, pd, c)
}

fn kinematics(x: &[f64]) -> NodeKinematics {
    let (p, pd, c) = toy(x);
    let mut k = NodeKinematics::new(1, NV);
    for i in 0..3 {
        k.pos[i] = p[i].v;
        k.vel[i] = pd[i].v;
        k.com[i] = c[i].v;
        for a in 0..NV {
            k.pos_dq[(i, a)] = p[i].g[a];
            k.vel_dq[(i, a)] = pd[i].g[a];
            k.com_dq[(i, a)] = c[i].g[a];
            // ṗ's v-Jacobian is J
            assert!((pd[i].g[NV + a] - p[i].g[a]).abs() < 1e-14);
        }
    }
    k
}

/// Gradient and Hessian of `term` at `x` as the solver forms them: the
/// terms' own part plus the contracted curvature (here from the toy's
/// exact second derivatives) when `second_order`.
fn derivatives(
    term: &dyn Cost,
    x: &[f64],
    knot: usize,
    second: bool,
) -> (DVector<f64>, DMatrix<f64>) {
    let n = x.len();
    let kin = kinematics_or_empty(x);
    let mut d = CostDerivatives::with_frames(n, 0, 0, kin.frames());
    d.second_order = second;
    term.add_derivatives(&node(x, &kin, knot), &mut d);
    let (lx, mut lxx, curv) = (d.lx, d.lxx, d.curvature);
    if second && x.len() == 2 * NV {
        let (p, pd, c) = toy(x);
        for i in 0..3 {
            for a in 0..n {
                for b in 0..n {
                    lxx[(a, b)] += curv.pos[i] * p[i].hess(a, b)
                        + curv.vel[i] * pd[i].hess(a, b)
                        + curv.com[i] * c[i].hess(a, b);
                }
            }
        }
    }
    (lx, lxx)
}

/// Central differences of the value against the gradient, and of the
/// gradient against the (full second-order) Hessian.
fn check_fd(term: &dyn Cost, x: &[f64], knot: usize) {
    let h = 1e-6;
    let n = x.len();
    let value = |x: &[f64]| term.value(&node(x, &kinematics_or_empty(x), knot));
    let (g, hess) = derivatives(term, x, knot, true);
    let mut xp = x.to_vec();
    for j in 0..n {
        xp[j] = x[j] + h;
        let (gp, _) = derivatives(term, &xp, knot, true);
        let fp = value(&xp);
        xp[j] = x[j] - h;
        let (gm, _) = derivatives(term, &xp, knot, true);
        let fm = value(&xp);
        xp[j] = x[j];
        let fd = (fp - fm) / (2.0 * h);
        assert!(
            (fd - g[j]).abs() <= 1e-6 * (1.0 + fd.abs()),
            "gradient {j}: fd {fd} vs {}",
            g[j]
        );
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            let want = hess[(i, j)];
            assert!(
                (fd - want).abs() <= 1e-5 * (1.0 + fd.abs()),
                "hessian ({i}, {j}): fd {fd} vs {want}"
            );
        }
    }
}

fn kinematics_or_empty(x: &[f64]) -> NodeKinematics {
    if x.len() == 2 * NV {
        kinematics(x)
    } else {
        NodeKinematics::new(0, x.len() / 2)
    }
}

/// A state-only node's data at `x`.
fn node<'a>(x: &'a [f64], kin: &'a NodeKinematics, knot: usize) -> NodeData<'a> {
    NodeData {
        x,
        u: &[],
        lambda: &[],
        kin,
        knot,
    }
}

/// A running node of `nx` states, `frames` frames, `knots` knots.
fn dims(nx: usize, frames: usize, knots: usize) -> NodeDims<'static> {
    NodeDims {
        knots,
        ..NodeDims::state(Where::Running, nx, frames)
    }
}

#[test]
fn task_terms_have_exact_derivatives_and_curvature() {
    let x = [0.4, -0.7, 1.3, -0.5];
    let path = Target::PerKnot(vec![[0.1, 0.2, 0.3], [0.5, -0.4, 0.9], [1.0, 1.0, 1.0]]);
    for quantity in [
        TaskQuantity::Translation(0),
        TaskQuantity::Velocity(0),
        TaskQuantity::CoM,
    ] {
        let mut t = TaskTerm::new(quantity, path.clone(), 3.0).term();
        t.activation.0[1] = 0.5;
        check_fd(&t, &x, 1);
        // through a barrier active on two entries
        let b = TaskTerm {
            quantity,
            reference: Target::Fixed([0.0; 3]),
            activation: QuadraticBarrier::new(&[-0.1, 5.0, -9.0], &[0.1, 6.0, 9.0], &[2.0; 3])
                .unwrap(),
        }
        .term();
        check_fd(&b, &x, 0);
    }
}

#[test]
fn gauss_newton_drops_only_the_curvature() {
    let x = [0.4, -0.7, 1.3, -0.5];
    let t = TaskTerm::new(
        TaskQuantity::Velocity(0),
        Target::Fixed([0.3, 0.1, -0.2]),
        2.0,
    )
    .term();
    let (g1, h1) = derivatives(&t, &x, 0, true);
    let (g0, h0) = derivatives(&t, &x, 0, false);
    assert_eq!(g0, g1);
    // J_xᵀ A'' J_x with J_x the toy's Jacobian
    let (_, pd, _) = toy(&x);
    let mut gn = DMatrix::zeros(4, 4);
    for s in &pd {
        for a in 0..4 {
            for b in 0..4 {
                gn[(a, b)] += 2.0 * s.g[a] * s.g[b];
            }
        }
    }
    assert!((&h0 - &gn).amax() < 1e-12);
    assert!(
        (&h1 - &h0).amax() > 1e-3,
        "the curvature is not negligible here"
    );
}

#[test]
fn per_knot_references_are_read_at_their_knot() {
    let x = [0.4, -0.7, 1.3, -0.5];
    let kin = kinematics(&x);
    let refs: Vec<[f64; 3]> = (0..3)
        .map(|k| [kin.pos[0] + k as f64, kin.pos[1], kin.pos[2]])
        .collect();
    let t = TaskTerm::new(TaskQuantity::Translation(0), Target::PerKnot(refs), 2.0).term();
    for knot in 0..3 {
        let v = t.value(&node(&x, &kin, knot));
        assert!((v - (knot * knot) as f64).abs() < 1e-12, "knot {knot}: {v}");
    }
    assert!(t.check(&dims(4, 1, 3)).is_ok());
    let e = t.check(&dims(4, 1, 4)).unwrap_err();
    assert!(
        matches!(
            e,
            CostError::WrongLength {
                got: 3,
                want: 4,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn bad_task_terms_get_typed_errors() {
    let t = TaskTerm::new(TaskQuantity::Translation(4), Target::Fixed([0.0; 3]), 1.0).term();
    let e = t.check(&dims(36, 4, 1)).unwrap_err();
    assert!(
        matches!(
            e,
            CostError::UnknownFrame {
                frame: 4,
                frames: 4,
                ..
            }
        ),
        "{e}"
    );
    let t = TaskTerm::new(TaskQuantity::CoM, Target::Fixed([0.0, f64::NAN, 0.0]), 1.0).term();
    let e = t.check(&dims(36, 0, 1)).unwrap_err();
    assert!(matches!(e, CostError::BadEntry { index: 1, .. }), "{e}");
    let mut t = TaskTerm::new(TaskQuantity::CoM, Target::Fixed([0.0; 3]), 1.0).term();
    t.activation.0 = DVector::from_element(2, 1.0);
    assert!(matches!(
        t.check(&dims(36, 0, 1)).unwrap_err(),
        CostError::WrongLength {
            got: 2,
            want: 3,
            ..
        }
    ));
    t.activation.0 = DVector::from_vec(vec![1.0, -1.0, 1.0]);
    assert!(matches!(
        t.check(&dims(36, 0, 1)).unwrap_err(),
        CostError::BadEntry { index: 1, .. }
    ));
}

/// rbdgen state of a free-flyer with two joints (and its reference) whose
/// Crocoddyl residual Pinocchio 4.0 computes as `log6(M_ref⁻¹ M)` =
/// POSE and local-twist difference TWIST (`pin.rpy.rpyToMatrix`,
/// `pin.log6`).
const Q: [f64; 8] = [0.3, -0.2, 0.5, 0.7, -0.4, 0.9, 0.1, -0.3];
const QD: [f64; 8] = [0.5, -1.0, 0.3, 0.8, -0.6, 1.1, 0.2, 0.4];
const QR: [f64; 8] = [0.1, 0.2, 0.45, 0.2, 0.1, -0.3, 0.0, 0.0];
const QDR: [f64; 8] = [0.1, 0.0, -0.2, 0.3, 0.2, -0.1, 0.0, 0.0];
const POSE: [f64; 6] = [
    -0.03853634,
    -0.44026748,
    0.20129718,
    1.22327298,
    -0.34196601,
    0.66453551,
];
const TWIST: [f64; 6] = [
    -0.24178884,
    -0.41629081,
    1.27320884,
    1.5414847,
    0.10137336,
    0.58375552,
];

#[test]
fn free_flyer_regularization_is_crocoddyls_residual() {
    let x: Vec<f64> = Q.iter().chain(&QD).copied().collect();
    let xr: Vec<f64> = QR.iter().chain(&QDR).copied().collect();
    let kin = NodeKinematics::new(0, 8);
    for e in 0..16 {
        // one entry weighted at a time: ½ r_e²
        let mut w = vec![0.0; 16];
        w[e] = 2.0;
        let t = FreeFlyerStateReg::new(&xr, &w).term();
        let want = match e {
            0..6 => POSE[e],
            8..14 => TWIST[e - 8],
            _ => x[e] - xr[e],
        };
        let got = t.value(&node(&x, &kin, 0));
        assert!(
            (got - want * want).abs() < 1e-7,
            "entry {e}: {got} vs {}",
            want * want
        );
        // Gauss–Newton (gradient-only jets): the same gradient 2 r ∇r and
        // the Hessian 2 ∇r ∇rᵀ = g gᵀ / (2 r²)
        let (g1, h1) = derivatives(&t, &x, 0, true);
        let (g0, h0) = derivatives(&t, &x, 0, false);
        assert!((&g1 - &g0).amax() < 1e-12, "entry {e}: gradients differ");
        assert!(got > 1e-4, "entry {e}: residual too small to test");
        let gn = &g0 * g0.transpose() / (2.0 * got);
        assert!((&h0 - &gn).amax() < 1e-9 * (1.0 + gn.amax()), "entry {e}");
        if e < 14 && !(6..8).contains(&e) {
            assert!((&h1 - &h0).amax() > 1e-6, "entry {e}: no curvature");
        }
    }
    let w: Vec<f64> = (0..16).map(|i| 1.0 + i as f64).collect();
    let t = FreeFlyerStateReg::new(&xr, &w).term();
    check_fd(&t, &x, 0);
    // near the reference, where log₃ switches to its series
    let near: Vec<f64> = xr
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-4 * (i as f64 - 7.0))
        .collect();
    check_fd(&t, &near, 0);
    assert!(t.check(&dims(16, 0, 1)).is_ok());
    assert!(matches!(
        t.check(&dims(18, 0, 1)).unwrap_err(),
        CostError::WrongLength { .. }
    ));
}

#[test]
fn beta_is_smooth_across_its_series_switch() {
    for s in [0.3, 0.99, 1.01, 2.5] {
        let h = 1e-6;
        let (f, d1, d2) = beta(s);
        let (fp, d1p, _) = beta(s + h);
        let (fm, d1m, _) = beta(s - h);
        assert!(((fp - fm) / (2.0 * h) - d1).abs() < 1e-8, "β' at {s}");
        assert!(((d1p - d1m) / (2.0 * h) - d2).abs() < 1e-7, "β'' at {s}");
        let t = s.sqrt();
        let exact = (1.0 - 0.5 * t / (0.5 * t).tan()) / s;
        assert!((f - exact).abs() < 1e-12, "β at {s}: {f} vs {exact}");
    }
    let (a, b) = (beta(1.0 - 1e-12), beta(1.0));
    assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-9 && (a.2 - b.2).abs() < 1e-6);
}

#[test]
fn state_bounds_are_the_urdf_limits() {
    let inf = f64::INFINITY;
    let b = StateBounds::from_limits(&[(-inf, inf), (-1.0, 0.5)], &[inf, 2.0], 10.0).unwrap();
    let x = [100.0, 0.7, -50.0, -2.5];
    // ½ 10 (0.2² + 0.5²)
    let want = 5.0 * (0.04 + 0.25);
    let kin = NodeKinematics::new(0, 2);
    let b = b.term();
    assert!((b.value(&node(&x, &kin, 0)) - want).abs() < 1e-12);
    check_fd(&b, &x, 0);
    assert!(b.violation(&node(&x, &kin, 0)) > 0.49);
    let e = StateBounds::from_limits(&[(1.0, -1.0)], &[1.0], 1.0).unwrap_err();
    assert!(matches!(e, CostError::BadBounds { index: 0, .. }), "{e}");
}

#[test]
fn fast_paths_equal_the_dense_path_on_task_and_free_flyer_residuals() {
    use super::tests::{dense, same};
    let full = |t: &dyn Cost, x: &[f64], second: bool| {
        let kin = kinematics_or_empty(x);
        let mut d = CostDerivatives::with_frames(x.len(), 0, 0, kin.frames());
        d.second_order = second;
        t.add_derivatives(&node(x, &kin, 0), &mut d);
        d
    };
    let x = [0.4, -0.7, 1.3, -0.5];
    for quantity in [
        TaskQuantity::Translation(0),
        TaskQuantity::Velocity(0),
        TaskQuantity::CoM,
    ] {
        let t = TaskTerm::new(quantity, Target::Fixed([0.1, 0.2, 0.3]), 3.0).term();
        let d = full(&t, &x, true);
        assert!(!d.curvature.is_zero());
        same(&d, &full(&dense(t), &x, true), "task term");
    }
    let x: Vec<f64> = Q.iter().chain(&QD).copied().collect();
    let xr: Vec<f64> = QR.iter().chain(&QDR).copied().collect();
    let w: Vec<f64> = (0..16).map(|i| 1.0 + i as f64).collect();
    let t = FreeFlyerStateReg::new(&xr, &w).term();
    for second in [true, false] {
        same(
            &full(&t, &x, second),
            &full(&dense(t.clone()), &x, second),
            "free flyer",
        );
    }
}

/// The free-flyer regularization's derivatives (full second order and
/// Gauss–Newton) per node.
/// `cargo test -p rbdgen-ddp --release -- --ignored free_flyer_timing --nocapture`
#[test]
#[ignore = "timing; run in --release"]
fn free_flyer_timing() {
    use std::hint::black_box;
    let x: Vec<f64> = Q.iter().chain(&QD).copied().collect();
    let xr: Vec<f64> = QR.iter().chain(&QDR).copied().collect();
    let w: Vec<f64> = (0..16).map(|i| 1.0 + i as f64).collect();
    let t = FreeFlyerStateReg::new(&xr, &w).term();
    let kin = kinematics_or_empty(&x);
    for second in [true, false] {
        let mut d = CostDerivatives::with_frames(16, 0, 0, kin.frames());
        d.second_order = second;
        let reps = 20_000;
        let mut times = Vec::new();
        for _ in 0..7 {
            let start = std::time::Instant::now();
            for _ in 0..reps {
                t.add_derivatives(&node(black_box(&x), &kin, 0), &mut d);
            }
            black_box(&d);
            times.push(start.elapsed().as_secs_f64() / reps as f64 * 1e6);
        }
        times.sort_by(f64::total_cmp);
        println!(
            "free-flyer derivatives (second order {second}): median {:.3} µs, min {:.3} µs",
            times[3], times[0]
        );
    }
}
