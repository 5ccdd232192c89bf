//! The planar quadruped in a receding horizon ([`rbdgen_ddp::mpc`]): gait
//! cycles in place about a level crouch, each phase the bound's running
//! cost ([`super::planar_bound`]: state and control quadratics, torque
//! limits, the body weight shared by the stance feet, friction cone) about
//! the crouch, with the bound's end-of-phase state weights.

use super::planar_bound::{BoundingSpec, bounding_phase};
use super::total_mass;
use rbdgen_ddp::{Integrator, Mpc, MpcError, PeriodicGait, ShootingProblemError};
use rbdgen_runtime::{ResidualDerivatives, Robot};

/// Which cycle the horizon repeats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanarCycle {
    /// Both feet down, one phase of `knots` knots.
    Stand,
    /// Both feet → front foot only → both → back foot only, `knots` each
    /// (a step in place with each foot in turn).
    Alternate,
}

/// Settings of the planar quadruped's MPC gaits.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarMpcSpec {
    /// The cycle.
    pub cycle: PlanarCycle,
    /// Node time step (s).
    pub h: f64,
    /// Knots per phase.
    pub knots: usize,
}

impl Default for PlanarMpcSpec {
    /// Standing, 10 ms nodes, 20 knots per phase.
    fn default() -> Self {
        PlanarMpcSpec {
            cycle: PlanarCycle::Stand,
            h: 0.01,
            knots: 20,
        }
    }
}

/// The level crouch the cycles hold, trunk at z = 0 (`q` = x, z, pitch,
/// front hip, knee, back hip, knee).
pub fn crouch() -> [f64; 7] {
    let (hip, knee) = (0.3 * std::f64::consts::PI, -0.6 * std::f64::consts::PI);
    [0.0, 0.0, 0.0, hip, knee, hip, knee]
}

/// The crouch's state `[q; 0]`.
pub fn crouch_state() -> Vec<f64> {
    let mut x = vec![0.0; 14];
    x[..7].copy_from_slice(&crouch());
    x
}

/// World z of the feet at the crouch (where the ground is).
pub fn crouch_ground<R: Robot>(robot: &mut R) -> f64 {
    let mut p = vec![0.0; robot.contact_rows()];
    robot.contact_positions(&crouch(), &mut p);
    p.get(1).copied().unwrap_or(0.0)
}

/// The cycle of `spec` on the planar quadruped (`models/planar_quadruped`:
/// seven coordinates, contacts `front_foot`, `back_foot`), ground at the
/// crouch's feet.
pub fn cycle<R>(mut robot: R, spec: &PlanarMpcSpec) -> Result<PeriodicGait<R>, MpcError>
where
    R: ResidualDerivatives + Clone + Send + 'static,
{
    let wrong = |what: String| MpcError::Window {
        offset: 0,
        source: ShootingProblemError::WrongRobot {
            problem: "the planar quadruped's MPC",
            what,
        },
    };
    if robot.nv() != 7 {
        return Err(wrong(format!(
            "the robot has {} coordinates; the planar quadruped (models/planar_quadruped.urdf) has 7",
            robot.nv()
        )));
    }
    let mass = total_mass(&mut robot).map_err(|source| MpcError::Window { offset: 0, source })?;
    let ground = crouch_ground(&mut robot);
    let both: &[&str] = &["front_foot", "back_foot"];
    let phases: Vec<(&str, &[&str])> = match spec.cycle {
        PlanarCycle::Stand => vec![("stance", both)],
        PlanarCycle::Alternate => vec![
            ("stance", both),
            ("front stance", &["front_foot"]),
            ("stance", both),
            ("back stance", &["back_foot"]),
        ],
    };
    let bound = BoundingSpec {
        speed: 0.0,
        h: spec.h,
        stance_knots: spec.knots,
        flight_knots: spec.knots,
        cycles: 1,
        integrator: Integrator::Euler,
    };
    let x_ref = crouch_state();
    let wx = [
        0.4, 0.4, 0.4, 0.04, 0.04, 0.04, 0.04, //
        0.4, 0.4, 0.04, 0.002, 0.002, 0.002, 0.002,
    ];
    let qf = [
        20.0, 20.0, 20.0, 2.0, 2.0, 2.0, 2.0, //
        20.0, 20.0, 2.0, 0.2, 0.2, 0.2, 0.2,
    ];
    let wf = [0.0002, 0.0002];
    let knots = spec.knots;
    let model = robot.clone();
    let gait = PeriodicGait::new(robot, phases.len(), move |i| {
        let (name, contacts) = phases[i];
        bounding_phase(
            &model, name, contacts, knots, &bound, &x_ref, &wx, &wf, &qf, mass,
        )
    })?;
    Ok(gait.with_builder(move |g| g.ground_height(ground)))
}

/// An MPC of `horizon` nodes over [`cycle`], solved from the crouch with
/// zero controls.
pub fn mpc<R>(
    robot: R,
    spec: &PlanarMpcSpec,
    horizon: usize,
    options: rbdgen_ddp::DdpOptions,
    budget: rbdgen_ddp::TickBudget,
) -> Result<Mpc<R>, MpcError>
where
    R: ResidualDerivatives + Clone + Send + 'static,
{
    let nu = robot.actuated().len();
    let gait = cycle(robot, spec)?;
    Mpc::new(
        gait,
        horizon,
        options,
        budget,
        &crouch_state(),
        &vec![0.0; nu],
    )
}
