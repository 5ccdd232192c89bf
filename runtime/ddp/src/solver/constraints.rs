//! The switching constraints (a landing foot at ground height when its
//! phase ends) by augmented Lagrangian, `β g + ½ σ g²`, the swing feet's
//! ground clearance, and the violations reported per iteration.
//!
//! The constraint's curvature `∂²g/∂q²` is exact: half the `v v` block of
//! mRNEAc's Hessian with `π` selecting the foot's z row (the drift
//! `J̇ v = vᵀ ∂²p/∂q² v`).

use super::DdpSolver;
use crate::costs::CostDerivatives;
use crate::costs::Where;
use crate::problem::{Clearance, NodeKind, ShootingProblem};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::{MrneacArgs, MrneacHess, ResidualDerivatives, Robot};

/// Scratch for contact-point heights: positions, Jacobian and the second
/// derivative of one row.
#[derive(Debug)]
pub(super) struct PointWork {
    pub(super) pos: Vec<f64>,
    jac: DMatrix<f64>,
    hess: [DMatrix<f64>; 4],
    hess_ql: DMatrix<f64>,
    pi: Vec<f64>,
    zeros_n: Vec<f64>,
    zeros_r: Vec<f64>,
}

impl PointWork {
    fn new(nv: usize, rows: usize) -> Self {
        PointWork {
            pos: vec![0.0; rows],
            jac: DMatrix::zeros(rows, nv),
            hess: std::array::from_fn(|_| DMatrix::zeros(nv, nv)),
            hess_ql: DMatrix::zeros(nv, rows),
            pi: vec![0.0; rows],
            zeros_n: vec![0.0; nv],
            zeros_r: vec![0.0; rows],
        }
    }

    /// `∂²p_r/∂q²` at `q` into `self.hess[2]`: half the `v v` block of
    /// mRNEAc's Hessian at `π = e_r` (the drift `J̇ v = vᵀ ∂²p/∂q² v`).
    fn row_hessian<R: ResidualDerivatives + ?Sized>(&mut self, robot: &mut R, q: &[f64], r: usize) {
        self.pi.iter_mut().for_each(|v| *v = 0.0);
        self.pi[r] = 1.0;
        let [hqq, hqv, hvv, hqa] = &mut self.hess;
        robot.mrneac_hess(
            MrneacArgs {
                q,
                v: &self.zeros_n,
                a: &self.zeros_n,
                lambda: &self.zeros_r,
                mu: &self.zeros_n,
                pi: &self.pi,
            },
            MrneacHess {
                qq: hqq.as_view_mut(),
                qv: hqv.as_view_mut(),
                vv: hvv.as_view_mut(),
                qa: hqa.as_view_mut(),
                qlambda: self.hess_ql.as_view_mut(),
            },
        );
        *hvv *= 0.5;
    }

    /// Adds a term `φ(p_r(q))` of a contact row's position to a gradient
    /// and Hessian over `x = [q; v]` (the `q` block): `φ' J_r` and `φ'' J_rᵀ
    /// J_r + φ' ∂²p_r/∂q²`, with `(φ', φ'')` = `d` and `self.jac` holding the
    /// Jacobian at `q`.
    fn add_height_term<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        r: usize,
        (d1, d2): (f64, f64),
        gx: &mut DVector<f64>,
        gxx: &mut DMatrix<f64>,
    ) {
        self.row_hessian(robot, q, r);
        let hzz = &self.hess[2];
        for a in 0..q.len() {
            gx[a] += d1 * self.jac[(r, a)];
            for b in 0..q.len() {
                gxx[(a, b)] += d2 * self.jac[(r, a)] * self.jac[(r, b)] + d1 * hzz[(a, b)];
            }
        }
    }
}

/// Scratch and multipliers of one switching constraint.
#[derive(Debug)]
struct SwitchWork {
    phase: usize,
    mode: usize,
    rows: Vec<usize>,
    beta: Vec<f64>,
    point: PointWork,
}

/// The augmented-Lagrangian state of every switching constraint and the
/// clearance's scratch.
#[derive(Debug)]
pub(super) struct Constraints {
    switches: Vec<SwitchWork>,
    pub(super) clearance: PointWork,
    sigma: f64,
}

