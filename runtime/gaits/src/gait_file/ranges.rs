//! The documented range of every number in a gait file (the tables of
//! `docs/gait-file.md`), checked when the file is parsed, each error at its
//! key's line: finite, not subnormal (numerically zero), and inside the
//! key's bounds — so that no number a file may hold makes a cost, a
//! rollout or a derivative overflow, and a bad one is blamed on its key,
//! never on the solver's initial guess.

use super::error::GaitFileError;
use super::schema::{BarrierSpec, Coords, PhaseSpec, Weights};
use super::{GaitFile, MAX_GAIN, MAX_ITERATIONS, MAX_KNOTS_PER_PHASE, MAX_LENGTH};
use super::{MAX_POSITION, MAX_STEP, MAX_VELOCITY, MAX_WEIGHT, MIN_STEP};
use toml::Spanned;

/// `[lo, hi]`, or `(lo, hi]` when `open`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bound {
    lo: f64,
    hi: f64,
    open: bool,
    unit: &'static str,
}

const fn closed(lo: f64, hi: f64, unit: &'static str) -> Bound {
    Bound {
        lo,
        hi,
        open: false,
        unit,
    }
}

const fn positive(hi: f64, unit: &'static str) -> Bound {
    Bound {
        lo: 0.0,
        hi,
        open: true,
        unit,
    }
}

/// A cost weight (>= 0).
const WEIGHT: Bound = closed(0.0, MAX_WEIGHT, "");
/// A weight that must act (> 0).
const ACTING: Bound = positive(MAX_WEIGHT, "");
/// The free-flyer activation weights (squared by the cost).
const ACTIVATION: Bound = closed(0.0, 1e6, "");
/// A time step.
const STEP: Bound = closed(MIN_STEP, MAX_STEP, " s");
/// A signed length (or a target, m or m/s).
const LENGTH: Bound = closed(-MAX_LENGTH, MAX_LENGTH, " m");
/// A position in a state.
const POSITION: Bound = closed(-MAX_POSITION, MAX_POSITION, " (m or rad)");
/// A velocity in a state.
const VELOCITY: Bound = closed(-MAX_VELOCITY, MAX_VELOCITY, " (m/s or rad/s)");
/// A gain.
const GAIN: Bound = closed(0.0, MAX_GAIN, "");
/// A relaxed barrier's `delta`.
const DELTA: Bound = closed(1e-6, 1e3, "");
/// A torque limit.
const TORQUE: Bound = positive(1e6, " N m");

/// `v` as the errors write it: `1e12`, `0.25`, `5e-324`.
pub(super) fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Bound {
    fn contains(&self, v: f64) -> bool {
        let normal = v == 0.0 || v.is_normal();
        let above = if self.open { v > self.lo } else { v >= self.lo };
        normal && above && v <= self.hi
    }

    fn text(&self) -> String {
        let open = if self.open { '(' } else { '[' };
        format!("{open}{}, {}]{}", show(self.lo), show(self.hi), self.unit)
    }
}

impl GaitFile {
    /// `v` (entry `what`, empty for a single number) of `key` in `b`.
    fn bounded(
        &self,
        span: std::ops::Range<usize>,
        key: &str,
        what: &str,
        v: f64,
        b: Bound,
    ) -> Result<(), GaitFileError> {
        if b.contains(v) {
            return Ok(());
        }
        let what = if what.is_empty() {
            String::new()
        } else {
            format!("{what} = ")
        };
        let message = if v != 0.0 && v.is_finite() && !v.is_normal() {
            format!(
                "{what}{} is subnormal (below 2.2e-308: numerically zero)",
                show(v)
            )
        } else {
            format!("{what}{} is not in {}", show(v), b.text())
        };
        Err(self.err(
            span,
            key,
            message,
            format!(
                "give a number in {} (docs/gait-file.md lists every key's range)",
                b.text()
            ),
        ))
    }

    fn number(&self, s: &Spanned<f64>, key: &str, b: Bound) -> Result<(), GaitFileError> {
        self.bounded(s.span(), key, "", *s.get_ref(), b)
    }

    fn numbers(&self, s: &Spanned<Vec<f64>>, key: &str, b: Bound) -> Result<(), GaitFileError> {
        for (i, &v) in s.get_ref().iter().enumerate() {
            self.bounded(s.span(), key, &format!("entry {i}"), v, b)?;
        }
        Ok(())
    }

