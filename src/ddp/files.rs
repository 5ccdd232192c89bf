//! What `rbdgen ddp` saves of a solve: [`Run`], the solved trajectory as
//! plain named data (what the figures draw), and its `trajectory.json` /
//! `trajectory.csv` (format 1: named, rectangular, one entry per node).
//!
//! Nodes: one per state, `N + 1` for `N` solver nodes; node `k` is
//! `running` (controls act from `time[k]` to `time[k+1]`), `impact` (a
//! touchdown, instantaneous) or `terminal` (the last state). Values that do
//! not exist at a node are `null` in JSON and an empty field in CSV:
//! controls at impact and terminal nodes, forces at impact and terminal
//! nodes, impulses at running and terminal nodes. Where they exist, a
//! contact that is not active has force (or impulse) `0`.

use rbdgen_ddp::{DdpSolver, IterationStats, NodeKind};
use rbdgen_runtime::{ResidualDerivatives, Robot};
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

/// The file format version written as `"format"`.
pub const FORMAT: u32 = 1;

/// What a node is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Controls act over the step.
    Running,
    /// A touchdown impact (no control, no duration).
    Impact,
    /// The final state.
    Terminal,
}

impl Kind {
    /// The name written to the files.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Running => "running",
            Kind::Impact => "impact",
            Kind::Terminal => "terminal",
        }
    }
}

/// A contact of the full robot and its constrained axes (`"xz"`, `"xyz"`).
#[derive(Clone, Debug)]
pub struct ContactInfo {
    /// Name.
    pub name: String,
    /// The world axes it constrains, as letters.
    pub axes: String,
}

/// A solved trajectory as named data, one entry per node (`N + 1`).
#[derive(Clone, Debug)]
pub struct Run {
    /// Robot name.
    pub robot: String,
    /// The problem's title.
    pub title: String,
    /// Second-order mode.
    pub mode: String,
    /// Why the solve ended.
    pub termination: String,
    /// Coordinate names (`nv`).
    pub coordinates: Vec<String>,
    /// Actuated coordinate of each control.
    pub actuated: Vec<usize>,
    /// Every contact of the robot.
    pub contacts: Vec<ContactInfo>,
    /// Time of each node (s).
    pub time: Vec<f64>,
    /// Kind of each node.
    pub kind: Vec<Kind>,
    /// Phase name of each node (the terminal node: the last phase).
    pub phase: Vec<String>,
    /// Active contacts of each node (an impact: the contacts of the phase
    /// it starts).
    pub active: Vec<Vec<String>>,
    /// States `[q; v]`.
    pub xs: Vec<Vec<f64>>,
    /// Controls at running nodes.
    pub us: Vec<Option<Vec<f64>>>,
    /// Contact forces (N) at running nodes: per contact of
    /// [`Run::contacts`], world `[x, y, z]` (0 on unconstrained axes and
    /// inactive contacts).
    pub forces: Vec<Option<Vec<[f64; 3]>>>,
    /// Contact impulses (N·s) at impact nodes, as `forces`.
    pub impulses: Vec<Option<Vec<[f64; 3]>>>,
    /// Feedforward gains `k` at running nodes.
    pub feedforward: Vec<Option<Vec<f64>>>,
    /// Feedback gains `K` (rows = controls) at running nodes.
    pub feedback: Vec<Option<Vec<Vec<f64>>>>,
    /// URDF position limits per coordinate (`±inf` where none).
    pub position_limits: Vec<(f64, f64)>,
    /// URDF velocity limits per coordinate (`inf` where none).
    pub velocity_limits: Vec<f64>,
    /// Torque limits `(lower, upper)` per control, with where they come
    /// from (`None` if unknown).
    pub torque_limits: Option<(Vec<(f64, f64)>, String)>,
    /// Friction coefficient of the friction cone, if the problem has one.
    pub friction: Option<f64>,
    /// The ground height (m).
    pub ground: f64,
    /// The solver's iteration cap per augmented-Lagrangian inner solve.
    pub max_iterations: usize,
    /// The solver's augmented-Lagrangian updates.
    pub al_updates: usize,
    /// The iteration table.
    pub history: Vec<IterationStats>,
}

