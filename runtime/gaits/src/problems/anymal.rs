//! Crocoddyl's `SimpleQuadrupedalGaitProblem` (crocoddyl 3.2.1, module
//! `crocoddyl.utils.quadruped`) rebuilt term by term for ANYmal:
//! [`bounding`], [`walking`] and [`jumping`] with the example's parameters
//! ([`GaitSpec::bounding`], [`GaitSpec::walking`], [`JumpSpec::default`]),
//! and its warm start ([`solver`]: `x0` everywhere, quasi-static controls).
//! The derivation, node by node, is in `docs/crocoddyl-gaits.md`.
//!
//! Every running node (Crocoddyl's symplectic Euler on SE(3),
//! [`Integrator::SymplecticSe3`], `h` = 10 ms, the phase's feet in
//! contact) pays, times `h`: `comTrack` 1e6 ½‖c − c_ref,k‖² (step phases),
//! `footTrack` 1e6 ½‖p_f − p_ref,k‖² per swing foot (references per knot),
//! the friction cone 1e1 (μ = 0.7 facets, `inner_appr = false`, plus `f_z ≥
//! 0`) per support foot, `stateReg` 1e1 ½ Σ (w_i r_i)² with `w = [0×3,
//! 500×3, 0.01×12, 10×6, 1×12]` on Crocoddyl's tangent-space residual
//! ([`FreeFlyerStateReg`]), `ctrlReg` 1e-1 ½‖u‖² and `stateBounds` 1e3 on
//! the URDF's joint position and velocity limits ([`StateBounds`]). A
//! touchdown node pays (not times `h`, on the pre-impact state) `footTrack`
//! 1e7 on the landing feet (the last swing reference) and `stateReg` 1e1
//! with `w = [1×6, 10×12, 10×18]`. The end state pays the terminal model's
//! state terms without `h`.
//!
//! The contacts carry Crocoddyl's Baumgarte gains `[K_p, K_d] = [0, 50]`;
//! touchdowns are impulses on the landing feet only, as Crocoddyl's. The
//! states are ours (Z-Y-X Euler angles and rates) but the running nodes
//! integrate them exactly as Crocoddyl integrates its free-flyer (`ν⁺ = ν +
//! h a`, `M⁺ = M exp6(h ν⁺)`), so a trajectory without gaps in ours has
//! none in Crocoddyl's either (up to rounding and the solver's tolerance).

use super::crocoddyl_phases::quasi_static;
use super::footstep_path;
use rbdgen_ddp::costs::{
    CostSum, FreeFlyerStateReg, LinearFrictionCone, Quadratic, Selector, StateBounds, Target,
    TaskQuantity, TaskTerm,
};
use rbdgen_ddp::solver::Shooting;
use rbdgen_ddp::{DdpOptions, DdpSolver, GaitBuilder, Integrator, Phase, SecondOrder};
use rbdgen_ddp::{Mpc, MpcError, PeriodicGait, TickBudget};
use rbdgen_ddp::{ShootingProblem, ShootingProblemError};
use rbdgen_runtime::{Axes, ResidualDerivatives, TaskSpace};

/// The feet (contact and frame names), in Crocoddyl's argument order.
pub const FEET: [&str; 4] = ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"];
const LF: usize = 0;
const RF: usize = 1;
const LH: usize = 2;
const RH: usize = 3;

/// ANYmal's SRDF "standing" state as shipped in this crate,
/// `runtime/gaits/data/anymal.standing.json` (the one copy: the gait
/// files' `initial.state` and [`standing_state`] read this file).
pub const STANDING_JSON: &str = include_str!("../../data/anymal.standing.json");

/// Parameters of a footstep gait (Crocoddyl's `createBoundingProblem` /
/// `createWalkingProblem` arguments).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitSpec {
    /// Step length (m).
    pub step_length: f64,
    /// Step height (m).
    pub step_height: f64,
    /// Time step (s).
    pub h: f64,
    /// Knots per step phase.
    pub step_knots: usize,
    /// Knots per support phase.
    pub support_knots: usize,
}

impl GaitSpec {
    /// `quadrupedal_gaits_fwddyn.py`'s bounding: 0.15 m, 0.1 m, 10 ms,
    /// 25 and 5 knots.
    pub fn bounding() -> Self {
        GaitSpec {
            step_length: 0.15,
            step_height: 0.1,
            h: 1e-2,
            step_knots: 25,
            support_knots: 5,
        }
    }

