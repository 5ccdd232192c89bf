//! State files: `{"q": {name: value}, "v": {name: value}}` (the shape
//! `rbdgen eval` reads), turned into `x = [q; q̇]` in a robot's coordinate
//! order. `q` must name every coordinate; a coordinate absent from `v` has
//! velocity 0. The shipped ANYmal's standing state
//! (`models/anymal.standing.json`, the SRDF's `standing`) is
//! [`anymal_standing`].

use crate::eval::{EvalError, parse_state};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest state file read (bytes).
pub const MAX_STATE_FILE: u64 = 1 << 20;

/// The shipped ANYmal's standing state, as written in `models/`.
pub const ANYMAL_STANDING: &str = include_str!("../models/anymal.standing.json");

/// Why a state file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StateFileError {
    /// The file cannot be read.
    #[error("cannot read the state file {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_STATE_FILE`].
    #[error("the state file {} is over {max} bytes; a state is a few kilobytes", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The limit.
        max: u64,
    },
    /// Not a state (JSON shape, repeated keys, unknown fields).
    #[error(transparent)]
    Parse(#[from] EvalError),
    /// A field other than `q` and `v` is given.
    #[error("a state file gives only \"q\" and \"v\"; it also has \"{0}\"")]
    Extra(&'static str),
    /// A name that is not a coordinate.
    #[error("\"{field}\" names '{name}', which is not a coordinate; coordinates are: {known}")]
    Unknown {
        /// `q` or `v`.
        field: &'static str,
        /// The name.
        name: String,
        /// The coordinates, comma-separated.
        known: String,
    },
    /// A coordinate without a position.
    #[error("\"q\" does not give coordinate '{0}'; a state file gives every position")]
    Missing(String),
    /// A value that is not finite.
    #[error("\"{field}\".{name} is not finite")]
    NotFinite {
        /// `q` or `v`.
        field: &'static str,
        /// The coordinate.
        name: String,
    },
}

/// `x = [q; q̇]` of the state text `text` for coordinates `coords`.
pub fn parse_state_file(text: &str, coords: &[String]) -> Result<Vec<f64>, StateFileError> {
    let s = parse_state(text)?;
    for (field, empty) in [
        ("a", s.a.is_empty()),
        ("tau", s.tau.is_empty()),
        ("mu", s.mu.is_empty()),
        ("contacts", s.contacts.is_none()),
        ("lambda", s.lambda.is_none()),
        ("pi", s.pi.is_none()),
        ("gamma", s.gamma.is_none()),
    ] {
        if !empty {
            return Err(StateFileError::Extra(field));
        }
    }
    let n = coords.len();
    let mut x = vec![0.0; 2 * n];
    let mut given = vec![false; n];
    for (field, map, offset) in [("q", &s.q, 0), ("v", &s.v, n)] {
        for (name, &value) in map {
            let i =
                coords
                    .iter()
                    .position(|c| c == name)
                    .ok_or_else(|| StateFileError::Unknown {
                        field,
                        name: name.clone(),
                        known: coords.join(", "),
                    })?;
            if !value.is_finite() {
                return Err(StateFileError::NotFinite {
                    field,
                    name: name.clone(),
                });
            }
            x[offset + i] = value;
            if offset == 0 {
                given[i] = true;
            }
        }
    }
    if let Some(i) = given.iter().position(|g| !g) {
        return Err(StateFileError::Missing(coords[i].clone()));
    }
    Ok(x)
}

/// [`parse_state_file`] of the file at `path` (at most [`MAX_STATE_FILE`] bytes).
pub fn read_state_file(path: &Path, coords: &[String]) -> Result<Vec<f64>, StateFileError> {
    let read = |source| StateFileError::Read {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read)?;
    let mut text = String::new();
    file.take(MAX_STATE_FILE + 1)
        .read_to_string(&mut text)
        .map_err(read)?;
    if text.len() as u64 > MAX_STATE_FILE {
        return Err(StateFileError::TooLarge {
            path: path.to_path_buf(),
            max: MAX_STATE_FILE,
        });
    }
    parse_state_file(&text, coords)
}

/// The shipped ANYmal's standing state `x0` (zero velocity) in the
/// coordinate order of `rbdgen::robots::anymal`.
pub fn anymal_standing() -> Vec<f64> {
    let coords: Vec<String> = crate::robots::anymal::COORDINATES
        .iter()
        .map(|c| c.to_string())
        .collect();
    parse_state_file(ANYMAL_STANDING, &coords)
        .expect("models/anymal.standing.json is checked by tests")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coords() -> Vec<String> {
        ["a", "b"].map(String::from).into()
    }

    #[test]
    fn reads_positions_and_velocities_by_name() {
        let x = parse_state_file(r#"{"q": {"b": 2, "a": 1}, "v": {"b": -3}}"#, &coords()).unwrap();
        assert_eq!(x, [1.0, 2.0, 0.0, -3.0]);
    }

    #[test]
    fn refuses_what_is_not_a_full_state() {
        let c = coords();
        let err = |t: &str| parse_state_file(t, &c).unwrap_err();
        assert!(matches!(err(r#"{"q": {"a": 1}}"#), StateFileError::Missing(n) if n == "b"));
        assert!(matches!(
            err(r#"{"q": {"a": 1, "b": 1, "c": 0}}"#),
            StateFileError::Unknown { .. }
        ));
        assert!(matches!(
            err(r#"{"q": {"a": 1, "b": 1}, "tau": {"a": 1}}"#),
            StateFileError::Extra("tau")
        ));
        assert!(matches!(
            err(r#"{"q": {"a": 1, "a": 2, "b": 0}}"#),
            StateFileError::Parse(_)
        ));
        assert!(matches!(err(r#"{"q": [1, 2]}"#), StateFileError::Parse(_)));
        assert!(matches!(
            err(r#"{"q": {"a": 1e999, "b": 0}}"#),
            StateFileError::Parse(_) | StateFileError::NotFinite { .. }
        ));
    }
}
