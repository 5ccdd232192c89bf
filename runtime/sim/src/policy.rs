//! [`LinearPolicy`]: what a controller hands the plant between its ticks,
//! `u = u₀ + K (x − x₀)`, evaluated at every fine step on the measured state.

use crate::record::Status;
use crate::{Plant, PlantError};
use nalgebra::DMatrix;
use rbdgen_runtime::Robot;

/// The affine policy `u = u₀ + K (x − x₀)` on `x = [q; v]` (the plain
/// coordinate difference, Euler angles included), as DDP's first node
/// gives it: `u₀` (nu), `x₀` (2 nv), `K` (nu × 2 nv).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearPolicy {
    /// Feed-forward control.
    pub u0: Vec<f64>,
    /// The state the gain is about.
    pub x0: Vec<f64>,
    /// Feedback gain, `nu × 2 nv`.
    pub gain: DMatrix<f64>,
}

impl LinearPolicy {
    /// Zero control, zero gain.
    pub fn zeros(nu: usize, nv: usize) -> Self {
        LinearPolicy {
            u0: vec![0.0; nu],
            x0: vec![0.0; 2 * nv],
            gain: DMatrix::zeros(nu, 2 * nv),
        }
    }

    /// Joint PD about `q_ref`: `u_k = kp (q_ref − q)_i − kd v_i` on each
    /// actuated coordinate `i = actuated[k]` (`u₀ = 0`, `x₀ = [q_ref; 0]`).
    pub fn pd<R: Robot + ?Sized>(robot: &R, q_ref: &[f64], kp: f64, kd: f64) -> Self {
        let (nu, nv) = (robot.actuated().len(), robot.nv());
        let mut p = LinearPolicy::zeros(nu, nv);
        p.x0[..nv].copy_from_slice(q_ref);
        for (k, &i) in robot.actuated().iter().enumerate() {
            p.gain[(k, i)] = -kp;
            p.gain[(k, nv + i)] = -kd;
        }
        p
    }

    /// `u = u₀ + K (x − x₀)` into `u`. Allocation-free.
    pub fn control(&self, x: &[f64], u: &mut [f64]) {
        u.copy_from_slice(&self.u0);
        for (j, (xj, x0j)) in x.iter().zip(&self.x0).enumerate() {
            let d = xj - x0j;
            if d != 0.0 {
                for (k, uk) in u.iter_mut().enumerate() {
                    *uk += self.gain[(k, j)] * d;
                }
            }
        }
    }
}

impl<R: Robot> Plant<R> {
    /// One fine step under `policy`, evaluated on [`Plant::measure`] (noisy
    /// when noise is set). Allocation-free.
    pub fn step_policy(&mut self, policy: &LinearPolicy) -> Result<Status, PlantError> {
        let (nu, nx) = (self.u.len(), self.x_meas.len());
        for (what, got, expected) in [
            ("policy.u0", policy.u0.len(), nu),
            ("policy.x0", policy.x0.len(), nx),
            ("policy.gain rows", policy.gain.nrows(), nu),
            ("policy.gain columns", policy.gain.ncols(), nx),
        ] {
            if got != expected {
                return Err(PlantError::Size {
                    what,
                    expected,
                    got,
                });
            }
        }
        self.measure();
        let mut u = std::mem::take(&mut self.u_policy);
        policy.control(&self.x_meas, &mut u);
        let result = self.step(&u);
        self.u_policy = u;
        result
    }

    /// Fine steps under `policy` for `duration` seconds (rounded to whole
    /// steps), or until the robot falls: a controller's tick.
    pub fn advance(&mut self, policy: &LinearPolicy, duration: f64) -> Result<Status, PlantError> {
        let n = (duration / self.dt).round().max(0.0) as u64;
        let mut status = self.status;
        for _ in 0..n {
            status = self.step_policy(policy)?;
            if let Status::Fallen { .. } = status {
                break;
            }
        }
        Ok(status)
    }
}
