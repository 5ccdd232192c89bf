//! `rbdgen bench-ddp`: the seed paper's Fig. 3 noise protocol on the
//! planar bound, and the Mini Cheetah's cold solve and iteration parts per
//! mode (the problems and the noise are `rbdgen_gaits::problems`).

use crate::ddp::anchor::anchor_numbers;
use crate::ddp::choice::{GaitChoice, Variant, mode_name};
use crate::ddp::io::{Console, DdpCliError, OutDir, finite, write};
use crate::ddp::output::figure;
use crate::ddp::run::cheetah_solver;
use crate::ddp::solve::report_line;
use crate::figures;
use crate::robots::planar_quadruped::Generated as Planar;
use rbdgen_ddp::{DdpSolver, SecondOrder, SolveReport};
use rbdgen_gaits::problems::noisy_guess;
use rbdgen_gaits::problems::planar_bound::{self, BoundingSpec, bounding, options};
use rbdgen_runtime::ResidualDerivatives;
use rbdgen_runtime::util::median;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One protocol run's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Mode.
    pub mode: String,
    /// Realization.
    pub run: usize,
    /// Wall time (s).
    pub seconds: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Time per iteration (s).
    pub per_iteration: f64,
    /// Final cost.
    pub cost: f64,
    /// Final inequality violation.
    pub violation: f64,
    /// Final switching violation (m).
    pub switching: f64,
    /// First iteration with a cost change below the tolerance.
    pub converged_at: Option<usize>,
    /// Whether every value is finite.
    pub finite: bool,
    /// Backward sweeps over the run.
    pub sweeps: usize,
    /// Line-search rollouts over the run.
    pub rollouts: usize,
}

/// The most repetitions `--reps` may ask for (their times are kept).
const MAX_REPS: usize = 100_000;

/// Requires a count of at least one.
fn at_least_one(option: &'static str, value: usize, fix: &'static str) -> Result<(), DdpCliError> {
    if value == 0 {
        return Err(DdpCliError::Count { option, value, fix });
    }
    Ok(())
}

/// The median of `v`, or an error naming `what` (an empty set or a
/// non-finite median).
fn median_of(what: &str, v: &mut [f64]) -> Result<f64, DdpCliError> {
    finite(what, median(v).unwrap_or(f64::NAN))
}

/// The settings of `rbdgen bench-ddp` on the planar bound (the Fig. 3
/// protocol).
#[derive(Clone, Debug)]
pub struct PlanarBench {
    /// Noise realizations.
    pub runs: usize,
    /// Iterations per run.
    pub iterations: usize,
    /// Seed of the first realization.
    pub seed: u64,
    /// Wiener-noise scale on the controls (N m per sqrt(s)).
    pub u_noise: f64,
    /// Wiener-noise scale on the states (per sqrt(s)).
    pub x_noise: f64,
    /// The modes compared.
    pub modes: Vec<SecondOrder>,
    /// The runs' shooting and regularization schedule.
    pub variant: Variant,
}

/// `rbdgen bench-ddp`: the Fig. 3 protocol.
pub fn bench_planar(b: &PlanarBench, out: &Path) -> Result<(), DdpCliError> {
    at_least_one("runs", b.runs, "give at least one noise realization")?;
    at_least_one(
        "iterations",
        b.iterations,
        "give at least one iteration per run",
    )?;
    if b.modes.is_empty() {
        return Err(DdpCliError::Count {
            option: "modes",
            value: 0,
            fix: "give at least one of mrneac, tensor, none",
        });
    }
    let _held = OutDir::hold(out)?;
    let con = Console::default();
    let spec = BoundingSpec::default();
    // the nominal: the paper's method, full AL schedule
    let mut nominal =
        planar_bound::solver(Planar::new(), &spec, options(SecondOrder::Mrneac, 200))?;
    let rep = nominal.solve();
    con.line(&format!("nominal: {}", report_line(&rep)?));
    let xs = nominal.states().to_vec();
    let us = nominal.running_controls();
    let (sigma, beta) = nominal.multipliers();
    let mut results: Vec<RunResult> = Vec::new();
    con.line(&format!(
        "{} noisy initial trajectories x {} iterations per mode (Wiener noise: controls {} N m/sqrt(s), states {} /sqrt(s))",
        b.runs, b.iterations, b.u_noise, b.x_noise
    ));
    con.line(&format!(
        "{:>7} {:>4} {:>9} {:>10} {:>14} {:>10} {:>10} {:>6}",
        "mode", "run", "time s", "ms/iter", "cost", "viol", "switch", "conv@"
    ));
    for k in 0..b.runs {
        let (gx, gu) = noisy_guess(
            &xs,
            &us,
            spec.h,
            b.seed.wrapping_add(k as u64),
            b.u_noise,
            b.x_noise,
        );
        for &mode in &b.modes {
            let problem = bounding(Planar::new(), &spec)?;
            let o = b.variant.apply(options(mode, b.iterations));
            let mut s = DdpSolver::with_guess(problem, o, &gx, &gu)?;
            s.set_multipliers(sigma, &beta);
            let r = s.solve_inner(b.iterations);
            let res = run_result(&s, &r, mode, k);
            con.line(&format!(
                "{:>7} {:>4} {:>9.3} {:>10.3} {:>14.8e} {:>10.2e} {:>10.2e} {:>6}",
                res.mode,
                k,
                finite("a run's time", res.seconds)?,
                res.per_iteration * 1e3,
                finite("a run's cost", res.cost)?,
                finite("a run's inequality violation", res.violation)?,
                finite("a run's switching violation", res.switching)?,
                res.converged_at.map_or("-".into(), |c| c.to_string())
            ));
            results.push(res);
        }
    }
    let med = summary(&con, b, &results)?;
    ratios(&con, &med)?;
    let json = serde_json::to_string_pretty(&results)?;
    write(&out.join("bench_ddp.json"), &json)?;
    let series: Vec<(&str, Vec<f64>)> = b
        .modes
        .iter()
        .map(|&m| {
            let t = results.iter().filter(|r| r.mode == mode_name(m));
            (mode_name(m), t.map(|r| r.seconds).collect())
        })
        .collect();
    bench_figure(&out.join("bench_ddp.png"), b.iterations, &series)?;
    con.line(&format!("wrote {}", out.join("bench_ddp.json").display()));
    con.line(&format!(
        "wrote {} (timing comparison like the paper's Fig. 3)",
        out.join("bench_ddp.png").display()
    ));
    con.finish()
}

