//! The generic backend: the algorithms of [`crate::algo`] run in `f64` on a
//! model loaded at run time, behind the runtime's [`Robot`] trait.

use crate::algo::{self, ContactRow, Workspace};
use crate::model::Model;
use nalgebra::DMatrixViewMut;
use rbdgen_runtime::{Contact, Robot};

/// A contact that names a link the model does not have.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "contact '{contact}' names link '{link}', which robot '{robot}' does not have; use one of its link names (see `rbdgen info`)"
)]
pub struct ContactError {
    /// The robot.
    pub robot: String,
    /// The contact.
    pub contact: String,
    /// The unknown link.
    pub link: String,
}

/// A robot evaluated by interpreting its model: any URDF, no rebuild.
///
/// Owns its workspace, so evaluation never allocates after construction.
#[derive(Clone, Debug)]
pub struct GenericRobot {
    model: Model,
    ws: Workspace<f64>,
    contacts: Vec<Contact>,
    rows: Vec<ContactRow>,
    scratch: Vec<f64>,
}

impl GenericRobot {
    /// The robot with the sidecar's contacts active.
    pub fn new(model: Model) -> Self {
        let contacts = model.contacts.clone();
        Self::with_contacts(model, contacts)
            .expect("the loader checked the sidecar's contact links")
    }

    /// The robot with `contacts` active instead of the sidecar's.
    pub fn with_contacts(model: Model, contacts: Vec<Contact>) -> Result<Self, ContactError> {
        let mut r = GenericRobot {
            ws: Workspace::new(&model),
            model,
            contacts: Vec::new(),
            rows: Vec::new(),
            scratch: Vec::new(),
        };
        r.set_contacts(contacts)?;
        Ok(r)
    }

    /// Replaces the active contact set.
    pub fn set_contacts(&mut self, contacts: Vec<Contact>) -> Result<(), ContactError> {
        self.rows =
            algo::resolve_contacts(&self.model, &contacts).map_err(|link| ContactError {
                robot: self.model.name.clone(),
                contact: contacts
                    .iter()
                    .find(|c| c.link == link)
                    .map(|c| c.name.clone())
                    .unwrap_or_default(),
                link,
            })?;
        self.contacts = contacts;
        let n = self.model.nv();
        let rows = self.contact_rows();
        self.scratch = vec![0.0; (n * n).max(rows * n)];
        Ok(())
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }
}

fn copy_into(src: &[f64], mut dst: DMatrixViewMut<'_, f64>) {
    let (r, c) = dst.shape();
    assert_eq!(src.len(), r * c, "matrix view has the wrong shape");
    for j in 0..c {
        for i in 0..r {
            dst[(i, j)] = src[i + r * j];
        }
    }
}

impl Robot for GenericRobot {
    fn nv(&self) -> usize {
        self.model.nv()
    }
    fn coordinate_name(&self, i: usize) -> &str {
        &self.model.bodies[i].joint_name
    }
    fn contacts(&self) -> &[Contact] {
        &self.contacts
    }
    fn rnea(&mut self, q: &[f64], v: &[f64], a: &[f64], tau: &mut [f64]) {
        algo::rnea(&self.model, &mut self.ws, q, v, Some(a), tau);
    }
    fn bias(&mut self, q: &[f64], v: &[f64], c: &mut [f64]) {
        algo::rnea(&self.model, &mut self.ws, q, v, None, c);
    }
    fn mass_matrix(&mut self, q: &[f64], h: DMatrixViewMut<'_, f64>) {
        let n = self.model.nv();
        let buf = &mut self.scratch[..n * n];
        algo::crba(&self.model, &mut self.ws, q, buf);
        copy_into(buf, h);
    }
    fn contact_jacobian(&mut self, q: &[f64], jc: DMatrixViewMut<'_, f64>) {
        let len = self.model.nv() * self.contact_rows();
        let buf = &mut self.scratch[..len];
        algo::contact_jacobian(&self.model, &mut self.ws, q, &self.rows, buf);
        copy_into(buf, jc);
    }
    fn contact_drift(&mut self, q: &[f64], v: &[f64], drift: &mut [f64]) {
        algo::contact_drift(&self.model, &mut self.ws, q, v, &self.rows, drift);
    }
    fn mrneac(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        mu: &[f64],
        pi: &[f64],
    ) -> f64 {
        algo::mrneac(
            &self.model,
            &mut self.ws,
            q,
            v,
            a,
            &self.rows,
            lambda,
            mu,
            pi,
        )
    }
}
