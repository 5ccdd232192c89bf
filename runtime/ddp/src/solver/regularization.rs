//! The regularization schedule ([`RegSchedule`]): how `reg` moves after a
//! failed backward sweep or line search, and after an accepted step.

use super::{DdpSolver, REG_FLOOR};
use crate::solver::RegSchedule;
use rbdgen_runtime::ResidualDerivatives;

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
}
