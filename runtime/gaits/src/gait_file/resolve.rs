//! Name and number resolution for the build step: coordinates, weights,
//! counts, contacts by name against the robot, each error located at its
//! key's span; the ground height from contacts; the solver options and the
//! warm start of `[solver]` and `[warm_start]`.

use super::error::{GaitFileError, did_you_mean, line_of};
use super::schema::{Coords, Weights};
use super::{GaitFile, Limits, MAX_ITERATIONS, WarmStartPlan};
use rbdgen_runtime::Robot;
use std::ops::Range;

/// Names the build resolves against.
pub(super) struct Names {
    pub(super) coords: Vec<String>,
    pub(super) actuated: Vec<String>,
    pub(super) contacts: Vec<String>,
    pub(super) frames: Vec<String>,
}

impl Names {
    /// The names of `robot`.
    pub(super) fn of<R: rbdgen_runtime::ResidualDerivatives>(robot: &R) -> Names {
        Names {
            coords: (0..robot.nv())
                .map(|i| robot.coordinate_name(i).to_string())
                .collect(),
            actuated: robot
                .actuated()
                .iter()
                .map(|&i| robot.coordinate_name(i).to_string())
                .collect(),
            contacts: robot.contacts().iter().map(|c| c.name.clone()).collect(),
            frames: robot.frames().iter().map(|f| f.name.clone()).collect(),
        }
    }
}

impl GaitFile {
    /// A located error at `span`.
    pub(super) fn err(
        &self,
        span: Range<usize>,
        key: impl Into<String>,
        message: impl Into<String>,
        fix: impl Into<String>,
    ) -> GaitFileError {
        GaitFileError::Invalid {
            path: self.path.clone(),
            line: line_of(&self.text, span.start),
            key: key.into(),
            message: message.into(),
            fix: fix.into(),
        }
    }

    pub(super) fn coords(
        &self,
        c: &toml::Spanned<Coords>,
        names: &[String],
        base: &mut [f64],
        key: &str,
    ) -> Result<(), GaitFileError> {
        match c.get_ref() {
            Coords::List(v) => {
                if v.len() != names.len() {
                    return Err(self.err(
                        c.span(),
                        key,
                        format!("{} numbers given, the robot has {}", v.len(), names.len()),
                        format!(
                            "give {} numbers ({}) or a table by name",
                            names.len(),
                            names.join(", ")
                        ),
                    ));
                }
                base.copy_from_slice(v);
            }
            Coords::Named(m) => {
                for (name, &value) in m {
                    let i = self.name_index(c.span(), key, name, names, "coordinate")?;
                    base[i] = value;
                }
            }
        }
        self.finite(c.span(), key, base)
    }

