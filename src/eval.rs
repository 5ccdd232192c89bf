//! `rbdgen eval`: every quantity of the dynamics core at one state, as JSON,
//! for cross-checking against other libraries.
//!
//! Input (`STATE.json`): `"q"`, `"v"`, `"a"`, `"tau"`, `"mu"` map coordinate
//! names to numbers (missing names are 0, unknown names are an error);
//! `"contacts"` lists `{"link", "point", "axes"}` (default: the sidecar's
//! contacts); `"lambda"`, `"pi"` have one entry per contact row (default 0).

use nalgebra::DMatrix;
use rbdgen_codegen::{ContactError, GenericRobot, Model};
use rbdgen_runtime::{Axes, Contact, ContactDynamics, DynamicsError, Robot, RootKind};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One contact of the input.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Optional name (default: the link name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The link the point is fixed in.
    pub link: String,
    /// The point in the link frame (default origin).
    #[serde(default)]
    pub point: Option<[f64; 3]>,
    /// Constrained world axes (default `"xz"` on a planar root, else `"xyz"`).
    #[serde(default)]
    pub axes: Option<String>,
}

/// The input state.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// Positions by coordinate name.
    #[serde(default)]
    pub q: BTreeMap<String, f64>,
    /// Velocities by coordinate name.
    #[serde(default)]
    pub v: BTreeMap<String, f64>,
    /// Accelerations by coordinate name.
    #[serde(default)]
    pub a: BTreeMap<String, f64>,
    /// Generalized forces on every coordinate, by name.
    #[serde(default)]
    pub tau: BTreeMap<String, f64>,
    /// mRNEAc's multiplier on the inverse-dynamics residual, by name.
    #[serde(default)]
    pub mu: BTreeMap<String, f64>,
    /// Active contacts (default: the sidecar's).
    #[serde(default)]
    pub contacts: Option<Vec<ContactSpec>>,
    /// Contact forces, one per contact row.
    #[serde(default)]
    pub lambda: Option<Vec<f64>>,
    /// mRNEAc's multiplier on the contact accelerations, one per contact row.
    #[serde(default)]
    pub pi: Option<Vec<f64>>,
}

/// The forward contact dynamics solution.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Forward {
    /// Joint accelerations.
    pub qdd: Vec<f64>,
    /// Contact forces (world axes, contact-then-axis order).
    pub lambda: Vec<f64>,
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
    /// KKT solution for the given `tau`.
    pub forward: Forward,
}

/// Why a state could not be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The input is not valid JSON of the expected shape.
    #[error(
        "input is not a valid state: {0}; expected an object with \"q\", \"v\", \"a\", \"tau\", \"mu\" (name -> number), \"contacts\", \"lambda\", \"pi\""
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
    /// The KKT system could not be solved.
    #[error("forward dynamics: {0}")]
    Dynamics(#[from] DynamicsError),
}

fn vector(
    model: &Model,
    field: &'static str,
    map: &BTreeMap<String, f64>,
) -> Result<Vec<f64>, EvalError> {
    let mut out = vec![0.0; model.nv()];
    for (name, &val) in map {
        let i = model
            .coordinate_index(name)
            .ok_or_else(|| EvalError::UnknownCoordinate {
                field,
                name: name.clone(),
                known: model
                    .bodies
                    .iter()
                    .map(|b| b.joint_name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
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

/// The contacts of `state` (or the model's sidecar contacts).
pub fn contacts_of(model: &Model, state: &State) -> Result<Vec<Contact>, EvalError> {
    let Some(specs) = &state.contacts else {
        return Ok(model.contacts.clone());
    };
    specs
        .iter()
        .map(|c| {
            let default_axes = if model.root == RootKind::Planar {
                "xz"
            } else {
                "xyz"
            };
            let axes =
                Axes::parse(c.axes.as_deref().unwrap_or(default_axes)).map_err(|source| {
                    EvalError::Axes {
                        link: c.link.clone(),
                        source,
                    }
                })?;
            let point = c.point.unwrap_or([0.0; 3]);
            if point.iter().any(|x| !x.is_finite()) {
                return Err(EvalError::Point {
                    link: c.link.clone(),
                });
            }
            Ok(Contact {
                name: c.name.clone().unwrap_or_else(|| c.link.clone()),
                link: c.link.clone(),
                point,
                axes,
            })
        })
        .collect()
}

/// Evaluates every quantity at `state` with the generic backend.
pub fn evaluate(model: &Model, state: &State) -> Result<Evaluation, EvalError> {
    let contacts = contacts_of(model, state)?;
    let has_contacts = !contacts.is_empty();
    let mut robot = GenericRobot::with_contacts(model.clone(), contacts)?;
    let n = robot.nv();
    let rows = robot.contact_rows();
    let q = vector(model, "q", &state.q)?;
    let v = vector(model, "v", &state.v)?;
    let a = vector(model, "a", &state.a)?;
    let tau = vector(model, "tau", &state.tau)?;
    let mu = vector(model, "mu", &state.mu)?;
    let per_row = |field: &'static str, x: &Option<Vec<f64>>| match x {
        None => Ok(vec![0.0; rows]),
        Some(x) if x.len() == rows => Ok(x.clone()),
        Some(x) => Err(EvalError::WrongLength {
            field,
            expected: rows,
            got: x.len(),
        }),
    };
    let lambda = per_row("lambda", &state.lambda)?;
    let pi = per_row("pi", &state.pi)?;

    let mut rnea = vec![0.0; n];
    robot.rnea(&q, &v, &a, &mut rnea);
    let mut h = DMatrix::zeros(n, n);
    robot.mass_matrix(&q, h.as_view_mut());
    let mut jc = DMatrix::zeros(rows, n);
    robot.contact_jacobian(&q, jc.as_view_mut());
    let mut drift = vec![0.0; rows];
    robot.contact_drift(&q, &v, &mut drift);
    let mrneac = robot.mrneac(&q, &v, &a, &lambda, &mu, &pi);
    let mut dynamics = ContactDynamics::for_robot(&robot);
    dynamics.forward(&mut robot, &q, &v, &tau)?;

    Ok(Evaluation {
        coords: (0..n)
            .map(|i| robot.coordinate_name(i).to_string())
            .collect(),
        rnea,
        mass_matrix: rows_of(&h),
        contact_jacobian: has_contacts.then(|| rows_of(&jc)),
        contact_drift: has_contacts.then_some(drift),
        mrneac,
        forward: Forward {
            qdd: dynamics.qdd.iter().copied().collect(),
            lambda: dynamics.lambda.iter().copied().collect(),
        },
    })
}

/// Parses a state from JSON text.
pub fn parse_state(text: &str) -> Result<State, EvalError> {
    Ok(serde_json::from_str(text)?)
}
