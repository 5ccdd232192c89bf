//! The leaf of the `ddp` commands (it imports no other CLI module but the
//! export's error type): [`DdpCliError`], [`Console`] (standard output
//! that a closed pipe silences), the output folder held for one run
//! ([`OutDir`]), atomic file writing ([`write`], [`write_with`]) and the
//! refusal of an output path that is one of the run's inputs or files
//! ([`refuse_inputs`]).
//!
//! Every file is written to a temporary file in its folder and renamed
//! over its name: a reader sees the old file or the new one, never a mix;
//! a symbolic link planted under the name is replaced, never followed.

use crate::pinocchio_export::ExportError;
use rbdgen_ddp::ShootingProblemError;
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// The lock file a run holds in its output folder.
pub const LOCK_FILE: &str = ".rbdgen.lock";

/// Why `rbdgen ddp` or `rbdgen bench-ddp` failed.
#[derive(Debug, thiserror::Error)]
pub enum DdpCliError {
    /// The problem or its initial guess is invalid.
    #[error(transparent)]
    Problem(#[from] ShootingProblemError),
    /// The output directory cannot be created or written.
    #[error("cannot write into the output directory {}: {source}; choose a writable one with --out", path.display())]
    OutDir {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Another run holds the output directory.
    #[error(
        "the output directory {} is in use by another rbdgen run ({holder}); wait for it to finish or choose another folder with --out",
        path.display()
    )]
    Busy {
        /// The directory.
        path: PathBuf,
        /// Who holds it, as its lock file says.
        holder: String,
    },
    /// An output path that would overwrite an input of the run or a file
    /// the run writes itself.
    #[error("{option}: {} is {what}; the run would overwrite it: {fix}", path.display())]
    OutputIsInput {
        /// The option naming the path.
        option: &'static str,
        /// The file that would be written.
        path: PathBuf,
        /// What the file already is.
        what: String,
        /// What to give instead.
        fix: &'static str,
    },
    /// A file cannot be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Standard output failed (other than a closed pipe).
    #[error("standard output: {0}")]
    Stdout(std::io::Error),
    /// A count option that cannot give a result.
    #[error("--{option} {value}: {fix}")]
    Count {
        /// The option.
        option: &'static str,
        /// The value given.
        value: usize,
        /// What to give instead.
        fix: &'static str,
    },
    /// A real-valued option out of its range.
    #[error("--{option} {value}: {fix}")]
    BadValue {
        /// The option.
        option: &'static str,
        /// The value given.
        value: f64,
        /// How to fix it.
        fix: &'static str,
    },
    /// A number to print is NaN or infinite.
    #[error("{what} is {value}, not a finite number: the result cannot be reported")]
    NotFinite {
        /// The quantity.
        what: String,
        /// Its value.
        value: f64,
    },
    /// The converged trajectory could not be linearized for timing.
    #[error("timing the converged trajectory of mode {mode}: {source}")]
    Linearize {
        /// The mode.
        mode: &'static str,
        /// The cause.
        source: ShootingProblemError,
    },
    /// The Crocoddyl anchor file cannot be read or is not its JSON.
    #[error("the anchor {}: {message}", path.display())]
    Anchor {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A saved `bench_ddp.json` (`rbdgen replot-bench`) cannot be read or
    /// is not a benchmark's.
    #[error("{}: {message}; run `rbdgen bench-ddp --out DIR` to write it", path.display())]
    Saved {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// JSON serialization failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// `--export-pinocchio` cannot convert this robot or trajectory.
    #[error("--export-pinocchio: {0}")]
    Export(#[from] ExportError),
}

/// `v`, or an error naming `what` if it is not finite.
pub fn finite(what: &str, v: f64) -> Result<f64, DdpCliError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(DdpCliError::NotFinite {
            what: what.to_string(),
            value: v,
        })
    }
}

/// Standard output that a closed pipe silences instead of ending the
/// command: after the first failed write nothing more is printed; a
/// failure other than a broken pipe is reported by [`Console::finish`].
/// Cloneable into the solver's per-iteration callback.
#[derive(Clone, Debug, Default)]
pub struct Console(Arc<Mutex<ConsoleState>>);

#[derive(Debug, Default)]
struct ConsoleState {
    closed: bool,
    error: Option<std::io::Error>,
}

impl Console {
    /// Prints `s` and a newline (nothing once the output is closed).
    pub fn line(&self, s: &str) {
        let mut st = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if st.closed {
            return;
        }
        let mut out = std::io::stdout().lock();
        if let Err(e) = out
            .write_all(s.as_bytes())
            .and_then(|()| out.write_all(b"\n"))
        {
            st.closed = true;
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                st.error = Some(e);
            }
        }
    }

