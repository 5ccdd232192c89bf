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

/// The options of `rbdgen ddp`.
#[derive(Clone, Debug)]
pub struct DdpArgs {
    /// `--problem`.
    pub problem: GaitChoice,
    /// `--robot` (with `--gait`).
    pub robot: Option<String>,
    /// `--gait`.
    pub gait: Option<PathBuf>,
    /// `--mode`.
    pub mode: Option<ModeChoice>,
    /// `--max-iterations`.
    pub max_iterations: Option<usize>,
    /// `--out`.
    pub out: Option<PathBuf>,
    /// `--quiet`.
    pub quiet: bool,
    /// `--shooting`.
    pub shooting: Option<ShootingChoice>,
    /// `--schedule`.
    pub schedule: Option<ScheduleChoice>,
    /// `--export-pinocchio`.
    pub export: Option<PathBuf>,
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
            export: a.export.as_deref(),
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
        a.export.as_deref(),
    )?)
}

/// The options of `rbdgen bench-ddp`.
#[derive(Clone, Debug)]
pub struct BenchDdpArgs {
    /// `--problem`.
    pub problem: GaitChoice,
    /// `--anchor`.
    pub anchor: Option<PathBuf>,
    /// `--reps`.
    pub reps: usize,
    /// `--runs`.
    pub runs: usize,
    /// `--iterations`.
    pub iterations: usize,
    /// `--seed`.
    pub seed: u64,
    /// `--u-noise`.
    pub u_noise: f64,
    /// `--x-noise`.
    pub x_noise: f64,
    /// `--modes`.
    pub modes: Vec<SecondOrder>,
    /// `--out`.
    pub out: Option<PathBuf>,
    /// `--shooting`, `--schedule`.
    pub variant: Variant,
    /// `--noise-sigmas`.
    pub noise_sigmas: Vec<f64>,
}

/// `rbdgen bench-ddp`: the Fig. 3 protocol (planar), the Mini Cheetah's
/// timings, or ANYmal's cold solves or noise protocol.
pub fn bench_ddp(a: BenchDdpArgs) -> Result<(), DdpCliError> {
    let out = |default: &str| a.out.clone().unwrap_or_else(|| PathBuf::from(default));
    if a.problem.is_anymal() && !a.noise_sigmas.is_empty() {
        let spec = crate::ddp::noise::NoiseSpec {
            gait: a.problem,
            sigmas: &a.noise_sigmas,
            runs: a.runs,
            iterations: a.iterations,
            seed: a.seed,
            modes: &a.modes,
        };
        crate::ddp::noise::anymal_noise(&spec, &out("results/bench_cheetah"))
    } else if a.problem == GaitChoice::Planar {
        let b = crate::ddp::bench::PlanarBench {
            runs: a.runs,
            iterations: a.iterations,
            seed: a.seed,
            u_noise: a.u_noise,
            x_noise: a.x_noise,
            modes: a.modes.clone(),
            variant: a.variant,
        };
        crate::ddp::bench::bench_planar(&b, &out("results/bench_ddp"))
    } else {
        let anchor: Option<&Path> = a.anchor.as_deref();
        let dir = out("results/bench_cheetah");
        crate::ddp::bench::bench_cheetah(a.problem, a.reps, &a.modes, anchor, &dir)
    }
}
