//! rbdgen's generator crate: URDF (+ sidecar) → kinematic model → generic
//! dynamics algorithms over a [`Scalar`] → traced IR → AD → emitted Rust, and
//! the generic backend ([`GenericRobot`]) that runs the same algorithms on a
//! model loaded at run time.
//!
//! The crate is grouped by stage, one folder each:
//! [`model`] (the `Model`, typed diagnostics, the sidecar), [`urdf`] (XML
//! pre-check, validation, tree build), [`dynamics`] (scalar, spatial algebra,
//! algorithms, generic backend, pendubot generator), [`compile`] (IR, AD,
//! functions, programs), [`emit`] (the robot module: API, bodies, names) and
//! [`Builder`] for build scripts.
//!
//! # Architecture Invariant
//! Only [`urdf`] sees urdf-rs and roxmltree types; every later stage sees a
//! validated [`Model`] alone. The library never panics on user input: files
//! and sidecars are checked with typed errors ([`ModelError`], each
//! [`Diagnostic`] naming file, element with line, and fix). Emitted code
//! never allocates after `new()`, and a name from a URDF or sidecar reaches
//! emitted code only as an escaped string literal, an escaped doc string or a
//! sanitized identifier.
//!
//! # API Boundary
//! [`load`]/[`load_with`]/[`load_str`] → [`Model`]; [`GenericRobot`] (the
//! runtime's `Robot`/`Derivatives` traits over a loaded model);
//! [`emit::generate`] / [`emit::generate_with`] → [`emit::Generated`];
//! [`Builder`] (and [`module_name`]; [`Builder::functions`] with
//! [`Function`] / [`FunctionSet`] to compile a subset) for `build.rs`. The stage modules are public for tests
//! and tools; the crate is a build-dependency of robot crates, never linked
//! into them.
//!
//! # Golden module
//! `tests/golden/pendubot_4.rs.golden` is the exact module [`Builder`]
//! emits for `models/pendubot_4.urdf` with four lanes
//! ([`LaneWidth::Four`]; FMA is chosen when the module is compiled, not in
//! its text), compared byte for byte by `tests/golden.rs`. A change to the
//! emitted text fails it, naming the first differing lines; re-bless with
//! `RBDGEN_BLESS=1 cargo test -p rbdgen-codegen --test golden` and commit
//! the golden file with the change, so review sees the emitted diff.
//!
//! ```no_run
//! use rbdgen_codegen::{GenericRobot, load};
//! use rbdgen_runtime::Robot;
//! let model = load("models/planar_quadruped.urdf").expect("valid model");
//! let mut robot = GenericRobot::new(model);
//! let n = robot.nv();
//! let mut tau = vec![0.0; n];
//! robot.rnea(&vec![0.0; n], &vec![0.0; n], &vec![0.0; n], &mut tau);
//! ```

mod builder;
pub mod compile;
pub mod dynamics;
pub mod emit;
pub mod model;
pub mod urdf;

pub use builder::{BuildError, Builder, BuiltRobot, module_name};
pub use compile::functions::Function;
pub use compile::lane_program::LaneWidth;
pub use compile::{ad, functions, ir, lane_program, lanes, program};
pub use dynamics::generic::{ContactError, GenericRobot};
pub use dynamics::{algo, pendubot, scalar, spatial};
pub use emit::{FunctionSet, RuntimeTrait, SelectionError};
pub use model::Model;
pub use model::error::{Diagnostic, DiagnosticKind, ModelError, Warning};
pub use model::perturb::PerturbError;
pub use model::sidecar::{
    Armature, InertiaPolicy, MimicPolicy, Sidecar, parse_sidecar, read_sidecar, sidecar_path,
};
pub use scalar::Scalar;
pub use urdf::{LoadOptions, SidecarSource, load, load_str, load_with};
