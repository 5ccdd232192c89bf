//! The regularization schedule ([`RegSchedule`]): how `reg` moves after a
//! failed backward sweep or line search, and after an accepted step; and
//! the second-order gate ([`SecondOrderGate`]): which terms a sweep uses.

use super::{DdpSolver, REG_FLOOR};
use crate::qfunction::SecondOrder;
use crate::solver::{RegSchedule, SecondOrderGate};
use rbdgen_runtime::ResidualDerivatives;

/// How closely a Gauss–Newton step's actual cost change must match its
/// prediction (relative) before [`SecondOrderGate::AfterFullStep`] tries the
/// second-order terms: far from the optimum, where the model is poor, they
/// make `Q_uu` indefinite and the try costs a sweep.
const MODEL_AGREEMENT: f64 = 0.25;

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// After a failure (`Q_uu + reg I` not positive definite, or no step
    /// accepted).
    pub(super) fn raise_regularization(&mut self) {
        let o = &self.options;
        match o.schedule {
            RegSchedule::Fixed => self.reg = (self.reg * o.reg_increase).max(REG_FLOOR),
            RegSchedule::Tassa { factor } => {
                self.reg_rate = (self.reg_rate * factor).max(factor);
                self.reg = (self.reg * self.reg_rate).max(o.reg_min.max(REG_FLOOR));
            }
        }
    }

    /// After an accepted step.
    pub(super) fn lower_regularization(&mut self) {
        let o = &self.options;
        match o.schedule {
            RegSchedule::Fixed => self.reg = (self.reg / o.reg_decrease).max(o.reg_min),
            RegSchedule::Tassa { factor } => {
                self.reg_rate = (self.reg_rate / factor).min(1.0 / factor);
                self.reg = (self.reg * self.reg_rate).max(o.reg_min);
            }
        }
    }

    /// Back to the initial regularization (after the limit was hit).
    pub(super) fn reset_regularization(&mut self) {
        self.reg = self.options.reg_init;
        self.reg_rate = 1.0;
    }

    /// At an iteration's start: the mode of its first sweep.
    pub(super) fn open_gate(&mut self) {
        let o = &self.options;
        let open = match o.second_order_gate {
            SecondOrderGate::Always => true,
            SecondOrderGate::AfterFullStep => self.trusted && self.max_gap <= o.gap_tol,
        };
        self.sweep_mode = if open { o.mode } else { SecondOrder::None };
    }

    /// After an accepted step `alpha` that changed the cost by `actual`
    /// where `expected` was predicted: the gate may open next iteration if
    /// it was a full step and either used the second-order terms or its
    /// Gauss–Newton model predicted the change to [`MODEL_AGREEMENT`].
    pub(super) fn trust_step(&mut self, alpha: f64, expected: f64, actual: f64) {
        let second = self.sweep_mode != SecondOrder::None;
        let agrees = expected > 0.0 && (actual / expected - 1.0).abs() <= MODEL_AGREEMENT;
        self.trusted = alpha == 1.0 && (second || agrees);
    }

    /// After a failed sweep: true if it is to be redone without the
    /// second-order terms at the same regularization.
    pub(super) fn fall_back(&mut self) -> bool {
        let gated = self.options.second_order_gate == SecondOrderGate::AfterFullStep;
        let fall = gated && self.sweep_mode != SecondOrder::None;
        if fall {
            self.sweep_mode = SecondOrder::None;
        }
        fall
    }
}
