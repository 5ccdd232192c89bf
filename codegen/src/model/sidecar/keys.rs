//! The sidecar's shape before its types: every key that is not a sidecar key
//! (top level, `[[contacts]]`, `[[frames]]`), each reported with its line, a
//! did-you-mean and the full list of keys of its table; the rule for contact
//! and frame names; and the line-finding helpers of the sidecar's messages.

use crate::model::error::DiagnosticKind;
use rbdgen_runtime::util::did_you_mean;

/// The top-level keys of a sidecar.
pub const TOP_KEYS: [&str; 8] = [
    "root", "mimic", "inertia", "massless", "actuated", "armature", "contacts", "frames",
];
/// The keys of a `[[contacts]]` table.
pub const CONTACT_KEYS: [&str; 4] = ["name", "link", "point", "axes"];
/// The keys of a `[[frames]]` table.
pub const FRAME_KEYS: [&str; 3] = ["name", "link", "point"];

/// Longest contact or frame name accepted, in characters (the messages of
/// [`DiagnosticKind::SidecarName`] say 64).
pub const NAME_MAX: usize = 64;

/// Every unknown key of `table` (the parsed sidecar `text`), with its line,
/// in line order.
pub(super) fn unknown_keys(text: &str, table: &toml::Table) -> Vec<(Option<u32>, DiagnosticKind)> {
    let mut out = Vec::new();
    for key in table.keys() {
        if !TOP_KEYS.contains(&key.as_str()) {
            out.push((
                top_key_line(text, key),
                unknown(key.clone(), key, "top-level keys", &TOP_KEYS),
            ));
        }
    }
    for (array, keys) in [("contacts", &CONTACT_KEYS[..]), ("frames", &FRAME_KEYS[..])] {
        let Some(toml::Value::Array(items)) = table.get(array) else {
            continue;
        };
        let headers = tables(text, &format!("[[{array}]]"));
        for (k, item) in items.iter().enumerate() {
            let toml::Value::Table(t) = item else {
                continue;
            };
            for key in t.keys().filter(|key| !keys.contains(&key.as_str())) {
                let header = headers.get(k).copied();
                let line = header
                    .and_then(|h| key_line_in_table(text, h, key))
                    .or(header);
                let place = format!("keys of a [[{array}]] table");
                out.push((
                    line,
                    unknown(format!("{array}[{k}].{key}"), key, &place, keys),
                ));
            }
        }
    }
    out.sort_by_key(|(line, _)| line.unwrap_or(u32::MAX));
    out
}

fn unknown(path: String, key: &str, place: &str, known: &[&str]) -> DiagnosticKind {
    let fix = match did_you_mean(key, known) {
        Some(m) => format!("did you mean `{m}`?"),
        None => "remove it".to_string(),
    };
    DiagnosticKind::SidecarKey {
        key: path,
        fix: format!("{fix} (the {place}: {})", known.join(", ")),
    }
}

/// Why `name` cannot name a contact or frame, if it cannot: names head
/// columns of the trajectory files (`f.NAME.x`) and keys of gait files.
pub(crate) fn name_rule(name: &str) -> Option<String> {
    let ok_char = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    if name.is_empty() {
        Some("it is empty".into())
    } else if name.chars().count() > NAME_MAX {
        Some(format!("it is longer than {NAME_MAX} characters"))
    } else {
        name.chars()
            .find(|&c| !ok_char(c))
            .map(|c| format!("it holds {c:?}"))
    }
}

/// `name` for a message: quoted and escaped, cut after [`NAME_MAX`] characters.
pub(crate) fn shown(name: &str) -> String {
    if name.chars().count() > NAME_MAX {
        let cut: String = name.chars().take(NAME_MAX).collect();
        format!("{cut:?}...")
    } else {
        format!("{name:?}")
    }
}

/// 1-based lines of the tables headed `header` (e.g. `[[contacts]]`).
pub(super) fn tables(text: &str, header: &str) -> Vec<u32> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with(header))
        .map(|(i, _)| i as u32 + 1)
        .collect()
}

/// Whether trimmed line `t` assigns `key` (bare or quoted).
fn assigns(t: &str, key: &str) -> bool {
    let rest = t
        .strip_prefix(key)
        .or_else(|| t.strip_prefix(&format!("\"{key}\"")))
        .or_else(|| t.strip_prefix(&format!("'{key}'")));
    rest.is_some_and(|r| r.trim_start().starts_with('='))
}

/// Line of the first `key =` assignment in `text`.
pub(super) fn find_line(text: &str, key: &str) -> Option<u32> {
    text.lines()
        .position(|l| assigns(l.trim_start(), key))
        .map(|i| i as u32 + 1)
}

/// Line of top-level `key`: an assignment before the first table header, or
/// a header `[key]` / `[[key]]`.
pub(super) fn top_key_line(text: &str, key: &str) -> Option<u32> {
    let mut in_top = true;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim_start();
        if t.starts_with('[') {
            in_top = false;
            let name = t.trim_start_matches('[').split(']').next().unwrap_or("");
            if name.trim() == key {
                return Some(i as u32 + 1);
            }
        } else if in_top && assigns(t, key) {
            return Some(i as u32 + 1);
        }
    }
    None
}

/// Line of `key =` in the table whose header is on line `header`.
fn key_line_in_table(text: &str, header: u32, key: &str) -> Option<u32> {
    text.lines()
        .enumerate()
        .skip(header as usize)
        .take_while(|(_, l)| !l.trim_start().starts_with('['))
        .find(|(_, l)| assigns(l.trim_start(), key))
        .map(|(i, _)| i as u32 + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_a_bounded_documented_character_set() {
        assert_eq!(name_rule("LF_foot-2"), None);
        assert_eq!(name_rule(&"a".repeat(NAME_MAX)), None);
        assert!(name_rule(&"a".repeat(NAME_MAX + 1)).is_some());
        for bad in ["", " a b\n", "a,b", "a.b", "fuß"] {
            assert!(name_rule(bad).is_some(), "{bad:?}");
        }
        // the message states the bound
        let k = DiagnosticKind::SidecarName {
            what: "contact",
            name: shown(""),
            reason: "it is empty".into(),
            fix: "rename it",
        };
        assert!(
            k.to_string()
                .contains(&format!("1 to {NAME_MAX} characters"))
        );
    }
}
