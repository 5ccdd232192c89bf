//! `rbdgen ddp` and `rbdgen bench-ddp` from their parsed arguments: the
//! defaults applied (a gait file's own settings where it has them) and the
//! run handed to `run`, `gait`, `bench` or `noise`.

use crate::ddp::choice::{
    DEFAULT_MAX_ITERATIONS, GaitChoice, ModeChoice, ScheduleChoice, ShootingChoice, Variant,
};
use crate::ddp::gait::{GaitCliError, GaitRun};
use crate::ddp::io::DdpCliError;
use rbdgen_ddp::SecondOrder;
use std::path::{Path, PathBuf};

/// The options of `rbdgen ddp` (clap: each declared here, once).
#[derive(Clone, Debug, clap::Args)]
pub struct DdpArgs {
    /// The problem: planar (the planar quadruped's bound, the seed
    /// paper's Fig. 3), cheetah (the Mini Cheetah's 3D bound) or
    /// cheetah-crocoddyl (Crocoddyl's bounding phases on the Mini
    /// Cheetah), anymal-bounding, anymal-walking, anymal-jumping
    /// (Crocoddyl's own ANYmal problems, from its warm start).
    #[arg(long, value_enum, default_value_t = GaitChoice::Planar)]
    pub problem: GaitChoice,
    /// A robot of models/ to optimize with --gait (instead of --problem).
    #[arg(long, requires = "gait", conflicts_with = "problem")]
    pub robot: Option<String>,
    /// A gait file (docs/gait-file.md, examples/gaits/) for --robot; its
    /// solver options apply unless given here.
    #[arg(long, value_name = "GAIT.toml", requires = "robot")]
    pub gait: Option<PathBuf>,
    /// Second-order dynamics information: mrneac (the paper), tensor
    /// (the baseline) or none (iLQR) [default: mrneac].
    #[arg(long, value_enum)]
    pub mode: Option<ModeChoice>,
    /// Iterations per augmented-Lagrangian inner solve. Given, it wins;
    /// else a gait file's solver.max_iterations; else 200.
    #[arg(long)]
    pub max_iterations: Option<usize>,
    /// single (rollouts) or multiple (FDDP: node states with gaps; the
    /// planar bound then starts from x0 at every node) [default: single].
    #[arg(long, value_enum)]
    pub shooting: Option<ShootingChoice>,
    /// Regularization schedule: tassa (a rate that remembers) or fixed
    /// (the authors' x4 / /20, the schedule before issue 11) [default: tassa].
    #[arg(long, value_enum)]
    pub schedule: Option<ScheduleChoice>,
    /// Output directory (default: results/planar_bounding,
    /// results/cheetah_bounding or results/cheetah_crocoddyl; with
    /// --gait, results/<the gait file's stem>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No per-iteration table.
    #[arg(long)]
    pub quiet: bool,
    /// Also write the trajectory in Pinocchio's (Crocoddyl's)
    /// convention: free-flyer q (x y z qx qy qz qw, joints), base-frame
    /// twist, u in Pinocchio's joint order (refused for a planar root).
    #[arg(long, value_name = "FILE.json")]
    pub export_pinocchio: Option<PathBuf>,
}

