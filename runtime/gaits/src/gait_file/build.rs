//! From a parsed gait file and a robot to a [`GaitProblem`]: every name
//! resolved against the robot (coordinates, actuated joints, contacts,
//! frames), every size and number checked with the key's line, then the
//! phases (`phase.rs`) handed to [`GaitBuilder`]. [`GaitFile::build_problem`]
//! runs the steps in order: the phase sequence (contacts, node count,
//! memory budget), the initial state, the ground, the references and
//! weights, the cost terms every phase shares, the builder's options.

use super::GaitFile;
use super::error::GaitFileError;
use super::phase::{Cone, PhaseContext, Shared};
use super::resolve::Names;
use super::schema::{BarrierSpec, ForceReference, FrictionKind, PhaseSpec, WarmKind};
use super::state::{Given, within_limits};
use super::{Defaults, GaitProblem, Limits, MAX_NODES, MAX_PHASES, MAX_TASKS_PER_PHASE};
use super::{MAX_KNOTS_PER_PHASE, MAX_STEP, memory};
use crate::problems::total_mass;
use nalgebra::DVector;
use rbdgen_ddp::{GaitBuilder, RelaxedBarrier, ShootingProblemError, TorqueLimits};
use rbdgen_runtime::ResidualDerivatives;
use toml::Spanned;

/// The phase sequence: each phase's contacts (robot order, as listed) and
/// whether it starts with a touchdown.
pub(super) struct Sequence {
    pub(super) sets: Vec<Vec<usize>>,
    pub(super) touchdown: Vec<bool>,
}

impl GaitFile {
    /// Builds the problem on `robot` (see [`GaitFile`]).
    pub(super) fn build_problem<R: ResidualDerivatives + Clone>(
        &self,
        mut robot: R,
        defaults: &Defaults,
    ) -> Result<GaitProblem<R>, GaitFileError> {
        let s = &self.spec;
        if *s.format.get_ref() != 1 {
            return Err(self.err(
                s.format.span(),
                "format",
                format!("format {} is not known", s.format.get_ref()),
                "write `format = 1` (this version reads format 1)",
            ));
        }
        let names = Names::of(&robot);
        let phases = self.phase_list()?;
        let x0 = self.initial_state(&names, &robot)?;
        let seq = self.sequence(phases, &names, &robot)?;
        let ground = self.ground_height(&mut robot, &names, &x0)?;
        let (shared, limits) = self.shared(&mut robot, &names, defaults, x0)?;
        let state_terms = self.state_terms(&robot, &names)?;
        let mut gb = self.builder(ground)?;
        let mut tracker = self.tracker(&mut robot, &shared.x0, &names, ground)?;
        let mut x_ref_k = shared.x_ref.clone();
        let (mut t, mut advanced) = (0.0, None);
        for (i, p) in phases.iter().enumerate() {
            let knots = *p.knots.get_ref() as usize;
            t += knots as f64 * *p.h.get_ref();
            self.phase_reference(i, p, &shared, t, &mut advanced, &mut x_ref_k)?;
            let ctx = PhaseContext {
                robot: &robot,
                names: &names,
                shared: &shared,
                state_terms: &state_terms,
                x_ref: &x_ref_k,
                set: &seq.sets[i],
                touchdown: seq.touchdown[i],
                last: i + 1 == phases.len(),
            };
            gb = gb.phase(self.phase(i, p, &ctx, tracker.as_mut())?);
        }
        let options = self.options(&names)?;
        let warm = self.warm_plan(&limits)?;
        let problem = gb
            .build(robot, &shared.x0)
            .map_err(|e| self.builder_error(phases, e))?;
        Ok(GaitProblem {
            problem,
            options,
            warm,
            limits,
            mass: shared.mass,
            context: self.solve_context(),
        })
    }

