//! `rbdgen ddp` and `rbdgen bench-ddp`: the planar bound optimized with
//! hybrid DDP, its outputs (table, JSON/CSV trajectory, SVG figures and
//! animation), and the seed paper's Fig. 3 noise protocol.

use crate::bounding::{self, BoundingSpec, noisy_guess, options, planar_bounding};
use crate::cheetah;
use crate::figures;
use crate::robots::mini_cheetah::Generated as Cheetah;
use crate::robots::planar_quadruped::Generated as Planar;
use nalgebra::DVector;
use rbdgen_runtime::{
    DdpSolver, IterationStats, NodeKind, ResidualDerivatives, Robot, SecondOrder, SolveReport,
};
use serde::Serialize;
use std::path::Path;

/// Parses `mrneac`, `tensor` or `none`.
pub fn parse_mode(s: &str) -> Result<SecondOrder, String> {
    match s {
        "mrneac" => Ok(SecondOrder::Mrneac),
        "tensor" => Ok(SecondOrder::Tensor),
        "none" | "ilqr" => Ok(SecondOrder::None),
        _ => Err(format!(
            "unknown second-order mode '{s}': use mrneac (the paper), tensor (the baseline) or none (iLQR)"
        )),
    }
}

/// The mode's name as the CLI spells it.
pub fn mode_name(m: SecondOrder) -> &'static str {
    match m {
        SecondOrder::Mrneac => "mrneac",
        SecondOrder::Tensor => "tensor",
        SecondOrder::None => "none",
    }
}

/// A saved trajectory.
#[derive(Serialize)]
pub struct TrajectoryFile {
    /// Robot name.
    pub robot: String,
    /// Second-order mode used.
    pub mode: String,
    /// Coordinate names.
    pub coordinates: Vec<String>,
    /// Time of every state (s).
    pub times: Vec<f64>,
    /// `running` or `impact` per node.
    pub nodes: Vec<String>,
    /// Phase name per node.
    pub phases: Vec<String>,
    /// States `[q; v]`, one per node plus one.
    pub states: Vec<Vec<f64>>,
    /// Controls per node (empty at impacts).
    pub controls: Vec<Vec<f64>>,
    /// Contact forces per running node, impulses at impacts.
    pub forces: Vec<Vec<f64>>,
    /// Feedforward `k` per node (empty at impacts).
    pub feedforward: Vec<Vec<f64>>,
    /// Feedback `K` per node, row-major (empty at impacts).
    pub feedback: Vec<Vec<Vec<f64>>>,
    /// The iteration table.
    pub iterations: Vec<IterationRow>,
    /// Why the solve ended.
    pub termination: String,
}

/// One iteration, serialized.
#[derive(Serialize)]
pub struct IterationRow {
    iter: usize,
    al: usize,
    cost: f64,
    violation: f64,
    switching: f64,
    grad: f64,
    reg: f64,
    step: f64,
    dv_expected: f64,
    dv: f64,
    sweeps: usize,
    rollouts: usize,
    ms: f64,
}

fn rows(h: &[IterationStats]) -> Vec<IterationRow> {
    h.iter()
        .map(|s| IterationRow {
            iter: s.iteration,
            al: s.outer,
            cost: s.cost,
            violation: s.violation,
            switching: s.switching,
            grad: s.grad,
            reg: s.reg,
            step: s.alpha,
            dv_expected: s.dv_expected,
            dv: s.dv,
            sweeps: s.sweeps,
            rollouts: s.rollouts,
            ms: s.seconds * 1e3,
        })
        .collect()
}

