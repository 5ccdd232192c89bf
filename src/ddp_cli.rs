//! `rbdgen ddp` (and what `rbdgen bench-ddp`, in `ddp_bench`, shares with
//! it): thin glue around `rbdgen-ddp`.
//! The problems, warm starts, noise protocol and physical checks are
//! library code (`rbdgen_gaits::problems`); this module parses choices,
//! calls the library, prints tables and writes files.
//!
//! Output contract: every file the command promises is written whatever
//! happens to standard output (a closed pipe, `| head`, silences the rest of
//! the printing and the command ends quietly with success); the output
//! directory is created and probed for writing before any optimization;
//! every number printed is finite, or the command fails naming it.

use crate::ddp_anymal::{Anymal, anymal_frames, anymal_solver};
use crate::ddp_files::Run;
use crate::ddp_frames::{Stick, planar_frames, side_view};
use crate::ddp_output::{RUN_FILES, write_run_files};
use crate::pinocchio_export::{ExportError, PinocchioLayout};
use crate::robots::mini_cheetah::Generated as Cheetah;
use crate::robots::planar_quadruped::Generated as Planar;
use rbdgen_ddp::{DdpOptions, RegSchedule, Shooting};
use rbdgen_ddp::{DdpSolver, IterationStats, SecondOrder, ShootingProblemError, SolveReport};
use rbdgen_gaits::checks::{CheckLimits, DEFAULT_TOL, PhysicalReport, physical_checks};
use rbdgen_gaits::problems::planar_bound::{self, BoundingSpec, FRICTION, options};
use rbdgen_gaits::problems::{anymal, crocoddyl_phases, mini_cheetah};
use rbdgen_runtime::{ResidualDerivatives, Robot};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The problems `rbdgen ddp` optimizes (`--problem`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GaitChoice {
    /// The planar quadruped's bound (the seed paper's Fig. 3).
    Planar,
    /// The Mini Cheetah's 3D bound.
    Cheetah,
    /// Crocoddyl's ANYmal bounding phase structure on the Mini Cheetah.
    CheetahCrocoddyl,
    /// Crocoddyl's own ANYmal bounding (`SimpleQuadrupedalGaitProblem`).
    AnymalBounding,
    /// Crocoddyl's ANYmal walking.
    AnymalWalking,
    /// Crocoddyl's ANYmal jumping.
    AnymalJumping,
}

impl GaitChoice {
    /// The default output directory of `rbdgen ddp`.
    pub fn default_out(self) -> PathBuf {
        PathBuf::from(match self {
            GaitChoice::Planar => "results/planar_bounding",
            GaitChoice::Cheetah => "results/cheetah_bounding",
            GaitChoice::CheetahCrocoddyl => "results/cheetah_crocoddyl",
            GaitChoice::AnymalBounding => "results/anymal_bounding",
            GaitChoice::AnymalWalking => "results/anymal_walking",
            GaitChoice::AnymalJumping => "results/anymal_jumping",
        })
    }

    /// Whether this is one of Crocoddyl's ANYmal problems.
    pub fn is_anymal(self) -> bool {
        matches!(
            self,
            GaitChoice::AnymalBounding | GaitChoice::AnymalWalking | GaitChoice::AnymalJumping
        )
    }
}

/// The second-order dynamics information (`--mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeChoice {
    /// The seed paper's tensor-free contraction through mRNEAc.
    Mrneac,
    /// The baseline: the rank-3 tensor, then contracted.
    Tensor,
    /// None: iLQR / Gauss-Newton.
    #[value(alias = "ilqr")]
    None,
}

impl From<ModeChoice> for SecondOrder {
    fn from(m: ModeChoice) -> SecondOrder {
        match m {
            ModeChoice::Mrneac => SecondOrder::Mrneac,
            ModeChoice::Tensor => SecondOrder::Tensor,
            ModeChoice::None => SecondOrder::None,
        }
    }
}

