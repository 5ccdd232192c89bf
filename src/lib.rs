//! rbdgen: a compiler for rigid-body dynamics derivatives, and its CLI.
//!
//! * [`eval`]: every dynamics quantity at one state, as `rbdgen eval` prints it.
//! * [`info`]: a model's coordinates, bodies, links and contacts as text.
//! * [`finite`]: the finiteness checks of everything the CLI prints.
//! * [`robots`]: the models shipped in `models/`, each compiled by build.rs
//!   into a module (`robots::mini_cheetah`, ...) implementing the runtime's
//!   `Robot` and `Derivatives` traits with generated straight-line code.

include!(concat!(env!("OUT_DIR"), "/dispatch.rs"));

pub mod bench;
pub mod bounding;
pub mod cheetah;
pub mod ddp_cli;
pub mod eval;
pub mod figures;
pub mod finite;
pub mod info;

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

    /// The kinematic model of a shipped robot (validated at build time).
    pub fn model(m: &ShippedModel) -> rbdgen_codegen::Model {
        let file = std::path::Path::new("models").join(format!("{}.urdf", m.name));
        let sidecar = match m.sidecar {
            Some(text) => rbdgen_codegen::parse_sidecar(text, &rbdgen_codegen::sidecar_path(&file))
                .expect("sidecar validated at build time"),
            None => rbdgen_codegen::Sidecar::default(),
        };
        rbdgen_codegen::load_str(m.urdf, &file, &sidecar, None)
            .expect("model validated at build time")
    }

    /// The shipped model named `name`.
    pub fn find(name: &str) -> Option<&'static ShippedModel> {
        MODELS.iter().find(|m| m.name == name)
    }
}