/// Why `rbdgen ddp` failed: a gait file's run or a built-in problem's.
#[derive(Debug, thiserror::Error)]
pub enum DdpError {
    /// `--robot --gait`.
    #[error(transparent)]
    Gait(#[from] GaitCliError),
    /// `--problem`.
    #[error(transparent)]
    Cli(#[from] DdpCliError),
}

/// `rbdgen ddp`: a gait file on a robot (its own settings unless the
/// command line gives them), or a built-in problem (the command line's
/// settings, else the defaults).
pub fn ddp(a: DdpArgs) -> Result<(), DdpError> {
    if let (Some(robot), Some(gait)) = (a.robot.as_deref(), a.gait.as_deref()) {
        let run = GaitRun {
            robot,
            gait,
            mode: a.mode.map(Into::into),
            max_iterations: a.max_iterations,
            shooting: a.shooting,
            schedule: a.schedule,
            out: a.out,
            quiet: a.quiet,
            export: a.export_pinocchio.as_deref(),
        };
        return Ok(crate::ddp::gait::run(&run)?);
    }
    let mode = a.mode.unwrap_or(ModeChoice::Mrneac);
    let variant = Variant {
        shooting: a.shooting.unwrap_or(ShootingChoice::Single),
        schedule: a.schedule.unwrap_or(ScheduleChoice::Tassa),
    };
    let out = a.out.unwrap_or_else(|| a.problem.default_out());
    Ok(crate::ddp::run::run(
        a.problem,
        mode.into(),
        a.max_iterations.unwrap_or(DEFAULT_MAX_ITERATIONS),
        &out,
        a.quiet,
        variant,
        a.export_pinocchio.as_deref(),
    )?)
}

/// The options of `rbdgen bench-ddp` (clap: each declared here, once).
#[derive(Clone, Debug, clap::Args)]
pub struct BenchDdpArgs {
    /// planar: the Fig. 3 noise protocol; cheetah-crocoddyl or cheetah:
    /// the Mini Cheetah's cold solve and one iteration's parts per mode.
    #[arg(long, value_enum, default_value_t = GaitChoice::Planar)]
    pub problem: GaitChoice,
    /// A Crocoddyl anchor's results (`bench_bounding.py --json`) to
    /// compare with (Mini Cheetah problems).
    #[arg(long)]
    pub anchor: Option<PathBuf>,
    /// Repetitions of each timed part (Mini Cheetah problems).
    #[arg(long, default_value_t = 30)]
    pub reps: usize,
    /// Noise realizations K.
    #[arg(long, default_value_t = 50)]
    pub runs: usize,
    /// Iterations per run.
    #[arg(long, default_value_t = 50)]
    pub iterations: usize,
    /// Seed of the first realization.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Wiener-noise scale on the controls (N m per sqrt(s)).
    #[arg(long, default_value_t = 10.0)]
    pub u_noise: f64,
    /// Wiener-noise scale on the states (per sqrt(s)).
    #[arg(long, default_value_t = 0.05)]
    pub x_noise: f64,
    /// Shooting of the noisy runs (planar): single or multiple.
    #[arg(long, value_enum, default_value_t = ShootingChoice::Single)]
    pub shooting: ShootingChoice,
    /// Regularization schedule: tassa (a rate that remembers) or fixed
    /// (the authors' x4 / /20, the schedule before issue 11).
    #[arg(long, value_enum, default_value_t = ScheduleChoice::Tassa)]
    pub schedule: ScheduleChoice,
    /// Modes (comma-separated).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "mrneac,tensor,none"
    )]
    pub modes: Vec<ModeChoice>,
    /// ANYmal problems: run Crocoddyl's noise protocol at these Wiener
    /// scales (N m / sqrt(s), comma-separated; `--runs` realizations,
    /// at most `--iterations` each) instead of the cold solves.
    #[arg(long, value_delimiter = ',', num_args = 1..=16)]
    pub noise_sigmas: Vec<f64>,
    /// Output directory (default: results/bench_ddp, or
    /// results/bench_cheetah for the Mini Cheetah problems).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `rbdgen bench-ddp`: the Fig. 3 protocol (planar), the Mini Cheetah's
/// timings, or ANYmal's cold solves or noise protocol.
pub fn bench_ddp(a: BenchDdpArgs) -> Result<(), DdpCliError> {
    let modes: Vec<SecondOrder> = a.modes.iter().map(|&m| m.into()).collect();
    let variant = Variant {
        shooting: a.shooting,
        schedule: a.schedule,
    };
    let out = |default: &str| a.out.clone().unwrap_or_else(|| PathBuf::from(default));
    if a.problem.is_anymal() && !a.noise_sigmas.is_empty() {
        let spec = crate::ddp::noise::NoiseSpec {
            gait: a.problem,
            sigmas: &a.noise_sigmas,
            runs: a.runs,
            iterations: a.iterations,
            seed: a.seed,
            modes: &modes,
        };
        crate::ddp::noise::anymal_noise(&spec, &out("results/bench_cheetah"))
    } else if a.problem == GaitChoice::Planar {
        let b = crate::ddp::bench::PlanarBench {
            runs: a.runs,
            iterations: a.iterations,
            seed: a.seed,
            u_noise: a.u_noise,
            x_noise: a.x_noise,
            modes,
            variant,
        };
        crate::ddp::bench::bench_planar(&b, &out("results/bench_ddp"))
    } else {
        let anchor: Option<&Path> = a.anchor.as_deref();
        let dir = out("results/bench_cheetah");
        crate::ddp::bench::bench_cheetah(a.problem, a.reps, &modes, anchor, &dir)
    }
}
