//! The physical checks of a solved (or any) trajectory on any robot and
//! contact layout: every check with its worst value, where it is, its
//! limit and a pass / fail verdict ([`PhysicalReport`]).
//!
//! The checks: every state, control and force finite; the URDF's joint
//! position and velocity limits (the robot's [`TaskSpace`] limits); the
//! torque limits given in [`CheckLimits`]; stance forces pushing
//! (`λ_z ≥ 0`) and inside the friction pyramid of `μ`
//! (`max(|λ_x|, |λ_y|) ≤ μ λ_z`); swing feet above the ground. A foot's
//! lift-off state (the first state after it leaves the ground, on the
//! ground by construction) is not a swing state.

use nalgebra::DVector;
use rbdgen_ddp::{NodeKind, ShootingProblem};
use rbdgen_runtime::{ResidualDerivatives, Robot, TaskSpace};
use std::fmt;

/// The slack the CLI's verdicts allow (1 mm, 1 mN, 1 mrad, …).
pub const DEFAULT_TOL: f64 = 1e-3;

/// What a [`Check`] measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckKind {
    /// Every state, control and force is finite (worst: how many are not).
    Finite,
    /// Joint positions inside the URDF's limits (rad or m).
    JointPosition,
    /// Joint velocities inside the URDF's limits (rad/s or m/s).
    JointVelocity,
    /// Controls inside the torque limits (N m or N).
    Torque,
    /// Normal forces of stance contacts pushing (N).
    NormalForce,
    /// `max(|λ_x|, |λ_y|) / λ_z` of stance forces against `μ`.
    Friction,
    /// Height of swing feet above the ground, lift-off states aside (m).
    SwingHeight,
}

impl CheckKind {
    /// Every check, in report order.
    pub const ALL: [CheckKind; 7] = [
        CheckKind::Finite,
        CheckKind::JointPosition,
        CheckKind::JointVelocity,
        CheckKind::Torque,
        CheckKind::NormalForce,
        CheckKind::Friction,
        CheckKind::SwingHeight,
    ];

    /// A short name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            CheckKind::Finite => "finite states, controls and forces",
            CheckKind::JointPosition => "joint positions",
            CheckKind::JointVelocity => "joint velocities",
            CheckKind::Torque => "torques",
            CheckKind::NormalForce => "smallest normal force",
            CheckKind::Friction => "largest |tangential| / normal force",
            CheckKind::SwingHeight => "lowest swing foot above the ground",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            CheckKind::Finite | CheckKind::Friction => "",
            CheckKind::JointPosition | CheckKind::JointVelocity | CheckKind::Torque => "",
            CheckKind::NormalForce => " N",
            CheckKind::SwingHeight => " m",
        }
    }
}

/// The limit a check compares its worst value with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Limit {
    /// The value must be at most this.
    AtMost(f64),
    /// The value must be at least this.
    AtLeast(f64),
    /// The value must lie in `[lower, upper]`.
    Within(f64, f64),
    /// Nothing limits it (no limited joint, no torque limits given).
    None,
}

impl Limit {
    /// How far `value` is beyond the limit (≤ 0 inside, +∞ for NaN).
    fn excess(self, value: f64) -> f64 {
        let e = match self {
            Limit::AtMost(m) => value - m,
            Limit::AtLeast(m) => m - value,
            Limit::Within(lo, hi) => (lo - value).max(value - hi),
            Limit::None => f64::NEG_INFINITY,
        };
        if value.is_nan() { f64::INFINITY } else { e }
    }
}

/// Where a check's worst value is.
#[derive(Clone, Debug, PartialEq)]
pub struct At {
    /// The node (index of the state, control or force).
    pub node: usize,
    /// The coordinate, joint or contact.
    pub name: String,
}

/// One check: its worst value, where, its limit and the verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// What it measures.
    pub kind: CheckKind,
    /// The worst value (`None`: nothing to check — no swing foot, no stance
    /// force, no limited joint).
    pub worst: Option<f64>,
    /// Where the worst value is.
    pub at: Option<At>,
    /// The limit the worst value is compared with (for per-joint limits,
    /// the worst joint's).
    pub limit: Limit,
    /// Whether the worst value is inside its limit (with the tolerance).
    pub pass: bool,
}

/// What [`physical_checks`] compares with.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckLimits {
    /// Friction coefficient of the pyramid.
    pub mu: f64,
    /// Torque limits `(lower, upper)` per actuated joint (`None`: not
    /// checked).
    pub torque: Option<Vec<(f64, f64)>>,
    /// Slack on every limit, in the check's unit.
    pub tol: f64,
}

impl CheckLimits {
    /// Friction `mu`, no torque limits, slack `tol`.
    pub fn new(mu: f64, tol: f64) -> Self {
        CheckLimits {
            mu,
            torque: None,
            tol,
        }
    }

