//! The public API of a robot module, built with `quote` (pretty-printed by
//! the caller): constants, vector and matrix types, the robot struct, its
//! fixed-size nalgebra methods and the runtime trait impls. Names from the
//! model enter only as string literals ([`Literal::string`]), escaped doc
//! text ([`doc_text`]) or sanitized identifiers ([`names`](super::names)).

use super::names::{camel, doc_text, unique_consts};
use super::select::{FunctionSet, RuntimeTrait};
use super::task_api;
use crate::compile::functions::Function;
use crate::model::Model;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// The whole API of `model`'s module: `n` coordinates, `r` contact rows,
/// a scratch array of `nw` values, the items of the functions in `set`.
pub(super) fn api(model: &Model, n: usize, r: usize, nw: usize, set: &FunctionSet) -> TokenStream {
    let ty = format_ident!("{}", camel(&model.name));
    let mut ts = consts(model, n, r, nw, set);
    ts.extend(task_api::consts(model));
    ts.extend(types(set));
    ts.extend(robot_type(model, &ty, n, r, set));
    ts.extend(inherent_impl(&ty, set));
    ts.extend(robot_impl(&ty));
    if set.implements(RuntimeTrait::RneaDerivatives) {
        ts.extend(rnea_derivatives_impl(&ty));
    }
    if set.implements(RuntimeTrait::MrneacDerivatives) {
        ts.extend(mrneac_derivatives_impl(&ty));
    }
    if set.implements(RuntimeTrait::ResidualDerivatives) {
        ts.extend(residual_impl(&ty));
    }
    if set.implements(RuntimeTrait::TaskSpace) {
        ts.extend(task_api::task_impl(&ty));
    }
    ts
}

