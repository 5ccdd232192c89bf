//! `rbdgen ddp --problem anymal-*`: Crocoddyl's own ANYmal problems
//! (`rbdgen_gaits::problems::anymal`) on the generated ANYmal, from
//! Crocoddyl's warm start, and their side-view stick frames; and
//! `rbdgen bench-ddp --problem anymal-*`: cold solves per mode, optionally
//! against Crocoddyl FDDP's (`scripts/crocoddyl_eval.py --solve --json`).

use crate::ddp::anchor::anchor_numbers;
use crate::ddp::choice::{GaitChoice, mode_name};
use crate::ddp::frames::{Stick, tree_frames};
use crate::ddp::io::{Console, DdpCliError, OutDir, finite, write};
pub use crate::robots::anymal::Generated as Anymal;
use rbdgen_ddp::SecondOrder;
use rbdgen_ddp::{DdpOptions, DdpSolver, ShootingProblem, ShootingProblemError};
use rbdgen_gaits::problems::anymal;
use rbdgen_runtime::util::median;
use serde::Serialize;
use std::path::Path;

/// Crocoddyl's ANYmal problem `gait` on the generated ANYmal from
/// Crocoddyl's warm start (x0 everywhere, quasi-static controls), with
/// `options` (e.g. `anymal::options`: Crocoddyl-like, multiple shooting).
pub fn anymal_solver(
    gait: GaitChoice,
    options: DdpOptions,
) -> Result<DdpSolver<Anymal>, ShootingProblemError> {
    anymal::solver(anymal_problem(gait)?, options)
}

/// Crocoddyl's ANYmal problem `gait` on the generated ANYmal (bounding for
/// any gait that is not walking or jumping).
pub fn anymal_problem(gait: GaitChoice) -> Result<ShootingProblem<Anymal>, ShootingProblemError> {
    let robot = Anymal::new();
    let x0 = anymal::standing_state(&robot)?;
    match gait {
        GaitChoice::AnymalWalking => anymal::walking(robot, &x0, anymal::GaitSpec::walking()),
        GaitChoice::AnymalJumping => anymal::jumping(robot, &x0, anymal::JumpSpec::default()),
        _ => anymal::bounding(robot, &x0, anymal::GaitSpec::bounding()),
    }
}

/// Stick frames of ANYmal: its kinematic tree (trunk, hips, knees, feet),
/// side and front views ([`tree_frames`]).
pub fn anymal_frames(s: &mut DdpSolver<Anymal>) -> Vec<Stick> {
    let model = crate::robots::find("anymal").map(crate::robots::model);
    model.map_or_else(Vec::new, |m| tree_frames(&m, s.states()))
}

/// One mode's cold solves from Crocoddyl's warm start (medians).
#[derive(Clone, Debug, Serialize)]
pub struct AnymalSolve {
    /// Mode.
    pub mode: String,
    /// Solves that converged, of `reps`.
    pub converged: usize,
    /// Repetitions.
    pub reps: usize,
    /// Median iterations.
    pub iterations: f64,
    /// Median backward sweeps per solve.
    pub sweeps: f64,
    /// Median solve time (s).
    pub seconds: f64,
    /// Median final cost.
    pub cost: f64,
    /// At the last solve's optimum, medians of `reps`: linearization (all
    /// nodes' dynamics and cost derivatives), one backward sweep, one
    /// rollout (ms).
    pub linearize_ms: f64,
    /// See `linearize_ms`.
    pub backward_ms: f64,
    /// See `linearize_ms`.
    pub rollout_ms: f64,
}

/// The median wall time (s) of `reps` calls of `f`.
fn time_median(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let start = std::time::Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut t).unwrap_or(f64::NAN)
}

/// Crocoddyl FDDP's median solve time (ms), iterations and cost from an
/// anchor JSON (`scripts/crocoddyl_eval.py --solve --json`).
fn read_fddp(path: &Path) -> Result<(f64, f64, f64), DdpCliError> {
    let [t, it, c] = anchor_numbers(
        path,
        [
            ("solve_FDDP", "time_ms_median"),
            ("solve_FDDP", "iters_median"),
            ("solve_FDDP", "cost_median"),
        ],
        "crocoddyl_eval.py --solve --json",
    )?;
    Ok((t, it, c))
}

