//! Hybrid-systems DDP on rbdgen's contact dynamics: the seed paper's
//! optimizer (HSDDP with the tensor-free second-order terms), in the shape
//! DDP users know from Crocoddyl.
//!
//! * [`GaitBuilder`] → [`ShootingProblem`]: phases (a contact mode held for
//!   some knots, with one list of cost terms) become running nodes and
//!   touchdown impact nodes, one [`rbdgen_runtime::ContactSubset`] robot per
//!   mode.
//! * [`costs`]: one cost model. Every term is a [`Cost`] (value, exact
//!   derivatives into [`CostDerivatives`], violation, check) over one
//!   node's [`NodeData`]; the ready-made ones are [`CostTerm`]s — a
//!   [`Residual`] through an [`Activation`] with a weight and an optional
//!   per-knot [`Target`] (Crocoddyl's `CostModelResidual`) — built by
//!   [`Quadratic`] (a [`Selector`] of `x`, `u` or `λ`), [`TorqueLimits`]
//!   and [`FrictionCone`] ([`RelaxedBarrier`]s), [`LinearFrictionCone`]
//!   ([`QuadraticBarrier`]), [`StateBounds`], [`FreeFlyerStateReg`] and
//!   [`TaskTerm`] (a frame's position or velocity or the CoM, per-knot
//!   [`Target`]s). A [`Phase`] charges each term at its running nodes,
//!   its touchdown node or its end state ([`Where`]); [`CostSum`] is a
//!   list of terms.
//! * [`EulerStep`], [`ImpactStep`]: the nodes' dynamics and their first and
//!   contracted second derivatives; [`QExpansion`]: one running node's
//!   Q-function.
//! * [`DdpSolver`] ([`solver`]): the outer loop (augmented-Lagrangian
//!   updates, iterations, stopping) apart from the sweeps
//!   (`solver/backward.rs`, `solver/forward.rs`), the switching constraints
//!   (`solver/constraints.rs`) and the report ([`IterationStats`],
//!   [`SolveReport`], [`Termination`]).
//! * [`Mpc`] ([`mpc`]): a receding horizon over a [`PeriodicGait`] (a
//!   cycle of phases repeated): windows shifted by each tick's time,
//!   warm-started from the last solution (states, controls, gains), solved
//!   from the measured state within a [`TickBudget`], the first node's
//!   policy `u = ū₀ + K₀ (x − x̄₀)` for the caller's plant.
//! * [`math`]: the closed forms steps and costs share, written once over a
//!   [`math::Real`] scalar: forward-mode jets ([`math::Jet`], [`math::Dual`])
//!   and the floating root's Z-Y-X Euler angles ([`math::zyx`]: rotation,
//!   quaternion, rates ↔ body angular velocity).
//! * [`check`]: whether a problem's quadratic model matches its rollouts
//!   to second order (exact derivatives of user terms).
//!
//! # Architecture Invariant
//!
//! Built on `rbdgen-runtime` alone (plus nalgebra and thiserror): the
//! optimizer sees a robot only through the runtime's `Robot`,
//! `Derivatives` and `ResidualDerivatives` traits, so a generated robot, the
//! generic backend and a contact subset of either solve the same problem.
//! The dynamics core never depends on this crate. After [`DdpSolver::new`]
//! an iteration does not allocate; the current trajectory is always the best
//! accepted one and finite; the three [`SecondOrder`] modes share every line
//! but the second-order terms. An [`Mpc`] tick does not allocate once its
//! window's solver exists (each cycle offset's is built on its first visit).
//!
//! # API Boundary
//!
//! [`GaitBuilder`], [`Phase`], the cost traits ([`Cost`], [`Residual`],
//! [`Activation`]) and [`DdpSolver`]'s `new` / `with_guess` / `solve` /
//! `iterate` and accessors, and [`Mpc`]'s `new` / `tick` / `policy`, are the interface; a program that prints tables,
//! writes files or draws figures (the `rbdgen` CLI) is a client of it and
//! holds no problem definition. Ready-made gaits and gait files are a
//! client crate too (`rbdgen-gaits`). Errors are typed ([`ShootingProblemError`],
//! [`CostError`], [`QError`], [`MpcError`]); nothing here panics on user input.
//!
//! # Example
//!
//! ```
//! use rbdgen_ddp::{Quadratic, CostSum, DdpOptions, DdpSolver, GaitBuilder, Phase, Selector};
//! # fn demo<R: rbdgen_runtime::ResidualDerivatives + Clone>(robot: R, x0: &[f64]) {
//! let nx = x0.len();
//! let nu = robot.actuated().len();
//! let cost = CostSum::new()
//!     .with(Quadratic::new(Selector::State, x0, &vec![1.0; nx]))
//!     .with(Quadratic::new(Selector::Control, &vec![0.0; nu], &vec![0.01; nu]));
//! let problem = GaitBuilder::new()
//!     .phase(Phase::new("flight", &[], 20, 1e-3).cost(cost))
//!     .build(robot, x0)
//!     .expect("a valid problem");
//! let mut solver = DdpSolver::new(problem, DdpOptions::default(), &vec![nalgebra::DVector::zeros(nu); 20])
//!     .expect("a finite rollout");
//! let report = solver.solve();
//! # let _ = report;
//! # }
//! ```
//!
//! A complete, run example with a generated robot is in the `rbdgen` crate's
//! documentation.

pub mod check;
pub mod costs;
pub mod math;
pub mod mpc;
pub mod problem;
pub mod qfunction;
pub mod solver;
pub mod steps;

pub use costs::{
    Activation, ConeFacets, Cost, CostDerivatives, CostError, CostSum, CostTerm, FreeFlyerResidual,
    FreeFlyerStateReg, FrictionCone, FrictionFaces, HessianKind, IntoCost, Jacobians,
    LinearFrictionCone, NodeData, NodeDims, NodeKinematics, Quadratic, QuadraticBarrier, Reads,
    RelaxedBarrier, RelaxedBounds, Residual, Select, Selector, Sizes, StateBounds, Target,
    TaskCurvature, TaskQuantity, TaskResidual, TaskTerm, TorqueLimits, WeightedSquare, Where,
};
pub use mpc::{Mpc, MpcError, PeriodicGait, TickBudget, TickReport};
pub use problem::{
    Clearance, GaitBuilder, NodeKind, Phase, PhaseTerm, ShootingProblem, ShootingProblemError,
};
pub use qfunction::{QError, QExpansion, SecondOrder};
pub use solver::{
    DdpOptions, DdpSolver, IterationStats, RegSchedule, SecondOrderGate, Shooting, SolveReport,
    Termination,
};
pub use steps::{EulerStep, ImpactStep, Integrator};
