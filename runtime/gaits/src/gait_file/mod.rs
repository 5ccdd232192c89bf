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
//! limits below before anything is allocated by them.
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
mod resolve;
pub mod schema;
mod state;

pub use error::GaitFileError;
pub use schema::WarmKind;

use crate::problems::{crocoddyl_phases, simulate_policy};
use nalgebra::DVector;
use rbdgen_ddp::problem::NodeKind;
use rbdgen_ddp::{DdpOptions, DdpSolver, ShootingProblem, ShootingProblemError};
use rbdgen_runtime::{ResidualDerivatives, Robot};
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
/// The largest time step (s).
pub const MAX_STEP: f64 = 1.0;
/// The most task terms in one phase.
pub const MAX_TASKS_PER_PHASE: usize = 64;
/// The most iterations asked of the solver.
pub const MAX_ITERATIONS: usize = 100_000;
/// The deepest nesting of arrays and inline tables (a gait file needs 2).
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
    check_nesting(text, path)?;
    let spec: schema::Spec = toml::from_str(text).map_err(|e| error::from_toml(path, text, &e))?;
    Ok(GaitFile {
        spec,
        path: path.to_path_buf(),
        text: text.to_string(),
    })
}

/// Refuses arrays and inline tables nested deeper than [`MAX_NESTING`]
/// before the (recursive) parser sees them: a linear scan that skips
/// strings and comments.
fn check_nesting(text: &str, path: &Path) -> Result<(), GaitFileError> {
    let bytes = text.as_bytes();
    let (mut depth, mut i) = (0usize, 0usize);
    let mut line_start = true;
    while i < bytes.len() {
        let b = bytes[i];
        match b {
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' | b'\'' => {
                let triple = bytes[i..].starts_with(&[b; 3]);
                let close: &[u8] = if triple {
                    &[b, b, b]
                } else {
                    std::slice::from_ref(&bytes[i])
                };
                i += close.len();
                while i < bytes.len() && !bytes[i..].starts_with(close) {
                    if b == b'"' && bytes[i] == b'\\' {
                        i += 1;
                    }
                    if !triple && bytes[i.min(bytes.len() - 1)] == b'\n' {
                        break;
                    }
                    i += 1;
                }
                i += close.len();
                line_start = false;
                continue;
            }
            b'\n' => line_start = true,
            b' ' | b'\t' | b'\r' => {}
            b'[' if line_start && depth == 0 => {
                // a table header: skip to the end of its line
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'[' | b'{' => {
                depth += 1;
                line_start = false;
                if depth > MAX_NESTING {
                    return Err(GaitFileError::Invalid {
                        path: path.to_path_buf(),
                        line: error::line_of(text, i),
                        key: error::key_path(text, i),
                        message: format!("arrays or tables nested over {MAX_NESTING} deep"),
                        fix: "a gait file nests at most 2 levels: flatten the value".into(),
                    });
                }
            }
            b']' | b'}' => {
                depth = depth.saturating_sub(1);
                line_start = false;
            }
            _ => line_start = false,
        }
        i += 1;
    }
    Ok(())
}

impl GaitFile {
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

    /// The solver on the problem from the warm start.
    pub fn solver(mut self) -> Result<DdpSolver<R>, ShootingProblemError> {
        let (xs, us) = self.guess();
        match xs {
            Some(xs) => DdpSolver::with_guess(self.problem, self.options, &xs, &us),
            None => DdpSolver::new(self.problem, self.options, &us),
        }
    }
}