    fn coords_in(&self, c: &Spanned<Coords>, key: &str, b: Bound) -> Result<(), GaitFileError> {
        match c.get_ref() {
            Coords::List(v) => v
                .iter()
                .enumerate()
                .try_for_each(|(i, &v)| self.bounded(c.span(), key, &format!("entry {i}"), v, b)),
            Coords::Named(m) => m
                .iter()
                .try_for_each(|(n, &v)| self.bounded(c.span(), key, n, v, b)),
        }
    }

    fn weights_in(&self, w: &Spanned<Weights>, key: &str, b: Bound) -> Result<(), GaitFileError> {
        match w.get_ref() {
            Weights::All(v) => self.bounded(w.span(), key, "", *v, b),
            Weights::List(v) => v
                .iter()
                .enumerate()
                .try_for_each(|(i, &v)| self.bounded(w.span(), key, &format!("entry {i}"), v, b)),
            Weights::Named(m) => m
                .iter()
                .try_for_each(|(n, &v)| self.bounded(w.span(), key, n, v, b)),
        }
    }

    fn barrier_in(&self, s: &Spanned<BarrierSpec>, key: &str) -> Result<(), GaitFileError> {
        let b = s.get_ref();
        self.bounded(s.span(), &format!("{key}.weight"), "", b.weight, ACTING)?;
        self.bounded(s.span(), &format!("{key}.delta"), "", b.delta, DELTA)
    }

    /// Checks every number of the file against its range (the module doc).
    pub(super) fn check_ranges(&self) -> Result<(), GaitFileError> {
        let s = &self.spec;
        let opt = |v: &Option<Spanned<f64>>, key: &str, b: Bound| match v {
            Some(v) => self.number(v, key, b),
            None => Ok(()),
        };
        let state = |q: &Option<Spanned<Coords>>, v: &Option<Spanned<Coords>>, key: &str| {
            if let Some(q) = q {
                self.coords_in(q, &format!("{key}.q"), POSITION)?;
            }
            match v {
                Some(v) => self.coords_in(v, &format!("{key}.v"), VELOCITY),
                None => Ok(()),
            }
        };
        state(&s.initial.q, &s.initial.v, "initial")?;
        state(&s.reference.q, &s.reference.v, "reference")?;
        opt(
            &s.reference.forward_speed,
            "reference.forward_speed",
            closed(-MAX_LENGTH, MAX_LENGTH, " m/s"),
        )?;
        opt(&s.ground.height, "ground.height", LENGTH)?;
        if let Some(c) = &s.ground.clearance {
            let v = c.get_ref();
            self.bounded(c.span(), "ground.clearance.weight", "", v.weight, ACTING)?;
            let margin = closed(0.0, MAX_LENGTH, " m");
            self.bounded(c.span(), "ground.clearance.margin", "", v.margin, margin)?;
        }
        self.check_costs()?;
        if let Some(t) = &s.tracking {
            let t = t.get_ref();
            self.number(&t.com_weight, "tracking.com_weight", WEIGHT)?;
            self.number(&t.foot_weight, "tracking.foot_weight", WEIGHT)?;
            self.number(&t.landing_weight, "tracking.landing_weight", WEIGHT)?;
        }
        if let Some(phases) = &s.phases {
            for (i, p) in phases.get_ref().iter().enumerate() {
                self.check_phase(i, p)?;
            }
        }
        opt(&s.warm_start.kp, "warm_start.kp", GAIN)?;
        opt(&s.warm_start.kd, "warm_start.kd", GAIN)?;
        let sv = &s.solver;
        opt(&sv.cost_tol, "solver.cost_tol", positive(1e6, ""))?;
        opt(&sv.reg_init, "solver.reg_init", positive(1e10, ""))?;
        opt(&sv.alpha_min, "solver.alpha_min", closed(1e-12, 1.0, ""))?;
        if let Some(n) = &sv.max_iterations {
            self.count(n, "solver.max_iterations", 0, MAX_ITERATIONS)?;
        }
        if let Some(n) = &sv.al_updates {
            self.count(n, "solver.al_updates", 0, 1000)?;
        }
        Ok(())
    }

