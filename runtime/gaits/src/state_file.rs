//! State files: `{"q": {name: value}, "v": {name: value}}` → `x = [q; q̇]`
//! in a robot's coordinate order, the one reader of the CLI, the gait files
//! (`initial.state`) and [`crate::problems::anymal::standing_state`].
//!
//! `q` names every coordinate; a coordinate absent from `v` has velocity 0.
//! The file is bounded ([`MAX_STATE_BYTES`], [`MAX_STATE_ENTRIES`] per
//! object) and read in one pass that accepts objects only (never values by
//! position), no repeated key, no key but `q` and `v`, and finite numbers
//! only; every refusal is a [`StateFileError`] naming the file, the line,
//! the key and the coordinate.

use serde::de::{DeserializeSeed, MapAccess, SeqAccess, Visitor};
use std::cell::RefCell;
use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest state file read (bytes).
pub const MAX_STATE_BYTES: u64 = 1 << 20;

/// The most entries an object of a state file may have.
pub const MAX_STATE_ENTRIES: usize = 1 << 12;

/// The shape of a state file, for fixes.
const SHAPE: &str = "write {\"q\": {coordinate: number, ...}, \"v\": {coordinate: number, ...}}";

/// Why a state file cannot be used: the file, the line (where there is
/// one) and the [`StateProblem`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {problem}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct StateFileError {
    /// The state file.
    pub file: PathBuf,
    /// The line of the problem (1-based), if it has one.
    pub line: Option<usize>,
    /// What is wrong, with the fix.
    pub problem: StateProblem,
}

/// What is wrong with a state file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateProblem {
    /// The file cannot be read.
    #[error("cannot read it ({0}); give the path of a state file")]
    Read(String),
    /// Not a regular file, or over [`MAX_STATE_BYTES`].
    #[error("not a regular file of at most {max} bytes; a state file is a few kilobytes")]
    TooLarge {
        /// The limit (bytes).
        max: u64,
    },
    /// Not JSON.
    #[error("not JSON ({0}); {SHAPE}")]
    Syntax(String),
    /// A value that must be an object is not.
    #[error(
        "{key} is {found}; it must be an object keyed by name ({SHAPE}): values are never taken by position"
    )]
    NotAnObject {
        /// `the state`, `"q"` or `"v"`.
        key: String,
        /// What it is (`an array`, `a number`, …).
        found: String,
    },
    /// An object gives a key twice.
    #[error("{key} has the key \"{name}\" twice; give each key once")]
    Repeated {
        /// The object.
        key: String,
        /// The repeated key.
        name: String,
    },
    /// An object has more than [`MAX_STATE_ENTRIES`] entries.
    #[error("{key} has more than {max} entries; a state has one per coordinate")]
    TooMany {
        /// The object.
        key: String,
        /// The limit.
        max: usize,
    },
    /// A key other than `q` and `v`.
    #[error("the state has the key \"{0}\"; a state file gives only \"q\" and \"v\"")]
    Extra(String),
    /// A value that is not a finite number.
    #[error("\"{field}\".{name} is {found}; it must be a finite number")]
    NotANumber {
        /// `q` or `v`.
        field: &'static str,
        /// The coordinate.
        name: String,
        /// What it is.
        found: String,
    },
    /// A name that is not a coordinate of the robot.
    #[error(
        "\"{field}\".{name}: `{name}` is not a coordinate of the robot; its coordinates are {known}"
    )]
    Unknown {
        /// `q` or `v`.
        field: &'static str,
        /// The name.
        name: String,
        /// The robot's coordinates, comma-separated.
        known: String,
    },
    /// No `q`.
    #[error("the state has no \"q\"; {SHAPE}")]
    NoPositions,
    /// A coordinate without a position.
    #[error("\"q\" does not give coordinate `{0}`; a state file gives every position")]
    Missing(String),
}

/// `x = [q; q̇]` of the state text `text` for the coordinates `coords`
/// (`file` names it in errors).
pub fn parse<S: AsRef<str>>(
    text: &str,
    coords: &[S],
    file: &Path,
) -> Result<Vec<f64>, StateFileError> {
    let fail = |line, problem| StateFileError {
        file: file.to_path_buf(),
        line,
        problem,
    };
    let coords: Vec<&str> = coords.iter().map(|c| c.as_ref()).collect();
    let found = RefCell::new(None);
    let seed = Top {
        coords: &coords,
        problem: &found,
    };
    let mut de = serde_json::Deserializer::from_str(text);
    let parsed = seed.deserialize(&mut de).and_then(|x| de.end().map(|()| x));
    let (x, given) = match parsed {
        Ok(v) => v,
        Err(e) => {
            let line = (e.line() > 0).then_some(e.line());
            let problem = found
                .into_inner()
                .unwrap_or_else(|| StateProblem::Syntax(message(&e)));
            return Err(fail(line, problem));
        }
    };
    let Some(given) = given else {
        return Err(fail(None, StateProblem::NoPositions));
    };
    if let Some(i) = given.iter().position(|g| !g) {
        return Err(fail(None, StateProblem::Missing(coords[i].to_string())));
    }
    Ok(x)
}

