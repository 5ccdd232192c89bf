//! One `[[phases]]` table to a [`Phase`]: the moving `root_x` reference,
//! the running cost (the shared terms of `[costs]` on the phase's
//! contacts), the Crocoddyl terms, the integrator, the terminal cost, the
//! Baumgarte gains and the `[[phases.tasks]]` — an impact task only where
//! the phase starts with a touchdown.

use super::GaitFile;
use super::crocoddyl::{StateTerms, Tracker};
use super::error::GaitFileError;
use super::resolve::Names;
use super::schema::{ForceReference, IntegratorSpec, PhaseSpec, QuantitySpec, TaskNode};
use rbdgen_ddp::{CostSum, FrictionCone, Integrator, LinearFrictionCone, Phase};
use rbdgen_ddp::{Quadratic, Selector, Target, TaskQuantity, TaskTerm};
use rbdgen_ddp::{RelaxedBarrier, TorqueLimits};
use rbdgen_runtime::{Axes, GRAVITY, ResidualDerivatives};

/// `[costs.friction]`'s cone: relaxed log barriers, or Crocoddyl's linear
/// cone (weight, inner pyramid).
#[derive(Clone, Copy)]
pub(super) enum Cone {
    Barrier(RelaxedBarrier),
    Linear(f64, bool),
}

/// What every phase shares, resolved: the state and its reference, the
/// weights and the cost terms of `[costs]`.
pub(super) struct Shared {
    pub(super) nu: usize,
    pub(super) x0: Vec<f64>,
    pub(super) x_ref: Vec<f64>,
    pub(super) root_x: Option<usize>,
    pub(super) speed: Option<f64>,
    pub(super) wx: Option<Vec<f64>>,
    pub(super) wt: Option<Vec<f64>>,
    pub(super) wu: Option<Vec<f64>>,
    pub(super) torque: Option<TorqueLimits>,
    pub(super) force: Option<(f64, ForceReference)>,
    pub(super) friction: Option<(f64, Cone)>,
    pub(super) mass: f64,
}

/// What one phase's build reads besides its table.
pub(super) struct PhaseContext<'a, R> {
    pub(super) robot: &'a R,
    pub(super) names: &'a Names,
    pub(super) shared: &'a Shared,
    pub(super) state_terms: &'a StateTerms,
    /// The state reference at the phase's end.
    pub(super) x_ref: &'a [f64],
    /// The phase's contacts (robot order, as listed).
    pub(super) set: &'a [usize],
    /// Whether the phase starts with a touchdown.
    pub(super) touchdown: bool,
    /// The gait's last phase.
    pub(super) last: bool,
}

impl GaitFile {
    /// Moves `root_x`'s reference to phase `i`'s end time `t`:
    /// `forward_speed`, then the `advance`s so far (in `advanced`).
    pub(super) fn phase_reference(
        &self,
        i: usize,
        p: &PhaseSpec,
        g: &Shared,
        t: f64,
        advanced: &mut Option<f64>,
        x_ref_k: &mut [f64],
    ) -> Result<(), GaitFileError> {
        let key = format!("phases[{i}].advance");
        if let (Some(sp), Some(ix)) = (g.speed, g.root_x) {
            x_ref_k[ix] = g.x0[ix] + sp * t;
        }
        if let Some(a) = &p.advance {
            if g.root_x.is_none() {
                return Err(self.err(
                    a.span(),
                    key,
                    "the robot has no `root_x` coordinate",
                    "remove it, or give the robot a planar or floating root",
                ));
            }
            self.finite(a.span(), &key, &[*a.get_ref()])?;
            *advanced = Some(advanced.unwrap_or(0.0) + a.get_ref());
        }
        if let (Some(adv), Some(ix)) = (*advanced, g.root_x) {
            let base = match g.speed {
                Some(sp) => g.x0[ix] + sp * t,
                None => g.x_ref[ix],
            };
            x_ref_k[ix] = base + adv;
        }
        Ok(())
    }

