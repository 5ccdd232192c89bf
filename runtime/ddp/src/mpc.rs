//! A receding-horizon MPC over a periodic gait: a window of `N` nodes of
//! the gait's cycle repeated, shifted each tick by the tick's time,
//! warm-started from the previous tick's solution, re-solved from the
//! measured state within a per-tick budget, and the first running node's
//! policy `u = ū₀ + K₀ (x − x̄₀)` handed to the caller.
//!
//! ```text
//! let gait = PeriodicGait::new(robot, phases, |i| phase i)?.with_builder(|g| g.ground_height(z));
//! let mut mpc = Mpc::new(gait, horizon, options, budget, &x0, &u_guess)?;   // solves offset 0
//! loop { let report = mpc.tick(&x_measured, tick_seconds)?; let (u0, x0, k0) = mpc.policy(); … }
//! ```
//!
//! **Windows.** The cycle is a list of phases (each from the gait's
//! factory); its nodes are, per phase, a touchdown impact node when the
//! phase's contacts include one not active in the phase before (cyclically)
//! and then its running nodes: `P` nodes per period. The window at cycle
//! offset `o` is the `N` nodes from `o` on, as a [`ShootingProblem`] whose
//! first phase is cut at the window's start (a window starting at a
//! touchdown starts with its impact node) and last phase at its end.
//!
//! **No allocation per tick after warm-up**: a window's problem and solver
//! are built the first time its offset is visited (at most `P` of them,
//! each kept) and reused on every later visit. A tick copies the previous
//! window's states, controls and feedback gains into the new window
//! shifted by the nodes that passed (node `k` ← node `k + s`, the new tail
//! from the previous period, `k + s − P`, or else from the last node), sets
//! the measured state as `x₀` and linearizes about the copy (as
//! [`DdpSolver::with_guess`]), then runs iterations. Contact forces are
//! recomputed from the copied states; the switching constraints'
//! multipliers are not carried (a tick runs inner iterations only, at the
//! initial penalty).
//!
//! **Limits.** States copied from the previous period are not translated:
//! meant for gaits in place (or references that do not track position).
//! A truncated phase keeps its terms as built for its full length, so
//! per-knot references ([`crate::Target`] per knot) would be misaligned.

mod shift;
mod window;

use crate::problem::{GaitBuilder, Phase, ShootingProblemError};
use crate::solver::{DdpOptions, DdpSolver};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::ResidualDerivatives;

pub use shift::TickReport;
use window::CycleNode;

/// Why an MPC could not be built or ticked.
#[derive(Debug, thiserror::Error)]
pub enum MpcError {
    /// The cycle has no phase.
    #[error("the gait's cycle has no phase")]
    EmptyCycle,
    /// A cycle phase has no running node.
    #[error(
        "phase {index} ('{name}') of the cycle has no knots: every cycle phase needs at least one"
    )]
    NoKnots {
        /// The phase's index in the cycle.
        index: usize,
        /// Its name.
        name: String,
    },
    /// A cycle phase's time step is not positive and finite.
    #[error(
        "phase {index} ('{name}') of the cycle has time step {h}: it must be positive and finite"
    )]
    BadStep {
        /// The phase's index in the cycle.
        index: usize,
        /// Its name.
        name: String,
        /// The step.
        h: f64,
    },
    /// The horizon has no node.
    #[error("the horizon has 0 nodes: it needs at least 1")]
    EmptyHorizon,
    /// The tick's elapsed time is negative or not finite.
    #[error("a tick's elapsed time is {seconds} s: it must be finite and not negative")]
    BadElapsed {
        /// The elapsed time given.
        seconds: f64,
    },
    /// Building or starting a window's problem failed.
    #[error("the window at cycle offset {offset}: {source}")]
    Window {
        /// The window's cycle offset (node).
        offset: usize,
        /// Why.
        source: ShootingProblemError,
    },
}

/// Builds a phase of the cycle by its index (called again for every
/// window that holds it: phases own their cost terms).
type Factory = Box<dyn Fn(usize) -> Phase + Send>;
/// Sets the window builders' gait-wide options (ground height, clearance…).
type Configure = Box<dyn Fn(GaitBuilder) -> GaitBuilder + Send>;

/// A periodic gait: a cycle of phases, repeated without end, each phase
/// built by a factory (its costs), on a robot. See the module docs.
pub struct PeriodicGait<R> {
    robot: R,
    factory: Factory,
    configure: Configure,
    /// Each cycle phase's contacts and running knots.
    contacts: Vec<Vec<String>>,
    knots: Vec<usize>,
    /// One period's nodes.
    nodes: Vec<CycleNode>,
}

impl<R> std::fmt::Debug for PeriodicGait<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PeriodicGait")
            .field("contacts", &self.contacts)
            .field("knots", &self.knots)
            .field("period", &self.nodes.len())
            .finish_non_exhaustive()
    }
}

impl<R: ResidualDerivatives + Clone> PeriodicGait<R> {
    /// The cycle of `phases` phases, phase `i` as `factory(i)` builds it
    /// (its contacts, knots and step define the cycle; every window calls
    /// the factory again and cuts the knots).
    pub fn new(
        robot: R,
        phases: usize,
        factory: impl Fn(usize) -> Phase + Send + 'static,
    ) -> Result<Self, MpcError> {
        if phases == 0 {
            return Err(MpcError::EmptyCycle);
        }
        let built: Vec<Phase> = (0..phases).map(&factory).collect();
        for (index, p) in built.iter().enumerate() {
            if p.knots == 0 {
                return Err(MpcError::NoKnots {
                    index,
                    name: p.name.clone(),
                });
            }
            if !(p.h > 0.0 && p.h.is_finite()) {
                return Err(MpcError::BadStep {
                    index,
                    name: p.name.clone(),
                    h: p.h,
                });
            }
        }
        let nodes = window::cycle_nodes(&built);
        Ok(PeriodicGait {
            robot,
            factory: Box::new(factory),
            configure: Box::new(|g| g),
            contacts: built.iter().map(|p| p.contacts.clone()).collect(),
            knots: built.iter().map(|p| p.knots).collect(),
            nodes,
        })
    }

