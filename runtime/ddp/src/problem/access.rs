//! A built problem's accessors: sizes, nodes, phases, their robots.

use super::{Integrator, ShootingProblem};
use crate::problem::NodeKind;
use rbdgen_runtime::{Contact, ContactSubset, ResidualDerivatives};

impl<R: ResidualDerivatives> ShootingProblem<R> {
    /// Coordinates `nv` (states are `2 nv`).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Controls per running node.
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// The nodes, in time order.
    pub fn nodes(&self) -> &[NodeKind] {
        &self.nodes
    }

    /// The initial state.
    pub fn x0(&self) -> &[f64] {
        self.x0.as_slice()
    }

    /// Number of phases.
    pub fn phase_count(&self) -> usize {
        self.phases.len()
    }

    /// Name of phase `i`.
    pub fn phase_name(&self, i: usize) -> &str {
        &self.phases[i].name
    }

    /// The contacts active in phase `i`.
    pub fn phase_contacts(&self, i: usize) -> &[Contact] {
        use rbdgen_runtime::Robot;
        self.modes[self.phases[i].mode].contacts()
    }

    /// Time step of phase `i`.
    pub fn phase_h(&self, i: usize) -> f64 {
        self.phases[i].h
    }

    /// How the running nodes of phase `i` integrate.
    pub fn phase_integrator(&self, i: usize) -> Integrator {
        self.phases[i].integrator
    }

    /// The state index that ends phase `i`.
    pub fn phase_end(&self, i: usize) -> usize {
        self.phases[i].end_state
    }

    /// The friction coefficient the problem's running costs enforce (the
    /// first phase's friction cone that has one), `None` without a cone.
    pub fn friction(&self) -> Option<f64> {
        self.running_terms().find_map(|c| c.friction())
    }

    /// The torque limits `(lower, upper)` per control the problem's running
    /// costs enforce (the first phase's that has them), `None` without.
    pub fn torque_limits(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let (lo, hi) = self.running_terms().find_map(|c| c.torque_limits())?;
        Some((lo.to_vec(), hi.to_vec()))
    }

    /// Every phase's running-node terms, in phase order.
    fn running_terms(&self) -> impl Iterator<Item = &dyn crate::costs::Cost> {
        self.phases.iter().flat_map(|p| {
            p.terms
                .iter()
                .filter(|t| t.at == crate::costs::Where::Running)
                .map(|t| &*t.cost)
        })
    }

    /// The ground height of the switching constraints.
    pub fn ground_height(&self) -> f64 {
        self.ground
    }

    /// Time of each state (s): running nodes advance by their phase's `h`,
    /// impacts are instantaneous.
    pub fn times(&self) -> Vec<f64> {
        let mut t = vec![0.0; self.nodes.len() + 1];
        for (k, n) in self.nodes.iter().enumerate() {
            t[k + 1] = t[k]
                + match *n {
                    NodeKind::Running { phase } => self.phases[phase].h,
                    NodeKind::Impact { .. } => 0.0,
                };
        }
        t
    }

    /// The robot of contact mode of phase `i` (its contacts active).
    pub fn phase_robot(&mut self, i: usize) -> &mut ContactSubset<R> {
        let m = self.phases[i].mode;
        &mut self.modes[m]
    }

    /// The robot of the touchdown impact starting phase `i` (the phase's,
    /// or its landing feet's with [`crate::GaitBuilder::impulses_on_landing_feet`]).
    pub fn impact_robot(&mut self, i: usize) -> &mut ContactSubset<R> {
        let m = self.phases[i].impact_mode;
        &mut self.modes[m]
    }

    /// Number of impulse rows of the touchdown starting phase `i`.
    pub fn impact_rows(&self, i: usize) -> usize {
        self.mode_axes[self.phases[i].impact_mode]
            .iter()
            .map(|a| a.count())
            .sum()
    }

    /// Number of contact rows in phase `i`.
    pub fn phase_rows(&self, i: usize) -> usize {
        self.mode_axes[self.phases[i].mode]
            .iter()
            .map(|a| a.count())
            .sum()
    }
}
