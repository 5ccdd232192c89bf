//! The builder's helpers: one robot per distinct contact mode, and the
//! contact rows of landing and swing feet.

use rbdgen_runtime::{Axes, Contact, ContactSubset, ResidualDerivatives, SubsetError};

/// One robot per distinct contact mode, the modes' axes, and each phase's
/// mode.
pub(super) struct Modes<R> {
    pub(super) robots: Vec<ContactSubset<R>>,
    pub(super) axes: Vec<Vec<Axes>>,
    pub(super) of_phase: Vec<usize>,
}

impl<R: ResidualDerivatives + Clone> Modes<R> {
    pub(super) fn new(
        robot: &R,
        known: &[Contact],
        sets: &[Vec<usize>],
    ) -> Result<Self, SubsetError> {
        let mut mode_sets: Vec<Vec<usize>> = Vec::new();
        let mut modes = Modes {
            robots: Vec::new(),
            axes: Vec::new(),
            of_phase: Vec::new(),
        };
        for set in sets {
            let m = match mode_sets.iter().position(|s| s == set) {
                Some(m) => m,
                None => {
                    let contacts: Vec<Contact> = set.iter().map(|&k| known[k].clone()).collect();
                    modes.axes.push(contacts.iter().map(|c| c.axes).collect());
                    modes
                        .robots
                        .push(ContactSubset::new(robot.clone(), &contacts)?);
                    mode_sets.push(set.clone());
                    mode_sets.len() - 1
                }
            };
            modes.of_phase.push(m);
        }
        Ok(modes)
    }
}

/// `'a', 'b', …`: the robot's contact names for an error message.
pub(super) fn known_names(known: &[Contact]) -> String {
    known
        .iter()
        .map(|c| format!("'{}'", c.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The z rows, in the mode of `set`, of the `landing` contacts.
pub(super) fn landing_rows(known: &[Contact], set: &[usize], landing: &[usize]) -> Vec<usize> {
    let mut rows = Vec::new();
    let mut row0 = 0;
    for &k in set {
        let axes = known[k].axes;
        if landing.contains(&k)
            && let Some(z) = axes.indices().position(|a| a == 2)
        {
            rows.push(row0 + z);
        }
        row0 += axes.count();
    }
    rows
}

/// The z rows, in the robot's full contact rows, of the contacts not in
/// `set` (the swing feet).
pub(super) fn swing_rows(known: &[Contact], set: &[usize]) -> Vec<usize> {
    let mut swing = Vec::new();
    let mut row0 = 0;
    for (k, c) in known.iter().enumerate() {
        if !set.contains(&k)
            && let Some(z) = c.axes.indices().position(|a| a == 2)
        {
            swing.push(row0 + z);
        }
        row0 += c.axes.count();
    }
    swing
}
