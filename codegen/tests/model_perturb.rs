//! `Model::with_link_mass_scaled`, `with_masses_scaled`, `with_link_com_shifted`:
//! the dynamics change exactly as the changed inertial parameters say
//! (total mass from `H`, gravity torques from `bias`), and bad requests are
//! typed errors.

use rbdgen_codegen::{GenericRobot, Model, PerturbError, load};
use rbdgen_runtime::{GRAVITY, Robot, RootKind};

fn planar() -> Model {
    load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/planar_quadruped.urdf"
    ))
    .unwrap()
}

/// `H` and the gravity torque `C(q, 0)` at a bent pose.
fn h_and_gravity(model: Model) -> (nalgebra::DMatrix<f64>, Vec<f64>) {
    let mut r = GenericRobot::new(model);
    let n = r.nv();
    let q: Vec<f64> = (0..n).map(|i| 0.1 + 0.2 * i as f64).collect();
    let mut h = nalgebra::DMatrix::zeros(n, n);
    r.mass_matrix(&q, h.as_view_mut());
    let mut g = vec![0.0; n];
    r.bias(&q, &vec![0.0; n], &mut g);
    (h, g)
}

// Tolerances: every identity below is exact in real arithmetic and the
// numbers are O(10), so 1e-12 is a few hundred ulps of rounding.
const TOL: f64 = 1e-12;

#[test]
fn scaling_one_link_changes_total_mass_and_weight_by_its_mass() {
    let m0 = planar();
    assert_eq!(m0.root, RootKind::Planar);
    let body_mass = m0.link("body").unwrap().mass;
    let total0 = m0.total_mass();
    let m1 = m0.clone().with_link_mass_scaled("body", 1.1).unwrap();
    assert!((m1.total_mass() - (total0 + 0.1 * body_mass)).abs() < TOL);
    let (h0, g0) = h_and_gravity(m0);
    let (h1, g1) = h_and_gravity(m1);
    // planar root: H[root_x, root_x] is the total moving mass, and the
    // gravity force on root_z is its weight
    assert!((h1[(0, 0)] - h0[(0, 0)] - 0.1 * body_mass).abs() < TOL);
    assert!((g1[1] - g0[1] - 0.1 * body_mass * GRAVITY).abs() < TOL);
    // the trunk carries no joint below it: the legs' own rows do not change
    for i in 3..h0.nrows() {
        for j in 3..h0.ncols() {
            assert!((h1[(i, j)] - h0[(i, j)]).abs() < TOL, "H[{i},{j}] changed");
        }
    }
}

#[test]
fn scaling_every_mass_scales_h_and_gravity() {
    let m0 = planar();
    let total0 = m0.total_mass();
    let m1 = m0.clone().with_masses_scaled(1.25).unwrap();
    assert!((m1.total_mass() - 1.25 * total0).abs() < TOL);
    let (h0, g0) = h_and_gravity(m0);
    let (h1, g1) = h_and_gravity(m1);
    // no armature in this model: H and C(q, 0) are linear in the inertias
    assert!((h1 - h0 * 1.25).abs().max() < TOL);
    for (a, b) in g1.iter().zip(&g0) {
        assert!((a - 1.25 * b).abs() < TOL);
    }
}

#[test]
fn shifting_the_trunk_com_moves_its_gravity_torque() {
    let m0 = planar();
    let body_mass = m0.link("body").unwrap().mass;
    let dx = 0.02;
    let m1 = m0
        .clone()
        .with_link_com_shifted("body", [dx, 0.0, 0.0])
        .unwrap();
    assert_eq!(m1.total_mass(), m0.total_mass());
    let mut r0 = GenericRobot::new(m0);
    let mut r1 = GenericRobot::new(m1);
    let n = r0.nv();
    // at q = 0 (trunk level): the pitch gravity torque is -m g x_c summed,
    // so moving the trunk's CoM by dx along x changes it by -m_body g dx
    let (q, v) = (vec![0.0; n], vec![0.0; n]);
    let (mut g0, mut g1) = (vec![0.0; n], vec![0.0; n]);
    r0.bias(&q, &v, &mut g0);
    r1.bias(&q, &v, &mut g1);
    assert!((g1[2] - g0[2] + body_mass * GRAVITY * dx).abs() < TOL);
    assert!((g1[1] - g0[1]).abs() < TOL, "the weight does not change");
    // the rotational inertia about the CoM is kept: H's pitch entry moves by
    // m (|c'|² - |c|²) in the x-z plane, i.e. m ((cx + dx)² - cx²)
    let b = r0.model().link("body").unwrap().body.unwrap();
    let i0 = &r0.model().bodies[b].inertia;
    let cx = i0.h[0] / i0.m;
    let mut h0 = nalgebra::DMatrix::zeros(n, n);
    let mut h1 = nalgebra::DMatrix::zeros(n, n);
    r0.mass_matrix(&q, h0.as_view_mut());
    r1.mass_matrix(&q, h1.as_view_mut());
    let expect = body_mass * ((cx + dx).powi(2) - cx * cx);
    assert!((h1[(2, 2)] - h0[(2, 2)] - expect).abs() < TOL);
}

#[test]
fn bad_requests_are_typed_errors() {
    let m = planar();
    match m.clone().with_link_mass_scaled("bodi", 1.1) {
        Err(PerturbError::UnknownLink { did_you_mean, .. }) => {
            assert_eq!(did_you_mean.as_deref(), Some("body"))
        }
        other => panic!("{other:?}"),
    }
    for f in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            m.clone().with_masses_scaled(f),
            Err(PerturbError::BadValue { .. })
        ));
    }
    assert!(matches!(
        m.with_link_com_shifted("body", [f64::NAN, 0.0, 0.0]),
        Err(PerturbError::BadValue { .. })
    ));
}
