//! Gait files: a robot's gait, costs, initial state, warm start and solver
//! options in TOML (`format = 1`, every key in `docs/gait-file.md`), so an
//! optimized motion needs no Rust.
//!
//! [`load`] (or [`parse`]) reads and checks the file's shape: unknown keys
//! are errors with a did-you-mean, values of the wrong type name their
//! line; [`GaitFile::build`] resolves every name against a robot
//! (coordinates, actuated joints, contacts, frames), checks sizes and
//! numbers, and builds the [`ShootingProblem`] through [`rbdgen_ddp::GaitBuilder`]
//! (a touchdown impact node wherever a phase adds a contact), with
//! Crocoddyl's terms where the file asks for them (free-flyer state
//! regularization, state bounds, the linear friction cone, CoM and
//! swing-foot references per knot: `crocoddyl.rs`). Every error is
//! a [`GaitFileError`] naming the file, the line, the key and the fix;
//! nothing here panics on a file's content. Sizes are bounded by the named
//! limits below before anything is allocated by them, and every number
//! by its documented range (`ranges.rs`) when the file is parsed.
//!
//! ```no_run
//! # fn demo<R: rbdgen_runtime::ResidualDerivatives + Clone>(robot: R) -> Result<(), Box<dyn std::error::Error>> {
//! let file = rbdgen_gaits::gait_file::load(std::path::Path::new("examples/gaits/planar_bound.toml"))?;
//! let mut solver = file.build(robot, &Default::default())?.solver()?;
//! let report = solver.solve();
//! # let _ = report; Ok(()) }
//! ```

mod build;
mod crocoddyl;
mod error;
mod memory;
mod phase;
mod ranges;
mod resolve;
mod scan;
pub mod schema;
mod state;
mod strict;

pub use error::GaitFileError;
pub use memory::bytes_per_node;
pub use schema::WarmKind;

use crate::problems::{crocoddyl_phases, simulate_policy};
use nalgebra::DVector;
use rbdgen_ddp::problem::NodeKind;
use rbdgen_ddp::{DdpOptions, DdpSolver, ShootingProblem, ShootingProblemError};
use rbdgen_runtime::{ResidualDerivatives, Robot};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The largest gait file read (bytes).
pub const MAX_FILE_BYTES: u64 = 1 << 20;
/// The most phases in a gait.
pub const MAX_PHASES: usize = 1000;
/// The most running nodes in one phase.
pub const MAX_KNOTS_PER_PHASE: usize = 100_000;
/// The most nodes (running and impact) in a gait: each holds its
/// workspaces, a few `nx × nx` matrices.
pub const MAX_NODES: usize = 20_000;
/// The smallest time step (s).
pub const MIN_STEP: f64 = 1e-6;
/// The largest time step (s): ten times the shipped gaits' largest (an
/// explicit step of 1 s diverges on any robot with contacts).
pub const MAX_STEP: f64 = 0.1;
/// The largest cost weight (any weight, scale or barrier weight): the
/// cost and its derivatives stay far from overflow at any sane state.
pub const MAX_WEIGHT: f64 = 1e12;
/// The largest `|q|` of a position in a state or reference (m or rad).
pub const MAX_POSITION: f64 = 1e3;
/// The largest `|v|` of a velocity in a state or reference (m/s or rad/s).
pub const MAX_VELOCITY: f64 = 1e3;
/// The largest length in a file (m): ground height, steps, paths, targets.
pub const MAX_LENGTH: f64 = 100.0;
/// The largest gain (Baumgarte, warm-start PD).
pub const MAX_GAIN: f64 = 1e6;
/// The memory budget of a gait's solver (bytes), estimated from the
/// phases before anything is built ([`bytes_per_node`]: about 544 KiB a
/// node on ANYmal, so at most 3855 nodes).
pub const MAX_SOLVER_BYTES: u64 = 2 << 30;
/// The most task terms in one phase.
pub const MAX_TASKS_PER_PHASE: usize = 64;
/// The most iterations asked of the solver.
pub const MAX_ITERATIONS: usize = 100_000;
/// The deepest value: the segments of its table header and dotted key and
/// the arrays and inline tables around it, together (a gait file needs 5).
pub const MAX_NESTING: usize = 16;

/// A parsed gait file (shape checked; names not yet resolved).
#[derive(Debug)]
pub struct GaitFile {
    /// The file's content as read.
    pub spec: schema::Spec,
    path: PathBuf,
    text: String,
}

/// What the caller knows that the robot's traits do not say.
#[derive(Clone, Debug, Default)]
pub struct Defaults {
    /// The URDF's effort limits per actuated joint (the torque limits'
    /// default).
    pub effort_limits: Option<Vec<f64>>,
}

