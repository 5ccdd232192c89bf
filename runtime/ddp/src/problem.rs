//! The hybrid shooting problem: phases (contact modes with knot counts,
//! steps and costs), built by a [`GaitBuilder`] into the node sequence the
//! solver sweeps.
//!
//! Nodes, in time order: every phase contributes its `knots` running nodes
//! (explicit Euler through the mode's contact dynamics, or symplectic Euler:
//! [`Phase::integrator`]); a phase whose
//! contacts include one not active in the phase before starts with an
//! impact node (touchdown, the perfectly inelastic impact map of the new
//! mode's contacts); liftoff is the identity and adds no node. States are
//! indexed `0..=N` for `N` nodes; node `k` maps state `k` to state `k + 1`.
//! A phase holds one list of cost terms, each charged at its running
//! nodes, at the touchdown node that starts it, or at the state that ends
//! it ([`Where`]); before a touchdown the switching constraint (landing
//! feet at ground height) is charged at that end state too.

mod access;
mod error;
mod modes;
mod node_costs;

pub use error::ShootingProblemError;

use modes::{Modes, known_names, landing_rows, swing_rows};
use node_costs::TaskWork;

use crate::costs::{Cost, CostSum, NodeDims, Where};
use crate::steps::Integrator;
use nalgebra::DVector;
use rbdgen_runtime::ResidualDerivatives;
use rbdgen_runtime::{Axes, Contact, ContactSubset};

/// One phase of a gait: a contact mode held for `knots` steps of `h`.
#[derive(Debug)]
pub struct Phase {
    /// A name for tables and errors.
    pub name: String,
    /// Names of the robot's contacts active in this phase.
    pub contacts: Vec<String>,
    /// Number of running nodes (0 is allowed for the last phase when it
    /// starts with a touchdown: the gait then ends at the post-impact state,
    /// as Crocoddyl's problems end with an impulse and a terminal model).
    pub knots: usize,
    /// Time step (s).
    pub h: f64,
    /// How the running nodes integrate (default explicit Euler).
    pub integrator: Integrator,
    /// The cost terms, in the order they are added, each with where it is
    /// charged (see [`Phase::add`]).
    pub terms: Vec<PhaseTerm>,
    /// Baumgarte gains `(K_p, K_d)` on every active contact (reference: the
    /// world origin, as in Crocoddyl's quadruped problems); `None` = none.
    pub baumgarte: Option<(f64, f64)>,
}

impl Phase {
    /// A phase with no cost yet.
    pub fn new(name: &str, contacts: &[&str], knots: usize, h: f64) -> Self {
        Phase {
            name: name.to_string(),
            contacts: contacts.iter().map(|s| s.to_string()).collect(),
            knots,
            h,
            integrator: Integrator::Euler,
            terms: Vec::new(),
            baumgarte: None,
        }
    }

    /// Appends `terms` (one term or a [`CostSum`]'s, in order), charged
    /// `at` its running nodes (integrated: each adds `h ℓ`), the touchdown
    /// node that starts it (on the pre-impact state, not integrated;
    /// unused if the phase starts without an impact) or its end state.
    /// Terms that read controls or forces are refused at touchdown and end
    /// nodes when the problem is built.
    pub fn add(mut self, at: Where, terms: impl Into<CostSum>) -> Self {
        let terms = terms.into().0.into_iter();
        self.terms.extend(terms.map(|cost| PhaseTerm { at, cost }));
        self
    }

    /// Appends running-node terms (`add(Where::Running, …)`). Like every
    /// builder method it appends: calling it twice keeps both.
    pub fn cost(self, terms: impl Into<CostSum>) -> Self {
        self.add(Where::Running, terms)
    }

    /// Appends terms at the touchdown node starting the phase
    /// (`add(Where::Impact, …)`; unused if the phase starts without an
    /// impact).
    pub fn impact_cost(self, terms: impl Into<CostSum>) -> Self {
        self.add(Where::Impact, terms)
    }

    /// Appends terms at the state ending the phase (`add(Where::End, …)`;
    /// the last phase's end is the problem's terminal state).
    pub fn end_cost(self, terms: impl Into<CostSum>) -> Self {
        self.add(Where::End, terms)
    }

    /// Baumgarte gains on the running nodes' contact constraint,
    /// `a_c + kd v_c + kp p = 0` per active contact (Crocoddyl's
    /// `ContactModel3D` gains `[kp, kd]` with a zero reference).
    pub fn baumgarte(mut self, kp: f64, kd: f64) -> Self {
        self.baumgarte = Some((kp, kd));
        self
    }

    /// Sets how the running nodes integrate ([`Integrator::Euler`] unless
    /// set).
    pub fn integrator(mut self, integrator: Integrator) -> Self {
        self.integrator = integrator;
        self
    }
}