    /// Its walking: 0.25 m, 0.15 m, 10 ms, 25 and 2 knots.
    pub fn walking() -> Self {
        GaitSpec {
            step_length: 0.25,
            step_height: 0.15,
            h: 1e-2,
            step_knots: 25,
            support_knots: 2,
        }
    }
}

/// Parameters of Crocoddyl's `createJumpingProblem`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JumpSpec {
    /// Jump height (m).
    pub height: f64,
    /// Jump displacement (m, world).
    pub length: [f64; 3],
    /// Time step (s).
    pub h: f64,
    /// Knots on the ground, before and after the flight.
    pub ground_knots: usize,
    /// Knots of each half of the flight.
    pub flying_knots: usize,
}

impl Default for JumpSpec {
    /// The example's jump: 0.15 m high, 0.3 m sideways, 10 ms, 10 ground
    /// and 2 × 20 flying knots.
    fn default() -> Self {
        JumpSpec {
            height: 0.15,
            length: [0.0, 0.3, 0.0],
            h: 1e-2,
            ground_knots: 10,
            flying_knots: 20,
        }
    }
}

/// ANYmal's SRDF "standing" state for `robot` ([`STANDING_JSON`] read by
/// [`crate::state_file`]: zero velocity, base at the origin, level), found
/// by coordinate name.
pub fn standing_state<R: TaskSpace>(robot: &R) -> Result<Vec<f64>, ShootingProblemError> {
    let coords: Vec<&str> = (0..robot.nv()).map(|i| robot.coordinate_name(i)).collect();
    let file = std::path::Path::new("runtime/gaits/data/anymal.standing.json");
    crate::state_file::parse(STANDING_JSON, &coords, file).map_err(|e| {
        wrong(format!(
            "{e}: ANYmal's joints and a floating root are needed"
        ))
    })
}

fn wrong(what: String) -> ShootingProblemError {
    ShootingProblemError::WrongRobot {
        problem: "ANYmal gait",
        what,
    }
}

/// What every node of a gait shares: the robot's feet, weights, bounds.
struct Gait {
    nv: usize,
    h: f64,
    x0: Vec<f64>,
    /// Frame index of each foot.
    frames: [usize; 4],
    /// Foot positions and CoM at `x0`.
    feet0: [[f64; 3]; 4],
    com0: [f64; 3],
    bounds: StateBounds,
}

impl Gait {
    fn new<R: TaskSpace>(robot: &mut R, x0: &[f64], h: f64) -> Result<Self, ShootingProblemError> {
        let nv = robot.nv();
        if nv < 7 || robot.coordinate_name(0) != "root_x" || robot.coordinate_name(5) != "root_rx" {
            return Err(wrong(
                "it needs a floating root (root_x … root_rx first, sidecar `root = \"floating\"`)"
                    .into(),
            ));
        }
        if x0.len() != 2 * nv {
            return Err(ShootingProblemError::WrongSize {
                what: "the initial state x0 = [q; v]".into(),
                expected: 2 * nv,
                got: x0.len(),
            });
        }
        let xyz = Axes::parse("xyz").ok();
        let mut frames = [0; 4];
        for (k, foot) in FEET.iter().enumerate() {
            let contact = robot.contacts().iter().find(|c| c.name == *foot);
            if contact.map(|c| Some(c.axes)) != Some(xyz) {
                return Err(wrong(format!(
                    "it needs a contact `{foot}` with axes xyz (ANYmal's sidecar)"
                )));
            }
            frames[k] = robot
                .frame_index(foot)
                .ok_or_else(|| wrong(format!("the robot has no frame `{foot}`")))?;
        }
        let (pos, com) = super::frame_positions(robot, x0);
        let feet0 = frames.map(|f| pos[f]);
        let bounds =
            StateBounds::from_limits(robot.position_limits(), robot.velocity_limits(), 1e3)
                .map_err(|source| ShootingProblemError::Cost {
                    index: 0,
                    name: "state bounds".into(),
                    source,
                })?;
        Ok(Gait {
            nv,
            h,
            x0: x0.to_vec(),
            frames,
            feet0,
            com0: com,
            bounds,
        })
    }

    /// `stateReg` of a running (and the terminal) node: 1e1 · w².
    fn running_reg(&self) -> FreeFlyerStateReg {
        let nv = self.nv;
        let w: Vec<f64> = (0..2 * nv)
            .map(|i| match i {
                0..3 => 0.0,
                3..6 => 500.0,
                i if i < nv => 0.01,
                i if i < nv + 6 => 10.0,
                _ => 1.0,
            })
            .map(|w: f64| 1e1 * w * w)
            .collect();
        FreeFlyerStateReg::new(&self.x0, &w)
    }

