//! Finiteness checks of what the library and the CLI print: a JSON value
//! (serde_json writes a non-finite f64 as `null`) and generated Rust
//! source (a non-finite constant would be emitted as `inf` or `NaN`).

/// A printed quantity that is not finite, by name or JSON path.
#[derive(Debug, thiserror::Error)]
#[error("'{0}' is not finite")]
pub struct NotFinite(pub String);

/// The JSON path (`a.b[3][5]`) of the first `null` or non-finite number in
/// `value` (objects in key order), if any.
pub fn non_finite_path(value: &serde_json::Value) -> Option<String> {
    use serde_json::Value;
    fn walk(v: &Value, path: &mut String) -> bool {
        match v {
            Value::Null => true,
            Value::Number(n) => !n.as_f64().is_some_and(f64::is_finite),
            Value::Array(a) => a.iter().enumerate().any(|(i, x)| {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                let bad = walk(x, path);
                if !bad {
                    path.truncate(len);
                }
                bad
            }),
            Value::Object(o) => o.iter().any(|(k, x)| {
                let len = path.len();
                if len > 0 {
                    path.push('.');
                }
                path.push_str(k);
                let bad = walk(x, path);
                if !bad {
                    path.truncate(len);
                }
                bad
            }),
            Value::Bool(_) | Value::String(_) => false,
        }
    }
    let mut path = String::new();
    walk(value, &mut path).then_some(path)
}

/// The line (1-based) of the first non-finite float literal in generated
/// code (`inf`, `NaN` as a token outside comments and string literals).
pub fn non_finite_literal(source: &str) -> Option<usize> {
    let mut in_block = false;
    for (k, line) in source.lines().enumerate() {
        let mut code = String::new();
        let mut rest = line;
        // drop block comments, line comments and string literals
        loop {
            if in_block {
                match rest.find("*/") {
                    Some(e) => {
                        rest = &rest[e + 2..];
                        in_block = false;
                    }
                    None => break,
                }
            }
            let next = [rest.find("/*"), rest.find("//"), rest.find('"')]
                .into_iter()
                .flatten()
                .min();
            let Some(at) = next else {
                code.push_str(rest);
                break;
            };
            code.push_str(&rest[..at]);
            let tail = &rest[at..];
            if tail.starts_with("//") {
                break;
            } else if let Some(after) = tail.strip_prefix("/*") {
                in_block = true;
                rest = after;
            } else {
                // a string literal: skip to its unescaped end
                let mut chars = tail[1..].char_indices();
                let mut end = None;
                while let Some((i, ch)) = chars.next() {
                    match ch {
                        '\\' => {
                            chars.next();
                        }
                        '"' => {
                            end = Some(i + 2);
                            break;
                        }
                        _ => {}
                    }
                }
                match end {
                    Some(e) => rest = &tail[e..],
                    None => break,
                }
            }
        }
        if code
            .split(|c: char| !c.is_alphanumeric() && c != '_')
            .any(|t| t == "inf" || t == "NaN")
        {
            return Some(k + 1);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::non_finite_literal;

    #[test]
    fn non_finite_literals_are_found_outside_comments_and_strings() {
        let ok = "// link 'inf'\n/* NaN\n inf */ let x = 1.0; // inf\nconst N: &str = \"inf \\\" NaN\";\nlet info = infinity;";
        assert_eq!(non_finite_literal(ok), None);
        assert_eq!(
            non_finite_literal("let a = 1.0;\nlet b = a * inf;"),
            Some(2)
        );
        assert_eq!(non_finite_literal("let b = (-inf) + 1.0;"), Some(1));
        assert_eq!(non_finite_literal("/* x */ s[3] = NaN;"), Some(1));
        assert_eq!(non_finite_literal("let s = \"a\"; let t = inf;"), Some(1));
    }
}