/// The torque limits of a built gait (±∞ without a torque-limit cost).
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// Lower bounds per actuated joint.
    pub lower: Vec<f64>,
    /// Upper bounds per actuated joint.
    pub upper: Vec<f64>,
}

/// The warm start a file asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmStartPlan {
    /// Which.
    pub kind: WarmKind,
    /// PD gain on the joints toward their initial angles.
    pub kp: f64,
    /// Damping gain.
    pub kd: f64,
}

/// A built gait: the problem, the solver options and the warm start.
pub struct GaitProblem<R> {
    /// The shooting problem.
    pub problem: ShootingProblem<R>,
    /// The solver options of `[solver]`.
    pub options: DdpOptions,
    /// The warm start of `[warm_start]`.
    pub warm: WarmStartPlan,
    /// The torque limits the warm start clips to.
    pub limits: Limits,
    /// The robot's mass (kg; 0 when nothing needed it).
    pub mass: f64,
    /// Where the phases are in the file, for the errors of the solve's start.
    context: SolveContext,
}

/// The file, each phase's line and name, and the node-to-phase map of a
/// built gait: a failure of the solver's start (a diverging rollout, a
/// singular contact set) becomes a [`GaitFileError`] naming the phase.
#[derive(Clone, Debug)]
struct SolveContext {
    path: PathBuf,
    /// Per phase: the line of its `h` and its name.
    phases: Vec<(usize, String)>,
    /// The line of `[costs]` (or 1).
    costs_line: usize,
}

/// Reads and parses the gait file at `path` (at most [`MAX_FILE_BYTES`]).
pub fn load(path: &Path) -> Result<GaitFile, GaitFileError> {
    let read = |source| GaitFileError::Read {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(read)?;
    if !meta.is_file() {
        return Err(read(std::io::Error::other("not a regular file")));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(GaitFileError::TooLarge {
            path: path.to_path_buf(),
            size: meta.len(),
            max: MAX_FILE_BYTES,
        });
    }
    let bytes = std::fs::read(path).map_err(read)?;
    parse_bytes(&bytes, path)
}

/// Parses gait-file bytes (`path` names the file in errors).
pub fn parse_bytes(bytes: &[u8], path: &Path) -> Result<GaitFile, GaitFileError> {
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(GaitFileError::TooLarge {
            path: path.to_path_buf(),
            size: bytes.len() as u64,
            max: MAX_FILE_BYTES,
        });
    }
    match std::str::from_utf8(bytes) {
        Ok(text) => parse(text, path),
        Err(e) => {
            let offset = e.valid_up_to();
            let line = bytes[..offset].iter().filter(|&&b| b == b'\n').count() + 1;
            Err(GaitFileError::NotUtf8 {
                path: path.to_path_buf(),
                line,
                offset,
            })
        }
    }
}

/// Parses gait-file text (`path` names the file in errors and anchors a
/// relative `initial.state`).
pub fn parse(text: &str, path: &Path) -> Result<GaitFile, GaitFileError> {
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(GaitFileError::TooLarge {
            path: path.to_path_buf(),
            size: text.len() as u64,
            max: MAX_FILE_BYTES,
        });
    }
    scan::check_depth(text, path)?;
    let located = |e: toml::de::Error| error::from_toml(path, text, &e);
    let de = toml::Deserializer::parse(text).map_err(located)?;
    let spec = schema::Spec::deserialize(strict::Strict(de)).map_err(located)?;
    let file = GaitFile {
        spec,
        path: path.to_path_buf(),
        text: text.to_string(),
    };
    file.check_ranges()?;
    Ok(file)
}

impl GaitFile {
    /// Where the phases are, for [`GaitProblem::solver`]'s errors.
    fn solve_context(&self) -> SolveContext {
        let phases = self.spec.phases.as_ref().map_or(&[][..], |p| p.get_ref());
        let line = |span: std::ops::Range<usize>| error::line_of(&self.text, span.start);
        SolveContext {
            path: self.path.clone(),
            phases: phases
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let name = p.name.clone().unwrap_or_else(|| format!("phase {i}"));
                    (line(p.h.span()), name)
                })
                .collect(),
            costs_line: self
                .text
                .lines()
                .position(|l| l.trim_start().starts_with("[costs"))
                .map_or(1, |i| i + 1),
        }
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The title (`title`, else the file name).
    pub fn title(&self) -> String {
        self.spec
            .title
            .clone()
            .unwrap_or_else(|| self.path.display().to_string())
    }

    /// Checks the file's `robot` (if given) against `name`.
    pub fn expect_robot(&self, name: &str) -> Result<(), GaitFileError> {
        match &self.spec.robot {
            Some(r) if r.get_ref() != name => Err(self.err(
                r.span(),
                "robot",
                format!("the file is written for `{}`, not `{name}`", r.get_ref()),
                format!("run it with --robot {}, or change `robot`", r.get_ref()),
            )),
            _ => Ok(()),
        }
    }

    /// Builds the problem on `robot` (compiled with every contact the gait
    /// names).
    pub fn build<R: ResidualDerivatives + Clone>(
        &self,
        robot: R,
        defaults: &Defaults,
    ) -> Result<GaitProblem<R>, GaitFileError> {
        self.build_problem(robot, defaults)
    }
}