    fn check_costs(&self) -> Result<(), GaitFileError> {
        let c = &self.spec.costs;
        if let Some(st) = &c.state {
            self.weights_in(&st.q, "costs.state.q", WEIGHT)?;
            self.weights_in(&st.v, "costs.state.v", WEIGHT)?;
        }
        if let Some(t) = &c.terminal {
            for (w, key) in [(&t.q, "costs.terminal.q"), (&t.v, "costs.terminal.v")] {
                if let Some(w) = w {
                    self.weights_in(w, key, WEIGHT)?;
                }
            }
        }
        if let Some(u) = &c.control {
            self.weights_in(&u.weight, "costs.control.weight", WEIGHT)?;
        }
        if let Some(t) = &c.torque_limits {
            let t = t.get_ref();
            if let Some(l) = &t.limit {
                self.weights_in(l, "costs.torque_limits.limit", TORQUE)?;
            }
            self.barrier_in(&t.barrier, "costs.torque_limits.barrier")?;
        }
        if let Some(f) = &c.force {
            self.number(&f.weight, "costs.force.weight", WEIGHT)?;
        }
        if let Some(f) = &c.friction {
            self.number(&f.mu, "costs.friction.mu", positive(1e3, ""))?;
            if let Some(b) = &f.barrier {
                self.barrier_in(b, "costs.friction.barrier")?;
            }
            if let Some(w) = &f.weight {
                self.number(w, "costs.friction.weight", ACTING)?;
            }
        }
        if let Some(ff) = &c.free_flyer_state {
            let f = ff.get_ref();
            let key = "costs.free_flyer_state";
            self.number(&f.weight, &format!("{key}.weight"), WEIGHT)?;
            self.weights_in(&f.q, &format!("{key}.q"), ACTIVATION)?;
            self.weights_in(&f.v, &format!("{key}.v"), ACTIVATION)?;
            if let Some(i) = &f.impact {
                let key = "costs.free_flyer_state.impact";
                self.number(&i.weight, &format!("{key}.weight"), WEIGHT)?;
                self.weights_in(&i.q, &format!("{key}.q"), ACTIVATION)?;
                self.weights_in(&i.v, &format!("{key}.v"), ACTIVATION)?;
            }
        }
        if let Some(sb) = &c.state_bounds {
            self.number(&sb.get_ref().weight, "costs.state_bounds.weight", WEIGHT)?;
        }
        Ok(())
    }

    fn check_phase(&self, i: usize, p: &PhaseSpec) -> Result<(), GaitFileError> {
        let key = |k: &str| format!("phases[{i}].{k}");
        self.count(&p.knots, &key("knots"), 0, MAX_KNOTS_PER_PHASE)?;
        self.number(&p.h, &key("h"), STEP)?;
        if let Some(t) = &p.terminal_scale {
            self.number(t, &key("terminal_scale"), ACTING)?;
        }
        if let Some(b) = &p.baumgarte {
            self.numbers(b, &key("baumgarte"), GAIN)?;
        }
        if let Some(a) = &p.advance {
            self.number(a, &key("advance"), LENGTH)?;
        }
        if let Some(st) = &p.step {
            let s = st.get_ref();
            self.bounded(st.span(), &key("step.length"), "", s.length, LENGTH)?;
            self.bounded(st.span(), &key("step.height"), "", s.height, LENGTH)?;
        }
        if let Some(c) = &p.com_path {
            self.numbers(c, &key("com_path"), LENGTH)?;
        }
        if let Some(l) = &p.land {
            for (j, &v) in l.get_ref().displacement.iter().enumerate() {
                let what = format!("entry {j}");
                self.bounded(l.span(), &key("land.displacement"), &what, v, LENGTH)?;
            }
        }
        for (j, t) in p.tasks.iter().enumerate() {
            let tk = |k: &str| format!("phases[{i}].tasks[{j}].{k}");
            self.numbers(&t.target, &tk("target"), LENGTH)?;
            self.number(&t.weight, &tk("weight"), WEIGHT)?;
        }
        Ok(())
    }
}

/// The bounds of a state file's entries (`initial.state`): positions and
/// velocities as `initial.q` and `initial.v`.
pub(super) fn state_entry(part: &str, v: f64) -> Result<(), String> {
    let b = if part == "q" { POSITION } else { VELOCITY };
    if b.contains(v) {
        Ok(())
    } else {
        Err(format!("{} is not in {}", show(v), b.text()))
    }
}
