//! `rbdgen eval`: every quantity of the dynamics core at one state, as JSON,
//! for cross-checking against other libraries.
//!
//! Input (`STATE.json`): `"q"`, `"v"`, `"a"`, `"tau"`, `"mu"` map coordinate
//! names to numbers (missing names are 0, unknown names are an error);
//! `"contacts"` lists `{"link", "point", "axes"}` (default: the sidecar's
//! contacts); `"lambda"`, `"pi"` have one entry per contact row (default 0);
//! `"gamma": {"qdd": {name: number}, "lambda": [...]}` contracts the
//! second-order partials of the forward dynamics and the impact map.
//!
//! Input bounds (a hostile state can ask for nothing unbounded): the state
//! must be a JSON object keyed by field name (never read by position), no
//! object may repeat a key, no array or object may hold more than
//! [`MAX_ENTRIES`] entries, at most [`MAX_CONTACTS`] contacts are evaluated
//! (the state's or the sidecar's) and their rows may not outnumber the
//! coordinates (such rows can never be independent). Output: every number
//! of an [`Evaluation`] is finite, or evaluation fails with
//! [`EvalError::NonFinite`] naming the first quantity that overflowed and
//! the largest input it depends on. Where the mass matrix is singular (a
//! model loaded with `massless = "allow"`) the fields that invert it are
//! absent and [`Evaluation::unavailable`] names each with the reason.

use nalgebra::DMatrix;
use rbdgen_codegen::{ContactError, GenericRobot, Model};
use rbdgen_runtime::{
    ContactSubset, DynamicsError, MrneacArgs, MrneacGrad, MrneacHess, ResidualDerivatives,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

mod forward;
mod input;
mod overflow;

pub use input::{ContactSpec, Gamma, State, contacts_of, parse_state};
pub use overflow::check_finite;
use overflow::non_finite;

/// Most contacts one evaluation takes (the state's `contacts` or the
/// sidecar's): each adds rows to dense `rows x rows` and `nv x rows` blocks.
pub const MAX_CONTACTS: usize = 256;

/// Input magnitude above which a failed KKT solve is blamed on rounding
/// (an f64 position of 1e15 m is resolved to 0.125 m).
pub const EXTREME: f64 = 1e15;

/// Most entries of any one JSON array or object in a state.
pub const MAX_ENTRIES: usize = 1 << 20;

/// The forward contact dynamics solution.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Forward {
    /// Joint accelerations.
    pub qdd: Vec<f64>,
    /// Contact forces (world axes, contact-then-axis order).
    pub lambda: Vec<f64>,
}

/// The gradient of mRNEAc.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GradOut {
    /// `∂s/∂q`.
    pub q: Vec<f64>,
    /// `∂s/∂v`.
    pub v: Vec<f64>,
    /// `∂s/∂a`.
    pub a: Vec<f64>,
    /// `∂s/∂lambda`, one per contact row.
    pub lambda: Vec<f64>,
}

/// Hessian blocks of mRNEAc, as rows.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct HessOut {
    /// `∂²s/∂q²`.
    pub qq: Vec<Vec<f64>>,
    /// `∂²s/∂q∂v`: rows q, columns v.
    pub qv: Vec<Vec<f64>>,
    /// `∂²s/∂v²`.
    pub vv: Vec<Vec<f64>>,
    /// `∂²s/∂q∂a`: rows q, columns a.
    pub qa: Vec<Vec<f64>>,
    /// `∂²s/∂q∂lambda`: rows q, columns contact rows.
    pub qlambda: Vec<Vec<f64>>,
}

/// Partials of `qdd` and `lambda` with respect to one variable, as rows.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct NuPartial {
    /// `∂qdd/∂z` (nv × nv).
    pub qdd: Vec<Vec<f64>>,
    /// `∂lambda/∂z` (rows × nv).
    pub lambda: Vec<Vec<f64>>,
}

/// `γᵀ ∂²[qdd; lambda]/∂z∂y`, as rows.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ForwardHess {
    /// q–q block.
    pub qq: Vec<Vec<f64>>,
    /// q–v block (rows q).
    pub qv: Vec<Vec<f64>>,
    /// v–v block.
    pub vv: Vec<Vec<f64>>,
    /// q–tau block (rows q); v–tau and tau–tau are zero.
    pub qtau: Vec<Vec<f64>>,
}

