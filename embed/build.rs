//! Generates `OUT_DIR/rbdgen/two_link_arm.rs` from `robots/two_link_arm.urdf`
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