/// One cost term of a phase and where it is charged.
#[derive(Debug)]
pub struct PhaseTerm {
    /// Where the phase charges it.
    pub at: Where,
    /// The term.
    pub cost: Box<dyn Cost>,
}

/// What a node does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    /// A running step of phase `phase` (controls are applied), integrated
    /// by the phase's [`Integrator`].
    Running {
        /// The phase.
        phase: usize,
    },
    /// The touchdown impact that starts phase `phase` (no control).
    Impact {
        /// The phase it starts.
        phase: usize,
    },
}

impl NodeKind {
    /// The phase the node belongs to.
    pub fn phase(self) -> usize {
        match self {
            NodeKind::Running { phase } | NodeKind::Impact { phase } => phase,
        }
    }
}

/// A phase as built: its mode and where it sits in the node sequence.
#[derive(Debug)]
pub(crate) struct PhaseInfo {
    pub name: String,
    pub mode: usize,
    /// The mode of the touchdown impact that starts the phase.
    pub impact_mode: usize,
    pub h: f64,
    pub integrator: Integrator,
    /// The phase's terms (as [`Phase::terms`]).
    pub terms: Vec<PhaseTerm>,
    /// Baumgarte gains `(K_p, K_d)` of the running nodes.
    pub baumgarte: Option<(f64, f64)>,
    /// State index that ends the phase.
    pub end_state: usize,
    /// Switching constraint at `end_state`: the mode whose rows measure it
    /// and the z rows (in that mode) of the landing contacts.
    pub switching: Option<(usize, Vec<usize>)>,
    /// z rows, in the robot's full contact rows, of the contacts not active
    /// in this phase (empty without a [`Clearance`]).
    pub swing: Vec<usize>,
}

/// Turns a gait (phases in order) into a [`ShootingProblem`].
#[derive(Debug, Default)]
pub struct GaitBuilder {
    phases: Vec<Phase>,
    initial_contacts: Option<Vec<String>>,
    ground_height: f64,
    no_switching: bool,
    landing_impulses: bool,
    clearance: Option<Clearance>,
}

/// Swing feet above the ground: at every running node, each contact not
/// active in the node's mode pays `½ weight · min(0, z - ground - margin)²`
/// (integrated like a running cost), with exact derivatives (the foot
/// height's Hessian included). Zero while the foot clears `margin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Penalty weight (per m², per s).
    pub weight: f64,
    /// Height above the ground below which the penalty starts (m).
    pub margin: f64,
}

impl GaitBuilder {
    /// An empty gait (ground at z = 0).
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a phase.
    pub fn phase(mut self, phase: Phase) -> Self {
        self.phases.push(phase);
        self
    }

    /// The contacts active just before the first phase (default: the first
    /// phase's, so the problem starts without an impact). Pass `&[]` for a
    /// robot arriving airborne: a first stance phase then starts with a
    /// touchdown impact.
    pub fn initial_contacts(mut self, contacts: &[&str]) -> Self {
        self.initial_contacts = Some(contacts.iter().map(|s| s.to_string()).collect());
        self
    }

    /// World z of the ground (for switching constraints).
    pub fn ground_height(mut self, z: f64) -> Self {
        self.ground_height = z;
        self
    }

    /// Keeps swing feet above the ground (see [`Clearance`]).
    pub fn ground_clearance(mut self, weight: f64, margin: f64) -> Self {
        self.clearance = Some(Clearance { weight, margin });
        self
    }

    /// Touchdown impacts on the landing feet only, as Crocoddyl's impulse
    /// models (`ImpulseModelMultiple` of the feet touching down): feet
    /// already in stance take no impulse. By default every foot of the new
    /// mode sticks.
    pub fn impulses_on_landing_feet(mut self) -> Self {
        self.landing_impulses = true;
        self
    }

    /// Drops the switching constraints (landing feet at ground height).
    pub fn without_switching_constraints(mut self) -> Self {
        self.no_switching = true;
        self
    }

