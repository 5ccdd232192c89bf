//! Compiles every `models/*.urdf` (+ sidecar) into a robot module in
//! `OUT_DIR/rbdgen/`, and lists them in `OUT_DIR/models.rs`.
//!
//! A URDF or sidecar the generator cannot take fails the build with the typed
//! error naming file, element and fix.

use std::fmt::Write;
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let built = match rbdgen_codegen::Builder::new()
        .models_dir(root.join("models"))
        .compile()
    {
        Ok(b) => b,
        Err(e) => {
            for line in e.to_string().lines() {
                println!("cargo:warning={line}");
            }
            eprintln!("{e}");
            eprintln!(
                "rbdgen: fix the model files above (or remove them from models/) and rebuild"
            );
            std::process::exit(1);
        }
    };
    let mut registry = String::from(
        "/// Models shipped in `models/`, validated and compiled at build time.\npub const MODELS: &[ShippedModel] = &[\n",
    );
    let mut modules = String::new();
    // Users name a robot by its file stem (a `type.urdf` is `type`);
    // its module is the stem made an identifier (`robots::type_`).
    let stem = |b: &rbdgen_codegen::BuiltRobot| {
        b.urdf
            .file_stem()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| b.name.clone())
    };
    for b in &built {
        let sidecar = rbdgen_codegen::sidecar_path(&b.urdf);
        let _ = writeln!(
            registry,
            "    ShippedModel {{ name: {:?}, urdf: include_str!({:?}), sidecar: {} }},",
            stem(b),
            b.urdf.display().to_string(),
            if sidecar.is_file() {
                format!("Some(include_str!({:?}))", sidecar.display().to_string())
            } else {
                "None".into()
            },
        );
        // the file name reaches the generated code only as an escaped string
        let file = b
            .urdf
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let doc = format!("Robot `{}`, generated from `models/{file}`.", b.name);
        let _ = writeln!(
            modules,
            "rbdgen_runtime::include_robot!(\n    #[doc = {doc:?}]\n    {}\n);",
            b.name
        );
    }
    registry.push_str("];\n");
    let mut dispatch = String::from(
        "/// Runs `$body` with `$r` bound to a new generated robot named `$name` (a `&str`);\n/// evaluates to `None` if there is no such robot.\n#[macro_export]\nmacro_rules! with_robot {\n    ($name:expr, |$r:ident| $body:expr) => {\n        match $name {\n",
    );
    for b in &built {
        let _ = writeln!(
            dispatch,
            "            {:?} => {{ #[allow(unused_mut)] let mut $r = $crate::robots::{}::Generated::new(); Some($body) }}",
            stem(b),
            b.name
        );
    }
    dispatch.push_str("            _ => None,\n        }\n    };\n}\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    for (file, text) in [
        ("models.rs", registry),
        ("robots.rs", modules),
        ("dispatch.rs", dispatch),
    ] {
        if let Err(e) = std::fs::write(out.join(file), text) {
            eprintln!("rbdgen: cannot write {}: {e}", out.join(file).display());
            std::process::exit(1);
        }
    }
}