    /// `[[phases]]`: present, not empty, at most [`MAX_PHASES`].
    fn phase_list(&self) -> Result<&[PhaseSpec], GaitFileError> {
        let Some(phases) = self.spec.phases.as_ref() else {
            return Err(self.err(
                0..0,
                "phases",
                "no phases",
                "add at least one [[phases]] table",
            ));
        };
        if phases.get_ref().is_empty() {
            return Err(self.err(
                phases.span(),
                "phases",
                "the phase list is empty",
                "add at least one [[phases]] table",
            ));
        }
        if phases.get_ref().len() > MAX_PHASES {
            return Err(self.err(
                phases.span(),
                "phases",
                format!(
                    "{} phases, over the limit of {MAX_PHASES} (MAX_PHASES)",
                    phases.get_ref().len()
                ),
                "split the motion into shorter problems",
            ));
        }
        Ok(phases.get_ref())
    }

    /// `x0` from `[initial]` (`q` or `state`, then `v`), within the URDF's
    /// limits.
    fn initial_state<R: ResidualDerivatives>(
        &self,
        names: &Names,
        robot: &R,
    ) -> Result<Vec<f64>, GaitFileError> {
        let nv = names.coords.len();
        let mut x0 = vec![0.0; 2 * nv];
        let init = &self.spec.initial;
        match (&init.q, &init.state) {
            (Some(q), None) => self.coords(q, &names.coords, &mut x0[..nv], "initial.q")?,
            (None, Some(file)) => {
                let x = super::state::read(self, file, &names.coords)?;
                x0.copy_from_slice(&x);
            }
            (Some(q), Some(_)) => {
                return Err(self.err(
                    q.span(),
                    "initial.q",
                    "both `q` and `state` are given",
                    "keep one of them",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    0..0,
                    "initial",
                    "no initial configuration",
                    "give initial.q = [...] or initial.state = \"file.json\"",
                ));
            }
        }
        if let Some(v) = &init.v {
            self.coords(v, &names.coords, &mut x0[nv..], "initial.v")?;
        }
        let q = match (&init.q, &init.state) {
            (Some(q), _) => Given::Key("initial.q", q),
            (None, Some(file)) => Given::State(file),
            (None, None) => Given::Default,
        };
        let v = match (&init.v, &init.state) {
            (Some(v), _) => Given::Key("initial.v", v),
            (None, Some(file)) => Given::State(file),
            (None, None) => Given::Default,
        };
        within_limits(self, robot, &x0, &names.coords, (q, v))?;
        Ok(x0)
    }

    /// The phases' contacts, sizes and touchdowns; the node count within
    /// [`MAX_NODES`] and the solver's memory within [`super::MAX_SOLVER_BYTES`].
    fn sequence<R: ResidualDerivatives>(
        &self,
        phases: &[PhaseSpec],
        names: &Names,
        robot: &R,
    ) -> Result<Sequence, GaitFileError> {
        let mut prev: Option<Vec<usize>> = match &self.spec.initial.contacts {
            Some(c) => Some(self.contact_list(c, names, "initial.contacts")?),
            None => None,
        };
        let mut seq = Sequence {
            sets: Vec::new(),
            touchdown: Vec::new(),
        };
        let mut budget = memory::Estimate::new(robot);
        let (mut nodes, last) = (0usize, phases.len() - 1);
        for (i, p) in phases.iter().enumerate() {
            let key = |k: &str| format!("phases[{i}].{k}");
            let set = self.contact_list(&p.contacts, names, &key("contacts"))?;
            let knots = self.count(&p.knots, &key("knots"), 0, MAX_KNOTS_PER_PHASE)?;
            self.positive(&p.h, &key("h"), MAX_STEP)?;
            let before = prev.clone().unwrap_or_else(|| set.clone());
            let touchdown = set.iter().any(|c| !before.contains(c));
            if knots == 0 && i < last {
                return Err(self.err(
                    p.knots.span(),
                    key("knots"),
                    "a phase with 0 knots before the last",
                    "give knots >= 1 (only the last phase may have 0 knots: a final touchdown)",
                ));
            }
            if knots == 0 && !touchdown {
                return Err(self.err(p.knots.span(), key("knots"), "the last phase has 0 knots but adds no contact, so there is no touchdown for it to end with", "give knots >= 1, or make the phase add a contact"));
            }
            if p.tasks.len() > MAX_TASKS_PER_PHASE {
                return Err(self.err(
                    p.knots.span(),
                    key("tasks"),
                    format!("{} task terms, over {MAX_TASKS_PER_PHASE}", p.tasks.len()),
                    "merge or drop task terms",
                ));
            }
            nodes += knots + usize::from(touchdown);
            if nodes > MAX_NODES {
                return Err(self.err(
                    p.knots.span(),
                    key("knots"),
                    format!(
                        "the gait reaches {nodes} nodes, over the limit of {MAX_NODES} (MAX_NODES)"
                    ),
                    "use fewer knots or a larger time step",
                ));
            }
            budget.add(knots + usize::from(touchdown));
            if let Some(message) = budget.over() {
                return Err(self.err(
                    p.knots.span(),
                    key("knots"),
                    message,
                    "use fewer knots (a larger time step), or split the motion into shorter problems",
                ));
            }
            prev = Some(set.clone());
            seq.sets.push(set);
            seq.touchdown.push(touchdown);
        }
        Ok(seq)
    }

