//! Every file of one `rbdgen ddp` run, written by [`write_run_files`]: the
//! trajectory (`trajectory.json`, `trajectory.csv`, see `ddp_files`), the
//! figures (`joints.png`, `torques.png`, `forces.png`, `convergence.png`,
//! `motion.png`, see `figures`), `player.html` ([`write_player`]) and,
//! when asked, the Pinocchio export. Each is written atomically (a
//! temporary file in the folder renamed over its name, see `io`).

use crate::ddp::files::{Run, csv, json};
use crate::ddp::frames::Stick;
use crate::ddp::io::{DdpCliError, WriteFailure, write, write_with};
use crate::figures::{self, FigureError};
use crate::pinocchio_export::{ExportContact, PinocchioLayout};
use crate::player::shipped_player;
use rbdgen_ddp::DdpSolver;
use rbdgen_runtime::ResidualDerivatives;
use std::path::{Path, PathBuf};

/// The files a run writes into its output directory, with what they show
/// (also the names `--export-pinocchio` may not take).
pub const RUN_FILES: [(&str, &str); 8] = [
    ("trajectory.json", " (named per-node arrays, format 1)"),
    ("trajectory.csv", " (the same columns, one row per node)"),
    (
        "joints.png",
        " (joint positions and velocities with their limits)",
    ),
    ("torques.png", " (torques with their limits)"),
    ("forces.png", " (contact forces with the friction cone)"),
    (
        "convergence.png",
        " (cost, gradient, regularization, step, violations)",
    ),
    ("motion.png", " (snapshots with time and contacts)"),
    ("player.html", " (3D player; open in a browser)"),
];

/// Snapshots in `motion.png`.
const SNAPSHOTS: usize = 12;

impl From<FigureError> for DdpCliError {
    fn from(e: FigureError) -> DdpCliError {
        DdpCliError::Write {
            path: e.file,
            source: std::io::Error::other(e.message),
        }
    }
}

/// The torque limits shown in `torques.png`: `problem`'s where it
/// enforces its own (`ShootingProblem::torque_limits`), else the URDF's
/// effort limits.
pub fn torque_limits(
    run: &Run,
    problem: Option<(Vec<f64>, Vec<f64>)>,
) -> Option<(Vec<(f64, f64)>, String)> {
    if let Some((lo, hi)) = problem.filter(|(lo, _)| lo.len() == run.actuated.len()) {
        let l = lo.into_iter().zip(hi).collect();
        return Some((l, "the problem's".into()));
    }
    let model = crate::robots::find(&run.robot).map(crate::robots::model)?;
    let lim: Vec<(f64, f64)> = run
        .control_names()
        .iter()
        .map(|n| {
            let e = model
                .bodies
                .iter()
                .find(|b| &b.joint_name == n)
                .and_then(|b| b.effort)
                .unwrap_or(f64::INFINITY);
            (-e, e)
        })
        .collect();
    lim.iter()
        .any(|l| l.1.is_finite())
        .then(|| (lim, "URDF effort".into()))
}

/// A figure drawn into a temporary file, then renamed over `file`.
pub fn figure(
    file: &Path,
    draw: impl FnOnce(&Path) -> Result<(), FigureError>,
) -> Result<(), DdpCliError> {
    write_with(file, draw).map_err(|e| match e {
        WriteFailure::Writer(e) => DdpCliError::Write {
            path: file.to_path_buf(),
            source: std::io::Error::other(e.message),
        },
        WriteFailure::Io(path, source) => DdpCliError::Write { path, source },
    })
}

/// Writes `player.html` of a solve on the shipped robot `robot` to `path`
/// (a `PlayerError` is reported as the file that cannot be written, with
/// the error as its cause).
pub fn write_player<R: ResidualDerivatives>(
    s: &DdpSolver<R>,
    robot: &str,
    title: &str,
    path: &Path,
) -> Result<(), DdpCliError> {
    let page = shipped_player(s, robot, title).map_err(|e| DdpCliError::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    write(path, &page)
}

/// Writes every file of a run into `out` (and the Pinocchio export to
/// `export` with `layout`), returning the paths written with what each
/// shows, in order. `frames` are the stick figures per node.
///
/// This is the one place a run's files are written: a new kind of output
/// goes here, and its name into [`RUN_FILES`]. The last of them,
/// `player.html`, needs the solver and is written by the caller
/// ([`write_player`]).
pub fn write_run_files(
    out: &Path,
    run: &Run,
    frames: &[Stick],
    export: Option<(&Path, &PinocchioLayout)>,
) -> Result<Vec<(PathBuf, &'static str)>, DdpCliError> {
    let mut wrote = Vec::new();
    let mut file = |name: &str, what: &'static str| {
        let p = out.join(name);
        wrote.push((p.clone(), what));
        p
    };
    let [j, c, jp, tp, fp, cp, mp, _player] = RUN_FILES;
    write(&file(j.0, j.1), &json(run)?)?;
    write(&file(c.0, c.1), &csv(run))?;
    let model = crate::robots::find(&run.robot).map(crate::robots::model);
    let groups = figures::joints::groups(run, model.as_ref());
    figure(&file(jp.0, jp.1), |f| {
        figures::joints::joints(f, run, &groups)
    })?;
    figure(&file(tp.0, tp.1), |f| {
        figures::joints::torques(f, run, &groups)
    })?;
    figure(&file(fp.0, fp.1), |f| figures::forces::forces(f, run))?;
    figure(&file(cp.0, cp.1), |f| {
        figures::convergence::convergence(f, &run.title, &run.history)
    })?;
    figure(&file(mp.0, mp.1), |f| {
        figures::motion::motion(f, run, frames, SNAPSHOTS)
    })?;
    if let Some((path, layout)) = export {
        let us: Vec<Vec<f64>> = run.us[..run.us.len() - 1]
            .iter()
            .map(|u| u.clone().unwrap_or_default())
            .collect();
        let nodes: Vec<String> = run.kind[..run.kind.len() - 1]
            .iter()
            .map(|k| k.as_str().to_string())
            .collect();
        let mut e = layout.trajectory(&run.robot, &run.xs, &us, &nodes)?;
        e.time = run.time.clone();
        e.ground = run.ground;
        e.active = run.active.clone();
        e.contacts = model
            .iter()
            .flat_map(|m| &m.contacts)
            .map(|c| ExportContact {
                name: c.name.clone(),
                link: c.link.clone(),
                point: c.point,
            })
            .collect();
        write(path, &e.to_json()?)?;
        wrote.push((path.to_path_buf(), " (Pinocchio's convention)"));
    }
    Ok(wrote)
}