impl Constraints {
    /// For `problem`'s switching constraints, penalty `sigma`.
    pub(super) fn new<R: ResidualDerivatives>(problem: &ShootingProblem<R>, sigma: f64) -> Self {
        let nv = problem.nv;
        let mut switches = Vec::new();
        for (i, p) in problem.phases.iter().enumerate() {
            if let Some((mode, rows)) = &p.switching {
                let r = problem.mode_axes[*mode].iter().map(|a| a.count()).sum();
                switches.push(SwitchWork {
                    phase: i,
                    mode: *mode,
                    rows: rows.clone(),
                    beta: vec![0.0; rows.len()],
                    point: PointWork::new(nv, r),
                });
            }
        }
        let full_rows = problem.modes[0].inner().contact_rows();
        Constraints {
            switches,
            clearance: PointWork::new(nv, full_rows),
            sigma,
        }
    }

    /// Whether the problem has switching constraints.
    pub(super) fn is_empty(&self) -> bool {
        self.switches.is_empty()
    }
}

/// `½ w min(0, z - m)²` summed over the swing rows at `q`.
pub(super) fn clearance_value<R: Robot + ?Sized>(
    robot: &mut R,
    c: Clearance,
    ground: f64,
    rows: &[usize],
    q: &[f64],
    pos: &mut [f64],
) -> f64 {
    if rows.is_empty() {
        return 0.0;
    }
    robot.contact_positions(q, pos);
    rows.iter()
        .map(|&r| {
            let d = (pos[r] - ground - c.margin).min(0.0);
            0.5 * c.weight * d * d
        })
        .sum()
}