    /// Phase `i` (`p`) with its costs and terms.
    pub(super) fn phase<R: ResidualDerivatives>(
        &self,
        i: usize,
        p: &PhaseSpec,
        c: &PhaseContext<'_, R>,
        tracker: Option<&mut Tracker>,
    ) -> Result<Phase, GaitFileError> {
        let key = |k: &str| format!("phases[{i}].{k}");
        let knots = *p.knots.get_ref() as usize;
        let h = *p.h.get_ref();
        let cost = self.running_cost(c)?;
        let listed: Vec<&str> = p.contacts.iter().map(|c| c.get_ref().as_str()).collect();
        let name = p.name.clone().unwrap_or_else(|| format!("phase {i}"));
        let mut phase = Phase::new(&name, &listed, knots, h).cost(cost);
        if let (Some(ld), false) = (&p.land, c.touchdown) {
            return Err(self.no_touchdown(ld.span(), key("land"), "a landing"));
        }
        let terms = self.track(tracker, (i, p, knots, c.last), &listed)?;
        phase = c.state_terms.apply(phase, c.x_ref, c.last, terms);
        phase = phase.integrator(match p.integrator.as_ref().map(|s| *s.get_ref()) {
            None | Some(IntegratorSpec::Euler) => Integrator::Euler,
            Some(IntegratorSpec::Symplectic) => Integrator::SymplecticEuler,
            Some(IntegratorSpec::SymplecticSe3) => Integrator::SymplecticSe3,
        });
        if let Some(w) = &c.shared.wt {
            let scale = match &p.terminal_scale {
                Some(sc) => self.positive(sc, &key("terminal_scale"), 1e12)?,
                None => 1.0,
            };
            let w: Vec<f64> = w.iter().map(|v| v * scale).collect();
            phase = phase.end_cost(Quadratic::new(Selector::State, c.x_ref, &w));
        }
        if let Some(b) = &p.baumgarte {
            match b.get_ref().as_slice() {
                &[kp, kd] if kp.is_finite() && kd.is_finite() => phase = phase.baumgarte(kp, kd),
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
        self.tasks(i, p, c, phase)
    }

    /// The running cost of a phase on the contacts `c.set`.
    fn running_cost<R: ResidualDerivatives>(
        &self,
        c: &PhaseContext<'_, R>,
    ) -> Result<CostSum, GaitFileError> {
        let g = c.shared;
        let axes_of: Vec<Axes> = c.robot.contacts().iter().map(|c| c.axes).collect();
        let mut sorted = c.set.to_vec();
        sorted.sort_unstable();
        let axes: Vec<Axes> = sorted.iter().map(|&k| axes_of[k]).collect();
        let rows: usize = axes.iter().map(|a| a.count()).sum();
        let mut cost = CostSum::new();
        if let Some(w) = &g.wx {
            cost = cost.with(Quadratic::new(Selector::State, c.x_ref, w));
        }
        if let Some(w) = &g.wu {
            cost = cost.with(Quadratic::new(Selector::Control, &vec![0.0; g.nu], w));
        }
        if let Some(tl) = &g.torque {
            cost = cost.with(tl.clone());
        }
        if rows > 0 {
            if let Some((w, reference)) = g.force {
                let mut lref = vec![0.0; rows];
                if reference == ForceReference::Weight {
                    let share = g.mass * GRAVITY / sorted.len() as f64;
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
            match g.friction {
                Some((mu, Cone::Barrier(b))) => cost = cost.with(FrictionCone::new(mu, &axes, b)),
                Some((mu, Cone::Linear(w, inner))) => {
                    let cone = LinearFrictionCone::new(mu, &axes, w, true).map_err(|e| {
                        self.err(0..0, "costs.friction", e.to_string(), "check mu and weight")
                    })?;
                    cost = cost.with(if inner { cone } else { cone.outer() });
                }
                None => {}
            }
        }
        if let Some(b) = &c.state_terms.bounds {
            cost = cost.with(b.clone());
        }
        Ok(cost)
    }

    /// `phase` with the `[[phases.tasks]]` of phase `i`.
    fn tasks<R: ResidualDerivatives>(
        &self,
        i: usize,
        p: &PhaseSpec,
        c: &PhaseContext<'_, R>,
        mut phase: Phase,
    ) -> Result<Phase, GaitFileError> {
        let frames = &c.names.frames;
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
                Some(f) => self.name_index(f.span(), &tk("frame"), f.get_ref(), frames, "frame"),
                None => Err(self.err(
                    task.target.span(),
                    tk("frame"),
                    "no frame given",
                    format!("give frame = one of {}", frames.join(", ")),
                )),
            };
            let quantity = match task.quantity {
                QuantitySpec::Position => TaskQuantity::Translation(frame(&task.frame)?),
                QuantitySpec::Velocity => TaskQuantity::Velocity(frame(&task.frame)?),
                QuantitySpec::Com => TaskQuantity::CoM,
            };
            let term = TaskTerm::new(quantity, Target::Fixed(target), w);
            let node = task
                .node
                .as_ref()
                .map_or(TaskNode::Running, |n| *n.get_ref());
            phase = match node {
                TaskNode::Running => phase.cost(term),
                TaskNode::Impact if c.touchdown => phase.impact_cost(term),
                TaskNode::Impact => {
                    let span = task.node.as_ref().map_or(0..0, |n| n.span());
                    return Err(self.no_touchdown(span, tk("node"), "an `impact` task"));
                }
                TaskNode::End => phase.end_cost(term),
            };
        }
        Ok(phase)
    }

    /// `what` (charged at the phase's touchdown) in a phase that has none.
    fn no_touchdown(&self, span: std::ops::Range<usize>, key: String, what: &str) -> GaitFileError {
        self.err(
            span,
            key,
            format!("{what} in a phase with no touchdown (it adds no contact to the previous phase's), so it would never be charged"),
            "charge it at `running` or `end` nodes, or make the phase add a contact (or set initial.contacts so that the first phase lands)",
        )
    }
}
