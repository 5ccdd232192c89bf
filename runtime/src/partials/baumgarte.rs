//! The Baumgarte terms of [`ContactPartials`]: with gains the contact
//! residual's second block is `-(a_c + K_d Jc v + K_p (p - p*))`, so
//!
//! * first order: `∂a_c/∂q` gains `K_d ∂(Jc v)/∂q + K_p Jc`, `∂a_c/∂v`
//!   gains `K_d Jc` (from [`TaskSpace::task_kinematics`]: the contact points
//!   are the first frames);
//! * second order: `ξᵀ r` gains `πᵀ (K_d Jc v + K_p p)` (`π = -ξ_λ`), whose
//!   q–q and q–v Hessian blocks are [`TaskSpace::task_hess`] at
//!   `w_v = K_d π`, `w_p = K_p π` (contact rows mapped to frame rows); the
//!   mixed blocks with `(q̈, λ)` are unchanged (the term does not meet them).

use super::ContactPartials;
use crate::contact::{Baumgarte, BaumgarteError};
use crate::derivatives::ResidualDerivatives;
use crate::task::{TaskKinematics, TaskWeights};
use nalgebra::DMatrix;

/// Task-space buffers for the Baumgarte partials (sized for the robot's
/// frames by [`ContactPartials::set_baumgarte`]).
#[derive(Clone, Debug)]
pub(super) struct BaumgarteTask {
    /// Frame row (`3 f + axis`) of each contact row.
    frame_row: Vec<usize>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    com: [f64; 3],
    pos_dq: DMatrix<f64>,
    vel_dq: DMatrix<f64>,
    com_dq: DMatrix<f64>,
    wp: Vec<f64>,
    wv: Vec<f64>,
    qq: DMatrix<f64>,
    qv: DMatrix<f64>,
}

impl ContactPartials {
    /// Sets Baumgarte gains, one per active contact of `robot` (see
    /// [`crate::ContactDynamics::set_baumgarte`]), for the dynamics and their
    /// partials. Each active contact must be one of the robot's frames
    /// (the compiled contacts are). Allocates (once, outside any loop).
    pub fn set_baumgarte<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &R,
        gains: &[Baumgarte],
    ) -> Result<(), BaumgarteError> {
        self.dynamics.set_baumgarte(robot, gains)?;
        if !self.dynamics.has_baumgarte() {
            self.baumgarte = None;
            return Ok(());
        }
        let frames = robot.frames();
        let mut frame_row = Vec::with_capacity(self.nc);
        for c in robot.contacts() {
            let f = frames
                .iter()
                .position(|f| {
                    f.link == c.link
                        && f.point
                            .iter()
                            .zip(c.point)
                            .all(|(a, b)| (a - b).abs() <= 1e-12)
                })
                .ok_or_else(|| BaumgarteError::NoFrame {
                    contact: c.name.clone(),
                })?;
            frame_row.extend(c.axes.indices().map(|ax| 3 * f + ax));
        }
        let (n, t) = (self.nv, 3 * frames.len());
        self.baumgarte = Some(Box::new(BaumgarteTask {
            frame_row,
            pos: vec![0.0; t],
            vel: vec![0.0; t],
            com: [0.0; 3],
            pos_dq: DMatrix::zeros(t, n),
            vel_dq: DMatrix::zeros(t, n),
            com_dq: DMatrix::zeros(3, n),
            wp: vec![0.0; t],
            wv: vec![0.0; t],
            qq: DMatrix::zeros(n, n),
            qv: DMatrix::zeros(n, n),
        }));
        Ok(())
    }

    /// Adds the gains' first-order terms to the right-hand sides of
    /// `forward_solved`: `ct[(j, k)] += ∂B_k/∂q_j`, `ct[(n + j, k)] +=
    /// ∂B_k/∂v_j` with `B = K_d Jc v + K_p (p - p*)`.
    pub(super) fn baumgarte_first_order<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        v: &[f64],
    ) {
        let (Some(b), Some(g)) = (self.baumgarte.as_deref_mut(), &self.dynamics.gains) else {
            return;
        };
        robot.task_kinematics(
            q,
            v,
            TaskKinematics {
                pos: &mut b.pos,
                vel: &mut b.vel,
                com: &mut b.com,
                pos_dq: b.pos_dq.as_view_mut(),
                vel_dq: b.vel_dq.as_view_mut(),
                com_dq: b.com_dq.as_view_mut(),
            },
        );
        let n = self.nv;
        for (k, &fr) in b.frame_row.iter().enumerate() {
            let (kp, kd) = (g.kp[k], g.kd[k]);
            for j in 0..n {
                let jac = b.pos_dq[(fr, j)];
                self.ct[(j, k)] += kd * b.vel_dq[(fr, j)] + kp * jac;
                self.ct[(n + j, k)] += kd * jac;
            }
        }
    }

    /// Adds the Hessian blocks of `πᵀ B` (`π` = `self.pi`) at the last
    /// forward state to `hqq` and `hqv` (no-op without gains). The tensor
    /// baseline needs the same per contact row (`π = -e_k`).
    pub(crate) fn baumgarte_hess<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        hqq: &mut DMatrix<f64>,
        hqv: &mut DMatrix<f64>,
    ) {
        let (Some(b), Some(g)) = (self.baumgarte.as_deref_mut(), &self.dynamics.gains) else {
            return;
        };
        b.wp.fill(0.0);
        b.wv.fill(0.0);
        for (k, &fr) in b.frame_row.iter().enumerate() {
            b.wp[fr] += g.kp[k] * self.pi[k];
            b.wv[fr] += g.kd[k] * self.pi[k];
        }
        let zero = [0.0; 3];
        robot.task_hess(
            self.q.as_slice(),
            self.v.as_slice(),
            TaskWeights {
                pos: &b.wp,
                vel: &b.wv,
                com: &zero,
            },
            b.qq.as_view_mut(),
            b.qv.as_view_mut(),
        );
        *hqq += &b.qq;
        *hqv += &b.qv;
    }

    /// [`ContactPartials::baumgarte_hess`] into the q–q and q–v blocks of
    /// mRNEAc's Hessian left in `a_nn` (no-op without gains): the tensor
    /// routes call it per contact row, at `π = -e_k`.
    pub(super) fn baumgarte_hess_into_a_nn<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
    ) {
        if self.baumgarte.is_none() {
            return;
        }
        let [hqq, hqv, ..] = &mut self.a_nn;
        let (mut qq, mut qv) = (std::mem::take(hqq), std::mem::take(hqv));
        self.baumgarte_hess(robot, &mut qq, &mut qv);
        self.a_nn[0] = qq;
        self.a_nn[1] = qv;
    }
}
