//! Does the quadratic model of my problem match its rollouts to second
//! order? The check behind the optimizer's own tests, for anyone who writes
//! a [`Residual`](crate::Residual), an [`Activation`](crate::Activation) or
//! a [`Cost`](crate::Cost): with exact first and second derivatives, a
//! backward sweep's expected change `α dv1 + α² dv2`
//! ([`DdpSolver::expected_reduction`]) equals the rollouts' change
//! `J(α) - J(0)` to second order in `α` in full second-order mode
//! ([`SecondOrder::Mrneac`](crate::SecondOrder) or `Tensor`); a wrong
//! gradient shows in the slope, a wrong Hessian in the curvature. The
//! regularized policy is modelled exactly with
//! [`DdpOptions::regularize_state`](crate::DdpOptions) off; with it on (the
//! default) the value function is damped too, which shows in the curvature
//! once the regularization is large (`runtime/ddp/tests/check.rs` checks
//! with it off).
//!
//! ```
//! # fn demo<R: rbdgen_runtime::ResidualDerivatives>(solver: &mut rbdgen_ddp::DdpSolver<R>) {
//! let check = rbdgen_ddp::check::second_order(solver).expect("a sweep and its rollouts");
//! assert!(check.is_exact(1e-4, 1e-2), "{check:?}");
//! # }
//! ```
//!
//! Everything here measures and returns; nothing asserts or prints. The
//! solver's trajectory is left as it was (only trial rollouts run), its
//! regularization and gains as the last sweep set them.

use crate::DdpSolver;
use rbdgen_runtime::ResidualDerivatives;

/// Why a check could not measure.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CheckError {
    /// `Q_uu + reg I` stayed indefinite up to the largest regularization tried.
    #[error("no regularization up to {largest:e} makes every Q_uu positive definite")]
    Indefinite {
        /// The largest regularization tried.
        largest: f64,
    },
    /// The rollout with step `alpha` failed (non-finite or unsolvable dynamics).
    #[error("the rollout with step {alpha:e} failed")]
    Rollout {
        /// The step.
        alpha: f64,
    },
}

/// The regularizations [`min_regularization`] tries stop below this.
pub const MAX_REGULARIZATION: f64 = 1e6;

/// The smallest regularization `start · 4^k` (below [`MAX_REGULARIZATION`])
/// at which every `Q_uu + reg I` of the backward sweep is positive definite;
/// left set on the solver, its gains from that sweep.
pub fn min_regularization<R: ResidualDerivatives>(
    s: &mut DdpSolver<R>,
    start: f64,
) -> Result<f64, CheckError> {
    let mut reg = start;
    loop {
        s.set_regularization(reg);
        if s.expected_reduction().is_some() {
            return Ok(reg);
        }
        reg *= 4.0;
        if reg >= MAX_REGULARIZATION {
            return Err(CheckError::Indefinite { largest: reg });
        }
    }
}

/// The rollouts' slope and second-order coefficient along the current
/// gains, from `J(α) - J0 = α dv1' + α² c2 + α³ c3 + …` at `α` and `α/2`,
/// Richardson extrapolated (errors O(α²)); `dv1` is the predicted slope the
/// second coefficient is measured against.
pub fn rollout_model<R: ResidualDerivatives>(
    s: &mut DdpSolver<R>,
    j0: f64,
    dv1: f64,
    alpha: f64,
) -> Result<(f64, f64), CheckError> {
    let mut quotient = |a: f64| {
        let j = s.trial_cost(a).ok_or(CheckError::Rollout { alpha: a })?;
        Ok::<_, CheckError>((j - j0) / a)
    };
    let (d1, d2) = (quotient(alpha)?, quotient(alpha / 2.0)?);
    let slope = 2.0 * d2 - d1;
    let curvature = 2.0 * (d2 - dv1) / (alpha / 2.0) - (d1 - dv1) / alpha;
    Ok((slope, curvature))
}

/// One sweep's model against its rollouts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelCheck {
    /// The sweep's regularization.
    pub regularization: f64,
    /// The predicted first coefficient `dv1`.
    pub dv1: f64,
    /// The predicted second coefficient `dv2`.
    pub dv2: f64,
    /// The rollouts' first coefficient.
    pub slope: f64,
    /// The rollouts' second coefficient.
    pub curvature: f64,
}

