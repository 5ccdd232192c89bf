//! `Integrator::SymplecticSe3` inside DDP:
//!
//! * the Q-function expansion of an SE(3) node (structured Gauss–Newton
//!   product `Gᵀ (Ψ_yᵀ V' Ψ_y) G`, second-order terms with `uu ≠ 0`)
//!   against finite differences of the true `Q(x, u) = ℓ + V'(f(x, u))`, on
//!   the generated Mini Cheetah; tensor mode equal to mRNEAc;
//! * Crocoddyl's ANYmal problems use it; on a short ANYmal bound (generic
//!   backend) mRNEAc and Tensor take the same iterates, the converged
//!   trajectory obeys the SE(3) rule node by node (recomputed here from
//!   the contact dynamics, not from the solver) and not the Euler-angle
//!   one, the sweep's model is exact to second order, and an iteration
//!   allocates nothing.

mod common;

use common::ddp_model::{assert_same_iterates, model_error};
use common::{Rng, rel_err};
use nalgebra::{DMatrix, DVector};
use rbdgen_codegen::GenericRobot;
use rbdgen_ddp::{
    CostDerivatives, CostSum, DdpOptions, DdpSolver, EulerStep, Integrator, NodeKind, QExpansion,
    Quadratic, SecondOrder, Selector,
};
use rbdgen_gaits::problems::anymal;
use rbdgen_runtime::{Baumgarte, ContactDynamics, Robot};

const SE3: Integrator = Integrator::SymplecticSe3;

/// `½‖x - x_r‖²_Wx + ½‖u‖²_Wu + ½‖λ - λ_r‖²_Wλ` (diagonal weights).
struct Cost {
    x_ref: DVector<f64>,
    wx: DVector<f64>,
    wu: DVector<f64>,
    l_ref: DVector<f64>,
    wl: DVector<f64>,
}

impl Cost {
    fn terms(&self) -> CostSum {
        let zeros = vec![0.0; self.wu.len()];
        CostSum::new()
            .with(Quadratic::new(
                Selector::State,
                self.x_ref.as_slice(),
                self.wx.as_slice(),
            ))
            .with(Quadratic::new(
                Selector::Control,
                &zeros,
                self.wu.as_slice(),
            ))
            .with(Quadratic::new(
                Selector::Force,
                self.l_ref.as_slice(),
                self.wl.as_slice(),
            ))
    }
}

type Robot_ = GenericRobot;

/// `∇_(x,u) Q` from the node's first derivatives (`V'` quadratic about `y0`).
fn grad_q(
    robot: &mut Robot_,
    act: &[usize],
    c: &Cost,
    (vx, vxx, y0): (&DVector<f64>, &DMatrix<f64>, &DVector<f64>),
    xu: &[f64],
) -> Vec<f64> {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let (x, u) = xu.split_at(2 * n);
    let mut s = EulerStep::with_integrator(n, r, act, 0.02, SE3);
    s.step(robot, x, u).unwrap();
    let lam = &s.partials.dynamics.lambda;
    let ll = DVector::from_fn(r, |k, _| c.wl[k] * (lam[k] - c.l_ref[k]));
    let dv = vx + vxx * (&s.x_next - y0);
    let gx = DVector::from_fn(2 * n, |i, _| c.wx[i] * (x[i] - c.x_ref[i]))
        + s.lambda_x.transpose() * &ll
        + s.fx.transpose() * &dv;
    let gu = DVector::from_fn(u.len(), |i, _| c.wu[i] * u[i])
        + s.lambda_u.transpose() * &ll
        + s.fu.transpose() * &dv;
    gx.iter().chain(gu.iter()).copied().collect()
}

