//! The linear pre-scan of a gait file's text, before the TOML parser sees
//! it: the depth of every value — the segments of its table header and of
//! its dotted key, the arrays and inline tables around it, all together —
//! is at most [`MAX_NESTING`]. The parser's work grows faster than the
//! depth (recursion on arrays, quadratic on dotted headers), so the bound
//! is checked here in one pass that skips strings and comments.

use super::MAX_NESTING;
use super::error::{self, GaitFileError};
use std::path::Path;

/// An open array (`[`) or inline table (`{`) and the depth it sits at.
struct Open {
    table: bool,
    depth: usize,
}

/// A key being read: the depth it adds its segments to, its segments so
/// far, and whether a character of it has been seen.
#[derive(Clone, Copy)]
struct Key {
    base: usize,
    segments: usize,
    empty: bool,
}

impl Key {
    fn at(base: usize) -> Option<Key> {
        Some(Key {
            base,
            segments: 1,
            empty: true,
        })
    }
}

/// Refuses a value nested deeper than [`MAX_NESTING`] (see the module).
pub(super) fn check_depth(text: &str, path: &Path) -> Result<(), GaitFileError> {
    let b = text.as_bytes();
    let mut stack: Vec<Open> = Vec::new();
    let (mut i, mut header) = (0usize, 0usize);
    let mut key = Key::at(0);
    // the depth of the value being read (inside an array: its elements')
    let mut depth = 0usize;
    while i < b.len() {
        let c = b[i];
        match (c, key.as_mut()) {
            (b'#', _) => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            (b'\n', _) if stack.is_empty() => key = Key::at(header),
            (b' ' | b'\t' | b'\r' | b'\n', _) => {}
            (b'[', Some(k)) if stack.is_empty() && k.empty => {
                let (end, segments) = header_segments(b, i);
                if segments > MAX_NESTING {
                    let name = text[i..end].trim_matches(|c| c == '[' || c == ']' || c == ' ');
                    return Err(too_deep(text, path, i, short(name), segments));
                }
                header = segments;
                i = end;
                continue;
            }
            (b'"' | b'\'', k) => {
                if let Some(k) = k {
                    k.empty = false;
                }
                i = skip_string(b, i);
                continue;
            }
            (b'.', Some(k)) => k.segments += 1,
            (b'=', Some(k)) => {
                depth = k.base + k.segments;
                key = None;
                if depth > MAX_NESTING {
                    return Err(too_deep(
                        text,
                        path,
                        i,
                        short(&error::key_path(text, i)),
                        depth,
                    ));
                }
            }
            (b'}', Some(_)) => {
                // an empty inline table, or a trailing comma
                key = None;
                depth = stack.pop().map_or(0, |o| o.depth);
            }
            (_, Some(k)) => k.empty = false,
            (b'[' | b'{', None) => {
                let table = c == b'{';
                stack.push(Open { table, depth });
                if table {
                    key = Key::at(depth);
                } else {
                    depth += 1;
                    if depth > MAX_NESTING {
                        return Err(too_deep(
                            text,
                            path,
                            i,
                            short(&error::key_path(text, i)),
                            depth,
                        ));
                    }
                }
            }
            (b']' | b'}', None) => depth = stack.pop().map_or(0, |o| o.depth),
            (b',', None) => match stack.last() {
                Some(o) if o.table => key = Key::at(o.depth),
                Some(o) => depth = o.depth + 1,
                None => {}
            },
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

/// The end of the header line starting at `i` (`[a.b]` or `[[a.b]]`) and
/// its key segments.
fn header_segments(b: &[u8], mut i: usize) -> (usize, usize) {
    let mut segments = 1;
    while i < b.len() && b[i] == b'[' {
        i += 1;
    }
    while i < b.len() && b[i] != b']' && b[i] != b'\n' {
        match b[i] {
            b'"' | b'\'' => {
                i = skip_string(b, i);
                continue;
            }
            b'.' => segments += 1,
            _ => {}
        }
        i += 1;
    }
    while i < b.len() && b[i] == b']' {
        i += 1;
    }
    (i, segments)
}

/// The index after the string starting at `i` (basic, literal, or their
/// multi-line forms; an unterminated one-line string ends at its line).
fn skip_string(b: &[u8], mut i: usize) -> usize {
    let q = b[i];
    let triple = b[i..].starts_with(&[q; 3]);
    let n = if triple { 3 } else { 1 };
    i += n;
    while i < b.len() {
        if q == b'"' && b[i] == b'\\' {
            i += 2;
            continue;
        }
        if !triple && b[i] == b'\n' {
            return i;
        }
        if b[i..].starts_with(&[q; 3][..n]) {
            i += n;
            // a multi-line string may end in up to two more quotes
            while triple && i < b.len() && b[i] == q {
                i += 1;
            }
            return i;
        }
        i += 1;
    }
    i
}

/// At most 72 characters of `s`, `…` marking a cut.
fn short(s: &str) -> String {
    match s.char_indices().nth(72) {
        Some((at, _)) => format!("{}…", &s[..at]),
        None => s.to_string(),
    }
}

fn too_deep(text: &str, path: &Path, at: usize, key: String, depth: usize) -> GaitFileError {
    GaitFileError::Invalid {
        path: path.to_path_buf(),
        line: error::line_of(text, at),
        key,
        message: format!(
            "nested {depth} levels deep (table header, dotted key, arrays and inline tables together), over the limit of {MAX_NESTING} (MAX_NESTING)"
        ),
        fix: "a gait file nests at most 5 levels: shorten the table header or dotted key, or flatten the value".into(),
    }
}
