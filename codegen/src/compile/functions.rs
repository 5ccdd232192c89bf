//! The functions rbdgen compiles, traced from the generic algorithms into
//! [`Program`]s: primal dynamics, and their first and second derivatives by
//! AD on the IR.
//!
//! The derivative functions with an analytical route (the world-frame
//! recursions of [`crate::dynamics::rnea_derivs`]) are traced both ways and
//! the program with fewer operations is kept ([`Route`]).
//!
//! Layouts (shared by the generated code and the interpreted generic
//! backend): inputs are the concatenation of the listed vectors; outputs are
//! the concatenation of the listed blocks, matrices column-major.

use crate::compile::lane_program::LaneProgram;
use crate::compile::program::Program;
pub use crate::compile::signature::Function;
use crate::compile::tangents::scalars;
use crate::compile::trace::{analytic_function, trace_function};
use crate::dynamics::algo::ContactRow;
use crate::model::Model;

/// How a derivative function is traced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Route {
    /// The primal algorithm traced, then AD on the IR.
    Ad,
    /// The world-frame analytical derivatives traced (only the functions
    /// of [`Function::has_analytic_route`]).
    Analytic,
}

impl Function {
    /// Whether `f` can be traced by [`Route::Analytic`].
    pub fn has_analytic_route(self) -> bool {
        matches!(
            self,
            Function::RneaDerivatives
                | Function::ContactIdDerivatives
                | Function::ImpactDerivatives
        )
    }
}

/// Traces `f` for `model` with `contacts` active into a program: for the
/// functions with an analytical route, whichever of [`Route::Ad`] and
/// [`Route::Analytic`] gives fewer operations. The task functions' frames
/// are `contacts` (all three axes) then the model's extra frames
/// ([`Model::frames`]).
///
/// # Panics
/// When a model frame names a link the model does not have (the loader
/// checks this).
pub fn build(model: &Model, contacts: &[ContactRow], f: Function) -> Program {
    // the analytical recursions know no coupled mimic joints: AD only
    if f.has_analytic_route() && !model.has_mimic() {
        let routes = [Route::Analytic, Route::Ad].map(|r| build_route(model, contacts, f, r));
        let best = routes.into_iter().min_by_key(|p| p.counts().total());
        return best.expect("two routes");
    }
    build_route(model, contacts, f, Route::Ad)
}

/// Traces `f` by `route` ([`Route::Analytic`] falls back to [`Route::Ad`]
/// for a function without an analytical route, and for a model with
/// coupled mimic joints); see [`build`].
///
/// # Panics
/// As [`build`].
pub fn build_route(model: &Model, contacts: &[ContactRow], f: Function, route: Route) -> Program {
    if route == Route::Analytic && f.has_analytic_route() && !model.has_mimic() {
        return analytic_function(model, contacts, f);
    }
    let (g, _, ni, outs) = trace_function(model, contacts, f, None);
    Program::extract(&g, ni, &scalars(&outs))
}

/// What a vector operation of the emitted code costs against a scalar one
/// (wider spills, lane extraction for the outputs). Measured on the Mini
/// Cheetah, eight lanes, AVX-512: `contact_id_derivatives` 3.4 µs as
/// 13 092 analytic scalar ops against 4.6-4.9 µs as 3 814 scalar + 8 023
/// vector ops, `rnea_derivatives` a tie at 10 478 against 3 122 + 6 566.
const VECTOR_COST: f64 = 1.5;

/// The program the emitter writes for `f`: [`build`]'s, or the same
/// function with forward mode over lane vectors ([`crate::compile::lanes`]) of `width`
/// lanes (4 or 8) when that is cheaper ([`VECTOR_COST`]). Functions
/// without forward mode have no vectors.
///
/// # Panics
/// As [`build`], and unless `width` is 4 or 8.
pub fn build_lanes(
    model: &Model,
    contacts: &[ContactRow],
    f: Function,
    width: usize,
) -> LaneProgram {
    cheaper(
        build(model, contacts, f),
        build_lanes_always(model, contacts, f, width),
    )
}

/// `scalar` or `lanes` (the same function), whichever is cheaper to run
/// ([`VECTOR_COST`]).
pub fn cheaper(scalar: Program, lanes: LaneProgram) -> LaneProgram {
    let e = lanes.emitted();
    if (scalar.instrs.len() as f64) <= e.scalar as f64 + VECTOR_COST * e.vector as f64 {
        LaneProgram::scalar_only(scalar)
    } else {
        lanes
    }
}

/// [`build_lanes`] without the choice: forward mode over lane vectors
/// always (for tests and measurements).
///
/// # Panics
/// As [`build_lanes`].
pub fn build_lanes_always(
    model: &Model,
    contacts: &[ContactRow],
    f: Function,
    width: usize,
) -> LaneProgram {
    let (g, lg, ni, outs) = trace_function(model, contacts, f, Some(width));
    let lg = lg.expect("traced with a lane graph");
    LaneProgram::extract(&g, &lg, ni, &outs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::algo::{self, Workspace};
    use crate::dynamics::pendubot::{pendubot_sidecar, pendubot_urdf};

    #[test]
    fn rnea_program_matches_generic_rnea() {
        let file = std::path::Path::new("p3.urdf");
        let sc = crate::parse_sidecar(&pendubot_sidecar(3), file).unwrap();
        let model = crate::load_str(&pendubot_urdf(3), file, &sc, None).unwrap();
        let rows = algo::resolve_contacts(&model, &model.contacts).unwrap();
        let p = build(&model, &rows, Function::Rnea);
        let mut it = p.compile();
        let x = [0.3, -0.2, 0.9, 0.1, 0.5, -0.7, 1.1, 0.2, -0.4];
        it.run(&x);
        let mut ws = Workspace::<f64>::new(&model);
        let mut tau = [0.0; 3];
        algo::rnea(&model, &mut ws, &x[..3], &x[3..6], Some(&x[6..]), &mut tau);
        for (i, t) in tau.iter().enumerate() {
            assert!(
                (it.output(i) - t).abs() < 1e-13,
                "{} vs {}",
                it.output(i),
                t
            );
        }
    }
}