/// Distributes one node's contact rows (in `active`'s contact-then-axis
/// order) onto `[x, y, z]` per contact of `all`.
fn per_contact(
    all: &[ContactInfo],
    active: &[rbdgen_runtime::Contact],
    l: &[f64],
) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; all.len()];
    let mut row = 0;
    for c in active {
        let slot = all.iter().position(|a| a.name == c.name);
        for axis in c.axes.indices() {
            if let (Some(i), Some(v)) = (slot, l.get(row)) {
                out[i][axis] = *v;
            }
            row += 1;
        }
    }
    out
}

impl Run {
    /// Collects the solver's trajectory (`title`: the problem's
    /// description); the caller fills in `torque_limits` and `friction`
    /// (the problem's).
    pub fn collect<R: ResidualDerivatives + Clone>(
        s: &mut DdpSolver<R>,
        robot: &str,
        title: &str,
        mode: &str,
        termination: &str,
    ) -> Run {
        let full = s.problem_mut().phase_robot(0).inner().clone();
        let contacts: Vec<ContactInfo> = full
            .contacts()
            .iter()
            .map(|c| ContactInfo {
                name: c.name.clone(),
                axes: c.axes.as_str().to_string(),
            })
            .collect();
        let nodes = s.problem().nodes().to_vec();
        let n = nodes.len();
        let xs = s.states();
        let us: Vec<Vec<f64>> = s
            .controls()
            .iter()
            .map(|u| u.iter().copied().collect())
            .collect();
        let ls: Vec<Vec<f64>> = s
            .forces()
            .iter()
            .map(|l| l.iter().copied().collect())
            .collect();
        let mut run = Run {
            robot: robot.into(),
            title: title.into(),
            mode: mode.into(),
            termination: termination.into(),
            coordinates: (0..full.nv())
                .map(|i| full.coordinate_name(i).to_string())
                .collect(),
            actuated: full.actuated().to_vec(),
            contacts,
            time: s.problem().times(),
            kind: Vec::with_capacity(n + 1),
            phase: Vec::with_capacity(n + 1),
            active: Vec::with_capacity(n + 1),
            xs: xs.iter().map(|x| x.iter().copied().collect()).collect(),
            us: Vec::with_capacity(n + 1),
            forces: Vec::with_capacity(n + 1),
            impulses: Vec::with_capacity(n + 1),
            feedforward: Vec::with_capacity(n + 1),
            feedback: Vec::with_capacity(n + 1),
            position_limits: full.position_limits().to_vec(),
            velocity_limits: full.velocity_limits().to_vec(),
            torque_limits: None,
            friction: None,
            ground: s.problem().ground_height(),
            max_iterations: s.options.max_iterations,
            al_updates: s.options.al_updates,
            history: s.history().to_vec(),
        };
        for (k, node) in nodes.iter().enumerate() {
            let phase = node.phase();
            run.phase.push(s.problem().phase_name(phase).to_string());
            let active = s.problem().phase_contacts(phase).to_vec();
            run.active
                .push(active.iter().map(|c| c.name.clone()).collect());
            match node {
                NodeKind::Running { .. } => {
                    run.kind.push(Kind::Running);
                    run.us.push(Some(us[k].clone()));
                    run.forces
                        .push(Some(per_contact(&run.contacts, &active, &ls[k])));
                    run.impulses.push(None);
                    let gains = s.gains(k);
                    run.feedforward
                        .push(gains.map(|(f, _)| f.iter().copied().collect()));
                    run.feedback.push(gains.map(|(_, kk)| {
                        (0..kk.nrows())
                            .map(|i| kk.row(i).iter().copied().collect())
                            .collect()
                    }));
                }
                NodeKind::Impact { .. } => {
                    run.kind.push(Kind::Impact);
                    run.us.push(None);
                    run.forces.push(None);
                    let imp = s.problem_mut().impact_robot(phase).contacts().to_vec();
                    run.impulses
                        .push(Some(per_contact(&run.contacts, &imp, &ls[k])));
                    run.feedforward.push(None);
                    run.feedback.push(None);
                }
            }
        }
        let last = run.phase.last().cloned().unwrap_or_default();
        let last_active = run.active.last().cloned().unwrap_or_default();
        run.kind.push(Kind::Terminal);
        run.phase.push(last);
        run.active.push(last_active);
        run.us.push(None);
        run.forces.push(None);
        run.impulses.push(None);
        run.feedforward.push(None);
        run.feedback.push(None);
        run
    }