/// Single or multiple shooting (`--shooting`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ShootingChoice {
    /// Controls only: every trajectory a rollout.
    Single,
    /// States and controls (FDDP): gaps between nodes, closed as it iterates.
    Multiple,
}

impl From<ShootingChoice> for Shooting {
    fn from(s: ShootingChoice) -> Shooting {
        match s {
            ShootingChoice::Single => Shooting::Single,
            ShootingChoice::Multiple => Shooting::Multiple,
        }
    }
}

/// The regularization schedule (`--schedule`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ScheduleChoice {
    /// The seed paper's authors': fixed factors up and down.
    Fixed,
    /// Tassa et al. 2012: a rate that remembers.
    Tassa,
}

/// The solver variant the command line selects (`--shooting`,
/// `--schedule`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    /// Single or multiple shooting.
    pub shooting: ShootingChoice,
    /// The regularization schedule.
    pub schedule: ScheduleChoice,
}

impl Variant {
    /// `o` with this variant's settings.
    pub fn apply(self, o: DdpOptions) -> DdpOptions {
        let schedule = match self.schedule {
            ScheduleChoice::Fixed => RegSchedule::Fixed,
            ScheduleChoice::Tassa => RegSchedule::TASSA,
        };
        DdpOptions {
            shooting: self.shooting.into(),
            schedule,
            ..o
        }
    }
}

/// The mode's name as the CLI spells it.
pub fn mode_name(m: SecondOrder) -> &'static str {
    match m {
        SecondOrder::Mrneac => "mrneac",
        SecondOrder::Tensor => "tensor",
        SecondOrder::None => "none",
    }
}

/// Why `rbdgen ddp` or `rbdgen bench-ddp` failed.
#[derive(Debug, thiserror::Error)]
pub enum DdpCliError {
    /// The problem or its initial guess is invalid.
    #[error(transparent)]
    Problem(#[from] ShootingProblemError),
    /// The output directory cannot be created or written.
    #[error("cannot write into the output directory {}: {source}; choose a writable one with --out", path.display())]
    OutDir {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A file cannot be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Standard output failed (other than a closed pipe).
    #[error("standard output: {0}")]
    Stdout(std::io::Error),
    /// A count option that cannot give a result.
    #[error("--{option} {value}: {fix}")]
    Count {
        /// The option.
        option: &'static str,
        /// The value given.
        value: usize,
        /// What to give instead.
        fix: &'static str,
    },
    /// A real-valued option out of its range.
    #[error("--{option} {value}: {fix}")]
    BadValue {
        /// The option.
        option: &'static str,
        /// The value given.
        value: f64,
        /// How to fix it.
        fix: &'static str,
    },
    /// A number to print is NaN or infinite.
    #[error("{what} is {value}, not a finite number: the result cannot be reported")]
    NotFinite {
        /// The quantity.
        what: String,
        /// Its value.
        value: f64,
    },
    /// The converged trajectory could not be linearized for timing.
    #[error("timing the converged trajectory of mode {mode}: {source}")]
    Linearize {
        /// The mode.
        mode: &'static str,
        /// The cause.
        source: ShootingProblemError,
    },
    /// The Crocoddyl anchor file cannot be read or is not its JSON.
    #[error("the anchor {}: {message}", path.display())]
    Anchor {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// JSON serialization failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// `--export-pinocchio` cannot convert this robot or trajectory.
    #[error("--export-pinocchio: {0}")]
    Export(#[from] ExportError),
}

/// `v`, or an error naming `what` if it is not finite.
pub(crate) fn finite(what: &str, v: f64) -> Result<f64, DdpCliError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(DdpCliError::NotFinite {
            what: what.to_string(),
            value: v,
        })
    }
}

/// Standard output that a closed pipe silences instead of ending the
/// command: after the first failed write nothing more is printed; a
/// failure other than a broken pipe is reported by [`Console::finish`].
/// Cloneable into the solver's per-iteration callback.
#[derive(Clone, Debug, Default)]
pub struct Console(Arc<Mutex<ConsoleState>>);

#[derive(Debug, Default)]
struct ConsoleState {
    closed: bool,
    error: Option<std::io::Error>,
}

impl Console {
    /// Prints `s` and a newline (nothing once the output is closed).
    pub fn line(&self, s: &str) {
        let mut st = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if st.closed {
            return;
        }
        let mut out = std::io::stdout().lock();
        if let Err(e) = out
            .write_all(s.as_bytes())
            .and_then(|()| out.write_all(b"\n"))
        {
            st.closed = true;
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                st.error = Some(e);
            }
        }
    }

    /// Flushes; an error if writing failed for another reason than a
    /// closed pipe.
    pub fn finish(&self) -> Result<(), DdpCliError> {
        let mut st = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if !st.closed
            && let Err(e) = std::io::stdout().lock().flush()
        {
            st.closed = true;
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                st.error = Some(e);
            }
        }
        match st.error.take() {
            Some(e) => Err(DdpCliError::Stdout(e)),
            None => Ok(()),
        }
    }
}

