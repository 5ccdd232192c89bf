//! The gait file's TOML schema (format 1), as serde reads it: every table
//! refuses unknown keys; values whose meaning depends on the robot keep
//! their spans for the errors of the build step. `docs/gait-file.md`
//! documents every key.

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// A whole gait file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The format version (1).
    pub format: Spanned<i64>,
    /// The robot the file is written for (checked against the one given).
    #[serde(default)]
    pub robot: Option<Spanned<String>>,
    /// A title for tables.
    #[serde(default)]
    pub title: Option<String>,
    /// The initial state.
    pub initial: Initial,
    /// The ground and the swing feet's clearance.
    #[serde(default)]
    pub ground: Ground,
    /// The state reference of the state costs.
    #[serde(default)]
    pub reference: StateReference,
    /// The cost terms every phase carries.
    #[serde(default)]
    pub costs: Costs,
    /// The phases in time order.
    #[serde(default)]
    pub phases: Option<Spanned<Vec<PhaseSpec>>>,
    /// The initial control guess.
    #[serde(default)]
    pub warm_start: WarmStart,
    /// Crocoddyl's task-space references (CoM and swing feet).
    #[serde(default)]
    pub tracking: Option<Spanned<TrackingSpec>>,
    /// Solver options.
    #[serde(default)]
    pub solver: Solver,
}

/// A vector by position (`[…]`) or by name (`{ name = value }`).
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum Coords {
    /// One value per entry, in the robot's order.
    List(Vec<f64>),
    /// Values by coordinate (or joint) name.
    Named(BTreeMap<String, f64>),
}

/// Weights: one number for every entry, a list, or by name with an
/// optional `default`.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum Weights {
    /// The same weight everywhere.
    All(f64),
    /// One weight per entry.
    List(Vec<f64>),
    /// By name; `default` for the rest (0 without it).
    Named(BTreeMap<String, f64>),
}

/// `[initial]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Positions.
    #[serde(default)]
    pub q: Option<Spanned<Coords>>,
    /// Velocities (default 0).
    #[serde(default)]
    pub v: Option<Spanned<Coords>>,
    /// A state file `{"q": {...}, "v": {...}}` (relative to the gait file).
    #[serde(default)]
    pub state: Option<Spanned<String>>,
    /// Contacts active before the first phase (default: the first phase's).
    #[serde(default)]
    pub contacts: Option<Vec<Spanned<String>>>,
}

/// `[ground]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// World z of the ground (m).
    #[serde(default)]
    pub height: Option<Spanned<f64>>,
    /// Or: the mean height of these contacts at the initial state.
    #[serde(default)]
    pub at: Option<Vec<Spanned<String>>>,
    /// Swing feet above the ground.
    #[serde(default)]
    pub clearance: Option<Spanned<ClearanceSpec>>,
    /// Switching constraints (landing feet at ground height).
    #[serde(default = "yes")]
    pub switching: bool,
    /// Impulses on the landing feet only (Crocoddyl's impulse models).
    #[serde(default)]
    pub landing_impulses: bool,
}

impl Default for Ground {
    fn default() -> Self {
        Ground {
            height: None,
            at: None,
            clearance: None,
            switching: true,
            landing_impulses: false,
        }
    }
}

fn yes() -> bool {
    true
}

/// `[ground.clearance]`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClearanceSpec {
    /// Penalty weight.
    pub weight: f64,
    /// Height below which the penalty starts (m).
    #[serde(default)]
    pub margin: f64,
}

/// `[reference]`: the initial state with these changes.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateReference {
    /// Position references.
    #[serde(default)]
    pub q: Option<Spanned<Coords>>,
    /// Velocity references.
    #[serde(default)]
    pub v: Option<Spanned<Coords>>,
    /// `root_x`'s reference moves at this speed (m/s), per phase end.
    #[serde(default)]
    pub forward_speed: Option<Spanned<f64>>,
}

/// A relaxed barrier's settings.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BarrierSpec {
    /// Weight.
    pub weight: f64,
    /// Relaxation (where the log turns quadratic).
    pub delta: f64,
}

/// `[costs]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Costs {
    /// State tracking `½ Σ w (x − x_ref)²`.
    #[serde(default)]
    pub state: Option<StateWeights>,
    /// Control effort `½ Σ w u²`.
    #[serde(default)]
    pub control: Option<ControlCost>,
    /// Torque limits as relaxed barriers.
    #[serde(default)]
    pub torque_limits: Option<Spanned<TorqueSpec>>,
    /// Contact-force regularization.
    #[serde(default)]
    pub force: Option<ForceCost>,
    /// Friction pyramid as relaxed barriers.
    #[serde(default)]
    pub friction: Option<FrictionSpec>,
    /// Each phase's terminal state cost.
    #[serde(default)]
    pub terminal: Option<TerminalSpec>,
    /// Crocoddyl's free-flyer state regularization.
    #[serde(default)]
    pub free_flyer_state: Option<Spanned<FreeFlyerSpec>>,
    /// Crocoddyl's state bounds on the URDF's limits.
    #[serde(default)]
    pub state_bounds: Option<Spanned<StateBoundsSpec>>,
}

