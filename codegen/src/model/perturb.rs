//! Model error on purpose: a loaded [`Model`] with some inertial parameters
//! changed, so that a simulation (the "true" robot) and a controller (the
//! nominal one) can disagree in a controlled way.
//!
//! The unit these functions change is the *rigid body* carrying a link: the
//! link and every link welded to it by fixed joints (the loader merges them
//! into one [`crate::model::Body`]). Scaling a body's spatial inertia by `f`
//! scales its mass, its first moment and its rotational inertia together:
//! the centre of mass stays put and the inertia scales with the mass. The
//! links' own masses ([`crate::model::LinkFrame::mass`], which
//! [`Model::total_mass`] sums) are scaled with it, so the model stays
//! consistent.

use super::Model;
use crate::dynamics::spatial::Inertia;
use rbdgen_runtime::util::did_you_mean;
use std::fmt;

/// Why a model could not be perturbed as asked.
#[derive(Clone, Debug, PartialEq)]
pub enum PerturbError {
    /// No link of that name.
    UnknownLink {
        /// The name asked for.
        link: String,
        /// The closest link name, if one is close.
        did_you_mean: Option<String>,
    },
    /// The link is welded to the world (a fixed root): it moves no mass.
    WeldedToWorld {
        /// The link.
        link: String,
    },
    /// The body carrying the link has no mass, so it has no centre of mass.
    Massless {
        /// The link.
        link: String,
    },
    /// A factor or shift that is not finite, or a factor that is not positive.
    BadValue {
        /// What was given (`"factor"`, `"shift"`).
        what: &'static str,
        /// Its value, printed.
        value: String,
    },
}

impl fmt::Display for PerturbError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PerturbError::UnknownLink { link, did_you_mean } => {
                write!(f, "the model has no link '{link}'")?;
                match did_you_mean {
                    Some(s) => write!(f, "; did you mean '{s}'?"),
                    None => write!(f, "; use one of its URDF link names (see `rbdgen info`)"),
                }
            }
            PerturbError::WeldedToWorld { link } => write!(
                f,
                "link '{link}' is welded to the world (fixed root), so its inertia never enters the dynamics; perturb a moving link"
            ),
            PerturbError::Massless { link } => write!(
                f,
                "the body carrying link '{link}' has no mass, so its centre of mass cannot be shifted; give it mass first"
            ),
            PerturbError::BadValue { what, value } => write!(
                f,
                "the {what} {value} is not usable: give a finite {what}{}",
                if *what == "factor" { " > 0" } else { "" }
            ),
        }
    }
}

impl std::error::Error for PerturbError {}

impl Model {
    /// This model with the mass of the rigid body carrying link `link`
    /// scaled by `factor` (its first moment and rotational inertia with it:
    /// the centre of mass stays, the inertia scales with the mass).
    pub fn with_link_mass_scaled(mut self, link: &str, factor: f64) -> Result<Self, PerturbError> {
        check_factor(factor)?;
        let b = self.body_of(link)?;
        self.scale_body(b, factor);
        Ok(self)
    }

    /// This model with every body's mass (and inertia) scaled by `factor`:
    /// `H(q)` and the gravity torques scale by `factor` (armatures aside).
    pub fn with_masses_scaled(mut self, factor: f64) -> Result<Self, PerturbError> {
        check_factor(factor)?;
        for b in 0..self.bodies.len() {
            self.scale_body(b, factor);
        }
        Ok(self)
    }

    /// This model with the centre of mass of the rigid body carrying link
    /// `link` moved by `shift` (metres, in that link's own URDF frame),
    /// mass unchanged and the rotational inertia about the centre of mass
    /// unchanged (the parallel-axis theorem moves it).
    pub fn with_link_com_shifted(
        mut self,
        link: &str,
        shift: [f64; 3],
    ) -> Result<Self, PerturbError> {
        if !shift.iter().all(|x| x.is_finite()) {
            return Err(PerturbError::BadValue {
                what: "shift",
                value: format!("{shift:?}"),
            });
        }
        let b = self.body_of(link)?;
        let r = self.link(link).expect("body_of found it").placement.r;
        let d: [f64; 3] = std::array::from_fn(|a| (0..3).map(|k| r[a][k] * shift[k]).sum());
        let inertia = &mut self.bodies[b].inertia;
        let m = inertia.m;
        if m <= 0.0 {
            return Err(PerturbError::Massless {
                link: link.to_string(),
            });
        }
        let c: [f64; 3] = std::array::from_fn(|a| inertia.h[a] / m);
        let c_new: [f64; 3] = std::array::from_fn(|a| c[a] + d[a]);
        // I_o = I_c + m (|c|² 1 - c cᵀ): remove the old offset, add the new
        let (old, new) = (point_mass_inertia(m, c), point_mass_inertia(m, c_new));
        for a in 0..3 {
            for k in 0..3 {
                inertia.i[a][k] += new[a][k] - old[a][k];
            }
            inertia.h[a] = m * c_new[a];
        }
        Ok(self)
    }

    /// The body carrying `link`.
    fn body_of(&self, link: &str) -> Result<usize, PerturbError> {
        let Some(frame) = self.link(link) else {
            let names: Vec<&str> = self.links.iter().map(|l| l.name.as_str()).collect();
            return Err(PerturbError::UnknownLink {
                link: link.to_string(),
                did_you_mean: did_you_mean(link, &names).map(str::to_string),
            });
        };
        frame.body.ok_or_else(|| PerturbError::WeldedToWorld {
            link: link.to_string(),
        })
    }

    /// Scales body `b`'s inertia and the masses of the links merged into it.
    fn scale_body(&mut self, b: usize, factor: f64) {
        let i = &self.bodies[b].inertia;
        self.bodies[b].inertia = Inertia {
            m: i.m * factor,
            h: i.h.map(|x| x * factor),
            i: i.i.map(|row| row.map(|x| x * factor)),
        };
        for l in self.links.iter_mut().filter(|l| l.body == Some(b)) {
            l.mass *= factor;
        }
    }
}

fn check_factor(factor: f64) -> Result<(), PerturbError> {
    if factor.is_finite() && factor > 0.0 {
        Ok(())
    } else {
        Err(PerturbError::BadValue {
            what: "factor",
            value: format!("{factor}"),
        })
    }
}

/// `m (|c|² 1 - c cᵀ)`: a point mass `m` at `c`, about the origin.
fn point_mass_inertia(m: f64, c: [f64; 3]) -> [[f64; 3]; 3] {
    let cc: f64 = c.iter().map(|x| x * x).sum();
    std::array::from_fn(|a| {
        std::array::from_fn(|k| m * (if a == k { cc } else { 0.0 } - c[a] * c[k]))
    })
}
