//! A tick: the shift by the elapsed time, the warm start into the new
//! window's solver (built on the offset's first visit), the restart from
//! the measured state, the budgeted iterations and the policy.

use super::{Mpc, MpcError};
use crate::problem::{ShootingProblemError, check_finite};
use crate::solver::DdpSolver;
use rbdgen_runtime::ResidualDerivatives;
use std::time::Instant;

/// What one tick did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// Nodes the window moved by.
    pub shift: usize,
    /// The new window's cycle offset.
    pub offset: usize,
    /// Iterations run (within the budget).
    pub iterations: usize,
    /// Whether an iteration hit the regularization limit (the plan is the
    /// warm start's, or the last accepted step's).
    pub failed: bool,
    /// Whether this tick built the window's solver (its first visit: it
    /// allocated).
    pub built: bool,
    /// The plan's cost after the tick.
    pub cost: f64,
    /// Wall time of the tick, warm start and policy included (s).
    pub seconds: f64,
}

/// Slack on the elapsed time when deciding whether a node has passed (s).
const TIME_EPS: f64 = 1e-9;

/// Source index for target index `k` shifted by `s` in an array whose last
/// valid index is `last`, wrapping back by whole periods `p`: None when
/// the previous period is not in the old window.
fn source(k: usize, s: usize, p: usize, last: usize) -> Option<usize> {
    let sk = k + s;
    if sk <= last {
        return Some(sk);
    }
    let m = (sk - last).div_ceil(p);
    sk.checked_sub(m * p)
}

impl<R: ResidualDerivatives + Clone> Mpc<R> {
    /// One tick: the plan advances by `elapsed` seconds (since the last
    /// tick; whole nodes, the rest carried to the next tick), the window
    /// is warm-started from the last solution and re-solved from the
    /// measured state `x` within the budget; the new policy is in
    /// [`Mpc::policy`]. No allocation once the new offset's window exists.
    pub fn tick(&mut self, x: &[f64], elapsed: f64) -> Result<TickReport, MpcError> {
        let start = Instant::now();
        if !(elapsed >= 0.0 && elapsed.is_finite()) {
            return Err(MpcError::BadElapsed { seconds: elapsed });
        }
        // a bad state is refused before the plan moves
        let nx = self.x0.len();
        let bad = |source| MpcError::Window {
            offset: self.offset,
            source,
        };
        if x.len() != nx {
            return Err(bad(ShootingProblemError::WrongSize {
                what: "the measured state x = [q; v]".into(),
                expected: nx,
                got: x.len(),
            }));
        }
        check_finite("the measured state x", x).map_err(bad)?;
        let (shift, offset, carry) = self.advance(elapsed);
        let old = self.offset;
        let mut built = false;
        if offset != old && self.solvers[offset].is_none() {
            let err = |source| MpcError::Window { offset, source };
            let problem = self.gait.window(offset, self.horizon, x).map_err(err)?;
            self.solvers[offset] = Some(DdpSolver::unstarted(problem, self.options.clone()));
            built = true;
        }
        if offset == old {
            let s = self.solvers[old]
                .as_mut()
                .expect("the current window exists");
            shift_within(s, shift, self.gait.period(), self.horizon);
        } else {
            let mut new = self.solvers[offset].take().expect("built above");
            let prev = self.solvers[old]
                .as_ref()
                .expect("the current window exists");
            copy_shifted(&mut new, prev, shift, self.gait.period(), self.horizon);
            self.solvers[offset] = Some(new);
        }
        self.offset = offset;
        self.carry = carry;
        let solver = self.solvers[offset].as_mut().expect("the window exists");
        solver
            .restart(x)
            .map_err(|source| MpcError::Window { offset, source })?;
        let (mut iterations, mut failed) = (0, false);
        while iterations < self.budget.max_iterations {
            iterations += 1;
            match solver.iterate() {
                Some(change) if change.abs() < self.options.cost_tol => break,
                Some(_) => {}
                None => {
                    failed = true;
                    break;
                }
            }
            if let Some(t) = self.budget.max_seconds
                && start.elapsed().as_secs_f64() >= t
            {
                break;
            }
        }
        let cost = solver.cost();
        self.store_policy();
        Ok(TickReport {
            shift,
            offset,
            iterations,
            failed,
            built,
            cost,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// The nodes `elapsed` (plus the carried time) moves the window by,
    /// the new offset and the time left over: running nodes pass whole;
    /// a touchdown node passes with the running node after it.
    fn advance(&self, elapsed: f64) -> (usize, usize, f64) {
        let mut carry = self.carry + elapsed;
        let (mut shift, mut at) = (0, self.offset);
        loop {
            let skip = usize::from(self.gait.node(at).impact);
            let h = self.gait.node(at + skip).h;
            if carry + TIME_EPS < h {
                break;
            }
            carry -= h;
            shift += skip + 1;
            at += skip + 1;
        }
        (shift, at % self.gait.period(), carry.max(0.0))
    }

    /// Copies the current window's first running node's control, state
    /// and gain into the policy.
    pub(super) fn store_policy(&mut self) {
        let s = self.solvers[self.offset]
            .as_ref()
            .expect("the window exists");
        let k = usize::from(s.node_policy(0).is_none());
        if let Some((u, gain)) = s.node_policy(k) {
            self.u0.copy_from(u);
            self.k0.copy_from(gain);
            self.x0.copy_from(&s.states()[k]);
        }
    }
}

/// The last running node of `s` (the fallback source of a new tail).
fn last_running<R: ResidualDerivatives>(s: &DdpSolver<R>, n: usize) -> Option<usize> {
    (0..n).rev().find(|&k| s.node_policy(k).is_some())
}

/// `new` ← `prev` shifted by `shift` nodes (windows of `n` nodes over a
/// period of `p`): states, controls and gains, the tail from the previous
/// period or the last node; the regularization.
fn copy_shifted<R: ResidualDerivatives>(
    new: &mut DdpSolver<R>,
    prev: &DdpSolver<R>,
    shift: usize,
    p: usize,
    n: usize,
) {
    for k in 0..=n {
        let sk = source(k, shift, p, n).unwrap_or(n);
        new.set_state(k, &prev.states()[sk]);
    }
    let fallback = last_running(prev, n);
    for k in 0..n {
        let sk = source(k, shift, p, n - 1).or(fallback);
        new.copy_node_from(k, sk.map(|sk| (prev, sk)));
    }
    new.set_reg_from(prev);
}

/// The same window shifted in place by a whole number of periods (sources
/// are never behind their targets, so ascending order is safe).
fn shift_within<R: ResidualDerivatives>(s: &mut DdpSolver<R>, shift: usize, p: usize, n: usize) {
    if shift == 0 {
        return;
    }
    for k in 0..=n {
        let sk = source(k, shift, p, n).unwrap_or(n);
        s.copy_state_within(k, sk);
    }
    for k in 0..n {
        if let Some(sk) = source(k, shift, p, n - 1) {
            s.copy_node_within(k, sk);
        }
    }
}