#[test]
fn se3_expansion_matches_the_true_q_function() {
    let mut robot = rbdgen_testkit::generic_robot("mini_cheetah");
    let (n, r) = (robot.nv(), robot.contact_rows());
    let act: Vec<usize> = (6..n).collect();
    let nu = act.len();
    let mut rng = Rng(12);
    let mut x = rng.vec(2 * n, -0.4, 0.4);
    for v in &mut x[n..n + 6] {
        *v *= 5.0;
    }
    let u = rng.vec(nu, -2.0, 2.0);
    let c = Cost {
        x_ref: DVector::from_vec(rng.vec(2 * n, -0.2, 0.2)),
        wx: DVector::from_vec(rng.vec(2 * n, 0.1, 2.0)),
        wu: DVector::from_vec(rng.vec(nu, 0.01, 0.1)),
        l_ref: DVector::from_vec(rng.vec(r, 0.0, 20.0)),
        wl: DVector::from_vec(rng.vec(r, 0.001, 0.01)),
    };
    let vx = DVector::from_vec(rng.vec(2 * n, -5.0, 5.0));
    let a = DMatrix::from_fn(2 * n, 2 * n, |_, _| rng.range(-1.0, 1.0));
    let vxx = &a * a.transpose();
    let mut step = EulerStep::with_integrator(n, r, &act, 0.02, SE3);
    step.step(&mut robot, &x, &u).unwrap();
    let y0 = step.x_next.clone();
    let derivs = |step: &EulerStep| {
        let mut d = CostDerivatives::new(2 * n, nu, r);
        let lam = step.partials.dynamics.lambda.as_slice();
        c.terms().add_derivatives(&x, &u, lam, &mut d);
        d
    };
    let mut q = QExpansion::new(2 * n, nu, r);
    let d = derivs(&step);
    q.expand(&mut robot, &mut step, &d, &vx, &vxx, SecondOrder::Mrneac)
        .unwrap();
    let xu: Vec<f64> = x.iter().chain(&u).copied().collect();
    let g = grad_q(&mut robot, &act, &c, (&vx, &vxx, &y0), &xu);
    let ours: Vec<f64> = q.qx.iter().chain(q.qu.iter()).copied().collect();
    assert!(
        rel_err(&ours, &g) < 1e-12,
        "Q_x, Q_u: {:e}",
        rel_err(&ours, &g)
    );
    let m = xu.len();
    let e = 1e-6;
    let mut hess = DMatrix::zeros(m, m);
    for j in 0..m {
        let (mut p, mut mm) = (xu.clone(), xu.clone());
        p[j] += e;
        mm[j] -= e;
        let gp = grad_q(&mut robot, &act, &c, (&vx, &vxx, &y0), &p);
        let gm = grad_q(&mut robot, &act, &c, (&vx, &vxx, &y0), &mm);
        for i in 0..m {
            hess[(i, j)] = (gp[i] - gm[i]) / (2.0 * e);
        }
    }
    let nx = 2 * n;
    for (name, got, want) in [
        ("Q_xx", &q.qxx, hess.view((0, 0), (nx, nx)).into_owned()),
        ("Q_ux", &q.qux, hess.view((nx, 0), (nu, nx)).into_owned()),
        ("Q_uu", &q.quu, hess.view((nx, nx), (nu, nu)).into_owned()),
    ] {
        let err = rel_err(got.as_slice(), want.as_slice());
        assert!(err < 1e-6, "{name}: relative error {err:e}");
    }
    // the dense reference: ℓ'' + λᵀ ℓ_λλ λ + fᵀ V' f + S, products formed in full
    let d = derivs(&step);
    let lam = &step.partials.dynamics.lambda;
    let ll: Vec<f64> = (0..r).map(|k| c.wl[k] * (lam[k] - c.l_ref[k])).collect();
    step.second_order(&mut robot, vx.as_slice(), &ll).unwrap();
    let (fx, fu, lx, lu) = (&step.fx, &step.fu, &step.lambda_x, &step.lambda_u);
    let dense = [
        (
            "xx",
            &q.qxx,
            &d.lxx + lx.transpose() * &d.lll * lx + fx.transpose() * &vxx * fx + &step.xx,
        ),
        (
            "ux",
            &q.qux,
            &d.lux + lu.transpose() * &d.lll * lx + fu.transpose() * &vxx * fx + &step.ux,
        ),
        (
            "uu",
            &q.quu,
            &d.luu + lu.transpose() * &d.lll * lu + fu.transpose() * &vxx * fu + &step.uu,
        ),
    ];
    for (name, got, want) in dense {
        let err = rel_err(got.as_slice(), want.as_slice());
        assert!(err < 1e-12, "Q_{name}: structured vs dense {err:e}");
    }
    // tensor mode: the same numbers
    let mut qt = QExpansion::new(2 * n, nu, r);
    qt.expand(&mut robot, &mut step, &d, &vx, &vxx, SecondOrder::Tensor)
        .unwrap();
    for (a, b) in [(&qt.qxx, &q.qxx), (&qt.qux, &q.qux), (&qt.quu, &q.quu)] {
        assert!(rel_err(a.as_slice(), b.as_slice()) < 1e-9);
    }
}

