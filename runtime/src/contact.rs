//! Contact-constrained forward dynamics and the touchdown impact map, from
//! the KKT system of the fixed conventions:
//!
//! ```text
//! [ H   -Jcᵀ ] [ qdd    ]   [ tau - C ]          [ H   -Jcᵀ ] [ v⁺ ]   [ H v⁻ ]
//! [ -Jc   0  ] [ lambda ] = [ drift   ]          [ -Jc   0  ] [ Λ  ] = [ 0    ]
//! ```
//!
//! Solved by factoring `H = L Lᵀ` once and a Schur complement for the
//! contact forces: `(Jc H⁻¹ Jcᵀ) lambda = -(drift + Jc H⁻¹ (tau - C))`.
//!
//! With Baumgarte gains ([`ContactDynamics::set_baumgarte`], Crocoddyl's
//! `ContactModel3D` gains) the constraint is `a_c + K_d v_c + K_p (p - p*) =
//! 0` instead of `a_c = 0`, i.e. `drift` becomes `Jċ v + K_d Jc v + K_p (p -
//! p*)` (rows in each contact's axes); the impact map is unchanged.

use crate::linalg::{
    NO_PARENT, cholesky_in_place, cholesky_solve_in_place, cholesky_solve_rows_in_place,
    ltl_in_place, ltl_solve_in_place, ltl_solve_rows_in_place,
};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};

/// Relative pivot tolerance below which `H` counts as singular.
const MASS_MATRIX_TOL: f64 = 1e-13;
/// Relative pivot tolerance below which the contact set counts as rank deficient.
const CONTACT_TOL: f64 = 1e-10;

/// Why the contact dynamics could not be solved.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// `H(q)` is not positive definite at this configuration.
    #[error(
        "the mass matrix is singular at this configuration (pivot {pivot:e} at coordinate '{coordinate}'), so forward dynamics, the impact map and DDP cannot invert it: if joint '{coordinate}' moves no mass (a model loaded with massless = \"allow\"), give its links mass, give it an armature in the sidecar, or make it fixed; if it is a floating root's, move it away from the Euler-angle singularity (root_ry = ±π/2)"
    )]
    SingularMassMatrix {
        /// The coordinate whose pivot failed.
        coordinate: String,
        /// The pivot value found.
        pivot: f64,
    },
    /// `Jc H⁻¹ Jcᵀ` is singular: the active contact rows are redundant or
    /// constrain nothing.
    #[error(
        "the contact set is redundant or rank deficient at this configuration (contact '{contact}', axis {axis}, depends on the rows before it): remove that contact row, or constrain fewer axes"
    )]
    RankDeficientContacts {
        /// The contact whose row is dependent.
        contact: String,
        /// Its world axis (`x`, `y` or `z`).
        axis: char,
    },
}

/// Baumgarte stabilization of one contact (Crocoddyl's `ContactModel3D`
/// gains `[K_p, K_d]` and reference): the contact's acceleration constraint
/// becomes `a_c + kd v_c + kp (p - reference) = 0` on its rows.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Baumgarte {
    /// Position gain `K_p` (1/s²).
    pub kp: f64,
    /// Velocity gain `K_d` (1/s).
    pub kd: f64,
    /// The reference position `p*` (world; only the contact's axes count).
    pub reference: [f64; 3],
}

/// Gains [`ContactDynamics::set_baumgarte`] cannot take.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BaumgarteError {
    /// Not one entry per active contact.
    #[error(
        "{got} Baumgarte gains given for {expected} active contacts; give one (kp, kd, reference) per active contact, in the robot's contact order"
    )]
    Count {
        /// Active contacts.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A gain or reference that is not finite.
    #[error(
        "the Baumgarte gains of contact '{contact}' are not finite; give finite kp, kd and reference"
    )]
    NonFinite {
        /// The contact.
        contact: String,
    },
    /// No task-space frame at the contact point (needed for the partials).
    #[error(
        "contact '{contact}' is not among the robot's task-space frames (the compiled contacts); Baumgarte partials need it as a frame"
    )]
    NoFrame {
        /// The contact.
        contact: String,
    },
}

/// Per-row Baumgarte gains and the scratch they need.
#[derive(Clone, Debug)]
pub(crate) struct RowGains {
    /// `K_p`, `K_d` and `p*` per contact row.
    pub(crate) kp: Vec<f64>,
    pub(crate) kd: Vec<f64>,
    reference: Vec<f64>,
    pos: Vec<f64>,
}

