//! The MIT Mini Cheetah (floating base, 18 DoF, four feet) on hybrid DDP:
//! [`bounding`], the seed paper's benchmark lifted to 3D — a bound (hind
//! pair stance → flight → front pair stance → flight → hind stance) at
//! 0.5 m/s with the planar problem's timing, costs and constraints — its
//! warm start [`pd_guess`] (a solution's physical checks: [`crate::checks`]). The
//! phase costs ([`phase`]) are shared with
//! [`crate::problems::crocoddyl_phases`].
//!
//! `robot` is the Mini Cheetah of `models/mini_cheetah.urdf` (e.g.
//! `rbdgen::robots::mini_cheetah::Generated::new()`): 18 coordinates, 12
//! actuated, the four toe contacts with axes `xyz`; the stance force
//! reference is the body weight from the robot's own mass
//! ([`super::total_mass`]).
//!
//! Coordinates are the model's: `[x, y, z, yaw, pitch, roll]` (ZYX Euler
//! angles of the floating root) then ab/ad, hip, knee of the fr, fl, hr, hl
//! legs. The ground is at the hind feet's height in `q0`.

use super::planar_bound::{FRICTION, TORQUE_LIMIT};
use super::total_mass;
use nalgebra::DVector;
use rbdgen_ddp::{
    CostSum, DdpOptions, DdpSolver, FrictionCone, GaitBuilder, Phase, Quadratic, RelaxedBarrier,
    Selector, ShootingProblem, ShootingProblemError, TorqueLimits,
};
use rbdgen_runtime::{Axes, GRAVITY, ResidualDerivatives, Robot};

/// The front feet (contact names of `models/mini_cheetah.toml`).
pub const FRONT: [&str; 2] = ["toe_fr", "toe_fl"];
/// The hind feet.
pub const HIND: [&str; 2] = ["toe_hr", "toe_hl"];
/// Joint torque limits of one leg, ab/ad, hip, knee (N m): the Mini
/// Cheetah's 17 N m actuators, the knee geared 1.55× (Katz et al. 2019).
pub const LEG_TORQUE: [f64; 3] = [17.0, 17.0, 26.0];
/// Weight of the swing feet's ground clearance (see
/// `rbdgen_ddp::Clearance`).
pub const CLEARANCE_WEIGHT: f64 = 1e6;
/// Height a swing foot keeps above the ground before the clearance
/// penalty starts (m).
pub const CLEARANCE_MARGIN: f64 = 0.01;
/// Number of coordinates.
pub const NV: usize = 18;

/// The standing configuration, pitched nose-up by π/25 like the planar
/// problem's `q0`: hips -0.8 rad, knees 1.6 rad.
pub fn q0() -> [f64; NV] {
    let mut q = [0.0; NV];
    q[2] = 0.0;
    q[4] = -std::f64::consts::PI / 25.0;
    for leg in 0..4 {
        q[6 + 3 * leg + 1] = -0.8;
        q[6 + 3 * leg + 2] = 1.6;
    }
    q
}

/// Settings of the 3D bound.
#[derive(Clone, Debug, PartialEq)]
pub struct CheetahSpec {
    /// Forward speed (m/s).
    pub speed: f64,
    /// Time step (s).
    pub h: f64,
    /// Knots per stance phase.
    pub stance_knots: usize,
    /// Knots per flight phase.
    pub flight_knots: usize,
}

impl Default for CheetahSpec {
    /// The planar problem's timing: stance 72, flight 50 at h = 1 ms.
    fn default() -> Self {
        CheetahSpec {
            speed: 0.5,
            h: 1e-3,
            stance_knots: 72,
            flight_knots: 50,
        }
    }
}

fn barrier() -> RelaxedBarrier {
    RelaxedBarrier {
        weight: 0.5,
        delta: 0.1,
    }
}

/// Diagonal state weights: position, orientation, legs; then velocities.
fn state_weights(scale: f64) -> Vec<f64> {
    let mut w = vec![0.0; 2 * NV];
    // y, z, yaw, pitch, roll
    w[1..6].fill(0.4);
    w[6..NV].fill(0.04);
    w[NV] = 0.4; // forward speed
    w[NV + 1..NV + 6].fill(0.04);
    w[NV + 6..].fill(0.002);
    w.iter().map(|v| v * scale).collect()
}

/// Torque limits of the twelve joints as relaxed barriers.
pub fn torque_limits() -> TorqueLimits {
    let mut t = TorqueLimits::symmetric(12, TORQUE_LIMIT, barrier());
    for leg in 0..4 {
        for (j, &limit) in LEG_TORQUE.iter().enumerate() {
            t.lower[3 * leg + j] = -limit;
            t.upper[3 * leg + j] = limit;
        }
    }
    t
}

