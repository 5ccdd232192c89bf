//! Why a shooting problem could not be built or started.

use crate::costs::CostError;
use rbdgen_runtime::{DynamicsError, SubsetError};

/// Why a problem could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ShootingProblemError {
    /// No phases.
    #[error("the gait has no phases: add at least one with GaitBuilder::phase")]
    NoPhases,
    /// A phase with no knots.
    #[error(
        "phase {index} ('{name}') has no knots: give it at least one running node (only a last phase that starts with a touchdown may have none)"
    )]
    NoKnots {
        /// Phase index.
        index: usize,
        /// Phase name.
        name: String,
    },
    /// A non-positive or non-finite step.
    #[error("phase {index} ('{name}') has time step h = {h}: it must be finite and positive")]
    BadStep {
        /// Phase index.
        index: usize,
        /// Phase name.
        name: String,
        /// The step.
        h: f64,
    },
    /// Baumgarte gains that are not finite.
    #[error(
        "phase {index} ('{name}') has Baumgarte gains kp = {kp}, kd = {kd}: both must be finite"
    )]
    BadBaumgarte {
        /// Phase index.
        index: usize,
        /// Phase name.
        name: String,
        /// The position gain.
        kp: f64,
        /// The velocity gain.
        kd: f64,
    },
    /// [`crate::Integrator::SymplecticSe3`] on a robot without a floating root.
    #[error(
        "phase {index} ('{name}') integrates on SE(3) (Integrator::SymplecticSe3), but the robot's root is not floating (its first six coordinates must be root_x, root_y, root_z, root_rz, root_ry, root_rx): use Integrator::SymplecticEuler, or a floating root in the sidecar"
    )]
    NotFloating {
        /// Phase index.
        index: usize,
        /// Phase name.
        name: String,
    },
    /// A contact name the robot does not have.
    #[error(
        "phase {index} ('{name}') activates contact '{contact}', which the robot does not have (its contacts: {known}); use one of those names or add the contact to the robot's sidecar"
    )]
    UnknownContact {
        /// Phase index.
        index: usize,
        /// Phase name.
        name: String,
        /// The unknown name.
        contact: String,
        /// The robot's contacts.
        known: String,
    },
    /// A contact listed twice in one phase.
    #[error("phase {index} ('{name}') lists contact '{contact}' twice")]
    DuplicateContact {
        /// Phase index.
        index: usize,
        /// Phase name.
        name: String,
        /// The contact.
        contact: String,
    },
    /// A ground clearance with a bad weight or margin.
    #[error(
        "ground clearance: weight {weight} and margin {margin} must be finite, the weight positive and the margin non-negative"
    )]
    BadClearance {
        /// The weight.
        weight: f64,
        /// The margin (m).
        margin: f64,
    },
    /// A cost term that does not fit its phase.
    #[error("phase {index} ('{name}'): {source}")]
    Cost {
        /// Phase index.
        index: usize,
        /// Phase name.
        name: String,
        /// What does not fit.
        source: CostError,
    },
    /// A vector of the wrong size.
    #[error("{what} has {got} entries, expected {expected}")]
    WrongSize {
        /// What.
        what: String,
        /// Expected entries.
        expected: usize,
        /// Given entries.
        got: usize,
    },
    /// A NaN or infinite entry.
    #[error(
        "{what} has a non-finite entry {value} at index {index}: initial guesses must be finite"
    )]
    NotFinite {
        /// What.
        what: String,
        /// Entry index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A ready-made problem (`rbdgen_gaits::problems`) given a robot it does
    /// not fit.
    #[error("{problem}: {what}")]
    WrongRobot {
        /// The problem.
        problem: &'static str,
        /// What does not fit, and what the problem needs.
        what: String,
    },
    /// The contact subset could not be formed.
    #[error(transparent)]
    Subset(#[from] SubsetError),
    /// The dynamics failed on the initial guess.
    #[error("node {node} (phase '{phase}') of the initial guess: {source}")]
    Dynamics {
        /// Node index.
        node: usize,
        /// Phase name.
        phase: String,
        /// The dynamics error (e.g. a singular contact set).
        source: DynamicsError,
    },
}
