//! Redraws `bench_ddp.png` from a saved `bench_ddp.json` (the timings of
//! `rbdgen bench-ddp`) without re-running the benchmark:
//!
//!     cargo run --release --example replot_bench -- results/bench_ddp
use std::path::PathBuf;

// the figures are the binary's modules: compiled here from their source
#[path = "../src"]
#[allow(dead_code)]
mod src {
    pub mod figures;
    pub mod ddp {
        pub mod files;
        pub mod frames;
    }
}
use src::{ddp, figures};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or("results/bench_ddp".into()),
    );
    let runs: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bench_ddp.json"))?)?;
    let mut modes: Vec<String> = Vec::new();
    for r in &runs {
        let m = r["mode"].as_str().unwrap_or("?").to_string();
        if !modes.contains(&m) {
            modes.push(m);
        }
    }
    let series: Vec<(&str, Vec<f64>)> = modes
        .iter()
        .map(|m| {
            let t = runs.iter().filter(|r| r["mode"] == m.as_str());
            (
                m.as_str(),
                t.filter_map(|r| r["seconds"].as_f64()).collect(),
            )
        })
        .collect();
    let iterations = runs
        .first()
        .and_then(|r| r["iterations"].as_u64())
        .unwrap_or(0);
    let title = format!("Time per run ({iterations} iterations), planar bounding");
    figures::bench::strip(&dir.join("bench_ddp.png"), &title, &series)?;
    println!("wrote {}", dir.join("bench_ddp.png").display());
    Ok(())
}
