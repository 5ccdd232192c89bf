//! `initial.state`: a state file `{"q": {name: value}, "v": {name: value}}`
//! (the shape `rbdgen eval` reads and `models/anymal.standing.json` is
//! written in), relative to the gait file, every coordinate in `q` once,
//! each entry in the range of `initial.q` / `initial.v`.

use super::error::GaitFileError;
use super::{GaitFile, MAX_FILE_BYTES};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    q: Entries,
    #[serde(default)]
    v: Entries,
}

/// A JSON object's entries in order, duplicates kept (to be refused).
#[derive(Default)]
struct Entries(Vec<(String, f64)>);

impl<'de> Deserialize<'de> for Entries {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Entries;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object of numbers by coordinate name")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Entries, A::Error> {
                let mut out = Vec::new();
                while let Some(entry) = m.next_entry::<String, f64>()? {
                    out.push(entry);
                }
                Ok(Entries(out))
            }
        }
        d.deserialize_map(Visit)
    }
}

/// `x = [q; v]` from the state file `file` names, in `coords`' order.
pub(super) fn read(
    gait: &GaitFile,
    file: &toml::Spanned<String>,
    coords: &[String],
) -> Result<Vec<f64>, GaitFileError> {
    let key = "initial.state";
    let dir = gait.path().parent().unwrap_or(std::path::Path::new(""));
    let path = dir.join(file.get_ref());
    let fail = |m: String| {
        gait.err(file.span(), key, format!("{}: {m}", path.display()), "give the path (relative to the gait file) of a {\"q\": {...}, \"v\": {...}} state file")
    };
    let meta = std::fs::metadata(&path).map_err(|e| fail(e.to_string()))?;
    if !meta.is_file() || meta.len() > MAX_FILE_BYTES {
        return Err(fail(format!(
            "not a regular file of at most {MAX_FILE_BYTES} bytes"
        )));
    }
    let text = std::fs::read_to_string(&path).map_err(|e| fail(e.to_string()))?;
    let mut de = serde_json::Deserializer::from_str(&text);
    let s = StateFile::deserialize(super::strict::Strict(&mut de))
        .and_then(|s| de.end().map(|()| s))
        .map_err(|e| fail(e.to_string()))?;
    let nv = coords.len();
    let mut x = vec![0.0; 2 * nv];
    for (part, map, off) in [("q", &s.q, 0), ("v", &s.v, nv)] {
        let mut seen = vec![false; nv];
        for (name, value) in &map.0 {
            let value = *value;
            let Some(i) = coords.iter().position(|c| c == name) else {
                return Err(fail(format!(
                    "{part}: unknown coordinate `{name}`; the robot's are {}",
                    coords.join(", ")
                )));
            };
            if std::mem::replace(&mut seen[i], true) {
                return Err(fail(format!("{part}: `{name}` is given twice")));
            }
            if let Err(m) = super::ranges::state_entry(part, value) {
                return Err(fail(format!("{part}.{name}: {m}")));
            }
            x[off + i] = value;
        }
    }
    if let Some(missing) = coords.iter().find(|c| !s.q.0.iter().any(|(n, _)| n == *c)) {
        return Err(fail(format!("q has no `{missing}`")));
    }
    Ok(x)
}
