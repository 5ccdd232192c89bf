//! Lane-vectorized programs (`functions::build_lanes`) against the scalar
//! programs the generic backend interprets (`functions::build`): the same
//! outputs at random states, on every shipped model and on pendubots.

use rbdgen_codegen::algo::resolve_contacts;
use rbdgen_codegen::functions::{Function, build, build_lanes, build_lanes_always};
use rbdgen_codegen::{Model, load, load_str, parse_sidecar, pendubot};
use rbdgen_runtime::util::SplitMix64;

fn models() -> Vec<(String, Model)> {
    let mut out = Vec::new();
    for name in [
        "mini_cheetah",
        "anymal",
        "planar_quadruped",
        "pendubot_4",
        "ur5",
    ] {
        let path = format!("{}/../models/{name}.urdf", env!("CARGO_MANIFEST_DIR"));
        out.push((name.to_string(), load(&path).expect("shipped model loads")));
    }
    let file = std::path::Path::new("p7.urdf");
    let sc = parse_sidecar(&pendubot::pendubot_sidecar(7), file).unwrap();
    out.push((
        "pendubot_7".into(),
        load_str(&pendubot::pendubot_urdf(7), file, &sc, None).unwrap(),
    ));
    out
}

#[test]
fn lane_programs_equal_scalar_programs() {
    let mut rng = SplitMix64::new(7);
    for (name, model) in models() {
        let rows = resolve_contacts(&model, &model.contacts).unwrap();
        for (f, width) in Function::ALL.into_iter().flat_map(|f| [(f, 4), (f, 8)]) {
            let scalar = build(&model, &rows, f);
            let lanes = build_lanes_always(&model, &rows, f, width);
            assert_eq!(lanes.outputs.len(), scalar.outputs.len(), "{name} {f:?}");
            let mut it = scalar.compile();
            for _ in 0..3 {
                let x: Vec<f64> = (0..scalar.n_inputs)
                    .map(|_| 2.0 * rng.uniform() - 1.0)
                    .collect();
                it.run(&x);
                let got = lanes.eval(&x);
                let scale = (0..scalar.outputs.len())
                    .map(|k| it.output(k).abs())
                    .fold(1.0, f64::max);
                for (k, g) in got.iter().enumerate() {
                    let want = it.output(k);
                    assert!(
                        (g - want).abs() <= 1e-12 * scale,
                        "{name} {f:?} output {k}: {width} lanes {g}, scalar {want}"
                    );
                }
            }
            // the emitter's choice is one of the two, so it computes the same
            let chosen = build_lanes(&model, &rows, f, width);
            let x: Vec<f64> = (0..scalar.n_inputs).map(|_| rng.uniform()).collect();
            it.run(&x);
            for (k, g) in chosen.eval(&x).iter().enumerate() {
                let want = it.output(k);
                assert!(
                    (g - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{name} {f:?} output {k}: chosen program {g}, scalar {want}"
                );
            }
            let (s, v) = lanes.ops();
            if !lanes.vinstrs.is_empty() {
                println!(
                    "{name} {:>24}: scalar program {:>6} ops, {width}-lane program {s:>6} scalar + {v:>6} vector",
                    f.name(),
                    scalar.instrs.len()
                );
            }
        }
    }
}

#[test]
#[ignore]
fn lane_program_stats() {
    use rbdgen_codegen::lane_program::VInstr;
    for (name, model) in models() {
        let rows = resolve_contacts(&model, &model.contacts).unwrap();
        for f in [
            Function::RneaDerivatives,
            Function::MrneacHess,
            Function::ContactIdDerivatives,
        ] {
            let l = build_lanes_always(&model, &rows, f, 8);
            let mut k = [0usize; 5];
            for i in &l.vinstrs {
                k[match i {
                    VInstr::Pack(_) => 0,
                    VInstr::Scale(..) => 1,
                    VInstr::Add(..) => 2,
                    VInstr::Sub(..) => 3,
                    VInstr::Neg(_) => 4,
                }] += 1;
            }
            println!(
                "{name} {}: scalar {} vector {} [pack {} scale {} add {} sub {} neg {}]",
                f.name(),
                l.scalar.instrs.len(),
                l.vinstrs.len(),
                k[0],
                k[1],
                k[2],
                k[3],
                k[4]
            );
        }
    }
}
