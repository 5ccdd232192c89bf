//! The leaf of the non-`ddp` commands: [`CliError`] (every failure of the
//! binary, each naming the file or option and the fix), the input bounds,
//! model loading, state reading, checked JSON and standard output.

use crate::args::ModelArgs;
use rbdgen_codegen::{LoadOptions, Model, ModelError, SidecarSource, load_with};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Largest state file (or standard input) `eval` reads.
pub const MAX_STATE_BYTES: u64 = 4 << 20;

/// Largest URDF file the commands read.
pub const MAX_MODEL_BYTES: u64 = 64 << 20;

/// Largest sidecar file the commands read (a sidecar is a few hundred
/// bytes; 1 MiB is about 13 000 contacts).
pub const MAX_SIDECAR_BYTES: u64 = 1 << 20;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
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
    /// No shipped robot has that name.
    #[error(
        "error: --robot {name}: no such robot; the shipped robots are {known}; use one of them, or give a URDF"
    )]
    UnknownRobot { name: String, known: String },
    /// The state could not be evaluated.
    #[error("error: {input}: {source}")]
    Eval {
        input: String,
        source: crate::eval::EvalError,
    },
    /// A benchmark could not run.
    #[error("error: {0}")]
    Bench(#[from] crate::bench::BenchError),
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
    Ddp(#[from] crate::ddp::io::DdpCliError),
    /// `ddp --robot --gait`.
    #[error("error: {0}")]
    Gait(#[from] crate::ddp::gait::GaitCliError),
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

/// Loads the model of `args`: the files checked first (kind, size), the
/// sidecar given or beside the URDF.
pub fn load(args: &ModelArgs) -> Result<Model, CliError> {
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
pub fn read_input(input: &str) -> Result<String, CliError> {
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
pub fn checked_json(
    what: &'static str,
    value: &impl serde::Serialize,
    pretty: bool,
) -> Result<String, CliError> {
    let v = serde_json::to_value(value)?;
    if let Some(path) = crate::finite::non_finite_path(&v) {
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
pub fn emit(s: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(s.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Stdout(e)),
        _ => Ok(()),
    }
}

/// Writes to standard error; a closed one is not an error.
pub fn note(s: &str) {
    let _ = std::io::stderr().lock().write_all(s.as_bytes());
}
