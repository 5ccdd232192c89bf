//! The `rbdgen` command line: inspect and evaluate robots.
//!
//! Input bounds: a state file is at most [`MAX_STATE_BYTES`], a URDF at
//! most [`MAX_MODEL_BYTES`], a sidecar at most [`MAX_SIDECAR_BYTES`]
//! (checked before reading); model files must be regular files; `gen`
//! compiles at most [`rbdgen::eval::MAX_CONTACTS`] contacts. Output: every number printed is finite, or the
//! command fails naming it. A closed standard output ends a command
//! quietly, after every file it writes has been written.

use clap::{Parser, Subcommand, ValueEnum};
use rbdgen::eval::{EvalError, evaluate, evaluate_generated, parse_state};
use rbdgen_codegen::{LoadOptions, MimicPolicy, Model, ModelError, SidecarSource, load_with};
use rbdgen_runtime::RootKind;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Largest state file (or standard input) `eval` reads.
const MAX_STATE_BYTES: u64 = 4 << 20;

/// Largest URDF file the commands read.
const MAX_MODEL_BYTES: u64 = 64 << 20;

/// Largest sidecar file the commands read (a sidecar is a few hundred
/// bytes; 1 MiB is about 13 000 contacts).
const MAX_SIDECAR_BYTES: u64 = 1 << 20;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// The model files are broken (each problem names file, element, fix).
    #[error("{0}")]
    Model(#[from] ModelError),
    /// A file could not be read or written.
    #[error("error: {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Standard input could not be read.
    #[error("error: standard input: {0}")]
    Stdin(std::io::Error),
    /// A directory where a file is needed.
    #[error("error: {}: is a directory; give {what}", path.display())]
    Directory { path: PathBuf, what: &'static str },
    /// A device, pipe or socket where a model file is needed.
    #[error(
        "error: {}: not a regular file; give {what} (write a stream to a file first)",
        path.display()
    )]
    NotAFile { path: PathBuf, what: &'static str },
    /// A file over its size limit.
    #[error(
        "error: {name}: more than {}; {what} is never that large: give a smaller one",
        mib(*limit)
    )]
    TooLarge {
        name: String,
        limit: u64,
        what: &'static str,
    },
    /// Text that is not UTF-8.
    #[error("error: {0}: not UTF-8 text; give a JSON file")]
    NotUtf8(String),
    /// The state could not be evaluated.
    #[error("error: {input}: {source}")]
    Eval { input: String, source: EvalError },
    /// A benchmark could not run.
    #[error("error: {0}")]
    Bench(#[from] rbdgen::bench::BenchError),
    /// Something to print is not finite.
    #[error("error: {what}: '{path}' is not finite; nothing was printed")]
    NotFinite { what: &'static str, path: String },
    /// `gen --out` naming one of its own input files.
    #[error(
        "error: {}: that is an input of this command; --out would overwrite it: write the module elsewhere",
        path.display()
    )]
    OutIsInput { path: PathBuf },
    /// A model without coordinates, for `gen`.
    #[error(
        "error: {}: the model has no coordinates (every joint is fixed and the root is fixed): there is nothing to compile; give a revolute, continuous or prismatic joint, or a planar or floating root (--root)",
        path.display()
    )]
    NoCoordinates { path: PathBuf },
    /// A model with more contacts than `gen` compiles.
    #[error(
        "error: {}: the sidecar declares {got} contacts; at most {max} are compiled: declare fewer",
        path.display()
    )]
    TooManyContacts {
        path: PathBuf,
        got: usize,
        max: usize,
    },
    /// Generated code with a non-finite constant.
    #[error(
        "error: {}: the generated code has a non-finite constant (line {line}): a mass, length or inertia of the model is too large; reduce it",
        path.display()
    )]
    GeneratedNotFinite { path: PathBuf, line: usize },
    /// Output could not be serialized.
    #[error("error: {0}")]
    Json(#[from] serde_json::Error),
    /// Standard output failed (other than a closed pipe).
    #[error("error: standard output: {0}")]
    Stdout(std::io::Error),
    /// The optimizer's commands (`ddp`, `bench-ddp`), whose messages are
    /// already prefixed `error: `.
    #[error("{0}")]
    Ddp(String),
}

