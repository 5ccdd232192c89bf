//! The Pinocchio fixtures (`tests/fixtures/pinocchio/*.json`, written by
//! `tests/fixtures/make_fixtures.py`): their shared shape and loading. Each
//! fixture test declares the `expected` fields it compares.

use rbdgen::eval::State;
use rbdgen_codegen::{LoadOptions, MimicPolicy, Model, SidecarSource, load_with};
use rbdgen_runtime::RootKind;
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// One fixture file: a robot and its cases.
#[derive(Deserialize)]
#[serde(bound = "E: Deserialize<'de>")]
pub struct Fixture<E> {
    /// Fixture name.
    pub name: String,
    /// URDF path relative to the repository root.
    pub urdf: String,
    /// Root kind.
    pub root: String,
    /// `"independent"` when the URDF has `<mimic>` joints loaded as free coordinates.
    #[serde(default)]
    pub mimic: Option<String>,
    /// The states.
    pub cases: Vec<Case<E>>,
}

/// One state and what Pinocchio computed there.
#[derive(Deserialize)]
#[serde(bound = "E: Deserialize<'de>")]
pub struct Case<E> {
    /// The `rbdgen eval` input.
    pub input: State,
    /// The expected fields.
    pub expected: E,
}

/// Every fixture file, sorted.
pub fn paths() -> Vec<PathBuf> {
    let dir = super::repo("tests/fixtures/pinocchio");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    paths
}

/// Parses a fixture file.
pub fn read<E: DeserializeOwned>(path: &Path) -> Fixture<E> {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The fixture's model, loaded as the fixture says (root kind, mimic policy).
pub fn model<E>(fx: &Fixture<E>) -> Model {
    let opts = LoadOptions {
        sidecar: SidecarSource::None,
        root: Some(RootKind::parse(&fx.root).expect("root kind")),
        mimic: fx
            .mimic
            .as_deref()
            .map(|m| MimicPolicy::parse(m).expect("mimic policy")),
    };
    load_with(super::repo(&fx.urdf), &opts).unwrap_or_else(|e| panic!("{}: {e}", fx.name))
}

/// For each of our coordinates (in `ours` order), its index in the fixture's
/// `theirs` order (both name the same set of coordinates).
pub fn permutation<S: AsRef<str>>(fixture: &str, ours: &[S], theirs: &[String]) -> Vec<usize> {
    let index: std::collections::HashMap<&str, usize> = theirs
        .iter()
        .enumerate()
        .map(|(i, c)| (c.as_str(), i))
        .collect();
    assert_eq!(ours.len(), index.len(), "{fixture}: coordinate count");
    ours.iter()
        .map(|c| {
            let c = c.as_ref();
            *index
                .get(c)
                .unwrap_or_else(|| panic!("{fixture}: no coordinate {c} in fixture"))
        })
        .collect()
}
