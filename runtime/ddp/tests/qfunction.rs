//! The Q-function expansion of a running node (`QExpansion`) against
//! finite differences of the true Q-function
//! `Q(x, u) = ℓ(x, u, λ(x, u)) + V'(f(x, u))` with a quadratic `V'`; the
//! tensor mode equals the paper's mode, and Gauss-Newton drops exactly the
//! second-order dynamics terms; for explicit- and symplectic-Euler nodes.

use rbdgen_testkit as common;
rbdgen_testkit::count_allocations!();

use common::{Rng, rel_err};
use nalgebra::{DMatrix, DVector};
use rbdgen_ddp::{
    CostDerivatives, CostSum, EulerStep, Integrator, QExpansion, Quadratic, SecondOrder, Selector,
};
use rbdgen_runtime::{ResidualDerivatives, Robot};

/// A separable quadratic running cost `½‖x - x_ref‖²_Wx + ½‖u - u_ref‖²_Wu
/// + ½‖λ - λ_ref‖²_Wλ` (diagonal weights): its data, and the same as three
/// residual × activation terms ([`QuadraticCost::terms`]).
struct QuadraticCost {
    x_ref: DVector<f64>,
    wx: DVector<f64>,
    u_ref: DVector<f64>,
    wu: DVector<f64>,
    lambda_ref: DVector<f64>,
    wl: DVector<f64>,
}

impl QuadraticCost {
    fn terms(&self) -> CostSum {
        let q = |sel, r: &DVector<f64>, w: &DVector<f64>| {
            Quadratic::new(sel, r.as_slice(), w.as_slice())
        };
        CostSum::new()
            .with(q(Selector::State, &self.x_ref, &self.wx))
            .with(q(Selector::Control, &self.u_ref, &self.wu))
            .with(q(Selector::Force, &self.lambda_ref, &self.wl))
    }
}

const H: f64 = 1e-6;

/// The cost's derivatives at `(x, u, λ(x, u))` of the last step.
fn derivs(cost: &QuadraticCost, x: &[f64], u: &[f64], step: &EulerStep) -> CostDerivatives {
    let r = step.partials.dynamics.lambda.len();
    let mut d = CostDerivatives::new(x.len(), u.len(), r);
    let lam = step.partials.dynamics.lambda.as_slice();
    cost.terms().add_derivatives(x, u, lam, &mut d);
    d
}

/// `∇_(x,u) Q` at `(x, u)` from first-order quantities only.
#[allow(clippy::too_many_arguments)]
fn grad_q<R: ResidualDerivatives>(
    robot: &mut R,
    act: &[usize],
    (h, integrator): (f64, Integrator),
    cost: &QuadraticCost,
    vx: &DVector<f64>,
    vxx: &DMatrix<f64>,
    y0: &DVector<f64>,
    xu: &[f64],
) -> Vec<f64> {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let (x, u) = xu.split_at(2 * n);
    let mut s = EulerStep::with_integrator(n, r, act, h, integrator);
    s.step(robot, x, u).unwrap();
    let lam = &s.partials.dynamics.lambda;
    let ll = DVector::from_fn(r, |k, _| cost.wl[k] * (lam[k] - cost.lambda_ref[k]));
    let dv = vx + vxx * (&s.x_next - y0);
    let gx = DVector::from_fn(2 * n, |i, _| cost.wx[i] * (x[i] - cost.x_ref[i]))
        + s.lambda_x.transpose() * &ll
        + s.fx.transpose() * &dv;
    let gu = DVector::from_fn(u.len(), |i, _| cost.wu[i] * (u[i] - cost.u_ref[i]))
        + s.lambda_u.transpose() * &ll
        + s.fu.transpose() * &dv;
    gx.iter().chain(gu.iter()).copied().collect()
}

#[test]
fn expansion_matches_the_true_q_function() {
    check_expansion(Integrator::Euler);
}

#[test]
fn symplectic_expansion_matches_the_true_q_function() {
    check_expansion(Integrator::SymplecticEuler);
}

