//! The choices of `rbdgen ddp` and `rbdgen bench-ddp` (clap `ValueEnum`s)
//! and what they select in the optimizer: the built-in problems
//! ([`GaitChoice`], each naming its robot and default output folder), the
//! second-order mode, shooting and regularization schedule.

use rbdgen_ddp::{DdpOptions, RegSchedule, SecondOrder, Shooting};
use std::path::PathBuf;

/// The iterations per augmented-Lagrangian inner solve of a run without
/// `--max-iterations` (and, with `--gait`, without the file's
/// `solver.max_iterations`).
pub const DEFAULT_MAX_ITERATIONS: usize = 200;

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

    /// The shipped robot the problem is built on.
    pub fn robot(self) -> &'static str {
        match self {
            GaitChoice::Planar => "planar_quadruped",
            GaitChoice::Cheetah | GaitChoice::CheetahCrocoddyl => "mini_cheetah",
            _ => "anymal",
        }
    }

    /// The problem's title (printed, and in the files).
    pub fn title(self) -> &'static str {
        match self {
            GaitChoice::Planar => "planar quadruped bounding at 0.5 m/s",
            GaitChoice::Cheetah => "Mini Cheetah 3D bounding at 0.5 m/s",
            GaitChoice::CheetahCrocoddyl => {
                "Mini Cheetah on Crocoddyl's bounding phases (h = 10 ms)"
            }
            GaitChoice::AnymalBounding => "ANYmal bounding (Crocoddyl's problem)",
            GaitChoice::AnymalWalking => "ANYmal walking (Crocoddyl's problem)",
            GaitChoice::AnymalJumping => "ANYmal jumping (Crocoddyl's problem)",
        }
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
