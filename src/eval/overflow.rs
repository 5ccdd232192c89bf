//! Overflow in `rbdgen eval`'s results: which output is not finite, which
//! inputs it depends on, and the largest of them.

use super::{EvalError, Evaluation, State};
use crate::finite::non_finite_path;

/// `Err(NonFinite)` naming the first non-finite number of `out` (its JSON
/// path, keys in sorted order) and the largest input it depends on.
pub fn check_finite(out: &Evaluation, state: &State) -> Result<(), EvalError> {
    // serde_json writes a non-finite f64 as `null`, and an `Evaluation` has
    // no other null (absent fields are skipped)
    let value = serde_json::to_value(out).map_err(EvalError::Json)?;
    match non_finite_path(&value) {
        Some(path) => Err(non_finite(path, state)),
        None => Ok(()),
    }
}
/// The inputs an output field (by JSON path) depends on.
pub(super) fn inputs_of(path: &str) -> &'static [&'static str] {
    let top = path.split(['.', '[']).next().unwrap_or("");
    match top {
        "rnea" | "rnea_dq" | "rnea_dv" => &["q", "v", "a"],
        "mass_matrix" => &["q"],
        "contact_jacobian" => &["q", "contacts"],
        "contact_drift" => &["q", "v", "contacts"],
        "mrneac" | "mrneac_grad" | "mrneac_hess" => {
            &["q", "v", "a", "lambda", "mu", "pi", "contacts"]
        }
        "forward" | "forward_dq" | "forward_dv" | "forward_dtau" => &["q", "v", "tau", "contacts"],
        "forward_hess" => &["q", "v", "tau", "gamma", "contacts"],
        "impact" if path.starts_with("impact.hess") => &["q", "v", "gamma", "contacts"],
        "impact" => &["q", "v", "contacts"],
        _ => &[
            "q", "v", "a", "tau", "mu", "lambda", "pi", "gamma", "contacts",
        ],
    }
}

/// The input entry of largest magnitude among `fields` (`None` if all 0).
pub(super) fn largest_input(state: &State, fields: &[&str]) -> Option<(String, f64)> {
    let mut best: Option<(String, f64)> = None;
    let mut see = |name: String, x: f64| {
        if x != 0.0 && best.as_ref().is_none_or(|b| x.abs() > b.1) {
            best = Some((name, x.abs()));
        }
    };
    let by_name = |field: &str| match field {
        "q" => Some(&state.q),
        "v" => Some(&state.v),
        "a" => Some(&state.a),
        "tau" => Some(&state.tau),
        "mu" => Some(&state.mu),
        _ => None,
    };
    for &f in fields {
        if let Some(map) = by_name(f) {
            map.iter().for_each(|(k, &x)| see(format!("{f}.{k}"), x));
        }
        let rows = match f {
            "lambda" => state.lambda.as_deref(),
            "pi" => state.pi.as_deref(),
            _ => None,
        };
        for (i, &x) in rows.unwrap_or_default().iter().enumerate() {
            see(format!("{f}[{i}]"), x);
        }
        if let ("contacts", Some(cs)) = (f, &state.contacts) {
            for (i, c) in cs.iter().enumerate() {
                for (j, &x) in c.point.unwrap_or_default().iter().enumerate() {
                    see(format!("contacts[{i}].point[{j}]"), x);
                }
            }
        }
        if let ("gamma", Some(g)) = (f, &state.gamma) {
            g.qdd
                .iter()
                .for_each(|(k, &x)| see(format!("gamma.qdd.{k}"), x));
            for (i, &x) in g.lambda.as_deref().unwrap_or_default().iter().enumerate() {
                see(format!("gamma.lambda[{i}]"), x);
            }
        }
    }
    best
}

pub(super) fn non_finite(path: String, state: &State) -> EvalError {
    let fields = inputs_of(&path);
    let hint = match largest_input(state, fields) {
        Some((name, x)) => {
            format!("reduce their magnitudes (the largest is |{name}| = {x:e})")
        }
        None => "every one of them is 0, so the model's own masses, lengths or inertias overflow: check them".into(),
    };
    EvalError::NonFinite {
        path,
        inputs: fields.join(", "),
        hint,
    }
}
