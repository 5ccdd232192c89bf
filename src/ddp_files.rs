//! The files `rbdgen ddp` writes: the trajectory (JSON and CSV) with the
//! iteration table, gains and node kinds.

use rbdgen_ddp::{DdpSolver, IterationStats, NodeKind};
use rbdgen_runtime::ResidualDerivatives;
use serde::Serialize;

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
    mode: &str,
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
        mode: mode.into(),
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
