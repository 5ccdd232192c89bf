//! rbdgen: a compiler for rigid-body dynamics derivatives, and its CLI.
//!
//! * [`eval`]: every dynamics quantity at one state, as `rbdgen eval` prints it.
//! * [`info`]: a model's coordinates, bodies, links and contacts as text.
//! * [`finite`]: the finiteness checks of everything the CLI prints.
//! * [`pinocchio_export`]: trajectories in Pinocchio's (Crocoddyl's) free-flyer convention.
//! * [`robots`]: the models shipped in `models/`, each compiled by build.rs
//!   into a module (`robots::mini_cheetah`, ...) implementing the runtime's
//!   `Robot` and `Derivatives` traits with generated straight-line code.
//! * [`ddp_cli`], [`ddp_bench`], [`ddp_files`], [`ddp_frames`]: the glue of
//!   `rbdgen ddp` and `rbdgen bench-ddp` around the optimizer crate
//!   `rbdgen_ddp` (which holds the problems themselves).
//!
//! # Example: the planar quadruped's bound, optimized
//!
//! A short version of the seed paper's Fig. 3 problem (every phase kind,
//! both touchdowns, both switching constraints) on the generated planar
//! quadruped, a PD warm start, and a few hybrid-DDP iterations:
//!
//! ```
//! use rbdgen::robots::planar_quadruped::Generated;
//! use rbdgen_gaits::problems::planar_bound::{BoundingSpec, pd_guess, bounding};
//! use rbdgen_ddp::{DdpOptions, DdpSolver, SecondOrder};
//!
//! let spec = BoundingSpec {
//!     stance_knots: 10,
//!     flight_knots: 8,
//!     h: 2e-3,
//!     ..BoundingSpec::default()
//! };
//! let mut problem = bounding(Generated::new(), &spec)?;
//! let us = pd_guess(&mut problem, 30.0, 1.0);
//! let options = DdpOptions {
//!     mode: SecondOrder::Mrneac,
//!     max_iterations: 5,
//!     al_updates: 0,
//!     ..DdpOptions::default()
//! };
//! let mut solver = DdpSolver::new(problem, options, &us)?;
//! let initial = solver.cost();
//! let report = solver.solve();
//! assert!(report.cost < initial, "{} -> {}", initial, report.cost);
//! assert!(solver.states().iter().all(|x| x.iter().all(|v| v.is_finite())));
//! # Ok::<(), rbdgen_ddp::ShootingProblemError>(())
//! ```

include!(concat!(env!("OUT_DIR"), "/dispatch.rs"));

pub mod bench;
pub mod ddp_anymal;
pub mod ddp_bench;
pub mod ddp_cli;
pub mod ddp_files;
pub mod ddp_frames;
pub mod ddp_gait;
pub mod ddp_noise;
pub mod ddp_output;
pub mod eval;
pub mod figures;
pub mod finite;
pub mod info;
pub mod info_json;
pub mod pinocchio_export;
pub mod player;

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

    /// The names of the shipped models, comma-separated (for messages).
    pub fn names() -> String {
        MODELS.iter().map(|m| m.name).collect::<Vec<_>>().join(", ")
    }

    /// The shipped model named `name`.
    pub fn find(name: &str) -> Option<&'static ShippedModel> {
        MODELS.iter().find(|m| m.name == name)
    }
}
