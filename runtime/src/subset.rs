//! [`ContactSubset`]: a robot restricted to some of its contact rows.
//!
//! A generated robot is compiled for its sidecar's contacts; a contact mode
//! (a stance phase, a `rbdgen eval` input) activates only some of them. The
//! wrapper selects rows of the Jacobian and drift and scatters `lambda`/`pi`
//! into the full row space with zeros elsewhere, which is exact: an inactive
//! row with zero force and zero multiplier contributes nothing to mRNEAc.

use crate::derivatives::{
    ContactIdJacobians, ImpactArgs, ImpactHess, ImpactJacobians, MrneacArgs, MrneacDerivatives,
    MrneacGrad, MrneacHess, ResidualDerivatives, RneaDerivatives,
};
use crate::robot::{Contact, Robot};
use crate::task::{Frame, TaskKinematics, TaskSpace, TaskWeights};
use nalgebra::{DMatrix, DMatrixViewMut};

/// A requested contact that is not among the robot's compiled contacts.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "contact on link '{link}' at point {point:?} with axes '{axes}' is not among this robot's compiled contacts ({known}); a generated robot can only activate (axes of) its sidecar's contacts: add it to the sidecar and rebuild, or evaluate with the generic backend"
)]
pub struct SubsetError {
    /// The requested link.
    pub link: String,
    /// The requested point.
    pub point: [f64; 3],
    /// The requested axes.
    pub axes: String,
    /// The compiled contacts, described.
    pub known: String,
}

/// `inner` with only some contact rows active. Allocation-free after
/// [`ContactSubset::new`].
#[derive(Clone, Debug)]
pub struct ContactSubset<R> {
    inner: R,
    active: Vec<Contact>,
    /// Full row index of each active row.
    rows: Vec<usize>,
    full_rows: usize,
    lambda: Vec<f64>,
    pi: Vec<f64>,
    grad_lambda: Vec<f64>,
    jac: DMatrix<f64>,
    drift: Vec<f64>,
    qlambda: DMatrix<f64>,
    acc_v: DMatrix<f64>,
}