/// [`parse`] of the file at `path` (a regular file of at most
/// [`MAX_STATE_BYTES`] bytes).
pub fn read<S: AsRef<str>>(path: &Path, coords: &[S]) -> Result<Vec<f64>, StateFileError> {
    let fail = |problem| StateFileError {
        file: path.to_path_buf(),
        line: None,
        problem,
    };
    let read = |e: std::io::Error| fail(StateProblem::Read(e.to_string()));
    let meta = std::fs::metadata(path).map_err(read)?;
    if !meta.is_file() || meta.len() > MAX_STATE_BYTES {
        return Err(fail(StateProblem::TooLarge {
            max: MAX_STATE_BYTES,
        }));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .map_err(read)?
        .take(MAX_STATE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(read)?;
    if text.len() as u64 > MAX_STATE_BYTES {
        return Err(fail(StateProblem::TooLarge {
            max: MAX_STATE_BYTES,
        }));
    }
    parse(&text, coords, path)
}

/// serde_json's message without its ` at line L column C` (the error
/// carries the line).
fn message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    let tail = format!(" at line {} column {}", e.line(), e.column());
    s.strip_suffix(&tail).unwrap_or(&s).to_string()
}

/// Records `problem` and returns the error that stops the parse.
fn stop<E: serde::de::Error>(cell: &RefCell<Option<StateProblem>>, problem: StateProblem) -> E {
    let text = problem.to_string();
    cell.borrow_mut().get_or_insert(problem);
    E::custom(text)
}

/// What a JSON value is, for messages.
fn what(unexpected: serde::de::Unexpected<'_>) -> String {
    use serde::de::Unexpected as U;
    match unexpected {
        U::Seq => "an array".into(),
        U::Map => "an object".into(),
        U::Str(s) => format!("the string \"{s}\""),
        U::Bool(b) => format!("`{b}`"),
        U::Unit => "`null`".into(),
        U::Float(_) | U::Signed(_) | U::Unsigned(_) => "a number".into(),
        other => other.to_string(),
    }
}

/// The state object: `q` and `v`, filling `x` (and which positions were
/// given, `None` without `q`).
struct Top<'a> {
    coords: &'a [&'a str],
    problem: &'a RefCell<Option<StateProblem>>,
}

type Parsed = (Vec<f64>, Option<Vec<bool>>);

impl<'de> DeserializeSeed<'de> for Top<'_> {
    type Value = Parsed;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Parsed, D::Error> {
        d.deserialize_any(self)
    }
}

/// The visitor methods of a value that must be an object: any other kind
/// is [`StateProblem::NotAnObject`] at `$key`.
macro_rules! object_only {
    () => {
        fn visit_bool<E: serde::de::Error>(self, b: bool) -> Result<Self::Value, E> {
            self.not_object(serde::de::Unexpected::Bool(b))
        }
        fn visit_i64<E: serde::de::Error>(self, n: i64) -> Result<Self::Value, E> {
            self.not_object(serde::de::Unexpected::Signed(n))
        }
        fn visit_u64<E: serde::de::Error>(self, n: u64) -> Result<Self::Value, E> {
            self.not_object(serde::de::Unexpected::Unsigned(n))
        }
        fn visit_f64<E: serde::de::Error>(self, n: f64) -> Result<Self::Value, E> {
            self.not_object(serde::de::Unexpected::Float(n))
        }
        fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Self::Value, E> {
            self.not_object(serde::de::Unexpected::Str(s))
        }
        fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
            self.not_object(serde::de::Unexpected::Unit)
        }
        fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
            self.not_object(serde::de::Unexpected::Seq)
        }
    };
}

impl Top<'_> {
    fn not_object<T, E: serde::de::Error>(&self, u: serde::de::Unexpected<'_>) -> Result<T, E> {
        let key = "the state".to_string();
        Err(stop(
            self.problem,
            StateProblem::NotAnObject {
                key,
                found: what(u),
            },
        ))
    }
}

