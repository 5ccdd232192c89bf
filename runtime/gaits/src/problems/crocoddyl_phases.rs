//! Crocoddyl's own ANYmal bounding example on the Mini Cheetah: the phase
//! structure of `SimpleQuadrupedalGaitProblem.createBoundingProblem` with
//! its example's parameters (5 four-foot knots, 25 knots on the hind pair,
//! front touchdown, 5 four-foot knots, 25 knots on the front pair, hind
//! touchdown; h = 10 ms; 60 running + 2 impact nodes), with the Mini
//! Cheetah's costs ([`super::mini_cheetah::phase`]) and Crocoddyl's
//! quasi-static warm start, for timing side by side with Crocoddyl's FDDP
//! (the anchors' `bench_bounding.py`).

use super::mini_cheetah::{FRONT, HIND, check_contacts, initial_state, phase, q0};
use super::total_mass;
use nalgebra::DVector;
use rbdgen_ddp::{
    DdpOptions, DdpSolver, GaitBuilder, NodeKind, ShootingProblem, ShootingProblemError,
};
use rbdgen_runtime::{ResidualDerivatives, Robot};

/// Crocoddyl's bounding phase structure (see the module docs) on the Mini
/// Cheetah `robot` (as for [`super::mini_cheetah::bounding`]), starting from standing on four feet at rest, moving forward by
/// `step` per half cycle.
pub fn bounding<R: ResidualDerivatives + Clone>(
    mut robot: R,
    step: f64,
) -> Result<ShootingProblem<R>, ShootingProblemError> {
    check_contacts(&robot)?;
    let mass = total_mass(&mut robot)?;
    let mut q = q0();
    q[4] = 0.0; // level: all four feet on the ground
    let (x0, ground) = initial_state(&mut robot, q, 0.0, 0.0);
    let all: Vec<&str> = FRONT.iter().chain(&HIND).copied().collect();
    let h = 1e-2;
    let mut x_ref = x0.clone();
    let plan: [(&str, &[&str], usize, f64); 4] = [
        ("four feet", &all, 5, 0.0),
        ("hind support", &HIND, 25, 0.5),
        ("four feet", &all, 5, 0.0),
        ("front support", &FRONT, 24, 0.5),
    ];
    let mut g = GaitBuilder::new()
        .initial_contacts(&all)
        .ground_height(ground);
    for (i, (name, contacts, knots, advance)) in plan.iter().enumerate() {
        x_ref[0] += advance * step;
        let scale = if i + 1 == plan.len() { 500.0 } else { 50.0 };
        g = g.phase(phase(
            &robot, name, contacts, *knots, h, &x_ref, scale, mass,
        ));
    }
    // the hind feet's touchdown and one four-foot knot close the cycle
    // (Crocoddyl: impulse + terminal): 60 running + 2 impact nodes
    g = g.phase(phase(&robot, "four feet", &all, 1, h, &x_ref, 500.0, mass));
    g.build(robot, &x0)
}

/// Crocoddyl's warm start: every state `x0`, and per running node the
/// quasi-static controls holding `x0` still in the node's contact mode (the
/// least-norm `(u, λ)` with `S u + Jᵀ λ = g(q0)`).
pub fn quasi_static<R: ResidualDerivatives>(
    problem: &mut ShootingProblem<R>,
) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
    let nv = problem.nv();
    let x0 = DVector::from_column_slice(problem.x0());
    let nodes = problem.nodes().to_vec();
    let xs = vec![x0.clone(); nodes.len() + 1];
    let mut us = Vec::new();
    let zeros = vec![0.0; nv];
    let mut g = vec![0.0; nv];
    for node in nodes {
        if let NodeKind::Running { phase } = node {
            let robot = problem.phase_robot(phase);
            let act = robot.actuated().to_vec();
            let rows = robot.contact_rows();
            robot.bias(&x0.as_slice()[..nv], &zeros, &mut g);
            let mut jc = nalgebra::DMatrix::zeros(rows, nv);
            robot.contact_jacobian(&x0.as_slice()[..nv], jc.as_view_mut());
            // [S | Jᵀ] [u; λ] = g
            let mut a = nalgebra::DMatrix::zeros(nv, act.len() + rows);
            for (k, &i) in act.iter().enumerate() {
                a[(i, k)] = 1.0;
            }
            for r in 0..rows {
                for j in 0..nv {
                    a[(j, act.len() + r)] = jc[(r, j)];
                }
            }
            let sol = a
                .svd(true, true)
                .solve(&DVector::from_column_slice(&g), 1e-10)
                .unwrap_or_else(|_| DVector::zeros(act.len() + rows));
            us.push(sol.rows(0, act.len()).into_owned());
        }
    }
    (xs, us)
}

/// Crocoddyl's step per half cycle in its bounding example (m).
pub const STEP: f64 = 0.15;

/// A solver on [`bounding`] (step [`STEP`]) from Crocoddyl's warm
/// start, [`quasi_static`] (`DdpSolver::with_guess`: the guess need not be
/// dynamically consistent).
pub fn solver<R: ResidualDerivatives + Clone>(
    robot: R,
    options: DdpOptions,
) -> Result<DdpSolver<R>, ShootingProblemError> {
    let mut problem = bounding(robot, STEP)?;
    let (xs, us) = quasi_static(&mut problem);
    DdpSolver::with_guess(problem, options, &xs, &us)
}
