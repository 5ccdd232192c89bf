//! Runs the generator over `models/*.urdf` (+ sidecars) into `OUT_DIR`.
//!
//! Every model is loaded and validated; a URDF or sidecar the generator
//! cannot take fails the build with the typed error naming file, element and
//! fix. The shipped models are listed in `OUT_DIR/models.rs`.

use std::fmt::Write;
use std::path::{Path, PathBuf};

fn main() {
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("models");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut urdfs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    urdfs.retain(|p| p.extension().is_some_and(|e| e == "urdf"));
    urdfs.sort();

    let mut failed = false;
    let mut registry = String::from(
        "/// Models shipped in `models/`, validated at build time.\npub const MODELS: &[ShippedModel] = &[\n",
    );
    for urdf in &urdfs {
        println!("cargo:rerun-if-changed={}", urdf.display());
        let sidecar = rbdgen_codegen::sidecar_path(urdf);
        println!("cargo:rerun-if-changed={}", sidecar.display());
        match rbdgen_codegen::load(urdf) {
            Ok(model) => {
                let name = stem(urdf);
                let _ = writeln!(
                    registry,
                    "    ShippedModel {{ name: {name:?}, urdf: include_str!({:?}), sidecar: {}, nv: {}, contact_rows: {} }},",
                    urdf.display().to_string(),
                    if sidecar.is_file() {
                        format!("Some(include_str!({:?}))", sidecar.display().to_string())
                    } else {
                        "None".into()
                    },
                    model.nv(),
                    model.contacts.iter().map(|c| c.axes.count()).sum::<usize>(),
                );
            }
            Err(e) => {
                failed = true;
                for line in e.to_string().lines() {
                    println!("cargo:warning={line}");
                }
                eprintln!("{e}");
            }
        }
    }
    registry.push_str("];\n");
    if failed {
        eprintln!("rbdgen: fix the model files above (or remove them from models/) and rebuild");
        std::process::exit(1);
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("models.rs");
    std::fs::write(out, registry).expect("write OUT_DIR/models.rs");
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}