    /// Sets the gait-wide options of every window's [`GaitBuilder`] (e.g.
    /// `|g| g.ground_height(z)`; initial contacts are the window's own).
    pub fn with_builder(
        mut self,
        configure: impl Fn(GaitBuilder) -> GaitBuilder + Send + 'static,
    ) -> Self {
        self.configure = Box::new(configure);
        self
    }

    /// Nodes per period `P` (impact nodes included).
    pub fn period(&self) -> usize {
        self.nodes.len()
    }

    /// Seconds per period.
    pub fn period_seconds(&self) -> f64 {
        self.nodes.iter().map(|n| n.h).sum()
    }
}

/// What a tick may spend.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickBudget {
    /// Iterations per tick at most (0: the warm start's policy as it is).
    pub max_iterations: usize,
    /// Stop iterating once a tick has taken this long (s), checked after
    /// each iteration; `None`: iterations only.
    pub max_seconds: Option<f64>,
}

/// The receding-horizon controller: the gait, one solver per visited cycle
/// offset, the current offset, and the last tick's policy.
pub struct Mpc<R> {
    gait: PeriodicGait<R>,
    horizon: usize,
    options: DdpOptions,
    budget: TickBudget,
    solvers: Vec<Option<DdpSolver<R>>>,
    offset: usize,
    /// Time into the current first node not yet shifted past (s).
    carry: f64,
    u0: DVector<f64>,
    x0: DVector<f64>,
    k0: DMatrix<f64>,
}

impl<R> std::fmt::Debug for Mpc<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpc")
            .field("gait", &self.gait)
            .field("horizon", &self.horizon)
            .field("offset", &self.offset)
            .finish_non_exhaustive()
    }
}

impl<R: ResidualDerivatives + Clone> Mpc<R> {
    /// An MPC of `horizon` nodes over `gait`, starting at cycle offset 0
    /// from `x0`: the first window is solved from `x0` at every node and
    /// `u_guess` at every running node (up to `options.max_iterations`
    /// iterations, [`DdpSolver::solve_inner`]; allocations allowed), and
    /// its policy is ready.
    pub fn new(
        gait: PeriodicGait<R>,
        horizon: usize,
        options: DdpOptions,
        budget: TickBudget,
        x0: &[f64],
        u_guess: &[f64],
    ) -> Result<Self, MpcError> {
        if horizon == 0 {
            return Err(MpcError::EmptyHorizon);
        }
        let err = |source| MpcError::Window { offset: 0, source };
        let problem = gait.window(0, horizon, x0).map_err(err)?;
        let (nv, nu) = (problem.nv(), problem.nu());
        let running = problem
            .nodes()
            .iter()
            .filter(|n| matches!(n, crate::NodeKind::Running { .. }))
            .count();
        let xs = vec![DVector::from_column_slice(x0); horizon + 1];
        if u_guess.len() != nu {
            return Err(err(ShootingProblemError::WrongSize {
                what: "the control guess u_guess".into(),
                expected: nu,
                got: u_guess.len(),
            }));
        }
        let us = vec![DVector::from_column_slice(u_guess); running];
        let mut solver = DdpSolver::with_guess(problem, options.clone(), &xs, &us).map_err(err)?;
        // inner iterations only, as every tick (no multiplier updates)
        solver.solve_inner(options.max_iterations);
        let mut solvers: Vec<Option<DdpSolver<R>>> = (0..gait.period()).map(|_| None).collect();
        solvers[0] = Some(solver);
        let mut mpc = Mpc {
            gait,
            horizon,
            options,
            budget,
            solvers,
            offset: 0,
            carry: 0.0,
            u0: DVector::zeros(nu),
            x0: DVector::zeros(2 * nv),
            k0: DMatrix::zeros(nu, 2 * nv),
        };
        mpc.store_policy();
        Ok(mpc)
    }

    /// The last tick's policy `(ū₀, x̄₀, K₀)`: `u = ū₀ + K₀ (x − x̄₀)` (the
    /// window's first running node: node 0, or 1 after a touchdown node).
    pub fn policy(&self) -> (&[f64], &[f64], &DMatrix<f64>) {
        (self.u0.as_slice(), self.x0.as_slice(), &self.k0)
    }

    /// The current window's solver (its trajectory is the current plan).
    pub fn solver(&self) -> &DdpSolver<R> {
        self.solvers[self.offset]
            .as_ref()
            .expect("the current offset's solver exists")
    }

    /// The current window's offset in the cycle (node).
    pub fn offset(&self) -> usize {
        self.offset
    }

    /// The gait.
    pub fn gait(&self) -> &PeriodicGait<R> {
        &self.gait
    }

    /// Windows built so far (at most the period).
    pub fn windows_built(&self) -> usize {
        self.solvers.iter().filter(|s| s.is_some()).count()
    }

    /// The per-tick budget (may be changed between ticks).
    pub fn budget_mut(&mut self) -> &mut TickBudget {
        &mut self.budget
    }
}
