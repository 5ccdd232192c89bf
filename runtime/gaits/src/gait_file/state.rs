//! `initial.state`: a state file `{"q": {name: value}, "v": {name: value}}`
//! (the shape `rbdgen eval` reads and `models/anymal.standing.json` is
//! written in), relative to the gait file, every coordinate in `q`.

use super::error::GaitFileError;
use super::{GaitFile, MAX_FILE_BYTES};
use std::collections::BTreeMap;

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    q: BTreeMap<String, f64>,
    #[serde(default)]
    v: BTreeMap<String, f64>,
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
    let s: StateFile = serde_json::from_str(&text).map_err(|e| fail(e.to_string()))?;
    let nv = coords.len();
    let mut x = vec![0.0; 2 * nv];
    for (part, map, off) in [("q", &s.q, 0), ("v", &s.v, nv)] {
        for (name, &value) in map {
            let Some(i) = coords.iter().position(|c| c == name) else {
                return Err(fail(format!(
                    "{part}: unknown coordinate `{name}`; the robot's are {}",
                    coords.join(", ")
                )));
            };
            if !value.is_finite() {
                return Err(fail(format!("{part}.{name} is not finite")));
            }
            x[off + i] = value;
        }
    }
    if let Some(missing) = coords.iter().find(|c| !s.q.contains_key(*c)) {
        return Err(fail(format!("q has no `{missing}`")));
    }
    Ok(x)
}
