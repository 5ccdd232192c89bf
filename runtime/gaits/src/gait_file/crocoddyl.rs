//! The gait file's Crocoddyl terms (`SimpleQuadrupedalGaitProblem`'s, see
//! `docs/crocoddyl-gaits.md`): `[costs.free_flyer_state]`
//! ([`FreeFlyerStateReg`] on running, impact and final nodes),
//! `[costs.state_bounds]` ([`StateBounds`] on the URDF's limits), and
//! `[tracking]` with the phases' `step`, `com_path` and `land`: the CoM and
//! swing-foot references per knot and the landing-foot terms at
//! touchdowns, computed from the initial state as the constructors of
//! `problems::anymal` compute them.

use super::GaitFile;
use super::error::GaitFileError;
use super::resolve::Names;
use super::schema::{PhaseSpec, Weights};
use crate::problems::footstep_path;
use rbdgen_ddp::{FreeFlyerStateReg, Phase, StateBounds, Target, TaskQuantity, TaskTerm};
use rbdgen_runtime::TaskSpace;
use toml::Spanned;

/// The state terms of `[costs.free_flyer_state]` and `[costs.state_bounds]`.
pub(super) struct StateTerms {
    running: Option<Vec<f64>>,
    impact: Option<Vec<f64>>,
    reg_final: bool,
    /// The bounds, in every running cost.
    pub(super) bounds: Option<StateBounds>,
    bounds_final: bool,
}

/// The tracking terms of one phase.
#[derive(Default)]
pub(super) struct TrackTerms {
    running: Vec<TaskTerm>,
    impact: Vec<TaskTerm>,
    end: Vec<TaskTerm>,
}

/// Feet (tracked index) touching down and their footTrack targets.
type Landings = Vec<(usize, [f64; 3])>;

/// `[tracking]`'s state along the phases: where the feet and the CoM
/// reference are, and the landings owed to the next phase.
pub(super) struct Tracker {
    names: Vec<String>,
    frames: Vec<usize>,
    feet: Vec<[f64; 3]>,
    com: [f64; 3],
    w: [f64; 3],
    ground: f64,
    pending: Option<(usize, Landings)>,
}

impl StateTerms {
    /// `phase` with the running, impact and (for the `last` phase) final
    /// state terms around the tracking terms `t`, in Crocoddyl's order.
    pub(super) fn apply(
        &self,
        mut phase: Phase,
        x_ref: &[f64],
        last: bool,
        t: TrackTerms,
    ) -> Phase {
        if let Some(w) = &self.running {
            phase = phase.cost(FreeFlyerStateReg::new(x_ref, w));
        }
        for term in t.running {
            phase = phase.cost(term);
        }
        for term in t.impact {
            phase = phase.impact_cost(term);
        }
        if let Some(w) = &self.impact {
            phase = phase.impact_cost(FreeFlyerStateReg::new(x_ref, w));
        }
        if last {
            if let (Some(w), true) = (&self.running, self.reg_final) {
                phase = phase.end_cost(FreeFlyerStateReg::new(x_ref, w));
            }
            if let (Some(b), true) = (&self.bounds, self.bounds_final) {
                phase = phase.end_cost(b.clone());
            }
        }
        for term in t.end {
            phase = phase.end_cost(term);
        }
        phase
    }
}