impl From<String> for CliError {
    fn from(message: String) -> CliError {
        CliError::Ddp(message)
    }
}

/// `limit` in MiB, for messages.
fn mib(limit: u64) -> String {
    format!("{} MiB", limit >> 20)
}

/// `--root` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum RootArg {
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
enum MimicArg {
    Reject,
    Independent,
}

impl From<MimicArg> for MimicPolicy {
    fn from(m: MimicArg) -> MimicPolicy {
        match m {
            MimicArg::Reject => MimicPolicy::Reject,
            MimicArg::Independent => MimicPolicy::Independent,
        }
    }
}

#[derive(Parser)]
#[command(
    name = "rbdgen",
    version,
    about = "Rigid-body dynamics derivatives compiler: inspect and evaluate robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct ModelArgs {
    /// The URDF file (its sidecar NAME.toml beside it is used if present).
    urdf: PathBuf,
    /// Root joint kind, overriding the sidecar's.
    #[arg(long, value_enum)]
    root: Option<RootArg>,
    /// Sidecar file to use instead of the one beside the URDF.
    #[arg(long)]
    sidecar: Option<PathBuf>,
    /// `<mimic>` joints: `reject` (default) or `independent` (load them as
    /// free coordinates, as Pinocchio does), overriding the sidecar.
    #[arg(long, value_enum)]
    mimic: Option<MimicArg>,
}