    /// The same with torque limits `(lower, upper)` per actuated joint.
    pub fn with_torque(mut self, limits: Vec<(f64, f64)>) -> Self {
        self.torque = Some(limits);
        self
    }
}

/// Every check of one trajectory, in [`CheckKind::ALL`]'s order.
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicalReport {
    /// The checks.
    pub checks: Vec<Check>,
    /// The slack the verdicts allowed.
    pub tol: f64,
}

impl PhysicalReport {
    /// Whether every check passes.
    pub fn pass(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }

    /// The check of `kind`.
    pub fn get(&self, kind: CheckKind) -> &Check {
        self.checks
            .iter()
            .find(|c| c.kind == kind)
            .expect("a report has every check")
    }

    /// The checks that fail.
    pub fn failures(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| !c.pass)
    }
}

/// A number as printed: finite ones to 4 significant digits, others in
/// words (a printed report has no `inf` or `NaN`).
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else if v.is_nan() {
        "not a number".into()
    } else if v > 0.0 {
        "unbounded".into()
    } else {
        "-unbounded".into()
    }
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let verdict = if self.pass { "pass" } else { "FAIL" };
        let unit = self.kind.unit();
        let Some(worst) = self.worst else {
            return write!(f, "{}: nothing to check, {verdict}", self.kind.name());
        };
        let shown = match self.kind {
            CheckKind::Finite => format!("{} not finite", worst as u64),
            _ => format!("{}{unit}", num(worst)),
        };
        write!(f, "{}: {shown}", self.kind.name())?;
        if let Some(at) = &self.at {
            write!(f, " ({} at node {})", at.name, at.node)?;
        }
        match self.limit {
            Limit::AtMost(m) if self.kind == CheckKind::Finite => write!(f, ", limit {m}")?,
            Limit::AtMost(m) => write!(f, ", limit ≤ {}{unit}", num(m))?,
            Limit::AtLeast(m) => write!(f, ", limit ≥ {}{unit}", num(m))?,
            Limit::Within(lo, hi) => write!(f, ", limit [{}, {}]{unit}", num(lo), num(hi))?,
            Limit::None => write!(f, ", no limit")?,
        }
        write!(f, ", {verdict}")
    }
}

impl fmt::Display for PhysicalReport {
    /// One line per check under a header with the overall verdict.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let verdict = if self.pass() { "pass" } else { "FAIL" };
        write!(f, "physical checks (tolerance {:e}): {verdict}", self.tol)?;
        for c in &self.checks {
            write!(f, "\n  {c}")?;
        }
        Ok(())
    }
}

/// The worst of a check as it is gathered: largest excess over the limit.
struct Worst {
    kind: CheckKind,
    found: Option<(f64, f64, Limit, At)>,
}

impl Worst {
    fn new(kind: CheckKind) -> Self {
        Worst { kind, found: None }
    }

    /// Offers `value` at `node` / `name` against `limit`.
    fn offer(&mut self, value: f64, limit: Limit, node: usize, name: &str) {
        let excess = limit.excess(value);
        if self.found.as_ref().is_none_or(|w| excess > w.1) {
            let at = At {
                node,
                name: name.to_string(),
            };
            self.found = Some((value, excess, limit, at));
        }
    }

    fn check(self, tol: f64) -> Check {
        match self.found {
            Some((value, excess, limit, at)) => Check {
                kind: self.kind,
                worst: Some(value),
                at: Some(at),
                limit,
                pass: excess <= tol,
            },
            None => Check {
                kind: self.kind,
                worst: None,
                at: None,
                limit: Limit::None,
                pass: true,
            },
        }
    }
}

/// The checks of states `xs` (one per node and the end state), controls
/// `us` (one per node, empty at impact nodes) and forces `forces` (one per
/// node, in the node's mode rows) on `problem`.
pub fn physical_checks<R: ResidualDerivatives + Clone>(
    problem: &mut ShootingProblem<R>,
    xs: &[DVector<f64>],
    us: &[DVector<f64>],
    forces: &[DVector<f64>],
    limits: &CheckLimits,
) -> PhysicalReport {
    let nv = problem.nv();
    let nodes = problem.nodes().to_vec();
    let mut full = problem.phase_robot(0).inner().clone();
    let non_finite = xs
        .iter()
        .chain(us)
        .chain(forces)
        .map(|v| v.iter().filter(|x| !x.is_finite()).count())
        .sum::<usize>();
    let finite = Check {
        kind: CheckKind::Finite,
        worst: Some(non_finite as f64),
        at: None,
        limit: Limit::AtMost(0.0),
        pass: non_finite == 0,
    };
    let (position, velocity) = joint_checks(&full, xs, nv);
    let torque = torque_check(&full, us, limits);
    let (normal, friction) = force_checks(problem, &nodes, forces, limits.mu);
    let swing = swing_check(problem, &mut full, &nodes, xs, nv);
    let tol = limits.tol;
    PhysicalReport {
        checks: vec![
            finite,
            position.check(tol),
            velocity.check(tol),
            torque.check(tol),
            normal.check(tol),
            friction.check(tol),
            swing.check(tol),
        ],
        tol,
    }
}

