//! The `rbdgen` command line's arguments (clap): the subcommands and their
//! options, every enumerated option a `ValueEnum` so `--help` lists it.

use crate::ddp::command::{BenchDdpArgs, DdpArgs};
use clap::{Parser, Subcommand, ValueEnum};
use rbdgen_codegen::{FunctionSet, MimicPolicy};
use rbdgen_runtime::RootKind;
use std::path::PathBuf;

/// `--root` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum RootArg {
    // no root coordinates
    Fixed,
    // root_x, root_z, root_ry
    Planar,
    // root_x, root_y, root_z, root_rz, root_ry, root_rx
    Floating,
}

impl From<RootArg> for RootKind {
    fn from(r: RootArg) -> RootKind {
        match r {
            RootArg::Fixed => RootKind::Fixed,
            RootArg::Planar => RootKind::Planar,
            RootArg::Floating => RootKind::Floating,
        }
    }
}

/// `--mimic` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum MimicArg {
    Reject,
    Independent,
    Coupled,
}

impl From<MimicArg> for MimicPolicy {
    fn from(m: MimicArg) -> MimicPolicy {
        match m {
            MimicArg::Reject => MimicPolicy::Reject,
            MimicArg::Independent => MimicPolicy::Independent,
            MimicArg::Coupled => MimicPolicy::Coupled,
        }
    }
}

#[derive(Parser)]
#[command(
    name = "rbdgen",
    version,
    about = "Rigid-body dynamics derivatives compiler: inspect and evaluate robots"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(clap::Args)]
pub(crate) struct ModelArgs {
    /// The URDF file (its sidecar NAME.toml beside it is used if present).
    pub(crate) urdf: PathBuf,
    /// Root joint kind, overriding the sidecar's.
    #[arg(long, value_enum)]
    pub(crate) root: Option<RootArg>,
    /// Sidecar file to use instead of the one beside the URDF.
    #[arg(long)]
    pub(crate) sidecar: Option<PathBuf>,
    /// `<mimic>` joints: `reject` (default), `independent` (load them as
    /// free coordinates, as Pinocchio does) or `coupled` (they follow their
    /// leader, as Pinocchio's mimic=True), overriding the sidecar.
    #[arg(long, value_enum)]
    pub(crate) mimic: Option<MimicArg>,
}

/// The model options of `info` and `eval`, which take either a URDF or a
/// shipped robot (`--robot`, declared by each command beside this group).
#[derive(clap::Args)]
pub(crate) struct ModelOrRobot {
    /// The URDF file (its sidecar NAME.toml beside it is used if present).
    #[arg(required_unless_present = "robot", conflicts_with = "robot")]
    urdf: Option<PathBuf>,
    /// Root joint kind, overriding the sidecar's.
    #[arg(long, value_enum, conflicts_with = "robot")]
    root: Option<RootArg>,
    /// Sidecar file to use instead of the one beside the URDF.
    #[arg(long, conflicts_with = "robot")]
    sidecar: Option<PathBuf>,
    /// `<mimic>` joints: `reject` (default), `independent` or `coupled`.
    #[arg(long, value_enum, conflicts_with = "robot")]
    mimic: Option<MimicArg>,
}