    /// Number of coordinates.
    pub fn nv(&self) -> usize {
        self.coordinates.len()
    }

    /// The control names (the actuated joints').
    pub fn control_names(&self) -> Vec<String> {
        self.actuated
            .iter()
            .map(|&i| self.coordinates[i].clone())
            .collect()
    }
}

/// One cell of a column: a number, text, or nothing (JSON `null`).
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// A number.
    Num(f64),
    /// Text.
    Text(String),
    /// No value at this node.
    Null,
}

impl Serialize for Cell {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Cell::Num(v) => s.serialize_f64(*v),
            Cell::Text(t) => s.serialize_str(t),
            Cell::Null => s.serialize_none(),
        }
    }
}

/// The per-node columns in file order: CSV header name (`q.root_x`,
/// `u.fr_hip`, `f.toe_fr.z`, `impulse.toe_fr.z`, ...) and one cell per node.
pub fn columns(r: &Run) -> Vec<(String, Vec<Cell>)> {
    let num = |v: Option<f64>| v.map_or(Cell::Null, Cell::Num);
    let mut c: Vec<(String, Vec<Cell>)> = vec![
        (
            "time".into(),
            r.time.iter().map(|&t| Cell::Num(t)).collect(),
        ),
        (
            "phase".into(),
            r.phase.iter().map(|p| Cell::Text(p.clone())).collect(),
        ),
        (
            "node_kind".into(),
            r.kind
                .iter()
                .map(|k| Cell::Text(k.as_str().into()))
                .collect(),
        ),
        (
            "contacts".into(),
            r.active.iter().map(|a| Cell::Text(a.join(" "))).collect(),
        ),
    ];
    let nv = r.nv();
    for (part, off) in [("q", 0), ("v", nv)] {
        for (i, name) in r.coordinates.iter().enumerate() {
            let col = r.xs.iter().map(|x| Cell::Num(x[off + i])).collect();
            c.push((format!("{part}.{name}"), col));
        }
    }
    for (j, name) in r.control_names().iter().enumerate() {
        let col = r.us.iter().map(|u| num(u.as_ref().map(|u| u[j]))).collect();
        c.push((format!("u.{name}"), col));
    }
    for (part, data) in [("f", &r.forces), ("impulse", &r.impulses)] {
        for (i, ct) in r.contacts.iter().enumerate() {
            for (a, axis) in ["x", "y", "z"].iter().enumerate() {
                if !ct.axes.contains(axis) {
                    continue;
                }
                let col = data
                    .iter()
                    .map(|f| num(f.as_ref().map(|f| f[i][a])))
                    .collect();
                c.push((format!("{part}.{}.{axis}", ct.name), col));
            }
        }
    }
    c
}

/// Columns whose names start with `prefix.` as a JSON object keyed by the
/// rest of the name, nested at each further `.` (`f.toe_fr.z` under
/// `"f"` → `{"toe_fr": {"z": [...]}}`), in column order.
struct Group<'a>(&'a [(String, Vec<Cell>)], String);

impl Serialize for Group<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut keys: Vec<&str> = Vec::new();
        let mut leaf: Vec<Option<&Vec<Cell>>> = Vec::new();
        for (name, cells) in self.0 {
            if let Some(rest) = name.strip_prefix(&self.1) {
                let key = rest.split('.').next().unwrap_or(rest);
                if !keys.contains(&key) {
                    keys.push(key);
                    leaf.push((key == rest).then_some(cells));
                }
            }
        }
        let mut m = s.serialize_map(Some(keys.len()))?;
        for (key, cells) in keys.iter().zip(leaf) {
            match cells {
                Some(cells) => m.serialize_entry(key, cells)?,
                None => m.serialize_entry(key, &Group(self.0, format!("{}{key}.", self.1)))?,
            }
        }
        m.end()
    }
}