impl<R: Robot> ContactSubset<R> {
    /// Activates `contacts`: each must match a compiled contact's link and
    /// point (to 1e-12), with axes a subset of the compiled ones. Rows follow
    /// the order of `contacts`.
    pub fn new(inner: R, contacts: &[Contact]) -> Result<Self, SubsetError> {
        let compiled = inner.contacts();
        let mut offsets = Vec::with_capacity(compiled.len());
        let mut acc = 0;
        for c in compiled {
            offsets.push(acc);
            acc += c.axes.count();
        }
        let mut rows = Vec::new();
        for want in contacts {
            let found = compiled.iter().enumerate().find(|(_, c)| {
                c.link == want.link
                    && c.point
                        .iter()
                        .zip(want.point)
                        .all(|(a, b)| (a - b).abs() <= 1e-12)
                    && want.axes.indices().all(|ax| c.axes.contains(ax))
            });
            let Some((k, c)) = found else {
                return Err(SubsetError {
                    link: want.link.clone(),
                    point: want.point,
                    axes: want.axes.as_str().to_string(),
                    known: compiled
                        .iter()
                        .map(|c| format!("'{}' on '{}' {:?} {}", c.name, c.link, c.point, c.axes))
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            };
            for ax in want.axes.indices() {
                let within = c.axes.indices().position(|a| a == ax).expect("checked");
                rows.push(offsets[k] + within);
            }
        }
        let n = inner.nv();
        Ok(ContactSubset {
            active: contacts.to_vec(),
            rows,
            full_rows: acc,
            lambda: vec![0.0; acc],
            pi: vec![0.0; acc],
            grad_lambda: vec![0.0; acc],
            jac: DMatrix::zeros(acc, n),
            drift: vec![0.0; acc],
            qlambda: DMatrix::zeros(n, acc),
            acc_v: DMatrix::zeros(acc, n),
            inner,
        })
    }

    /// The wrapped robot.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The wrapped robot, mutably.
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.inner
    }

    fn scatter(&mut self, lambda: &[f64], pi: &[f64]) {
        assert_eq!(lambda.len(), self.rows.len(), "lambda has the wrong length");
        assert_eq!(pi.len(), self.rows.len(), "pi has the wrong length");
        self.lambda.iter_mut().for_each(|x| *x = 0.0);
        self.pi.iter_mut().for_each(|x| *x = 0.0);
        for (k, &r) in self.rows.iter().enumerate() {
            self.lambda[r] = lambda[k];
            self.pi[r] = pi[k];
        }
    }
}

impl<R: Robot> Robot for ContactSubset<R> {
    fn nv(&self) -> usize {
        self.inner.nv()
    }
    fn coordinate_name(&self, i: usize) -> &str {
        self.inner.coordinate_name(i)
    }
    fn contacts(&self) -> &[Contact] {
        &self.active
    }
    fn parent(&self, i: usize) -> Option<usize> {
        self.inner.parent(i)
    }
    fn actuated(&self) -> &[usize] {
        self.inner.actuated()
    }
    fn rnea(&mut self, q: &[f64], v: &[f64], a: &[f64], tau: &mut [f64]) {
        self.inner.rnea(q, v, a, tau)
    }
    fn bias(&mut self, q: &[f64], v: &[f64], c: &mut [f64]) {
        self.inner.bias(q, v, c)
    }
    fn mass_matrix(&mut self, q: &[f64], h: DMatrixViewMut<'_, f64>) {
        self.inner.mass_matrix(q, h)
    }
    fn contact_jacobian(&mut self, q: &[f64], mut jc: DMatrixViewMut<'_, f64>) {
        self.inner.contact_jacobian(q, self.jac.as_view_mut());
        assert_eq!(
            jc.shape(),
            (self.rows.len(), self.inner.nv()),
            "Jc has the wrong shape"
        );
        for (k, &r) in self.rows.iter().enumerate() {
            jc.row_mut(k).copy_from(&self.jac.row(r));
        }
    }
    fn contact_drift(&mut self, q: &[f64], v: &[f64], drift: &mut [f64]) {
        self.inner.contact_drift(q, v, &mut self.drift);
        for (k, &r) in self.rows.iter().enumerate() {
            drift[k] = self.drift[r];
        }
    }
    fn contact_positions(&mut self, q: &[f64], p: &mut [f64]) {
        // `drift` is scratch of the full row count
        self.inner.contact_positions(q, &mut self.drift);
        for (k, &r) in self.rows.iter().enumerate() {
            p[k] = self.drift[r];
        }
    }
    fn mrneac(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        mu: &[f64],
        pi: &[f64],
    ) -> f64 {
        self.scatter(lambda, pi);
        self.inner.mrneac(q, v, a, &self.lambda, mu, &self.pi)
    }
}

impl<R: RneaDerivatives> RneaDerivatives for ContactSubset<R> {
    fn rnea_derivatives(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        dq: DMatrixViewMut<'_, f64>,
        dv: DMatrixViewMut<'_, f64>,
    ) {
        self.inner.rnea_derivatives(q, v, a, dq, dv)
    }
}

impl<R: MrneacDerivatives> MrneacDerivatives for ContactSubset<R> {
    fn mrneac_grad(&mut self, args: MrneacArgs<'_>, grad: MrneacGrad<'_>) -> f64 {
        self.scatter(args.lambda, args.pi);
        let full = MrneacArgs {
            lambda: &self.lambda,
            pi: &self.pi,
            ..args
        };
        assert_eq!(
            grad.lambda.len(),
            self.rows.len(),
            "grad.lambda has the wrong length"
        );
        let s = self.inner.mrneac_grad(
            full,
            MrneacGrad {
                q: grad.q,
                v: grad.v,
                a: grad.a,
                lambda: &mut self.grad_lambda,
            },
        );
        for (k, &r) in self.rows.iter().enumerate() {
            grad.lambda[k] = self.grad_lambda[r];
        }
        s
    }