impl ModelOrRobot {
    /// The URDF's options, `None` when a robot was named instead.
    pub(crate) fn model(self) -> Option<ModelArgs> {
        let ModelOrRobot {
            urdf,
            root,
            sidecar,
            mimic,
        } = self;
        urdf.map(|urdf| ModelArgs {
            urdf,
            root,
            sidecar,
            mimic,
        })
    }
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// What a user checks first: bodies, coordinates, masses, contacts (of
    /// a URDF, or of a robot shipped in models/ with --robot).
    Info {
        #[command(flatten)]
        model: ModelOrRobot,
        /// A robot compiled from models/ (e.g. anymal) instead of a URDF.
        #[arg(long)]
        robot: Option<String>,
        /// Print one JSON object (`format` 1) instead of the text table.
        #[arg(long)]
        json: bool,
    },
    /// Evaluates RNEA, the mass matrix, contact Jacobian/drift, mRNEAc, the
    /// forward contact dynamics and the impact map at a state, with their
    /// first and (contracted) second derivatives; prints one JSON object.
    Eval {
        #[command(flatten)]
        model: ModelOrRobot,
        /// Evaluate with the generated robot NAME compiled from models/
        /// instead of the generic backend (its contacts are the sidecar's;
        /// the input's contacts must name a subset).
        #[arg(long)]
        robot: Option<String>,
        /// The state: JSON with "q", "v", "a", "tau", "mu" (name -> number),
        /// optional "contacts", "lambda", "pi", "gamma" {"qdd", "lambda"}.
        /// `-` reads standard input. At most 4 MiB.
        #[arg(long, short, value_parser = clap::builder::NonEmptyStringValueParser::new())]
        input: String,
        /// Pretty-print the JSON.
        #[arg(long)]
        pretty: bool,
    },
    /// Prints the generated Rust module of a URDF, with per-function
    /// operation counts.
    Gen {
        #[command(flatten)]
        model: ModelArgs,
        /// Write the module to this file instead of standard output.
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Compile only these functions (comma-separated names, e.g.
        /// `rnea,rnea_derivatives`; `all` by default) besides the primal
        /// ones behind `Robot`, which are always compiled; a function whose
        /// trait needs others is refused naming them.
        #[arg(long, value_parser = parse_functions, default_value = "all")]
        functions: FunctionSet,
        /// Vectorize the derivative code across this many tangent lanes
        /// (`auto`: 8 where this build has AVX-512F, 4 with AVX and FMA, else
        /// scalar; `off`: scalar).
        #[arg(long, value_enum, default_value_t = LanesChoice::Auto)]
        lanes: LanesChoice,
    },
    /// Times every function of a generated robot and of the generic backend
    /// on the same model (median ns per call, side by side).
    Bench {
        /// A robot compiled from models/ (e.g. mini_cheetah).
        #[arg(long)]
        robot: String,
        /// Print JSON: {"robot", "results": [{"function", "backend", "ns"}]}.
        #[arg(long)]
        json: bool,
        /// Only these functions (comma-separated).
        #[arg(
            long,
            value_delimiter = ',',
            value_parser = clap::builder::PossibleValuesParser::new(crate::bench::FUNCTIONS)
        )]
        function: Vec<String>,
        /// Samples per function (the median is reported), 1 to 10000.
        #[arg(
            long,
            default_value_t = 21,
            allow_hyphen_values = true,
            value_parser = clap::value_parser!(u32).range(1..=10_000)
        )]
        samples: u32,
        /// Milliseconds per sample, 1 to 60000.
        #[arg(
            long,
            default_value_t = 20,
            allow_hyphen_values = true,
            value_parser = clap::value_parser!(u64).range(1..=60_000)
        )]
        sample_ms: u64,
    },
    /// Optimizes a gait with hybrid DDP: a built-in problem (--problem: the
    /// planar quadruped's bound, the seed paper's Fig. 3, the Mini
    /// Cheetah's, Crocoddyl's ANYmal gaits) or a gait file on a robot of
    /// models/ (--robot --gait); prints the iteration table, writes the
    /// trajectory (JSON, CSV), PNG figures and player.html into --out.
    Ddp(DdpArgs),
    /// The seed paper's Fig. 3 protocol: a nominal bound, then K noisy
    /// initial trajectories, a fixed number of iterations each, per mode.
    BenchDdp(BenchDdpArgs),
    /// Redraws `bench_ddp.png` from the `bench_ddp.json` a `bench-ddp` run
    /// saved (hidden: a figure tool, not a workflow).
    #[command(hide = true)]
    ReplotBench {
        /// The folder of the saved run (`bench-ddp --out`).
        dir: PathBuf,
    },
    /// Writes the n-link pinned pendubot (URDF + sidecar) into a directory.
    Pendubot {
        /// Number of links (2 to 1000).
        #[arg(value_parser = clap::value_parser!(u16).range(2..=1000))]
        n: u16,
        /// Directory to write pendubot_N.urdf and pendubot_N.toml into.
        #[arg(long, short, default_value = "models")]
        out_dir: PathBuf,
    },
}

/// `--functions`: known names whose traits are complete (the error names the
/// valid functions, or the missing ones and the fix).
fn parse_functions(s: &str) -> Result<FunctionSet, String> {
    let set: FunctionSet = s.parse().map_err(|e| format!("{e}"))?;
    set.check().map_err(|e| e.to_string())?;
    Ok(set)
}

/// `rbdgen gen --lanes`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LanesChoice {
    /// Scalar code only.
    Off,
    /// Four lanes per vector.
    #[value(name = "4")]
    Four,
    /// Eight lanes per vector.
    #[value(name = "8")]
    Eight,
    /// Eight where this build has AVX-512F, four with AVX and FMA, else off.
    Auto,
}

impl From<LanesChoice> for rbdgen_codegen::LaneWidth {
    fn from(c: LanesChoice) -> Self {
        match c {
            LanesChoice::Off => rbdgen_codegen::LaneWidth::Off,
            LanesChoice::Four => rbdgen_codegen::LaneWidth::Four,
            LanesChoice::Eight => rbdgen_codegen::LaneWidth::Eight,
            LanesChoice::Auto => rbdgen_codegen::LaneWidth::Auto,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// clap's own consistency checks of every subcommand (ids named by
    /// `requires` / `conflicts_with` exist, no two args share a name).
    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }
}