    /// `[ground]`'s height: given, from contacts at `x0`, or 0.
    fn ground_height<R: ResidualDerivatives>(
        &self,
        robot: &mut R,
        names: &Names,
        x0: &[f64],
    ) -> Result<f64, GaitFileError> {
        let g = &self.spec.ground;
        match (&g.height, &g.at) {
            (Some(h), None) => {
                self.finite(h.span(), "ground.height", &[*h.get_ref()])?;
                Ok(*h.get_ref())
            }
            (None, Some(at)) => {
                let idx = self.contact_list(at, names, "ground.at")?;
                if idx.is_empty() {
                    return Err(self.err(
                        0..0,
                        "ground.at",
                        "no contact given",
                        "name at least one contact, or give ground.height",
                    ));
                }
                let nv = names.coords.len();
                self.contacts_height(robot, &x0[..nv], &idx, at[0].span())
            }
            (None, None) => Ok(0.0),
            (Some(h), Some(_)) => Err(self.err(
                h.span(),
                "ground.height",
                "both `height` and `at` are given",
                "keep one of them",
            )),
        }
    }

    /// The references, weights and shared cost terms of `[reference]` and
    /// `[costs]`, and the torque limits.
    fn shared<R: ResidualDerivatives>(
        &self,
        robot: &mut R,
        names: &Names,
        defaults: &Defaults,
        x0: Vec<f64>,
    ) -> Result<(Shared, Limits), GaitFileError> {
        let nv = names.coords.len();
        let mut x_ref = x0.clone();
        let r = &self.spec.reference;
        if let Some(q) = &r.q {
            self.coords(q, &names.coords, &mut x_ref[..nv], "reference.q")?;
        }
        if let Some(v) = &r.v {
            self.coords(v, &names.coords, &mut x_ref[nv..], "reference.v")?;
        }
        let root_x = names.coords.iter().position(|n| n == "root_x");
        let speed = match &r.forward_speed {
            Some(sp) => {
                self.finite(sp.span(), "reference.forward_speed", &[*sp.get_ref()])?;
                if root_x.is_none() {
                    return Err(self.err(
                        sp.span(),
                        "reference.forward_speed",
                        "the robot has no `root_x` coordinate",
                        "remove it, or give the robot a planar or floating root",
                    ));
                }
                Some(*sp.get_ref())
            }
            None => None,
        };
        let (wx, wt, wu) = self.state_weights(names)?;
        let (torque, limits) = self.torque(names, defaults)?;
        let force = self.force_cost()?;
        let friction = self.friction_cost()?;
        let needs_mass = matches!(force, Some((_, ForceReference::Weight)))
            || self.spec.warm_start.kind == WarmKind::GravityPd;
        let mass = if needs_mass {
            total_mass(robot).map_err(|e| GaitFileError::Problem {
                path: self.path.clone(),
                source: Box::new(e),
            })?
        } else {
            0.0
        };
        let nu = names.actuated.len();
        let shared = Shared {
            nu,
            x0,
            x_ref,
            root_x,
            speed,
            wx,
            wt,
            wu,
            torque,
            force,
            friction,
            mass,
        };
        Ok((shared, limits))
    }