impl ModelCheck {
    /// `|slope - dv1| / |dv1|`.
    pub fn slope_error(&self) -> f64 {
        (self.slope - self.dv1).abs() / self.dv1.abs()
    }

    /// `|curvature - dv2| / |dv2|`.
    pub fn curvature_error(&self) -> f64 {
        (self.curvature - self.dv2).abs() / self.dv2.abs()
    }
}

/// [`second_order`]'s result: the model at two regularizations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderCheck {
    /// At the smallest regularization that makes every `Q_uu` positive
    /// definite, then at a large one (a very different policy).
    pub checks: [ModelCheck; 2],
}

impl SecondOrderCheck {
    /// The larger relative error of the first coefficient.
    pub fn slope_error(&self) -> f64 {
        self.checks
            .iter()
            .map(ModelCheck::slope_error)
            .fold(0.0, f64::max)
    }

    /// The larger relative error of the second coefficient.
    pub fn curvature_error(&self) -> f64 {
        self.checks
            .iter()
            .map(ModelCheck::curvature_error)
            .fold(0.0, f64::max)
    }

    /// Whether both coefficients match within the relative tolerances
    /// (`1e-4` and `1e-2` are what exact derivatives reach on the shipped
    /// gaits; the curvature's error is O(α²) by construction).
    pub fn is_exact(&self, slope_tol: f64, curvature_tol: f64) -> bool {
        self.slope_error() <= slope_tol && self.curvature_error() <= curvature_tol
    }

    /// Whether the first coefficient is negative at both regularizations
    /// (a descent direction; not so across gaps, whose closing may raise
    /// the cost).
    pub fn is_descent(&self) -> bool {
        self.checks.iter().all(|c| c.dv1 < 0.0)
    }
}

/// The steps' size [`second_order`] measures the rollouts with.
pub const ALPHA: f64 = 4e-3;

/// The sweep's expected change against rollouts (steps [`ALPHA`] and
/// `ALPHA / 2`) at the smallest regularization `1e-9 · 4^k` that makes
/// every `Q_uu` positive definite and at `30 · max(reg, 1e-2)`, from the
/// current trajectory (call after `update_multipliers` in a constrained
/// problem, so the cost is the merit the rollouts measure). The large
/// regularization stays set on the solver.
pub fn second_order<R: ResidualDerivatives>(
    s: &mut DdpSolver<R>,
) -> Result<SecondOrderCheck, CheckError> {
    let j0 = s.cost();
    let reg = min_regularization(s, 1e-9)?;
    let mut at = |reg: f64| {
        s.set_regularization(reg);
        let (dv1, dv2) = s
            .expected_reduction()
            .ok_or(CheckError::Indefinite { largest: reg })?;
        let (slope, curvature) = rollout_model(s, j0, dv1, ALPHA)?;
        Ok::<_, CheckError>(ModelCheck {
            regularization: reg,
            dv1,
            dv2,
            slope,
            curvature,
        })
    };
    let small = at(reg)?;
    let large = at(30.0 * reg.max(1e-2))?;
    Ok(SecondOrderCheck {
        checks: [small, large],
    })
}

/// The model's error `|J(α) - J0 - α dv1 - α² dv2|` at `α = alpha / 2^i`,
/// `i = 0..n`, with the gains of the last sweep (`(dv1, dv2)` its
/// coefficients): third order when the model is exact to second order
/// (each halving divides it by about 8).
pub fn model_errors<R: ResidualDerivatives>(
    s: &mut DdpSolver<R>,
    (dv1, dv2): (f64, f64),
    alpha: f64,
    n: usize,
) -> Result<Vec<f64>, CheckError> {
    let j0 = s.cost();
    (0..n)
        .map(|i| {
            let a = alpha / f64::powi(2.0, i as i32);
            let j = s.trial_cost(a).ok_or(CheckError::Rollout { alpha: a })?;
            Ok((j - j0 - a * dv1 - a * a * dv2).abs())
        })
        .collect()
}
