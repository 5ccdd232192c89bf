//! The `rbdgen` command line: inspect and evaluate robots.
//!
//! Input bounds: a state file is at most [`MAX_STATE_BYTES`], a URDF at
//! most [`MAX_MODEL_BYTES`], a sidecar at most [`MAX_SIDECAR_BYTES`]
//! (checked before reading); model files must be regular files; `gen`
//! compiles at most [`rbdgen::eval::MAX_CONTACTS`] contacts. Output: every number printed is finite, or the
//! command fails naming it. A closed standard output ends a command
//! quietly, after every file it writes has been written.

mod args;

use args::{Cli, Command, ModelArgs};
use clap::Parser;
use rbdgen::ddp_cli::{GaitChoice, ModeChoice, ScheduleChoice, ShootingChoice};
use rbdgen::eval::{EvalError, evaluate, evaluate_generated, parse_state};
use rbdgen_codegen::{LoadOptions, Model, ModelError, SidecarSource, load_with};
use rbdgen_ddp::SecondOrder;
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
    /// A `--functions` selection that holds part of a trait (clap checks it
    /// first; kept typed all the same).
    #[error("error: --functions: {0}")]
    Functions(#[from] rbdgen_codegen::SelectionError),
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
    /// The optimizer's commands (`ddp`, `bench-ddp`).
    #[error("error: {0}")]
    Ddp(#[from] rbdgen::ddp_cli::DdpCliError),
    /// `ddp --robot --gait`.
    #[error("error: {0}")]
    Gait(#[from] rbdgen::ddp_gait::GaitCliError),
}

/// `limit` in MiB, for messages.
fn mib(limit: u64) -> String {
    format!("{} MiB", limit >> 20)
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
        Command::Info { model, json } => {
            let model = load(&model)?;
            let not_finite = |e: rbdgen::finite::NotFinite| CliError::NotFinite {
                what: "info",
                path: e.0,
            };
            let text = if json {
                let doc = rbdgen::info_json::info_json(&model).map_err(not_finite)?;
                let mut text = serde_json::to_string_pretty(&doc)?;
                text.push('\n');
                text
            } else {
                rbdgen::info::info(&model).map_err(not_finite)?
            };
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
            note(&rbdgen::eval::notes(&out));
        }
        Command::Gen {
            model,
            out,
            functions,
            lanes,
        } => {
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
            let g = rbdgen_codegen::emit::generate_opts(&m, &functions, lanes.into())?;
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
            for (((f, c), (_, stmts)), (_, e)) in g.counts.iter().zip(&g.statements).zip(&g.emitted)
            {
                summary.push_str(&format!(
                    "  {:<18} {c}, {stmts} statements ({} folded, {} shared while tracing); {e}\n",
                    f.name(),
                    c.folded,
                    c.shared
                ));
            }
            let total: usize = g.counts.iter().map(|(_, c)| c.total()).sum();
            summary.push_str(&format!(
                "  {:<18} {total} ops in {} functions\n",
                "total",
                g.counts.len()
            ));
            if !functions.is_all() {
                summary.push_str(&format!("  not emitted: {}\n", functions.missing()));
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
            robot,
            gait,
            mode,
            max_iterations,
            out,
            quiet,
            shooting,
            schedule,
            export_pinocchio,
        } => {
            if let (Some(robot), Some(gait)) = (robot.as_deref(), gait.as_deref()) {
                let run = rbdgen::ddp_gait::GaitRun {
                    robot,
                    gait,
                    mode: mode.map(Into::into),
                    max_iterations,
                    shooting,
                    schedule,
                    out,
                    quiet,
                    export: export_pinocchio.as_deref(),
                };
                return Ok(rbdgen::ddp_gait::run(&run)?);
            }
            let (mode, max_iterations) = (
                mode.unwrap_or(ModeChoice::Mrneac),
                max_iterations.unwrap_or(200),
            );
            let shooting = shooting.unwrap_or(ShootingChoice::Single);
            let schedule = schedule.unwrap_or(ScheduleChoice::Tassa);
            let out = out.unwrap_or_else(|| problem.default_out());
            let variant = rbdgen::ddp_cli::Variant { shooting, schedule };
            let export = export_pinocchio.as_deref();
            rbdgen::ddp_cli::run_with_export(
                problem,
                mode.into(),
                max_iterations,
                &out,
                quiet,
                variant,
                export,
            )?;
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
            shooting,
            schedule,
            noise_sigmas,
        } => {
            let modes: Vec<SecondOrder> = modes.into_iter().map(Into::into).collect();
            if problem.is_anymal() && !noise_sigmas.is_empty() {
                let out = out.unwrap_or_else(|| PathBuf::from("results/bench_cheetah"));
                let spec = rbdgen::ddp_noise::NoiseSpec {
                    gait: problem,
                    sigmas: &noise_sigmas,
                    runs,
                    iterations,
                    seed,
                    modes: &modes,
                };
                rbdgen::ddp_noise::anymal_noise(&spec, &out)?;
            } else if problem == GaitChoice::Planar {
                let out = out.unwrap_or_else(|| PathBuf::from("results/bench_ddp"));
                let b = rbdgen::ddp_bench::PlanarBench {
                    runs,
                    iterations,
                    seed,
                    u_noise,
                    x_noise,
                    modes,
                    variant: rbdgen::ddp_cli::Variant { shooting, schedule },
                };
                rbdgen::ddp_bench::bench_planar(&b, &out)?;
            } else {
                let out = out.unwrap_or_else(|| PathBuf::from("results/bench_cheetah"));
                rbdgen::ddp_bench::bench_cheetah(problem, reps, &modes, anchor.as_deref(), &out)?;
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
                ("urdf", rbdgen_codegen::pendubot::pendubot_urdf(n)),
                ("toml", rbdgen_codegen::pendubot::pendubot_sidecar(n)),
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
