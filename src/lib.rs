//! rbdgen: a compiler for rigid-body dynamics derivatives, and its CLI.
//!
//! * [`eval`]: every dynamics quantity at one state, as `rbdgen eval` prints it.
//! * [`robots`]: the models shipped in `models/`, each compiled by build.rs
//!   into a module (`robots::mini_cheetah`, ...) implementing the runtime's
//!   `Robot` and `Derivatives` traits with generated straight-line code.

pub mod eval;

include!(concat!(env!("OUT_DIR"), "/dispatch.rs"));

/// The models shipped in `models/` (URDF + sidecar), validated by build.rs.
pub mod robots {
    /// A model compiled into the crate.
    #[derive(Clone, Copy, Debug)]
    pub struct ShippedModel {
        /// File stem in `models/`.
        pub name: &'static str,
        /// The URDF text.
        pub urdf: &'static str,
        /// The sidecar text, if any.
        pub sidecar: Option<&'static str>,
    }

    include!(concat!(env!("OUT_DIR"), "/models.rs"));
    include!(concat!(env!("OUT_DIR"), "/robots.rs"));

    /// The shipped model named `name`.
    pub fn find(name: &str) -> Option<&'static ShippedModel> {
        MODELS.iter().find(|m| m.name == name)
    }
}
