//! The solver's memory for a gait, estimated from the phase sequence
//! before anything is built, against [`MAX_SOLVER_BYTES`]: every node
//! holds its workspaces (the step's derivatives, the Q-function, the cost
//! derivatives, a rollout's contact dynamics, gains), a few `nx × nx`
//! matrices and `nv × nv × nv` second-order blocks, so a long phase on a
//! 3D robot reaches gigabytes well under [`super::MAX_NODES`]. The per-node
//! figures were measured with a counting allocator (the peak of building
//! the problem, the solver and one iteration, by mode) on the planar
//! quadruped, the Mini Cheetah and ANYmal, and the model below bounds them
//! from above (`docs/gait-file.md`, Limits).

use super::MAX_SOLVER_BYTES;
use rbdgen_runtime::Robot;

/// A running node's bytes: `8 (A nx² + B nv³ + C (nv + r)² + D nx nu) + E`
/// for `r` contact rows.
const A: f64 = 40.0;
const B: f64 = 8.0;
const C: f64 = 8.0;
const D: f64 = 8.0;
const E: f64 = 4096.0;

/// The bytes of a gait's nodes so far.
pub(super) struct Estimate {
    nv: f64,
    nu: f64,
    rows: Vec<usize>,
    bytes: f64,
    nodes: usize,
}

impl Estimate {
    /// An empty gait on `robot`.
    pub(super) fn new<R: Robot>(robot: &R) -> Estimate {
        Estimate {
            nv: robot.nv() as f64,
            nu: robot.actuated().len() as f64,
            rows: robot.contacts().iter().map(|c| c.axes.count()).collect(),
            bytes: 0.0,
            nodes: 0,
        }
    }

    /// The bytes of one node with the contacts `set` (robot indices).
    pub(super) fn per_node(&self, set: &[usize]) -> f64 {
        let r: usize = set.iter().filter_map(|&c| self.rows.get(c)).sum();
        let (nv, nx) = (self.nv, 2.0 * self.nv);
        let r = r as f64;
        8.0 * (A * nx * nx + B * nv * nv * nv + C * (nv + r) * (nv + r) + D * nx * self.nu) + E
    }

    /// Adds a phase of `knots` running nodes on `set`, after a touchdown
    /// node if `impact`.
    pub(super) fn add(&mut self, set: &[usize], knots: usize, impact: bool) {
        let n = knots + usize::from(impact);
        self.bytes += n as f64 * self.per_node(set);
        self.nodes += n;
    }

    /// The message when the gait is over the budget.
    pub(super) fn over(&self) -> Option<String> {
        (self.bytes > MAX_SOLVER_BYTES as f64).then(|| {
            let mib = |b: f64| b / f64::from(1u32 << 20);
            format!(
                "the solver would need about {:.0} MiB for the gait's {} nodes so far (about {:.0} KiB a node on this robot), over the budget of {:.0} MiB (MAX_SOLVER_BYTES)",
                mib(self.bytes),
                self.nodes,
                self.bytes / self.nodes.max(1) as f64 / 1024.0,
                mib(MAX_SOLVER_BYTES as f64)
            )
        })
    }
}
