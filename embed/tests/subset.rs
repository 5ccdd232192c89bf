//! The subset robot (`two_link_arm_rnea`: `Builder::functions` with
//! `rnea_derivatives` alone) implements `Robot` and `RneaDerivatives` and no
//! other derivative trait, and computes what the full robot and the generic
//! backend compute.
//!
//! Tolerances: the subset's bodies are the full module's, emitted per
//! function, so the two agree bit for bit; against the generic backend (the
//! same operations interpreted) 1e-12 max-norm relative.

use nalgebra::DMatrix;
use rbdgen_codegen::{GenericRobot, load};
use rbdgen_embed_example::{rnea_dq, two_link_arm, two_link_arm_rnea};
use rbdgen_runtime::util::SplitMix64 as Rng;
use rbdgen_runtime::{MrneacDerivatives, ResidualDerivatives, RneaDerivatives, Robot, TaskSpace};
use std::marker::PhantomData;
use std::path::PathBuf;

const GENERIC: f64 = 1e-12;

/// Whether `T` implements a trait, at compile time: the inherent constant
/// exists only when the bound holds, else the blanket trait's `false` is
/// found (the `impls` crate's trick).
macro_rules! implements {
    ($t:ty: $tr:path) => {{
        #[allow(dead_code)]
        trait No {
            const YES: bool = false;
        }
        impl<T> No for Probe<T> {}
        struct Probe<T>(PhantomData<T>);
        #[allow(dead_code)]
        impl<T: $tr> Probe<T> {
            const YES: bool = true;
        }
        <Probe<$t>>::YES
    }};
}

fn robots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")
}

#[test]
fn the_copied_model_is_the_original() {
    for ext in ["urdf", "toml"] {
        let orig = std::fs::read(robots().join(format!("two_link_arm.{ext}"))).unwrap();
        let copy =
            std::fs::read(robots().join(format!("rnea_only/two_link_arm_rnea.{ext}"))).unwrap();
        assert!(
            orig == copy,
            "robots/rnea_only/two_link_arm_rnea.{ext} differs from robots/two_link_arm.{ext}: copy it again"
        );
    }
}

#[test]
fn the_subset_implements_exactly_robot_and_rnea_derivatives() {
    type Sub = two_link_arm_rnea::Generated;
    type Full = two_link_arm::Generated;
    assert!(implements!(Sub: Robot));
    assert!(implements!(Sub: RneaDerivatives));
    assert!(!implements!(Sub: MrneacDerivatives));
    assert!(!implements!(Sub: rbdgen_runtime::Derivatives));
    assert!(!implements!(Sub: TaskSpace));
    assert!(!implements!(Sub: ResidualDerivatives));
    // the probe can say yes
    assert!(implements!(Full: MrneacDerivatives));
    assert!(implements!(Full: ResidualDerivatives));
    // and its generated file is the smaller
    let sub = include_str!(concat!(env!("OUT_DIR"), "/rbdgen/two_link_arm_rnea.rs"));
    let full = include_str!(concat!(env!("OUT_DIR"), "/rbdgen/two_link_arm.rs"));
    assert!(
        2 * sub.len() < full.len(),
        "subset {} bytes, full {} bytes",
        sub.len(),
        full.len()
    );
    assert!(!sub.contains("mrneac_hess_impl"));
    const { assert!(two_link_arm_rnea::NW <= two_link_arm::NW) };
}

#[test]
fn the_subset_matches_the_full_robot_and_the_generic_backend() {
    let mut generic =
        GenericRobot::new(load(robots().join("two_link_arm.urdf")).expect("the URDF loads"));
    generic.prepare_derivatives();
    let mut sub = two_link_arm_rnea::Generated::new();
    let mut full = two_link_arm::Generated::new();
    let n = sub.nv();
    assert_eq!(n, full.nv());
    assert_eq!(sub.contacts(), full.contacts());
    let mut rng = Rng(0x5ab5e7);
    for k in 0..8 {
        let q = rng.vec(n, -3.0, 3.0);
        let v = rng.vec(n, -2.0, 2.0);
        let a = rng.vec(n, -3.0, 3.0);
        let want = rnea_dq(&mut generic, &q, &v, &a);
        let got = rnea_dq(&mut sub, &q, &v, &a);
        assert_eq!(got, rnea_dq(&mut full, &q, &v, &a), "state {k}: dq vs full");
        let scale = want.amax().max(1e-300);
        let err = (&got - &want).amax() / scale;
        assert!(err <= GENERIC, "state {k}: dq vs generic off by {err:e}");

        let (mut dq, mut dv) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        let (mut gq, mut gv) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        sub.rnea_derivatives(&q, &v, &a, dq.as_view_mut(), dv.as_view_mut());
        generic.rnea_derivatives(&q, &v, &a, gq.as_view_mut(), gv.as_view_mut());
        let err = (&dv - &gv).amax() / gv.amax().max(1e-300);
        assert!(err <= GENERIC, "state {k}: dv vs generic off by {err:e}");
        assert!(dq.iter().all(|x| x.is_finite()));

        // the primal functions are there too
        let (mut t, mut tf, mut tg) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        sub.rnea(&q, &v, &a, &mut t);
        full.rnea(&q, &v, &a, &mut tf);
        generic.rnea(&q, &v, &a, &mut tg);
        assert_eq!(t, tf, "state {k}: rnea vs full");
        let scale = tg.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let err = t
            .iter()
            .zip(&tg)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale;
        assert!(err <= GENERIC, "state {k}: rnea vs generic off by {err:e}");
        let fixed = sub.rnea_derivatives_fixed(
            &two_link_arm_rnea::Vector::from_column_slice(&q),
            &two_link_arm_rnea::Vector::from_column_slice(&v),
            &two_link_arm_rnea::Vector::from_column_slice(&a),
        );
        assert_eq!(fixed.dq.as_slice(), dq.as_slice(), "state {k}: fixed dq");
    }
}