/// The impact map at the state (`v` is the pre-impact velocity).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Impact {
    /// Post-impact velocity.
    pub v_plus: Vec<f64>,
    /// Contact impulse (world axes, contact-then-axis order).
    pub impulse: Vec<f64>,
    /// `∂v⁺/∂q` (rows v⁺), `∂Λ/∂q`.
    pub dq: ImpactPartial,
    /// `∂v⁺/∂v⁻`, `∂Λ/∂v⁻`.
    pub dv: ImpactPartial,
    /// `γᵀ ∂²[v⁺; Λ]`: `qq` and `qv` (rows q, columns v⁻); `vv` is zero.
    pub hess: ImpactHessOut,
}

/// Partials of the impact map with respect to one variable.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ImpactPartial {
    /// Of `v⁺` (nv × nv).
    pub v_plus: Vec<Vec<f64>>,
    /// Of `Λ` (rows × nv).
    pub impulse: Vec<Vec<f64>>,
}

/// Contracted second-order partials of the impact map.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ImpactHessOut {
    /// q–q block.
    pub qq: Vec<Vec<f64>>,
    /// q–v⁻ block (rows q).
    pub qv: Vec<Vec<f64>>,
}

/// What `rbdgen eval` prints.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Evaluation {
    /// Coordinate names: the order of every vector and matrix below.
    pub coords: Vec<String>,
    /// `RNEA(q, v, a)`.
    pub rnea: Vec<f64>,
    /// `H(q)`, as rows.
    pub mass_matrix: Vec<Vec<f64>>,
    /// `Jc(q)`, as rows (contact rows × coords); present with contacts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_jacobian: Option<Vec<Vec<f64>>>,
    /// `Jċ v`; present with contacts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_drift: Option<Vec<f64>>,
    /// `muᵀ (RNEA - Jcᵀ lambda) + piᵀ (Jc a + drift)`.
    pub mrneac: f64,
    /// KKT solution for the given `tau`; absent where `H` is singular.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward: Option<Forward>,
    /// `∂tau/∂q` (rows tau, columns coords).
    pub rnea_dq: Vec<Vec<f64>>,
    /// `∂tau/∂v` (rows tau, columns coords).
    pub rnea_dv: Vec<Vec<f64>>,
    /// The gradient of mRNEAc.
    pub mrneac_grad: GradOut,
    /// The Hessian blocks of mRNEAc.
    pub mrneac_hess: HessOut,
    /// `∂[qdd; lambda]/∂q` of the forward dynamics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward_dq: Option<NuPartial>,
    /// `∂[qdd; lambda]/∂v`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward_dv: Option<NuPartial>,
    /// `∂[qdd; lambda]/∂tau`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward_dtau: Option<NuPartial>,
    /// `γᵀ ∂²[qdd; lambda]` (the paper's way) for the input's `gamma`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward_hess: Option<ForwardHess>,
    /// The impact map and its partials; present with contacts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact: Option<Impact>,
    /// The fields absent because they cannot be formed at this state (the
    /// ones that invert a singular mass matrix: `forward`, `forward_dq`,
    /// `forward_dv`, `forward_dtau`, `forward_hess`, `impact`), each with
    /// why; absent when every field is present.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub unavailable: BTreeMap<String, String>,
}