    /// The state, terminal and control weights of `[costs]`.
    #[allow(clippy::type_complexity)]
    fn state_weights(
        &self,
        names: &Names,
    ) -> Result<(Option<Vec<f64>>, Option<Vec<f64>>, Option<Vec<f64>>), GaitFileError> {
        let nv = names.coords.len();
        let c = &self.spec.costs;
        let wx = match &c.state {
            Some(st) => {
                let mut w = self.weights(&st.q, &names.coords, "costs.state.q")?;
                w.extend(self.weights(&st.v, &names.coords, "costs.state.v")?);
                Some(w)
            }
            None => None,
        };
        let wt = match &c.terminal {
            Some(t) => {
                let base = wx.clone().unwrap_or_else(|| vec![0.0; 2 * nv]);
                let mut w = match &t.q {
                    Some(q) => self.weights(q, &names.coords, "costs.terminal.q")?,
                    None => base[..nv].to_vec(),
                };
                w.extend(match &t.v {
                    Some(v) => self.weights(v, &names.coords, "costs.terminal.v")?,
                    None => base[nv..].to_vec(),
                });
                Some(w)
            }
            None => None,
        };
        let wu = match &c.control {
            Some(u) => Some(self.weights(&u.weight, &names.actuated, "costs.control.weight")?),
            None => None,
        };
        Ok((wx, wt, wu))
    }

    /// A relaxed barrier's settings.
    fn barrier(
        &self,
        s: &Spanned<BarrierSpec>,
        key: &str,
    ) -> Result<RelaxedBarrier, GaitFileError> {
        let b = s.get_ref();
        if b.weight > 0.0 && b.weight.is_finite() && b.delta > 0.0 && b.delta.is_finite() {
            Ok(RelaxedBarrier {
                weight: b.weight,
                delta: b.delta,
            })
        } else {
            Err(self.err(
                s.span(),
                key,
                format!("weight {} and delta {}", b.weight, b.delta),
                "give a weight and a delta > 0",
            ))
        }
    }

    /// `[costs.torque_limits]` and the limits the warm start clips to.
    fn torque(
        &self,
        names: &Names,
        defaults: &Defaults,
    ) -> Result<(Option<TorqueLimits>, Limits), GaitFileError> {
        let nu = names.actuated.len();
        let mut limits = Limits {
            lower: vec![f64::NEG_INFINITY; nu],
            upper: vec![f64::INFINITY; nu],
        };
        let Some(ts) = &self.spec.costs.torque_limits else {
            return Ok((None, limits));
        };
        let t = ts.get_ref();
        let key = "costs.torque_limits.limit";
        let upper =
            match (&t.limit, &defaults.effort_limits) {
                (Some(l), _) => self.weights(l, &names.actuated, key)?,
                (None, Some(e)) if e.len() == nu && e.iter().all(|v| v.is_finite() && *v > 0.0) => {
                    e.clone()
                }
                _ => return Err(self.err(
                    ts.span(),
                    key,
                    "the robot's URDF gives no (positive) effort limits for every actuated joint",
                    "give limit = a number or a table by joint name",
                )),
            };
        if let Some(v) = upper.iter().find(|v| **v <= 0.0) {
            let span = t.limit.as_ref().map_or(ts.span(), |l| l.span());
            return Err(self.err(
                span,
                key,
                format!("limit {v} is not positive"),
                "give limits > 0",
            ));
        }
        limits.lower = upper.iter().map(|u| -u).collect();
        limits.upper = upper;
        let barrier = self.barrier(&t.barrier, "costs.torque_limits.barrier")?;
        let torque = TorqueLimits {
            lower: DVector::from_vec(limits.lower.clone()),
            upper: DVector::from_vec(limits.upper.clone()),
            barrier,
        };
        Ok((Some(torque), limits))
    }

    /// `[costs.force]`.
    fn force_cost(&self) -> Result<Option<(f64, ForceReference)>, GaitFileError> {
        let Some(f) = &self.spec.costs.force else {
            return Ok(None);
        };
        let w = *f.weight.get_ref();
        if !(w >= 0.0 && w.is_finite()) {
            return Err(self.err(
                f.weight.span(),
                "costs.force.weight",
                format!("weight {w}"),
                "give a finite weight >= 0",
            ));
        }
        Ok(Some((w, f.reference)))
    }

