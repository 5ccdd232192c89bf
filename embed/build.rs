//! Generates `OUT_DIR/rbdgen/NAME.rs` for every `robots/NAME.urdf`
//! (+ its sidecar) with every function, and for every
//! `robots/rnea_only/NAME.urdf` with `rnea_derivatives` alone besides the
//! primal functions (`Builder::functions`); and the workspace's planar quadruped
//! (`../models/planar_quadruped.urdf`) twice, with four and with eight tangent lanes
//! (`Builder::lanes`, `Builder::out_dir`), so both vectorizations are
//! tested on whatever CPU builds this. A model the generator cannot take
//! fails the build with the typed error naming file, element and fix.

use rbdgen_codegen::{Builder, Function, LaneWidth};
use std::path::PathBuf;

fn main() {
    let full = Builder::new().models_dir("robots").compile();
    let subset = Builder::new()
        .models_dir("robots/rnea_only")
        .functions([Function::RneaDerivatives])
        .compile();
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let lanes = |width, dir: &str| {
        Builder::new()
            .model("../models/planar_quadruped.urdf")
            .lanes(width)
            .out_dir(out.join(dir))
            .compile()
    };
    let four = lanes(LaneWidth::Four, "lanes4");
    let eight = lanes(LaneWidth::Eight, "lanes8");
    for result in [full, subset, four, eight] {
        if let Err(e) = result {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