/// A phase with state tracking, effort, torque limits and, in stance, a
/// force reference (the weight of `mass` shared by the stance feet), the
/// friction pyramid and unilateral forces; its terminal cost tracks
/// `x_ref` with the state weights times `terminal_scale`.
#[allow(clippy::too_many_arguments)]
pub fn phase<R: Robot>(
    robot: &R,
    name: &str,
    contacts: &[&str],
    knots: usize,
    h: f64,
    x_ref: &[f64],
    terminal_scale: f64,
    mass: f64,
) -> Phase {
    let nu = robot.actuated().len();
    let axes = vec![Axes::parse("xyz").expect("valid axes"); contacts.len()];
    let rows = 3 * contacts.len();
    let mut cost = CostSum::new()
        .with(Quadratic::new(Selector::State, x_ref, &state_weights(1.0)))
        .with(Quadratic::new(
            Selector::Control,
            &vec![0.0; nu],
            &vec![0.02; nu],
        ))
        .with(torque_limits());
    if rows > 0 {
        let weight = mass * GRAVITY / contacts.len() as f64;
        let mut lref = vec![0.0; rows];
        for c in 0..contacts.len() {
            lref[3 * c + 2] = weight;
        }
        cost = cost
            .with(Quadratic::new(Selector::Force, &lref, &vec![2e-4; rows]))
            .with(FrictionCone::new(FRICTION, &axes, barrier()));
    }
    Phase::new(name, contacts, knots, h)
        .cost(cost)
        .end_cost(Quadratic::new(
            Selector::State,
            x_ref,
            &state_weights(terminal_scale),
        ))
}

/// The initial state and the ground height: `q0` with the forward speed
/// and a downward velocity of 0.2 m/s; the ground at the hind feet.
pub(super) fn initial_state<R: Robot>(
    robot: &mut R,
    q: [f64; NV],
    speed: f64,
    vz: f64,
) -> (Vec<f64>, f64) {
    let mut x0 = vec![0.0; 2 * NV];
    x0[..NV].copy_from_slice(&q);
    x0[NV] = speed;
    x0[NV + 2] = vz;
    let mut p = vec![0.0; robot.contact_rows()];
    robot.contact_positions(&q, &mut p);
    let hind: Vec<usize> = robot
        .contacts()
        .iter()
        .enumerate()
        .filter(|(_, c)| HIND.contains(&c.name.as_str()))
        .map(|(k, _)| k)
        .collect();
    let ground = hind.iter().map(|&k| p[3 * k + 2]).sum::<f64>() / hind.len().max(1) as f64;
    (x0, ground)
}

pub(super) fn check_contacts<R: Robot>(robot: &R) -> Result<(), ShootingProblemError> {
    let known = || {
        robot
            .contacts()
            .iter()
            .map(|c| c.name.clone())
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (i, name) in FRONT.iter().chain(&HIND).enumerate() {
        match robot.contacts().iter().find(|c| c.name == *name) {
            Some(c) if c.axes == Axes::parse("xyz").expect("valid") => {}
            _ => {
                return Err(ShootingProblemError::UnknownContact {
                    index: i,
                    name: "Mini Cheetah bounding (needs the four xyz toe contacts)".into(),
                    contact: name.to_string(),
                    known: known(),
                });
            }
        }
    }
    if robot.nv() != NV || robot.actuated().len() != 12 {
        return Err(ShootingProblemError::WrongSize {
            what: "the Mini Cheetah's coordinates (18, floating base)".into(),
            expected: NV,
            got: robot.nv(),
        });
    }
    Ok(())
}

/// The 3D bound: hind stance → flight → front stance → flight → hind
/// stance, starting with the hind feet's touchdown.
pub fn bounding<R: ResidualDerivatives + Clone>(
    mut robot: R,
    spec: &CheetahSpec,
) -> Result<ShootingProblem<R>, ShootingProblemError> {
    check_contacts(&robot)?;
    let mass = total_mass(&mut robot)?;
    let (x0, ground) = initial_state(&mut robot, q0(), spec.speed, -0.2);
    let mut x_ref = x0.clone();
    x_ref[4] = 0.0; // level pitch
    x_ref[NV + 2] = 0.0;
    let plan: [(&str, &[&str], usize); 5] = [
        ("hind stance", &HIND, spec.stance_knots),
        ("flight", &[], spec.flight_knots),
        ("front stance", &FRONT, spec.stance_knots),
        ("flight", &[], spec.flight_knots),
        ("hind stance", &HIND, spec.stance_knots),
    ];
    let mut g = GaitBuilder::new()
        .initial_contacts(&[])
        .ground_height(ground)
        .ground_clearance(CLEARANCE_WEIGHT, CLEARANCE_MARGIN);
    let mut t = 0.0;
    for (i, (name, contacts, knots)) in plan.iter().enumerate() {
        t += *knots as f64 * spec.h;
        x_ref[0] = x0[0] + spec.speed * t;
        let scale = if i + 1 == plan.len() { 500.0 } else { 50.0 };
        g = g.phase(phase(
            &robot, name, contacts, *knots, spec.h, &x_ref, scale, mass,
        ));
    }
    g.build(robot, &x0)
}

/// An initial control guess: PD on the joints toward `q0`'s angles plus the
/// gravity torques of the stance legs (static: `S τ = g(q) - Jᵀ λ` with the
/// weight shared by the stance feet), clipped to the limits, simulated
/// through the problem's own hybrid dynamics.
pub fn pd_guess<R: ResidualDerivatives>(
    problem: &mut ShootingProblem<R>,
) -> Result<Vec<DVector<f64>>, ShootingProblemError> {
    let mass = total_mass(problem.phase_robot(0))?;
    let limits = torque_limits();
    Ok(super::gravity_pd_guess(
        problem,
        mass,
        (20.0, 0.5),
        limits.lower.as_slice(),
        limits.upper.as_slice(),
    ))
}

/// A solver on [`bounding`] from the warm start [`pd_guess`].
pub fn solver<R: ResidualDerivatives + Clone>(
    robot: R,
    spec: &CheetahSpec,
    options: DdpOptions,
) -> Result<DdpSolver<R>, ShootingProblemError> {
    let mut problem = bounding(robot, spec)?;
    let us = pd_guess(&mut problem)?;
    DdpSolver::new(problem, options, &us)
}
