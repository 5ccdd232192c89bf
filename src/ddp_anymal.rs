//! `rbdgen ddp --problem anymal-*`: Crocoddyl's own ANYmal problems
//! (`rbdgen_ddp::problems::anymal`) on the generated ANYmal, from
//! Crocoddyl's warm start, and their side-view stick frames.

use crate::ddp_cli::GaitChoice;
pub use crate::robots::anymal::Generated as Anymal;
use rbdgen_ddp::problems::anymal;
use rbdgen_ddp::{DdpOptions, DdpSolver, ShootingProblemError};
use rbdgen_runtime::Robot;

/// Crocoddyl's ANYmal problem `gait` on the generated ANYmal from
/// Crocoddyl's warm start (x0 everywhere, quasi-static controls), with
/// `options` (e.g. `anymal::options`: Crocoddyl-like, multiple shooting).
pub fn anymal_solver(
    gait: GaitChoice,
    options: DdpOptions,
) -> Result<DdpSolver<Anymal>, ShootingProblemError> {
    let robot = Anymal::new();
    let x0 = anymal::standing_state(&robot)?;
    let problem = match gait {
        GaitChoice::AnymalWalking => anymal::walking(robot, &x0, anymal::GaitSpec::walking())?,
        GaitChoice::AnymalJumping => anymal::jumping(robot, &x0, anymal::JumpSpec::default())?,
        _ => anymal::bounding(robot, &x0, anymal::GaitSpec::bounding())?,
    };
    anymal::solver(problem, options)
}

/// Side-view stick frames of ANYmal: base to each foot, in the x-z plane.
pub fn anymal_frames(s: &mut DdpSolver<Anymal>) -> Vec<Vec<(f64, f64)>> {
    let xs = s.states().to_vec();
    let robot = s.problem_mut().phase_robot(0).inner_mut();
    let mut p = vec![0.0; robot.contact_rows()];
    xs.iter()
        .map(|x| {
            let q = &x.as_slice()[..robot.nv()];
            robot.contact_positions(q, &mut p);
            let base = (q[0], q[2]);
            let mut f = Vec::new();
            for foot in p.chunks(3) {
                f.extend([base, (foot[0], foot[2])]);
            }
            f
        })
        .collect()
}
