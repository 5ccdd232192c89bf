//! The forward sweep: rollouts `u = ū + α k + K (x̂ - x̄)` through the
//! hybrid dynamics with their cost (multiple shooting: `x̂_(k+1) = f(x̂_k,
//! û_k) - (1 - α) f̄_k`), the line search over `α`, acceptance of a trial
//! trajectory, and the nominal's evaluation and linearization.

use super::constraints::clearance_value;
use super::{DdpSolver, NodeWork};
use crate::problem::{NodeKind, ShootingProblemError};
use rbdgen_runtime::{ResidualDerivatives, Robot};

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// The line search of one iteration after a successful backward sweep:
    /// `α = 1, ½, ¼, …` down to `alpha_min`, the first step whose cost
    /// drops by `armijo · |ΔV(α)|` (or, from an infeasible guess, the best
    /// finite one, rolled out again so the trial buffers hold it; across
    /// gaps, a step expected to raise the cost is accepted when it rises by
    /// at most `accept_increase` times that). The accepted `(α, cost)`, or
    /// None; `rollouts` counts the rollouts.
    pub(super) fn line_search(&mut self, rollouts: &mut usize) -> Option<(f64, f64)> {
        let mut alpha = 1.0;
        let infeasible = self.first_infeasible;
        let gapped = self.gapped();
        let mut best: Option<(f64, f64)> = None;
        while alpha >= self.options.alpha_min {
            *rollouts += 1;
            if let Some(c) = self.rollout(alpha) {
                if infeasible {
                    if best.is_none_or(|(_, b)| c < b) {
                        best = Some((alpha, c));
                    }
                } else {
                    let expected = alpha * self.sweep.dv1 + alpha * alpha * self.sweep.dv2;
                    let ok = if expected < 0.0 {
                        c - self.cost <= self.options.armijo * expected
                    } else if gapped {
                        c - self.cost <= self.options.accept_increase * expected
                    } else {
                        c < self.cost
                    };
                    if ok {
                        best = Some((alpha, c));
                        break;
                    }
                }
            }
            alpha *= 0.5;
        }
        if infeasible && let Some((a, _)) = best {
            // redo the best rollout so the trial buffers hold it
            let _ = self.rollout(a);
        }
        best
    }

    /// Rolls out `u = ū + α k + K (x̂ - x̄)` into the trial buffers; the
    /// total cost, or None if the dynamics failed or a value is not finite.
    pub(super) fn rollout(&mut self, alpha: f64) -> Option<f64> {
        let nv = self.problem.nv;
        let nx = 2 * nv;
        self.trial.xs[0].copy_from(&self.problem.x0);
        let mut cost = 0.0;
        // multiple shooting: a step α leaves (1 - α) of each gap
        let gapped = self.gapped();
        for k in 0..self.nodes.len() {
            let (xt, ut, lt) = (&mut self.trial.xs, &mut self.trial.us, &mut self.trial.ls);
            match &mut self.nodes[k] {
                NodeWork::Running { phase, work: w } => {
                    let p = &self.problem.phases[*phase];
                    let robot = &mut self.problem.modes[p.mode];
                    let (xk, xbar) = (&xt[k], &self.nominal.xs[k]);
                    for (d, (a, b)) in self.dx.iter_mut().zip(xk.iter().zip(xbar.iter())) {
                        *d = a - b;
                    }
                    let u = &mut ut[k];
                    for i in 0..u.len() {
                        let mut s = self.nominal.us[k][i] + alpha * w.k[i];
                        for j in 0..nx {
                            s += w.gain[(i, j)] * self.dx[j];
                        }
                        u[i] = s;
                    }
                    self.tau.fill(0.0);
                    for (i, &a) in robot.actuated().iter().enumerate() {
                        self.tau[a] = u[i];
                    }
                    let (q, v) = xt[k].as_slice().split_at(nv);
                    if w.trial.forward(robot, q, v, self.tau.as_slice()).is_err() {
                        return None;
                    }
                    let (lo, hi) = xt.split_at_mut(k + 1);
                    let (x, xn) = (&lo[k], &mut hi[0]);
                    let (q, v) = x.as_slice().split_at(nv);
                    let qdd = w.trial.qdd.as_slice();
                    if p.integrator
                        .advance(p.h, q, v, qdd, xn.as_mut_slice())
                        .is_err()
                    {
                        return None;
                    }
                    if gapped {
                        xn.axpy(alpha - 1.0, &self.gaps[k], 1.0);
                    }
                    lt[k].copy_from(&w.trial.lambda);
                    let (h, at) = (p.h, self.problem.charge(k));
                    let (xs, us, ls) = (x.as_slice(), u.as_slice(), lt[k].as_slice());
                    cost += h * self.problem.charged_value(at, xs, us, ls);
                    if let Some(c) = self.problem.clearance {
                        let p = &self.problem.phases[*phase];
                        cost += p.h
                            * clearance_value(
                                self.problem.modes[p.mode].inner_mut(),
                                c,
                                self.problem.ground,
                                &p.swing,
                                &x.as_slice()[..nv],
                                &mut self.al.clearance.pos,
                            );
                    }
                }
                NodeWork::Impact { work: w, .. } => {
                    let robot = &mut self.problem.modes[self.problem.node_mode[k]];
                    let (q, v) = xt[k].as_slice().split_at(nv);
                    if w.trial.impact(robot, q, v).is_err() {
                        return None;
                    }
                    let (lo, hi) = xt.split_at_mut(k + 1);
                    let (x, xn) = (&lo[k], &mut hi[0]);
                    for i in 0..nv {
                        xn[i] = x[i];
                        xn[nv + i] = w.trial.v_plus[i];
                    }
                    if gapped {
                        xn.axpy(alpha - 1.0, &self.gaps[k], 1.0);
                    }
                    lt[k].copy_from(&w.trial.impulse);
                    let at = self.problem.charge(k);
                    cost += self.problem.charged_value(at, x.as_slice(), &[], &[]);
                }
            }
            if let Some(p) = self.terminal_at[k + 1] {
                cost += self.terminal_value(p, true, k + 1);
            }
            if !self.trial.xs[k + 1].iter().all(|v| v.is_finite()) {
                return None;
            }
        }
        cost.is_finite().then_some(cost)
    }

    /// Makes the trial trajectory the nominal and computes its derivatives
    /// (the rollout's solved dynamics are swapped in, not recomputed).
    pub(super) fn accept(&mut self) {
        std::mem::swap(&mut self.nominal, &mut self.trial);
        for (k, node) in self.nodes.iter_mut().enumerate() {
            let robot = &mut self.problem.modes[self.problem.node_mode[k]];
            let x = self.nominal.xs[k].as_slice();
            match node {
                NodeWork::Running { work: w, .. } => {
                    std::mem::swap(&mut w.step.partials.dynamics, &mut w.trial);
                    w.step.step_solved(robot, x, self.nominal.us[k].as_slice());
                }
                NodeWork::Impact { work: w, .. } => {
                    std::mem::swap(&mut w.step.partials.dynamics, &mut w.trial);
                    w.step.step_solved(robot, x);
                }
            }
        }
        self.update_gaps();
    }

    /// The rollout of the initial controls (α = 0 with zero gains).
    pub(super) fn initial_rollout(&mut self) -> Result<(), ShootingProblemError> {
        // zero gains: u = ū
        for w in &mut self.nodes {
            if let NodeWork::Running { work: w, .. } = w {
                w.k.fill(0.0);
                w.gain.fill(0.0);
            }
        }
        match self.rollout(0.0) {
            Some(c) => {
                self.accept();
                self.cost = c;
                Ok(())
            }
            None => Err(self.diagnose_rollout()),
        }
    }

    /// Finds the first node where the initial rollout fails and says why.
    fn diagnose_rollout(&mut self) -> ShootingProblemError {
        let nv = self.problem.nv;
        for k in 0..self.nodes.len() {
            let phase = self.nodes[k].phase();
            let name = self.problem.phases[phase].name.clone();
            let robot = &mut self.problem.modes[self.problem.node_mode[k]];
            let (q, v) = self.trial.xs[k].as_slice().split_at(nv);
            let res = match &mut self.nodes[k] {
                NodeWork::Running { work: w, .. } => {
                    self.tau.fill(0.0);
                    for (i, &a) in robot.actuated().iter().enumerate() {
                        self.tau[a] = self.nominal.us[k][i];
                    }
                    w.trial.forward(robot, q, v, self.tau.as_slice())
                }
                NodeWork::Impact { work: w, .. } => w.trial.impact(robot, q, v),
            };
            if let Err(source) = res {
                return ShootingProblemError::Dynamics {
                    node: k,
                    phase: name,
                    source,
                };
            }
            let next = &self.trial.xs[k + 1];
            if !next.iter().all(|v| v.is_finite()) {
                return ShootingProblemError::NotFinite {
                    what: format!(
                        "the rollout of the initial controls (state {} in phase '{name}': the motion diverged)",
                        k + 1
                    ),
                    index: next.iter().position(|v| !v.is_finite()).unwrap_or(0),
                    value: f64::NAN,
                };
            }
        }
        ShootingProblemError::NotFinite {
            what: "the cost of the initial rollout".into(),
            index: 0,
            value: f64::NAN,
        }
    }

    /// Derivatives (and forces) at a given, possibly inconsistent, guess.
    pub(super) fn differentiate_guess(&mut self) -> Result<(), ShootingProblemError> {
        for k in 0..self.nodes.len() {
            let phase = self.nodes[k].phase();
            let robot = &mut self.problem.modes[self.problem.node_mode[k]];
            let x = self.nominal.xs[k].as_slice();
            let res = match &mut self.nodes[k] {
                NodeWork::Running { work: w, .. } => {
                    let r = w.step.step(robot, x, self.nominal.us[k].as_slice());
                    self.nominal.ls[k].copy_from(&w.step.partials.dynamics.lambda);
                    r
                }
                NodeWork::Impact { work: w, .. } => {
                    let r = w.step.step(robot, x);
                    self.nominal.ls[k].copy_from(&w.step.partials.dynamics.impulse);
                    r
                }
            };
            if let Err(source) = res {
                return Err(ShootingProblemError::Dynamics {
                    node: k,
                    phase: self.problem.phases[phase].name.clone(),
                    source,
                });
            }
        }
        self.update_gaps();
        Ok(())
    }

    /// Total cost of the nominal trajectory: the running nodes' terms
    /// (integrated) and clearance, then the touchdown nodes', then the end
    /// states' (with the switching terms).
    pub(super) fn evaluate_nominal(&mut self) -> f64 {
        let mut c = 0.0;
        for k in 0..self.problem.nodes.len() {
            if let NodeKind::Running { phase } = self.problem.nodes[k] {
                let at = self.problem.charge(k);
                let n = &self.nominal;
                let (x, u, l) = (n.xs[k].as_slice(), n.us[k].as_slice(), n.ls[k].as_slice());
                let h = self.problem.phases[phase].h;
                c += h * self.problem.charged_value(at, x, u, l);
                if let Some(cl) = self.problem.clearance {
                    let p = &self.problem.phases[phase];
                    c += p.h
                        * clearance_value(
                            self.problem.modes[p.mode].inner_mut(),
                            cl,
                            self.problem.ground,
                            &p.swing,
                            &x[..self.problem.nv],
                            &mut self.al.clearance.pos,
                        );
                }
            }
        }
        for k in 0..self.problem.nodes.len() {
            if let NodeKind::Impact { .. } = self.problem.nodes[k] {
                let at = self.problem.charge(k);
                c += self
                    .problem
                    .charged_value(at, self.nominal.xs[k].as_slice(), &[], &[]);
            }
        }
        for k in 0..=self.problem.nodes.len() {
            if let Some(p) = self.terminal_at[k] {
                c += self.terminal_value(p, false, k);
            }
        }
        c
    }
}
