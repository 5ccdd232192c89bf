//! The cycle's node layout and a window's problem: the `N` nodes from a
//! cycle offset on, as phases cut at both ends.

use super::PeriodicGait;
use crate::problem::{Phase, ShootingProblem, ShootingProblemError};
use rbdgen_runtime::ResidualDerivatives;

/// One node of the cycle: its phase, whether it is the phase's touchdown
/// impact, its knot within the phase (0 at the impact), its time step (0
/// at the impact).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct CycleNode {
    pub phase: usize,
    pub impact: bool,
    pub knot: usize,
    pub h: f64,
}

/// One period's nodes: per phase, an impact node when it adds a contact
/// to the phase before it (cyclically), then its running nodes.
pub(super) fn cycle_nodes(phases: &[Phase]) -> Vec<CycleNode> {
    let n = phases.len();
    let mut nodes = Vec::new();
    for (i, p) in phases.iter().enumerate() {
        let prev = &phases[(i + n - 1) % n];
        if p.contacts.iter().any(|c| !prev.contacts.contains(c)) {
            nodes.push(CycleNode {
                phase: i,
                impact: true,
                knot: 0,
                h: 0.0,
            });
        }
        for knot in 0..p.knots {
            nodes.push(CycleNode {
                phase: i,
                impact: false,
                knot,
                h: p.h,
            });
        }
    }
    nodes
}

impl<R: ResidualDerivatives + Clone> PeriodicGait<R> {
    /// Cycle node `i` (any index, taken modulo the period).
    pub(super) fn node(&self, i: usize) -> CycleNode {
        self.nodes[i % self.nodes.len()]
    }

    /// The window of `n` nodes from cycle offset `offset`, from `x0`.
    pub(super) fn window(
        &self,
        offset: usize,
        n: usize,
        x0: &[f64],
    ) -> Result<ShootingProblem<R>, ShootingProblemError> {
        let np = self.knots.len();
        let first = self.node(offset);
        let initial = if first.impact {
            &self.contacts[(first.phase + np - 1) % np]
        } else {
            &self.contacts[first.phase]
        };
        let initial: Vec<&str> = initial.iter().map(|s| s.as_str()).collect();
        let mut g = (self.configure)(crate::GaitBuilder::new()).initial_contacts(&initial);
        let (mut left, mut i) = (n, offset);
        while left > 0 {
            let node = self.node(i);
            let knots = self.knots[node.phase];
            let avail = if node.impact {
                1 + knots
            } else {
                knots - node.knot
            };
            let take = avail.min(left);
            let mut p = (self.factory)(node.phase);
            p.knots = if node.impact { take - 1 } else { take };
            g = g.phase(p);
            left -= take;
            i += take;
        }
        g.build(self.robot.clone(), x0)
    }
}