/// Collects the solver's trajectory for saving.
pub fn trajectory<R: ResidualDerivatives>(
    s: &DdpSolver<R>,
    robot: &str,
    mode: SecondOrder,
    termination: &str,
) -> TrajectoryFile {
    let p = s.problem();
    let nodes = p.nodes();
    let mut ff = Vec::new();
    let mut fb = Vec::new();
    for k in 0..nodes.len() {
        match s.gains(k) {
            Some((k, kk)) => {
                ff.push(k.iter().copied().collect());
                fb.push(
                    (0..kk.nrows())
                        .map(|i| kk.row(i).iter().copied().collect())
                        .collect(),
                );
            }
            None => {
                ff.push(Vec::new());
                fb.push(Vec::new());
            }
        }
    }
    TrajectoryFile {
        robot: robot.to_string(),
        mode: mode_name(mode).into(),
        coordinates: (0..p.nv()).map(|i| format!("q{i}")).collect(),
        times: p.times(),
        nodes: nodes
            .iter()
            .map(|n| match n {
                NodeKind::Running { .. } => "running".into(),
                NodeKind::Impact { .. } => "impact".into(),
            })
            .collect(),
        phases: nodes
            .iter()
            .map(|n| p.phase_name(n.phase()).to_string())
            .collect(),
        states: s
            .states()
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect(),
        controls: s
            .controls()
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect(),
        forces: s
            .forces()
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect(),
        feedforward: ff,
        feedback: fb,
        iterations: rows(s.history()),
        termination: termination.into(),
    }
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// CSV: time, phase, node kind, x, u, λ.
pub fn csv(t: &TrajectoryFile, nv: usize) -> String {
    let nu = t.controls.iter().map(|u| u.len()).max().unwrap_or(0);
    let nl = t.forces.iter().map(|u| u.len()).max().unwrap_or(0);
    let mut s = String::from("t,phase,node");
    for c in &t.coordinates {
        s += &format!(",{c}");
    }
    for c in &t.coordinates {
        s += &format!(",d_{c}");
    }
    for k in 0..nu {
        s += &format!(",u{k}");
    }
    for k in 0..nl {
        s += &format!(",lambda{k}");
    }
    s += "\n";
    for (k, x) in t.states.iter().enumerate() {
        let (phase, node) = if k < t.nodes.len() {
            (t.phases[k].as_str(), t.nodes[k].as_str())
        } else {
            ("end", "end")
        };
        s += &format!("{},{phase},{node}", t.times[k]);
        for v in x.iter().take(2 * nv) {
            s += &format!(",{v}");
        }
        let empty = Vec::new();
        let u = t.controls.get(k).unwrap_or(&empty);
        for i in 0..nu {
            s += &u.get(i).map_or(",".into(), |v| format!(",{v}"));
        }
        let l = t.forces.get(k).unwrap_or(&empty);
        for i in 0..nl {
            s += &l.get(i).map_or(",".into(), |v| format!(",{v}"));
        }
        s += "\n";
    }
    s
}

/// The problems `rbdgen ddp` optimizes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProblemKind {
    /// The planar quadruped's bound (the seed paper's Fig. 3).
    Planar,
    /// The Mini Cheetah's 3D bound.
    Cheetah,
    /// Crocoddyl's ANYmal bounding phase structure on the Mini Cheetah.
    CheetahCrocoddyl,
}

/// Parses `planar`, `cheetah` or `cheetah-crocoddyl`.
pub fn parse_problem(s: &str) -> Result<ProblemKind, String> {
    match s {
        "planar" => Ok(ProblemKind::Planar),
        "cheetah" => Ok(ProblemKind::Cheetah),
        "cheetah-crocoddyl" => Ok(ProblemKind::CheetahCrocoddyl),
        _ => Err(format!(
            "unknown problem '{s}': use planar (the planar quadruped's bound), cheetah (the Mini Cheetah's 3D bound) or cheetah-crocoddyl (Crocoddyl's bounding phases on the Mini Cheetah)"
        )),
    }
}