/// Creates `dir` and checks that a file can be written into it, before
/// any optimization runs.
pub fn prepare_out(dir: &Path) -> Result<(), DdpCliError> {
    let fail = |source| DdpCliError::OutDir {
        path: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(".rbdgen-write-probe");
    std::fs::write(&probe, b"").map_err(fail)?;
    std::fs::remove_file(&probe).map_err(fail)
}

/// Checks that `file` can be written (creating its folder), leaving no
/// file behind that was not there.
pub(crate) fn prepare_file(file: &Path) -> Result<(), DdpCliError> {
    let fail = |source| DdpCliError::Write {
        path: file.to_path_buf(),
        source,
    };
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(fail)?;
    }
    let existed = file.exists();
    std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(file)
        .map_err(fail)?;
    if !existed {
        std::fs::remove_file(file).map_err(fail)?;
    }
    Ok(())
}

pub(crate) fn write(path: &Path, text: &str) -> Result<(), DdpCliError> {
    std::fs::write(path, text).map_err(|source| DdpCliError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// The Mini Cheetah solvers: the 3D bound from its warm start, or
/// Crocoddyl's phases from Crocoddyl's.
pub(crate) fn cheetah_solver(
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

fn coordinates<R: Robot>(robot: &R) -> Vec<String> {
    (0..robot.nv())
        .map(|i| robot.coordinate_name(i).to_string())
        .collect()
}

/// `rbdgen ddp`: optimizes a gait, prints the table unless quiet, writes
/// the outputs into `out` (checked for writing first). Multiple shooting
/// starts the planar bound from `x0` at every node with quasi-static
/// controls (Crocoddyl's warm start), a guess single shooting cannot use.
pub fn run(
    gait: GaitChoice,
    mode: SecondOrder,
    max_iterations: usize,
    out: &Path,
    quiet: bool,
    variant: Variant,
) -> Result<(), DdpCliError> {
    run_with_export(gait, mode, max_iterations, out, quiet, variant, None)
}

/// [`run`], also writing the trajectory in Pinocchio's convention to
/// `export` (`--export-pinocchio`; the robot and the file are checked
/// before any optimization).
#[allow(clippy::too_many_arguments)]
pub fn run_with_export(
    gait: GaitChoice,
    mode: SecondOrder,
    max_iterations: usize,
    out: &Path,
    quiet: bool,
    variant: Variant,
    export: Option<&Path>,
) -> Result<(), DdpCliError> {
    prepare_out(out)?;
    if let Some(file) = export {
        if RUN_FILES.iter().any(|f| out.join(f.0) == file) {
            return Err(DdpCliError::Write {
                path: file.to_path_buf(),
                source: std::io::Error::other(
                    "the command writes that file itself; export to another name",
                ),
            });
        }
        prepare_file(file)?;
    }
    let con = Console::default();
    let opts = variant.apply(options(mode, max_iterations));
    let job = Job {
        mode,
        out,
        quiet,
        con: con.clone(),
        export,
    };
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
            let title = "planar quadruped bounding at 0.5 m/s";
            job.solve_and_write(s, "planar_quadruped", title, coords, |s| {
                planar_frames(s.states())
            })?;
        }
        g if g.is_anymal() => {
            let coords = coordinates(&Anymal::new());
            // multiple shooting always: Crocoddyl's warm start needs it
            let o = DdpOptions {
                schedule: opts.schedule,
                ..anymal::options(mode, max_iterations)
            };
            let s = anymal_solver(g, o)?;
            let title = match g {
                GaitChoice::AnymalWalking => "ANYmal walking (Crocoddyl's problem)",
                GaitChoice::AnymalJumping => "ANYmal jumping (Crocoddyl's problem)",
                _ => "ANYmal bounding (Crocoddyl's problem)",
            };
            job.solve_and_write(s, "anymal", title, coords, anymal_frames)?;
        }
        _ => {
            let coords = coordinates(&Cheetah::new());
            let s = cheetah_solver(gait, opts)?;
            let title = match gait {
                GaitChoice::Cheetah => "Mini Cheetah 3D bounding at 0.5 m/s",
                _ => "Mini Cheetah on Crocoddyl's bounding phases (h = 10 ms)",
            };
            job.solve_and_write(s, "mini_cheetah", title, coords, |s| {
                let xs = s.states().to_vec();
                let mut full = s.problem_mut().phase_robot(0).inner().clone();
                side_view(&mut full, &xs)
            })?;
        }
    }
    con.finish()
}

/// One `rbdgen ddp` run's settings and output.
pub(crate) struct Job<'a> {
    pub(crate) mode: SecondOrder,
    pub(crate) out: &'a Path,
    pub(crate) quiet: bool,
    pub(crate) con: Console,
    pub(crate) export: Option<&'a Path>,
}