/// One iteration, serialized.
#[derive(Serialize)]
pub struct IterationRow {
    iter: usize,
    al: usize,
    cost: f64,
    violation: f64,
    switching: f64,
    gaps: f64,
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
            gaps: s.gaps,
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

const NULLS: &str = "one entry per node (N+1, the last one terminal); null where a value does not exist at a node: u at impact and terminal nodes, f at impact and terminal nodes, impulse at running and terminal nodes; where it exists, an inactive contact has 0";

/// `trajectory.json`: the run's columns grouped by name (`q`, `v`, `u`,
/// `f`, `impulse`), its names, units, the problem's friction coefficient
/// and ground height, the solver's iteration caps, gains and iteration
/// table.
pub fn json(r: &Run) -> Result<String, serde_json::Error> {
    #[derive(Serialize)]
    struct File<'a> {
        format: u32,
        robot: &'a str,
        title: &'a str,
        mode: &'a str,
        termination: &'a str,
        conventions: &'a str,
        units: Units,
        coordinates: &'a [String],
        controls: Vec<String>,
        contact_names: Vec<&'a str>,
        friction: Option<f64>,
        ground: f64,
        max_iterations: usize,
        al_updates: usize,
        time: &'a [Cell],
        phase: &'a [Cell],
        node_kind: &'a [Cell],
        contacts: &'a [Vec<String>],
        q: Group<'a>,
        v: Group<'a>,
        u: Group<'a>,
        f: Group<'a>,
        impulse: Group<'a>,
        feedforward: &'a [Option<Vec<f64>>],
        feedback: &'a [Option<Vec<Vec<f64>>>],
        iterations: Vec<IterationRow>,
    }
    #[derive(Serialize)]
    struct Units {
        time: &'static str,
        q: &'static str,
        v: &'static str,
        u: &'static str,
        f: &'static str,
        impulse: &'static str,
    }
    let c = columns(r);
    let col = |n: &str| {
        c.iter()
            .find(|(name, _)| name == n)
            .map_or(&[][..], |(_, v)| v.as_slice())
    };
    let f = File {
        format: FORMAT,
        robot: &r.robot,
        title: &r.title,
        mode: &r.mode,
        termination: &r.termination,
        conventions: NULLS,
        units: Units {
            time: "s",
            q: "m (prismatic) or rad (revolute)",
            v: "m/s or rad/s",
            u: "N (prismatic) or N·m (revolute)",
            f: "N, world axes, force of the environment on the robot",
            impulse: "N·s, world axes",
        },
        coordinates: &r.coordinates,
        controls: r.control_names(),
        contact_names: r.contacts.iter().map(|c| c.name.as_str()).collect(),
        friction: r.friction,
        ground: r.ground,
        max_iterations: r.max_iterations,
        al_updates: r.al_updates,
        time: col("time"),
        phase: col("phase"),
        node_kind: col("node_kind"),
        contacts: &r.active,
        q: Group(&c, "q.".into()),
        v: Group(&c, "v.".into()),
        u: Group(&c, "u.".into()),
        f: Group(&c, "f.".into()),
        impulse: Group(&c, "impulse.".into()),
        feedforward: &r.feedforward,
        feedback: &r.feedback,
        iterations: rows(&r.history),
    };
    serde_json::to_string_pretty(&f)
}

fn csv_field(c: &Cell) -> String {
    match c {
        Cell::Num(v) => v.to_string(),
        Cell::Null => String::new(),
        Cell::Text(t) if t.contains([',', '"', '\n']) => format!("\"{}\"", t.replace('"', "\"\"")),
        Cell::Text(t) => t.clone(),
    }
}

/// `trajectory.csv`: one row per node, the columns of [`columns`].
pub fn csv(r: &Run) -> String {
    let c = columns(r);
    let names: Vec<&str> = c.iter().map(|(n, _)| n.as_str()).collect();
    let mut s = names.join(",");
    s.push('\n');
    for k in 0..r.time.len() {
        let row: Vec<String> = c.iter().map(|(_, v)| csv_field(&v[k])).collect();
        s += &row.join(",");
        s.push('\n');
    }
    s
}