    /// Builds the problem for `robot` (compiled with every contact the gait
    /// uses) from the initial state `x0 = [q; v]`.
    pub fn build<R: ResidualDerivatives + Clone>(
        self,
        robot: R,
        x0: &[f64],
    ) -> Result<ShootingProblem<R>, ShootingProblemError> {
        if self.phases.is_empty() {
            return Err(ShootingProblemError::NoPhases);
        }
        let nv = robot.nv();
        let nu = robot.actuated().len();
        if x0.len() != 2 * nv {
            return Err(ShootingProblemError::WrongSize {
                what: "the initial state x0 = [q; v]".into(),
                expected: 2 * nv,
                got: x0.len(),
            });
        }
        check_finite("the initial state x0", x0)?;
        check_integrators(&self.phases, &robot)?;
        if let Some(c) = self.clearance
            && !(c.weight > 0.0 && c.weight.is_finite() && c.margin >= 0.0 && c.margin.is_finite())
        {
            return Err(ShootingProblemError::BadClearance {
                weight: c.weight,
                margin: c.margin,
            });
        }
        let known = robot.contacts().to_vec();
        let sets = self.contact_sets(&known)?;
        let initial = self.initial_set(&known, &sets)?;
        // one mode per phase, then (with landing impulses) one per landing set
        let mut all_sets = sets.clone();
        if self.landing_impulses {
            let mut prev = &initial;
            for set in &sets {
                all_sets.push(set.iter().copied().filter(|k| !prev.contains(k)).collect());
                prev = set;
            }
        }
        let modes = Modes::new(&robot, &known, &all_sets)?;
        let (ground, clearance) = (self.ground_height, self.clearance);
        let task = TaskWork::new(robot.frames().len(), nv);
        let (nodes, phases) = self.nodes(&known, &sets, &modes, initial, (nv, nu), &task)?;
        let mut knot_of = Vec::with_capacity(nodes.len());
        for (k, n) in nodes.iter().enumerate() {
            knot_of.push(match (k.checked_sub(1).map(|j| nodes[j]), n) {
                (Some(prev @ NodeKind::Running { .. }), NodeKind::Running { .. }) if prev == *n => {
                    knot_of[k - 1] + 1
                }
                _ => 0,
            });
        }
        let node_mode = nodes
            .iter()
            .map(|n| match *n {
                NodeKind::Running { phase } => phases[phase].mode,
                NodeKind::Impact { phase } => phases[phase].impact_mode,
            })
            .collect();
        Ok(ShootingProblem {
            task,
            knot_of,
            node_mode,
            cost_curvature: true,
            nv,
            nu,
            modes: modes.robots,
            mode_axes: modes.axes,
            phases,
            nodes,
            x0: DVector::from_column_slice(x0),
            ground,
            clearance,
        })
    }

    /// Each phase's contacts as indices in the robot's order (sorted),
    /// after checking knots, step and names.
    fn contact_sets(&self, known: &[Contact]) -> Result<Vec<Vec<usize>>, ShootingProblemError> {
        let mut sets: Vec<Vec<usize>> = Vec::new();
        for (index, p) in self.phases.iter().enumerate() {
            // the last phase may be a touchdown alone (checked in `nodes`)
            if p.knots == 0 && index + 1 < self.phases.len() {
                return Err(ShootingProblemError::NoKnots {
                    index,
                    name: p.name.clone(),
                });
            }
            if !(p.h > 0.0 && p.h.is_finite()) {
                return Err(ShootingProblemError::BadStep {
                    index,
                    name: p.name.clone(),
                    h: p.h,
                });
            }
            if let Some((kp, kd)) = p.baumgarte
                && !(kp.is_finite() && kd.is_finite())
            {
                return Err(ShootingProblemError::BadBaumgarte {
                    index,
                    name: p.name.clone(),
                    kp,
                    kd,
                });
            }
            let mut set = Vec::new();
            for c in &p.contacts {
                let Some(k) = known.iter().position(|k| &k.name == c) else {
                    return Err(ShootingProblemError::UnknownContact {
                        index,
                        name: p.name.clone(),
                        contact: c.clone(),
                        known: known_names(known),
                    });
                };
                if set.contains(&k) {
                    return Err(ShootingProblemError::DuplicateContact {
                        index,
                        name: p.name.clone(),
                        contact: c.clone(),
                    });
                }
                set.push(k);
            }
            set.sort_unstable();
            sets.push(set);
        }
        Ok(sets)
    }

    /// The contacts active before the first phase, as indices.
    fn initial_set(
        &self,
        known: &[Contact],
        sets: &[Vec<usize>],
    ) -> Result<Vec<usize>, ShootingProblemError> {
        let Some(names) = &self.initial_contacts else {
            return Ok(sets[0].clone());
        };
        let mut v = Vec::new();
        for c in names {
            let Some(k) = known.iter().position(|k| &k.name == c) else {
                return Err(ShootingProblemError::UnknownContact {
                    index: 0,
                    name: "initial contacts".into(),
                    contact: c.clone(),
                    known: known_names(known),
                });
            };
            v.push(k);
        }
        Ok(v)
    }