fn short_bound(mode: SecondOrder) -> DdpSolver<GenericRobot> {
    let problem = common::fixtures::short_anymal_bound();
    anymal::solver(problem, anymal::options(mode, 40)).unwrap()
}

#[test]
fn anymal_short_bound_mrneac_and_tensor_iterates_agree() {
    let (mut a, mut b) = (
        short_bound(SecondOrder::Mrneac),
        short_bound(SecondOrder::Tensor),
    );
    let mut second = 0;
    assert_same_iterates(&mut a, &mut b, 12, |a, b, _, _, _| {
        let (ha, hb) = (a.history().last().unwrap(), b.history().last().unwrap());
        assert_eq!(ha.alpha, hb.alpha);
        second += ha.second_order as usize;
    });
    assert!(second > 0, "the second-order terms were never used");
}

#[test]
fn anymal_short_bound_follows_the_se3_rule() {
    let mut s = short_bound(SecondOrder::Mrneac);
    for k in 0..s.problem().phase_count() {
        assert_eq!(s.problem().phase_integrator(k), SE3);
    }
    let report = s.solve();
    assert!(s.max_gap() < 1e-9, "gaps {:e} ({report:?})", s.max_gap());
    let (xs, us) = (s.states().to_vec(), s.controls().to_vec());
    let p = s.problem_mut();
    let (nv, nodes) = (p.nv(), p.nodes().to_vec());
    let (mut worst, mut euler_gap) = (0.0f64, 0.0f64);
    for (k, node) in nodes.iter().enumerate() {
        let NodeKind::Running { phase } = *node else {
            continue;
        };
        let h = p.phase_h(phase);
        let robot = p.phase_robot(phase);
        let mut dynamics = ContactDynamics::for_robot(robot);
        let gain = Baumgarte {
            kp: 0.0,
            kd: 50.0,
            reference: [0.0; 3],
        };
        dynamics
            .set_baumgarte(robot, &vec![gain; robot.contacts().len()])
            .unwrap();
        let mut tau = vec![0.0; nv];
        for (i, &a) in robot.actuated().iter().enumerate() {
            tau[a] = us[k][i];
        }
        let (q, v) = xs[k].as_slice().split_at(nv);
        dynamics.forward(robot, q, v, &tau).unwrap();
        let mut next = vec![0.0; 2 * nv];
        SE3.advance(h, q, v, dynamics.qdd.as_slice(), &mut next)
            .unwrap();
        let gap = (DVector::from_vec(next) - &xs[k + 1]).amax();
        worst = worst.max(gap);
        let mut euler = vec![0.0; 2 * nv];
        Integrator::SymplecticEuler
            .advance(h, q, v, dynamics.qdd.as_slice(), &mut euler)
            .unwrap();
        euler_gap = euler_gap.max((DVector::from_vec(euler) - &xs[k + 1]).amax());
    }
    assert!(worst < 1e-9, "SE(3) rule violated by {worst:e}");
    assert!(
        euler_gap > 1e3 * worst.max(1e-12),
        "the Euler-angle rule also holds ({euler_gap:e})"
    );
}

#[test]
fn the_se3_sweep_model_is_exact_to_second_order() {
    // single shooting from the rolled-out quasi-static controls, full
    // second order: α dv1 + α² dv2 is the rollout's change to O(α³)
    let (problem, us) = common::fixtures::short_anymal_bound_controls();
    let mut s = DdpSolver::new(problem, DdpOptions::default(), &us).unwrap();
    s.options.regularize_state = false;
    s.options.mode = SecondOrder::Mrneac;
    let err = model_error(&mut s, "SE(3) short bound", true);
    assert!(err < 1e-3, "second-order coefficient off by {err:.2e}");
    s.iterate().unwrap();
    s.iterate().unwrap();
    let err = model_error(&mut s, "SE(3) short bound, iteration 2", true);
    assert!(err < 1e-3, "second-order coefficient off by {err:.2e}");
}

#[test]
fn an_se3_anymal_iteration_allocates_nothing() {
    for mode in [SecondOrder::Mrneac, SecondOrder::None] {
        let mut s = short_bound(mode);
        for _ in 0..4 {
            s.iterate();
        }
        let n = common::alloc::allocations_in(|| {
            s.iterate();
        });
        assert_eq!(n, 0, "{mode:?} iteration allocated");
    }
}