/// Why a state could not be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The input is not JSON, or not of the state's shape (an array where
    /// an object is needed, a key given twice, too many entries).
    #[error("input is not a valid state: {0}")]
    Structure(serde_json::Error),
    /// More contacts than [`MAX_CONTACTS`].
    #[error(
        "{source_name} lists {got} contacts; at most {max} can be evaluated at once: list fewer (the state's \"contacts\" selects which)"
    )]
    TooManyContacts {
        /// Where the contacts come from (the state or the sidecar).
        source_name: &'static str,
        /// Contacts given.
        got: usize,
        /// The limit.
        max: usize,
    },
    /// More contact rows than coordinates: never independent.
    #[error(
        "the contacts have {rows} rows but the model has only {nv} coordinates, so they cannot be independent (the KKT system would be singular): select at most {nv} rows with the state's \"contacts\" (fewer contacts, or fewer \"axes\" per contact)"
    )]
    TooManyRows {
        /// Contact rows.
        rows: usize,
        /// Coordinates.
        nv: usize,
    },
    /// A model without coordinates (every joint fixed, fixed root).
    #[error(
        "robot '{robot}' has no coordinates (every joint is fixed and the root is fixed): there is nothing to evaluate; give a model with a revolute, continuous or prismatic joint, or a planar or floating root (--root)"
    )]
    NoCoordinates {
        /// The robot's name.
        robot: String,
    },
    /// An output overflowed.
    #[error("'{path}' is not finite (overflow) at this state; it depends on {inputs}: {hint}")]
    NonFinite {
        /// JSON path of the first non-finite output number.
        path: String,
        /// The inputs it depends on, comma-separated.
        inputs: String,
        /// What to reduce.
        hint: String,
    },
    /// The input is not valid JSON of the expected shape.
    #[error(
        "input is not a valid state: {0}; expected an object with \"q\", \"v\", \"a\", \"tau\", \"mu\" (name -> number), \"contacts\", \"lambda\", \"pi\", \"gamma\""
    )]
    Json(#[from] serde_json::Error),
    /// A name that is not a coordinate.
    #[error(
        "\"{field}\" names coordinate '{name}', which the model does not have; coordinates are: {known}"
    )]
    UnknownCoordinate {
        /// The field.
        field: &'static str,
        /// The unknown name.
        name: String,
        /// The coordinate names, comma-separated.
        known: String,
    },
    /// A per-row array of the wrong length.
    #[error(
        "\"{field}\" has {got} entries but the contacts have {expected} rows (contact-then-axis order); give one number per row"
    )]
    WrongLength {
        /// The field.
        field: &'static str,
        /// Rows expected.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// Invalid axes in an input contact.
    #[error("contact on link '{link}': {source}")]
    Axes {
        /// The link.
        link: String,
        /// The axes error.
        source: rbdgen_runtime::AxesError,
    },
    /// A non-finite contact point.
    #[error("contact on link '{link}': point is not finite; give three finite numbers")]
    Point {
        /// The link.
        link: String,
    },
    /// An input contact names an unknown link.
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// An input contact is not among a generated robot's contacts.
    #[error(transparent)]
    Subset(#[from] rbdgen_runtime::SubsetError),
    /// `--robot` names no generated robot.
    #[error("no generated robot named '{name}'; the robots compiled from models/ are: {known}")]
    UnknownRobot {
        /// The name given.
        name: String,
        /// The generated robots.
        known: String,
    },
    /// `gamma` of the wrong length.
    #[error(transparent)]
    Gamma(#[from] rbdgen_runtime::GammaError),
    /// The KKT system could not be solved at an input so large that f64
    /// rounding dominates.
    #[error(
        "forward dynamics: {source}; but |{name}| = {value:e} is beyond what f64 resolves (rounding dominates above {EXTREME:e}): reduce it"
    )]
    Extreme {
        /// The solver's verdict.
        source: DynamicsError,
        /// The input of largest magnitude.
        name: String,
        /// Its magnitude.
        value: f64,
    },
    /// The KKT system could not be solved.
    #[error("forward dynamics: {0}")]
    Dynamics(#[from] DynamicsError),
}

fn vector(
    coords: &[String],
    field: &'static str,
    map: &BTreeMap<String, f64>,
) -> Result<Vec<f64>, EvalError> {
    let mut out = vec![0.0; coords.len()];
    for (name, &val) in map {
        let i =
            coords
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| EvalError::UnknownCoordinate {
                    field,
                    name: name.clone(),
                    known: coords.join(", "),
                })?;
        out[i] = val;
    }
    Ok(out)
}