/// The runtime items the module imports: those its impls use.
fn imports(set: &FunctionSet) -> TokenStream {
    let (mrneac, task, residual) = (
        set.implements(RuntimeTrait::MrneacDerivatives),
        set.implements(RuntimeTrait::TaskSpace),
        set.implements(RuntimeTrait::ResidualDerivatives),
    );
    let names = [
        ("Axes", true),
        ("Contact", true),
        ("ContactIdJacobians", residual),
        ("Frame", task),
        ("ImpactArgs", residual),
        ("ImpactHess", residual),
        ("ImpactJacobians", residual),
        ("MrneacArgs", mrneac),
        ("MrneacDerivatives", mrneac),
        ("MrneacGrad", mrneac),
        ("MrneacHess", mrneac),
        ("ResidualDerivatives", residual),
        ("Robot", true),
        ("TaskKinematics", task),
        ("TaskSpace", task),
        ("TaskWeights", task),
    ];
    let idents = names
        .iter()
        .filter(|(_, used)| *used)
        .map(|(name, _)| format_ident!("{}", name));
    quote! {
        use rbdgen_runtime::nalgebra::{DMatrixViewMut, SMatrix, SVector};
        use rbdgen_runtime::{#(#idents),*};
    }
}

/// `use`s, sizes, names, parents, actuation, coordinate indices, contacts.
fn consts(model: &Model, n: usize, r: usize, nw: usize, set: &FunctionSet) -> TokenStream {
    let name_lit = Literal::string(&model.name);
    // one per coordinate (coupled mimic joints have none)
    let bodies = model.coordinate_bodies();
    let coord_names: Vec<Literal> = bodies
        .iter()
        .map(|b| Literal::string(&b.joint_name))
        .collect();
    let idx_consts = unique_consts(bodies.iter().map(|b| b.joint_name.clone()));
    let idx_docs: Vec<String> = bodies
        .iter()
        .map(|b| {
            format!(
                "Index of coordinate '{}' (body '{}').",
                doc_text(&b.joint_name),
                doc_text(&b.name)
            )
        })
        .collect();
    let idx_vals: Vec<Literal> = (0..n).map(Literal::usize_unsuffixed).collect();
    let actuated: Vec<Literal> = bodies
        .iter()
        .enumerate()
        .filter(|(_, b)| b.actuated)
        .map(|(i, _)| Literal::usize_unsuffixed(i))
        .collect();
    let na = Literal::usize_unsuffixed(actuated.len());
    let parents: Vec<TokenStream> = bodies
        .iter()
        .map(|b| match b.parent {
            Some(p) => {
                let p = Literal::usize_unsuffixed(p);
                quote! { Some(#p) }
            }
            None => quote! { None },
        })
        .collect();
    let nc = model.contacts.len();
    let contact_items: Vec<TokenStream> = model
        .contacts
        .iter()
        .map(|c| {
            let (nm, link, ax) = (
                Literal::string(&c.name),
                Literal::string(&c.link),
                Literal::string(c.axes.as_str()),
            );
            let [x, y, z] = c.point.map(Literal::f64_suffixed);
            quote! { (#nm, #link, [#x, #y, #z], #ax) }
        })
        .collect();
    let root = Literal::string(model.root.as_str());
    let nv = Literal::usize_unsuffixed(n);
    let ncr = Literal::usize_unsuffixed(r);
    let nwl = Literal::usize_unsuffixed(nw);
    let imports = imports(set);
    quote! {
        #imports

        /// The robot's name (URDF `<robot name>`).
        pub const ROBOT_NAME: &str = #name_lit;
        /// The root kind (`fixed`, `planar` or `floating`).
        pub const ROOT: &str = #root;
        /// Number of coordinates.
        pub const NV: usize = #nv;
        /// Number of contact rows (the sidecar's contacts).
        pub const NC: usize = #ncr;
        /// Size of the scratch array the generated functions share.
        pub const NW: usize = #nwl;
        /// Coordinate names, in order.
        pub const COORDINATES: [&str; NV] = [#(#coord_names),*];
        /// Parent coordinate of each coordinate in the kinematic tree.
        pub const PARENTS: [Option<usize>; NV] = [#(#parents),*];
        /// The actuated coordinates (the columns of `Sᵀ`), in order.
        pub const ACTUATED: [usize; #na] = [#(#actuated),*];
        #(
            #[doc = #idx_docs]
            pub const #idx_consts: usize = #idx_vals;
        )*
        /// The sidecar's contacts: (name, link, point in the link frame, axes).
        pub const CONTACTS: [(&str, &str, [f64; 3], &str); #nc] = [#(#contact_items),*];
    }
}

/// Vector and matrix aliases and the derivative result structs.
fn types(set: &FunctionSet) -> TokenStream {
    let mut ts = quote! {
        /// A coordinate-sized vector.
        pub type Vector = SVector<f64, NV>;
        /// A contact-row-sized vector.
        pub type ContactVector = SVector<f64, NC>;
        /// An `NV × NV` matrix.
        pub type Matrix = SMatrix<f64, NV, NV>;
        /// The contact Jacobian's shape.
        pub type ContactMatrix = SMatrix<f64, NC, NV>;
    };
    if set.contains(Function::RneaDerivatives) {
        ts.extend(quote! {
            /// The Jacobians of `tau = RNEA(q, v, a)`: `∂tau/∂q` and `∂tau/∂v`
            /// (what `rbdgen_runtime::RneaDerivatives` writes into views).
            #[derive(Clone, Debug, PartialEq)]
            pub struct RneaJacobians {
                /// `∂tau/∂q`.
                pub dq: Matrix,
                /// `∂tau/∂v`.
                pub dv: Matrix,
            }
        });
    }
    if set.contains(Function::MrneacGrad) {
        ts.extend(quote! {
            /// mRNEAc's value and gradient.
            #[derive(Clone, Debug, PartialEq)]
            pub struct MrneacGradient {
                /// The value.
                pub s: f64,
                /// `∂s/∂q`.
                pub q: Vector,
                /// `∂s/∂v`.
                pub v: Vector,
                /// `∂s/∂a`.
                pub a: Vector,
                /// `∂s/∂lambda`.
                pub lambda: ContactVector,
            }
        });
    }
    if set.contains(Function::MrneacHess) {
        ts.extend(quote! {
            /// mRNEAc's Hessian blocks.
            #[derive(Clone, Debug, PartialEq)]
            pub struct MrneacHessian {
                /// `∂²s/∂q²`.
                pub qq: Matrix,
                /// `∂²s/∂q∂v` (rows q).
                pub qv: Matrix,
                /// `∂²s/∂v²`.
                pub vv: Matrix,
                /// `∂²s/∂q∂a` (rows q).
                pub qa: Matrix,
                /// `∂²s/∂q∂lambda` (rows q).
                pub qlambda: SMatrix<f64, NV, NC>,
            }
        });
    }
    ts
}

/// The robot struct, its `Default`, the `Generated` alias and the private
/// helpers the methods share.
fn robot_type(
    model: &Model,
    ty: &proc_macro2::Ident,
    n: usize,
    r: usize,
    set: &FunctionSet,
) -> TokenStream {
    let doc = format!(
        "The robot '{}' ({} coordinates, {} root, {} contact rows), compiled by rbdgen.",
        doc_text(&model.name),
        n,
        model.root.as_str(),
        r
    );
    let frames_field = if set.implements(RuntimeTrait::TaskSpace) {
        quote! { frames: Vec<Frame>, }
    } else {
        quote! {}
    };
    quote! {
        #[doc = #doc]
        ///
        /// Owns its scratch space (allocated once by [`Self::new`]); every
        /// evaluation is allocation-free straight-line code.
        #[derive(Clone, Debug)]
        pub struct #ty {
            w: Box<[f64; NW]>,
            contacts: Vec<Contact>,
            #frames_field
        }

        impl Default for #ty {
            fn default() -> Self {
                Self::new()
            }
        }

        /// The generated robot type, under a fixed name.
        pub type Generated = #ty;

        fn mrneac_inputs(x: &mut [f64], q: &[f64], v: &[f64], a: &[f64], lambda: &[f64], mu: &[f64], pi: &[f64]) {
            assert!(q.len() == NV && v.len() == NV && a.len() == NV && mu.len() == NV, "vectors must have NV entries");
            assert!(lambda.len() == NC && pi.len() == NC, "lambda and pi must have NC entries");
            x[..NV].copy_from_slice(q);
            x[NV..2 * NV].copy_from_slice(v);
            x[2 * NV..3 * NV].copy_from_slice(a);
            x[3 * NV..3 * NV + NC].copy_from_slice(lambda);
            x[3 * NV + NC..4 * NV + NC].copy_from_slice(mu);
            x[4 * NV + NC..].copy_from_slice(pi);
        }

        /// `a * b + c`: fused (one rounding) where the target has FMA
        /// (e.g. `-C target-cpu=native` on x86-64), two operations otherwise.
        #[inline(always)]
        fn fma(a: f64, b: f64, c: f64) -> f64 {
            #[cfg(target_feature = "fma")]
            {
                a.mul_add(b, c)
            }
            #[cfg(not(target_feature = "fma"))]
            {
                a * b + c
            }
        }

        fn to_view(src: &[f64], mut dst: DMatrixViewMut<'_, f64>) {
            let (r, c) = dst.shape();
            assert_eq!(src.len(), r * c, "matrix view has the wrong shape");
            for j in 0..c {
                for i in 0..r {
                    dst[(i, j)] = src[i + r * j];
                }
            }
        }
    }
}

/// The fixed-size nalgebra methods.
fn inherent_impl(ty: &proc_macro2::Ident, set: &FunctionSet) -> TokenStream {
    let frames = if set.implements(RuntimeTrait::TaskSpace) {
        quote! {
                let frames = FRAMES
                    .iter()
                    .map(|&(name, link, point)| Frame { name: name.to_string(), link: link.to_string(), point })
                    .collect();
                Self { w: Box::new([0.0; NW]), contacts, frames }
        }
    } else {
        quote! { Self { w: Box::new([0.0; NW]), contacts } }
    };
    let mut methods = quote! {
            /// The robot with its scratch space.
            pub fn new() -> Self {
                let contacts = CONTACTS
                    .iter()
                    .map(|&(name, link, point, axes)| Contact {
                        name: name.to_string(),
                        link: link.to_string(),
                        point,
                        axes: Axes::parse(axes).expect("generated axes are valid"),
                    })
                    .collect();
                #frames
            }

            /// `tau = RNEA(q, v, a)`.
            pub fn rnea_fixed(&mut self, q: &Vector, v: &Vector, a: &Vector) -> Vector {
                let mut x = [0.0; rnea_impl::NI];
                x[..NV].copy_from_slice(q.as_slice());
                x[NV..2 * NV].copy_from_slice(v.as_slice());
                x[2 * NV..].copy_from_slice(a.as_slice());
                let y = rnea_impl::run(&x, &mut self.w);
                Vector::from_column_slice(&y)
            }

            /// The mass matrix `H(q)`.
            pub fn crba_fixed(&mut self, q: &Vector) -> Matrix {
                let mut x = [0.0; crba_impl::NI];
                x.copy_from_slice(q.as_slice());
                let y = crba_impl::run(&x, &mut self.w);
                Matrix::from_column_slice(&y)
            }

            /// The contact Jacobian of the sidecar's contacts.
            pub fn contact_jacobian_fixed(&mut self, q: &Vector) -> ContactMatrix {
                let mut x = [0.0; contact_jacobian_impl::NI];
                x.copy_from_slice(q.as_slice());
                let y = contact_jacobian_impl::run(&x, &mut self.w);
                ContactMatrix::from_column_slice(&y)
            }
    };
    if set.contains(Function::RneaDerivatives) {
        methods.extend(quote! {
                /// `∂tau/∂q`, `∂tau/∂v`.
                pub fn rnea_derivatives_fixed(&mut self, q: &Vector, v: &Vector, a: &Vector) -> RneaJacobians {
                    let mut x = [0.0; rnea_derivatives_impl::NI];
                    x[..NV].copy_from_slice(q.as_slice());
                    x[NV..2 * NV].copy_from_slice(v.as_slice());
                    x[2 * NV..].copy_from_slice(a.as_slice());
                    let y = rnea_derivatives_impl::run(&x, &mut self.w);
                    RneaJacobians {
                        dq: Matrix::from_column_slice(&y[..NV * NV]),
                        dv: Matrix::from_column_slice(&y[NV * NV..]),
                    }
                }
        });
    }
    if set.contains(Function::MrneacGrad) {
        methods.extend(quote! {
                /// mRNEAc's value and gradient.
                pub fn mrneac_grad_fixed(&mut self, q: &Vector, v: &Vector, a: &Vector, lambda: &ContactVector, mu: &Vector, pi: &ContactVector) -> MrneacGradient {
                    let mut x = [0.0; mrneac_grad_impl::NI];
                    mrneac_inputs(&mut x, q.as_slice(), v.as_slice(), a.as_slice(), lambda.as_slice(), mu.as_slice(), pi.as_slice());
                    let y = mrneac_grad_impl::run(&x, &mut self.w);
                    MrneacGradient {
                        s: y[0],
                        q: Vector::from_column_slice(&y[1..1 + NV]),
                        v: Vector::from_column_slice(&y[1 + NV..1 + 2 * NV]),
                        a: Vector::from_column_slice(&y[1 + 2 * NV..1 + 3 * NV]),
                        lambda: ContactVector::from_column_slice(&y[1 + 3 * NV..]),
                    }
                }
        });
    }
    if set.contains(Function::MrneacHess) {
        methods.extend(quote! {
                /// mRNEAc's Hessian blocks.
                pub fn mrneac_hess_fixed(&mut self, q: &Vector, v: &Vector, a: &Vector, lambda: &ContactVector, mu: &Vector, pi: &ContactVector) -> MrneacHessian {
                    let mut x = [0.0; mrneac_hess_impl::NI];
                    mrneac_inputs(&mut x, q.as_slice(), v.as_slice(), a.as_slice(), lambda.as_slice(), mu.as_slice(), pi.as_slice());
                    let y = mrneac_hess_impl::run(&x, &mut self.w);
                    let nn = NV * NV;
                    MrneacHessian {
                        qq: Matrix::from_column_slice(&y[..nn]),
                        qv: Matrix::from_column_slice(&y[nn..2 * nn]),
                        vv: Matrix::from_column_slice(&y[2 * nn..3 * nn]),
                        qa: Matrix::from_column_slice(&y[3 * nn..4 * nn]),
                        qlambda: SMatrix::<f64, NV, NC>::from_column_slice(&y[4 * nn..]),
                    }
                }
        });
    }
    quote! {
        impl #ty {
            #methods
        }
    }
}

/// `impl Robot`.
fn robot_impl(ty: &proc_macro2::Ident) -> TokenStream {
    quote! {
        impl Robot for #ty {
            fn nv(&self) -> usize {
                NV
            }
            fn coordinate_name(&self, i: usize) -> &str {
                COORDINATES[i]
            }
            fn contacts(&self) -> &[Contact] {
                &self.contacts
            }
            fn parent(&self, i: usize) -> Option<usize> {
                PARENTS[i]
            }
            fn actuated(&self) -> &[usize] {
                &ACTUATED
            }
            fn rnea(&mut self, q: &[f64], v: &[f64], a: &[f64], tau: &mut [f64]) {
                let mut x = [0.0; rnea_impl::NI];
                x[..NV].copy_from_slice(q);
                x[NV..2 * NV].copy_from_slice(v);
                x[2 * NV..].copy_from_slice(a);
                let y = rnea_impl::run(&x, &mut self.w);
                tau.copy_from_slice(&y);
            }
            fn bias(&mut self, q: &[f64], v: &[f64], c: &mut [f64]) {
                let mut x = [0.0; bias_impl::NI];
                x[..NV].copy_from_slice(q);
                x[NV..].copy_from_slice(v);
                let y = bias_impl::run(&x, &mut self.w);
                c.copy_from_slice(&y);
            }
            fn mass_matrix(&mut self, q: &[f64], h: DMatrixViewMut<'_, f64>) {
                let mut x = [0.0; crba_impl::NI];
                x.copy_from_slice(q);
                let y = crba_impl::run(&x, &mut self.w);
                to_view(&y, h);
            }
            fn contact_jacobian(&mut self, q: &[f64], jc: DMatrixViewMut<'_, f64>) {
                let mut x = [0.0; contact_jacobian_impl::NI];
                x.copy_from_slice(q);
                let y = contact_jacobian_impl::run(&x, &mut self.w);
                to_view(&y, jc);
            }
            fn contact_drift(&mut self, q: &[f64], v: &[f64], drift: &mut [f64]) {
                let mut x = [0.0; contact_drift_impl::NI];
                x[..NV].copy_from_slice(q);
                x[NV..].copy_from_slice(v);
                let y = contact_drift_impl::run(&x, &mut self.w);
                drift.copy_from_slice(&y);
            }
            fn contact_positions(&mut self, q: &[f64], p: &mut [f64]) {
                let mut x = [0.0; contact_positions_impl::NI];
                x.copy_from_slice(q);
                let y = contact_positions_impl::run(&x, &mut self.w);
                p.copy_from_slice(&y);
            }
            fn mrneac(&mut self, q: &[f64], v: &[f64], a: &[f64], lambda: &[f64], mu: &[f64], pi: &[f64]) -> f64 {
                let mut x = [0.0; mrneac_impl::NI];
                mrneac_inputs(&mut x, q, v, a, lambda, mu, pi);
                let y = mrneac_impl::run(&x, &mut self.w);
                y[0]
            }
        }
    }
}

/// `impl RneaDerivatives` (by path: the module's own result struct is
/// `RneaJacobians`, the trait's name is not imported).
fn rnea_derivatives_impl(ty: &proc_macro2::Ident) -> TokenStream {
    quote! {
        impl rbdgen_runtime::RneaDerivatives for #ty {
            fn rnea_derivatives(&mut self, q: &[f64], v: &[f64], a: &[f64], dq: DMatrixViewMut<'_, f64>, dv: DMatrixViewMut<'_, f64>) {
                let mut x = [0.0; rnea_derivatives_impl::NI];
                x[..NV].copy_from_slice(q);
                x[NV..2 * NV].copy_from_slice(v);
                x[2 * NV..].copy_from_slice(a);
                let y = rnea_derivatives_impl::run(&x, &mut self.w);
                to_view(&y[..NV * NV], dq);
                to_view(&y[NV * NV..], dv);
            }
        }
    }
}

/// `impl MrneacDerivatives`.
fn mrneac_derivatives_impl(ty: &proc_macro2::Ident) -> TokenStream {
    quote! {
        impl MrneacDerivatives for #ty {
            fn mrneac_grad(&mut self, args: MrneacArgs<'_>, grad: MrneacGrad<'_>) -> f64 {
                let mut x = [0.0; mrneac_grad_impl::NI];
                mrneac_inputs(&mut x, args.q, args.v, args.a, args.lambda, args.mu, args.pi);
                let y = mrneac_grad_impl::run(&x, &mut self.w);
                grad.q.copy_from_slice(&y[1..1 + NV]);
                grad.v.copy_from_slice(&y[1 + NV..1 + 2 * NV]);
                grad.a.copy_from_slice(&y[1 + 2 * NV..1 + 3 * NV]);
                grad.lambda.copy_from_slice(&y[1 + 3 * NV..]);
                y[0]
            }
            fn mrneac_hess(&mut self, args: MrneacArgs<'_>, hess: MrneacHess<'_>) {
                let mut x = [0.0; mrneac_hess_impl::NI];
                mrneac_inputs(&mut x, args.q, args.v, args.a, args.lambda, args.mu, args.pi);
                let y = mrneac_hess_impl::run(&x, &mut self.w);
                let nn = NV * NV;
                to_view(&y[..nn], hess.qq);
                to_view(&y[nn..2 * nn], hess.qv);
                to_view(&y[2 * nn..3 * nn], hess.vv);
                to_view(&y[3 * nn..4 * nn], hess.qa);
                to_view(&y[4 * nn..], hess.qlambda);
            }
        }
    }
}

/// `impl ResidualDerivatives`.
fn residual_impl(ty: &proc_macro2::Ident) -> TokenStream {
    quote! {
        impl ResidualDerivatives for #ty {
            fn contact_id_derivatives(&mut self, q: &[f64], v: &[f64], a: &[f64], lambda: &[f64], out: ContactIdJacobians<'_>) {
                assert!(q.len() == NV && v.len() == NV && a.len() == NV && lambda.len() == NC, "wrong input lengths");
                let mut x = [0.0; contact_id_derivatives_impl::NI];
                x[..NV].copy_from_slice(q);
                x[NV..2 * NV].copy_from_slice(v);
                x[2 * NV..3 * NV].copy_from_slice(a);
                x[3 * NV..].copy_from_slice(lambda);
                let y = contact_id_derivatives_impl::run(&x, &mut self.w);
                let nn = NV * NV;
                let rn = NC * NV;
                to_view(&y[..nn], out.dtau_dq);
                to_view(&y[nn..2 * nn], out.dtau_dv);
                to_view(&y[2 * nn..2 * nn + rn], out.dacc_dq);
                to_view(&y[2 * nn + rn..], out.dacc_dv);
            }
            fn impact_derivatives(&mut self, q: &[f64], d: &[f64], u: &[f64], impulse: &[f64], out: ImpactJacobians<'_>) {
                assert!(q.len() == NV && d.len() == NV && u.len() == NV && impulse.len() == NC, "wrong input lengths");
                let mut x = [0.0; impact_derivatives_impl::NI];
                x[..NV].copy_from_slice(q);
                x[NV..2 * NV].copy_from_slice(d);
                x[2 * NV..3 * NV].copy_from_slice(u);
                x[3 * NV..].copy_from_slice(impulse);
                let y = impact_derivatives_impl::run(&x, &mut self.w);
                to_view(&y[..NV * NV], out.dtau_dq);
                to_view(&y[NV * NV..], out.dvel_dq);
            }
            fn impact_hess(&mut self, args: ImpactArgs<'_>, hess: ImpactHess<'_>) {
                let mut x = [0.0; impact_hess_impl::NI];
                mrneac_inputs(&mut x, args.q, args.d, args.u, args.impulse, args.mu, args.pi);
                let y = impact_hess_impl::run(&x, &mut self.w);
                let nn = NV * NV;
                to_view(&y[..nn], hess.qq);
                to_view(&y[nn..2 * nn], hess.qd);
                to_view(&y[2 * nn..3 * nn], hess.qu);
                to_view(&y[3 * nn..], hess.qimpulse);
            }
        }
    }
}
