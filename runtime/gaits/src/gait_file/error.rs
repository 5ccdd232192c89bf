//! [`GaitFileError`]: why a gait file cannot be read or built, naming the
//! file, the line, the key and the fix; and the helpers that find a key's
//! line and path from a byte offset.

use rbdgen_ddp::ShootingProblemError;
use std::path::PathBuf;

/// Why a gait file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum GaitFileError {
    /// The file cannot be read.
    #[error("{}: cannot read the gait file: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is larger than [`super::MAX_FILE_BYTES`].
    #[error("{}: {size} bytes, over the limit of {max} bytes for a gait file; fix: a gait file is a few kilobytes, split or shorten it", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        size: u64,
        /// The limit.
        max: u64,
    },
    /// The file is not UTF-8.
    #[error("{}:{line}: the file is not UTF-8 (byte {offset}); fix: save it as UTF-8", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The line of the first bad byte.
        line: usize,
        /// Its offset.
        offset: usize,
    },
    /// A key is missing, unknown, of the wrong type or has a bad value.
    #[error("{}:{line}: {key}: {message}; fix: {fix}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: usize,
        /// The key's path, e.g. `phases[2].contacts`.
        key: String,
        /// What is wrong.
        message: String,
        /// How to fix it.
        fix: String,
    },
    /// The phases are valid one by one but do not make a problem.
    #[error("{}: the gait does not make a problem: {source}; fix: check the phases' contacts and sizes", path.display())]
    Problem {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: Box<ShootingProblemError>,
    },
}

impl GaitFileError {
    /// The key the error names (`None` for whole-file errors).
    pub fn key(&self) -> Option<&str> {
        match self {
            GaitFileError::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }

    /// The line the error names.
    pub fn line(&self) -> Option<usize> {
        match self {
            GaitFileError::Invalid { line, .. } | GaitFileError::NotUtf8 { line, .. } => {
                Some(*line)
            }
            _ => None,
        }
    }
}

/// 1-based line of byte `offset` in `text`.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The dotted key path of the value on the line holding `offset`: the
/// innermost `[table]` / `[[array]]` header before it (arrays indexed by
/// their count so far) and the key at the start of the line, e.g.
/// `phases[2].knots`. A best effort for serde's errors, which carry a span
/// but no path.
pub(crate) fn key_path(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut table = String::new();
    let end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    for line in text[..end].lines() {
        let t = line.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let inner = format!("{name}.");
            if counts.len() <= super::MAX_NESTING {
                counts.retain(|k, _| !k.starts_with(&inner));
            }
            *counts.entry(name.clone()).or_insert(0) += 1;
            table = indexed(&name, &counts);
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = indexed(name.trim(), &counts);
        }
    }
    let line = text[start..].lines().next().unwrap_or("");
    let t = line.trim();
    let key = if t.starts_with('[') {
        String::new()
    } else {
        t.split('=')
            .next()
            .unwrap_or("")
            .trim()
            .trim_matches('"')
            .to_string()
    };
    match (table.is_empty(), key.is_empty()) {
        (true, true) => "(top level)".into(),
        (true, false) => key,
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    }
}

/// `a.b.c` with each prefix that is an array of tables indexed by its
/// count so far (`[[phases.tasks]]` → `phases[1].tasks[0]`).
fn indexed(name: &str, counts: &std::collections::HashMap<String, usize>) -> String {
    let parts: Vec<&str> = name.split('.').map(str::trim).collect();
    if parts.len() > super::MAX_NESTING || counts.len() > super::MAX_NESTING {
        // not a gait file's table (the pre-scan bounds real headers): as is
        return name.chars().take(72).collect();
    }
    let mut out = String::new();
    for i in 0..parts.len() {
        if !out.is_empty() {
            out.push('.');
        }
        out.push_str(parts[i]);
        if let Some(&n) = counts.get(&parts[..=i].join(".")) {
            out.push_str(&format!("[{}]", n.saturating_sub(1)));
        }
    }
    out
}

pub(crate) use rbdgen_runtime::util::did_you_mean;

/// A serde error from the toml parser as a located [`GaitFileError`]: the
/// key from the span's line (or the unknown field's name), a fix from the
/// message (a did-you-mean for unknown keys and variants).
pub(crate) fn from_toml(path: &std::path::Path, text: &str, e: &toml::de::Error) -> GaitFileError {
    let message = e.message().trim().to_string();
    let offset = e.span().map_or(0, |s| s.start);
    let line = line_of(text, offset);
    let mut key = key_path(text, offset);
    let backticked: Vec<&str> = message.split('`').skip(1).step_by(2).collect();
    let fix = if let Some(rest) = message.strip_prefix("unknown field ") {
        let given = backticked.first().copied().unwrap_or("");
        let expected: Vec<&str> = backticked.iter().skip(1).copied().collect();
        let start = text[..offset.min(text.len())]
            .rfind('\n')
            .map_or(0, |i| i + 1);
        let here = text[start..].lines().next().unwrap_or("").trim();
        if here.starts_with('[') {
            // a misspelt table: the header names it
            let name = here.trim_start_matches('[').split(']').next().unwrap_or("");
            key = name.trim().to_string();
        } else if !key.ends_with(given) {
            key = format!("{key}.{given}");
        }
        let _ = rest;
        match did_you_mean(given, &expected) {
            Some(m) => format!(
                "did you mean `{m}`? (the keys here: {})",
                expected.join(", ")
            ),
            None => format!("remove it (the keys here: {})", expected.join(", ")),
        }
    } else if message.starts_with("unknown variant") {
        let given = backticked.first().copied().unwrap_or("");
        let expected: Vec<&str> = backticked.iter().skip(1).copied().collect();
        match did_you_mean(given, &expected) {
            Some(m) => format!("did you mean `{m}`? (one of {})", expected.join(", ")),
            None => format!("use one of {}", expected.join(", ")),
        }
    } else if message.starts_with("missing field") {
        let field = backticked.first().copied().unwrap_or("");
        key = if key == "(top level)" {
            field.to_string()
        } else {
            format!("{key}.{field}")
        };
        format!(
            "add {} (docs/gait-file.md lists every key)",
            backticked.first().copied().unwrap_or("it")
        )
    } else if message.starts_with(super::strict::LIST_FOR_TABLE) {
        "write a table: a `[name]` header with `key = value` lines, or `{ key = value, ... }` (docs/gait-file.md)".into()
    } else if message.contains("did not match any variant") {
        "give a number, a list of numbers, or a table of numbers by name (docs/gait-file.md)".into()
    } else if message.starts_with("invalid type") || message.starts_with("invalid value") {
        "give the type docs/gait-file.md lists for this key".into()
    } else {
        "correct the TOML syntax of this line (https://toml.io)".into()
    };
    GaitFileError::Invalid {
        path: path.to_path_buf(),
        line,
        key,
        message,
        fix,
    }
}
