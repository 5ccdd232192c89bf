//! A residual and an activation written outside rbdgen-ddp plug into the
//! one cost model: `x − x_ref` with dense Jacobians and no fast path, and a
//! weighted square with a dense Hessian, each in a `CostTerm` solved on the
//! planar quadruped — values, derivatives and iterates equal to the built-in
//! `Quadratic` (1e-12), derivatives equal to central differences.

use nalgebra::DVector;
use rbdgen_codegen::GenericRobot as Planar;
use rbdgen_ddp::{
    Activation, Cost, CostDerivatives, CostError, CostTerm, DdpOptions, DdpSolver, GaitBuilder,
    HessianKind, Jacobians, NodeData, NodeKinematics, Phase, Quadratic, Reads, Residual, Select,
    Selector, Sizes, WeightedSquare,
};
use rbdgen_gaits::problems::planar_bound::planar_q0;

/// `r = x − x_ref`, Jacobian written densely, no structured fast path.
#[derive(Debug)]
struct StateError(Vec<f64>);

impl Residual for StateError {
    fn size(&self, s: &Sizes) -> usize {
        s.nx
    }
    fn reads(&self) -> Reads {
        Reads::STATE
    }
    fn value(&self, node: &NodeData<'_>, r: &mut [f64]) {
        for (i, ri) in r.iter_mut().enumerate() {
            *ri = node.x[i] - self.0[i];
        }
    }
    fn jacobians(&self, _node: &NodeData<'_>, j: &mut Jacobians<'_>) {
        j.x.fill_with_identity();
    }
}

/// `½ Σ w_i r_i²` with its Hessian handed over as a dense matrix.
#[derive(Debug)]
struct DenseSquare(Vec<f64>);

impl Activation for DenseSquare {
    fn check(&self, term: &'static str, per: &'static str, n: usize) -> Result<(), CostError> {
        if self.0.len() == n {
            return Ok(());
        }
        Err(CostError::WrongLength {
            term,
            field: "weights",
            got: self.0.len(),
            want: n,
            per,
        })
    }
    fn hessian(&self) -> HessianKind {
        HessianKind::Dense
    }
    fn value(&self, r: &[f64]) -> f64 {
        r.iter().zip(&self.0).map(|(r, w)| 0.5 * w * r * r).sum()
    }
    fn derivatives(&self, r: &[f64], g: &mut [f64], h: &mut [f64]) {
        let n = r.len();
        h.fill(0.0);
        for i in 0..n {
            g[i] = self.0[i] * r[i];
            h[i * n + i] = self.0[i];
        }
    }
}

fn x0() -> Vec<f64> {
    let mut x = vec![0.0; 14];
    x[..7].copy_from_slice(&planar_q0());
    x
}

fn weights() -> Vec<f64> {
    (0..14).map(|i| 0.5 + 0.1 * i as f64).collect()
}

fn reference() -> Vec<f64> {
    let mut r = x0();
    r[0] += 0.05;
    r[7] = 0.3;
    r
}

/// A two-phase bound (stance, flight) with `state` as the running and end
/// state term.
fn solver(state: fn() -> Box<dyn Cost>) -> DdpSolver<Planar> {
    let effort = || Quadratic::new(Selector::Control, &[0.0; 4], &[1e-3; 4]);
    let phase = |name, contacts: &[&str], knots| {
        Phase::new(name, contacts, knots, 2e-3)
            .cost(effort())
            .cost(state())
            .end_cost(state())
    };
    let problem = GaitBuilder::new()
        .phase(phase("stance", &["back_foot", "front_foot"], 8))
        .phase(phase("flight", &[], 6))
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap();
    let us = vec![DVector::from_element(4, 1.0); 14];
    DdpSolver::new(problem, DdpOptions::default(), &us).unwrap()
}

fn builtin() -> Box<dyn Cost> {
    Box::new(Quadratic::new(Selector::State, &reference(), &weights()).term())
}

fn user_residual() -> Box<dyn Cost> {
    Box::new(CostTerm::new(
        "state error",
        StateError(reference()),
        WeightedSquare(DVector::from_vec(weights())),
    ))
}

fn user_activation() -> Box<dyn Cost> {
    let t = CostTerm::new(
        "dense square",
        Select(Selector::State),
        DenseSquare(weights()),
    );
    Box::new(t.with_target(rbdgen_ddp::Target::Fixed(reference())))
}

fn at<'a>(x: &'a [f64], kin: &'a NodeKinematics) -> NodeData<'a> {
    NodeData {
        x,
        u: &[],
        lambda: &[],
        kin,
        knot: 0,
    }
}

#[test]
fn user_terms_equal_the_builtin_term_and_finite_differences() {
    let kin = NodeKinematics::new(0, 7);
    let x: Vec<f64> = (0..14).map(|i| 0.1 * (i as f64).sin()).collect();
    let (b, r, a) = (builtin(), user_residual(), user_activation());
    let derivs = |t: &dyn Cost, x: &[f64]| {
        let mut d = CostDerivatives::new(14, 0, 0);
        t.add_derivatives(&at(x, &kin), &mut d);
        d
    };
    let want = derivs(b.as_ref(), &x);
    for t in [&r, &a] {
        assert!((t.value(&at(&x, &kin)) - b.value(&at(&x, &kin))).abs() < 1e-12);
        let d = derivs(t.as_ref(), &x);
        assert!((&d.lx - &want.lx).amax() < 1e-12 && (&d.lxx - &want.lxx).amax() < 1e-12);
        // central differences of the value and of the gradient
        let h = 1e-6;
        for j in 0..14 {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[j] += h;
            xm[j] -= h;
            let fd = (t.value(&at(&xp, &kin)) - t.value(&at(&xm, &kin))) / (2.0 * h);
            assert!(
                (fd - d.lx[j]).abs() < 1e-7,
                "gradient {j}: {fd} vs {}",
                d.lx[j]
            );
            let col = (derivs(t.as_ref(), &xp).lx - derivs(t.as_ref(), &xm).lx) / (2.0 * h);
            assert!((&col - d.lxx.column(j)).amax() < 1e-6, "Hessian column {j}");
        }
    }
}

#[test]
fn user_terms_solve_as_the_builtin_term() {
    let mut want = solver(builtin);
    for make in [user_residual as fn() -> Box<dyn Cost>, user_activation] {
        let mut got = solver(make);
        let mut reference = solver(builtin);
        assert!((got.cost() - reference.cost()).abs() <= 1e-12 * reference.cost());
        for _ in 0..4 {
            got.iterate().unwrap();
            reference.iterate().unwrap();
            let scale = 1.0 + reference.cost();
            assert!((got.cost() - reference.cost()).abs() <= 1e-12 * scale);
            for (a, b) in got.states().iter().zip(reference.states()) {
                assert!((a - b).amax() <= 1e-12 * (1.0 + b.amax()));
            }
        }
    }
    let c0 = want.cost();
    for _ in 0..4 {
        want.iterate().unwrap();
    }
    assert!(want.cost() < c0, "the solve makes progress");
}