    /// `stateReg` of an impulse node: 1e1 · w², `w = [1×6, 10×12, 10×18]`.
    fn impulse_reg(&self) -> FreeFlyerStateReg {
        let w: Vec<f64> = (0..2 * self.nv)
            .map(|i| if i < 6 { 1e1 } else { 1e1 * 100.0 })
            .collect();
        FreeFlyerStateReg::new(&self.x0, &w)
    }

    /// A running phase (`createSwingFootModel`) on the `support` feet, with
    /// an optional CoM path and swing-foot paths.
    fn running(
        &self,
        name: &str,
        support: &[usize],
        knots: usize,
        com: Option<Target<[f64; 3]>>,
        swing: Vec<(usize, Target<[f64; 3]>)>,
    ) -> Result<Phase, ShootingProblemError> {
        let names: Vec<&str> = support.iter().map(|&f| FEET[f]).collect();
        let nu = self.nv - 6;
        let mut cost = CostSum::new().with(Quadratic::new(
            Selector::Control,
            &vec![0.0; nu],
            &vec![1e-1; nu],
        ));
        if !support.is_empty() {
            let xyz = Axes::parse("xyz").map_err(|e| wrong(e.to_string()))?;
            let xyz = vec![xyz; support.len()];
            let cone = LinearFrictionCone::new(0.7, &xyz, 1e1, true)
                .map_err(|source| ShootingProblemError::Cost {
                    index: 0,
                    name: name.into(),
                    source,
                })?
                .outer();
            cost = cost.with(cone);
        }
        cost = cost.with(self.bounds.clone());
        let mut p = Phase::new(name, &names, knots, self.h)
            .integrator(Integrator::SymplecticSe3)
            .baumgarte(0.0, 50.0)
            .cost(cost)
            .cost(self.running_reg());
        if let Some(c) = com {
            p = p.cost(TaskTerm::new(TaskQuantity::CoM, c, 1e6));
        }
        for (f, r) in swing {
            p = p.cost(TaskTerm::new(
                TaskQuantity::Translation(self.frames[f]),
                r,
                1e6,
            ));
        }
        Ok(p)
    }

    /// The touchdown costs of `phase` (`createImpulseModel`): footTrack 1e7
    /// on the `landed` feet at their references, and the impulse stateReg.
    fn touchdown(&self, mut phase: Phase, landed: &[Landing]) -> Phase {
        for &(f, r) in landed {
            let t = TaskTerm::new(
                TaskQuantity::Translation(self.frames[f]),
                Target::Fixed(r),
                1e7,
            );
            phase = phase.impact_cost(t);
        }
        phase.impact_cost(self.impulse_reg())
    }

    /// The terminal model's state terms at the phase's end (no `h`).
    fn terminal(&self, phase: Phase) -> Phase {
        phase
            .end_cost(self.running_reg())
            .end_cost(self.bounds.clone())
    }

    /// `createFootstepModels`: a step phase on `support` swinging `swing`
    /// (feet starting at `feet`, the CoM path from `com`), updating both
    /// as Crocoddyl does; the step phase and the touchdown references.
    fn footstep(
        &self,
        name: &str,
        com: &mut [f64; 3],
        feet: &mut [[f64; 3]; 4],
        step: (f64, f64, usize),
        support: &[usize],
        swing: &[usize],
    ) -> Result<(Phase, Vec<Landing>), ShootingProblemError> {
        let (com_path, paths, landed) = footstep_path(com, feet, swing, step);
        let refs = swing
            .iter()
            .zip(paths)
            .map(|(&f, p)| (f, Target::PerKnot(p)))
            .collect();
        let phase = self.running(name, support, step.2, Some(Target::PerKnot(com_path)), refs)?;
        Ok((phase, landed))
    }

    /// The initial CoM reference: the feet's mean in x, y and the CoM's
    /// height.
    fn com_ref(&self, feet: &[[f64; 3]; 4]) -> [f64; 3] {
        let mean = |i: usize| feet.iter().map(|p| p[i]).sum::<f64>() / 4.0;
        [mean(0), mean(1), self.com0[2]]
    }
}

const ALL: [usize; 4] = [LF, RF, LH, RH];

/// A foot touching down and its footTrack reference.
type Landing = (usize, [f64; 3]);

/// Builds the problem of `phases` (touchdown costs already attached).
fn build<R: ResidualDerivatives + Clone>(
    robot: R,
    x0: &[f64],
    phases: Vec<Phase>,
) -> Result<ShootingProblem<R>, ShootingProblemError> {
    let mut g = GaitBuilder::new()
        .initial_contacts(&FEET)
        .impulses_on_landing_feet()
        .without_switching_constraints();
    for p in phases {
        g = g.phase(p);
    }
    g.build(robot, x0)
}