/// Preallocated workspace and results for contact dynamics of one robot and
/// contact set. After [`ContactDynamics::new`] nothing allocates.
#[derive(Clone, Debug)]
pub struct ContactDynamics {
    nv: usize,
    nc: usize,
    /// Featherstone's tree-sparse `LᵀL` factor of `H` (lower triangle).
    chol_h: DMatrix<f64>,
    /// Parent coordinate of each coordinate ([`NO_PARENT`] at roots).
    parent: Vec<usize>,
    /// Contact Jacobian, `nc × nv`.
    jc: DMatrix<f64>,
    /// `H⁻¹ Jcᵀ`, `nv × nc`.
    hinv_jct: DMatrix<f64>,
    /// `Jc H⁻¹`, `nc × nv`.
    jc_hinv: DMatrix<f64>,
    /// Schur complement `Jc H⁻¹ Jcᵀ` (then its Cholesky factor), `nc × nc`.
    schur: DMatrix<f64>,
    rhs: DVector<f64>,
    drift: DVector<f64>,
    /// Baumgarte gains per row, `None` without gains (today's constraint).
    pub(crate) gains: Option<RowGains>,
    /// Joint accelerations from the last [`ContactDynamics::forward`].
    pub qdd: DVector<f64>,
    /// Contact forces from the last [`ContactDynamics::forward`] (world axes,
    /// contact-then-axis order).
    pub lambda: DVector<f64>,
    /// Post-impact velocities from the last [`ContactDynamics::impact`].
    pub v_plus: DVector<f64>,
    /// Contact impulses from the last [`ContactDynamics::impact`].
    pub impulse: DVector<f64>,
}

impl ContactDynamics {
    /// A workspace for a robot with `nv` coordinates and `nc` contact rows.
    pub fn new(nv: usize, nc: usize) -> Self {
        ContactDynamics {
            nv,
            nc,
            chol_h: DMatrix::zeros(nv, nv),
            parent: vec![NO_PARENT; nv],
            jc: DMatrix::zeros(nc, nv),
            hinv_jct: DMatrix::zeros(nv, nc),
            jc_hinv: DMatrix::zeros(nc, nv),
            schur: DMatrix::zeros(nc, nc),
            rhs: DVector::zeros(nv),
            drift: DVector::zeros(nc),
            gains: None,
            qdd: DVector::zeros(nv),
            lambda: DVector::zeros(nc),
            v_plus: DVector::zeros(nv),
            impulse: DVector::zeros(nc),
        }
    }

    /// A workspace sized for `robot` and its active contacts.
    pub fn for_robot<R: Robot + ?Sized>(robot: &R) -> Self {
        Self::new(robot.nv(), robot.contact_rows())
    }

    /// Sets Baumgarte gains, one per active contact of `robot` (in its
    /// contact order). All-zero gains (the default) restore the plain
    /// constraint `a_c = 0` exactly. Allocates (once, outside any loop).
    pub fn set_baumgarte<R: Robot + ?Sized>(
        &mut self,
        robot: &R,
        gains: &[Baumgarte],
    ) -> Result<(), BaumgarteError> {
        self.check_sizes(robot);
        let contacts = robot.contacts();
        if gains.len() != contacts.len() {
            return Err(BaumgarteError::Count {
                expected: contacts.len(),
                got: gains.len(),
            });
        }
        if let Some((c, _)) = contacts.iter().zip(gains).find(|(_, g)| {
            !(g.kp.is_finite() && g.kd.is_finite() && g.reference.iter().all(|x| x.is_finite()))
        }) {
            return Err(BaumgarteError::NonFinite {
                contact: c.name.clone(),
            });
        }
        if gains.iter().all(|g| g.kp == 0.0 && g.kd == 0.0) {
            self.gains = None;
            return Ok(());
        }
        let mut rows = RowGains {
            kp: Vec::with_capacity(self.nc),
            kd: Vec::with_capacity(self.nc),
            reference: Vec::with_capacity(self.nc),
            pos: vec![0.0; self.nc],
        };
        for (c, g) in contacts.iter().zip(gains) {
            for ax in c.axes.indices() {
                rows.kp.push(g.kp);
                rows.kd.push(g.kd);
                rows.reference.push(g.reference[ax]);
            }
        }
        self.gains = Some(rows);
        Ok(())
    }

    /// Whether Baumgarte gains are set (some non-zero).
    pub fn has_baumgarte(&self) -> bool {
        self.gains.is_some()
    }

    /// The contact Jacobian of the last factorization (rows × nv).
    pub fn contact_jacobian(&self) -> &DMatrix<f64> {
        &self.jc
    }

    fn check_sizes<R: Robot + ?Sized>(&self, robot: &R) {
        assert_eq!(robot.nv(), self.nv, "workspace built for another robot");
        assert_eq!(
            robot.contact_rows(),
            self.nc,
            "workspace built for another contact set"
        );
    }