    /// The node sequence and the built phases (costs checked against their
    /// modes, switching constraints before touchdowns, swing rows).
    fn nodes<R: ResidualDerivatives>(
        self,
        known: &[Contact],
        sets: &[Vec<usize>],
        modes: &Modes<R>,
        initial: Vec<usize>,
        (nv, nu): (usize, usize),
        task: &TaskWork,
    ) -> Result<(Vec<NodeKind>, Vec<PhaseInfo>), ShootingProblemError> {
        let mut nodes = Vec::new();
        let mut phases: Vec<PhaseInfo> = Vec::new();
        let mut prev = initial;
        let (no_switching, clearance) = (self.no_switching, self.clearance.is_some());
        for (index, (p, set)) in self.phases.into_iter().zip(sets).enumerate() {
            let mode = modes.of_phase[index];
            let impact_mode = *modes.of_phase.get(sets.len() + index).unwrap_or(&mode);
            let cost_error = |source| ShootingProblemError::Cost {
                index,
                name: p.name.clone(),
                source,
            };
            let frames = task.frames();
            for t in &p.terms {
                let dims = match t.at {
                    Where::Running => NodeDims {
                        at: Where::Running,
                        nx: 2 * nv,
                        nu,
                        contacts: &modes.axes[mode],
                        frames,
                        knots: p.knots,
                    },
                    at => NodeDims::state(at, 2 * nv, frames),
                };
                t.cost
                    .reads()
                    .check_at(t.cost.name(), t.at)
                    .map_err(cost_error)?;
                t.cost.check(&dims).map_err(cost_error)?;
            }
            let landing: Vec<usize> = set.iter().copied().filter(|k| !prev.contains(k)).collect();
            if !landing.is_empty() {
                if index > 0 && !no_switching {
                    let rows = landing_rows(known, set, &landing);
                    if !rows.is_empty() {
                        phases[index - 1].switching = Some((mode, rows));
                    }
                }
                nodes.push(NodeKind::Impact { phase: index });
            } else if p.knots == 0 {
                return Err(ShootingProblemError::NoKnots {
                    index,
                    name: p.name.clone(),
                });
            }
            for _ in 0..p.knots {
                nodes.push(NodeKind::Running { phase: index });
            }
            let swing = if clearance {
                swing_rows(known, set)
            } else {
                Vec::new()
            };
            phases.push(PhaseInfo {
                name: p.name,
                swing,
                mode,
                impact_mode,
                h: p.h,
                integrator: p.integrator,
                terms: p.terms,
                baumgarte: p.baumgarte,
                end_state: nodes.len(),
                switching: None,
            });
            prev = set.clone();
        }
        Ok((nodes, phases))
    }
}

pub(crate) fn check_finite(what: &str, x: &[f64]) -> Result<(), ShootingProblemError> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(ShootingProblemError::NotFinite {
            what: what.to_string(),
            index,
            value: x[index],
        }),
    }
}

/// A hybrid shooting problem: the node sequence, one robot per contact
/// mode, costs and the initial state.
#[derive(Debug)]
pub struct ShootingProblem<R> {
    pub(crate) nv: usize,
    pub(crate) nu: usize,
    pub(crate) modes: Vec<ContactSubset<R>>,
    pub(crate) mode_axes: Vec<Vec<Axes>>,
    pub(crate) phases: Vec<PhaseInfo>,
    pub(crate) nodes: Vec<NodeKind>,
    pub(crate) x0: DVector<f64>,
    pub(crate) ground: f64,
    pub(crate) clearance: Option<Clearance>,
    /// Task-space kinematics entry points and scratch.
    pub(crate) task: TaskWork,
    /// Each node's knot within its phase (0 at impacts).
    pub(crate) knot_of: Vec<usize>,
    /// Each node's contact mode (an impact's may be its landing feet only).
    pub(crate) node_mode: Vec<usize>,
    /// Whether the full second-order modes add the node costs' residual
    /// curvature (see [`ShootingProblem::set_cost_curvature`]).
    pub(crate) cost_curvature: bool,
}

/// [`Integrator::SymplecticSe3`] needs a floating root: the robot's first
/// six coordinates `root_x, root_y, root_z, root_rz, root_ry, root_rx`.
fn check_integrators<R: ResidualDerivatives>(
    phases: &[Phase],
    robot: &R,
) -> Result<(), ShootingProblemError> {
    let chain = rbdgen_runtime::RootKind::Floating.chain();
    let floating = robot.nv() >= chain.len()
        && chain
            .iter()
            .enumerate()
            .all(|(i, c)| robot.coordinate_name(i) == c.0);
    match phases
        .iter()
        .enumerate()
        .find(|(_, p)| p.integrator == Integrator::SymplecticSe3)
    {
        Some((index, p)) if !floating => Err(ShootingProblemError::NotFloating {
            index,
            name: p.name.clone(),
        }),
        _ => Ok(()),
    }
}