/// Draws `bench_ddp.png` at `file`: the times per run of each mode of a
/// protocol of `iterations` iterations per run (also `rbdgen
/// replot-bench`'s).
pub fn bench_figure(
    file: &Path,
    iterations: usize,
    series: &[(&str, Vec<f64>)],
) -> Result<(), DdpCliError> {
    let title = format!("Time per run ({iterations} iterations), planar bounding");
    figure(file, |f| figures::bench::strip(f, &title, series))
}

fn run_result<R: ResidualDerivatives>(
    s: &DdpSolver<R>,
    r: &SolveReport,
    mode: SecondOrder,
    run: usize,
) -> RunResult {
    let finite = r.cost.is_finite()
        && s.states().iter().all(|x| x.iter().all(|v| v.is_finite()))
        && s.controls().iter().all(|x| x.iter().all(|v| v.is_finite()));
    RunResult {
        mode: mode_name(mode).into(),
        run,
        seconds: r.seconds,
        iterations: r.iterations,
        per_iteration: r.seconds / r.iterations.max(1) as f64,
        cost: r.cost,
        violation: r.violation,
        switching: r.switching,
        converged_at: r.converged_at,
        finite,
        sweeps: s.history().iter().map(|h| h.sweeps).sum(),
        rollouts: s.history().iter().map(|h| h.rollouts).sum(),
    }
}

/// One mode's medians: (mode, time, time per iteration, iterations to
/// converge if any run converged).
type Medians = (SecondOrder, f64, f64, Option<f64>);

/// The summary table (medians over the runs) per mode.
fn summary(
    con: &Console,
    b: &PlanarBench,
    results: &[RunResult],
) -> Result<Vec<Medians>, DdpCliError> {
    con.line(&format!("\nsummary (medians over {} runs):", b.runs));
    con.line(&format!(
        "{:>7} {:>9} {:>10} {:>14} {:>10} {:>9} {:>8} {:>9} {:>9}",
        "mode", "time s", "ms/iter", "cost", "conv@", "converged", "finite", "bwd/iter", "fwd/iter"
    ));
    let mut med = Vec::new();
    for &mode in &b.modes {
        let name = mode_name(mode);
        let rs: Vec<&RunResult> = results.iter().filter(|r| r.mode == name).collect();
        let mut t: Vec<f64> = rs.iter().map(|r| r.seconds).collect();
        let mut pi: Vec<f64> = rs.iter().map(|r| r.per_iteration).collect();
        let mut c: Vec<f64> = rs.iter().map(|r| r.cost).collect();
        let mut conv: Vec<f64> = rs
            .iter()
            .filter_map(|r| r.converged_at.map(|c| c as f64))
            .collect();
        let nconv = conv.len();
        let nfin = rs.iter().filter(|r| r.finite).count();
        let iters: usize = rs.iter().map(|r| r.iterations).sum();
        let per = |f: fn(&RunResult) -> usize| {
            rs.iter().map(|r| f(r)).sum::<usize>() as f64 / iters.max(1) as f64
        };
        let (bwd, fwd) = (per(|r| r.sweeps), per(|r| r.rollouts));
        let mt = median_of(&format!("the median time of mode {name}"), &mut t)?;
        let mpi = median_of(
            &format!("the median time per iteration of mode {name}"),
            &mut pi,
        )?;
        let mc = median_of(&format!("the median cost of mode {name}"), &mut c)?;
        let mconv = median(&mut conv);
        con.line(&format!(
            "{:>7} {:>9.3} {:>10.3} {:>14.8e} {:>10} {:>6}/{:<3} {:>5}/{:<3} {:>8.2} {:>9.2}",
            name,
            mt,
            mpi * 1e3,
            mc,
            mconv.map_or("-".into(), |m| format!("{m:.1}")),
            nconv,
            rs.len(),
            nfin,
            rs.len(),
            bwd,
            fwd
        ));
        med.push((mode, mt, mpi, mconv));
    }
    Ok(med)
}