    /// Factors `H(q)`, builds `Jc(q)`, `H⁻¹Jcᵀ` and the factored Schur complement.
    fn factor<R: Robot + ?Sized>(&mut self, robot: &mut R, q: &[f64]) -> Result<(), DynamicsError> {
        robot.mass_matrix(q, self.chol_h.as_view_mut());
        for (i, p) in self.parent.iter_mut().enumerate() {
            *p = match robot.parent(i) {
                Some(j) if j < i => j,
                Some(_) => panic!("Robot::parent({i}) must be a smaller index"),
                None => NO_PARENT,
            };
        }
        if let Err(e) = ltl_in_place(&mut self.chol_h, &self.parent, MASS_MATRIX_TOL) {
            return Err(DynamicsError::SingularMassMatrix {
                coordinate: robot.coordinate_name(e.index).to_string(),
                pivot: e.pivot,
            });
        }
        if self.nc == 0 {
            return Ok(());
        }
        robot.contact_jacobian(q, self.jc.as_view_mut());
        // H⁻¹Jcᵀ = (Jc H⁻¹)ᵀ: the rows of Jc are right-hand sides
        self.jc_hinv.copy_from(&self.jc);
        ltl_solve_rows_in_place(&self.chol_h, &self.parent, &mut self.jc_hinv);
        self.hinv_jct.tr_copy_from(&self.jc_hinv);
        // Jc H⁻¹Jcᵀ by hand: nalgebra's matrix-matrix product hands dynamic
        // matrices larger than 5×5 to matrixmultiply, which allocates.
        let (nv, nc) = (self.nv, self.nc);
        let (js, hs) = (self.jc.as_slice(), self.hinv_jct.as_slice());
        for (j, col) in self.schur.as_mut_slice().chunks_exact_mut(nc).enumerate() {
            col.iter_mut().for_each(|x| *x = 0.0);
            for k in 0..nv {
                let h = hs[k + nv * j];
                for (x, jik) in col.iter_mut().zip(&js[k * nc..(k + 1) * nc]) {
                    *x += jik * h;
                }
            }
        }
        if let Err(e) = cholesky_in_place(&mut self.schur, CONTACT_TOL) {
            let (contact, axis) = locate_row(robot, e.index);
            return Err(DynamicsError::RankDeficientContacts { contact, axis });
        }
        Ok(())
    }