/// `[costs.free_flyer_state]`: `weight · w²` per tangent entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeFlyerSpec {
    /// The cost weight.
    pub weight: Spanned<f64>,
    /// Activation weights of the position half (squared).
    pub q: Spanned<Weights>,
    /// Activation weights of the velocity half (squared).
    pub v: Spanned<Weights>,
    /// Also at the last phase's end.
    #[serde(default, rename = "final")]
    pub at_final: bool,
    /// The impact nodes' own weights.
    #[serde(default)]
    pub impact: Option<FreeFlyerWeights>,
}

/// The weights of one free-flyer regularization.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeFlyerWeights {
    /// The cost weight.
    pub weight: Spanned<f64>,
    /// Position half (squared).
    pub q: Spanned<Weights>,
    /// Velocity half (squared).
    pub v: Spanned<Weights>,
}

/// `[costs.state_bounds]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateBoundsSpec {
    /// The weight.
    pub weight: Spanned<f64>,
    /// Also at the last phase's end.
    #[serde(default, rename = "final")]
    pub at_final: bool,
}

/// `[tracking]`: the tracked feet (frames) and the weights.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingSpec {
    /// Frame names.
    pub feet: Vec<Spanned<String>>,
    /// CoM tracking weight.
    pub com_weight: Spanned<f64>,
    /// Swing-foot tracking weight.
    pub foot_weight: Spanned<f64>,
    /// Landing-foot weight at touchdowns.
    pub landing_weight: Spanned<f64>,
}

/// A phase's `step = { length, height }`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// Step length (m).
    pub length: f64,
    /// Step height (m).
    pub height: f64,
}

/// A phase's `land = { displacement, height_from }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandSpec {
    /// Jump displacement (m).
    pub displacement: Vec<f64>,
    /// The foot whose initial height lowers the CoM goal.
    pub height_from: String,
}

/// State weights by coordinate.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateWeights {
    /// Position weights.
    pub q: Spanned<Weights>,
    /// Velocity weights.
    pub v: Spanned<Weights>,
}

/// `[costs.terminal]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminalSpec {
    /// Position weights (default: the running state's).
    #[serde(default)]
    pub q: Option<Spanned<Weights>>,
    /// Velocity weights (default: the running state's).
    #[serde(default)]
    pub v: Option<Spanned<Weights>>,
}

/// `[costs.control]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlCost {
    /// Weights by actuated joint.
    pub weight: Spanned<Weights>,
}

/// `[costs.torque_limits]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueSpec {
    /// `|u| <= limit` by actuated joint (default: the URDF's effort).
    #[serde(default)]
    pub limit: Option<Spanned<Weights>>,
    /// The barrier.
    pub barrier: Spanned<BarrierSpec>,
}

/// What the force cost pulls the forces toward.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ForceReference {
    /// The body weight shared by the stance feet, vertical.
    Weight,
    /// Zero.
    Zero,
}

/// `[costs.force]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceCost {
    /// Weight of every force row.
    pub weight: Spanned<f64>,
    /// The reference.
    #[serde(default = "weight_reference")]
    pub reference: ForceReference,
}

fn weight_reference() -> ForceReference {
    ForceReference::Weight
}

/// `[costs.friction]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Friction coefficient.
    pub mu: Spanned<f64>,
    /// The barrier (`kind = "barrier"`).
    #[serde(default)]
    pub barrier: Option<Spanned<BarrierSpec>>,
    /// Barrier pyramid or Crocoddyl's linear cone.
    #[serde(default)]
    pub kind: FrictionKind,
    /// The linear cone's weight.
    #[serde(default)]
    pub weight: Option<Spanned<f64>>,
    /// The linear cone's inner pyramid (Crocoddyl's `inner_appr`).
    #[serde(default = "yes")]
    pub inner: bool,
}

/// The friction cone's form.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FrictionKind {
    /// Relaxed log barriers.
    #[default]
    Barrier,
    /// Crocoddyl's `FrictionCone` with quadratic-barrier activation.
    Linear,
}

/// A phase's integrator.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorSpec {
    /// Explicit Euler.
    Euler,
    /// Symplectic Euler.
    Symplectic,
    /// Symplectic Euler on the free-flyer (Crocoddyl's).
    SymplecticSe3,
}