    /// `[costs.friction]`: the barrier pyramid or the linear cone.
    fn friction_cost(&self) -> Result<Option<(f64, Cone)>, GaitFileError> {
        let Some(f) = &self.spec.costs.friction else {
            return Ok(None);
        };
        let mu = self.positive(&f.mu, "costs.friction.mu", 1e3)?;
        let key = "costs.friction";
        match (f.kind, &f.barrier, &f.weight) {
            (FrictionKind::Barrier, Some(b), None) => Ok(Some((
                mu,
                Cone::Barrier(self.barrier(b, "costs.friction.barrier")?),
            ))),
            (FrictionKind::Linear, None, Some(w)) => {
                let w = self.positive(w, "costs.friction.weight", 1e12)?;
                Ok(Some((mu, Cone::Linear(w, f.inner))))
            }
            (FrictionKind::Barrier, _, _) => Err(self.err(
                f.mu.span(),
                key,
                "the barrier cone needs `barrier` (and no `weight`)",
                "give barrier = { weight, delta }, or kind = \"linear\" with a weight",
            )),
            (FrictionKind::Linear, _, _) => Err(self.err(
                f.mu.span(),
                key,
                "the linear cone needs `weight` (and no `barrier`)",
                "give weight = a number > 0",
            )),
        }
    }

    /// The builder's error `e` at the key of the phase it names.
    fn builder_error(&self, phases: &[PhaseSpec], e: ShootingProblemError) -> GaitFileError {
        use ShootingProblemError as E;
        let at = |i: usize, key: &str, span: Option<std::ops::Range<usize>>| {
            let p = &phases[i.min(phases.len() - 1)];
            let span = span.unwrap_or_else(|| p.h.span());
            let fix = "see docs/gait-file.md for the phase's keys";
            self.err(span, format!("phases[{i}]{key}"), e.to_string(), fix)
        };
        match &e {
            E::NotFloating { index, .. } => {
                let span = phases
                    .get(*index)
                    .and_then(|p| p.integrator.as_ref())
                    .map(|s| s.span());
                at(*index, ".integrator", span)
            }
            E::BadBaumgarte { index, .. } => {
                let span = phases
                    .get(*index)
                    .and_then(|p| p.baumgarte.as_ref())
                    .map(|s| s.span());
                at(*index, ".baumgarte", span)
            }
            E::NoKnots { index, .. } => at(
                *index,
                ".knots",
                Some(phases[(*index).min(phases.len() - 1)].knots.span()),
            ),
            E::BadStep { index, .. } => at(*index, ".h", None),
            E::UnknownContact { index, .. } | E::DuplicateContact { index, .. } => {
                at(*index, ".contacts", None)
            }
            E::Cost { index, .. } => at(*index, "", None),
            _ => at(0, "", None),
        }
    }

    /// The builder with `[ground]`'s and `[initial]`'s options.
    fn builder(&self, ground: f64) -> Result<GaitBuilder, GaitFileError> {
        let g = &self.spec.ground;
        let mut gb = GaitBuilder::new().ground_height(ground);
        if let Some(c) = &self.spec.initial.contacts {
            let refs: Vec<&str> = c.iter().map(|s| s.get_ref().as_str()).collect();
            gb = gb.initial_contacts(&refs);
        }
        if let Some(cl) = &g.clearance {
            let v = cl.get_ref();
            if !(v.weight > 0.0 && v.weight.is_finite() && v.margin >= 0.0 && v.margin.is_finite())
            {
                return Err(self.err(
                    cl.span(),
                    "ground.clearance",
                    format!("weight {} and margin {}", v.weight, v.margin),
                    "give a weight > 0 and a margin >= 0",
                ));
            }
            gb = gb.ground_clearance(v.weight, v.margin);
        }
        if !g.switching {
            gb = gb.without_switching_constraints();
        }
        if g.landing_impulses {
            gb = gb.impulses_on_landing_feet();
        }
        Ok(gb)
    }
}