    /// Forward contact dynamics: solves the KKT system for `qdd` and `lambda`
    /// given generalized forces `tau` on every coordinate. Results are in
    /// [`ContactDynamics::qdd`] and [`ContactDynamics::lambda`].
    pub fn forward<R: Robot + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
    ) -> Result<(), DynamicsError> {
        self.check_sizes(robot);
        self.factor(robot, q)?;
        // rhs = tau - C
        robot.bias(q, v, self.rhs.as_mut_slice());
        for (r, t) in self.rhs.iter_mut().zip(tau) {
            *r = t - *r;
        }
        // unconstrained acceleration H⁻¹ (tau - C)
        self.qdd.copy_from(&self.rhs);
        ltl_solve_in_place(&self.chol_h, &self.parent, self.qdd.as_mut_slice());
        if self.nc == 0 {
            return Ok(());
        }
        robot.contact_drift(q, v, self.drift.as_mut_slice());
        if let Some(g) = &mut self.gains {
            // drift += K_d Jc v + K_p (p - p*)
            robot.contact_positions(q, &mut g.pos);
            let nc = self.nc;
            let js = self.jc.as_slice();
            for (i, d) in self.drift.iter_mut().enumerate() {
                let jv: f64 = (0..self.nv).map(|k| js[i + nc * k] * v[k]).sum();
                *d += g.kd[i] * jv + g.kp[i] * (g.pos[i] - g.reference[i]);
            }
        }
        // lambda = -(Jc H⁻¹ Jcᵀ)⁻¹ (drift + Jc qdd_free)
        self.jc.mul_to(&self.qdd, &mut self.lambda);
        for (l, d) in self.lambda.iter_mut().zip(self.drift.iter()) {
            *l = -(*l + d);
        }
        cholesky_solve_in_place(&self.schur, self.lambda.as_mut_slice());
        // qdd = qdd_free + H⁻¹ Jcᵀ lambda
        self.qdd.gemv(1.0, &self.hinv_jct, &self.lambda, 1.0);
        Ok(())
    }

    /// Solves `K [x; y] = [b; c]` in place (`b` becomes `x`, `c` becomes
    /// `y`) with the KKT matrix `K = [H -Jcᵀ; -Jc 0]` factored by the last
    /// successful [`ContactDynamics::forward`] or [`ContactDynamics::impact`].
    /// `K` is symmetric, so this also applies `K⁻ᵀ`.
    pub fn solve_kkt_in_place(&self, b: &mut [f64], c: &mut [f64]) {
        assert_eq!(b.len(), self.nv, "b must have nv entries");
        assert_eq!(c.len(), self.nc, "c must have one entry per contact row");
        // H x - Jᵀ y = b, -J x = c:  y = -S⁻¹ (c + J H⁻¹ b), x = H⁻¹ b + H⁻¹Jᵀ y
        ltl_solve_in_place(&self.chol_h, &self.parent, b);
        if self.nc == 0 {
            return;
        }
        // c ← -(c + J b), by columns of J
        let (nv, nc) = (self.nv, self.nc);
        let js = self.jc.as_slice();
        for (k, bk) in b.iter().enumerate() {
            for (ci, jik) in c.iter_mut().zip(&js[k * nc..(k + 1) * nc]) {
                *ci += jik * bk;
            }
        }
        c.iter_mut().for_each(|x| *x = -*x);
        cholesky_solve_in_place(&self.schur, c);
        // b += H⁻¹Jᵀ c, by columns of H⁻¹Jᵀ
        let hs = self.hinv_jct.as_slice();
        for (i, ci) in c.iter().enumerate() {
            for (bk, hki) in b.iter_mut().zip(&hs[i * nv..(i + 1) * nv]) {
                *bk += hki * ci;
            }
        }
    }

    /// [`ContactDynamics::solve_kkt_in_place`] for many right-hand sides at
    /// once, one per row: `bt` is `m × nv`, `ct` is `m × nc`. Vectorized
    /// across right-hand sides.
    pub fn solve_kkt_rows_in_place(&self, bt: &mut DMatrix<f64>, ct: &mut DMatrix<f64>) {
        let (nv, nc, m) = (self.nv, self.nc, bt.nrows());
        assert_eq!(bt.ncols(), nv, "bt must be m x nv");
        assert_eq!(ct.shape(), (m, nc), "ct must be m x nc");
        ltl_solve_rows_in_place(&self.chol_h, &self.parent, bt);
        if nc == 0 {
            return;
        }
        // C ← -(C + B Jᵀ): column i of C gets Σ_k J[i, k] B[:, k]
        let (bs, cs) = (bt.as_slice(), ct.as_mut_slice());
        for i in 0..nc {
            let ci = &mut cs[i * m..(i + 1) * m];
            for k in 0..nv {
                let jik = self.jc[(i, k)];
                if jik != 0.0 {
                    for (c, b) in ci.iter_mut().zip(&bs[k * m..(k + 1) * m]) {
                        *c += jik * b;
                    }
                }
            }
            ci.iter_mut().for_each(|x| *x = -*x);
        }
        cholesky_solve_rows_in_place(&self.schur, ct);
        // B += C (H⁻¹Jᵀ)ᵀ: column k of B gets Σ_i (H⁻¹Jᵀ)[k, i] C[:, i]
        let (bs, cs) = (bt.as_mut_slice(), ct.as_slice());
        for k in 0..nv {
            let bk = &mut bs[k * m..(k + 1) * m];
            for i in 0..nc {
                let h = self.hinv_jct[(k, i)];
                if h != 0.0 {
                    for (b, c) in bk.iter_mut().zip(&cs[i * m..(i + 1) * m]) {
                        *b += h * c;
                    }
                }
            }
        }
    }

    /// Number of coordinates.
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Number of contact rows.
    pub fn nc(&self) -> usize {
        self.nc
    }

    /// Perfectly inelastic impact of the active contacts at touchdown:
    /// `v⁺` and the impulse `Λ` (world axes) for pre-impact velocity `v_minus`;
    /// `q` is unchanged. Results in [`ContactDynamics::v_plus`] and
    /// [`ContactDynamics::impulse`].
    pub fn impact<R: Robot + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        v_minus: &[f64],
    ) -> Result<(), DynamicsError> {
        self.check_sizes(robot);
        self.factor(robot, q)?;
        self.v_plus.copy_from_slice(v_minus);
        if self.nc == 0 {
            return Ok(());
        }
        // (Jc H⁻¹ Jcᵀ) Λ = -Jc v⁻ ; v⁺ = v⁻ + H⁻¹ Jcᵀ Λ
        self.jc.mul_to(&self.v_plus, &mut self.impulse);
        self.impulse.neg_mut();
        cholesky_solve_in_place(&self.schur, self.impulse.as_mut_slice());
        self.v_plus.gemv(1.0, &self.hinv_jct, &self.impulse, 1.0);
        Ok(())
    }
}

/// The contact name and axis letter of contact row `row`.
fn locate_row<R: Robot + ?Sized>(robot: &R, row: usize) -> (String, char) {
    let mut k = 0;
    for c in robot.contacts() {
        for ax in c.axes.indices() {
            if k == row {
                return (c.name.clone(), ['x', 'y', 'z'][ax]);
            }
            k += 1;
        }
    }
    (String::from("?"), '?')
}
