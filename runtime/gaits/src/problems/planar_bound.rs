//! The seed paper's DDP experiment: the planar quadruped's bound (Fig. 3),
//! its initial guess and solver settings.
//!
//! Where this differs from the authors' code (read from their public
//! MATLAB): the ground is at the back foot's height at `q0` (their
//! `z = -0.404` is the feet's height at `q = 0`, which leaves the back foot
//! 3 cm in the air at the first touchdown); cost weights follow their orders
//! of magnitude with `½` quadratic forms; Wiener noise is accumulated over
//! time (their code sums across channels); their impact term's stray factor
//! `h` is not reproduced (the impact map's second order is derived exactly,
//! `rbdgen_ddp::ImpactStep`).

use super::{simulate_policy, total_mass};
use nalgebra::DVector;
use rbdgen_ddp::{
    CostSum, DdpOptions, DdpSolver, FrictionCone, GaitBuilder, Integrator, Phase, Quadratic,
    RelaxedBarrier, SecondOrder, Selector, ShootingProblem, ShootingProblemError, TorqueLimits,
};
use rbdgen_runtime::{Axes, GRAVITY, ResidualDerivatives, Robot};

/// Torque limit of the planar quadruped's joints (N m).
pub const TORQUE_LIMIT: f64 = 34.0;
/// Friction coefficient.
pub const FRICTION: f64 = 0.7;

/// The planar quadruped's initial configuration (the authors').
pub fn planar_q0() -> [f64; 7] {
    let pi = std::f64::consts::PI;
    [
        0.0,
        -0.1485,
        -pi / 25.0,
        0.35 * pi,
        -0.7 * pi,
        0.25 * pi,
        -0.65 * pi,
    ]
}

/// Settings of the bounding problems.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundingSpec {
    /// Forward speed (m/s).
    pub speed: f64,
    /// Time step (s).
    pub h: f64,
    /// Knots per stance phase.
    pub stance_knots: usize,
    /// Knots per flight phase.
    pub flight_knots: usize,
    /// Gait cycles (back stance, flight, front stance, flight) before the
    /// final back stance.
    pub cycles: usize,
    /// How every running node integrates (the authors': explicit Euler).
    pub integrator: Integrator,
}

impl Default for BoundingSpec {
    /// The authors' gait: back stance 72, flight 50, front stance 72,
    /// flight 50, back stance 72, at h = 1 ms and 0.5 m/s.
    fn default() -> Self {
        BoundingSpec {
            speed: 0.5,
            h: 1e-3,
            stance_knots: 72,
            flight_knots: 50,
            cycles: 1,
            integrator: Integrator::Euler,
        }
    }
}

fn barrier_u() -> RelaxedBarrier {
    RelaxedBarrier {
        weight: 0.5,
        delta: 0.1,
    }
}

fn barrier_f() -> RelaxedBarrier {
    RelaxedBarrier {
        weight: 0.5,
        delta: 0.1,
    }
}

/// Per-mode reference pose and running cost of a bounding phase.
#[allow(clippy::too_many_arguments)]
pub(super) fn bounding_phase<R: Robot>(
    robot: &R,
    name: &str,
    contacts: &[&str],
    knots: usize,
    spec: &BoundingSpec,
    x_ref: &[f64],
    wx: &[f64],
    wf: &[f64],
    qf: &[f64],
    mass: f64,
) -> Phase {
    let nu = robot.actuated().len();
    let axes: Vec<Axes> = contacts
        .iter()
        .map(|c| {
            robot
                .contacts()
                .iter()
                .find(|k| k.name == *c)
                .map(|k| k.axes)
                .unwrap_or_else(|| Axes::parse("xz").expect("valid"))
        })
        .collect();
    let rows: usize = axes.iter().map(|a| a.count()).sum();
    let mut cost = CostSum::new()
        .with(Quadratic::new(Selector::State, x_ref, wx))
        .with(Quadratic::new(
            Selector::Control,
            &vec![0.0; nu],
            &vec![0.02; nu],
        ))
        .with(TorqueLimits::symmetric(nu, TORQUE_LIMIT, barrier_u()));
    if rows > 0 {
        // the body weight shared by the stance feet, vertical
        let weight = mass * GRAVITY / contacts.len() as f64;
        let mut lref = vec![0.0; rows];
        let mut row = 0;
        for a in &axes {
            for ax in a.indices() {
                if ax == 2 {
                    lref[row] = weight;
                }
                row += 1;
            }
        }
        let w: Vec<f64> = (0..rows).map(|k| wf[k % wf.len()]).collect();
        cost = cost
            .with(Quadratic::new(Selector::Force, &lref, &w))
            .with(FrictionCone::new(FRICTION, &axes, barrier_f()));
    }
    Phase::new(name, contacts, knots, spec.h)
        .integrator(spec.integrator)
        .cost(cost)
        .end_cost(Quadratic::new(Selector::State, x_ref, qf))
}

