//! The generic backend: the algorithms of [`crate::dynamics::algo`] run in `f64` on a
//! model loaded at run time, behind the runtime's [`Robot`] trait.

use crate::compile::functions::{self, Function};
use crate::compile::program::Interpreter;
use crate::dynamics::algo::{self, ContactRow, Workspace};
use crate::model::Model;
use nalgebra::DMatrixViewMut;
use rbdgen_runtime::{
    Contact, ContactIdJacobians, Frame, ImpactArgs, ImpactHess, ImpactJacobians, MrneacArgs,
    MrneacDerivatives, MrneacGrad, MrneacHess, ResidualDerivatives, RneaDerivatives, Robot,
    TaskKinematics, TaskSpace, TaskWeights, contact_rows,
};

/// A contact that names a link the model does not have.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "contact '{contact}' names link '{link}', which robot '{robot}' does not have; use one of its link names (see `rbdgen info`)"
)]
pub struct ContactError {
    /// The robot.
    pub robot: String,
    /// The contact.
    pub contact: String,
    /// The unknown link.
    pub link: String,
}

/// A robot evaluated by interpreting its model: any URDF, no rebuild.
///
/// Owns its workspace, so evaluation never allocates after construction.
#[derive(Clone, Debug)]
pub struct GenericRobot {
    model: Model,
    ws: Workspace<f64>,
    contacts: Vec<Contact>,
    rows: Vec<ContactRow>,
    scratch: Vec<f64>,
    actuated: Vec<usize>,
    programs: Programs,
    frames: Vec<Frame>,
    position_limits: Vec<(f64, f64)>,
    velocity_limits: Vec<f64>,
    parents: Vec<Option<usize>>,
}

/// Interpreted derivative programs, traced on first use for the current
/// contact set.
#[derive(Clone, Debug, Default)]
struct Programs {
    rnea_derivatives: Option<Interpreter>,
    mrneac_grad: Option<Interpreter>,
    mrneac_hess: Option<Interpreter>,
    contact_id_derivatives: Option<Interpreter>,
    impact_derivatives: Option<Interpreter>,
    impact_hess: Option<Interpreter>,
    task_kinematics: Option<Interpreter>,
    task_hess: Option<Interpreter>,
    input: Vec<f64>,
}

impl GenericRobot {
    /// The robot with the sidecar's contacts active.
    pub fn new(model: Model) -> Self {
        let contacts = model.contacts.clone();
        Self::with_contacts(model, contacts)
            .expect("the loader checked the sidecar's contact links")
    }

    /// The robot with `contacts` active instead of the sidecar's.
    pub fn with_contacts(model: Model, contacts: Vec<Contact>) -> Result<Self, ContactError> {
        let actuated = (0..model.nv())
            .filter(|&i| model.coordinate(i).actuated)
            .collect();
        let mut r = GenericRobot {
            ws: Workspace::new(&model),
            actuated,
            frames: Vec::new(),
            position_limits: model.position_limits(),
            velocity_limits: model.velocity_limits(),
            parents: model.coordinate_parents(),
            model,
            contacts: Vec::new(),
            rows: Vec::new(),
            scratch: Vec::new(),
            programs: Programs::default(),
        };
        r.set_contacts(contacts)?;
        Ok(r)
    }

