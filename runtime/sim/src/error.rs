//! [`PlantError`]: why a plant could not be built or could not take a step.

use rbdgen_runtime::{DynamicsError, SubsetError};
use std::fmt;

/// Why a plant could not be built, or why a step failed. A failed step
/// leaves the plant at the state before it.
#[derive(Clone, Debug, PartialEq)]
pub enum PlantError {
    /// An option out of its range (named, with why).
    Option {
        /// The option, as [`crate::PlantOptions`] spells it.
        option: &'static str,
        /// What is wrong and the fix.
        why: String,
    },
    /// A vector of the wrong length.
    Size {
        /// The vector (`"q0"`, `"u"`, …).
        what: &'static str,
        /// Its required length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// More contacts than the plant enumerates modes for.
    TooManyContacts {
        /// The robot's contacts.
        contacts: usize,
        /// [`crate::MAX_CONTACTS`].
        max: usize,
    },
    /// A contact that does not constrain world z, so it cannot touch the ground.
    NoVerticalAxis {
        /// The contact.
        contact: String,
    },
    /// A contact mode the robot refused (cannot happen for a robot's own contacts).
    Subset(SubsetError),
    /// A frame name the robot does not have.
    UnknownFrame {
        /// The name asked for.
        name: String,
    },
    /// A non-finite number: an input or the state after a step.
    NonFinite {
        /// The quantity, e.g. `v[root_z]` or `u[front_knee]`.
        quantity: String,
        /// Simulation time (s) at the start of the step.
        time: f64,
    },
    /// The KKT system could not be solved (singular `H`, dependent contacts).
    Dynamics {
        /// `"forward dynamics"`, `"touchdown impact"` or `"push projection"`.
        during: &'static str,
        /// Simulation time (s) at the start of the step.
        time: f64,
        /// The runtime's error.
        source: DynamicsError,
    },
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlantError::Option { option, why } => write!(f, "plant option `{option}`: {why}"),
            PlantError::Size {
                what,
                expected,
                got,
            } => write!(f, "{what} has {got} entries; the plant needs {expected}"),
            PlantError::TooManyContacts { contacts, max } => write!(
                f,
                "the robot has {contacts} contacts; the plant enumerates every contact mode and takes at most {max}: give the plant's robot fewer contacts"
            ),
            PlantError::NoVerticalAxis { contact } => write!(
                f,
                "contact '{contact}' does not constrain world z, so it can never touch the ground: give it axes with z (\"xyz\", \"xz\")"
            ),
            PlantError::Subset(e) => write!(f, "{e}"),
            PlantError::UnknownFrame { name } => {
                write!(f, "the robot has no task-space frame '{name}'")
            }
            PlantError::NonFinite { quantity, time } => {
                write!(f, "{quantity} is not finite at t = {time} s")
            }
            PlantError::Dynamics {
                during,
                time,
                source,
            } => write!(f, "{during} failed at t = {time} s: {source}"),
        }
    }
}

impl std::error::Error for PlantError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlantError::Subset(e) => Some(e),
            PlantError::Dynamics { source, .. } => Some(source),
            _ => None,
        }
    }
}
