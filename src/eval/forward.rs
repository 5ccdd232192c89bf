//! The part of an evaluation that inverts the KKT system: forward contact
//! dynamics, their partials and contracted second order, and the impact
//! map. Where the mass matrix is singular (a model loaded with `massless =
//! "allow"`, a floating root at its Euler-angle singularity) these fields
//! are absent and [`Evaluation::unavailable`](super::Evaluation) names each
//! with the reason; an overflow or an extreme input is still an error.

use super::overflow::{inputs_of, largest_input, non_finite};
use super::{
    EXTREME, EvalError, Forward, ForwardHess, Impact, ImpactHessOut, ImpactPartial, Inputs,
    Inverse, NuPartial, State, rows_of,
};
use nalgebra::DMatrix;
use rbdgen_runtime::{ContactPartials, DynamicsError, ResidualDerivatives};
use std::collections::BTreeMap;

/// What [`forward_and_impact`] found.
#[derive(Default)]
pub(super) struct ForwardOut {
    pub(super) forward: Option<Forward>,
    pub(super) forward_dq: Option<NuPartial>,
    pub(super) forward_dv: Option<NuPartial>,
    pub(super) forward_dtau: Option<NuPartial>,
    pub(super) forward_hess: Option<ForwardHess>,
    pub(super) impact: Option<Impact>,
    pub(super) unavailable: BTreeMap<String, String>,
}

/// The fields that need `H⁻¹`, in output order (`impact` only with contacts).
const NEED_INVERSE: [&str; 6] = [
    "forward",
    "forward_dq",
    "forward_dv",
    "forward_dtau",
    "forward_hess",
    "impact",
];

/// The forward dynamics and, with contacts, the impact map at the inputs.
pub(super) fn forward_and_impact<R: ResidualDerivatives>(
    robot: &mut R,
    inp: &Inputs,
    inv: &Inverse,
    state: &State,
) -> Result<ForwardOut, EvalError> {
    let has_contacts = !robot.contacts().is_empty();
    let mut partials = ContactPartials::for_robot(robot);
    // the KKT system multiplies entries of H and Jc: where their squares
    // overflow, a "singular" verdict is an overflow
    let square_overflows = |m: &DMatrix<f64>| !(m.amax() * m.amax()).is_finite();
    let overflow = square_overflows(&inv.h) || square_overflows(&inv.jc);
    // Ok(reason): the mass matrix is singular, the fields are unavailable
    let kkt = |what: &str, e: DynamicsError| -> Result<String, EvalError> {
        if overflow {
            return Err(non_finite(what.into(), state));
        }
        match largest_input(state, inputs_of(what)) {
            Some((name, value)) if value > EXTREME => Err(EvalError::Extreme {
                source: e,
                name,
                value,
            }),
            _ if matches!(e, DynamicsError::SingularMassMatrix { .. }) => Ok(e.to_string()),
            _ => Err(EvalError::Dynamics(e)),
        }
    };
    if let Err(e) = partials.forward(robot, &inp.q, &inp.v, &inp.tau) {
        let reason = kkt("forward", e)?;
        let absent = NEED_INVERSE
            .iter()
            .filter(|f| has_contacts || **f != "impact");
        let unavailable = absent.map(|f| (f.to_string(), reason.clone())).collect();
        return Ok(ForwardOut {
            unavailable,
            ..ForwardOut::default()
        });
    }
    partials.forward_hess(robot, &inp.gamma_qdd, &inp.gamma_lambda)?;
    let nu = |a: &DMatrix<f64>, b: &DMatrix<f64>| NuPartial {
        qdd: rows_of(a),
        lambda: rows_of(b),
    };
    let mut out = ForwardOut {
        forward: Some(Forward {
            qdd: partials.dynamics.qdd.iter().copied().collect(),
            lambda: partials.dynamics.lambda.iter().copied().collect(),
        }),
        forward_dq: Some(nu(&partials.dqdd_dq, &partials.dlambda_dq)),
        forward_dv: Some(nu(&partials.dqdd_dv, &partials.dlambda_dv)),
        forward_dtau: Some(nu(&partials.dqdd_dtau, &partials.dlambda_dtau)),
        forward_hess: Some(ForwardHess {
            qq: rows_of(&partials.hess_qq),
            qv: rows_of(&partials.hess_qv),
            vv: rows_of(&partials.hess_vv),
            qtau: rows_of(&partials.hess_qtau),
        }),
        ..ForwardOut::default()
    };
    if !has_contacts {
        return Ok(out);
    }
    if let Err(e) = partials.impact(robot, &inp.q, &inp.v) {
        let reason = kkt("impact", e)?;
        out.unavailable.insert("impact".into(), reason);
        return Ok(out);
    }
    partials.impact_hess(robot, &inp.gamma_qdd, &inp.gamma_lambda)?;
    let ip = |a: &DMatrix<f64>, b: &DMatrix<f64>| ImpactPartial {
        v_plus: rows_of(a),
        impulse: rows_of(b),
    };
    out.impact = Some(Impact {
        v_plus: partials.dynamics.v_plus.iter().copied().collect(),
        impulse: partials.dynamics.impulse.iter().copied().collect(),
        dq: ip(&partials.dvplus_dq, &partials.dimpulse_dq),
        dv: ip(&partials.dvplus_dvminus, &partials.dimpulse_dvminus),
        hess: ImpactHessOut {
            qq: rows_of(&partials.impact_hess_qq),
            qv: rows_of(&partials.impact_hess_qv),
        },
    });
    Ok(out)
}