/// The paper's ratios between modes, where both were run.
fn ratios(con: &Console, med: &[Medians]) -> Result<(), DdpCliError> {
    let get = |m: SecondOrder| med.iter().find(|x| x.0 == m).copied();
    if let (Some(a), Some(b)) = (get(SecondOrder::Mrneac), get(SecondOrder::Tensor)) {
        con.line(&format!(
            "Tensor / mRNEAc total time: {:.2}x",
            finite("the Tensor / mRNEAc time ratio", b.1 / a.1)?
        ));
    }
    if let (Some(a), Some(b)) = (get(SecondOrder::Mrneac), get(SecondOrder::None)) {
        con.line(&format!(
            "mRNEAc / iLQR time per iteration: {:.2}x",
            finite("the mRNEAc / iLQR time-per-iteration ratio", a.2 / b.2)?
        ));
        let conv = |m: Option<f64>| m.map_or("- (no run converged)".into(), |m| format!("{m:.1}"));
        con.line(&format!(
            "iterations to converge (median): mRNEAc {}, iLQR {}",
            conv(a.3),
            conv(b.3)
        ));
    }
    Ok(())
}

/// One mode's timings on a Mini Cheetah problem.
#[derive(Clone, Debug, Serialize)]
pub struct CheetahTiming {
    /// Mode.
    pub mode: String,
    /// Cold solve from the problem's warm start: iterations.
    pub iterations: usize,
    /// Cold solve: total time (s).
    pub seconds: f64,
    /// Cold solve: time per iteration (ms), line-search rollouts included.
    pub ms_per_iteration: f64,
    /// Cold solve: final cost.
    pub cost: f64,
    /// At the converged trajectory, medians (ms): dynamics + first
    /// derivatives of every node.
    pub linearize_ms: f64,
    /// Backward sweep (with this mode's second-order terms).
    pub backward_ms: f64,
    /// One rollout (α = 1) with cost.
    pub rollout_ms: f64,
    /// Their sum: one iteration that accepts its first step.
    pub iteration_ms: f64,
    /// The same sum of the parts' minimum times (less sensitive to a noisy
    /// machine).
    pub iteration_min_ms: f64,
}

/// Median and minimum wall time of `reps` calls (s; `reps` ≥ 1).
fn median_time(reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = std::time::Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    let min = t.iter().copied().fold(f64::INFINITY, f64::min);
    (median(&mut t).unwrap_or(f64::NAN), min)
}

/// One mode's cold solve and the parts of one iteration at its converged
/// trajectory.
fn cheetah_timing(
    gait: GaitChoice,
    reps: usize,
    mode: SecondOrder,
) -> Result<(CheetahTiming, usize, f64), DdpCliError> {
    let mut s = cheetah_solver(gait, options(mode, 500))?;
    let nodes = s.problem().nodes().len();
    let r = s.solve();
    s.set_regularization(s.options.reg_min);
    s.linearize().map_err(|source| DdpCliError::Linearize {
        mode: mode_name(mode),
        source,
    })?;
    let linearize = median_time(reps, || {
        // linearized once above: the same trajectory linearizes again
        let _ = s.linearize();
    });
    let backward = median_time(reps, || {
        s.expected_reduction();
    });
    let rollout = median_time(reps, || {
        s.trial_cost(1.0);
    });
    let ((linearize, lmin), (backward, bmin), (rollout, rmin)) = (linearize, backward, rollout);
    let it = linearize + backward + rollout;
    let row = CheetahTiming {
        mode: mode_name(mode).into(),
        iterations: r.iterations,
        seconds: r.seconds,
        ms_per_iteration: 1e3 * r.seconds / r.iterations.max(1) as f64,
        cost: r.cost,
        linearize_ms: 1e3 * linearize,
        backward_ms: 1e3 * backward,
        rollout_ms: 1e3 * rollout,
        iteration_ms: 1e3 * it,
        iteration_min_ms: 1e3 * (lmin + bmin + rmin),
    };
    Ok((row, nodes, it))
}