    pub(super) fn weights(
        &self,
        w: &toml::Spanned<Weights>,
        names: &[String],
        key: &str,
    ) -> Result<Vec<f64>, GaitFileError> {
        let out = match w.get_ref() {
            Weights::All(v) => vec![*v; names.len()],
            Weights::List(v) => {
                if v.len() != names.len() {
                    return Err(self.err(
                        w.span(),
                        key,
                        format!("{} numbers given for {} entries", v.len(), names.len()),
                        format!(
                            "give one number, {} numbers ({}) or a table by name",
                            names.len(),
                            names.join(", ")
                        ),
                    ));
                }
                v.clone()
            }
            Weights::Named(m) => {
                let mut out = vec![m.get("default").copied().unwrap_or(0.0); names.len()];
                for (name, &value) in m.iter().filter(|(n, _)| *n != "default") {
                    out[self.name_index(w.span(), key, name, names, "name")?] = value;
                }
                out
            }
        };
        if let Some(v) = out.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(self.err(
                w.span(),
                key,
                format!("{v} is negative or not finite"),
                "give finite numbers >= 0",
            ));
        }
        Ok(out)
    }

    pub(super) fn name_index(
        &self,
        span: Range<usize>,
        key: &str,
        name: &str,
        names: &[String],
        what: &str,
    ) -> Result<usize, GaitFileError> {
        names.iter().position(|n| n == name).ok_or_else(|| {
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            let fix = match did_you_mean(name, &refs) {
                Some(m) => format!("did you mean `{m}`?"),
                None => "use one of them".into(),
            };
            self.err(
                span,
                key,
                format!(
                    "unknown {what} `{name}`; the robot's are {}",
                    names.join(", ")
                ),
                fix,
            )
        })
    }

    pub(super) fn finite(
        &self,
        span: Range<usize>,
        key: &str,
        v: &[f64],
    ) -> Result<(), GaitFileError> {
        match v.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(self.err(
                span,
                key,
                format!("entry {i} is {}", v[i]),
                "give finite numbers",
            )),
            None => Ok(()),
        }
    }

    pub(super) fn positive(
        &self,
        s: &toml::Spanned<f64>,
        key: &str,
        max: f64,
    ) -> Result<f64, GaitFileError> {
        let v = *s.get_ref();
        if v > 0.0 && v <= max {
            Ok(v)
        } else {
            Err(self.err(
                s.span(),
                key,
                format!("{v} is not in (0, {max}]"),
                format!("give a number > 0 and <= {max}"),
            ))
        }
    }

    pub(super) fn count(
        &self,
        s: &toml::Spanned<i64>,
        key: &str,
        min: i64,
        max: usize,
    ) -> Result<usize, GaitFileError> {
        let v = *s.get_ref();
        if v >= min && v as u64 <= max as u64 {
            Ok(v as usize)
        } else {
            Err(self.err(
                s.span(),
                key,
                format!("{v} is out of range"),
                format!("give an integer from {min} to {max}"),
            ))
        }
    }

    pub(super) fn contact_list(
        &self,
        list: &[toml::Spanned<String>],
        names: &Names,
        key: &str,
    ) -> Result<Vec<usize>, GaitFileError> {
        let mut out: Vec<usize> = Vec::new();
        for c in list {
            let i = self.name_index(c.span(), key, c.get_ref(), &names.contacts, "contact")?;
            if out.contains(&i) {
                return Err(self.err(
                    c.span(),
                    key,
                    format!("contact `{}` is listed twice", c.get_ref()),
                    "list each contact once",
                ));
            }
            out.push(i);
        }
        Ok(out)
    }

    /// Mean world z of the contacts `idx` (robot order) at `q`.
    pub(super) fn contacts_height<R: Robot>(
        &self,
        robot: &mut R,
        q: &[f64],
        idx: &[usize],
        span: Range<usize>,
    ) -> Result<f64, GaitFileError> {
        let mut p = vec![0.0; robot.contact_rows()];
        robot.contact_positions(q, &mut p);
        let (mut sum, mut n, mut row0) = (0.0, 0usize, 0usize);
        for (k, c) in robot.contacts().iter().enumerate() {
            if idx.contains(&k) {
                let Some(z) = c.axes.indices().position(|a| a == 2) else {
                    return Err(self.err(
                        span,
                        "ground.at",
                        format!("contact `{}` has no z axis", c.name),
                        "name contacts with a z axis, or give ground.height",
                    ));
                };
                sum += p[row0 + z];
                n += 1;
            }
            row0 += c.axes.count();
        }
        Ok(sum / n as f64)
    }

    pub(super) fn options(&self, _names: &Names) -> Result<rbdgen_ddp::DdpOptions, GaitFileError> {
        use super::schema::{GateSpec, ModeSpec, ScheduleSpec, ShootingSpec};
        let sv = &self.spec.solver;
        let mut o = rbdgen_ddp::DdpOptions::default();
        if let Some(m) = sv.mode {
            o.mode = match m {
                ModeSpec::Mrneac => rbdgen_ddp::SecondOrder::Mrneac,
                ModeSpec::Tensor => rbdgen_ddp::SecondOrder::Tensor,
                ModeSpec::None => rbdgen_ddp::SecondOrder::None,
            };
        }
        if let Some(sh) = sv.shooting {
            o.shooting = match sh {
                ShootingSpec::Single => rbdgen_ddp::Shooting::Single,
                ShootingSpec::Multiple => rbdgen_ddp::Shooting::Multiple,
            };
        }
        if let Some(sc) = sv.schedule {
            o.schedule = match sc {
                ScheduleSpec::Tassa => rbdgen_ddp::RegSchedule::TASSA,
                ScheduleSpec::Fixed => rbdgen_ddp::RegSchedule::Fixed,
            };
        }
        if let Some(g) = sv.second_order_gate {
            o.second_order_gate = match g {
                GateSpec::Always => rbdgen_ddp::SecondOrderGate::Always,
                GateSpec::AfterFullStep => rbdgen_ddp::SecondOrderGate::AfterFullStep,
            };
        }
        if let Some(n) = &sv.max_iterations {
            o.max_iterations = self.count(n, "solver.max_iterations", 0, MAX_ITERATIONS)?;
        }
        if let Some(n) = &sv.al_updates {
            o.al_updates = self.count(n, "solver.al_updates", 0, 1000)?;
        }
        if let Some(v) = &sv.cost_tol {
            o.cost_tol = self.positive(v, "solver.cost_tol", 1e6)?;
        }
        if let Some(v) = &sv.reg_init {
            o.reg_init = self.positive(v, "solver.reg_init", 1e10)?;
        }
        if let Some(v) = &sv.alpha_min {
            o.alpha_min = self.positive(v, "solver.alpha_min", 1.0)?;
        }
        Ok(o)
    }

    pub(super) fn warm_plan(&self, limits: &Limits) -> Result<WarmStartPlan, GaitFileError> {
        let w = &self.spec.warm_start;
        let gain = |g: &Option<toml::Spanned<f64>>, key: &str| match g {
            Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => Ok(*v.get_ref()),
            Some(v) => Err(self.err(
                v.span(),
                key,
                format!("gain {}", v.get_ref()),
                "give a finite gain >= 0",
            )),
            None => Ok(0.0),
        };
        let _ = limits;
        Ok(WarmStartPlan {
            kind: w.kind,
            kp: gain(&w.kp, "warm_start.kp")?,
            kd: gain(&w.kd, "warm_start.kd")?,
        })
    }
}