#[derive(Subcommand)]
enum Command {
    /// What a user checks first: bodies, coordinates, masses, contacts.
    Info {
        #[command(flatten)]
        model: ModelArgs,
    },
    /// Evaluates RNEA, the mass matrix, contact Jacobian/drift, mRNEAc, the
    /// forward contact dynamics and the impact map at a state, with their
    /// first and (contracted) second derivatives; prints one JSON object.
    Eval {
        /// The URDF file (its sidecar NAME.toml beside it is used if present).
        #[arg(required_unless_present = "robot", conflicts_with = "robot")]
        urdf: Option<PathBuf>,
        /// Root joint kind, overriding the sidecar's.
        #[arg(long, value_enum, conflicts_with = "robot")]
        root: Option<RootArg>,
        /// Sidecar file to use instead of the one beside the URDF.
        #[arg(long, conflicts_with = "robot")]
        sidecar: Option<PathBuf>,
        /// `<mimic>` joints: `reject` (default) or `independent`.
        #[arg(long, value_enum, conflicts_with = "robot")]
        mimic: Option<MimicArg>,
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
            value_parser = clap::builder::PossibleValuesParser::new(rbdgen::bench::FUNCTIONS)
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
    /// Optimizes the planar quadruped's bound (the seed paper's Fig. 3
    /// problem) with hybrid DDP: prints the iteration table, writes the
    /// trajectory (JSON, CSV) and figures (SVG) into --out.
    Ddp {
        /// The problem: planar (the planar quadruped's bound, the seed
        /// paper's Fig. 3), cheetah (the Mini Cheetah's 3D bound) or
        /// cheetah-crocoddyl (Crocoddyl's bounding phases on the Mini
        /// Cheetah).
        #[arg(long, default_value = "planar", value_parser = rbdgen::ddp_cli::parse_problem)]
        problem: rbdgen::ddp_cli::ProblemKind,
        /// Second-order dynamics information: mrneac (the paper), tensor
        /// (the baseline) or none (iLQR).
        #[arg(long, default_value = "mrneac", value_parser = rbdgen::ddp_cli::parse_mode)]
        mode: rbdgen_runtime::SecondOrder,
        /// Iterations per augmented-Lagrangian inner solve.
        #[arg(long, default_value_t = 200)]
        max_iterations: usize,
        /// Output directory (default: results/planar_bounding,
        /// results/cheetah_bounding or results/cheetah_crocoddyl).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No per-iteration table.
        #[arg(long)]
        quiet: bool,
    },
    /// The seed paper's Fig. 3 protocol: a nominal bound, then K noisy
    /// initial trajectories, a fixed number of iterations each, per mode.
    BenchDdp {
        /// planar: the Fig. 3 noise protocol; cheetah-crocoddyl or cheetah:
        /// the Mini Cheetah's cold solve and one iteration's parts per mode.
        #[arg(long, default_value = "planar", value_parser = rbdgen::ddp_cli::parse_problem)]
        problem: rbdgen::ddp_cli::ProblemKind,
        /// A Crocoddyl anchor's results (`bench_bounding.py --json`) to
        /// compare with (Mini Cheetah problems).
        #[arg(long)]
        anchor: Option<PathBuf>,
        /// Repetitions of each timed part (Mini Cheetah problems).
        #[arg(long, default_value_t = 30)]
        reps: usize,
        /// Noise realizations K.
        #[arg(long, default_value_t = 50)]
        runs: usize,
        /// Iterations per run.
        #[arg(long, default_value_t = 50)]
        iterations: usize,
        /// Seed of the first realization.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Wiener-noise scale on the controls (N m per sqrt(s)).
        #[arg(long, default_value_t = 10.0)]
        u_noise: f64,
        /// Wiener-noise scale on the states (per sqrt(s)).
        #[arg(long, default_value_t = 0.05)]
        x_noise: f64,
        /// Modes (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "mrneac,tensor,none", value_parser = rbdgen::ddp_cli::parse_mode)]
        modes: Vec<rbdgen_runtime::SecondOrder>,
        /// Output directory (default: results/bench_ddp, or
        /// results/bench_cheetah for the Mini Cheetah problems).
        #[arg(long)]
        out: Option<PathBuf>,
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

/// Refuses a model file that is a directory, not a regular file, or over
/// `limit` bytes, before the loader reads it (a missing file is left
/// to the loader, which names it).
fn check_model_file(path: &Path, what: &'static str, limit: u64) -> Result<(), CliError> {
    let Ok(meta) = std::fs::metadata(path) else {
        return Ok(());
    };
    let path = path.to_path_buf();
    if meta.is_dir() {
        Err(CliError::Directory { path, what })
    } else if !meta.is_file() {
        Err(CliError::NotAFile { path, what })
    } else if meta.len() > limit {
        Err(CliError::TooLarge {
            name: path.display().to_string(),
            limit,
            what,
        })
    } else {
        Ok(())
    }
}

fn load(args: &ModelArgs) -> Result<Model, CliError> {
    check_model_file(&args.urdf, "a URDF file", MAX_MODEL_BYTES)?;
    let sidecar = match &args.sidecar {
        Some(f) => {
            check_model_file(f, "a sidecar (TOML) file", MAX_SIDECAR_BYTES)?;
            SidecarSource::File(f.clone())
        }
        None => {
            let beside = rbdgen_codegen::sidecar_path(&args.urdf);
            if beside.is_file() {
                check_model_file(&beside, "a sidecar (TOML) file", MAX_SIDECAR_BYTES)?;
            }
            SidecarSource::Beside
        }
    };
    let opts = LoadOptions {
        sidecar,
        root: args.root.map(Into::into),
        mimic: args.mimic.map(Into::into),
    };
    Ok(load_with(&args.urdf, &opts)?)
}

/// Reads the state: a file or `-` (standard input), at most
/// [`MAX_STATE_BYTES`], UTF-8.
fn read_input(input: &str) -> Result<String, CliError> {
    let too_large = |name: String| CliError::TooLarge {
        name,
        limit: MAX_STATE_BYTES,
        what: "a state",
    };
    let (bytes, name) = if input == "-" {
        let mut buf = Vec::new();
        std::io::stdin()
            .lock()
            .take(MAX_STATE_BYTES + 1)
            .read_to_end(&mut buf)
            .map_err(CliError::Stdin)?;
        (buf, "standard input".to_string())
    } else {
        let path = Path::new(input);
        let io = |source| CliError::Io {
            path: path.to_path_buf(),
            source,
        };
        let meta = std::fs::metadata(path).map_err(io)?;
        if meta.is_dir() {
            return Err(CliError::Directory {
                path: path.to_path_buf(),
                what: "a state file (JSON), or - for standard input",
            });
        }
        if meta.len() > MAX_STATE_BYTES {
            return Err(too_large(input.to_string()));
        }
        // devices and pipes report no length: read at most the limit
        let mut buf = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_STATE_BYTES + 1).read_to_end(&mut buf))
            .map_err(io)?;
        (buf, input.to_string())
    };
    if bytes.len() as u64 > MAX_STATE_BYTES {
        return Err(too_large(name));
    }
    String::from_utf8(bytes).map_err(|_| CliError::NotUtf8(name))
}

/// Serializes `value` as JSON after checking that every number in it is
/// finite (serde_json would print a non-finite one as `null`); `value` must
/// serialize no `null` of its own.
fn checked_json(
    what: &'static str,
    value: &impl serde::Serialize,
    pretty: bool,
) -> Result<String, CliError> {
    let v = serde_json::to_value(value)?;
    if let Some(path) = rbdgen::finite::non_finite_path(&v) {
        return Err(CliError::NotFinite { what, path });
    }
    // printed from `value` itself, keeping its field order
    let mut text = if pretty {
        serde_json::to_string_pretty(value)?
    } else {
        serde_json::to_string(value)?
    };
    text.push('\n');
    Ok(text)
}

/// Writes to standard output; a closed pipe (`| head`) is not an error.
fn emit(s: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(s.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Stdout(e)),
        _ => Ok(()),
    }
}

