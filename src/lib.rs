//! rbdgen: the robots shipped in `models/`, compiled into Rust.
//!
//! * [`robots`]: each model compiled by build.rs into a module
//!   (`robots::mini_cheetah`, ...) implementing the runtime's `Robot` and
//!   `Derivatives` traits with generated straight-line code, and the
//!   models' texts ([`robots::MODELS`]).
//! * [`with_robot!`]: runs code on a generated robot chosen by name.
//! * [`eval`]: every quantity of the dynamics core at one state (inverse
//!   and forward dynamics, the contact KKT system, the impact map, their
//!   first and contracted second derivatives) on either backend: the
//!   generic one on any loaded [`rbdgen_codegen::Model`]
//!   ([`eval::evaluate`]) or a shipped robot's generated code
//!   ([`eval::evaluate_generated`]); what `rbdgen eval` prints.
//! * [`pinocchio_export`]: a trajectory in Pinocchio's (and Crocoddyl's)
//!   free-flyer convention, with its times, contacts and ground; what
//!   `rbdgen ddp --export-pinocchio` writes.
//! * [`bench`](mod@bench): a shipped robot's functions timed on both backends (the
//!   numbers of `rbdgen bench` and `cargo bench`).
//! * [`finite`]: the finiteness checks behind every number the library and
//!   the command line print (the JSON path of the first non-finite value,
//!   an `inf`/`NaN` literal in generated source).
//!
//! The `rbdgen` command line (`src/main.rs` and its modules: `args`, `cli`,
//! `commands`, `ddp/`, `figures/`, `player`, `info`, `info_json`) is
//! private to the binary; the optimizer is the crate `rbdgen_ddp`.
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

// The library's API beside the robots (none depends on the optimizer;
// `pinocchio_export` uses its Z-Y-X rotation, `rbdgen_ddp::math::zyx`).
pub mod bench;
pub mod eval;
pub mod finite;
pub mod pinocchio_export;
// `{"q", "v"}` state files: to be replaced by the gait crate's reader;
// hidden until then.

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

    /// The URDF effort limits of the actuated joints of `m`, in control
    /// order (`None` unless every one has a positive one).
    pub fn effort_limits(m: &ShippedModel) -> Option<Vec<f64>> {
        model(m)
            .bodies
            .iter()
            .filter(|b| b.actuated)
            .map(|b| b.effort.filter(|e| *e > 0.0))
            .collect()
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
