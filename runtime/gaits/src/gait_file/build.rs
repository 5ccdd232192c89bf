//! From a parsed gait file and a robot to a [`GaitProblem`]: every name
//! resolved against the robot (coordinates, actuated joints, contacts,
//! frames), every size and number checked with the key's line, then the
//! phases and their costs handed to [`GaitBuilder`].

use super::error::GaitFileError;
use super::resolve::Names;
use super::schema::{ForceReference, FrictionKind, IntegratorSpec, QuantitySpec, TaskNode};
use super::{Defaults, GaitFile, GaitProblem, Limits, MAX_KNOTS_PER_PHASE, MAX_NODES, MAX_PHASES};
use super::{MAX_STEP, MAX_TASKS_PER_PHASE};
use crate::problems::total_mass;
use nalgebra::DVector;
use rbdgen_ddp::{CostSum, FrictionCone, GaitBuilder, Integrator, LinearFrictionCone, Phase};
use rbdgen_ddp::{Quadratic, Reference};
use rbdgen_ddp::{RelaxedBarrier, Selector, TaskQuantity, TaskTerm, TorqueLimits};
use rbdgen_runtime::{Axes, GRAVITY, ResidualDerivatives};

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
        let nv = robot.nv();
        let names = Names {
            coords: (0..nv)
                .map(|i| robot.coordinate_name(i).to_string())
                .collect(),
            actuated: robot
                .actuated()
                .iter()
                .map(|&i| robot.coordinate_name(i).to_string())
                .collect(),
            contacts: robot.contacts().iter().map(|c| c.name.clone()).collect(),
            frames: robot.frames().iter().map(|f| f.name.clone()).collect(),
        };
        let nu = names.actuated.len();
        let Some(phases) = s.phases.as_ref() else {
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
        // the initial state
        let mut x0 = vec![0.0; 2 * nv];
        let init = &s.initial;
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
        // phases: sizes, contacts, the node count
        let mut prev: Option<Vec<usize>> = match &init.contacts {
            Some(c) => Some(self.contact_list(c, &names, "initial.contacts")?),
            None => None,
        };
        let mut sets = Vec::new();
        let mut nodes = 0usize;
        let last = phases.get_ref().len() - 1;
        for (i, p) in phases.get_ref().iter().enumerate() {
            let key = |k: &str| format!("phases[{i}].{k}");
            let set = self.contact_list(&p.contacts, &names, &key("contacts"))?;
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
            prev = Some(set.clone());
            sets.push(set);
        }
        // ground
        let g = &s.ground;
        let ground = match (&g.height, &g.at) {
            (Some(h), None) => {
                self.finite(h.span(), "ground.height", &[*h.get_ref()])?;
                *h.get_ref()
            }
            (None, Some(at)) => {
                let idx = self.contact_list(at, &names, "ground.at")?;
                if idx.is_empty() {
                    return Err(self.err(
                        0..0,
                        "ground.at",
                        "no contact given",
                        "name at least one contact, or give ground.height",
                    ));
                }
                self.contacts_height(&mut robot, &x0[..nv], &idx, at[0].span())?
            }
            (None, None) => 0.0,
            (Some(h), Some(_)) => {
                return Err(self.err(
                    h.span(),
                    "ground.height",
                    "both `height` and `at` are given",
                    "keep one of them",
                ));
            }
        };
        // references and weights
        let mut x_ref = x0.clone();
        let r = &s.reference;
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
        let c = &s.costs;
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
        let barrier = |spanned: &toml::Spanned<super::schema::BarrierSpec>, key: &str| {
            let b = spanned.get_ref();
            if b.weight > 0.0 && b.weight.is_finite() && b.delta > 0.0 && b.delta.is_finite() {
                Ok(RelaxedBarrier {
                    weight: b.weight,
                    delta: b.delta,
                })
            } else {
                Err(self.err(
                    spanned.span(),
                    key,
                    format!("weight {} and delta {}", b.weight, b.delta),
                    "give a weight and a delta > 0",
                ))
            }
        };
        let mut limits = Limits {
            lower: vec![f64::NEG_INFINITY; nu],
            upper: vec![f64::INFINITY; nu],
        };
        let torque = match &c.torque_limits {
            Some(ts) => {
                let t = ts.get_ref();
                let upper = match (&t.limit, &defaults.effort_limits) {
                    (Some(l), _) => self.weights(l, &names.actuated, "costs.torque_limits.limit")?,
                    (None, Some(e)) if e.len() == nu && e.iter().all(|v| v.is_finite() && *v > 0.0) => e.clone(),
                    _ => return Err(self.err(ts.span(), "costs.torque_limits.limit", "the robot's URDF gives no (positive) effort limits for every actuated joint", "give limit = a number or a table by joint name")),
                };
                if let Some(v) = upper.iter().find(|v| **v <= 0.0) {
                    let span = t.limit.as_ref().map_or(ts.span(), |l| l.span());
                    return Err(self.err(
                        span,
                        "costs.torque_limits.limit",
                        format!("limit {v} is not positive"),
                        "give limits > 0",
                    ));
                }
                limits.lower = upper.iter().map(|u| -u).collect();
                limits.upper = upper;
                let b = barrier(&t.barrier, "costs.torque_limits.barrier")?;
                Some(TorqueLimits {
                    lower: DVector::from_vec(limits.lower.clone()),
                    upper: DVector::from_vec(limits.upper.clone()),
                    barrier: b,
                })
            }
            None => None,
        };
        let force = match &c.force {
            Some(f) => {
                let w = *f.weight.get_ref();
                if !(w >= 0.0 && w.is_finite()) {
                    return Err(self.err(
                        f.weight.span(),
                        "costs.force.weight",
                        format!("weight {w}"),
                        "give a finite weight >= 0",
                    ));
                }
                Some((w, f.reference))
            }
            None => None,
        };
        let friction =
            match &c.friction {
                Some(f) => {
                    let mu = self.positive(&f.mu, "costs.friction.mu", 1e3)?;
                    let key = "costs.friction";
                    match (f.kind, &f.barrier, &f.weight) {
                        (FrictionKind::Barrier, Some(b), None) => {
                            Some((mu, Cone::Barrier(barrier(b, "costs.friction.barrier")?)))
                        }
                        (FrictionKind::Linear, None, Some(w)) => {
                            let w = self.positive(w, "costs.friction.weight", 1e12)?;
                            Some((mu, Cone::Linear(w, f.inner)))
                        }
                        (FrictionKind::Barrier, _, _) => return Err(self.err(
                            f.mu.span(),
                            key,
                            "the barrier cone needs `barrier` (and no `weight`)",
                            "give barrier = { weight, delta }, or kind = \"linear\" with a weight",
                        )),
                        (FrictionKind::Linear, _, _) => {
                            return Err(self.err(
                                f.mu.span(),
                                key,
                                "the linear cone needs `weight` (and no `barrier`)",
                                "give weight = a number > 0",
                            ));
                        }
                    }
                }
                None => None,
            };
        let state_terms = self.state_terms(&robot, &names)?;
        let needs_mass = matches!(force, Some((_, ForceReference::Weight)))
            || s.warm_start.kind == super::schema::WarmKind::GravityPd;
        let mass = if needs_mass {
            total_mass(&mut robot).map_err(|e| GaitFileError::Problem {
                path: self.path.clone(),
                source: Box::new(e),
            })?
        } else {
            0.0
        };
        // the builder
        let mut gb = GaitBuilder::new().ground_height(ground);
        if let Some(c) = &init.contacts {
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
        let axes_of: Vec<Axes> = robot.contacts().iter().map(|c| c.axes).collect();
        let mut tracker = self.tracker(&mut robot, &x0, &names, ground)?;
        let mut x_ref_k = x_ref.clone();
        let (mut t, mut advanced) = (0.0, None);
        for (i, p) in phases.get_ref().iter().enumerate() {
            let key = |k: &str| format!("phases[{i}].{k}");
            let knots = *p.knots.get_ref() as usize;
            let h = *p.h.get_ref();
            t += knots as f64 * h;
            if let (Some(sp), Some(ix)) = (speed, root_x) {
                x_ref_k[ix] = x0[ix] + sp * t;
            }
            if let Some(a) = &p.advance {
                if root_x.is_none() {
                    return Err(self.err(
                        a.span(),
                        key("advance"),
                        "the robot has no `root_x` coordinate",
                        "remove it, or give the robot a planar or floating root",
                    ));
                }
                self.finite(a.span(), &key("advance"), &[*a.get_ref()])?;
                advanced = Some(advanced.unwrap_or(0.0) + a.get_ref());
            }
            if let (Some(adv), Some(ix)) = (advanced, root_x) {
                let base = match speed {
                    Some(sp) => x0[ix] + sp * t,
                    None => x_ref[ix],
                };
                x_ref_k[ix] = base + adv;
            }
            let mut sorted = sets[i].clone();
            sorted.sort_unstable();
            let axes: Vec<Axes> = sorted.iter().map(|&k| axes_of[k]).collect();
            let rows: usize = axes.iter().map(|a| a.count()).sum();
            let mut cost = CostSum::new();
            if let Some(w) = &wx {
                cost = cost.with(Quadratic::new(Selector::State, &x_ref_k, w));
            }
            if let Some(w) = &wu {
                cost = cost.with(Quadratic::new(Selector::Control, &vec![0.0; nu], w));
            }
            if let Some(tl) = &torque {
                cost = cost.with(tl.clone());
            }
            if rows > 0 {
                if let Some((w, reference)) = force {
                    let mut lref = vec![0.0; rows];
                    if reference == ForceReference::Weight {
                        let share = mass * GRAVITY / sorted.len() as f64;
                        let mut row = 0;
                        for a in &axes {
                            for ax in a.indices() {
                                if ax == 2 {
                                    lref[row] = share;
                                }
                                row += 1;
                            }
                        }
                    }
                    cost = cost.with(Quadratic::new(Selector::Force, &lref, &vec![w; rows]));
                }
                match friction {
                    Some((mu, Cone::Barrier(b))) => {
                        cost = cost.with(FrictionCone::new(mu, &axes, b))
                    }
                    Some((mu, Cone::Linear(w, inner))) => {
                        let cone = LinearFrictionCone::new(mu, &axes, w, true).map_err(|e| {
                            self.err(0..0, "costs.friction", e.to_string(), "check mu and weight")
                        })?;
                        cost = cost.with(if inner { cone } else { cone.outer() });
                    }
                    None => {}
                }
            }
            if let Some(b) = &state_terms.bounds {
                cost = cost.with(b.clone());
            }
            let listed: Vec<&str> = p.contacts.iter().map(|c| c.get_ref().as_str()).collect();
            let name = p.name.clone().unwrap_or_else(|| format!("phase {i}"));
            let mut phase = Phase::new(&name, &listed, knots, h).cost(cost);
            let terms = self.track(tracker.as_mut(), (i, p, knots, i == last), &listed)?;
            phase = state_terms.apply(phase, &x_ref_k, i == last, terms);
            phase = phase.integrator(match p.integrator {
                None | Some(IntegratorSpec::Euler) => Integrator::Euler,
                Some(IntegratorSpec::Symplectic) => Integrator::SymplecticEuler,
                Some(IntegratorSpec::SymplecticSe3) => Integrator::SymplecticSe3,
            });
            if let Some(w) = &wt {
                let scale = match &p.terminal_scale {
                    Some(sc) => self.positive(sc, &key("terminal_scale"), 1e12)?,
                    None => 1.0,
                };
                let w: Vec<f64> = w.iter().map(|v| v * scale).collect();
                phase = phase.terminal(Quadratic::new(Selector::State, &x_ref_k, &w));
            }
            if let Some(b) = &p.baumgarte {
                match b.get_ref().as_slice() {
                    &[kp, kd] if kp.is_finite() && kd.is_finite() => {
                        phase = phase.baumgarte(kp, kd)
                    }
                    _ => {
                        return Err(self.err(
                            b.span(),
                            key("baumgarte"),
                            "not two finite numbers",
                            "give baumgarte = [kp, kd]",
                        ));
                    }
                }
            }
            for (j, task) in p.tasks.iter().enumerate() {
                let tk = |k: &str| format!("phases[{i}].tasks[{j}].{k}");
                let target: [f64; 3] = match task.target.get_ref().as_slice() {
                    &[a, b, c] if [a, b, c].iter().all(|v| v.is_finite()) => [a, b, c],
                    v => {
                        return Err(self.err(
                            task.target.span(),
                            tk("target"),
                            format!("{} numbers (or not finite)", v.len()),
                            "give target = [x, y, z] in metres, world axes",
                        ));
                    }
                };
                let w = *task.weight.get_ref();
                if !(w >= 0.0 && w.is_finite()) {
                    return Err(self.err(
                        task.weight.span(),
                        tk("weight"),
                        format!("weight {w}"),
                        "give a finite weight >= 0",
                    ));
                }
                let frame = |f: &Option<toml::Spanned<String>>| match f {
                    Some(f) => {
                        self.name_index(f.span(), &tk("frame"), f.get_ref(), &names.frames, "frame")
                    }
                    None => Err(self.err(
                        task.target.span(),
                        tk("frame"),
                        "no frame given",
                        format!("give frame = one of {}", names.frames.join(", ")),
                    )),
                };
                let quantity = match task.quantity {
                    QuantitySpec::Position => TaskQuantity::Translation(frame(&task.frame)?),
                    QuantitySpec::Velocity => TaskQuantity::Velocity(frame(&task.frame)?),
                    QuantitySpec::Com => TaskQuantity::CoM,
                };
                let term = TaskTerm::new(quantity, Reference::Fixed(target), w);
                phase = match task.node {
                    TaskNode::Running => phase.task(term),
                    TaskNode::Impact => phase.impact_task(term),
                    TaskNode::End => phase.end_task(term),
                };
            }
            gb = gb.phase(phase);
        }
        let options = self.options(&names)?;
        let warm = self.warm_plan(&limits)?;
        let problem = gb.build(robot, &x0).map_err(|e| GaitFileError::Problem {
            path: self.path.clone(),
            source: Box::new(e),
        })?;
        Ok(GaitProblem {
            problem,
            options,
            warm,
            limits,
            mass,
        })
    }
}

/// `[costs.friction]`'s cone: relaxed log barriers, or Crocoddyl's linear
/// cone (weight, inner pyramid).
#[derive(Clone, Copy)]
enum Cone {
    Barrier(RelaxedBarrier),
    Linear(f64, bool),
}
