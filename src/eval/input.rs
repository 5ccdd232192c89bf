//! The state `rbdgen eval` reads: its types, the shape pass that guards
//! the typed one, and the contact selection.

use super::{EvalError, MAX_CONTACTS, MAX_ENTRIES};
use rbdgen_codegen::Model;
use rbdgen_runtime::{Axes, Contact, RootKind};
use serde::de::{DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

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

/// `γ = [γ_qdd; γ_lambda]`, contracting the second-order partials of the
/// forward dynamics (and, with `qdd` weighting `v⁺` and `lambda` weighting
/// `Λ`, of the impact map).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Gamma {
    /// Weights of `qdd`, by coordinate name.
    #[serde(default)]
    pub qdd: BTreeMap<String, f64>,
    /// Weights of `lambda`, one per contact row.
    #[serde(default)]
    pub lambda: Option<Vec<f64>>,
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
    /// The contraction vector of the second-order partials (default 0).
    #[serde(default)]
    pub gamma: Option<Gamma>,
}
/// The contacts of `state` (or the model's sidecar contacts).
///
/// Refuses more than [`MAX_CONTACTS`] contacts, and more contact rows than
/// the model has coordinates, before anything is sized by them.
pub fn contacts_of(model: &Model, state: &State) -> Result<Vec<Contact>, EvalError> {
    let contacts = parse_contacts(model, state)?;
    let rows: usize = contacts.iter().map(|c| c.axes.count()).sum();
    if rows > model.nv() {
        return Err(EvalError::TooManyRows {
            rows,
            nv: model.nv(),
        });
    }
    Ok(contacts)
}

fn parse_contacts(model: &Model, state: &State) -> Result<Vec<Contact>, EvalError> {
    let too_many = |source_name, got| EvalError::TooManyContacts {
        source_name,
        got,
        max: MAX_CONTACTS,
    };
    let Some(specs) = &state.contacts else {
        if model.contacts.len() > MAX_CONTACTS {
            return Err(too_many("the sidecar", model.contacts.len()));
        }
        return Ok(model.contacts.clone());
    };
    if specs.len() > MAX_CONTACTS {
        return Err(too_many("the state's \"contacts\"", specs.len()));
    }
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
/// Parses a state from JSON text.
///
/// A first pass checks the shape serde's derive would let through: the
/// state, `gamma` and each contact must be objects (a derived struct also
/// accepts an array, by position), no object may repeat a key (serde keeps
/// the last), no array or object may exceed [`MAX_ENTRIES`]. The second
/// pass reads the typed [`State`].
pub fn parse_state(text: &str) -> Result<State, EvalError> {
    let mut de = serde_json::Deserializer::from_str(text);
    Shape {
        path: String::new(),
        kind: Kind::State,
    }
    .deserialize(&mut de)
    .and_then(|()| de.end())
    .map_err(EvalError::Structure)?;
    Ok(serde_json::from_str(text)?)
}

/// What a JSON value in the state must be.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// The state: an object.
    State,
    /// `gamma`: an object.
    Gamma,
    /// `contacts`: an array of objects.
    Contacts,
    /// One contact: an object.
    Contact,
    /// Anything (its type is checked by the typed pass).
    Any,
}

impl Kind {
    fn object_of(self) -> Option<&'static str> {
        match self {
            Kind::State => Some(
                "an object keyed by field name (\"q\", \"v\", \"a\", \"tau\", \"mu\", \"contacts\", \"lambda\", \"pi\", \"gamma\"), e.g. {\"q\": {\"joint\": 0.1}}: values are never taken by position",
            ),
            Kind::Gamma => Some(
                "an object with \"qdd\" (coordinate name -> number) and \"lambda\" (one number per contact row)",
            ),
            Kind::Contact => Some(
                "an object with \"link\" and optional \"name\", \"point\" ([x, y, z]), \"axes\" (e.g. \"xyz\")",
            ),
            Kind::Contacts | Kind::Any => None,
        }
    }
}

/// The shape pass: a `DeserializeSeed` that reads any JSON value, checking
/// objects and arrays against [`Kind`] and the limits.
struct Shape {
    /// JSON path of the value (`""` for the state).
    path: String,
    kind: Kind,
}

impl Shape {
    fn name(&self) -> String {
        if self.path.is_empty() {
            "the state".into()
        } else {
            format!("\"{}\"", self.path)
        }
    }
    fn child(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }
    fn too_many<E: serde::de::Error>(&self) -> E {
        E::custom(format!(
            "{} has more than {MAX_ENTRIES} entries; no state needs that many",
            self.name()
        ))
    }
}

impl<'de> DeserializeSeed<'de> for Shape {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Shape {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        if let Some(want) = self.kind.object_of() {
            return Err(serde::de::Error::custom(format!(
                "{} is a JSON array; it must be {want}",
                self.name()
            )));
        }
        let mut i = 0usize;
        loop {
            let kind = if self.kind == Kind::Contacts {
                Kind::Contact
            } else {
                Kind::Any
            };
            let child = Shape {
                path: format!("{}[{i}]", self.path),
                kind,
            };
            if seq.next_element_seed(child)?.is_none() {
                return Ok(());
            }
            i += 1;
            if i > MAX_ENTRIES {
                return Err(self.too_many());
            }
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = BTreeSet::new();
        while let Some(key) = map.next_key::<String>()? {
            let kind = match (self.kind, key.as_str()) {
                (Kind::State, "gamma") => Kind::Gamma,
                (Kind::State, "contacts") => Kind::Contacts,
                _ => Kind::Any,
            };
            let child = Shape {
                path: self.child(&key),
                kind,
            };
            if seen.contains(&key) {
                return Err(serde::de::Error::custom(format!(
                    "{} has the key '{key}' twice; give each key once",
                    self.name()
                )));
            }
            map.next_value_seed(child)?;
            seen.insert(key);
            if seen.len() > MAX_ENTRIES {
                return Err(self.too_many());
            }
        }
        Ok(())
    }
}