/// Writes to standard error; a closed one is not an error.
fn note(s: &str) {
    let _ = std::io::stderr().lock().write_all(s.as_bytes());
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Info { model } => {
            let text = rbdgen::info::info(&load(&model)?).map_err(|e| CliError::NotFinite {
                what: "info",
                path: e.0,
            })?;
            emit(&text)?;
        }
        Command::Eval {
            urdf,
            root,
            sidecar,
            mimic,
            robot,
            input,
            pretty,
        } => {
            let text = read_input(&input)?;
            let eval_err = |source| CliError::Eval {
                input: input.clone(),
                source,
            };
            let state = parse_state(&text).map_err(eval_err)?;
            let out = match (&robot, urdf) {
                (Some(name), _) => evaluate_generated(name, &state),
                (None, Some(urdf)) => {
                    let m = load(&ModelArgs {
                        urdf,
                        root,
                        sidecar,
                        mimic,
                    })?;
                    evaluate(&m, &state)
                }
                (None, None) => unreachable!("clap requires a URDF or --robot"),
            }
            .map_err(eval_err)?;
            emit(&checked_json("eval", &out, pretty)?)?;
        }
        Command::Gen { model, out } => {
            let m = load(&model)?;
            if m.nv() == 0 {
                return Err(CliError::NoCoordinates { path: model.urdf });
            }
            let max = rbdgen::eval::MAX_CONTACTS;
            if m.contacts.len() > max {
                return Err(CliError::TooManyContacts {
                    path: model.urdf,
                    got: m.contacts.len(),
                    max,
                });
            }
            let g = rbdgen_codegen::emit::generate(&m);
            if let Some(line) = rbdgen::finite::non_finite_literal(&g.source) {
                return Err(CliError::GeneratedNotFinite {
                    path: model.urdf,
                    line,
                });
            }
            let mut summary = format!(
                "{}: {} bytes of Rust\n",
                model.urdf.display(),
                g.source.len()
            );
            for ((f, c), (_, stmts)) in g.counts.iter().zip(&g.statements) {
                summary.push_str(&format!("  {:<18} {c}, {stmts} statements\n", f.name()));
            }
            match out {
                Some(path) => {
                    let same = |a: &Path| matches!((a.canonicalize(), path.canonicalize()), (Ok(x), Ok(y)) if x == y);
                    let sidecar = model
                        .sidecar
                        .clone()
                        .unwrap_or_else(|| rbdgen_codegen::sidecar_path(&model.urdf));
                    if same(&model.urdf) || same(&sidecar) {
                        return Err(CliError::OutIsInput { path });
                    }
                    std::fs::write(&path, &g.source).map_err(|source| CliError::Io {
                        path: path.clone(),
                        source,
                    })?;
                    emit(&format!("{summary}wrote {}\n", path.display()))?;
                }
                None => {
                    note(&summary);
                    emit(&g.source)?;
                }
            }
        }
        Command::Bench {
            robot,
            json,
            function,
            samples,
            sample_ms,
        } => {
            let funcs: Vec<&str> = if function.is_empty() {
                rbdgen::bench::FUNCTIONS.to_vec()
            } else {
                function.iter().map(String::as_str).collect()
            };
            let report = rbdgen::bench::bench(
                &robot,
                &funcs,
                samples as usize,
                std::time::Duration::from_millis(sample_ms),
            )?;
            if json {
                emit(&checked_json("bench", &report, false)?)?;
            } else {
                // the table prints the same numbers (and their ratios)
                checked_json("bench", &report, false)?;
                emit(&rbdgen::bench::table(&report))?;
            }
        }
        Command::Ddp {
            problem,
            mode,
            max_iterations,
            out,
            quiet,
        } => {
            use rbdgen::ddp_cli::ProblemKind;
            let out = out.unwrap_or_else(|| {
                PathBuf::from(match problem {
                    ProblemKind::Planar => "results/planar_bounding",
                    ProblemKind::Cheetah => "results/cheetah_bounding",
                    ProblemKind::CheetahCrocoddyl => "results/cheetah_crocoddyl",
                })
            });
            rbdgen::ddp_cli::run(problem, mode, max_iterations, &out, quiet)
                .map_err(|e| format!("error: {e}"))?;
        }
        Command::BenchDdp {
            problem,
            anchor,
            reps,
            runs,
            iterations,
            seed,
            u_noise,
            x_noise,
            modes,
            out,
        } => {
            use rbdgen::ddp_cli::ProblemKind;
            if problem == ProblemKind::Planar {
                let out = out.unwrap_or_else(|| PathBuf::from("results/bench_ddp"));
                rbdgen::ddp_cli::bench_planar(
                    runs, iterations, seed, u_noise, x_noise, &modes, &out,
                )
                .map_err(|e| format!("error: {e}"))?;
            } else {
                let out = out.unwrap_or_else(|| PathBuf::from("results/bench_cheetah"));
                rbdgen::ddp_cli::bench_cheetah(problem, reps, &modes, anchor.as_deref(), &out)
                    .map_err(|e| format!("error: {e}"))?;
            }
        }
        Command::Pendubot { n, out_dir } => {
            let n = n as usize;
            let io = |path: &Path| {
                let path = path.to_path_buf();
                move |source| CliError::Io { path, source }
            };
            std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
            // every file is written before anything is printed
            let mut report = String::new();
            for (ext, text) in [
                ("urdf", rbdgen_codegen::models::pendubot_urdf(n)),
                ("toml", rbdgen_codegen::models::pendubot_sidecar(n)),
            ] {
                let path = out_dir.join(format!("pendubot_{n}.{ext}"));
                std::fs::write(&path, text).map_err(io(&path))?;
                report.push_str(&format!("wrote {}\n", path.display()));
            }
            emit(&report)?;
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            note(&format!("{e}\n"));
            ExitCode::FAILURE
        }
    }
}