impl Job<'_> {
    pub(crate) fn solve_and_write<R: ResidualDerivatives + Clone>(
        &self,
        mut s: DdpSolver<R>,
        robot: &str,
        title: &str,
        coords: Vec<String>,
        frames: impl Fn(&mut DdpSolver<R>) -> Vec<Stick>,
    ) -> Result<(), DdpCliError> {
        let (con, out, mode) = (&self.con, self.out, self.mode);
        let layout = match self.export {
            Some(_) => Some(PinocchioLayout::shipped(robot).expect("a shipped robot")?),
            None => None,
        };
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
        run.torque_limits = crate::ddp_output::torque_limits(&run);
        run.friction = Some(FRICTION);
        con.line(&physical_report(&mut s, &run).to_string());
        let frames = frames(&mut s);
        let export = self.export.zip(layout.as_ref());
        let mut wrote = write_run_files(out, &run, &frames, export)?;
        let player = RUN_FILES[RUN_FILES.len() - 1];
        crate::player::write_player(&s, robot, title, out)?;
        wrote.push((out.join(player.0), player.1));
        for (file, what) in wrote {
            con.line(&format!("wrote {}{what}", file.display()));
        }
        Ok(())
    }
}

pub(crate) fn report_line(r: &SolveReport) -> Result<String, DdpCliError> {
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
/// joint limits, the torque limits the figures show and `mu` = [`FRICTION`].
fn physical_report<R: ResidualDerivatives + Clone>(
    s: &mut DdpSolver<R>,
    run: &Run,
) -> PhysicalReport {
    let (xs, us, ls) = (
        s.states().to_vec(),
        s.controls().to_vec(),
        s.forces().to_vec(),
    );
    let mut limits = CheckLimits::new(FRICTION, DEFAULT_TOL);
    if let Some((torque, _)) = &run.torque_limits {
        limits = limits.with_torque(torque.clone());
    }
    physical_checks(s.problem_mut(), &xs, &us, &ls, &limits)
}