impl<R: ResidualDerivatives> GaitProblem<R> {
    /// The warm start: controls per running node, and for `quasi_static`
    /// the states too (the initial state at every node).
    pub fn guess(&mut self) -> (Option<Vec<DVector<f64>>>, Vec<DVector<f64>>) {
        let WarmStartPlan { kind, kp, kd } = self.warm;
        let (lower, upper) = (self.limits.lower.clone(), self.limits.upper.clone());
        let mass = self.mass;
        let p = &mut self.problem;
        let x0 = p.x0().to_vec();
        match kind {
            WarmKind::Zero => {
                let n = p
                    .nodes()
                    .iter()
                    .filter(|n| matches!(n, NodeKind::Running { .. }))
                    .count();
                (None, vec![DVector::zeros(p.nu()); n])
            }
            WarmKind::QuasiStatic => {
                let (xs, us) = crocoddyl_phases::quasi_static(p);
                (Some(xs), us)
            }
            WarmKind::Pd => (
                None,
                simulate_policy(p, |robot, q, v| {
                    let act = robot.actuated();
                    DVector::from_iterator(
                        act.len(),
                        act.iter().enumerate().map(|(k, &i)| {
                            (kp * (x0[i] - q[i]) - kd * v[i]).clamp(lower[k], upper[k])
                        }),
                    )
                }),
            ),
            WarmKind::GravityPd => {
                let us = crate::problems::gravity_pd_guess(p, mass, (kp, kd), &lower, &upper);
                (None, us)
            }
        }
    }

    /// The solver on the problem from the warm start. A start that fails
    /// (the initial rollout or guess not finite, singular dynamics) is a
    /// [`GaitFileError`] naming the file, the phase and the keys to check.
    pub fn solver(mut self) -> Result<DdpSolver<R>, GaitFileError> {
        let (xs, us) = self.guess();
        let nodes = self.problem.nodes().to_vec();
        let context = self.context.clone();
        let guessed = xs.is_some();
        match xs {
            Some(xs) => DdpSolver::with_guess(self.problem, self.options, &xs, &us),
            None => DdpSolver::new(self.problem, self.options, &us),
        }
        .map_err(|e| context.locate(&e, &nodes, guessed))
    }
}

impl SolveContext {
    /// The solver's start error `e` as a located gait-file error.
    fn locate(&self, e: &ShootingProblemError, nodes: &[NodeKind], guessed: bool) -> GaitFileError {
        let start = if guessed {
            "the initial guess (warm_start.kind = \"quasi_static\")"
        } else {
            "the initial rollout (the warm start's controls from the initial state)"
        };
        let node = match e {
            ShootingProblemError::Dynamics { node, .. } => Some(*node),
            // the solver names the state reached: "(state K in phase ..."
            ShootingProblemError::NotFinite { what, .. } => what
                .split("(state ")
                .nth(1)
                .and_then(|r| r.split(' ').next())
                .and_then(|k| k.parse::<usize>().ok())
                .map(|k| k.saturating_sub(1)),
            _ => None,
        };
        let phase = node.and_then(|k| nodes.get(k)).map(|n| n.phase());
        match phase.and_then(|i| self.phases.get(i).map(|p| (i, p))) {
            Some((i, (line, name))) => GaitFileError::Invalid {
                path: self.path.clone(),
                line: *line,
                key: format!("phases[{i}]"),
                message: format!("{start} fails in phase {i} ('{name}'): {e}"),
                fix: format!("check phases[{i}].h (a smaller step), phases[{i}].baumgarte and contacts, the initial state (initial.q, initial.v, initial.state) and the warm start's gains"),
            },
            None => GaitFileError::Invalid {
                path: self.path.clone(),
                line: self.costs_line,
                key: "costs".into(),
                message: format!("{start} fails: {e}"),
                fix: "check the weights of [costs], [tracking] and the tasks, the barriers' delta, the phases' h and the initial state (docs/gait-file.md gives every key's range)".into(),
            },
        }
    }
}
