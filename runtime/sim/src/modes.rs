//! The contact bookkeeping: where each contact's rows sit among the
//! robot's contact rows, and one [`ContactSubset`] robot with its
//! [`ContactDynamics`] workspace per contact mode (every subset of the
//! contacts, built once, as `rbdgen-ddp`'s problem builder builds one per
//! phase mode), so switching modes inside a step allocates nothing.

use crate::PlantError;
use rbdgen_runtime::{Contact, ContactDynamics, ContactSubset, Robot};

/// Contacts the plant enumerates modes for (2^8 = 256 modes at most).
pub const MAX_CONTACTS: usize = 8;

/// Row layout of the robot's compiled contacts.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    /// Contact rows in all.
    pub(crate) rows: usize,
    /// Per contact, its z row (among all rows).
    pub(crate) z: Vec<usize>,
    /// Per contact, its first row and row count.
    pub(crate) span: Vec<(usize, usize)>,
}

impl Layout {
    pub(crate) fn new(contacts: &[Contact]) -> Result<Self, PlantError> {
        if contacts.len() > MAX_CONTACTS {
            return Err(PlantError::TooManyContacts {
                contacts: contacts.len(),
                max: MAX_CONTACTS,
            });
        }
        let (mut z, mut span, mut row) = (Vec::new(), Vec::new(), 0);
        for c in contacts {
            let Some(zi) = c.axes.indices().position(|a| a == 2) else {
                return Err(PlantError::NoVerticalAxis {
                    contact: c.name.clone(),
                });
            };
            z.push(row + zi);
            span.push((row, c.axes.count()));
            row += c.axes.count();
        }
        Ok(Layout { rows: row, z, span })
    }

    /// Contacts.
    pub(crate) fn n(&self) -> usize {
        self.z.len()
    }
}

/// One contact mode: its robot, workspace, and each of its rows' index
/// among all rows.
#[derive(Clone, Debug)]
pub(crate) struct Mode<R> {
    pub(crate) robot: ContactSubset<R>,
    pub(crate) dynamics: ContactDynamics,
    pub(crate) full_row: Vec<usize>,
    /// `(row in this mode, contact)` of each active contact's z row.
    pub(crate) normals: Vec<(usize, usize)>,
}

impl<R> Mode<R> {
    /// The active contact whose normal entry of `values` (this mode's
    /// rows) is the most negative, if one is negative.
    pub(crate) fn most_negative(&self, values: &[f64]) -> Option<usize> {
        let mut worst: Option<(usize, f64)> = None;
        for &(r, k) in &self.normals {
            if values[r] < 0.0 && worst.is_none_or(|(_, w)| values[r] < w) {
                worst = Some((k, values[r]));
            }
        }
        worst.map(|(k, _)| k)
    }

    /// Contact `k`'s normal entry of `values` (this mode's rows).
    pub(crate) fn normal_of(&self, values: &[f64], k: usize) -> f64 {
        self.normals
            .iter()
            .find(|&&(_, c)| c == k)
            .map_or(0.0, |&(r, _)| values[r])
    }
}

/// Every mode, indexed by its bit mask (bit `k` = contact `k` active).
pub(crate) fn all_modes<R: Robot + Clone>(
    robot: &R,
    layout: &Layout,
) -> Result<Vec<Mode<R>>, PlantError> {
    let contacts = robot.contacts();
    let n = layout.n();
    let mut modes = Vec::with_capacity(1 << n);
    for mask in 0..1usize << n {
        let set: Vec<usize> = (0..n).filter(|k| mask & (1 << k) != 0).collect();
        let active: Vec<Contact> = set.iter().map(|&k| contacts[k].clone()).collect();
        let sub = ContactSubset::new(robot.clone(), &active).map_err(PlantError::Subset)?;
        let full_row: Vec<usize> = set
            .iter()
            .flat_map(|&k| {
                let (r0, len) = layout.span[k];
                r0..r0 + len
            })
            .collect();
        let normals = set
            .iter()
            .map(|&k| {
                let r = full_row
                    .iter()
                    .position(|&f| f == layout.z[k])
                    .expect("z row");
                (r, k)
            })
            .collect();
        modes.push(Mode {
            normals,
            dynamics: ContactDynamics::for_robot(&sub),
            robot: sub,
            full_row,
        });
    }
    Ok(modes)
}