impl GaitFile {
    fn nonneg(&self, s: &Spanned<f64>, key: &str) -> Result<f64, GaitFileError> {
        let v = *s.get_ref();
        if v >= 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(
                s.span(),
                key,
                format!("weight {v}"),
                "give a finite weight >= 0",
            ))
        }
    }

    /// `weight · w²` over the state entries.
    fn ff_weights(
        &self,
        (weight, q, v): (&Spanned<f64>, &Spanned<Weights>, &Spanned<Weights>),
        names: &Names,
        key: &str,
    ) -> Result<Vec<f64>, GaitFileError> {
        let c = self.nonneg(weight, &format!("{key}.weight"))?;
        let mut w = self.weights(q, &names.coords, &format!("{key}.q"))?;
        w.extend(self.weights(v, &names.coords, &format!("{key}.v"))?);
        Ok(w.into_iter().map(|w| c * w * w).collect())
    }

    /// Reads `[costs.free_flyer_state]` and `[costs.state_bounds]`.
    pub(super) fn state_terms<R: TaskSpace>(
        &self,
        robot: &R,
        names: &Names,
    ) -> Result<StateTerms, GaitFileError> {
        let c = &self.spec.costs;
        let mut t = StateTerms {
            running: None,
            impact: None,
            reg_final: false,
            bounds: None,
            bounds_final: false,
        };
        if let Some(ff) = &c.free_flyer_state {
            let floating = names.coords.len() >= 6
                && names.coords[0] == "root_x"
                && names.coords[5] == "root_rx";
            if !floating {
                return Err(self.err(
                    ff.span(),
                    "costs.free_flyer_state",
                    "the robot has no floating root",
                    "use [costs.state] instead (plain coordinates)",
                ));
            }
            let f = ff.get_ref();
            let key = "costs.free_flyer_state";
            t.running = Some(self.ff_weights((&f.weight, &f.q, &f.v), names, key)?);
            if let Some(i) = &f.impact {
                let key = "costs.free_flyer_state.impact";
                t.impact = Some(self.ff_weights((&i.weight, &i.q, &i.v), names, key)?);
            }
            t.reg_final = f.at_final;
        }
        if let Some(sb) = &c.state_bounds {
            let b = sb.get_ref();
            let w = self.nonneg(&b.weight, "costs.state_bounds.weight")?;
            let bounds =
                StateBounds::from_limits(robot.position_limits(), robot.velocity_limits(), w)
                    .map_err(|e| {
                        self.err(
                            sb.span(),
                            "costs.state_bounds",
                            e.to_string(),
                            "check the URDF's joint limits",
                        )
                    })?;
            t.bounds = Some(bounds);
            t.bounds_final = b.at_final;
        }
        Ok(t)
    }

    /// Reads `[tracking]`: the feet and the CoM reference at `x0` (the
    /// feet's mean in x and y, the CoM's height).
    pub(super) fn tracker<R: TaskSpace>(
        &self,
        robot: &mut R,
        x0: &[f64],
        names: &Names,
        ground: f64,
    ) -> Result<Option<Tracker>, GaitFileError> {
        let Some(ts) = &self.spec.tracking else {
            return Ok(None);
        };
        let t = ts.get_ref();
        if t.feet.is_empty() {
            return Err(self.err(
                ts.span(),
                "tracking.feet",
                "no feet given",
                "list the feet's frames",
            ));
        }
        let mut frames = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for f in &t.feet {
            if !seen.insert(f.get_ref().as_str()) {
                return Err(self.err(
                    f.span(),
                    "tracking.feet",
                    format!("foot `{}` is listed twice", f.get_ref()),
                    "list each foot once",
                ));
            }
            let i = self.name_index(
                f.span(),
                "tracking.feet",
                f.get_ref(),
                &names.frames,
                "frame",
            )?;
            frames.push(robot.frame_index(f.get_ref()).unwrap_or(i));
        }
        let w = [
            self.nonneg(&t.com_weight, "tracking.com_weight")?,
            self.nonneg(&t.foot_weight, "tracking.foot_weight")?,
            self.nonneg(&t.landing_weight, "tracking.landing_weight")?,
        ];
        let (pos, com) = crate::problems::frame_positions(robot, x0);
        let feet: Vec<[f64; 3]> = frames.iter().map(|&f| pos[f]).collect();
        let n = feet.len() as f64;
        let mean = |i: usize| feet.iter().map(|p| p[i]).sum::<f64>() / n;
        let com = [mean(0), mean(1), com[2]];
        Ok(Some(Tracker {
            names: t.feet.iter().map(|f| f.get_ref().clone()).collect(),
            frames,
            feet,
            com,
            w,
            ground,
            pending: None,
        }))
    }

    /// The tracking terms of phase `i` (`knots` running nodes, the contact
    /// names `contacts`; `last`: the gait's last phase).
    pub(super) fn track(
        &self,
        tracker: Option<&mut Tracker>,
        (i, p, knots, last): (usize, &PhaseSpec, usize, bool),
        contacts: &[&str],
    ) -> Result<TrackTerms, GaitFileError> {
        let key = |k: &str| format!("phases[{i}].{k}");
        let Some(tr) = tracker else {
            let given = [
                p.step.as_ref().map(|s| (s.span(), "step")),
                p.com_path.as_ref().map(|s| (s.span(), "com_path")),
                p.land.as_ref().map(|s| (s.span(), "land")),
            ];
            if let Some((span, k)) = given.into_iter().flatten().next() {
                return Err(self.err(
                    span,
                    key(k),
                    "a reference path without a [tracking] table",
                    "add [tracking] with feet, com_weight, foot_weight, landing_weight",
                ));
            }
            return Ok(TrackTerms::default());
        };
        let mut t = TrackTerms::default();
        // the landings the previous phase's step owes this phase
        if let Some((from, landed)) = tr.pending.take() {
            for &(f, target) in &landed {
                if !contacts.contains(&tr.names[f].as_str()) {
                    return Err(self.err(
                        self.phase_span(from, |p| p.step.as_ref().map(|s| s.span())),
                        format!("phases[{from}].step"),
                        format!(
                            "the swing foot `{}` does not land in the next phase",
                            tr.names[f]
                        ),
                        "add it to the next phase's contacts",
                    ));
                }
                let q = TaskQuantity::Translation(tr.frames[f]);
                t.impact
                    .push(TaskTerm::new(q, Target::Fixed(target), tr.w[2]));
            }
        }
        let needs_knots = |span: std::ops::Range<usize>, k: &str| {
            if knots == 0 {
                Err(self.err(
                    span,
                    key(k),
                    "a path on a phase with 0 knots",
                    "give knots >= 1",
                ))
            } else {
                Ok(())
            }
        };
        if let Some(st) = &p.step {
            needs_knots(st.span(), "step")?;
            let s = st.get_ref();
            if !(s.length.is_finite() && s.height.is_finite()) {
                return Err(self.err(
                    st.span(),
                    key("step"),
                    "not finite",
                    "give finite numbers (m)",
                ));
            }
            if last {
                return Err(self.err(
                    st.span(),
                    key("step"),
                    "a step in the last phase: its feet never land",
                    "add a phase where they touch down",
                ));
            }
            t.running = tr.footstep(knots, s.length, s.height, contacts, i);
        }
        if let Some(cp) = &p.com_path {
            needs_knots(cp.span(), "com_path")?;
            let d = self.triple(cp, &key("com_path"))?;
            let n = knots as f64;
            let c = tr.com;
            let path = (0..knots)
                .map(|k| {
                    let s = (k + 1) as f64 / n;
                    [c[0] + d[0] * s, c[1] + d[1] * s, c[2] + d[2] * s]
                })
                .collect();
            t.running.push(TaskTerm::new(
                TaskQuantity::CoM,
                Target::PerKnot(path),
                tr.w[0],
            ));
        }
        if let Some(ld) = &p.land {
            let l = ld.get_ref();
            let d = match l.displacement.as_slice() {
                &[a, b, c] if [a, b, c].iter().all(|v| v.is_finite()) => [a, b, c],
                _ => {
                    return Err(self.err(
                        ld.span(),
                        key("land.displacement"),
                        "not three finite numbers",
                        "give displacement = [x, y, z] (m)",
                    ));
                }
            };
            let Some(hf) = tr.names.iter().position(|n| *n == l.height_from) else {
                return Err(self.err(
                    ld.span(),
                    key("land.height_from"),
                    format!("`{}` is not a tracked foot", l.height_from),
                    format!("use one of {}", tr.names.join(", ")),
                ));
            };
            for (f, p) in tr.feet.iter().enumerate() {
                if !contacts.contains(&tr.names[f].as_str()) {
                    return Err(self.err(
                        ld.span(),
                        key("land"),
                        format!("the foot `{}` is not in the phase's contacts", tr.names[f]),
                        "land on every tracked foot",
                    ));
                }
                let target = [p[0] + d[0], p[1] + d[1], tr.ground + d[2]];
                let q = TaskQuantity::Translation(tr.frames[f]);
                t.impact
                    .push(TaskTerm::new(q, Target::Fixed(target), tr.w[2]));
            }
            let dz = d[2] - tr.feet[hf][2];
            let c = tr.com;
            let goal = Target::Fixed([c[0] + d[0], c[1] + d[1], c[2] + dz]);
            t.running
                .push(TaskTerm::new(TaskQuantity::CoM, goal.clone(), tr.w[0]));
            t.end.push(TaskTerm::new(TaskQuantity::CoM, goal, tr.w[0]));
        }
        Ok(t)
    }

    fn triple(&self, v: &Spanned<Vec<f64>>, key: &str) -> Result<[f64; 3], GaitFileError> {
        match v.get_ref().as_slice() {
            &[a, b, c] if [a, b, c].iter().all(|v| v.is_finite()) => Ok([a, b, c]),
            _ => Err(self.err(
                v.span(),
                key,
                "not three finite numbers",
                "give [x, y, z] (m, world axes)",
            )),
        }
    }

    fn phase_span(
        &self,
        i: usize,
        f: impl Fn(&PhaseSpec) -> Option<std::ops::Range<usize>>,
    ) -> std::ops::Range<usize> {
        let phases = self.spec.phases.as_ref();
        phases
            .and_then(|p| p.get_ref().get(i).and_then(&f))
            .unwrap_or(0..0)
    }
}

impl Tracker {
    /// Crocoddyl's `createFootstepModels`: the swing feet (tracked, not in
    /// `contacts`) rise linearly to `height` at mid-phase and back while
    /// moving `length` forward, the CoM moving by their share; the feet and
    /// CoM advance, the landings are owed to the next phase.
    fn footstep(
        &mut self,
        knots: usize,
        length: f64,
        height: f64,
        contacts: &[&str],
        i: usize,
    ) -> Vec<TaskTerm> {
        let swing: Vec<usize> = (0..self.names.len())
            .filter(|&f| !contacts.contains(&self.names[f].as_str()))
            .collect();
        let step = (length, height, knots);
        let (com_path, paths, landed) = footstep_path(&mut self.com, &mut self.feet, &swing, step);
        self.pending = Some((i, landed));
        let mut terms = vec![TaskTerm::new(
            TaskQuantity::CoM,
            Target::PerKnot(com_path),
            self.w[0],
        )];
        for (&f, p) in swing.iter().zip(paths) {
            let q = TaskQuantity::Translation(self.frames[f]);
            terms.push(TaskTerm::new(q, Target::PerKnot(p), self.w[1]));
        }
        terms
    }
}