    fn mrneac_hess(&mut self, args: MrneacArgs<'_>, hess: MrneacHess<'_>) {
        self.scatter(args.lambda, args.pi);
        let full = MrneacArgs {
            lambda: &self.lambda,
            pi: &self.pi,
            ..args
        };
        let MrneacHess {
            qq,
            qv,
            vv,
            qa,
            mut qlambda,
        } = hess;
        assert_eq!(
            qlambda.ncols(),
            self.rows.len(),
            "qlambda has the wrong shape"
        );
        self.inner.mrneac_hess(
            full,
            MrneacHess {
                qq,
                qv,
                vv,
                qa,
                qlambda: self.qlambda.as_view_mut(),
            },
        );
        for (k, &r) in self.rows.iter().enumerate() {
            qlambda.column_mut(k).copy_from(&self.qlambda.column(r));
        }
    }
}

impl<R> ContactSubset<R> {
    /// Rows of the wrapped robot's full contact set.
    pub fn full_rows(&self) -> usize {
        self.full_rows
    }
}

impl<R> ContactSubset<R> {
    /// Scatters active-row values into the full row space (zeros elsewhere).
    fn scatter_into(rows: &[usize], src: &[f64], dst: &mut [f64]) {
        assert_eq!(src.len(), rows.len(), "per-row vector has the wrong length");
        dst.iter_mut().for_each(|x| *x = 0.0);
        for (k, &r) in rows.iter().enumerate() {
            dst[r] = src[k];
        }
    }
}

/// The inner robot's frames: they do not depend on the active subset.
impl<R: TaskSpace> TaskSpace for ContactSubset<R> {
    fn frames(&self) -> &[Frame] {
        self.inner.frames()
    }
    fn total_mass(&self) -> f64 {
        self.inner.total_mass()
    }
    fn position_limits(&self) -> &[(f64, f64)] {
        self.inner.position_limits()
    }
    fn velocity_limits(&self) -> &[f64] {
        self.inner.velocity_limits()
    }
    fn task_kinematics(&mut self, q: &[f64], v: &[f64], out: TaskKinematics<'_>) {
        self.inner.task_kinematics(q, v, out)
    }
    fn task_hess(
        &mut self,
        q: &[f64],
        v: &[f64],
        w: TaskWeights<'_>,
        qq: DMatrixViewMut<'_, f64>,
        qv: DMatrixViewMut<'_, f64>,
    ) {
        self.inner.task_hess(q, v, w, qq, qv)
    }
}

impl<R: ResidualDerivatives> ResidualDerivatives for ContactSubset<R> {
    fn contact_id_derivatives(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        out: ContactIdJacobians<'_>,
    ) {
        Self::scatter_into(&self.rows, lambda, &mut self.lambda);
        let ContactIdJacobians {
            dtau_dq,
            dtau_dv,
            mut dacc_dq,
            mut dacc_dv,
        } = out;
        let n = self.inner.nv();
        // full-row Jacobians of a_c into jac (q) and a second buffer (v)
        let mut acc_v = std::mem::take(&mut self.acc_v);
        self.inner.contact_id_derivatives(
            q,
            v,
            a,
            &self.lambda,
            ContactIdJacobians {
                dtau_dq,
                dtau_dv,
                dacc_dq: self.jac.as_view_mut(),
                dacc_dv: acc_v.as_view_mut(),
            },
        );
        for (k, &r) in self.rows.iter().enumerate() {
            for j in 0..n {
                dacc_dq[(k, j)] = self.jac[(r, j)];
                dacc_dv[(k, j)] = acc_v[(r, j)];
            }
        }
        self.acc_v = acc_v;
    }

    fn impact_derivatives(
        &mut self,
        q: &[f64],
        d: &[f64],
        u: &[f64],
        impulse: &[f64],
        out: ImpactJacobians<'_>,
    ) {
        Self::scatter_into(&self.rows, impulse, &mut self.lambda);
        let ImpactJacobians {
            dtau_dq,
            mut dvel_dq,
        } = out;
        self.inner.impact_derivatives(
            q,
            d,
            u,
            &self.lambda,
            ImpactJacobians {
                dtau_dq,
                dvel_dq: self.jac.as_view_mut(),
            },
        );
        for (k, &r) in self.rows.iter().enumerate() {
            dvel_dq.row_mut(k).copy_from(&self.jac.row(r));
        }
    }

    fn impact_hess(&mut self, args: ImpactArgs<'_>, hess: ImpactHess<'_>) {
        Self::scatter_into(&self.rows, args.impulse, &mut self.lambda);
        Self::scatter_into(&self.rows, args.pi, &mut self.pi);
        let ImpactHess {
            qq,
            qd,
            qu,
            mut qimpulse,
        } = hess;
        self.inner.impact_hess(
            ImpactArgs {
                impulse: &self.lambda,
                pi: &self.pi,
                ..args
            },
            ImpactHess {
                qq,
                qd,
                qu,
                qimpulse: self.qlambda.as_view_mut(),
            },
        );
        for (k, &r) in self.rows.iter().enumerate() {
            qimpulse.column_mut(k).copy_from(&self.qlambda.column(r));
        }
    }
}
