//! [`CostError`]: why a cost term does not fit where it is charged.

use super::Where;

/// Why a cost term does not fit its phase.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CostError {
    /// A vector of the wrong length.
    #[error("{term}: `{field}` has {got} entries, the phase needs {want}: give one per {per}")]
    WrongLength {
        /// The term.
        term: &'static str,
        /// The field.
        field: &'static str,
        /// Its length.
        got: usize,
        /// The length the phase needs.
        want: usize,
        /// What one entry is for.
        per: &'static str,
    },
    /// A non-finite reference or weight, or a negative weight.
    #[error(
        "{term}: `{field}` entry {index} is {value}: references must be finite and weights finite and non-negative"
    )]
    BadEntry {
        /// The term.
        term: &'static str,
        /// The field.
        field: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A torque limit interval that is empty.
    #[error(
        "torque limits: control {control} has lower {lower} ≥ upper {upper}: swap them or widen the interval"
    )]
    InvertedLimits {
        /// The control.
        control: usize,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// Bounds of a [`QuadraticBarrier`] entry that admit no residual: NaN,
    /// `lower > upper`, `lower = +∞` or `upper = −∞`.
    #[error(
        "{term}: entry {index} has bounds [{lower}, {upper}]: give lower ≤ upper, no NaN, lower < +inf and upper > -inf (±inf means no bound)"
    )]
    BadBounds {
        /// The term.
        term: &'static str,
        /// The entry.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// A barrier with a bad weight or threshold.
    #[error(
        "{term}: barrier weight and delta must be finite and positive (got {weight} and {delta})"
    )]
    BadBarrier {
        /// The term.
        term: &'static str,
        /// The weight.
        weight: f64,
        /// The threshold.
        delta: f64,
    },
    /// A friction cone built for other contacts than the phase's.
    #[error(
        "friction cone: built for contacts with axes {built}, the phase's mode has {mode}: build it from the phase's contacts"
    )]
    ContactMismatch {
        /// The axes it was built for.
        built: String,
        /// The mode's axes.
        mode: String,
    },
    /// A non-positive friction coefficient.
    #[error("friction cone: the friction coefficient must be finite and positive (got {mu})")]
    BadFriction {
        /// The coefficient.
        mu: f64,
    },
    /// A task-space term naming a frame the robot does not have.
    #[error(
        "{term}: frame {frame} does not exist, the robot has {frames} frames (its contacts, then the sidecar's frames): look it up with TaskSpace::frame_index"
    )]
    UnknownFrame {
        /// The term.
        term: &'static str,
        /// The frame index.
        frame: usize,
        /// How many frames the robot has.
        frames: usize,
    },
    /// An activation of the wrong size for its residual.
    #[error("{term}: the activation has {got} entries, the residual {want}")]
    ActivationSize {
        /// The term.
        term: &'static str,
        /// The activation's entries.
        got: usize,
        /// The residual's entries.
        want: usize,
    },
    /// A term that reads controls or contact forces charged where the node
    /// has none (the touchdown node or the end state: state only).
    #[error(
        "{term}: charged at {at}, which sees the state only, but the term reads the {reads}: charge it at the running nodes (Phase::cost) or use a state term (e.g. Selector::State)"
    )]
    NotTerminal {
        /// The term.
        term: &'static str,
        /// What it reads that the node does not have.
        reads: &'static str,
        /// Where it was charged.
        at: &'static str,
    },
}

/// `Ok` if `got == want`, else [`CostError::WrongLength`].
pub(crate) fn check_len(
    term: &'static str,
    field: &'static str,
    got: usize,
    want: usize,
    per: &'static str,
) -> Result<(), CostError> {
    if got == want {
        Ok(())
    } else {
        Err(CostError::WrongLength {
            term,
            field,
            got,
            want,
            per,
        })
    }
}

/// `Ok` if every entry is finite (`weights`: also non-negative), else
/// [`CostError::BadEntry`] at the first that is not.
pub(crate) fn check_entries(
    term: &'static str,
    field: &'static str,
    v: &[f64],
    weights: bool,
) -> Result<(), CostError> {
    let bad = |x: &f64| !x.is_finite() || (weights && *x < 0.0);
    match v.iter().position(bad) {
        None => Ok(()),
        Some(index) => Err(CostError::BadEntry {
            term,
            field,
            index,
            value: v[index],
        }),
    }
}

/// [`CostError::NotTerminal`] for a term reading `reads` charged `at`.
pub(crate) fn not_terminal(term: &'static str, reads: &'static str, at: Where) -> CostError {
    CostError::NotTerminal {
        term,
        reads,
        at: at.describe(),
    }
}