impl<'de> Visitor<'de> for Top<'_> {
    type Value = Parsed;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a state object")
    }
    object_only!();

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Parsed, A::Error> {
        let n = self.coords.len();
        let mut x = vec![0.0; 2 * n];
        let mut given: Option<Vec<bool>> = None;
        let mut seen_v = false;
        while let Some(key) = map.next_key::<String>()? {
            let (field, seen) = match key.as_str() {
                "q" => ("q", given.is_some()),
                "v" => ("v", seen_v),
                _ => return Err(stop(self.problem, StateProblem::Extra(key))),
            };
            if seen {
                let key = "the state".into();
                let name = field.into();
                return Err(stop(self.problem, StateProblem::Repeated { key, name }));
            }
            let offset = if field == "q" { 0 } else { n };
            let part = Part {
                field,
                coords: self.coords,
                problem: self.problem,
                x: &mut x[offset..offset + n],
            };
            let g = map.next_value_seed(part)?;
            if field == "q" {
                given = Some(g);
            } else {
                seen_v = true;
            }
        }
        Ok((x, given))
    }
}

/// `q` or `v`: coordinate → number into `x`; which coordinates it gave.
struct Part<'a> {
    field: &'static str,
    coords: &'a [&'a str],
    problem: &'a RefCell<Option<StateProblem>>,
    x: &'a mut [f64],
}

impl Part<'_> {
    fn not_object<T, E: serde::de::Error>(&self, u: serde::de::Unexpected<'_>) -> Result<T, E> {
        let key = format!("\"{}\"", self.field);
        Err(stop(
            self.problem,
            StateProblem::NotAnObject {
                key,
                found: what(u),
            },
        ))
    }
}

impl<'de> DeserializeSeed<'de> for Part<'_> {
    type Value = Vec<bool>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Vec<bool>, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Part<'_> {
    type Value = Vec<bool>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an object of coordinate names and numbers")
    }
    object_only!();

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Vec<bool>, A::Error> {
        let field = self.field;
        let mut given = vec![false; self.coords.len()];
        let mut count = 0usize;
        while let Some(name) = map.next_key::<String>()? {
            count += 1;
            if count > MAX_STATE_ENTRIES {
                let key = format!("\"{field}\"");
                let max = MAX_STATE_ENTRIES;
                return Err(stop(self.problem, StateProblem::TooMany { key, max }));
            }
            let Some(i) = self.coords.iter().position(|c| *c == name) else {
                let known = self.coords.join(", ");
                let p = StateProblem::Unknown { field, name, known };
                return Err(stop(self.problem, p));
            };
            if given[i] {
                let key = format!("\"{field}\"");
                return Err(stop(self.problem, StateProblem::Repeated { key, name }));
            }
            let number = Number {
                field,
                name: &name,
                problem: self.problem,
            };
            match map.next_value_seed(number) {
                Ok(v) => self.x[i] = v,
                Err(e) => {
                    // a syntax error or an out-of-range number inside the
                    // value: name the coordinate
                    let m = e.to_string();
                    let m = m.split(" at line ").next().unwrap_or("");
                    let found = if m.contains("out of range") {
                        "a number out of range (not finite)".to_string()
                    } else {
                        format!("not a number ({m})")
                    };
                    let p = StateProblem::NotANumber { field, name, found };
                    return Err(stop(self.problem, p));
                }
            }
            given[i] = true;
        }
        Ok(given)
    }
}

/// One coordinate's value: a finite number.
struct Number<'a> {
    field: &'static str,
    name: &'a str,
    problem: &'a RefCell<Option<StateProblem>>,
}

impl Number<'_> {
    fn bad<E: serde::de::Error>(&self, u: serde::de::Unexpected<'_>) -> Result<f64, E> {
        let p = StateProblem::NotANumber {
            field: self.field,
            name: self.name.to_string(),
            found: what(u),
        };
        Err(stop(self.problem, p))
    }
}

impl<'de> DeserializeSeed<'de> for Number<'_> {
    type Value = f64;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<f64, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Number<'_> {
    type Value = f64;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a finite number")
    }
    fn visit_i64<E: serde::de::Error>(self, n: i64) -> Result<f64, E> {
        Ok(n as f64)
    }
    fn visit_u64<E: serde::de::Error>(self, n: u64) -> Result<f64, E> {
        Ok(n as f64)
    }
    fn visit_f64<E: serde::de::Error>(self, n: f64) -> Result<f64, E> {
        if n.is_finite() {
            Ok(n)
        } else {
            self.bad(serde::de::Unexpected::Other("not finite"))
        }
    }
    fn visit_bool<E: serde::de::Error>(self, b: bool) -> Result<f64, E> {
        self.bad(serde::de::Unexpected::Bool(b))
    }
    fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<f64, E> {
        self.bad(serde::de::Unexpected::Str(s))
    }
    fn visit_unit<E: serde::de::Error>(self) -> Result<f64, E> {
        self.bad(serde::de::Unexpected::Unit)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<f64, A::Error> {
        self.bad(serde::de::Unexpected::Seq)
    }
    fn visit_map<A: MapAccess<'de>>(self, _: A) -> Result<f64, A::Error> {
        self.bad(serde::de::Unexpected::Map)
    }
}