/// `[[phases]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// Name for tables.
    #[serde(default)]
    pub name: Option<String>,
    /// Active contacts.
    pub contacts: Vec<Spanned<String>>,
    /// Running nodes.
    pub knots: Spanned<i64>,
    /// Time step (s).
    pub h: Spanned<f64>,
    /// Scale of the terminal state cost at the phase's end.
    #[serde(default)]
    pub terminal_scale: Option<Spanned<f64>>,
    /// Integrator (default Euler).
    #[serde(default)]
    pub integrator: Option<Spanned<IntegratorSpec>>,
    /// Baumgarte gains `[kp, kd]`.
    #[serde(default)]
    pub baumgarte: Option<Spanned<Vec<f64>>>,
    /// Task-space terms.
    #[serde(default)]
    pub tasks: Vec<TaskSpec>,
    /// root_x's reference moves by this from this phase on.
    #[serde(default)]
    pub advance: Option<Spanned<f64>>,
    /// Crocoddyl's footstep: swing-foot and CoM paths.
    #[serde(default)]
    pub step: Option<Spanned<StepSpec>>,
    /// A CoM path: the reference plus this times `(k + 1) / knots`.
    #[serde(default)]
    pub com_path: Option<Spanned<Vec<f64>>>,
    /// A jump's landing.
    #[serde(default)]
    pub land: Option<Spanned<LandSpec>>,
}

/// The quantity a task term tracks.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum QuantitySpec {
    /// A frame's position.
    Position,
    /// A frame's linear velocity.
    Velocity,
    /// The centre of mass.
    Com,
}

/// Where a task term is charged.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TaskNode {
    /// Every running node (integrated).
    #[default]
    Running,
    /// The touchdown node that starts the phase.
    Impact,
    /// The state ending the phase.
    End,
}

/// `[[phases.tasks]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The quantity.
    pub quantity: QuantitySpec,
    /// The frame (a contact or a sidecar frame; not for `com`).
    #[serde(default)]
    pub frame: Option<Spanned<String>>,
    /// The target, world axes.
    pub target: Spanned<Vec<f64>>,
    /// Weight.
    pub weight: Spanned<f64>,
    /// Where it is charged (default `running`).
    #[serde(default)]
    pub node: Option<Spanned<TaskNode>>,
}

/// The warm start's kind.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WarmKind {
    /// Zero controls.
    #[default]
    Zero,
    /// Joint PD toward the initial angles, clipped to the torque limits.
    Pd,
    /// PD plus the stance legs' gravity torques.
    GravityPd,
    /// Crocoddyl's: the initial state at every node, quasi-static controls.
    QuasiStatic,
}

/// `[warm_start]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WarmStart {
    /// The kind.
    #[serde(default)]
    pub kind: WarmKind,
    /// Proportional gain.
    #[serde(default)]
    pub kp: Option<Spanned<f64>>,
    /// Derivative gain.
    #[serde(default)]
    pub kd: Option<Spanned<f64>>,
}

/// Second-order information.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ModeSpec {
    /// mRNEAc.
    Mrneac,
    /// The tensor.
    Tensor,
    /// Gauss–Newton.
    None,
}

/// Shooting.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ShootingSpec {
    /// Rollouts.
    Single,
    /// FDDP.
    Multiple,
}

/// Regularization schedule.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ScheduleSpec {
    /// Tassa's.
    Tassa,
    /// Fixed factors.
    Fixed,
}

/// Second-order gate.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum GateSpec {
    /// Every sweep.
    Always,
    /// After a full step.
    AfterFullStep,
}

/// `[solver]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// Mode.
    #[serde(default)]
    pub mode: Option<ModeSpec>,
    /// Shooting.
    #[serde(default)]
    pub shooting: Option<ShootingSpec>,
    /// Schedule.
    #[serde(default)]
    pub schedule: Option<ScheduleSpec>,
    /// Gate.
    #[serde(default)]
    pub second_order_gate: Option<GateSpec>,
    /// Iterations per inner solve.
    #[serde(default)]
    pub max_iterations: Option<Spanned<i64>>,
    /// Cost tolerance.
    #[serde(default)]
    pub cost_tol: Option<Spanned<f64>>,
    /// Augmented-Lagrangian updates.
    #[serde(default)]
    pub al_updates: Option<Spanned<i64>>,
    /// Initial regularization.
    #[serde(default)]
    pub reg_init: Option<Spanned<f64>>,
    /// Smallest line-search step.
    #[serde(default)]
    pub alpha_min: Option<Spanned<f64>>,
}
