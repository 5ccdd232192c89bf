//! [`Builder`]: generate robots from a crate's `build.rs` (prost-build style).
//!
//! ```no_run
//! // in build.rs's main:
//! if let Err(e) = rbdgen_codegen::Builder::new().models_dir("models").compile() {
//!     eprintln!("{e}");
//!     std::process::exit(1);
//! }
//! ```
//! and in the crate: `rbdgen_runtime::include_robot!(my_robot);` (the URDF's
//! file stem), which defines `pub mod my_robot`.
//!
//! By default every function is compiled and the robot implements every
//! runtime trait. [`Builder::functions`] compiles fewer: the primal
//! functions behind `Robot` always, plus the ones named, so an embedder who
//! needs only the RNEA derivatives does not compile the Hessians:
//!
//! ```no_run
//! use rbdgen_codegen::{Builder, Function};
//! // the robot implements Robot and RneaDerivatives, nothing else
//! Builder::new()
//!     .models_dir("models")
//!     .functions([Function::RneaDerivatives])
//!     .compile()
//!     .expect("valid models and selection");
//! // the same by name (e.g. from a config file or the CLI):
//! let set: rbdgen_codegen::FunctionSet = "rnea,rnea_derivatives".parse().expect("known names");
//! Builder::new().models_dir("models").function_set(set);
//! ```
//!
//! A selection that holds part of a trait (`mrneac_grad` without
//! `mrneac_hess`, or a residual function without `Derivatives` and
//! `TaskSpace`) fails [`Builder::compile`] with [`BuildError::Functions`]
//! naming the missing functions; [`FunctionSet::complete`] adds them.

use crate::compile::functions::Function;
use crate::compile::lane_program::LaneWidth;
use crate::emit::{self, FunctionSet, Generated, SelectionError};
use crate::model::error::ModelError;
use crate::urdf::{LoadOptions, load_with};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A robot the builder wrote.
#[derive(Clone, Debug)]
pub struct BuiltRobot {
    /// Module name (sanitized file stem).
    pub name: String,
    /// The URDF it came from.
    pub urdf: PathBuf,
    /// The generated file.
    pub path: PathBuf,
    /// Generated module and its operation counts.
    pub generated: Generated,
}

/// Why a build failed: every model that could not be generated, and any I/O
/// error writing the output.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// Some models are invalid (each error names file, element and fix).
    #[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
    Models(Vec<ModelError>),
    /// The models directory could not be read.
    #[error("cannot read models directory {}: {source}; create it or pass the right path to Builder::models_dir", .dir.display())]
    ModelsDir {
        /// The directory.
        dir: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The output could not be written.
    #[error("cannot write {}: {source}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Two URDFs give the same module name.
    #[error("{} and {} both give the robot module `{name}`; rename one of the files", .first.display(), .second.display())]
    DuplicateModule {
        /// The module name.
        name: String,
        /// The first URDF.
        first: PathBuf,
        /// The second URDF.
        second: PathBuf,
    },
    /// The function selection holds part of a trait (the message names the
    /// missing functions and the fix).
    #[error(
        "Builder::functions: {0} (or pass FunctionSet::complete of the selection to Builder::function_set)"
    )]
    Functions(#[from] SelectionError),
    /// No output directory: not run from a build script and none given.
    #[error(
        "no output directory: OUT_DIR is not set (not in a build script?); call Builder::out_dir"
    )]
    NoOutDir,
    /// `RBDGEN_LANES` holds something other than `off`, `4`, `8` or `auto`.
    #[error("RBDGEN_LANES is {0:?}; set it to off, 4, 8 or auto (or unset it)")]
    LanesEnv(String),
}

/// Generates robot modules from URDFs (+ sidecars) into `OUT_DIR/rbdgen/`.
#[derive(Clone, Debug)]
pub struct Builder {
    urdfs: Vec<PathBuf>,
    dirs: Vec<PathBuf>,
    out_dir: Option<PathBuf>,
    rerun: bool,
    options: LoadOptions,
    functions: FunctionSet,
    lanes: LaneWidth,
}

impl Default for Builder {
    fn default() -> Self {
        Self::new()
    }
}

impl Builder {
    /// A builder with no models, writing to `$OUT_DIR/rbdgen`, printing
    /// `cargo:rerun-if-changed` for every input that exists (see
    /// [`Builder::rerun_paths`]).
    pub fn new() -> Self {
        Builder {
            urdfs: Vec::new(),
            dirs: Vec::new(),
            out_dir: None,
            rerun: true,
            options: LoadOptions::default(),
            functions: FunctionSet::all(),
            lanes: LaneWidth::Auto,
        }
    }

    /// Adds one URDF (its sidecar `NAME.toml` beside it is used if present).
    pub fn model(mut self, urdf: impl AsRef<Path>) -> Self {
        self.urdfs.push(urdf.as_ref().to_path_buf());
        self
    }

