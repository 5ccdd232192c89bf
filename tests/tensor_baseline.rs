//! The tensor baseline (`ContactPartials::forward_hess_tensor`,
//! `impact_hess_tensor`): the structured route (one triangle, structural
//! zeros skipped, one multi-right-hand-side KKT solve) against the
//! unstructured oracle (`forward_hess_tensor_naive`: every entry, one solve
//! each) and against the paper's contracted way, on random states of the
//! planar quadruped and the Mini Cheetah (generated code) with every contact,
//! a subset and none; and with Baumgarte gains (random `kp`, `kd`,
//! references) on those and on the generic backend, where the tensor routes
//! must form the stabilized tensor (no allocation after the first use).
//!
//! Tolerances: the three routes are the same numbers by different orders of
//! floating-point operations on values of order 1-1e3; 1e-11 relative
//! (max-norm over a block) between the two tensor routes (same tensor, other
//! solve order), 1e-9 against the paper's way (other algebra). A wrong sign,
//! block, triangle or skipped non-zero fails by O(1).

mod common;

use common::Rng;
use common::alloc::allocations_in;
use nalgebra::DMatrix;
use rbdgen_codegen::{GenericRobot, load};
use rbdgen_runtime::{
    Baumgarte, Contact, ContactPartials, ContactSubset, ResidualDerivatives, Robot,
};

fn blocks(p: &ContactPartials) -> [DMatrix<f64>; 4] {
    [
        p.hess_qq.clone(),
        p.hess_qv.clone(),
        p.hess_vv.clone(),
        p.hess_qtau.clone(),
    ]
}

fn assert_close(what: &str, got: &[DMatrix<f64>], want: &[DMatrix<f64>], tol: f64) {
    let scale = want.iter().fold(1.0f64, |m, b| m.max(b.amax()));
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        let e = (g - w).amax() / scale;
        assert!(
            e <= tol,
            "{what}: block {k}: relative error {e:.3e} > {tol:.0e}"
        );
    }
}

/// A random state, its multipliers, and the tensor route's blocks.
struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    tau: Vec<f64>,
    gq: Vec<f64>,
    gl: Vec<f64>,
    tensor: [DMatrix<f64>; 4],
}

/// At a random state of `robot`: the contracted second order the paper's
/// way, through the naive tensor and through the structured tensor (its
/// outputs filled with NaN first: they must be overwritten), the tensor
/// equal to both.
fn three_routes<R: ResidualDerivatives>(
    robot: &mut R,
    p: &mut ContactPartials,
    rng: &mut Rng,
    what: &str,
) -> State {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let q = rng.vec(n, -0.6, 0.6);
    let v = rng.vec(n, -1.5, 1.5);
    let tau = rng.vec(n, -8.0, 8.0);
    let gq = rng.vec(n, -2.0, 2.0);
    let gl = rng.vec(r, -0.2, 0.2);
    p.forward(robot, &q, &v, &tau).expect("regular contact set");
    p.forward_hess(robot, &gq, &gl).unwrap();
    let paper = blocks(p);
    p.forward_hess_tensor_naive(robot, &gq, &gl).unwrap();
    let naive = blocks(p);
    p.hess_qq.fill(f64::NAN);
    p.hess_qv.fill(f64::NAN);
    p.hess_qtau.fill(f64::NAN);
    p.forward_hess_tensor(robot, &gq, &gl).unwrap();
    let tensor = blocks(p);
    assert_close(&format!("{what}: tensor vs naive"), &tensor, &naive, 1e-11);
    assert_close(&format!("{what}: tensor vs paper"), &tensor, &paper, 1e-9);
    State {
        q,
        v,
        tau,
        gq,
        gl,
        tensor,
    }
}

/// Every route at `states` random states of `robot`.
fn check<R: ResidualDerivatives>(robot: &mut R, name: &str, rng: &mut Rng, states: usize) {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let mut p = ContactPartials::for_robot(robot);
    for s in 0..states {
        let what = format!("{name} ({r} rows), state {s}");
        let State { q, v, gq, gl, .. } = three_routes(robot, &mut p, rng, &what);
        if r == 0 {
            continue;
        }
        // the impact map: the structured tensor vs the paper's way, and vs
        // the tensor assembled from unit contractions (the old route)
        p.impact(robot, &q, &v).expect("regular contact set");
        p.impact_hess(robot, &gq, &gl).unwrap();
        let paper = [p.impact_hess_qq.clone(), p.impact_hess_qv.clone()];
        let mut units = [DMatrix::zeros(n, n), DMatrix::zeros(n, n)];
        let mut e = vec![0.0; n + r];
        for c in 0..n + r {
            e.fill(0.0);
            e[c] = 1.0;
            p.impact_hess(robot, &e[..n], &e[n..]).unwrap();
            let g = if c < n { gq[c] } else { gl[c - n] };
            units[0] += &p.impact_hess_qq * g;
            units[1] += &p.impact_hess_qv * g;
        }
        p.impact_hess_qq.fill(f64::NAN);
        p.impact_hess_tensor(robot, &gq, &gl).unwrap();
        let tensor = [p.impact_hess_qq.clone(), p.impact_hess_qv.clone()];
        assert_close(
            &format!("{what}: impact tensor vs units"),
            &tensor,
            &units,
            1e-11,
        );
        assert_close(
            &format!("{what}: impact tensor vs paper"),
            &tensor,
            &paper,
            1e-9,
        );
    }
}