fn rows_of(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

/// Evaluates every quantity at `state` with the generic backend (the model
/// must have at least one coordinate).
pub fn evaluate(model: &Model, state: &State) -> Result<Evaluation, EvalError> {
    if model.nv() == 0 {
        return Err(EvalError::NoCoordinates {
            robot: model.name.clone(),
        });
    }
    let contacts = contacts_of(model, state)?;
    let mut robot = GenericRobot::with_contacts(model.clone(), contacts)?;
    evaluate_with(&mut robot, state)
}

/// Evaluates every quantity at `state` with the generated robot `name`
/// (compiled from `models/`); the state's contacts (default: all of the
/// sidecar's) must be among the robot's compiled contacts.
pub fn evaluate_generated(name: &str, state: &State) -> Result<Evaluation, EvalError> {
    let shipped = crate::robots::find(name).ok_or_else(|| EvalError::UnknownRobot {
        name: name.to_string(),
        known: crate::robots::names(),
    })?;
    let model = crate::robots::model(shipped);
    let contacts = contacts_of(&model, state)?;
    with_robot!(name, |robot| {
        let mut sub = ContactSubset::new(robot, &contacts)?;
        evaluate_with(&mut sub, state)
    })
    .expect("every shipped model is generated")
}

/// Evaluates every quantity at `state` with any robot (its active contacts
/// are the ones evaluated). Where the mass matrix is singular the fields
/// that invert it are absent and [`Evaluation::unavailable`] says why.
pub fn evaluate_with<R: ResidualDerivatives>(
    robot: &mut R,
    state: &State,
) -> Result<Evaluation, EvalError> {
    let has_contacts = !robot.contacts().is_empty();
    let inp = inputs(robot, state)?;
    let inv = inverse(robot, &inp);
    // overflow so far is reported as such, not as a singular KKT system
    inv.check_finite(state)?;
    let fwd = forward::forward_and_impact(robot, &inp, &inv, state)?;
    let out = Evaluation {
        coords: inp.coords,
        rnea: inv.rnea,
        mass_matrix: rows_of(&inv.h),
        contact_jacobian: has_contacts.then(|| rows_of(&inv.jc)),
        contact_drift: has_contacts.then_some(inv.drift),
        mrneac: inv.mrneac,
        forward: fwd.forward,
        rnea_dq: rows_of(&inv.dq),
        rnea_dv: rows_of(&inv.dv),
        mrneac_grad: inv.grad,
        mrneac_hess: HessOut {
            qq: rows_of(&inv.blocks[0]),
            qv: rows_of(&inv.blocks[1]),
            vv: rows_of(&inv.blocks[2]),
            qa: rows_of(&inv.blocks[3]),
            qlambda: rows_of(&inv.ql),
        },
        forward_dq: fwd.forward_dq,
        forward_dv: fwd.forward_dv,
        forward_dtau: fwd.forward_dtau,
        forward_hess: fwd.forward_hess,
        impact: fwd.impact,
        unavailable: fwd.unavailable,
    };
    check_finite(&out, state)?;
    Ok(out)
}

/// The state as the robot's vectors, in coordinate order.
struct Inputs {
    coords: Vec<String>,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
    mu: Vec<f64>,
    lambda: Vec<f64>,
    pi: Vec<f64>,
    gamma_qdd: Vec<f64>,
    gamma_lambda: Vec<f64>,
}

/// Reads `state` against the robot's coordinates and contact rows.
fn inputs<R: ResidualDerivatives>(robot: &R, state: &State) -> Result<Inputs, EvalError> {
    let n = robot.nv();
    let rows = robot.contact_rows();
    let coords: Vec<String> = (0..n)
        .map(|i| robot.coordinate_name(i).to_string())
        .collect();
    let per_row = |field: &'static str, x: &Option<Vec<f64>>| match x {
        None => Ok(vec![0.0; rows]),
        Some(x) if x.len() == rows => Ok(x.clone()),
        Some(x) => Err(EvalError::WrongLength {
            field,
            expected: rows,
            got: x.len(),
        }),
    };
    let gamma = state.gamma.clone().unwrap_or_default();
    Ok(Inputs {
        q: vector(&coords, "q", &state.q)?,
        v: vector(&coords, "v", &state.v)?,
        a: vector(&coords, "a", &state.a)?,
        tau: vector(&coords, "tau", &state.tau)?,
        mu: vector(&coords, "mu", &state.mu)?,
        lambda: per_row("lambda", &state.lambda)?,
        pi: per_row("pi", &state.pi)?,
        gamma_qdd: vector(&coords, "gamma.qdd", &gamma.qdd)?,
        gamma_lambda: gamma.lambda.unwrap_or_else(|| vec![0.0; rows]),
        coords,
    })
}

