//! The study's command line (`--samples`, `--batch-ms`, `--n`, `--out-dir`)
//! and its typed error.

use std::path::PathBuf;
use std::time::Duration;

const USAGE: &str = "\
rbdgen-scaling: the seed paper's Fig. 2 on rbdgen's generated pendubots

USAGE: cargo run --release --manifest-path scaling/Cargo.toml -- [OPTIONS]

OPTIONS:
  --samples K     timed batches per measurement, interleaved over all sizes;
                  the median is reported [default: 31]
  --batch-ms T    target length of one batch in milliseconds [default: 10]
  --n LIST        comma-separated subset of the compiled sizes, e.g. \"2,4,8\"
                  [default: all compiled]
  --out-dir DIR   where scaling.csv and scaling.svg go [default: scaling/out]
  -h, --help      this text

The compiled sizes are chosen at build time: RBDGEN_SCALING_N=\"2,4,8\" cargo build ...";

/// Why the study could not run: typed, so each kind names what to fix.
#[derive(Debug)]
pub(crate) enum StudyError {
    /// The command line is wrong (the message says how to fix it).
    Usage(String),
    /// The study state of one pendubot is not usable.
    Study { n: usize, message: String },
    /// A file or directory could not be written.
    Io {
        what: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    /// The figure could not be drawn.
    Plot { path: PathBuf, message: String },
}

impl std::fmt::Display for StudyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StudyError::Usage(m) => f.write_str(m),
            StudyError::Study { n, message } => write!(f, "n = {n}: {message}"),
            StudyError::Io { what, path, source } => {
                write!(f, "cannot {what} {}: {source}", path.display())
            }
            StudyError::Plot { path, message } => {
                write!(f, "drawing {}: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for StudyError {}

impl From<String> for StudyError {
    fn from(m: String) -> Self {
        StudyError::Usage(m)
    }
}

pub(crate) struct Options {
    pub(crate) samples: usize,
    pub(crate) batch: Duration,
    pub(crate) ns: Vec<usize>,
    pub(crate) out_dir: PathBuf,
}

fn parse_list(s: &str) -> Result<Vec<usize>, StudyError> {
    let mut ns = Vec::new();
    for p in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        ns.push(
            p.parse::<usize>()
                .map_err(|_| format!("--n {s:?}: {p:?} is not an integer; give e.g. --n 2,4,8"))?,
        );
    }
    if ns.is_empty() {
        return Err(StudyError::Usage(format!(
            "--n {s:?} names no size; give e.g. --n 2,4,8"
        )));
    }
    ns.sort_unstable();
    ns.dedup();
    Ok(ns)
}

pub(crate) fn parse_args() -> Result<Options, StudyError> {
    let mut o = Options {
        samples: 31,
        batch: Duration::from_millis(10),
        ns: crate::robots::NS.to_vec(),
        out_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("out"),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let (flag, inline) = match a.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f.to_string(), Some(v.to_string())),
            _ => (a.clone(), None),
        };
        if flag == "-h" || flag == "--help" {
            println!("{USAGE}");
            std::process::exit(0);
        }
        let mut value = || {
            inline
                .clone()
                .or_else(|| args.next())
                .ok_or_else(|| format!("{flag} needs a value (see --help)"))
        };
        match flag.as_str() {
            "--samples" => {
                let v = value()?;
                o.samples = v
                    .parse()
                    .ok()
                    .filter(|&k: &usize| k >= 1)
                    .ok_or_else(|| format!("--samples {v:?}: give an integer >= 1"))?;
            }
            "--batch-ms" => {
                let v = value()?;
                let ms: f64 = v
                    .parse()
                    .ok()
                    .filter(|&t: &f64| t > 0.0 && t.is_finite())
                    .ok_or_else(|| format!("--batch-ms {v:?}: give a positive number"))?;
                o.batch = Duration::from_secs_f64(ms / 1e3);
            }
            "--n" => {
                let ns = parse_list(&value()?)?;
                if let Some(&bad) = ns.iter().find(|n| !crate::robots::NS.contains(n)) {
                    return Err(StudyError::Usage(format!(
                        "--n: n = {bad} is not compiled in (compiled: {:?}); rebuild with \
                         RBDGEN_SCALING_N=\"...\" listing it",
                        crate::robots::NS
                    )));
                }
                o.ns = ns;
            }
            "--out-dir" => o.out_dir = PathBuf::from(value()?),
            _ => {
                return Err(StudyError::Usage(format!(
                    "unknown argument {a:?} (see --help)"
                )));
            }
        }
    }
    Ok(o)
}
