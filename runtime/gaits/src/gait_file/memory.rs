//! The solver's memory for a gait, estimated from the phase sequence
//! before anything is built, against [`MAX_SOLVER_BYTES`]: every node
//! holds its workspaces (the step's derivatives, the Q-function, the cost
//! derivatives, a rollout's contact dynamics, gains) — a few dozen
//! `nx × nx` blocks, and `nx³` more for `mode = "tensor"` — so a long phase
//! on a 3D robot reaches gigabytes well under [`super::MAX_NODES`].
//!
//! The model, in f64s per node: `24 nx² + 800`, plus `0.8 nx³ + 400` for
//! the tensor mode, counted for every node whatever the file's mode (the
//! command line may switch to `tensor`). Measured with a counting
//! allocator (`tests/gait_memory.rs`: the peak of building, starting and
//! iterating once, as the slope between 20 and 60 knots), ANYmal takes
//! 209 KiB a node (469 KiB in tensor mode; the model: 544 KiB) and the
//! planar quadruped 35 KiB (52; the model: 63).

use super::MAX_SOLVER_BYTES;
use rbdgen_runtime::Robot;

/// The estimated solver bytes of one node of a gait on `robot` (any mode,
/// any contact set: an upper bound of the measured footprint).
pub fn bytes_per_node<R: Robot>(robot: &R) -> f64 {
    let nx = 2.0 * robot.nv() as f64;
    8.0 * (24.0 * nx * nx + 800.0 + 0.8 * nx * nx * nx + 400.0)
}

/// The bytes of a gait's nodes so far.
pub(super) struct Estimate {
    per_node: f64,
    nodes: usize,
}

impl Estimate {
    /// An empty gait on `robot`.
    pub(super) fn new<R: Robot>(robot: &R) -> Estimate {
        Estimate {
            per_node: bytes_per_node(robot),
            nodes: 0,
        }
    }

    /// Adds `nodes` nodes.
    pub(super) fn add(&mut self, nodes: usize) {
        self.nodes += nodes;
    }

    /// The message when the gait is over the budget.
    pub(super) fn over(&self) -> Option<String> {
        let bytes = self.per_node * self.nodes as f64;
        (bytes > MAX_SOLVER_BYTES as f64).then(|| {
            let mib = |b: f64| b / f64::from(1u32 << 20);
            format!(
                "the solver would need about {:.0} MiB for the gait's {} nodes so far (about {:.0} KiB a node on this robot), over the budget of {:.0} MiB (MAX_SOLVER_BYTES): at most {} nodes fit",
                mib(bytes),
                self.nodes,
                self.per_node / 1024.0,
                mib(MAX_SOLVER_BYTES as f64),
                (MAX_SOLVER_BYTES as f64 / self.per_node) as usize
            )
        })
    }
}