/// A solver on the problem, from its initial guess.
pub fn cheetah_solver(
    kind: ProblemKind,
    options: rbdgen_runtime::DdpOptions,
) -> Result<DdpSolver<Cheetah>, String> {
    let mut problem = match kind {
        ProblemKind::CheetahCrocoddyl => cheetah::crocoddyl_gait(Cheetah::new(), 0.15),
        _ => cheetah::bounding(Cheetah::new(), &cheetah::CheetahSpec::default()),
    }
    .map_err(|e| e.to_string())?;
    if kind == ProblemKind::CheetahCrocoddyl {
        // Crocoddyl's warm start: x0 everywhere, quasi-static controls
        let (xs, us) = cheetah::quasi_static(&mut problem);
        return DdpSolver::with_guess(problem, options, &xs, &us).map_err(|e| e.to_string());
    }
    let us = cheetah::guess(&mut problem);
    DdpSolver::new(problem, options, &us).map_err(|e| e.to_string())
}

/// `rbdgen ddp`: optimizes a bound, prints the table unless quiet, writes
/// the outputs into `out`.
pub fn run(
    kind: ProblemKind,
    mode: SecondOrder,
    max_iterations: usize,
    out: &Path,
    quiet: bool,
) -> Result<(), String> {
    match kind {
        ProblemKind::Planar => {
            let robot = Planar::new();
            let coords: Vec<String> = (0..robot.nv())
                .map(|i| robot.coordinate_name(i).to_string())
                .collect();
            let s = bounding::planar_solver(
                robot,
                &BoundingSpec::default(),
                options(mode, max_iterations),
            )
            .map_err(|e| e.to_string())?;
            solve_and_write(
                s,
                "planar_quadruped",
                "planar quadruped bounding at 0.5 m/s",
                coords,
                mode,
                out,
                quiet,
                planar_frames,
            )
        }
        _ => {
            let robot = Cheetah::new();
            let coords: Vec<String> = (0..robot.nv())
                .map(|i| robot.coordinate_name(i).to_string())
                .collect();
            let s = cheetah_solver(kind, options(mode, max_iterations))?;
            let title = match kind {
                ProblemKind::Cheetah => "Mini Cheetah 3D bounding at 0.5 m/s",
                _ => "Mini Cheetah on Crocoddyl's bounding phases (h = 10 ms)",
            };
            solve_and_write(s, "mini_cheetah", title, coords, mode, out, quiet, |s| {
                let xs = s.states().to_vec();
                let mut full = s.problem_mut().phase_robot(0).inner().clone();
                cheetah::side_view(&mut full, &xs)
            })
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn solve_and_write<R: ResidualDerivatives + Clone>(
    mut s: DdpSolver<R>,
    robot: &str,
    title: &str,
    coords: Vec<String>,
    mode: SecondOrder,
    out: &Path,
    quiet: bool,
    frames: impl Fn(&mut DdpSolver<R>) -> Vec<Vec<(f64, f64)>>,
) -> Result<(), String> {
    println!(
        "{title}: {} nodes ({} phases), mode {}, initial cost {:.6e}",
        s.problem().nodes().len(),
        s.problem().phase_count(),
        mode_name(mode),
        s.cost()
    );
    if !quiet {
        println!("{}", IterationStats::header());
        s.set_callback(|st| println!("{}", st.row()));
    }
    let report = s.solve();
    print_report(&report);
    if robot == "mini_cheetah" {
        let xs = s.states().to_vec();
        let ls = s.forces().to_vec();
        let (lowest, ratio, normal) = cheetah::physical_checks(s.problem_mut(), &xs, &ls);
        println!(
            "physical checks: lowest swing foot {:+.3} mm above the ground, largest |tangential| / normal force {:.3} (mu = {}), smallest normal force {:.2} N",
            lowest * 1e3,
            ratio,
            bounding::FRICTION,
            normal
        );
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let nv = coords.len();
    let mut t = trajectory(&s, robot, mode, report.termination.describe());
    t.coordinates = coords;
    let json = serde_json::to_string_pretty(&t).map_err(|e| e.to_string())?;
    write(&out.join("trajectory.json"), &json)?;
    write(&out.join("trajectory.csv"), &csv(&t, nv))?;
    let costs: Vec<f64> = s.history().iter().map(|h| h.cost).collect();
    write(
        &out.join("cost.svg"),
        &figures::line_plot(
            "Cost per iteration",
            "iteration",
            "cost",
            &[(mode_name(mode), &costs)],
            true,
        ),
    )?;
    let frames = frames(&mut s);
    write(
        &out.join("snapshots.svg"),
        &figures::stick_snapshots(&frames, 12, s.problem().ground_height()),
    )?;
    write(
        &out.join("animation.svg"),
        &figures::stick_animation(&frames, &s.problem().times(), s.problem().ground_height()),
    )?;
    println!("wrote {}", out.join("trajectory.json").display());
    println!("wrote {}", out.join("trajectory.csv").display());
    println!(
        "wrote {} (cost vs iteration)",
        out.join("cost.svg").display()
    );
    println!(
        "wrote {} (stick-figure snapshots, like the paper's Fig. 1)",
        out.join("snapshots.svg").display()
    );
    println!(
        "wrote {} (animation; open in a browser)",
        out.join("animation.svg").display()
    );
    Ok(())
}

fn print_report(r: &SolveReport) {
    println!(
        "{}: {} iterations, {:.3} s, cost {:.8e}, inequality violation {:.2e}, switching violation {:.2e} m",
        r.termination.describe(),
        r.iterations,
        r.seconds,
        r.cost,
        r.violation,
        r.switching
    );
}

/// Stick-figure points (x, z) per state of the planar quadruped: back foot,
/// back knee, back hip, front hip, front knee, front foot.
fn planar_frames<R: ResidualDerivatives>(s: &mut DdpSolver<R>) -> Vec<Vec<(f64, f64)>> {
    let xs: Vec<DVector<f64>> = s.states().to_vec();
    let mut out = Vec::new();
    for x in &xs {
        let (px, pz, th) = (x[0], x[1], x[2]);
        // rotation about +y: (x, z) ↦ (x cos + z sin, -x sin + z cos)
        let rot = |a: f64, v: (f64, f64)| {
            (
                v.0 * a.cos() + v.1 * a.sin(),
                -v.0 * a.sin() + v.1 * a.cos(),
            )
        };
        let hip = |dx: f64| {
            let r = rot(th, (dx, 0.0));
            (px + r.0, pz + r.1)
        };
        let knee = |dx: f64, qh: f64| {
            let h = hip(dx);
            let r = rot(th + qh, (0.0, -0.209));
            (h.0 + r.0, h.1 + r.1)
        };
        let foot = |dx: f64, qh: f64, qk: f64| {
            let k = knee(dx, qh);
            let r = rot(th + qh + qk, (0.0, -0.195));
            (k.0 + r.0, k.1 + r.1)
        };
        out.push(vec![
            foot(-0.19, x[5], x[6]),
            knee(-0.19, x[5]),
            hip(-0.19),
            hip(0.19),
            knee(0.19, x[3]),
            foot(0.19, x[3], x[4]),
        ]);
    }
    out
}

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

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// `rbdgen bench-ddp`: the Fig. 3 protocol.
pub fn bench_planar(
    runs: usize,
    iterations: usize,
    seed: u64,
    u_noise: f64,
    x_noise: f64,
    modes: &[SecondOrder],
    out: &Path,
) -> Result<(), String> {
    let spec = BoundingSpec::default();
    // the nominal: the paper's method, full AL schedule
    let mut nominal =
        bounding::planar_solver(Planar::new(), &spec, options(SecondOrder::Mrneac, 200))
            .map_err(|e| e.to_string())?;
    let rep = nominal.solve();
    print!("nominal: ");
    print_report(&rep);
    let xs = nominal.states().to_vec();
    let us = nominal.running_controls();
    let (sigma, beta) = nominal.multipliers();
    let mut results: Vec<RunResult> = Vec::new();
    println!(
        "{} noisy initial trajectories x {} iterations per mode (Wiener noise: controls {} N m/sqrt(s), states {} /sqrt(s))",
        runs, iterations, u_noise, x_noise
    );
    println!(
        "{:>7} {:>4} {:>9} {:>10} {:>14} {:>10} {:>10} {:>6}",
        "mode", "run", "time s", "ms/iter", "cost", "viol", "switch", "conv@"
    );
    for k in 0..runs {
        let (gx, gu) = noisy_guess(&xs, &us, spec.h, seed + k as u64, u_noise, x_noise);
        for &mode in modes {
            let problem = planar_bounding(Planar::new(), &spec).map_err(|e| e.to_string())?;
            let mut s = DdpSolver::with_guess(problem, options(mode, iterations), &gx, &gu)
                .map_err(|e| e.to_string())?;
            s.set_multipliers(sigma, &beta);
            let r = s.solve_inner(iterations);
            let finite = r.cost.is_finite()
                && s.states().iter().all(|x| x.iter().all(|v| v.is_finite()))
                && s.controls().iter().all(|x| x.iter().all(|v| v.is_finite()));
            let res = RunResult {
                mode: mode_name(mode).into(),
                run: k,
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
            };
            println!(
                "{:>7} {:>4} {:>9.3} {:>10.3} {:>14.8e} {:>10.2e} {:>10.2e} {:>6}",
                res.mode,
                k,
                res.seconds,
                res.per_iteration * 1e3,
                res.cost,
                res.violation,
                res.switching,
                res.converged_at.map_or("-".into(), |c| c.to_string())
            );
            results.push(res);
        }
    }
    // summary
    println!("\nsummary (medians over {runs} runs):");
    println!(
        "{:>7} {:>9} {:>10} {:>14} {:>10} {:>9} {:>8} {:>9} {:>9}",
        "mode", "time s", "ms/iter", "cost", "conv@", "converged", "finite", "bwd/iter", "fwd/iter"
    );
    let mut med = Vec::new();
    for &mode in modes {
        let rs: Vec<&RunResult> = results
            .iter()
            .filter(|r| r.mode == mode_name(mode))
            .collect();
        let mut t: Vec<f64> = rs.iter().map(|r| r.seconds).collect();
        let mut pi: Vec<f64> = rs.iter().map(|r| r.per_iteration).collect();
        let mut c: Vec<f64> = rs.iter().map(|r| r.cost).collect();
        let mut conv: Vec<f64> = rs
            .iter()
            .filter_map(|r| r.converged_at.map(|c| c as f64))
            .collect();
        let nconv = rs.iter().filter(|r| r.converged_at.is_some()).count();
        let nfin = rs.iter().filter(|r| r.finite).count();
        let iters: usize = rs.iter().map(|r| r.iterations).sum();
        let per = |f: fn(&RunResult) -> usize| {
            rs.iter().map(|r| f(r)).sum::<usize>() as f64 / iters.max(1) as f64
        };
        let (bwd, fwd) = (per(|r| r.sweeps), per(|r| r.rollouts));
        let (mt, mpi, mc, mconv) = (
            median(&mut t),
            median(&mut pi),
            median(&mut c),
            median(&mut conv),
        );
        println!(
            "{:>7} {:>9.3} {:>10.3} {:>14.8e} {:>10.1} {:>6}/{:<3} {:>5}/{:<3} {:>8.2} {:>9.2}",
            mode_name(mode),
            mt,
            mpi * 1e3,
            mc,
            mconv,
            nconv,
            rs.len(),
            nfin,
            rs.len(),
            bwd,
            fwd
        );
        med.push((mode, mt, mpi, mc, mconv, nconv, nfin));
    }
    let get = |m: SecondOrder| med.iter().find(|x| x.0 == m).copied();
    if let (Some(a), Some(b)) = (get(SecondOrder::Mrneac), get(SecondOrder::Tensor)) {
        println!(
            "Tensor / mRNEAc total time: {:.2}x (target >= 10x; paper 5.7x)",
            b.1 / a.1
        );
    }
    if let (Some(a), Some(b)) = (get(SecondOrder::Mrneac), get(SecondOrder::None)) {
        println!(
            "mRNEAc / iLQR time per iteration: {:.2}x (target <= 1.3x; paper ~3.3x)",
            a.2 / b.2
        );
        println!(
            "iterations to converge (median): mRNEAc {:.1}, iLQR {:.1}",
            a.4, b.4
        );
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let json = serde_json::to_string_pretty(&results).map_err(|e| e.to_string())?;
    write(&out.join("bench_ddp.json"), &json)?;
    let series: Vec<(&str, Vec<f64>)> = modes
        .iter()
        .map(|&m| {
            (
                mode_name(m),
                results
                    .iter()
                    .filter(|r| r.mode == mode_name(m))
                    .map(|r| r.seconds)
                    .collect(),
            )
        })
        .collect();
    write(
        &out.join("bench_ddp.svg"),
        &figures::strip_plot(
            "Time per run (50 iterations), planar bounding",
            "seconds",
            &series,
        ),
    )?;
    println!("wrote {}", out.join("bench_ddp.json").display());
    println!(
        "wrote {} (timing comparison like the paper's Fig. 3)",
        out.join("bench_ddp.svg").display()
    );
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

/// Median and minimum wall time of `reps` calls (s).
fn median_time(reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = std::time::Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    let min = t.iter().copied().fold(f64::INFINITY, f64::min);
    (median(&mut t), min)
}

/// `rbdgen bench-ddp --problem cheetah-crocoddyl|cheetah`: per mode, the
/// cold solve and the parts of one iteration at the converged trajectory
/// (medians of `reps`), optionally side by side with a Crocoddyl anchor's
/// JSON (`bench_bounding.py --json`).
pub fn bench_cheetah(
    kind: ProblemKind,
    reps: usize,
    modes: &[SecondOrder],
    anchor: Option<&Path>,
    out: &Path,
) -> Result<(), String> {
    let mut rows = Vec::new();
    println!(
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
    );
    let mut nodes = 0;
    for &mode in modes {
        let mut s = cheetah_solver(kind, options(mode, 500))?;
        nodes = s.problem().nodes().len();
        let r = s.solve();
        s.set_regularization(s.options.reg_min);
        let linearize = median_time(reps, || {
            s.linearize().expect("the converged trajectory linearizes");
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
        println!(
            "{:>7} {:>6} {:>9.3} {:>9.3} {:>14.8e} | {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>8.1} {:>9.3}",
            row.mode,
            row.iterations,
            row.seconds,
            row.ms_per_iteration,
            row.cost,
            row.linearize_ms,
            row.backward_ms,
            row.rollout_ms,
            row.iteration_ms,
            1e6 * it / nodes as f64,
            row.iteration_min_ms
        );
        rows.push(row);
    }
    println!("{nodes} nodes; medians of {reps} repetitions at the converged trajectory");
    if let Some(path) = anchor {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read the anchor {}: {e}", path.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not JSON: {e}", path.display()))?;
        let get = |a: &str, b: &str| {
            v.get(a)
                .and_then(|x| x.get(b))
                .and_then(|x| x.as_f64())
                .ok_or_else(|| {
                    format!(
                        "{}: no {a}.{b} (expected the output of bench_bounding.py --json)",
                        path.display()
                    )
                })
        };
        let fddp = get("solve_FDDP", "time_per_iter_ms_median")?;
        let ddp = get("solve_DDP", "time_per_iter_ms_median")?;
        let per_node = get("calc_calcDiff", "both_us_per_knot_median")?;
        println!(
            "Crocoddyl anchor ({}): FDDP {fddp:.3} ms/iter, DDP {ddp:.3} ms/iter, calc+calcDiff {per_node:.1} us/node",
            path.display()
        );
        for r in &rows {
            println!(
                "  {:>7}: cold-solve ms/iter / FDDP's = {:.3}, one iteration / FDDP's = {:.3}",
                r.mode,
                r.ms_per_iteration / fddp,
                r.iteration_ms / fddp
            );
        }
        println!("  targets: mrneac <= 1/3 (0.333), none (iLQR) <= 1/5 (0.200)");
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let json = serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())?;
    write(&out.join("bench_cheetah.json"), &json)?;
    println!("wrote {}", out.join("bench_cheetah.json").display());
    Ok(())
}
