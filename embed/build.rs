//! Generates `OUT_DIR/rbdgen/NAME.rs` for every `robots/NAME.urdf`
//! (+ its sidecar). A model the generator cannot take fails the build with
//! the typed error naming file, element and fix.

fn main() {
    if let Err(e) = rbdgen_codegen::Builder::new()
        .models_dir("robots")
        .compile()
    {
        eprintln!("{e}");
        std::process::exit(1);
    }
}