    /// Adds every `*.urdf` in `dir`.
    pub fn models_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.dirs.push(dir.as_ref().to_path_buf());
        self
    }

    /// Writes to `dir` instead of `$OUT_DIR/rbdgen`.
    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// Whether to print `cargo:rerun-if-changed` lines (default: yes).
    pub fn emit_rerun_if_changed(mut self, yes: bool) -> Self {
        self.rerun = yes;
        self
    }

    /// Load options (root override, mimic policy) applied to every model.
    pub fn load_options(mut self, options: LoadOptions) -> Self {
        self.options = options;
        self
    }

    /// Compiles only the primal functions behind `Robot` (always) and
    /// `functions`, for every model: each generated robot implements exactly
    /// the runtime traits whose functions are all selected (see the module
    /// docs; [`Builder::compile`] refuses part of a trait). Default: every
    /// function.
    pub fn functions(self, functions: impl IntoIterator<Item = Function>) -> Self {
        self.function_set(FunctionSet::new(functions))
    }

    /// Compiles the functions of `set` (e.g. parsed from names:
    /// `"rnea,rnea_derivatives".parse()`); see [`Builder::functions`].
    pub fn function_set(mut self, set: FunctionSet) -> Self {
        self.functions = set;
        self
    }

    /// How the derivative code is vectorized across tangent lanes (default
    /// [`LaneWidth::Auto`]: eight lanes where the target has AVX-512F, four
    /// elsewhere; [`LaneWidth::Off`] for scalar code). With `Auto`, the
    /// environment variable `RBDGEN_LANES` (`off`, `4`, `8`, `auto`)
    /// decides instead, so one build can be compared with another without
    /// editing build scripts.
    pub fn lanes(mut self, lanes: LaneWidth) -> Self {
        self.lanes = lanes;
        self
    }

    /// The width to emit: the one set, or with `Auto` the environment's.
    fn lane_width(&self) -> Result<LaneWidth, BuildError> {
        if self.lanes != LaneWidth::Auto {
            return Ok(self.lanes);
        }
        match std::env::var("RBDGEN_LANES") {
            Err(_) => Ok(LaneWidth::Auto),
            Ok(v) => match v.trim() {
                "off" => Ok(LaneWidth::Off),
                "4" => Ok(LaneWidth::Four),
                "8" => Ok(LaneWidth::Eight),
                "auto" | "" => Ok(LaneWidth::Auto),
                _ => Err(BuildError::LanesEnv(v)),
            },
        }
    }

    /// The URDFs this builder would compile, sorted.
    pub fn urdfs(&self) -> Result<Vec<PathBuf>, BuildError> {
        let mut all = self.urdfs.clone();
        for dir in &self.dirs {
            let rd = std::fs::read_dir(dir).map_err(|source| BuildError::ModelsDir {
                dir: dir.clone(),
                source,
            })?;
            let mut found: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "urdf"))
                .collect();
            found.sort();
            all.extend(found);
        }
        Ok(all)
    }

    /// The paths [`Builder::compile`] prints `cargo:rerun-if-changed` for:
    /// every models directory (so cargo notices a URDF or sidecar added
    /// later), every URDF, and every sidecar that exists. An absent path is
    /// never printed: cargo would treat it as changed on every build.
    pub fn rerun_paths(&self) -> Result<Vec<PathBuf>, BuildError> {
        Ok(self.rerun_paths_of(&self.urdfs()?))
    }

    fn rerun_paths_of(&self, urdfs: &[PathBuf]) -> Vec<PathBuf> {
        let mut paths = self.dirs.clone();
        for urdf in urdfs {
            paths.push(urdf.clone());
            let sidecar = crate::sidecar_path(urdf);
            if sidecar.is_file() {
                paths.push(sidecar);
            }
        }
        paths
    }

    /// Loads, validates and generates every model. All invalid models are
    /// reported together; nothing is written for them. A function selection
    /// that holds part of a trait fails first, before any model is read.
    pub fn compile(self) -> Result<Vec<BuiltRobot>, BuildError> {
        self.functions.check()?;
        let lanes = self.lane_width()?;
        let out = match &self.out_dir {
            Some(d) => d.clone(),
            None => PathBuf::from(std::env::var_os("OUT_DIR").ok_or(BuildError::NoOutDir)?)
                .join("rbdgen"),
        };
        std::fs::create_dir_all(&out).map_err(|source| BuildError::Write {
            path: out.clone(),
            source,
        })?;
        let mut errors = Vec::new();
        let mut built = Vec::new();
        let urdfs = self.urdfs()?;
        if self.rerun {
            println!("cargo:rerun-if-env-changed=RBDGEN_LANES");
            for path in self.rerun_paths_of(&urdfs) {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
        let mut modules: HashMap<String, PathBuf> = HashMap::new();
        for urdf in urdfs {
            let name = module_name(&urdf);
            if let Some(first) = modules.insert(name.clone(), urdf.clone()) {
                return Err(BuildError::DuplicateModule {
                    name,
                    first,
                    second: urdf,
                });
            }
            let model = match load_with(&urdf, &self.options) {
                Ok(m) => m,
                Err(e) => {
                    errors.push(e);
                    continue;
                }
            };
            if self.rerun {
                // accepted with a warning (sidecar inertia / massless options)
                for w in &model.warnings {
                    println!("cargo:warning={w}");
                }
            }
            let generated = emit::generate_opts(&model, &self.functions, lanes)?;
            let path = out.join(format!("{name}.rs"));
            write_if_changed(&path, &generated.source)?;
            built.push(BuiltRobot {
                name,
                urdf,
                path,
                generated,
            });
        }
        if errors.is_empty() {
            Ok(built)
        } else {
            Err(BuildError::Models(errors))
        }
    }
}

/// The module name of a URDF: its file stem, sanitized into a lowercase
/// identifier that is never a keyword (`type.urdf` → `type_`, `my robot.urdf`
/// → `my_robot`); see [`emit::module_ident`].
pub fn module_name(urdf: &Path) -> String {
    let stem = urdf
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    emit::module_ident(&stem)
}

/// Writes only when the content differs, so an unchanged model does not
/// make cargo recompile the crate that includes it.
fn write_if_changed(path: &Path, text: &str) -> Result<(), BuildError> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(());
    }
    std::fs::write(path, text).map_err(|source| BuildError::Write {
        path: path.to_path_buf(),
        source,
    })
}