fn check_expansion(integrator: Integrator) {
    let mut robot = common::generic_robot("planar_quadruped");
    let (n, r) = (robot.nv(), robot.contact_rows());
    let act: Vec<usize> = (3..n).collect();
    let nu = act.len();
    let h = 0.01;
    let mut rng = Rng(4);
    let x: Vec<f64> = rng.vec(2 * n, -0.4, 0.4);
    let u: Vec<f64> = rng.vec(nu, -2.0, 2.0);
    let cost = QuadraticCost {
        x_ref: DVector::from_vec(rng.vec(2 * n, -0.2, 0.2)),
        wx: DVector::from_vec(rng.vec(2 * n, 0.1, 2.0)),
        u_ref: DVector::zeros(nu),
        wu: DVector::from_vec(rng.vec(nu, 0.01, 0.1)),
        lambda_ref: DVector::from_vec(rng.vec(r, 0.0, 20.0)),
        wl: DVector::from_vec(rng.vec(r, 0.001, 0.01)),
    };
    let vx = DVector::from_vec(rng.vec(2 * n, -5.0, 5.0));
    let a = DMatrix::from_fn(2 * n, 2 * n, |_, _| rng.range(-1.0, 1.0));
    let vxx = &a * a.transpose();
    let mut step = EulerStep::with_integrator(n, r, &act, h, integrator);
    step.step(&mut robot, &x, &u).unwrap();
    let y0 = step.x_next.clone();
    let mut q = QExpansion::new(2 * n, nu, r);
    let d = derivs(&cost, &x, &u, &step);
    q.expand(&mut robot, &mut step, &d, &vx, &vxx, SecondOrder::Mrneac)
        .unwrap();
    let xu: Vec<f64> = x.iter().chain(&u).copied().collect();
    // gradient
    let g = grad_q(
        &mut robot,
        &act,
        (h, integrator),
        &cost,
        &vx,
        &vxx,
        &y0,
        &xu,
    );
    let ours: Vec<f64> = q.qx.iter().chain(q.qu.iter()).copied().collect();
    assert!(
        rel_err(&ours, &g) < 1e-12,
        "Q_x, Q_u: {:e}",
        rel_err(&ours, &g)
    );
    // Hessian by central differences of the gradient
    let m = xu.len();
    let mut hess = DMatrix::zeros(m, m);
    for j in 0..m {
        let (mut p, mut mm) = (xu.clone(), xu.clone());
        p[j] += H;
        mm[j] -= H;
        let (gp, gm) = (
            grad_q(&mut robot, &act, (h, integrator), &cost, &vx, &vxx, &y0, &p),
            grad_q(
                &mut robot,
                &act,
                (h, integrator),
                &cost,
                &vx,
                &vxx,
                &y0,
                &mm,
            ),
        );
        for i in 0..m {
            hess[(i, j)] = (gp[i] - gm[i]) / (2.0 * H);
        }
    }
    let nx = 2 * n;
    let want_xx = hess.view((0, 0), (nx, nx)).into_owned();
    let want_ux = hess.view((nx, 0), (nu, nx)).into_owned();
    let want_uu = hess.view((nx, nx), (nu, nu)).into_owned();
    for (name, got, want) in [
        ("Q_xx", &q.qxx, &want_xx),
        ("Q_ux", &q.qux, &want_ux),
        ("Q_uu", &q.quu, &want_uu),
    ] {
        let e = rel_err(got.as_slice(), want.as_slice());
        assert!(e < 1e-6, "{integrator:?} {name}: relative error {e:e}");
    }
    // tensor mode: the same numbers
    let mut qt = QExpansion::new(2 * n, nu, r);
    let d = derivs(&cost, &x, &u, &step);
    qt.expand(&mut robot, &mut step, &d, &vx, &vxx, SecondOrder::Tensor)
        .unwrap();
    assert!((&qt.qxx - &q.qxx).amax() <= 1e-9 * q.qxx.amax());
    assert!((&qt.qux - &q.qux).amax() <= 1e-9 * q.qux.amax().max(1.0));
    // Gauss-Newton: drops exactly the dynamics' second-order terms, which matter
    let mut qg = QExpansion::new(2 * n, nu, r);
    let d = derivs(&cost, &x, &u, &step);
    qg.expand(&mut robot, &mut step, &d, &vx, &vxx, SecondOrder::None)
        .unwrap();
    step.second_order(&mut robot, vx.as_slice(), &q_lambda(&cost, &step))
        .unwrap();
    assert!((&qg.qxx + &step.xx - &q.qxx).amax() <= 1e-12 * q.qxx.amax());
    assert!(
        step.xx.amax() > 1e-3 * q.qxx.amax(),
        "second-order terms are negligible here"
    );
}

fn q_lambda(cost: &QuadraticCost, step: &EulerStep) -> Vec<f64> {
    let lam = &step.partials.dynamics.lambda;
    (0..lam.len())
        .map(|k| cost.wl[k] * (lam[k] - cost.lambda_ref[k]))
        .collect()
}

#[test]
fn expansion_does_not_allocate() {
    let mut robot = common::generic_robot("planar_quadruped");
    robot.prepare_derivatives();
    let (n, r) = (robot.nv(), robot.contact_rows());
    let act: Vec<usize> = (3..n).collect();
    let nu = act.len();
    let cost = QuadraticCost {
        x_ref: DVector::zeros(2 * n),
        wx: DVector::from_element(2 * n, 1.0),
        u_ref: DVector::zeros(nu),
        wu: DVector::from_element(nu, 0.1),
        lambda_ref: DVector::zeros(r),
        wl: DVector::from_element(r, 0.01),
    };
    let (x, u) = (vec![0.1; 2 * n], vec![0.5; nu]);
    let vx = DVector::from_element(2 * n, 0.3);
    let vxx = DMatrix::identity(2 * n, 2 * n);
    let mut steps = [Integrator::Euler, Integrator::SymplecticEuler]
        .map(|i| EulerStep::with_integrator(n, r, &act, 0.01, i));
    let mut q = QExpansion::new(2 * n, nu, r);
    let mut d = CostDerivatives::new(2 * n, nu, r);
    let terms = cost.terms();
    let allocs = common::alloc::allocations_in(|| {
        for step in &mut steps {
            for mode in [SecondOrder::Mrneac, SecondOrder::None] {
                step.step(&mut robot, &x, &u).unwrap();
                d.clear();
                let lam = step.partials.dynamics.lambda.as_slice();
                terms.add_derivatives(&x, &u, lam, &mut d);
                q.expand(&mut robot, step, &d, &vx, &vxx, mode).unwrap();
            }
        }
    });
    assert_eq!(allocs, 0);
}
