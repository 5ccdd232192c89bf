//! The physical checks of a solved gait on any robot (the Mini Cheetah's
//! `physical_checks` for every contact layout): swing feet above the
//! ground, stance forces pushing and inside the friction pyramid, every
//! state and force finite.

use nalgebra::DVector;
use rbdgen_ddp::problem::{NodeKind, ShootingProblem};
use rbdgen_runtime::ResidualDerivatives;

/// What [`physical_checks`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalChecks {
    /// The lowest height above the ground of a contact not in the node's
    /// mode, over every state (m; negative = penetration; `+∞` if no foot
    /// ever swings).
    pub lowest_swing: f64,
    /// The largest `max(|λ_x|, |λ_y|) / λ_z` over the stance forces
    /// (contacts with a z axis; 0 if none).
    pub friction_ratio: f64,
    /// The smallest normal force `λ_z` (N; `+∞` if none).
    pub min_normal: f64,
    /// Every state and force is finite.
    pub finite: bool,
}

impl PhysicalChecks {
    /// Whether the motion is physical: finite, no swing foot below the
    /// ground by more than `tol` m, normal forces above `-tol` N and the
    /// forces inside the pyramid of `mu` (with `tol` slack).
    pub fn pass(&self, mu: f64, tol: f64) -> bool {
        self.finite
            && self.lowest_swing >= -tol
            && self.min_normal >= -tol
            && self.friction_ratio <= mu + tol
    }
}

/// The checks of states `xs` (one per state) and forces `forces` (one per
/// node, in the node's mode rows) on `problem`.
pub fn physical_checks<R: ResidualDerivatives + Clone>(
    problem: &mut ShootingProblem<R>,
    xs: &[DVector<f64>],
    forces: &[DVector<f64>],
) -> PhysicalChecks {
    let nv = problem.nv();
    let nodes = problem.nodes().to_vec();
    let ground = problem.ground_height();
    let mut out = PhysicalChecks {
        lowest_swing: f64::INFINITY,
        friction_ratio: 0.0,
        min_normal: f64::INFINITY,
        finite: xs
            .iter()
            .chain(forces)
            .all(|v| v.iter().all(|x| x.is_finite())),
    };
    let mut full = problem.phase_robot(0).inner().clone();
    let mut p = vec![0.0; full.contact_rows()];
    let all = full.contacts().to_vec();
    for (k, node) in nodes.iter().enumerate() {
        let Some(x) = xs.get(k) else { break };
        let active: Vec<String> = problem
            .phase_contacts(node.phase())
            .iter()
            .map(|c| c.name.clone())
            .collect();
        full.contact_positions(&x.as_slice()[..nv], &mut p);
        let mut row0 = 0;
        for c in &all {
            if let Some(z) = c.axes.indices().position(|a| a == 2)
                && !active.contains(&c.name)
            {
                out.lowest_swing = out.lowest_swing.min(p[row0 + z] - ground);
            }
            row0 += c.axes.count();
        }
        if let (NodeKind::Running { .. }, Some(l)) = (node, forces.get(k)) {
            let mut row = 0;
            for c in problem.phase_contacts(node.phase()) {
                let axes: Vec<usize> = c.axes.indices().collect();
                let f = |a: usize| axes.iter().position(|&b| b == a).map(|i| l[row + i]);
                if let Some(fz) = f(2) {
                    out.min_normal = out.min_normal.min(fz);
                    let ft = f(0).unwrap_or(0.0).abs().max(f(1).unwrap_or(0.0).abs());
                    if fz > 0.0 {
                        out.friction_ratio = out.friction_ratio.max(ft / fz);
                    } else if ft > 0.0 {
                        out.friction_ratio = f64::INFINITY;
                    }
                }
                row += axes.len();
            }
        }
    }
    out
}