/// `rbdgen bench-ddp --problem anymal-*`: `reps` cold solves per mode from
/// Crocoddyl's warm start with `anymal::options`, medians of iterations,
/// backward sweeps and solve time; with `anchor`, the ratios to Crocoddyl
/// FDDP's median solve time.
pub fn bench_anymal(
    gait: GaitChoice,
    reps: usize,
    modes: &[SecondOrder],
    anchor: Option<&Path>,
    out: &Path,
) -> Result<(), DdpCliError> {
    let _held = OutDir::hold(out)?;
    let anchor = anchor.map(|p| read_fddp(p).map(|a| (p, a))).transpose()?;
    let con = Console::default();
    con.line(&format!(
        "{:>7} {:>6} {:>6} {:>7} {:>9} {:>14} | {:>9} {:>9} {:>9}",
        "mode", "conv", "iters", "sweeps", "solve ms", "cost", "linear ms", "bwd ms", "roll ms"
    ));
    let mut rows = Vec::new();
    for &mode in modes {
        let name = mode_name(mode);
        let (mut it, mut sw, mut t, mut c) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut converged = 0;
        let mut last = None;
        for _ in 0..reps {
            let mut s = anymal_solver(gait, anymal::options(mode, 100))?;
            let r = s.solve();
            converged += usize::from(r.converged_at.is_some());
            it.push(r.iterations as f64);
            sw.push(s.history().iter().map(|h| h.sweeps).sum::<usize>() as f64);
            t.push(r.seconds);
            c.push(r.cost);
            last = Some(s);
        }
        let (mut lin, mut bwd, mut roll) = (f64::NAN, f64::NAN, f64::NAN);
        if let Some(mut s) = last {
            lin = time_median(reps, || {
                let _ = s.linearize();
            });
            bwd = time_median(reps, || {
                s.expected_reduction();
            });
            roll = time_median(reps, || {
                s.trial_cost(1.0);
            });
        }
        let med = |what: &str, v: &mut Vec<f64>| {
            finite(
                &format!("the median {what} of mode {name}"),
                median(v).unwrap_or(f64::NAN),
            )
        };
        let row = AnymalSolve {
            mode: name.into(),
            converged,
            reps,
            iterations: med("iterations", &mut it)?,
            sweeps: med("sweeps", &mut sw)?,
            seconds: med("solve time", &mut t)?,
            cost: med("cost", &mut c)?,
            linearize_ms: 1e3 * lin,
            backward_ms: 1e3 * bwd,
            rollout_ms: 1e3 * roll,
        };
        con.line(&format!(
            "{:>7} {:>3}/{:<2} {:>6} {:>7} {:>9.1} {:>14.8e} | {:>9.3} {:>9.3} {:>9.3}",
            row.mode,
            row.converged,
            reps,
            row.iterations,
            row.sweeps,
            1e3 * row.seconds,
            row.cost,
            row.linearize_ms,
            row.backward_ms,
            row.rollout_ms
        ));
        rows.push(row);
    }
    con.line(&format!(
        "medians of {reps} cold solves from Crocoddyl's warm start"
    ));
    if let Some((path, (ms, iters, cost))) = anchor {
        con.line(&format!(
            "Crocoddyl FDDP ({}): {iters} iterations, {ms:.1} ms, cost {cost:.4}",
            path.display()
        ));
        for r in &rows {
            con.line(&format!(
                "  {:>7}: solve time / FDDP's = {:.3}, iterations / FDDP's = {:.2}",
                r.mode,
                finite("the anchor ratio", 1e3 * r.seconds / ms)?,
                r.iterations / iters
            ));
        }
    }
    let file = out.join("bench_anymal.json");
    write(&file, &serde_json::to_string_pretty(&rows)?)?;
    con.line(&format!("wrote {}", file.display()));
    con.finish()
}
