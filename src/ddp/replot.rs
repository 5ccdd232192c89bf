//! `rbdgen replot-bench DIR` (hidden): redraws `bench_ddp.png` from the
//! `bench_ddp.json` a `rbdgen bench-ddp` run saved in `DIR`, without
//! re-running the benchmark.

use crate::ddp::bench::bench_figure;
use crate::ddp::io::{Console, DdpCliError};
use serde::Deserialize;
use std::path::Path;

/// The largest `bench_ddp.json` read (a benchmark writes about 350 bytes
/// per run and mode).
pub const MAX_SAVED_BYTES: u64 = 256 << 20;

/// What the figure needs of one saved run (the other fields are ignored).
#[derive(Debug, Deserialize)]
struct SavedRun {
    mode: String,
    seconds: f64,
    iterations: usize,
}

/// Redraws `DIR/bench_ddp.png` from `DIR/bench_ddp.json`.
pub fn replot(dir: &Path) -> Result<(), DdpCliError> {
    let path = dir.join("bench_ddp.json");
    let fail = |message: String| DdpCliError::Saved {
        path: path.clone(),
        message,
    };
    let len = std::fs::metadata(&path)
        .map_err(|e| fail(e.to_string()))?
        .len();
    if len > MAX_SAVED_BYTES {
        return Err(fail(format!(
            "{len} bytes, more than the {MAX_SAVED_BYTES} a benchmark writes"
        )));
    }
    let text = std::fs::read_to_string(&path).map_err(|e| fail(e.to_string()))?;
    let runs: Vec<SavedRun> =
        serde_json::from_str(&text).map_err(|e| fail(format!("not a bench-ddp result: {e}")))?;
    let Some(first) = runs.first() else {
        return Err(fail("no runs in it".into()));
    };
    let mut modes: Vec<&str> = Vec::new();
    for r in &runs {
        if !modes.contains(&r.mode.as_str()) {
            modes.push(&r.mode);
        }
    }
    let series: Vec<(&str, Vec<f64>)> = modes
        .iter()
        .map(|&m| {
            let t = runs.iter().filter(|r| r.mode == m).map(|r| r.seconds);
            (m, t.collect())
        })
        .collect();
    let png = dir.join("bench_ddp.png");
    bench_figure(&png, first.iterations, &series)?;
    let con = Console::default();
    con.line(&format!("wrote {}", png.display()));
    con.finish()
}
