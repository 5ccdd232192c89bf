//! `initial.state`: a state file `{"q": {name: value}, "v": {name: value}}`
//! (read by [`crate::state_file`], the one reader), relative to the gait
//! file, every coordinate in `q`; and the initial state against the
//! URDF's position and velocity limits, however it is given.

use super::GaitFile;
use super::error::GaitFileError;
use super::schema::Coords;
use rbdgen_runtime::TaskSpace;

/// `x = [q; v]` from the state file `file` names, in `coords`' order.
pub(super) fn read(
    gait: &GaitFile,
    file: &toml::Spanned<String>,
    coords: &[String],
) -> Result<Vec<f64>, GaitFileError> {
    let dir = gait.path().parent().unwrap_or(std::path::Path::new(""));
    let path = dir.join(file.get_ref());
    let x = crate::state_file::read(&path, coords).map_err(|e| {
        gait.err(
            file.span(),
            "initial.state",
            e.to_string(),
            "correct the state file, or give the path (relative to the gait file) of a {\"q\": {...}, \"v\": {...}} state file",
        )
    })?;
    let nv = coords.len();
    for (i, &value) in x.iter().enumerate() {
        let (part, name) = if i < nv {
            ("q", &coords[i])
        } else {
            ("v", &coords[i - nv])
        };
        super::ranges::state_entry(part, value).map_err(|why| {
            gait.err(
                file.span(),
                "initial.state",
                format!("{}: {part}.{name}: {why}", path.display()),
                "give every position and velocity of the state file within its range",
            )
        })?;
    }
    Ok(x)
}

/// Where `[initial]`'s positions or velocities came from, for the errors
/// of [`within_limits`].
pub(super) enum Given<'a> {
    /// `initial.q` or `initial.v` in the gait file (by name or as a list).
    Key(&'static str, &'a toml::Spanned<Coords>),
    /// `initial.state`'s file.
    State(&'a toml::Spanned<String>),
    /// Not given (velocities default to 0).
    Default,
}

/// Refuses an initial position outside the URDF's position limits of its
/// coordinate, or a velocity above its velocity limit (a robot without
/// limits, `±inf`, accepts any): the error names the gait file, the line
/// of the entry, the key, the value, the limit and the fix.
pub(super) fn within_limits<R: TaskSpace>(
    gait: &GaitFile,
    robot: &R,
    x0: &[f64],
    coords: &[String],
    (q, v): (Given<'_>, Given<'_>),
) -> Result<(), GaitFileError> {
    let nv = coords.len();
    let (pl, vl) = (robot.position_limits(), robot.velocity_limits());
    for (i, name) in coords.iter().enumerate() {
        let (lo, hi) = pl
            .get(i)
            .copied()
            .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        let value = x0[i];
        if value < lo || value > hi {
            let what = if unlisted(&q, name) {
                format!(
                    "{name} is not given, so it keeps its default {value}, which is outside the URDF's position limits [{lo}, {hi}]"
                )
            } else {
                format!("{name} = {value} is outside the URDF's position limits [{lo}, {hi}]")
            };
            let fix = format!(
                "give {name} a position in [{lo}, {hi}] (or widen the joint's <limit> in the URDF)"
            );
            return Err(located(gait, &q, "q", name, what, fix));
        }
        let limit = vl.get(i).copied().unwrap_or(f64::INFINITY);
        let value = x0[nv + i];
        if value.abs() > limit {
            let what =
                format!("{name} = {value} is above the URDF's velocity limit {limit} in magnitude");
            let fix = format!(
                "give {name} a velocity in [-{limit}, {limit}] (or raise the joint's <limit velocity> in the URDF)"
            );
            return Err(located(gait, &v, "v", name, what, fix));
        }
    }
    Ok(())
}

/// Whether `given` is a table by name that leaves `name` out (so the
/// coordinate keeps its default).
fn unlisted(given: &Given<'_>, name: &str) -> bool {
    matches!(given, Given::Key(_, c) if matches!(c.get_ref(), Coords::Named(m) if !m.contains_key(name)))
}

/// The error of coordinate `name` of part `part` (`q` or `v`) given by
/// `given`: at the entry's line and key when it is given by name.
fn located(
    gait: &GaitFile,
    given: &Given<'_>,
    part: &str,
    name: &str,
    what: String,
    fix: String,
) -> GaitFileError {
    match given {
        Given::Key(key, c) => match c.get_ref() {
            Coords::Named(m) if !m.contains_key(name) => gait.err(c.span(), *key, what, fix),
            Coords::Named(_) => {
                let at = entry_offset(&gait.text, c.span(), name);
                gait.err(at..at, format!("{key}.{name}"), what, fix)
            }
            Coords::List(_) => gait.err(c.span(), *key, what, fix),
        },
        Given::State(file) => {
            let dir = gait.path().parent().unwrap_or(std::path::Path::new(""));
            let path = dir.join(file.get_ref());
            let what = format!("{}: {part}.{what}", path.display());
            gait.err(file.span(), "initial.state", what, fix)
        }
        // a default (0 velocity) within every limit never gets here
        Given::Default => gait.err(0..0, format!("initial.{part}"), what, fix),
    }
}

/// Byte offset of key `name` (bare or quoted, followed by `=`) in the
/// table at `span` of `text` (an inline table, or a `[header]` table up to
/// the next header); the table's start if it cannot be found.
fn entry_offset(text: &str, span: std::ops::Range<usize>, name: &str) -> usize {
    let Some(rest) = text.get(span.start..) else {
        return span.start;
    };
    // a header's span is the header: its table runs to the next header
    let header = rest.starts_with('[');
    let len = if header {
        let body = span.end.saturating_sub(span.start).min(rest.len());
        rest[body..].find("\n[").map_or(rest.len(), |k| body + k)
    } else {
        span.end.saturating_sub(span.start).min(rest.len())
    };
    let table = &rest[..len];
    let key_char = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    let mut from = 0;
    while let Some(k) = table[from..].find(name) {
        let at = from + k;
        let before = table[..at].chars().next_back();
        let after = table[at + name.len()..].trim_start_matches(['"', '\'']);
        let starts = before.is_none_or(|c| !key_char(c));
        if starts && after.trim_start().starts_with('=') {
            return span.start + at;
        }
        from = at + name.len();
    }
    span.start
}