/// `robot` with every contact, with the first `k` and with none.
fn each_contact_set<R: ResidualDerivatives + Clone>(robot: R, name: &str, k: usize, rng: &mut Rng) {
    let all: Vec<Contact> = robot.contacts().to_vec();
    let mut full = robot.clone();
    check(&mut full, name, rng, 3);
    let mut some = ContactSubset::new(robot.clone(), &all[..k]).unwrap();
    check(&mut some, name, rng, 2);
    let mut none = ContactSubset::new(robot, &[]).unwrap();
    check(&mut none, name, rng, 1);
}

#[test]
fn planar_quadruped_tensor_routes_agree() {
    let mut rng = Rng(31);
    each_contact_set(
        rbdgen::robots::planar_quadruped::Generated::new(),
        "planar_quadruped",
        1,
        &mut rng,
    );
}

#[test]
fn mini_cheetah_tensor_routes_agree() {
    let mut rng = Rng(37);
    each_contact_set(
        rbdgen::robots::mini_cheetah::Generated::new(),
        "mini_cheetah",
        2,
        &mut rng,
    );
}

#[test]
fn wrong_gamma_lengths_are_typed_errors() {
    let mut robot = rbdgen::robots::planar_quadruped::Generated::new();
    let (n, r) = (robot.nv(), robot.contact_rows());
    let mut p = ContactPartials::for_robot(&robot);
    let (q, v, t) = (vec![0.1; n], vec![0.0; n], vec![0.0; n]);
    p.forward(&mut robot, &q, &v, &t).unwrap();
    let e = p
        .forward_hess_tensor(&mut robot, &vec![0.0; n + 1], &vec![0.0; r])
        .unwrap_err();
    assert_eq!((e.field, e.expected, e.got), ("qdd", n, n + 1));
    p.impact(&mut robot, &q, &v).unwrap();
    let e = p
        .impact_hess_tensor(&mut robot, &vec![0.0; n], &vec![0.0; r + 2])
        .unwrap_err();
    assert_eq!((e.field, e.expected, e.got), ("impulse", r, r + 2));
}

/// Random gains, one per active contact of `robot`.
fn gains(robot: &impl Robot, rng: &mut Rng) -> Vec<Baumgarte> {
    robot
        .contacts()
        .iter()
        .map(|_| {
            let r = rng.vec(3, -0.3, 0.3);
            Baumgarte {
                kp: rng.range(5.0, 100.0),
                kd: rng.range(1.0, 50.0),
                reference: [r[0], r[1], r[2]],
            }
        })
        .collect()
}

/// With random gains at `states` random states: the structured tensor vs
/// the oracle and vs the paper's way, the gains visibly change the second
/// order (so ignoring them fails), and no allocation after the first use.
fn check_gains<R: ResidualDerivatives>(robot: &mut R, name: &str, rng: &mut Rng, states: usize) {
    let r = robot.contact_rows();
    assert!(r > 0, "{name}: gains need contacts");
    let g = gains(robot, rng);
    let mut p = ContactPartials::for_robot(robot);
    p.set_baumgarte(robot, &g).unwrap();
    let mut plain = ContactPartials::for_robot(robot);
    for s in 0..states {
        let what = format!("{name} ({r} rows, gains), state {s}");
        let State {
            q,
            v,
            tau,
            gq,
            gl,
            tensor,
        } = three_routes(robot, &mut p, rng, &what);
        // the gains matter at second order: the plain constraint's
        // contraction differs by far more than the tolerance
        plain.forward(robot, &q, &v, &tau).unwrap();
        plain.forward_hess_tensor(robot, &gq, &gl).unwrap();
        let off = blocks(&plain)
            .iter()
            .zip(&tensor)
            .map(|(a, b)| (a - b).amax())
            .fold(0.0, f64::max);
        let scale = tensor.iter().fold(1.0f64, |m, b| m.max(b.amax()));
        assert!(off > 1e-4 * scale, "{what}: gains change nothing ({off:e})");
        let allocs = allocations_in(|| {
            p.forward(robot, &q, &v, &tau).unwrap();
            p.forward_hess_tensor(robot, &gq, &gl).unwrap();
            p.forward_hess_tensor_naive(robot, &gq, &gl).unwrap();
        });
        assert_eq!(allocs, 0, "{what}: allocations");
    }
}

#[test]
fn tensor_routes_with_baumgarte_gains_match_the_papers_way() {
    let mut rng = Rng(41);
    let mut planar = rbdgen::robots::planar_quadruped::Generated::new();
    check_gains(&mut planar, "planar_quadruped", &mut rng, 2);
    let cheetah = rbdgen::robots::mini_cheetah::Generated::new();
    let all: Vec<Contact> = cheetah.contacts().to_vec();
    let mut full = cheetah.clone();
    check_gains(&mut full, "mini_cheetah", &mut rng, 2);
    let mut some = ContactSubset::new(cheetah, &all[1..3]).unwrap();
    check_gains(&mut some, "mini_cheetah subset", &mut rng, 1);
}

#[test]
fn generic_tensor_routes_with_baumgarte_gains_match_the_papers_way() {
    let mut rng = Rng(43);
    for model in ["planar_quadruped", "mini_cheetah"] {
        let m = load(common::repo(format!("models/{model}.urdf"))).unwrap();
        let mut robot = GenericRobot::new(m);
        robot.prepare_derivatives();
        check_gains(&mut robot, &format!("generic {model}"), &mut rng, 1);
    }
}
