//! Names from the model in generated code: sanitized identifiers (module,
//! type and constant names) and escaped comment/doc text. A URDF or sidecar
//! name reaches the emitted source only through these, or as a string
//! literal built by [`proc_macro2::Literal::string`], which escapes quotes,
//! backslashes, control, bidi and other invisible characters.

use proc_macro2::{Ident, Span};
use std::collections::HashSet;

/// Rust's strict, reserved and edition-2024 keywords (lowercase; `Self` is
/// handled by the type rules).
const KEYWORDS: [&str; 51] = [
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
];

/// Type-namespace names a generated module defines, imports or relies on
/// from the prelude: the robot type must not be one of them.
const TYPE_NAMES: [&str; 34] = [
    "Self",
    "Generated",
    "Vector",
    "ContactVector",
    "Matrix",
    "ContactMatrix",
    "RneaDerivatives",
    "RneaJacobians",
    "MrneacGradient",
    "MrneacHessian",
    "DMatrixViewMut",
    "SMatrix",
    "SVector",
    "Axes",
    "Contact",
    "ContactIdJacobians",
    "Derivatives",
    "ImpactArgs",
    "ImpactHess",
    "ImpactJacobians",
    "MrneacArgs",
    "MrneacGrad",
    "MrneacHess",
    "ResidualDerivatives",
    "Robot",
    "Box",
    "Vec",
    "Option",
    "Some",
    "None",
    "Default",
    "Clone",
    "Debug",
    "PartialEq",
];

/// A Rust identifier from a URDF name (non-alphanumerics become `_`; a
/// leading digit or an empty name gets a leading `_`). The result may still
/// be a keyword: [`module_ident`] and [`camel`] handle those.
pub fn sanitize(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// The module name of a file stem: sanitized, lowercase, never a keyword
/// (`type` → `type_`) nor `_` (→ `_model`), so `include_robot!(name)` and
/// `crate::robots::name` always parse.
pub fn module_ident(stem: &str) -> String {
    let mut s = sanitize(stem).to_lowercase();
    if s == "_" {
        s.push_str("model");
    }
    if KEYWORDS.contains(&s.as_str()) {
        s.push('_');
    }
    s
}

/// `snake_or-anything` → `SnakeOrAnything`: the robot type's name. Names
/// that would clash with a keyword or an item of the generated module get a
/// `Robot` suffix (`robot` → `RobotRobot`, `self` → `SelfRobot`).
pub fn camel(name: &str) -> String {
    let mut out = String::new();
    for part in sanitize(name).split('_').filter(|p| !p.is_empty()) {
        let mut cs = part.chars();
        if let Some(c) = cs.next() {
            out.extend(c.to_uppercase());
            out.push_str(cs.as_str());
        }
    }
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, 'R');
    }
    while TYPE_NAMES.contains(&out.as_str()) {
        out.push_str("Robot");
    }
    out
}

/// Text for a comment or doc string from a model name: printable ASCII and
/// non-ASCII letters and digits are kept; everything else (line breaks,
/// control, bidi and other invisible characters) is written as a `\u{..}`
/// escape, so the text can end no comment, start no line and hide nothing.
pub fn doc_text(name: &str) -> String {
    let mut s = String::with_capacity(name.len());
    for c in name.chars() {
        if c == ' ' || c.is_ascii_graphic() || (!c.is_ascii() && c.is_alphanumeric()) {
            s.push(c);
        } else {
            s.extend(c.escape_unicode());
        }
    }
    s
}

/// Uppercase constant names for `names`, unique and clear of the module's
/// fixed constants (a clash gets `_2`, `_3`, ...).
pub(super) fn unique_consts(names: impl Iterator<Item = String>) -> Vec<Ident> {
    let mut seen = HashSet::new();
    names
        .map(|n| {
            let base = sanitize(&n).to_uppercase();
            let mut name = base.clone();
            let mut k = 2;
            while !seen.insert(name.clone()) || is_reserved(&name) {
                name = format!("{base}_{k}");
                k += 1;
            }
            Ident::new(&name, Span::call_site())
        })
        .collect()
}

fn is_reserved(s: &str) -> bool {
    matches!(
        s,
        "NV" | "NC"
            | "NW"
            | "COORDINATES"
            | "CONTACTS"
            | "PARENTS"
            | "ACTUATED"
            | "ROOT"
            | "ROBOT_NAME"
            | "SELF"
            | "_"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doc_text_keeps_plain_names_and_escapes_the_rest() {
        assert_eq!(doc_text("mini_cheetah"), "mini_cheetah");
        assert_eq!(doc_text("bras épaule"), "bras épaule");
        assert_eq!(doc_text("a\nb\r\u{202E}"), "a\\u{a}b\\u{d}\\u{202e}");
        assert_eq!(doc_text("*/ /* \" \\"), "*/ /* \" \\");
    }

    #[test]
    fn shipped_names_are_unchanged() {
        assert_eq!(camel("mini_cheetah"), "MiniCheetah");
        assert_eq!(camel("planar_quadruped"), "PlanarQuadruped");
        assert_eq!(camel("robot"), "RobotRobot");
        assert_eq!(module_ident("pendubot_4"), "pendubot_4");
        assert_eq!(module_ident("type"), "type_");
        assert_eq!(module_ident(""), "_model");
    }
}