/// Crocoddyl's `createBoundingProblem` from `x0`: support, front feet
/// swing (on the hind pair), their touchdown, support, hind feet swing,
/// their touchdown, the terminal model (60 running + 2 impact nodes with
/// [`GaitSpec::bounding`]).
pub fn bounding<R: ResidualDerivatives + Clone>(
    mut robot: R,
    x0: &[f64],
    spec: GaitSpec,
) -> Result<ShootingProblem<R>, ShootingProblemError> {
    let g = Gait::new(&mut robot, x0, spec.h)?;
    let mut feet = g.feet0;
    let mut com = g.com_ref(&feet);
    let step = (spec.step_length, spec.step_height, spec.step_knots);
    let support = || g.running("support", &ALL, spec.support_knots, None, Vec::new());
    let (front, front_down) = g.footstep(
        "front swing",
        &mut com,
        &mut feet,
        step,
        &[LH, RH],
        &[LF, RF],
    )?;
    let (hind, hind_down) = g.footstep(
        "hind swing",
        &mut com,
        &mut feet,
        step,
        &[LF, RF],
        &[LH, RH],
    )?;
    let end = g.terminal(g.touchdown(
        g.running("terminal", &ALL, 0, None, Vec::new())?,
        &hind_down,
    ));
    let phases = vec![
        support()?,
        front,
        g.touchdown(support()?, &front_down),
        hind,
        end,
    ];
    build(robot, x0, phases)
}

/// Crocoddyl's `createWalkingProblem` on a fresh gait object (its first
/// two steps half as long): support, RH step, RF step, support, LH step,
/// LF step, the terminal model (104 running + 4 impact nodes with
/// [`GaitSpec::walking`]).
pub fn walking<R: ResidualDerivatives + Clone>(
    mut robot: R,
    x0: &[f64],
    spec: GaitSpec,
) -> Result<ShootingProblem<R>, ShootingProblemError> {
    let g = Gait::new(&mut robot, x0, spec.h)?;
    let mut feet = g.feet0;
    let mut com = g.com_ref(&feet);
    let (l, hgt, n) = (spec.step_length, spec.step_height, spec.step_knots);
    let support = || g.running("support", &ALL, spec.support_knots, None, Vec::new());
    let mut phases = vec![support()?];
    let plan: [(&str, f64, [usize; 3], usize); 4] = [
        ("RH step", 0.5 * l, [LF, RF, LH], RH),
        ("RF step", 0.5 * l, [LF, LH, RH], RF),
        ("LH step", l, [LF, RF, RH], LH),
        ("LF step", l, [RF, LH, RH], LF),
    ];
    let mut landed: Vec<Landing> = Vec::new();
    for (i, (name, len, stance, swing)) in plan.into_iter().enumerate() {
        if i == 2 {
            phases.push(g.touchdown(support()?, &landed));
            landed.clear();
        }
        let (p, down) = g.footstep(name, &mut com, &mut feet, (len, hgt, n), &stance, &[swing])?;
        phases.push(if landed.is_empty() {
            p
        } else {
            g.touchdown(p, &landed)
        });
        landed = down;
    }
    let end = g.running("terminal", &ALL, 0, None, Vec::new())?;
    phases.push(g.terminal(g.touchdown(end, &landed)));
    build(robot, x0, phases)
}

/// Crocoddyl's `createJumpingProblem`: take-off on four feet, flying up
/// (a CoM path), flying down, the four-foot touchdown, landed (a fixed CoM
/// goal), its last model as the terminal one (59 running + 1 impact nodes
/// with [`JumpSpec::default`]).
pub fn jumping<R: ResidualDerivatives + Clone>(
    mut robot: R,
    x0: &[f64],
    spec: JumpSpec,
) -> Result<ShootingProblem<R>, ShootingProblemError> {
    let g = Gait::new(&mut robot, x0, spec.h)?;
    let mut feet = g.feet0;
    let df = spec.length[2] - feet[RF][2];
    for p in feet.iter_mut() {
        p[2] = 0.0;
    }
    let com = g.com_ref(&feet);
    let [jx, jy, jz] = spec.length;
    let n = spec.flying_knots;
    let up: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let s = (k + 1) as f64 / n as f64;
            [
                com[0] + jx / 2.0 * s,
                com[1] + jy / 2.0 * s,
                com[2] + (jz / 2.0 + spec.height) * s,
            ]
        })
        .collect();
    let landed: Vec<Landing> = ALL
        .iter()
        .map(|&f| (f, [feet[f][0] + jx, feet[f][1] + jy, feet[f][2] + jz]))
        .collect();
    let goal = Target::Fixed([com[0] + jx, com[1] + jy, com[2] + df]);
    let ground = spec.ground_knots;
    if ground < 2 || n == 0 {
        return Err(wrong(
            "a jump needs at least 2 ground knots and 1 flying knot".into(),
        ));
    }
    let land = g.running("landed", &ALL, ground - 1, Some(goal.clone()), Vec::new())?;
    let land = g
        .terminal(g.touchdown(land, &landed))
        .end_cost(TaskTerm::new(TaskQuantity::CoM, goal, 1e6));
    let phases = vec![
        g.running("take-off", &ALL, ground, None, Vec::new())?,
        g.running("flying up", &[], n, Some(Target::PerKnot(up)), Vec::new())?,
        g.running("flying down", &[], n, None, Vec::new())?,
        land,
    ];
    build(robot, x0, phases)
}

