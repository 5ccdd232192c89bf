//! Generates `OUT_DIR/rbdgen/NAME.rs` for every `robots/NAME.urdf`
//! (+ its sidecar) with every function, and for every
//! `robots/rnea_only/NAME.urdf` with `rnea_derivatives` alone besides the
//! primal functions (`Builder::functions`). A model the generator cannot
//! take fails the build with the typed error naming file, element and fix.

use rbdgen_codegen::{Builder, Function};

fn main() {
    let full = Builder::new().models_dir("robots").compile();
    let subset = Builder::new()
        .models_dir("robots/rnea_only")
        .functions([Function::RneaDerivatives])
        .compile();
    for result in [full, subset] {
        if let Err(e) = result {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
