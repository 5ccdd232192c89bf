//! rbdgen: a compiler for rigid-body dynamics derivatives, and its CLI.
//!
//! * [`eval`]: every dynamics quantity at one state, as `rbdgen eval` prints it.
//! * [`robots`]: the models shipped in `models/`, validated at build time.

pub mod eval;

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
        /// Number of coordinates.
        pub nv: usize,
        /// Rows of the sidecar's contacts.
        pub contact_rows: usize,
    }

    include!(concat!(env!("OUT_DIR"), "/models.rs"));

    /// The shipped model named `name`.
    pub fn find(name: &str) -> Option<&'static ShippedModel> {
        MODELS.iter().find(|m| m.name == name)
    }
}