/// Adds the ground clearance's derivatives at `x` into `l` (unscaled).
pub(super) fn add_clearance<R: ResidualDerivatives + ?Sized>(
    robot: &mut R,
    pt: &mut PointWork,
    c: Clearance,
    ground: f64,
    rows: &[usize],
    x: &[f64],
    l: &mut CostDerivatives,
) {
    if rows.is_empty() {
        return;
    }
    let nv = pt.zeros_n.len();
    let q = &x[..nv];
    robot.contact_positions(q, &mut pt.pos);
    let mut jac_done = false;
    for &r in rows {
        let d = pt.pos[r] - ground - c.margin;
        if d >= 0.0 {
            continue;
        }
        if !jac_done {
            robot.contact_jacobian(q, pt.jac.as_view_mut());
            jac_done = true;
        }
        pt.add_height_term(robot, q, r, (c.weight * d, c.weight), &mut l.lx, &mut l.lxx);
    }
}

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// The augmented-Lagrangian state: penalty `σ` and multipliers `β` per
    /// switching constraint.
    pub fn multipliers(&self) -> (f64, Vec<Vec<f64>>) {
        (
            self.al.sigma,
            self.al.switches.iter().map(|s| s.beta.clone()).collect(),
        )
    }

    /// Sets the augmented-Lagrangian state (e.g. a converged nominal's) and
    /// re-evaluates the cost.
    pub fn set_multipliers(&mut self, sigma: f64, beta: &[Vec<f64>]) {
        self.al.sigma = sigma;
        for (s, b) in self.al.switches.iter_mut().zip(beta) {
            s.beta.copy_from_slice(b);
        }
        self.cost = self.evaluate_nominal();
    }

    /// Switching-constraint values `g` (m) at the current trajectory, per
    /// constraint and landing foot.
    pub fn switching_values(&mut self) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        for s in &mut self.al.switches {
            let st = self.problem.phases[s.phase].end_state;
            let (q, _) = self.nominal.xs[st].as_slice().split_at(self.problem.nv);
            self.problem.modes[s.mode].contact_positions(q, &mut s.point.pos);
            out.push(
                s.rows
                    .iter()
                    .map(|&r| s.point.pos[r] - self.problem.ground)
                    .collect(),
            );
        }
        out
    }

    /// One augmented-Lagrangian update: `β ← β + σ g`, `σ ← growth σ`.
    pub fn update_multipliers(&mut self) {
        let g = self.switching_values();
        for (s, g) in self.al.switches.iter_mut().zip(&g) {
            for (b, gi) in s.beta.iter_mut().zip(g) {
                *b += self.al.sigma * gi;
            }
        }
        self.al.sigma = (self.al.sigma * self.options.al_growth).min(self.options.al_max_penalty);
        self.cost = self.evaluate_nominal();
    }

    pub(super) fn max_switching(&mut self) -> f64 {
        self.switching_values()
            .iter()
            .flatten()
            .fold(0.0, |a: f64, b| a.max(b.abs()))
    }

    /// Largest inequality and switching violations at the current trajectory
    /// (inequalities include a swing foot's depth below the ground when the
    /// problem has a ground clearance).
    pub fn violations(&mut self) -> (f64, f64) {
        let mut v: f64 = 0.0;
        let nv = self.problem.nv;
        let ground = self.problem.ground;
        let xs = &self.nominal.xs;
        for k in 0..self.problem.nodes.len() {
            if let NodeKind::Running { phase } = self.problem.nodes[k] {
                let at = self.problem.charge(k);
                let (us, ls) = (&self.nominal.us, &self.nominal.ls);
                let (x, u, l) = (xs[k].as_slice(), us[k].as_slice(), ls[k].as_slice());
                v = v.max(self.problem.charged_violation(at, x, u, l));
                let p = &self.problem.phases[phase];
                if self.problem.clearance.is_some() && !p.swing.is_empty() {
                    let robot = self.problem.modes[p.mode].inner_mut();
                    let pos = &mut self.al.clearance.pos;
                    robot.contact_positions(&xs[k].as_slice()[..nv], pos);
                    for &r in &p.swing {
                        v = v.max(ground - pos[r]);
                    }
                }
            }
        }
        let mut s: f64 = 0.0;
        for sw in &mut self.al.switches {
            let st = self.problem.phases[sw.phase].end_state;
            let q = &xs[st].as_slice()[..nv];
            self.problem.modes[sw.mode].contact_positions(q, &mut sw.point.pos);
            for &r in &sw.rows {
                s = s.max((sw.point.pos[r] - self.problem.ground).abs());
            }
        }
        (v, s)
    }

    /// Adds the terminal cost of phase `p` and its switching term at state
    /// `x` into (`vx`, `vxx`).
    pub(super) fn add_terminal(&mut self, p: usize, state: usize) {
        let x = self.nominal.xs[state].as_slice();
        let (vx, vxx) = (&mut self.sweep.vx, &mut self.sweep.vxx);
        let second = self.sweep_mode != crate::SecondOrder::None;
        let at = (Where::End, p, 0);
        self.problem.add_charged_state(at, x, (vx, vxx), second);
        let nv = self.problem.nv;
        let (q, _) = x.split_at(nv);
        let sigma = self.al.sigma;
        for sw in self.al.switches.iter_mut().filter(|s| s.phase == p) {
            let robot = &mut self.problem.modes[sw.mode];
            let pt = &mut sw.point;
            robot.contact_positions(q, &mut pt.pos);
            robot.contact_jacobian(q, pt.jac.as_view_mut());
            for (j, &r) in sw.rows.iter().enumerate() {
                let g = pt.pos[r] - self.problem.ground;
                let w = sw.beta[j] + sigma * g;
                pt.add_height_term(robot, q, r, (w, sigma), vx, vxx);
            }
        }
    }

    /// Terminal value of phase `p` at state `x` (cost + switching AL term).
    pub(super) fn terminal_value(&mut self, p: usize, x_is_trial: bool, state: usize) -> f64 {
        let x = if x_is_trial {
            self.trial.xs[state].as_slice()
        } else {
            self.nominal.xs[state].as_slice()
        };
        let mut c = self.problem.charged_value((Where::End, p, 0), x, &[], &[]);
        let q = &x[..self.problem.nv];
        for sw in self.al.switches.iter_mut().filter(|s| s.phase == p) {
            self.problem.modes[sw.mode].contact_positions(q, &mut sw.point.pos);
            for (j, &r) in sw.rows.iter().enumerate() {
                let g = sw.point.pos[r] - self.problem.ground;
                c += sw.beta[j] * g + 0.5 * self.al.sigma * g * g;
            }
        }
        c
    }
}