/// The back foot's height at `q0` (where the ground is: the first
/// touchdown lands there).
fn back_foot_height<R: Robot>(robot: &mut R, q0: &[f64]) -> Result<f64, ShootingProblemError> {
    let mut p = vec![0.0; robot.contact_rows()];
    robot.contact_positions(q0, &mut p);
    // the back foot's z row: the rows of the contacts before it, then its z
    let mut row0 = 0;
    for c in robot.contacts() {
        if c.name == "back_foot"
            && let Some(z) = c.axes.indices().position(|a| a == 2)
        {
            return Ok(p[row0 + z]);
        }
        row0 += c.axes.count();
    }
    Err(ShootingProblemError::UnknownContact {
        index: 0,
        name: "planar bounding (needs a contact 'back_foot' with a z axis)".into(),
        contact: "back_foot".into(),
        known: robot
            .contacts()
            .iter()
            .map(|c| c.name.clone())
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// The planar quadruped bound: back stance → flight → front stance →
/// flight (× `cycles`) → back stance, starting with the back foot's
/// touchdown at `x0 = [q0; 0.5, -0.2, 0, …]`.
///
/// `robot` is the planar quadruped of `models/planar_quadruped.urdf` (a
/// generated one, `rbdgen::robots::planar_quadruped::Generated::new()`,
/// or the generic backend on the same model): a planar root, seven
/// coordinates, the contacts `front_foot` and `back_foot` (axes `xz`).
/// The stance force reference is the body weight, from the robot's own
/// mass ([`total_mass`]).
pub fn bounding<R: ResidualDerivatives + Clone>(
    mut robot: R,
    spec: &BoundingSpec,
) -> Result<ShootingProblem<R>, ShootingProblemError> {
    if robot.nv() != 7 {
        return Err(ShootingProblemError::WrongRobot {
            problem: "planar bounding",
            what: format!(
                "the robot has {} coordinates; the planar quadruped (models/planar_quadruped.urdf) has 7",
                robot.nv()
            ),
        });
    }
    let q0 = planar_q0();
    let mut x0 = vec![0.0; 14];
    x0[..7].copy_from_slice(&q0);
    x0[7] = spec.speed;
    x0[8] = -0.2;
    let ground = back_foot_height(&mut robot, &q0)?;
    let mass = total_mass(&mut robot)?;
    // references: body height and pose of q0, level pitch, forward speed
    let mut x_ref = x0.clone();
    x_ref[2] = 0.0;
    x_ref[8] = 0.0;
    let wx = [
        0.0, 0.4, 0.4, 0.04, 0.04, 0.04, 0.04, //
        0.4, 0.04, 0.04, 0.002, 0.002, 0.002, 0.002,
    ];
    let qf = [
        0.0, 20.0, 20.0, 2.0, 2.0, 2.0, 2.0, //
        20.0, 2.0, 2.0, 0.2, 0.2, 0.2, 0.2,
    ];
    let qf_last: Vec<f64> = qf.iter().map(|w| 10.0 * w).collect();
    let wf = [0.0002, 0.0002];
    let mut g = GaitBuilder::new()
        .initial_contacts(&[])
        .ground_height(ground);
    let mut x_ref_k = x_ref.clone();
    let mut t = 0.0;
    let stance_t = spec.stance_knots as f64 * spec.h;
    let flight_t = spec.flight_knots as f64 * spec.h;
    let mut add = |g: GaitBuilder, name: &str, c: &[&str], knots: usize, dur: f64, last: bool| {
        t += dur;
        x_ref_k[0] = spec.speed * t;
        let phase = bounding_phase(
            &robot,
            name,
            c,
            knots,
            spec,
            &x_ref_k,
            &wx,
            &wf,
            if last { &qf_last } else { &qf },
            mass,
        );
        g.phase(phase)
    };
    g = add(
        g,
        "back stance",
        &["back_foot"],
        spec.stance_knots,
        stance_t,
        false,
    );
    for _ in 0..spec.cycles {
        g = add(g, "flight", &[], spec.flight_knots, flight_t, false);
        g = add(
            g,
            "front stance",
            &["front_foot"],
            spec.stance_knots,
            stance_t,
            false,
        );
        g = add(g, "flight", &[], spec.flight_knots, flight_t, false);
        g = add(
            g,
            "back stance",
            &["back_foot"],
            spec.stance_knots,
            stance_t,
            true,
        );
    }
    g.build(robot, &x0)
}

/// An initial control guess: a joint-space PD controller holding the
/// actuated joints at their `x0` angles (with torques clipped to the
/// limit), simulated through the problem's own hybrid dynamics.
pub fn pd_guess<R: ResidualDerivatives>(
    problem: &mut ShootingProblem<R>,
    kp: f64,
    kd: f64,
) -> Vec<DVector<f64>> {
    let x0 = problem.x0().to_vec();
    simulate_policy(problem, |robot, q, v| {
        let act = robot.actuated();
        DVector::from_iterator(
            act.len(),
            act.iter()
                .map(|&i| (kp * (x0[i] - q[i]) - kd * v[i]).clamp(-TORQUE_LIMIT, TORQUE_LIMIT)),
        )
    })
}

/// Solver settings for a mode, the rest at the defaults.
pub fn options(mode: SecondOrder, max_iterations: usize) -> DdpOptions {
    DdpOptions {
        mode,
        max_iterations,
        ..DdpOptions::default()
    }
}

/// Builds a solver on the planar bound from a PD guess.
pub fn solver<R: ResidualDerivatives + Clone>(
    robot: R,
    spec: &BoundingSpec,
    options: DdpOptions,
) -> Result<DdpSolver<R>, ShootingProblemError> {
    let mut problem = bounding(robot, spec)?;
    let us = pd_guess(&mut problem, 30.0, 1.0);
    DdpSolver::new(problem, options, &us)
}
