//! `rbdgen ddp --robot NAME --gait GAIT.toml`: glue only. The gait file is
//! read, checked and built into a problem by the library
//! (`rbdgen_gaits::gait_file`); this module picks the generated robot, adds
//! what only the CLI knows (the URDF's effort limits), applies the command
//! line's overrides and hands the solver to `solve`'s [`Job`] (same table,
//! files and output contract as `--problem`).
//!
//! Precedence of the solver settings: the command line's option when it is
//! given, else the gait file's `[solver]` key, else the library's default
//! (`max_iterations`: the command's [`DEFAULT_MAX_ITERATIONS`], as for
//! `--problem`).

use crate::ddp::choice::{DEFAULT_MAX_ITERATIONS, ScheduleChoice, ShootingChoice, Variant};
use crate::ddp::frames::{Stick, planar_frames, side_view, tree_frames};
use crate::ddp::io::{DdpCliError, folder_name};
use crate::ddp::solve::Job;
use nalgebra::DVector;
use rbdgen_ddp::{DdpSolver, SecondOrder};
use rbdgen_gaits::gait_file::{self, Defaults, GaitFile, GaitFileError};
use rbdgen_runtime::ResidualDerivatives;
use std::path::{Path, PathBuf};

/// One `rbdgen ddp --robot --gait` run.
#[derive(Clone, Debug)]
pub struct GaitRun<'a> {
    /// The shipped robot (a model in `models/`).
    pub robot: &'a str,
    /// The gait file.
    pub gait: &'a Path,
    /// `--mode`, overriding the file's `solver.mode`.
    pub mode: Option<SecondOrder>,
    /// `--max-iterations`, overriding the file's.
    pub max_iterations: Option<usize>,
    /// `--shooting`, overriding the file's.
    pub shooting: Option<ShootingChoice>,
    /// `--schedule`, overriding the file's.
    pub schedule: Option<ScheduleChoice>,
    /// `--out` (default `results/<gait file stem>`, the stem made a plain
    /// folder name, see [`folder_name`]).
    pub out: Option<PathBuf>,
    /// No per-iteration table.
    pub quiet: bool,
    /// `--export-pinocchio`.
    pub export: Option<&'a Path>,
}

/// Why `rbdgen ddp --robot --gait` failed.
#[derive(Debug, thiserror::Error)]
pub enum GaitCliError {
    /// No shipped robot has that name.
    #[error(
        "--robot {name}: no such robot; the shipped robots are {known}; fix: use one of them, or add NAME.urdf (+ NAME.toml) to models/ and rebuild"
    )]
    UnknownRobot {
        /// The name given.
        name: String,
        /// The shipped robots.
        known: String,
    },
    /// The gait file is invalid.
    #[error(transparent)]
    Gait(#[from] GaitFileError),
    /// Solving or writing failed.
    #[error(transparent)]
    Cli(#[from] DdpCliError),
}

/// What the CLI knows of a shipped robot beyond its traits: the URDF's
/// effort limits of the actuated joints (`None` unless every one has one).
pub fn defaults(robot: &str) -> Defaults {
    Defaults {
        effort_limits: crate::robots::find(robot).and_then(crate::robots::effort_limits),
    }
}

/// Runs the gait file on the robot: reads and builds it (every error
/// before any directory is made), then solves and writes like `--problem`.
pub fn run(r: &GaitRun<'_>) -> Result<(), GaitCliError> {
    if crate::robots::find(r.robot).is_none() {
        return Err(GaitCliError::UnknownRobot {
            name: r.robot.to_string(),
            known: crate::robots::names(),
        });
    }
    let file = gait_file::load(r.gait)?;
    file.expect_robot(r.robot)?;
    let out = r.out.clone().unwrap_or_else(|| {
        let stem = r.gait.file_stem().map(|s| s.to_string_lossy());
        PathBuf::from("results").join(folder_name(stem.as_deref().unwrap_or(""), "gait"))
    });
    with_robot!(r.robot, |robot| run_on(robot, &file, r, &out)).unwrap_or_else(|| {
        Err(GaitCliError::UnknownRobot {
            name: r.robot.to_string(),
            known: crate::robots::names(),
        })
    })
}

fn run_on<R: ResidualDerivatives + Clone>(
    robot: R,
    file: &GaitFile,
    r: &GaitRun<'_>,
    out: &Path,
) -> Result<(), GaitCliError> {
    let coords: Vec<String> = (0..robot.nv())
        .map(|i| robot.coordinate_name(i).to_string())
        .collect();
    let mut gait = file.build(robot, &defaults(r.robot))?;
    let o = &mut gait.options;
    if let Some(m) = r.mode {
        o.mode = m;
    }
    // the file's `solver.max_iterations` is applied by the build
    match (r.max_iterations, &file.spec.solver.max_iterations) {
        (Some(n), _) => o.max_iterations = n,
        (None, None) => o.max_iterations = DEFAULT_MAX_ITERATIONS,
        (None, Some(_)) => {}
    }
    if r.shooting.is_some() || r.schedule.is_some() {
        let v = Variant {
            shooting: r.shooting.unwrap_or(match o.shooting {
                rbdgen_ddp::Shooting::Single => ShootingChoice::Single,
                rbdgen_ddp::Shooting::Multiple => ShootingChoice::Multiple,
            }),
            schedule: r.schedule.unwrap_or(match o.schedule {
                rbdgen_ddp::RegSchedule::Fixed => ScheduleChoice::Fixed,
                _ => ScheduleChoice::Tassa,
            }),
        };
        *o = v.apply(o.clone());
    }
    let state = file
        .spec
        .initial
        .state
        .as_ref()
        .map(|f| r.gait.parent().unwrap_or(Path::new("")).join(f.get_ref()));
    let mut inputs: Vec<(&Path, &str)> = vec![(r.gait, "the gait file")];
    if let Some(f) = &state {
        inputs.push((f, "the gait file's initial state file"));
    }
    let mode = gait.options.mode;
    let solver = gait.solver()?;
    let job = Job::prepare(r.robot, mode, r.quiet, out, r.export, &inputs)?;
    let name = r.robot;
    job.solve_and_write(solver, name, &file.title(), coords, |s| frames(name, s))?;
    Ok(job.finish()?)
}

/// Stick figures: the planar quadruped's and the Mini Cheetah's own
/// drawings, else the robot's kinematic tree ([`tree_frames`]: trunk, hips,
/// knees and feet from its body placements, side and front views), one per
/// state of `s`, for the shipped robot `name`.
pub fn frames<R: ResidualDerivatives + Clone>(name: &str, s: &mut DdpSolver<R>) -> Vec<Stick> {
    let xs: Vec<DVector<f64>> = s.states().to_vec();
    match name {
        "planar_quadruped" => planar_frames(&xs),
        "mini_cheetah" => side_view(&mut s.problem_mut().phase_robot(0).inner().clone(), &xs),
        _ => crate::robots::find(name)
            .map(|m| tree_frames(&crate::robots::model(m), &xs))
            .unwrap_or_default(),
    }
}
