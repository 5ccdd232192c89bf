//! `Builder::functions` / `emit::generate_with`: a subset module emits only
//! its functions (no body, scratch or trait impl of the others), the default
//! is every function, and part of a trait is refused with the missing
//! functions named. Compiling and running a subset module is
//! `embed/tests/subset.rs`.

use rbdgen_codegen::emit::{generate, generate_with};
use rbdgen_codegen::{BuildError, Builder, Function, FunctionSet, RuntimeTrait, load};
use std::path::PathBuf;

fn model_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/planar_quadruped.urdf")
}

/// The source without its `//` comment lines (the header names what was
/// not emitted).
fn code(source: &str) -> String {
    source
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_subset_module_is_smaller_and_has_no_other_function() {
    let model = load(model_path()).expect("planar_quadruped loads");
    let full = generate(&model);
    let set = FunctionSet::new([Function::RneaDerivatives]);
    let sub = generate_with(&model, &set).expect("a complete selection");
    assert_eq!(sub.functions, set);
    assert!(
        full.source.len() > 2 * sub.source.len(),
        "subset {} bytes vs full {} bytes",
        sub.source.len(),
        full.source.len()
    );
    // no body, no inherent method, no trait impl of an unselected function
    let sub_code = code(&sub.source);
    for f in set.missing().iter() {
        assert!(
            !sub_code.contains(f.name()),
            "the subset module mentions {}",
            f.name()
        );
    }
    for absent in [
        "impl MrneacDerivatives",
        "impl TaskSpace",
        "impl ResidualDerivatives",
        "MrneacHessian",
        "frames: Vec<Frame>",
    ] {
        assert!(!sub_code.contains(absent), "subset has `{absent}`");
    }
    assert!(
        sub.source
            .contains("impl rbdgen_runtime::RneaDerivatives for")
    );
    assert!(sub.source.contains("impl Robot for"));
    assert!(sub.source.contains(
        "// A subset (Builder::functions): implements Robot, RneaDerivatives.\n\
         // Not emitted: mrneac_grad, mrneac_hess,"
    ));
    // counts and statements list exactly the emitted functions, each the
    // same as in the full module (bodies are emitted per function)
    let emitted: Vec<Function> = sub.counts.iter().map(|(f, _)| *f).collect();
    assert_eq!(emitted, set.iter().collect::<Vec<_>>());
    for (((f, c), (g, s)), (_, e)) in sub.counts.iter().zip(&sub.statements).zip(&sub.emitted) {
        assert_eq!(f, g);
        let (_, want) = full.counts.iter().find(|(h, _)| h == f).expect("in full");
        assert_eq!(c, want, "{}", f.name());
        let (_, stmts) = full.statements.iter().find(|(h, _)| h == f).unwrap();
        assert_eq!(s, stmts, "{}", f.name());
        assert!(
            sub.source
                .contains(&format!("// {:18} {c}; {e}\n", f.name())),
            "header of {}",
            f.name()
        );
    }
    // the primal-only module still implements Robot
    let primal = generate_with(&model, &FunctionSet::primal()).unwrap();
    assert!(primal.source.len() < sub.source.len());
    assert!(!code(&primal.source).contains("rnea_derivatives"));
}

#[test]
fn the_default_is_every_function_and_the_same_bytes() {
    let model = load(model_path()).expect("planar_quadruped loads");
    let full = generate(&model);
    let all = generate_with(&model, &FunctionSet::all()).unwrap();
    assert_eq!(full.source, all.source);
    assert_eq!(full.functions, FunctionSet::all());
    assert_eq!(full.counts.len(), Function::ALL.len());
    assert!(!full.source.contains("A subset"));
    for t in ["MrneacDerivatives", "TaskSpace", "ResidualDerivatives"] {
        assert!(full.source.contains(&format!("impl {t} for")), "{t}");
    }
    assert!(FunctionSet::default().is_all());
    for t in RuntimeTrait::ALL {
        assert!(full.functions.implements(t));
    }
}

#[test]
fn part_of_a_trait_is_refused_with_the_fix_and_nothing_is_written() {
    let model = load(model_path()).unwrap();
    let set = FunctionSet::new([Function::MrneacGrad]);
    let e = generate_with(&model, &set).unwrap_err();
    assert!(e.to_string().contains("needs mrneac_hess"), "{e}");

    let out = std::env::temp_dir().join(format!("rbdgen-subset-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let err = Builder::new()
        .model(model_path())
        .out_dir(&out)
        .emit_rerun_if_changed(false)
        .functions([Function::RneaDerivatives, Function::ContactIdDerivatives])
        .compile()
        .unwrap_err();
    assert!(matches!(err, BuildError::Functions(_)), "{err:?}");
    let msg = err.to_string();
    assert_eq!(
        msg,
        "Builder::functions: contact_id_derivatives of trait ResidualDerivatives needs \
         mrneac_grad, mrneac_hess, impact_derivatives, impact_hess, task_kinematics, task_hess: \
         add mrneac_grad, mrneac_hess, impact_derivatives, impact_hess, task_kinematics, \
         task_hess to the selection, or drop contact_id_derivatives (or pass \
         FunctionSet::complete of the selection to Builder::function_set)"
    );
    assert!(!out.exists(), "nothing is written for a refused selection");

    // the fix the message names works
    let built = Builder::new()
        .model(model_path())
        .out_dir(&out)
        .emit_rerun_if_changed(false)
        .function_set(set.complete())
        .compile()
        .expect("a completed selection builds");
    let text = std::fs::read_to_string(&built[0].path).unwrap();
    assert!(text.contains("impl MrneacDerivatives for"));
    assert!(!code(&text).contains("rnea_derivatives"));
    assert_eq!(built[0].generated.source, text);
    let _ = std::fs::remove_dir_all(&out);
}
