//! Every file of one `rbdgen ddp` run, written by [`write_run_files`]: the
//! trajectory (`trajectory.json`, `trajectory.csv`, see `ddp_files`), the
//! figures (`joints.png`, `torques.png`, `forces.png`, `convergence.png`,
//! `motion.png`, see `figures`) and, when asked, the Pinocchio export.

use crate::ddp_cli::{DdpCliError, write};
use crate::ddp_files::{Run, csv, json};
use crate::ddp_frames::Stick;
use crate::figures::{self, FigureError};
use crate::pinocchio_export::PinocchioLayout;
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

/// The torque limits shown in `torques.png`: the problem's where it
/// enforces its own (the planar and Mini Cheetah bounds), else the URDF's
/// effort limits.
pub fn torque_limits(run: &Run) -> Option<(Vec<(f64, f64)>, String)> {
    use rbdgen_gaits::problems::{mini_cheetah, planar_bound};
    let nu = run.actuated.len();
    match run.robot.as_str() {
        "mini_cheetah" => {
            let t = mini_cheetah::torque_limits();
            let l = t.lower.iter().zip(t.upper.iter()).map(|(&a, &b)| (a, b));
            return Some((l.collect(), "the problem's".into()));
        }
        "planar_quadruped" => {
            let l = planar_bound::TORQUE_LIMIT;
            return Some((vec![(-l, l); nu], "the problem's".into()));
        }
        _ => {}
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

/// Writes every file of a run into `out` (and the Pinocchio export to
/// `export` with `layout`), returning the paths written with what each
/// shows, in order. `frames` are the stick figures per node.
///
/// This is the one place a run's files are written: a new kind of output
/// goes here, and its name into [`RUN_FILES`]. The last of them,
/// `player.html`, needs the solver and is written by the caller
/// ([`crate::player::write_player`]).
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
    figures::joints::joints(&file(jp.0, jp.1), run, &groups)?;
    figures::joints::torques(&file(tp.0, tp.1), run, &groups)?;
    figures::forces::forces(&file(fp.0, fp.1), run)?;
    figures::convergence::convergence(&file(cp.0, cp.1), &run.title, &run.history)?;
    figures::motion::motion(&file(mp.0, mp.1), run, frames, SNAPSHOTS)?;
    if let Some((path, layout)) = export {
        let us: Vec<Vec<f64>> = run.us[..run.us.len() - 1]
            .iter()
            .map(|u| u.clone().unwrap_or_default())
            .collect();
        let nodes: Vec<String> = run.kind[..run.kind.len() - 1]
            .iter()
            .map(|k| k.as_str().to_string())
            .collect();
        let e = layout.trajectory(&run.robot, &run.xs, &us, &nodes)?;
        write(path, &e.to_json()?)?;
        wrote.push((path.to_path_buf(), " (Pinocchio's convention)"));
    }
    Ok(wrote)
}
