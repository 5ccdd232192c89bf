//! `rbdgen ddp --robot NAME --gait GAIT.toml`: glue only. The gait file is
//! read, checked and built into a problem by the library
//! (`rbdgen_gaits::gait_file`); this module picks the generated robot, adds
//! what only the CLI knows (the URDF's effort limits), applies the command
//! line's overrides and hands the solver to `ddp_cli`'s solve-and-write
//! path (same table, files and output contract as `--problem`).

use crate::ddp_cli::{
    Console, DdpCliError, Job, ScheduleChoice, ShootingChoice, Variant, prepare_file, prepare_out,
};
use crate::ddp_frames::{Side, Stick, planar_frames, side_view};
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
    /// `--out` (default `results/<gait file stem>`).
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
    let Some(m) = crate::robots::find(robot) else {
        return Defaults::default();
    };
    let model = crate::robots::model(m);
    let efforts: Option<Vec<f64>> = model
        .bodies
        .iter()
        .filter(|b| b.actuated)
        .map(|b| b.effort.filter(|e| *e > 0.0))
        .collect();
    Defaults {
        effort_limits: efforts,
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
        let stem = r
            .gait
            .file_stem()
            .map_or("gait".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from("results").join(stem)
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
    if let Some(n) = r.max_iterations {
        o.max_iterations = n;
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
    prepare_out(out)?;
    if let Some(f) = r.export {
        prepare_file(f)?;
    }
    let mode = gait.options.mode;
    let con = Console::default();
    let job = Job {
        mode,
        out,
        quiet: r.quiet,
        con: con.clone(),
        export: r.export,
    };
    let solver = gait.solver().map_err(DdpCliError::from)?;
    let name = r.robot;
    job.solve_and_write(solver, name, &file.title(), coords, |s| frames(name, s))?;
    Ok(con.finish()?)
}

/// Stick figures: the planar quadruped's and the Mini Cheetah's own
/// drawings, else a line from the base to each contact point, in side view
/// `(x, z)` and front view `(y, z)`; a foot left of the base (larger y) is
/// drawn as a left leg.
fn frames<R: ResidualDerivatives + Clone>(name: &str, s: &mut DdpSolver<R>) -> Vec<Stick> {
    let xs: Vec<DVector<f64>> = s.states().to_vec();
    let mut full = s.problem_mut().phase_robot(0).inner().clone();
    match name {
        "planar_quadruped" => return planar_frames(&xs),
        "mini_cheetah" => return side_view(&mut full, &xs),
        _ => {}
    }
    let nv = full.nv();
    let find = |c: &str| (0..nv).find(|&i| full.coordinate_name(i) == c);
    let (ix, iy, iz) = (find("root_x"), find("root_y"), find("root_z"));
    let mut p = vec![0.0; full.contact_rows()];
    // per contact: its name and the rows of its x, y, z (None where unconstrained)
    let layout: Vec<(String, [Option<usize>; 3])> = full
        .contacts()
        .iter()
        .scan(0, |row0, c| {
            let pos = |a: usize| c.axes.indices().position(|b| b == a).map(|i| *row0 + i);
            let r = (c.name.clone(), [pos(0), pos(1), pos(2)]);
            *row0 += c.axes.count();
            Some(r)
        })
        .collect();
    xs.iter()
        .map(|x| {
            let q = &x.as_slice()[..nv];
            full.contact_positions(q, &mut p);
            let at = |i: Option<usize>| i.map_or(0.0, |i| q[i]);
            let base = [at(ix), at(iy), at(iz)];
            let mut f = Stick {
                lines: Vec::new(),
                feet: Vec::new(),
                front: Vec::new(),
                front_feet: Vec::new(),
            };
            for (name, rows) in &layout {
                let foot: [f64; 3] = std::array::from_fn(|k| rows[k].map_or(base[k], |i| p[i]));
                let side = if iy.is_some() && foot[1] > base[1] {
                    Side::Left
                } else {
                    Side::Right
                };
                f.lines
                    .push((side, vec![(base[0], base[2]), (foot[0], foot[2])]));
                f.feet.push((name.clone(), (foot[0], foot[2])));
                if iy.is_some() {
                    f.front
                        .push((side, vec![(base[1], base[2]), (foot[1], foot[2])]));
                    f.front_feet.push((name.clone(), (foot[1], foot[2])));
                }
            }
            f
        })
        .collect()
}
