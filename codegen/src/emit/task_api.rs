//! The task-space part of a robot module's API: the frames, mass and limit
//! constants and `impl TaskSpace` over the generated `task_kinematics` and
//! `task_hess` bodies.

use crate::model::Model;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// A float constant; infinities as `f64::INFINITY` (never an `inf` token).
fn float(x: f64) -> TokenStream {
    if x == f64::INFINITY {
        quote! { f64::INFINITY }
    } else if x == f64::NEG_INFINITY {
        quote! { f64::NEG_INFINITY }
    } else {
        let l = Literal::f64_suffixed(x);
        quote! { #l }
    }
}

/// `FRAMES`, `NT`, `TOTAL_MASS`, `POSITION_LIMITS`, `VELOCITY_LIMITS`.
pub(super) fn consts(model: &Model) -> TokenStream {
    let frames = model.task_frames(&model.contacts);
    let items: Vec<TokenStream> = frames
        .iter()
        .map(|f| {
            let (nm, link) = (Literal::string(&f.name), Literal::string(&f.link));
            let [x, y, z] = f.point.map(Literal::f64_suffixed);
            quote! { (#nm, #link, [#x, #y, #z]) }
        })
        .collect();
    let nf = Literal::usize_unsuffixed(frames.len());
    let nt = Literal::usize_unsuffixed(3 * frames.len());
    let mass = float(model.moving_mass());
    let plim: Vec<TokenStream> = model
        .position_limits()
        .into_iter()
        .map(|(l, u)| {
            let (l, u) = (float(l), float(u));
            quote! { (#l, #u) }
        })
        .collect();
    let vlim: Vec<TokenStream> = model.velocity_limits().into_iter().map(float).collect();
    quote! {
        /// The task-space frames: the contacts, then the sidecar's frames
        /// (name, link, point in the link frame).
        pub const FRAMES: [(&str, &str, [f64; 3]); #nf] = [#(#items),*];
        /// Task rows: 3 per frame.
        pub const NT: usize = #nt;
        /// Mass of the moving bodies (what the centre of mass averages).
        pub const TOTAL_MASS: f64 = #mass;
        /// URDF position limits `(lower, upper)` per coordinate.
        pub const POSITION_LIMITS: [(f64, f64); NV] = [#(#plim),*];
        /// URDF velocity limits per coordinate.
        pub const VELOCITY_LIMITS: [f64; NV] = [#(#vlim),*];
    }
}

/// `impl TaskSpace`.
pub(super) fn task_impl(ty: &proc_macro2::Ident) -> TokenStream {
    quote! {
        impl TaskSpace for #ty {
            fn frames(&self) -> &[Frame] {
                &self.frames
            }
            fn total_mass(&self) -> f64 {
                TOTAL_MASS
            }
            fn position_limits(&self) -> &[(f64, f64)] {
                &POSITION_LIMITS
            }
            fn velocity_limits(&self) -> &[f64] {
                &VELOCITY_LIMITS
            }
            fn task_kinematics(&mut self, q: &[f64], v: &[f64], out: TaskKinematics<'_>) {
                assert!(q.len() == NV && v.len() == NV, "q, v must have NV entries");
                assert!(out.pos.len() == NT && out.vel.len() == NT, "pos, vel must have NT entries");
                let mut x = [0.0; task_kinematics_impl::NI];
                x[..NV].copy_from_slice(q);
                x[NV..].copy_from_slice(v);
                let y = task_kinematics_impl::run(&x, &mut self.w);
                out.pos.copy_from_slice(&y[..NT]);
                out.vel.copy_from_slice(&y[NT..2 * NT]);
                out.com.copy_from_slice(&y[2 * NT..2 * NT + 3]);
                let m = 2 * NT + 3;
                to_view(&y[m..m + NT * NV], out.pos_dq);
                to_view(&y[m + NT * NV..m + 2 * NT * NV], out.vel_dq);
                to_view(&y[m + 2 * NT * NV..], out.com_dq);
            }
            fn task_hess(&mut self, q: &[f64], v: &[f64], w: TaskWeights<'_>, qq: DMatrixViewMut<'_, f64>, qv: DMatrixViewMut<'_, f64>) {
                assert!(q.len() == NV && v.len() == NV, "q, v must have NV entries");
                assert!(w.pos.len() == NT && w.vel.len() == NT, "weights must have NT entries");
                let mut x = [0.0; task_hess_impl::NI];
                x[..NV].copy_from_slice(q);
                x[NV..2 * NV].copy_from_slice(v);
                x[2 * NV..2 * NV + NT].copy_from_slice(w.pos);
                x[2 * NV + NT..2 * NV + 2 * NT].copy_from_slice(w.vel);
                x[2 * NV + 2 * NT..].copy_from_slice(w.com);
                let y = task_hess_impl::run(&x, &mut self.w);
                to_view(&y[..NV * NV], qq);
                to_view(&y[NV * NV..], qv);
            }
        }
    }
}