/// A solver on `problem` from Crocoddyl's warm start: every state `x0`,
/// quasi-static controls (per running node the least-norm `(u, λ)` holding
/// `x0` at rest in the node's contacts), `DdpSolver::with_guess`.
pub fn solver<R: ResidualDerivatives>(
    mut problem: ShootingProblem<R>,
    options: DdpOptions,
) -> Result<DdpSolver<R>, ShootingProblemError> {
    let (xs, us) = quasi_static(&mut problem);
    DdpSolver::with_guess(problem, options, &xs, &us)
}

/// Crocoddyl's `SolverFDDP` settings where they have a counterpart:
/// multiple shooting from the warm start, `th_stop`-like cost tolerance
/// 1e-9, initial regularization 1e-9, line search `1, ½, …, 2⁻⁹`; mode
/// `mode`, at most `max_iterations` iterations. The second-order terms only
/// after a full step that closed the gaps
/// ([`rbdgen_ddp::SecondOrderGate::AfterFullStep`]): from the warm start they
/// make `Q_uu` indefinite and cost 4–5× the iterations.
pub fn options(mode: SecondOrder, max_iterations: usize) -> DdpOptions {
    DdpOptions {
        mode,
        max_iterations,
        shooting: Shooting::Multiple,
        second_order_gate: rbdgen_ddp::solver::SecondOrderGate::AfterFullStep,
        reg_init: 1e-9,
        alpha_min: 1.0 / 512.0,
        ..DdpOptions::default()
    }
}

/// ANYmal standing on its four feet in a receding horizon
/// ([`rbdgen_ddp::Mpc`]): a one-phase cycle of `knots` 10 ms nodes
/// (Crocoddyl's running model on four feet, the terminal model's state
/// terms at each phase end) about the standing state, with the problems'
/// builder options (impulses on landing feet, no switching constraints).
pub fn standing_cycle<R>(mut robot: R, knots: usize) -> Result<PeriodicGait<R>, MpcError>
where
    R: ResidualDerivatives + Clone + Send + 'static,
{
    let err = |source| MpcError::Window { offset: 0, source };
    let x0 = standing_state(&robot).map_err(err)?;
    let gait = Gait::new(&mut robot, &x0, 1e-2).map_err(err)?;
    let phase = move || -> Result<Phase, ShootingProblemError> {
        Ok(gait.terminal(gait.running("stand", &ALL, knots, None, Vec::new())?))
    };
    phase().map_err(err)?;
    let cycle = PeriodicGait::new(robot, 1, move |_| {
        phase().expect("the same terms built above build again")
    })?;
    Ok(cycle.with_builder(|g| g.impulses_on_landing_feet().without_switching_constraints()))
}

/// An MPC of `horizon` nodes over [`standing_cycle`] from the standing
/// state, warm-started with its quasi-static controls.
pub fn standing_mpc<R>(
    robot: R,
    knots: usize,
    horizon: usize,
    options: DdpOptions,
    budget: TickBudget,
) -> Result<Mpc<R>, MpcError>
where
    R: ResidualDerivatives + Clone + Send + 'static,
{
    let err = |source| MpcError::Window { offset: 0, source };
    let x0 = standing_state(&robot).map_err(err)?;
    let probe = Phase::new("stand", &FEET, 1, 1e-2);
    let mut one = build(robot.clone(), &x0, vec![probe]).map_err(err)?;
    let (_, us) = quasi_static(&mut one);
    let gait = standing_cycle(robot, knots)?;
    Mpc::new(gait, horizon, options, budget, &x0, us[0].as_slice())
}