/// What needs no inverse of the mass matrix: inverse dynamics, `H`, the
/// contact kinematics, mRNEAc and their derivatives.
struct Inverse {
    rnea: Vec<f64>,
    h: DMatrix<f64>,
    jc: DMatrix<f64>,
    drift: Vec<f64>,
    mrneac: f64,
    dq: DMatrix<f64>,
    dv: DMatrix<f64>,
    grad: GradOut,
    /// mRNEAc's Hessian blocks `qq`, `qv`, `vv`, `qa`.
    blocks: Vec<DMatrix<f64>>,
    ql: DMatrix<f64>,
}

fn inverse<R: ResidualDerivatives>(robot: &mut R, inp: &Inputs) -> Inverse {
    let (n, rows) = (robot.nv(), robot.contact_rows());
    let (q, v, a) = (&inp.q[..], &inp.v[..], &inp.a[..]);
    let mut rnea = vec![0.0; n];
    robot.rnea(q, v, a, &mut rnea);
    let mut h = DMatrix::zeros(n, n);
    robot.mass_matrix(q, h.as_view_mut());
    let mut jc = DMatrix::zeros(rows, n);
    robot.contact_jacobian(q, jc.as_view_mut());
    let mut drift = vec![0.0; rows];
    robot.contact_drift(q, v, &mut drift);
    let mrneac = robot.mrneac(q, v, a, &inp.lambda, &inp.mu, &inp.pi);
    let mut dq = DMatrix::zeros(n, n);
    let mut dv = DMatrix::zeros(n, n);
    robot.rnea_derivatives(q, v, a, dq.as_view_mut(), dv.as_view_mut());
    let args = MrneacArgs {
        q,
        v,
        a,
        lambda: &inp.lambda,
        mu: &inp.mu,
        pi: &inp.pi,
    };
    let mut grad = GradOut {
        q: vec![0.0; n],
        v: vec![0.0; n],
        a: vec![0.0; n],
        lambda: vec![0.0; rows],
    };
    robot.mrneac_grad(
        args,
        MrneacGrad {
            q: &mut grad.q,
            v: &mut grad.v,
            a: &mut grad.a,
            lambda: &mut grad.lambda,
        },
    );
    let mut blocks: Vec<DMatrix<f64>> = (0..4).map(|_| DMatrix::zeros(n, n)).collect();
    let mut ql = DMatrix::zeros(n, rows);
    if let [qq, qv, vv, qa] = &mut blocks[..] {
        robot.mrneac_hess(
            args,
            MrneacHess {
                qq: qq.as_view_mut(),
                qv: qv.as_view_mut(),
                vv: vv.as_view_mut(),
                qa: qa.as_view_mut(),
                qlambda: ql.as_view_mut(),
            },
        );
    }
    Inverse {
        rnea,
        h,
        jc,
        drift,
        mrneac,
        dq,
        dv,
        grad,
        blocks,
        ql,
    }
}

impl Inverse {
    /// The first output that overflowed, as [`EvalError::NonFinite`].
    fn check_finite(&self, state: &State) -> Result<(), EvalError> {
        let computed: [(&str, &[f64]); 12] = [
            ("contact_drift", &self.drift),
            ("contact_jacobian", self.jc.as_slice()),
            ("mass_matrix", self.h.as_slice()),
            ("mrneac", std::slice::from_ref(&self.mrneac)),
            ("mrneac_grad", &self.grad.q),
            ("mrneac_grad", &self.grad.v),
            ("mrneac_grad", &self.grad.a),
            ("mrneac_grad", &self.grad.lambda),
            ("mrneac_hess", self.ql.as_slice()),
            ("rnea", &self.rnea),
            ("rnea_dq", self.dq.as_slice()),
            ("rnea_dv", self.dv.as_slice()),
        ];
        if let Some((name, _)) = computed
            .iter()
            .find(|(_, xs)| xs.iter().any(|x| !x.is_finite()))
        {
            return Err(non_finite(name.to_string(), state));
        }
        if !self.blocks.iter().all(|b| b.iter().all(|x| x.is_finite())) {
            return Err(non_finite("mrneac_hess".into(), state));
        }
        Ok(())
    }
}

/// What a reader of the output should know (the absent fields and why),
/// one `note:` line each; empty when every field is present.
pub fn notes(ev: &Evaluation) -> String {
    ev.unavailable
        .iter()
        .map(|(field, why)| format!("note: \"{field}\" is unavailable: {why}\n"))
        .collect()
}
