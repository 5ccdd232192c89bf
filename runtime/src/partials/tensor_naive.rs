//! The first tensor baseline, kept only as a test oracle of
//! [`ContactPartials::forward_hess_tensor`]: every one of the `(3n)²`
//! entries of `∂²ν/∂z∂y` (both triangles, the zero `vτ`/`ττ` blocks
//! included), each through its own KKT solve.

use super::{ContactPartials, GammaError, gamma_check, mul_m};
use crate::derivatives::ResidualDerivatives;
use nalgebra::DMatrix;

impl ContactPartials {
    /// The tensor route without its structure: the rank-3 tensor
    /// `∂²ν/∂z∂y` formed in full (each residual component's Hessian from the
    /// generated mRNEAc Hessian at unit multipliers, then `K⁻¹` applied entry
    /// by entry, `(3n)²` solves), then contracted with γ; Baumgarte gains
    /// enter each contact row's slice as in
    /// [`ContactPartials::forward_hess_tensor`]. A test oracle only;
    /// allocates on first use.
    #[doc(hidden)]
    pub fn forward_hess_tensor_naive<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_qdd: &[f64],
        gamma_lambda: &[f64],
    ) -> Result<(), GammaError> {
        gamma_check("qdd", gamma_qdd.len(), self.nv, "one per coordinate")?;
        gamma_check("lambda", gamma_lambda.len(), self.nc, "one per contact row")?;
        let (n, r) = (self.nv, self.nc);
        let nz = 3 * n; // z = (q, v, τ)
        let k = n + r;
        if self.tensor.naive.len() != k {
            self.tensor.naive = (0..k).map(|_| DMatrix::zeros(nz, nz)).collect();
        }
        // P[c] = R_zz[c] + R_zν[c] ν_z + (R_zν[c] ν_z)ᵀ for every residual component c
        for c in 0..k {
            self.xi_q.fill(0.0);
            self.pi.fill(0.0);
            if c < n {
                self.xi_q[c] = 1.0;
            } else {
                // r's second block is -a_c: π = -e
                self.pi[c - n] = -1.0;
            }
            self.mrneac_hess_at_multipliers(robot);
            if c >= n {
                // Baumgarte gains: the row's own q–q, q–v Hessian at π = -e
                self.baumgarte_hess_into_a_nn(robot);
            }
            let [hqq, hqv, hvv, hqa, t2] = &mut self.a_nn;
            let p = &mut self.tensor.naive[c];
            p.fill(0.0);
            let m = (&*hqa, &self.a_nr);
            for (zb, (dq, dl)) in [
                (&self.dqdd_dq, &self.dlambda_dq),
                (&self.dqdd_dv, &self.dlambda_dv),
                (&self.dqdd_dtau, &self.dlambda_dtau),
            ]
            .into_iter()
            .enumerate()
            {
                mul_m(m, (dq, dl), t2, 1.0);
                for j in 0..n {
                    for i in 0..n {
                        p[(i, zb * n + j)] += t2[(i, j)];
                        p[(zb * n + j, i)] += t2[(i, j)];
                    }
                }
            }
            for j in 0..n {
                for i in 0..n {
                    p[(i, j)] += hqq[(i, j)];
                    p[(i, n + j)] += hqv[(i, j)];
                    p[(n + j, i)] += hqv[(i, j)];
                    p[(n + i, n + j)] += hvv[(i, j)];
                }
            }
        }
        // ν_zz[m] = -Σ_c K⁻¹[m, c] P[c], entry by entry; then Σ_m γ_m ν_zz[m]
        let mut acc = std::mem::take(&mut self.tensor.naive_acc);
        if acc.nrows() != nz {
            acc = DMatrix::zeros(nz, nz);
        }
        for j in 0..nz {
            for i in 0..nz {
                for c in 0..n {
                    self.b[c] = self.tensor.naive[c][(i, j)];
                }
                for c in 0..r {
                    self.c[c] = self.tensor.naive[n + c][(i, j)];
                }
                self.dynamics
                    .solve_kkt_in_place(self.b.as_mut_slice(), self.c.as_mut_slice());
                let s: f64 = gamma_qdd
                    .iter()
                    .zip(self.b.iter())
                    .map(|(g, x)| g * x)
                    .sum::<f64>()
                    + gamma_lambda
                        .iter()
                        .zip(self.c.iter())
                        .map(|(g, x)| g * x)
                        .sum::<f64>();
                acc[(i, j)] = -s;
            }
        }
        for j in 0..n {
            for i in 0..n {
                self.hess_qq[(i, j)] = acc[(i, j)];
                self.hess_qv[(i, j)] = acc[(i, n + j)];
                self.hess_vv[(i, j)] = acc[(n + i, n + j)];
                self.hess_qtau[(i, j)] = acc[(i, 2 * n + j)];
            }
        }
        self.tensor.naive_acc = acc;
        Ok(())
    }
}
