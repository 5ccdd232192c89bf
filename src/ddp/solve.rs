//! One `rbdgen ddp` run, whichever problem it solves: every check that
//! can refuse it before anything is created ([`Job::prepare`]: the export's
//! layout, every output path against the run's inputs and its own files),
//! the output folder held, then solve, print and write
//! ([`Job::solve_and_write`]). Robot-specific numbers (friction, torque
//! limits) come from the problem, never from the robot's name.

use crate::ddp::choice::mode_name;
use crate::ddp::files::Run;
use crate::ddp::frames::Stick;
use crate::ddp::io::{
    Console, DdpCliError, OutDir, finite, prepare_file, refuse_inputs, same_file,
};
use crate::ddp::output::{RUN_FILES, torque_limits, write_player, write_run_files};
use crate::pinocchio_export::{ExportError, PinocchioLayout};
use rbdgen_ddp::{DdpSolver, IterationStats, SecondOrder, SolveReport};
use rbdgen_gaits::checks::{CheckLimits, DEFAULT_TOL, PhysicalReport, physical_checks};
use rbdgen_gaits::problems::planar_bound::FRICTION;
use rbdgen_runtime::ResidualDerivatives;
use std::path::{Path, PathBuf};

/// One `rbdgen ddp` run's settings and its held output folder.
pub struct Job<'a> {
    /// The second-order mode.
    pub mode: SecondOrder,
    /// No per-iteration table.
    pub quiet: bool,
    /// Standard output.
    pub con: Console,
    out: OutDir,
    export: Option<(&'a Path, PinocchioLayout)>,
}

/// The files of the shipped robot `robot` in `models/` (its URDF, sidecar
/// and any other `NAME.*` file), as inputs a run must not overwrite.
pub fn model_files(robot: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let prefix = format!("{robot}.");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with(&prefix))
                })
                .collect()
        })
        .unwrap_or_default();
    files.push(dir.join(format!("{robot}.urdf")));
    files
}

impl<'a> Job<'a> {
    /// Checks what can refuse the run before anything is created: the
    /// robot's Pinocchio layout when `export` is given, `export` against
    /// `inputs` (each with what it is), the robot's model files and the
    /// run's own files in `out`, and the run's own files against the
    /// inputs; then holds `out` (see [`OutDir::hold`]) and checks that
    /// `export` can be written.
    pub fn prepare(
        robot: &str,
        mode: SecondOrder,
        quiet: bool,
        out: &Path,
        export: Option<&'a Path>,
        inputs: &[(&Path, &str)],
    ) -> Result<Job<'a>, DdpCliError> {
        let models = model_files(robot);
        let mut all: Vec<(&Path, &str)> = inputs.to_vec();
        all.extend(
            models
                .iter()
                .map(|p| (p.as_path(), "a model file of the robot")),
        );
        let own: Vec<&str> = RUN_FILES.iter().map(|f| f.0).collect();
        for name in &own {
            let file = out.join(name);
            if let Some((input, what)) = all.iter().find(|(p, _)| same_file(&file, p)) {
                return Err(DdpCliError::OutputIsInput {
                    option: "--out",
                    path: file,
                    what: format!(
                        "{what} ({}), and the run writes its {name} there",
                        input.display()
                    ),
                    fix: "choose another output folder",
                });
            }
        }
        let export = match export {
            Some(file) => {
                refuse_inputs("--export-pinocchio", file, &all, out, &own)?;
                let layout = PinocchioLayout::shipped(robot)
                    .unwrap_or_else(|| Err(ExportError::NotShipped(robot.to_string())))?;
                Some((file, layout))
            }
            None => None,
        };
        let out = OutDir::hold(out)?;
        if let Some((file, _)) = &export {
            prepare_file(file)?;
        }
        Ok(Job {
            mode,
            quiet,
            con: Console::default(),
            out,
            export,
        })
    }

    /// Solves with `s` on the shipped robot `robot`, prints the table
    /// (unless quiet) and the result, and writes every file of the run
    /// (`frames`: the stick figures per node).
    pub fn solve_and_write<R: ResidualDerivatives + Clone>(
        &self,
        mut s: DdpSolver<R>,
        robot: &str,
        title: &str,
        coords: Vec<String>,
        frames: impl Fn(&mut DdpSolver<R>) -> Vec<Stick>,
    ) -> Result<(), DdpCliError> {
        let (con, out, mode) = (&self.con, self.out.path(), self.mode);
        con.line(&format!(
            "{title}: {} nodes ({} phases), mode {}, initial cost {:.6e}",
            s.problem().nodes().len(),
            s.problem().phase_count(),
            mode_name(mode),
            finite("the initial cost", s.cost())?
        ));
        if !self.quiet {
            con.line(&IterationStats::header());
            let c = con.clone();
            s.set_callback(move |st| c.line(&st.row()));
        }
        let report = s.solve();
        con.line(&report_line(&report)?);
        let termination = report.termination.describe();
        let mut run = Run::collect(&mut s, robot, title, mode_name(mode), termination);
        run.coordinates = coords;
        run.torque_limits = torque_limits(&run, s.problem().torque_limits());
        run.friction = s.problem().friction();
        con.line(&physical_report(&mut s, &run).to_string());
        let frames = frames(&mut s);
        let export = self.export.as_ref().map(|(p, l)| (*p, l));
        let mut wrote = write_run_files(out, &run, &frames, export)?;
        let player = RUN_FILES[RUN_FILES.len() - 1];
        write_player(&s, robot, title, &out.join(player.0))?;
        wrote.push((out.join(player.0), player.1));
        for (file, what) in wrote {
            con.line(&format!("wrote {}{what}", file.display()));
        }
        Ok(())
    }

    /// Flushes standard output (see [`Console::finish`]).
    pub fn finish(&self) -> Result<(), DdpCliError> {
        self.con.finish()
    }
}

pub fn report_line(r: &SolveReport) -> Result<String, DdpCliError> {
    Ok(format!(
        "{}: {} iterations, {:.3} s, cost {:.8e}, inequality violation {:.2e}, switching violation {:.2e} m",
        r.termination.describe(),
        r.iterations,
        finite("the solve time", r.seconds)?,
        finite("the final cost", r.cost)?,
        finite("the final inequality violation", r.violation)?,
        finite("the final switching violation", r.switching)?
    ))
}

/// The physical checks of the solution (every robot) against the URDF's
/// joint limits, the torque limits the figures show and the problem's own
/// friction coefficient (the planar bound's [`FRICTION`] when it has no
/// cone).
fn physical_report<R: ResidualDerivatives + Clone>(
    s: &mut DdpSolver<R>,
    run: &Run,
) -> PhysicalReport {
    let (xs, us, ls) = (
        s.states().to_vec(),
        s.controls().to_vec(),
        s.forces().to_vec(),
    );
    let mut limits = CheckLimits::new(run.friction.unwrap_or(FRICTION), DEFAULT_TOL);
    if let Some((torque, _)) = &run.torque_limits {
        limits = limits.with_torque(torque.clone());
    }
    physical_checks(s.problem_mut(), &xs, &us, &ls, &limits)
}