    /// Replaces the active contact set (and with it the first frames of
    /// [`TaskSpace::frames`]: the contacts, then the sidecar's frames).
    pub fn set_contacts(&mut self, contacts: Vec<Contact>) -> Result<(), ContactError> {
        self.rows = algo::resolve_contacts(&self.model, &contacts).map_err(|e| ContactError {
            robot: self.model.name.clone(),
            contact: e.contact,
            link: e.link,
        })?;
        self.frames = self.model.task_frames(&contacts);
        self.contacts = contacts;
        self.programs = Programs::default();
        let n = self.model.nv();
        let rows = self.contact_rows();
        self.scratch = vec![0.0; (n * n).max(rows * n)];
        Ok(())
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Traces the derivative programs now (they are otherwise traced on
    /// first use), so later derivative calls do not allocate.
    pub fn prepare_derivatives(&mut self) {
        for f in [
            Function::RneaDerivatives,
            Function::MrneacGrad,
            Function::MrneacHess,
            Function::ContactIdDerivatives,
            Function::ImpactDerivatives,
            Function::ImpactHess,
            Function::TaskKinematics,
            Function::TaskHess,
        ] {
            self.program(f);
        }
    }

    /// The interpreted program of `f` for the current contacts.
    pub fn program(&mut self, f: Function) -> &mut Interpreter {
        let slot = match f {
            Function::RneaDerivatives => &mut self.programs.rnea_derivatives,
            Function::MrneacGrad => &mut self.programs.mrneac_grad,
            Function::MrneacHess => &mut self.programs.mrneac_hess,
            Function::ContactIdDerivatives => &mut self.programs.contact_id_derivatives,
            Function::ImpactDerivatives => &mut self.programs.impact_derivatives,
            Function::ImpactHess => &mut self.programs.impact_hess,
            Function::TaskKinematics => &mut self.programs.task_kinematics,
            Function::TaskHess => &mut self.programs.task_hess,
            _ => panic!("GenericRobot interprets only derivative programs"),
        };
        if slot.is_none() {
            *slot = Some(functions::build(&self.model, &self.rows, f).compile());
            let (n, t) = (self.model.nv(), 3 * self.frames.len());
            let n = self
                .programs
                .input
                .len()
                .max(4 * n + 2 * contact_rows(&self.contacts))
                .max(2 * n + 2 * t + 3);
            self.programs.input.resize(n, 0.0);
        }
        slot.as_mut().expect("just traced")
    }

    fn run_mrneac_program(&mut self, f: Function, args: &MrneacArgs<'_>) -> &Interpreter {
        let n = self.model.nv();
        let r = self.contact_rows();
        assert!(
            args.q.len() == n && args.v.len() == n && args.a.len() == n && args.mu.len() == n,
            "q, v, a, mu must have nv entries"
        );
        assert!(
            args.lambda.len() == r && args.pi.len() == r,
            "lambda and pi must have one entry per contact row"
        );
        self.program(f);
        let x = &mut self.programs.input;
        x[..n].copy_from_slice(args.q);
        x[n..2 * n].copy_from_slice(args.v);
        x[2 * n..3 * n].copy_from_slice(args.a);
        x[3 * n..3 * n + r].copy_from_slice(args.lambda);
        x[3 * n + r..4 * n + r].copy_from_slice(args.mu);
        x[4 * n + r..4 * n + 2 * r].copy_from_slice(args.pi);
        let p = match f {
            Function::MrneacGrad => self.programs.mrneac_grad.as_mut(),
            _ => self.programs.mrneac_hess.as_mut(),
        }
        .expect("traced");
        p.run(&x[..4 * n + 2 * r]);
        p
    }
}

impl GenericRobot {
    /// Runs the program of `f` on the concatenation of `parts`.
    fn run_parts(&mut self, f: Function, parts: &[&[f64]]) -> &Interpreter {
        self.program(f);
        let mut k = 0;
        for part in parts {
            self.programs.input[k..k + part.len()].copy_from_slice(part);
            k += part.len();
        }
        let programs = &mut self.programs;
        let p = match f {
            Function::ContactIdDerivatives => programs.contact_id_derivatives.as_mut(),
            Function::ImpactDerivatives => programs.impact_derivatives.as_mut(),
            Function::ImpactHess => programs.impact_hess.as_mut(),
            Function::TaskKinematics => programs.task_kinematics.as_mut(),
            Function::TaskHess => programs.task_hess.as_mut(),
            _ => None,
        }
        .expect("traced");
        p.run(&programs.input[..k]);
        p
    }

    fn check_lengths(&self, vectors: &[&[f64]], rows: &[&[f64]]) {
        let (n, r) = (self.model.nv(), self.contact_rows());
        assert!(
            vectors.iter().all(|x| x.len() == n),
            "vectors must have nv entries"
        );
        assert!(
            rows.iter().all(|x| x.len() == r),
            "per-row vectors must have one entry per contact row"
        );
    }
}

impl ResidualDerivatives for GenericRobot {
    fn contact_id_derivatives(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        out: ContactIdJacobians<'_>,
    ) {
        self.check_lengths(&[q, v, a], &[lambda]);
        let (n, r) = (self.model.nv(), self.contact_rows());
        let p = self.run_parts(Function::ContactIdDerivatives, &[q, v, a, lambda]);
        output_into(p, 0, out.dtau_dq);
        output_into(p, n * n, out.dtau_dv);
        output_into(p, 2 * n * n, out.dacc_dq);
        output_into(p, 2 * n * n + r * n, out.dacc_dv);
    }

    fn impact_derivatives(
        &mut self,
        q: &[f64],
        d: &[f64],
        u: &[f64],
        impulse: &[f64],
        out: ImpactJacobians<'_>,
    ) {
        self.check_lengths(&[q, d, u], &[impulse]);
        let n = self.model.nv();
        let p = self.run_parts(Function::ImpactDerivatives, &[q, d, u, impulse]);
        output_into(p, 0, out.dtau_dq);
        output_into(p, n * n, out.dvel_dq);
    }

    fn impact_hess(&mut self, args: ImpactArgs<'_>, hess: ImpactHess<'_>) {
        self.check_lengths(&[args.q, args.d, args.u, args.mu], &[args.impulse, args.pi]);
        let n = self.model.nv();
        let p = self.run_parts(
            Function::ImpactHess,
            &[args.q, args.d, args.u, args.impulse, args.mu, args.pi],
        );
        let nn = n * n;
        output_into(p, 0, hess.qq);
        output_into(p, nn, hess.qd);
        output_into(p, 2 * nn, hess.qu);
        output_into(p, 3 * nn, hess.qimpulse);
    }
}

impl TaskSpace for GenericRobot {
    fn frames(&self) -> &[Frame] {
        &self.frames
    }
    fn total_mass(&self) -> f64 {
        self.model.moving_mass()
    }
    fn position_limits(&self) -> &[(f64, f64)] {
        &self.position_limits
    }
    fn velocity_limits(&self) -> &[f64] {
        &self.velocity_limits
    }
    fn task_kinematics(&mut self, q: &[f64], v: &[f64], out: TaskKinematics<'_>) {
        let (n, t) = (self.model.nv(), 3 * self.frames.len());
        self.check_lengths(&[q, v], &[]);
        assert!(
            out.pos.len() == t && out.vel.len() == t,
            "pos and vel must have 3 entries per frame"
        );
        let p = self.run_parts(Function::TaskKinematics, &[q, v]);
        for k in 0..t {
            out.pos[k] = p.output(k);
            out.vel[k] = p.output(t + k);
        }
        for k in 0..3 {
            out.com[k] = p.output(2 * t + k);
        }
        let m = 2 * t + 3;
        output_into(p, m, out.pos_dq);
        output_into(p, m + t * n, out.vel_dq);
        output_into(p, m + 2 * t * n, out.com_dq);
    }
    fn task_hess(
        &mut self,
        q: &[f64],
        v: &[f64],
        w: TaskWeights<'_>,
        qq: DMatrixViewMut<'_, f64>,
        qv: DMatrixViewMut<'_, f64>,
    ) {
        let (n, t) = (self.model.nv(), 3 * self.frames.len());
        self.check_lengths(&[q, v], &[]);
        assert!(
            w.pos.len() == t && w.vel.len() == t,
            "weights must have 3 entries per frame"
        );
        assert!(
            qq.shape() == (n, n) && qv.shape() == (n, n),
            "qq, qv must be nv x nv"
        );
        let p = self.run_parts(Function::TaskHess, &[q, v, w.pos, w.vel, w.com]);
        output_into(p, 0, qq);
        output_into(p, n * n, qv);
    }
}

fn output_into(p: &Interpreter, offset: usize, mut dst: DMatrixViewMut<'_, f64>) {
    let (r, c) = dst.shape();
    for j in 0..c {
        for i in 0..r {
            dst[(i, j)] = p.output(offset + i + r * j);
        }
    }
}

impl RneaDerivatives for GenericRobot {
    fn rnea_derivatives(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        dq: DMatrixViewMut<'_, f64>,
        dv: DMatrixViewMut<'_, f64>,
    ) {
        let n = self.model.nv();
        assert!(
            q.len() == n && v.len() == n && a.len() == n,
            "q, v, a must have nv entries"
        );
        assert!(
            dq.shape() == (n, n) && dv.shape() == (n, n),
            "dq, dv must be nv x nv"
        );
        self.program(Function::RneaDerivatives);
        let x = &mut self.programs.input;
        x[..n].copy_from_slice(q);
        x[n..2 * n].copy_from_slice(v);
        x[2 * n..3 * n].copy_from_slice(a);
        let p = self.programs.rnea_derivatives.as_mut().expect("traced");
        p.run(&x[..3 * n]);
        output_into(p, 0, dq);
        output_into(p, n * n, dv);
    }
}

impl MrneacDerivatives for GenericRobot {
    fn mrneac_grad(&mut self, args: MrneacArgs<'_>, grad: MrneacGrad<'_>) -> f64 {
        let n = self.model.nv();
        let r = self.contact_rows();
        assert!(
            grad.q.len() == n && grad.v.len() == n && grad.a.len() == n,
            "gradient vectors must have nv entries"
        );
        assert!(
            grad.lambda.len() == r,
            "grad.lambda must have one entry per contact row"
        );
        let p = self.run_mrneac_program(Function::MrneacGrad, &args);
        for i in 0..n {
            grad.q[i] = p.output(1 + i);
            grad.v[i] = p.output(1 + n + i);
            grad.a[i] = p.output(1 + 2 * n + i);
        }
        for k in 0..r {
            grad.lambda[k] = p.output(1 + 3 * n + k);
        }
        p.output(0)
    }

    fn mrneac_hess(&mut self, args: MrneacArgs<'_>, hess: MrneacHess<'_>) {
        let n = self.model.nv();
        let r = self.contact_rows();
        for (m, rows, cols) in [
            (&hess.qq, n, n),
            (&hess.qv, n, n),
            (&hess.vv, n, n),
            (&hess.qa, n, n),
        ] {
            assert_eq!(m.shape(), (rows, cols), "Hessian blocks must be nv x nv");
        }
        assert_eq!(hess.qlambda.shape(), (n, r), "qlambda must be nv x rows");
        let p = self.run_mrneac_program(Function::MrneacHess, &args);
        let nn = n * n;
        output_into(p, 0, hess.qq);
        output_into(p, nn, hess.qv);
        output_into(p, 2 * nn, hess.vv);
        output_into(p, 3 * nn, hess.qa);
        output_into(p, 4 * nn, hess.qlambda);
    }
}

fn copy_into(src: &[f64], mut dst: DMatrixViewMut<'_, f64>) {
    let (r, c) = dst.shape();
    assert_eq!(src.len(), r * c, "matrix view has the wrong shape");
    for j in 0..c {
        for i in 0..r {
            dst[(i, j)] = src[i + r * j];
        }
    }
}

impl Robot for GenericRobot {
    fn nv(&self) -> usize {
        self.model.nv()
    }
    fn coordinate_name(&self, i: usize) -> &str {
        &self.model.coordinate(i).joint_name
    }
    fn contacts(&self) -> &[Contact] {
        &self.contacts
    }
    fn parent(&self, i: usize) -> Option<usize> {
        self.parents[i]
    }
    fn actuated(&self) -> &[usize] {
        &self.actuated
    }
    fn rnea(&mut self, q: &[f64], v: &[f64], a: &[f64], tau: &mut [f64]) {
        algo::rnea(&self.model, &mut self.ws, q, v, Some(a), tau);
    }
    fn bias(&mut self, q: &[f64], v: &[f64], c: &mut [f64]) {
        algo::rnea(&self.model, &mut self.ws, q, v, None, c);
    }
    fn mass_matrix(&mut self, q: &[f64], h: DMatrixViewMut<'_, f64>) {
        let n = self.model.nv();
        let buf = &mut self.scratch[..n * n];
        algo::crba(&self.model, &mut self.ws, q, buf);
        copy_into(buf, h);
    }
    fn contact_jacobian(&mut self, q: &[f64], jc: DMatrixViewMut<'_, f64>) {
        let len = self.model.nv() * self.contact_rows();
        let buf = &mut self.scratch[..len];
        algo::contact_jacobian(&self.model, &mut self.ws, q, &self.rows, buf);
        copy_into(buf, jc);
    }
    fn contact_drift(&mut self, q: &[f64], v: &[f64], drift: &mut [f64]) {
        algo::contact_drift(&self.model, &mut self.ws, q, v, &self.rows, drift);
    }
    fn contact_positions(&mut self, q: &[f64], p: &mut [f64]) {
        algo::contact_positions(&self.model, &mut self.ws, q, &self.rows, p);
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
        algo::mrneac(
            &self.model,
            &mut self.ws,
            q,
            v,
            a,
            &self.rows,
            lambda,
            mu,
            pi,
        )
    }
}
