//! `rbdgen bench-ddp --problem anymal-* --noise-sigmas ...`: Crocoddyl's
//! noise protocol (shared/anchors/crocoddyl/RESULTS.md). From the converged
//! solution `(x*, u*)`, Wiener noise `w_k = σ Σ_{j≤k} √h ξ_j` on the
//! controls of the running knots (impact nodes have none); each realization
//! is solved from two starts: **multishoot** (`xs = x*` with the gaps the
//! noisy controls open, `us = u* + w`, multiple shooting) and **rollout**
//! (single shooting from the rollout of `u* + w`), for at most `iterations`
//! iterations. A run counts as converged when the solver stops on its cost
//! tolerance with the gaps closed, and as back when its cost is within
//! 1e-6 (relative) of the nominal optimum.

use crate::ddp::anymal::{anymal_problem, anymal_solver};
use crate::ddp::choice::{GaitChoice, mode_name};
use crate::ddp::io::{Console, DdpCliError, OutDir, finite, write};
use rbdgen_ddp::{DdpSolver, SecondOrder, Shooting};
use rbdgen_gaits::problems::anymal;
use rbdgen_runtime::util::{Normal, median};
use serde::Serialize;
use std::path::Path;

/// One row of the protocol: a σ, a start and a mode over all realizations.
#[derive(Debug, Serialize)]
pub struct NoiseRow {
    /// Wiener scale (N·m/√s).
    pub sigma: f64,
    /// `multishoot` or `rollout`.
    pub start: &'static str,
    /// Second-order mode.
    pub mode: String,
    /// Runs that converged (cost tolerance met, gaps closed).
    pub converged: usize,
    /// Runs back at the nominal optimum (relative cost difference ≤ 1e-6).
    pub back: usize,
    /// Realizations.
    pub runs: usize,
    /// Median iterations.
    pub iterations: f64,
    /// Median solve time (s).
    pub seconds: f64,
}

/// The protocol's settings.
#[derive(Clone, Debug)]
pub struct NoiseSpec<'a> {
    /// The gait (an ANYmal problem).
    pub gait: GaitChoice,
    /// Wiener scales.
    pub sigmas: &'a [f64],
    /// Realizations per σ.
    pub runs: usize,
    /// Iteration cap per solve.
    pub iterations: usize,
    /// Seed of the first realization (realization `r` uses `seed + r`).
    pub seed: u64,
    /// Modes.
    pub modes: &'a [SecondOrder],
}

/// Runs the protocol, prints its table and writes `bench_anymal_noise.json`.
pub fn anymal_noise(spec: &NoiseSpec<'_>, out: &Path) -> Result<(), DdpCliError> {
    for &s in spec.sigmas {
        if !(s.is_finite() && (0.0..=1e6).contains(&s)) {
            return Err(DdpCliError::BadValue {
                option: "noise-sigmas",
                value: s,
                fix: "give Wiener scales from 0 to 1e6 N m / sqrt(s)",
            });
        }
    }
    for (option, value) in [("runs", spec.runs), ("iterations", spec.iterations)] {
        if !(1..=10_000).contains(&value) {
            return Err(DdpCliError::Count {
                option,
                value,
                fix: "give from 1 to 10000",
            });
        }
    }
    let _held = OutDir::hold(out)?;
    let con = Console::default();
    // the nominal optimum, full second order from Crocoddyl's warm start
    let mut nominal = anymal_solver(spec.gait, anymal::options(SecondOrder::Mrneac, 200))?;
    let r = nominal.solve();
    let xs = nominal.states().to_vec();
    // the running nodes' controls (impact nodes have none)
    let us: Vec<_> = nominal
        .controls()
        .iter()
        .filter(|u| !u.is_empty())
        .cloned()
        .collect();
    let best = r.cost;
    let h = nominal.problem_mut().phase_h(0);
    con.line(&format!(
        "nominal: {} iterations, cost {best:.9e}; {} realizations per sigma, at most {} iterations",
        r.iterations, spec.runs, spec.iterations
    ));
    con.line(&format!(
        "{:>6} {:>10} {:>7} {:>5} {:>5} {:>6} {:>9}",
        "sigma", "start", "mode", "conv", "back", "iters", "time ms"
    ));
    let mut rows = Vec::new();
    for &sigma in spec.sigmas {
        let noisy: Vec<_> = (0..spec.runs as u64)
            .map(|r| {
                let mut rng = Normal::new(spec.seed + r);
                let mut acc = vec![0.0; us.iter().map(|u| u.len()).max().unwrap_or(0)];
                us.iter()
                    .map(|u| {
                        let mut u = u.clone();
                        for (c, ui) in u.iter_mut().enumerate() {
                            acc[c] += h.sqrt() * rng.sample();
                            *ui += sigma * acc[c];
                        }
                        u
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        for (start, shooting) in [
            ("multishoot", Shooting::Multiple),
            ("rollout", Shooting::Single),
        ] {
            for &mode in spec.modes {
                let (mut it, mut t) = (Vec::new(), Vec::new());
                let (mut converged, mut back) = (0, 0);
                for u0 in &noisy {
                    let options = rbdgen_ddp::DdpOptions {
                        shooting,
                        ..anymal::options(mode, spec.iterations)
                    };
                    let problem = anymal_problem(spec.gait)?;
                    // a rollout that fails (non-finite) is a run that failed
                    let solver = match shooting {
                        Shooting::Multiple => DdpSolver::with_guess(problem, options, &xs, u0),
                        Shooting::Single => DdpSolver::new(problem, options, u0),
                    };
                    let Ok(mut s) = solver else {
                        it.push(0.0);
                        t.push(0.0);
                        continue;
                    };
                    let r = s.solve();
                    let ok = r.converged_at.is_some() && r.cost.is_finite() && s.max_gap() <= 1e-9;
                    converged += usize::from(ok);
                    back += usize::from(ok && (r.cost - best).abs() <= 1e-6 * best.abs());
                    it.push(r.iterations as f64);
                    t.push(r.seconds);
                }
                let row = NoiseRow {
                    sigma,
                    start,
                    mode: mode_name(mode).into(),
                    converged,
                    back,
                    runs: spec.runs,
                    iterations: finite("the median iterations", median(&mut it).unwrap_or(0.0))?,
                    seconds: finite("the median solve time", median(&mut t).unwrap_or(0.0))?,
                };
                con.line(&format!(
                    "{:>6} {:>10} {:>7} {:>2}/{:<2} {:>2}/{:<2} {:>6} {:>9.1}",
                    row.sigma,
                    row.start,
                    row.mode,
                    row.converged,
                    row.runs,
                    row.back,
                    row.runs,
                    row.iterations,
                    1e3 * row.seconds
                ));
                rows.push(row);
            }
        }
    }
    let file = out.join("bench_anymal_noise.json");
    write(&file, &serde_json::to_string_pretty(&rows)?)?;
    con.line(&format!("wrote {}", file.display()));
    con.finish()
}