    /// Flushes; an error if writing failed for another reason than a
    /// closed pipe.
    pub fn finish(&self) -> Result<(), DdpCliError> {
        let mut st = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if !st.closed
            && let Err(e) = std::io::stdout().lock().flush()
        {
            st.closed = true;
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                st.error = Some(e);
            }
        }
        match st.error.take() {
            Some(e) => Err(DdpCliError::Stdout(e)),
            None => Ok(()),
        }
    }
}

/// An output folder held by this run: created, locked (an OS advisory lock
/// on [`LOCK_FILE`] in it, released when the value drops or the process
/// ends) and probed for writing with a file no other run uses.
#[derive(Debug)]
pub struct OutDir {
    path: PathBuf,
    _lock: std::fs::File,
}

impl OutDir {
    /// Creates `dir`, takes its lock (a second run gets
    /// [`DdpCliError::Busy`] naming the holder) and checks that a file can
    /// be written into it, before any optimization runs.
    pub fn hold(dir: &Path) -> Result<OutDir, DdpCliError> {
        let fail = |source| DdpCliError::OutDir {
            path: dir.to_path_buf(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(fail)?;
        let lock_path = dir.join(LOCK_FILE);
        let mut lock = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lock_path)
            .map_err(fail)?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&lock_path)
                    .ok()
                    .map(|s| s.trim().to_string())
                    .filter(|s| !s.is_empty())
                    .unwrap_or_else(|| "a process that has not yet named itself".into());
                return Err(DdpCliError::Busy {
                    path: dir.to_path_buf(),
                    holder,
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(fail(e)),
        }
        lock.set_len(0)
            .and_then(|()| write!(lock, "pid {}", std::process::id()))
            .map_err(fail)?;
        // the probe's name is this process's own: no other run removes it
        let probe = temp_name(&dir.join("write-probe"));
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&probe)
            .map_err(fail)?;
        std::fs::remove_file(&probe).map_err(fail)?;
        Ok(OutDir {
            path: dir.to_path_buf(),
            _lock: lock,
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// A name beside `path` that no other process or call uses, ending with
/// `path`'s own file name (so its extension is kept).
fn temp_name(path: &Path) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map_or("file".into(), |n| n.to_string_lossy());
    let tmp = format!(".rbdgen-{}-{n}.{name}", std::process::id());
    path.with_file_name(tmp)
}

/// Writes `path` atomically with `write`, which writes the temporary
/// file it is given: on success that file is renamed over `path`
/// (replacing the file, or a symbolic link, of that name), on failure it
/// is removed and `path` is left as it was.
pub fn write_with<E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), WriteFailure<E>> {
    let tmp = temp_name(path);
    let result = write(&tmp).map_err(WriteFailure::Writer).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|source| WriteFailure::Io(path.to_path_buf(), source))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Why [`write_with`] failed: the writer's own error, or the rename.
#[derive(Debug)]
pub enum WriteFailure<E> {
    /// The writer failed.
    Writer(E),
    /// Renaming the file into place failed.
    Io(PathBuf, std::io::Error),
}

/// Writes `text` into `path` atomically (see [`write_with`]).
pub fn write(path: &Path, text: &str) -> Result<(), DdpCliError> {
    let created = |tmp: &Path| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(tmp)?;
        f.write_all(text.as_bytes())
    };
    write_with(path, created).map_err(|e| {
        let source = match e {
            WriteFailure::Writer(e) | WriteFailure::Io(_, e) => e,
        };
        DdpCliError::Write {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// Checks that `file` can be written (creating its folder), leaving no
/// file behind.
pub fn prepare_file(file: &Path) -> Result<(), DdpCliError> {
    let fail = |source| DdpCliError::Write {
        path: file.to_path_buf(),
        source,
    };
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(fail)?;
    }
    let probe = temp_name(file);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .map_err(fail)?;
    std::fs::remove_file(&probe).map_err(fail)
}

/// `name` (user input, e.g. a file's stem) as one plain folder name: only
/// ASCII letters, digits, `-`, `_` and inner dots kept (anything else
/// becomes `_`), no leading dot, never empty, `.` or `..` (then
/// `fallback`), never a path with a separator or a root.
pub fn folder_name(name: &str, fallback: &str) -> String {
    let plain: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let plain = plain.trim_start_matches('.');
    if plain.is_empty() {
        fallback.to_string()
    } else {
        plain.to_string()
    }
}

/// `path` made absolute with every existing ancestor's symbolic links
/// resolved (the part that does not exist yet appended, `.` and `..`
/// applied), so that two spellings of one file compare equal.
pub fn resolved(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut base = abs.as_path();
    loop {
        if let Ok(c) = base.canonicalize() {
            let mut out = c;
            for part in rest.iter().rev() {
                match part {
                    Component::ParentDir => {
                        out.pop();
                    }
                    Component::Normal(p) => out.push(p),
                    _ => {}
                }
            }
            return out;
        }
        match (base.parent(), base.components().next_back()) {
            (Some(parent), Some(last)) => {
                rest.push(last);
                base = parent;
            }
            _ => return abs,
        }
    }
}

/// Whether `a` and `b` are one file: the same device and inode where both
/// exist (hard links included), else the same [`resolved`] path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        use std::os::unix::fs::MetadataExt;
        return x.dev() == y.dev() && x.ino() == y.ino();
    }
    resolved(a) == resolved(b)
}

/// Refuses `path` (given by `option`) when it is one of `inputs` (each
/// with what it is) or a file the run writes into `out` (`own`, names in
/// `out`), compared as files, not as spellings.
pub fn refuse_inputs(
    option: &'static str,
    path: &Path,
    inputs: &[(&Path, &str)],
    out: &Path,
    own: &[&str],
) -> Result<(), DdpCliError> {
    let refuse = |what: String| DdpCliError::OutputIsInput {
        option,
        path: path.to_path_buf(),
        what,
        fix: "give a new file name",
    };
    for (input, what) in inputs {
        if same_file(path, input) {
            return Err(refuse(format!("{what} ({})", input.display())));
        }
    }
    for name in own.iter().copied().chain([LOCK_FILE]) {
        if same_file(path, &out.join(name)) {
            return Err(refuse(format!(
                "the run's own {name} in its output folder {}",
                out.display()
            )));
        }
    }
    if resolved(path) == resolved(out) || path.is_dir() {
        return Err(refuse("a folder".into()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{resolved, same_file};
    use std::path::Path;

    #[test]
    fn folder_names_are_plain() {
        use super::folder_name;
        for (name, want) in [
            ("..", "gait"),
            (".", "gait"),
            ("", "gait"),
            ("...", "gait"),
            ("/etc", "_etc"),
            ("a/../b", "a_.._b"),
            ("C:\\x", "C__x"),
            (".hidden", "hidden"),
            ("trot v2.1", "trot_v2.1"),
        ] {
            let got = folder_name(name, "gait");
            assert_eq!(got, want, "{name:?}");
            let p = std::path::Path::new(&got);
            assert_eq!(p.components().count(), 1, "{got}");
            assert!(matches!(
                p.components().next(),
                Some(std::path::Component::Normal(_))
            ));
        }
    }

    #[test]
    fn spellings_of_one_file_are_the_same_file() {
        let dir = std::env::temp_dir().join(format!("rbdgen-io-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("a")).unwrap();
        std::fs::write(dir.join("a/f.json"), "{}").unwrap();
        assert!(same_file(
            &dir.join("a/../a/./f.json"),
            &dir.join("a/f.json")
        ));
        assert!(same_file(&dir.join("a/new/../g"), &dir.join("a/g")));
        assert!(!same_file(&dir.join("a/g"), &dir.join("a/f.json")));
        assert_eq!(resolved(Path::new("x/../y")), resolved(Path::new("y")));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
