//! `rbdgen_ddp::check` catches a wrong derivative: on the planar quadruped
//! (generic backend), a stance-and-flight problem whose state term is a
//! user activation passes the second-order check with its true Hessian and
//! fails it with a Hessian off by a factor (the slope, from the exact
//! gradient, still matches); a wrong gradient fails the slope.

use nalgebra::DVector;
use rbdgen_ddp::{
    Activation, CostError, CostTerm, DdpOptions, DdpSolver, GaitBuilder, HessianKind, Phase,
    Quadratic, SecondOrder, Select, Selector, Target, check,
};

/// `½ Σ w_i r_i²` whose Hessian is `hess_factor · diag(w)` and gradient
/// `grad_factor · w ∘ r` (exact at 1 and 1).
#[derive(Debug)]
struct Square {
    w: Vec<f64>,
    hess_factor: f64,
    grad_factor: f64,
}

impl Activation for Square {
    fn check(&self, term: &'static str, per: &'static str, n: usize) -> Result<(), CostError> {
        if self.w.len() == n {
            return Ok(());
        }
        Err(CostError::WrongLength {
            term,
            field: "weights",
            got: self.w.len(),
            want: n,
            per,
        })
    }
    fn hessian(&self) -> HessianKind {
        HessianKind::Dense
    }
    fn value(&self, r: &[f64]) -> f64 {
        r.iter().zip(&self.w).map(|(r, w)| 0.5 * w * r * r).sum()
    }
    fn derivatives(&self, r: &[f64], g: &mut [f64], h: &mut [f64]) {
        let n = r.len();
        h.fill(0.0);
        for i in 0..n {
            g[i] = self.grad_factor * self.w[i] * r[i];
            h[i * n + i] = self.hess_factor * self.w[i];
        }
    }
}

/// The planar quadruped standing (`rbdgen_gaits::problems::planar_bound::planar_q0`).
fn x0() -> Vec<f64> {
    let pi = std::f64::consts::PI;
    let q = [
        0.0,
        -0.1485,
        -pi / 25.0,
        0.35 * pi,
        -0.7 * pi,
        0.25 * pi,
        -0.65 * pi,
    ];
    let mut x = vec![0.0; 14];
    x[..7].copy_from_slice(&q);
    x
}

/// Stance then flight with the user term pulling the state forward.
fn solver(hess_factor: f64, grad_factor: f64) -> DdpSolver<rbdgen_codegen::GenericRobot> {
    let mut reference = x0();
    reference[0] += 0.05;
    reference[7] = 0.3;
    let w: Vec<f64> = (0..14).map(|i| 0.5 + 0.1 * i as f64).collect();
    let state = || {
        let a = Square {
            w: w.clone(),
            hess_factor,
            grad_factor,
        };
        CostTerm::new("state", Select(Selector::State), a)
            .with_target(Target::Fixed(reference.clone()))
    };
    let effort = || Quadratic::new(Selector::Control, &[0.0; 4], &[1e-3; 4]);
    let phase = |name, contacts: &[&str], knots| {
        Phase::new(name, contacts, knots, 2e-3)
            .cost(effort())
            .cost(state())
            .end_cost(state())
    };
    let robot = rbdgen_testkit::generic_robot("planar_quadruped");
    let problem = GaitBuilder::new()
        .phase(phase("stance", &["back_foot", "front_foot"], 8))
        .phase(phase("flight", &[], 6))
        .build(robot, &x0())
        .unwrap();
    let us = vec![DVector::from_element(4, 1.0); 14];
    let opts = DdpOptions {
        mode: SecondOrder::Mrneac,
        regularize_state: false,
        ..DdpOptions::default()
    };
    DdpSolver::new(problem, opts, &us).unwrap()
}

#[test]
fn exact_derivatives_pass_the_check() {
    let c = check::second_order(&mut solver(1.0, 1.0)).unwrap();
    assert!(c.is_exact(1e-4, 1e-2), "{c:?}");
    assert!(c.is_descent(), "{c:?}");
}

#[test]
fn a_wrong_hessian_fails_the_curvature() {
    let c = check::second_order(&mut solver(3.0, 1.0)).unwrap();
    assert!(c.slope_error() <= 1e-4, "the gradient is right: {c:?}");
    assert!(c.curvature_error() > 0.1, "{c:?}");
    assert!(!c.is_exact(1e-4, 1e-2));
}

#[test]
fn a_wrong_gradient_fails_the_slope() {
    let c = check::second_order(&mut solver(1.0, 0.5)).unwrap();
    assert!(c.slope_error() > 1e-2, "{c:?}");
    assert!(!c.is_exact(1e-4, 1e-2));
}

#[test]
fn the_model_error_is_third_order_when_exact() {
    let mut s = solver(1.0, 1.0);
    check::min_regularization(&mut s, 1e-9).unwrap();
    let dv = s.expected_reduction().unwrap();
    let e = check::model_errors(&mut s, dv, 0.05, 4).unwrap();
    for w in e.windows(2) {
        assert!(w[1] < w[0] / 5.0, "not third order: {e:?}");
    }
}
