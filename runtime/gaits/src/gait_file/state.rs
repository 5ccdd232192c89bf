//! `initial.state`: a state file `{"q": {name: value}, "v": {name: value}}`
//! (read by [`crate::state_file`], the one reader), relative to the gait
//! file, every coordinate in `q`.

use super::GaitFile;
use super::error::GaitFileError;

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
