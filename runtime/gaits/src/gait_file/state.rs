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
    crate::state_file::read(&path, coords).map_err(|e| {
        gait.err(
            file.span(),
            "initial.state",
            e.to_string(),
            "correct the state file, or give the path (relative to the gait file) of a {\"q\": {...}, \"v\": {...}} state file",
        )
    })
}
