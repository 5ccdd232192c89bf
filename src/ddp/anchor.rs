//! The Crocoddyl anchors of `rbdgen bench-ddp --anchor FILE`: the
//! numbers of a JSON written by Crocoddyl's side (`scripts/`), read before
//! any timing runs.

use crate::ddp::io::DdpCliError;
use std::path::Path;

/// The positive finite numbers `a.b` of an anchor JSON (written by
/// `producer`), in the order of `keys`.
pub fn anchor_numbers<const K: usize>(
    path: &Path,
    keys: [(&str, &str); K],
    producer: &str,
) -> Result<[f64; K], DdpCliError> {
    let fail = |message: String| DdpCliError::Anchor {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| fail(format!("not JSON: {e}")))?;
    let mut out = [0.0; K];
    for (o, (a, b)) in out.iter_mut().zip(keys) {
        *o = v
            .get(a)
            .and_then(|x| x.get(b))
            .and_then(|x| x.as_f64())
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| {
                fail(format!(
                    "no positive number {a}.{b} (expected the output of {producer})"
                ))
            })?;
    }
    Ok(out)
}