/// `rbdgen bench-ddp --problem cheetah-crocoddyl|cheetah`: per mode, the
/// cold solve and the parts of one iteration at the converged trajectory
/// (medians of `reps`), optionally side by side with a Crocoddyl anchor's
/// JSON (`bench_bounding.py --json`).
pub fn bench_cheetah(
    gait: GaitChoice,
    reps: usize,
    modes: &[SecondOrder],
    anchor: Option<&Path>,
    out: &Path,
) -> Result<(), DdpCliError> {
    at_least_one("reps", reps, "give at least one repetition per timed part")?;
    if reps > MAX_REPS {
        return Err(DdpCliError::Count {
            option: "reps",
            value: reps,
            fix: "give at most 100000 repetitions per timed part",
        });
    }
    if gait.is_anymal() {
        return crate::ddp::anymal::bench_anymal(gait, reps, modes, anchor, out);
    }
    let _held = OutDir::hold(out)?;
    let anchor = anchor.map(read_anchor).transpose()?;
    let con = Console::default();
    let mut rows = Vec::new();
    con.line(&format!(
        "{:>7} {:>6} {:>9} {:>9} {:>14} | {:>10} {:>10} {:>10} {:>10} {:>8} {:>9}",
        "mode",
        "iters",
        "solve s",
        "ms/iter",
        "cost",
        "linear ms",
        "bwd ms",
        "rollout ms",
        "iter ms",
        "us/node",
        "min ms"
    ));
    let mut nodes = 0;
    for &mode in modes {
        let (row, n, it) = cheetah_timing(gait, reps, mode)?;
        nodes = n;
        let name = mode_name(mode);
        con.line(&format!(
            "{:>7} {:>6} {:>9.3} {:>9.3} {:>14.8e} | {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>8.1} {:>9.3}",
            row.mode,
            row.iterations,
            finite(&format!("the solve time of mode {name}"), row.seconds)?,
            row.ms_per_iteration,
            finite(&format!("the final cost of mode {name}"), row.cost)?,
            finite(&format!("the linearization time of mode {name}"), row.linearize_ms)?,
            finite(&format!("the backward-sweep time of mode {name}"), row.backward_ms)?,
            finite(&format!("the rollout time of mode {name}"), row.rollout_ms)?,
            row.iteration_ms,
            1e6 * it / nodes as f64,
            row.iteration_min_ms
        ));
        rows.push(row);
    }
    con.line(&format!(
        "{nodes} nodes; medians of {reps} repetitions at the converged trajectory"
    ));
    let row = |m: SecondOrder| rows.iter().find(|r| r.mode == mode_name(m));
    if let (Some(a), Some(b)) = (row(SecondOrder::Mrneac), row(SecondOrder::Tensor)) {
        let ratio = |x: f64, y: f64| finite("the Tensor / mRNEAc ratio", x / y);
        con.line(&format!(
            "Tensor / mRNEAc: backward sweep {:.2}x, one iteration {:.2}x, cold-solve time {:.2}x",
            ratio(b.backward_ms, a.backward_ms)?,
            ratio(b.iteration_ms, a.iteration_ms)?,
            ratio(b.seconds, a.seconds)?
        ));
    }
    if let Some((path, fddp, ddp, per_node)) = &anchor {
        con.line(&format!(
            "Crocoddyl anchor ({}): FDDP {fddp:.3} ms/iter, DDP {ddp:.3} ms/iter, calc+calcDiff {per_node:.1} us/node",
            path.display()
        ));
        for r in &rows {
            con.line(&format!(
                "  {:>7}: cold-solve ms/iter / FDDP's = {:.3}, one iteration / FDDP's = {:.3}",
                r.mode,
                finite("the anchor ratio", r.ms_per_iteration / fddp)?,
                finite("the anchor ratio", r.iteration_ms / fddp)?
            ));
        }
    }
    let json = serde_json::to_string_pretty(&rows)?;
    write(&out.join("bench_cheetah.json"), &json)?;
    con.line(&format!(
        "wrote {}",
        out.join("bench_cheetah.json").display()
    ));
    con.finish()
}

/// The anchor's FDDP and DDP ms per iteration and calc+calcDiff µs per
/// node, read before any timing runs.
fn read_anchor(path: &Path) -> Result<(PathBuf, f64, f64, f64), DdpCliError> {
    let [fddp, ddp, calc] = anchor_numbers(
        path,
        [
            ("solve_FDDP", "time_per_iter_ms_median"),
            ("solve_DDP", "time_per_iter_ms_median"),
            ("calc_calcDiff", "both_us_per_knot_median"),
        ],
        "bench_bounding.py --json",
    )?;
    Ok((path.to_path_buf(), fddp, ddp, calc))
}