/// Joint positions and velocities of every state against the URDF's
/// limits (unlimited coordinates skipped).
fn joint_checks<R: TaskSpace>(robot: &R, xs: &[DVector<f64>], nv: usize) -> (Worst, Worst) {
    let mut position = Worst::new(CheckKind::JointPosition);
    let mut velocity = Worst::new(CheckKind::JointVelocity);
    let (pl, vl) = (robot.position_limits(), robot.velocity_limits());
    for (k, x) in xs.iter().enumerate() {
        for i in 0..nv.min(x.len() / 2) {
            let name = robot.coordinate_name(i);
            if let Some(&(lo, hi)) = pl.get(i)
                && (lo.is_finite() || hi.is_finite())
            {
                position.offer(x[i], Limit::Within(lo, hi), k, name);
            }
            if let Some(&m) = vl.get(i)
                && m.is_finite()
            {
                velocity.offer(x[nv + i].abs(), Limit::AtMost(m), k, name);
            }
        }
    }
    (position, velocity)
}

/// Controls against the given torque limits.
fn torque_check<R: Robot>(robot: &R, us: &[DVector<f64>], limits: &CheckLimits) -> Worst {
    let mut torque = Worst::new(CheckKind::Torque);
    let Some(lim) = &limits.torque else {
        return torque;
    };
    let actuated = robot.actuated();
    for (k, u) in us.iter().enumerate() {
        for (j, (&value, &(lo, hi))) in u.iter().zip(lim).enumerate() {
            let name = actuated.get(j).map_or("?", |&i| robot.coordinate_name(i));
            torque.offer(value, Limit::Within(lo, hi), k, name);
        }
    }
    torque
}

/// Normal forces and friction ratios of the stance contacts at running
/// nodes (impulses are not forces).
fn force_checks<R: ResidualDerivatives + Clone>(
    problem: &ShootingProblem<R>,
    nodes: &[NodeKind],
    forces: &[DVector<f64>],
    mu: f64,
) -> (Worst, Worst) {
    let mut normal = Worst::new(CheckKind::NormalForce);
    let mut friction = Worst::new(CheckKind::Friction);
    for (k, node) in nodes.iter().enumerate() {
        let (NodeKind::Running { .. }, Some(l)) = (node, forces.get(k)) else {
            continue;
        };
        let mut row = 0;
        for c in problem.phase_contacts(node.phase()) {
            let axes: Vec<usize> = c.axes.indices().collect();
            let f = |a: usize| axes.iter().position(|&b| b == a).map(|i| l[row + i]);
            if let Some(fz) = f(2) {
                normal.offer(fz, Limit::AtLeast(0.0), k, &c.name);
                let ft = f(0).unwrap_or(0.0).abs().max(f(1).unwrap_or(0.0).abs());
                let ratio = if fz > 0.0 {
                    ft / fz
                } else if ft > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                };
                friction.offer(ratio, Limit::AtMost(mu), k, &c.name);
            }
            row += axes.len();
        }
    }
    (normal, friction)
}

/// Heights above the ground of the contacts not in a node's mode, at the
/// node's state, unless the contact was in the previous node's mode (its
/// lift-off state, on the ground by construction).
fn swing_check<R: ResidualDerivatives + Clone>(
    problem: &ShootingProblem<R>,
    full: &mut R,
    nodes: &[NodeKind],
    xs: &[DVector<f64>],
    nv: usize,
) -> Worst {
    let mut swing = Worst::new(CheckKind::SwingHeight);
    let ground = problem.ground_height();
    let mut p = vec![0.0; full.contact_rows()];
    let all = full.contacts().to_vec();
    let names = |k: usize| -> Vec<String> {
        problem
            .phase_contacts(nodes[k].phase())
            .iter()
            .map(|c| c.name.clone())
            .collect()
    };
    let mut before: Vec<String> = Vec::new();
    for (k, _) in nodes.iter().enumerate() {
        let Some(x) = xs.get(k) else { break };
        let active = names(k);
        full.contact_positions(&x.as_slice()[..nv], &mut p);
        let mut row0 = 0;
        for c in &all {
            if let Some(z) = c.axes.indices().position(|a| a == 2)
                && !active.contains(&c.name)
                && (k == 0 || !before.contains(&c.name))
            {
                swing.offer(p[row0 + z] - ground, Limit::AtLeast(0.0), k, &c.name);
            }
            row0 += c.axes.count();
        }
        before = active;
    }
    swing
}
