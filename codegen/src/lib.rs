//! rbdgen's generator crate: URDF (+ sidecar) → kinematic model → generic
//! dynamics algorithms over a [`Scalar`], and the generic backend
//! ([`GenericRobot`]) that runs them on a model loaded at run time.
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

pub mod ad;
pub mod algo;
mod builder;
pub mod emit;
mod error;
pub mod functions;
mod generic;
pub mod ir;
pub mod model;
pub mod models;
pub mod program;
pub mod scalar;
mod sidecar;
pub mod spatial;
mod urdf;

pub use builder::{BuildError, Builder, BuiltRobot, module_name};
pub use error::{ModelError, Problem, ProblemKind};
pub use generic::{ContactError, GenericRobot};
pub use model::Model;
pub use scalar::Scalar;
pub use sidecar::{MimicPolicy, Sidecar, parse_sidecar, read_sidecar, sidecar_path};
pub use urdf::{LoadOptions, SidecarSource, load, load_str, load_with};
