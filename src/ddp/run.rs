//! `rbdgen ddp --problem NAME`: the built-in problems (the library's
//! constructors in `rbdgen_gaits::problems`) on their generated robots, each
//! solved and written by `solve`'s [`Job`] (same table, files and output
//! contract as a gait file's run).
//!
//! Output contract: every file the command promises is written whatever
//! happens to standard output (a closed pipe, `| head`, silences the rest of
//! the printing and the command ends quietly with success); everything that
//! can refuse the run is checked before any folder is created; the output
//! folder is then created, held and probed for writing before any
//! optimization; every number printed is finite, or the command fails
//! naming it.

use crate::ddp::anymal::{Anymal, anymal_frames, anymal_solver};
use crate::ddp::choice::{GaitChoice, Variant};
use crate::ddp::frames::{planar_frames, side_view};
use crate::ddp::io::DdpCliError;
use crate::ddp::solve::Job;
use crate::robots::mini_cheetah::Generated as Cheetah;
use crate::robots::planar_quadruped::Generated as Planar;
use rbdgen_ddp::{DdpOptions, DdpSolver, SecondOrder, Shooting, ShootingProblemError};
use rbdgen_gaits::problems::planar_bound::{self, BoundingSpec, options};
use rbdgen_gaits::problems::{anymal, crocoddyl_phases, mini_cheetah};
use rbdgen_runtime::Robot;
use std::path::Path;

/// The Mini Cheetah solvers: the 3D bound from its warm start, or
/// Crocoddyl's phases from Crocoddyl's.
pub fn cheetah_solver(
    gait: GaitChoice,
    options: rbdgen_ddp::DdpOptions,
) -> Result<DdpSolver<Cheetah>, ShootingProblemError> {
    match gait {
        GaitChoice::CheetahCrocoddyl => crocoddyl_phases::solver(Cheetah::new(), options),
        g if g.is_anymal() => Err(ShootingProblemError::WrongRobot {
            problem: "the Mini Cheetah benchmark",
            what: "the ANYmal problems run with `rbdgen ddp --problem anymal-...`".into(),
        }),
        _ => mini_cheetah::solver(
            Cheetah::new(),
            &mini_cheetah::CheetahSpec::default(),
            options,
        ),
    }
}

/// The coordinate names of `robot`.
pub fn coordinates<R: Robot>(robot: &R) -> Vec<String> {
    (0..robot.nv())
        .map(|i| robot.coordinate_name(i).to_string())
        .collect()
}

/// `rbdgen ddp --problem`: optimizes `gait`, prints the table unless
/// quiet, writes the outputs into `out` and, with `export`, the trajectory
/// in Pinocchio's convention (every refusal before anything is created,
/// see [`Job::prepare`]). Multiple shooting starts the planar bound from
/// `x0` at every node with quasi-static controls (Crocoddyl's warm start),
/// a guess single shooting cannot use.
pub fn run(
    gait: GaitChoice,
    mode: SecondOrder,
    max_iterations: usize,
    out: &Path,
    quiet: bool,
    variant: Variant,
    export: Option<&Path>,
) -> Result<(), DdpCliError> {
    let opts = variant.apply(options(mode, max_iterations));
    let (robot, title) = (gait.robot(), gait.title());
    // every solver is built (and can refuse) before anything is created
    let prepare = || Job::prepare(robot, mode, quiet, out, export, &[]);
    let job;
    match gait {
        GaitChoice::Planar => {
            let coords = coordinates(&Planar::new());
            let s = match opts.shooting {
                Shooting::Single => {
                    planar_bound::solver(Planar::new(), &BoundingSpec::default(), opts)?
                }
                Shooting::Multiple => {
                    let spec = BoundingSpec::default();
                    let mut p = planar_bound::bounding(Planar::new(), &spec)?;
                    let (xs, us) = crocoddyl_phases::quasi_static(&mut p);
                    DdpSolver::with_guess(p, opts, &xs, &us)?
                }
            };
            job = prepare()?;
            job.solve_and_write(s, robot, title, coords, |s| planar_frames(s.states()))?;
        }
        g if g.is_anymal() => {
            let coords = coordinates(&Anymal::new());
            // multiple shooting always: Crocoddyl's warm start needs it
            let o = DdpOptions {
                schedule: opts.schedule,
                ..anymal::options(mode, max_iterations)
            };
            let s = anymal_solver(g, o)?;
            job = prepare()?;
            job.solve_and_write(s, robot, title, coords, anymal_frames)?;
        }
        _ => {
            let coords = coordinates(&Cheetah::new());
            let s = cheetah_solver(gait, opts)?;
            job = prepare()?;
            job.solve_and_write(s, robot, title, coords, |s| {
                let xs = s.states().to_vec();
                let mut full = s.problem_mut().phase_robot(0).inner().clone();
                side_view(&mut full, &xs)
            })?;
        }
    }
    job.finish()
}
