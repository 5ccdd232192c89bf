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

pub mod algo;
mod error;
mod generic;
pub mod model;
pub mod models;
pub mod scalar;
mod sidecar;
pub mod spatial;
mod urdf;

pub use error::{ModelError, Problem, ProblemKind};
pub use generic::{ContactError, GenericRobot};
pub use model::Model;
pub use scalar::Scalar;
pub use sidecar::{MimicPolicy, Sidecar, parse_sidecar, read_sidecar, sidecar_path};
pub use urdf::{LoadOptions, SidecarSource, load, load_str, load_with};
