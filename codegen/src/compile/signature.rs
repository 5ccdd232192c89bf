//! The compiled functions by name ([`Function`]) with their input vectors
//! and output blocks: a leaf module, shared by the tracing and the builds
//! of [`crate::compile::functions`].

/// A compiled function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Function {
    /// `tau = RNEA(q, v, a)`.
    Rnea,
    /// `C(q, v) = RNEA(q, v, 0)`.
    Bias,
    /// `H(q)`.
    Crba,
    /// `Jc(q)`, rows × nv.
    ContactJacobian,
    /// `Jċ v`.
    ContactDrift,
    /// World positions of the contact points in their rows' axes.
    ContactPositions,
    /// The scalar mRNEAc.
    Mrneac,
    /// `∂tau/∂q`, `∂tau/∂v`.
    RneaDerivatives,
    /// mRNEAc and its gradient in q, v, a, lambda.
    MrneacGrad,
    /// mRNEAc's Hessian blocks qq, qv, vv, qa, qlambda.
    MrneacHess,
    /// Jacobians of the contact inverse-dynamics residual: `∂tau_c/∂q`,
    /// `∂tau_c/∂v`, `∂a_c/∂q`, `∂a_c/∂v` with `tau_c = RNEA - Jcᵀ lambda`,
    /// `a_c = Jc a + drift`.
    ContactIdDerivatives,
    /// Jacobians in q of the impact residual: `∂(H d - Jcᵀ Λ)/∂q`, `∂(Jc u)/∂q`.
    ImpactDerivatives,
    /// Hessian blocks qq, qd, qu, qΛ of `s_imp = muᵀ (H d - Jcᵀ Λ) + piᵀ Jc u`.
    ImpactHess,
    /// Frame positions and velocities and the centre of mass with their
    /// q-Jacobians (frames: the contacts, then the model's extra frames).
    TaskKinematics,
    /// Hessian blocks qq, qv of `s = wpᵀ p + wvᵀ ṗ + wcᵀ c`.
    TaskHess,
}

impl Function {
    /// Every function, in emission order.
    pub const ALL: [Function; 15] = [
        Function::Rnea,
        Function::Bias,
        Function::Crba,
        Function::ContactJacobian,
        Function::ContactDrift,
        Function::ContactPositions,
        Function::Mrneac,
        Function::RneaDerivatives,
        Function::MrneacGrad,
        Function::MrneacHess,
        Function::ContactIdDerivatives,
        Function::ImpactDerivatives,
        Function::ImpactHess,
        Function::TaskKinematics,
        Function::TaskHess,
    ];

    /// The snake-case name (also the generated function's name).
    pub fn name(self) -> &'static str {
        match self {
            Function::Rnea => "rnea",
            Function::Bias => "bias",
            Function::Crba => "crba",
            Function::ContactJacobian => "contact_jacobian",
            Function::ContactDrift => "contact_drift",
            Function::ContactPositions => "contact_positions",
            Function::Mrneac => "mrneac",
            Function::RneaDerivatives => "rnea_derivatives",
            Function::MrneacGrad => "mrneac_grad",
            Function::MrneacHess => "mrneac_hess",
            Function::ContactIdDerivatives => "contact_id_derivatives",
            Function::ImpactDerivatives => "impact_derivatives",
            Function::ImpactHess => "impact_hess",
            Function::TaskKinematics => "task_kinematics",
            Function::TaskHess => "task_hess",
        }
    }

    /// Parses a name of [`Function::name`].
    pub fn parse(s: &str) -> Option<Function> {
        Function::ALL.into_iter().find(|f| f.name() == s)
    }

    /// Input vectors `(name, length)` for a robot with `n` coordinates and
    /// `r` contact rows (for the task functions: `r` = 3 × frames).
    pub fn inputs(self, n: usize, r: usize) -> Vec<(&'static str, usize)> {
        match self {
            Function::Rnea | Function::RneaDerivatives => vec![("q", n), ("v", n), ("a", n)],
            Function::Bias | Function::ContactDrift => vec![("q", n), ("v", n)],
            Function::Crba | Function::ContactJacobian | Function::ContactPositions => {
                vec![("q", n)]
            }
            Function::Mrneac | Function::MrneacGrad | Function::MrneacHess => vec![
                ("q", n),
                ("v", n),
                ("a", n),
                ("lambda", r),
                ("mu", n),
                ("pi", r),
            ],
            Function::ContactIdDerivatives => vec![("q", n), ("v", n), ("a", n), ("lambda", r)],
            Function::ImpactDerivatives => vec![("q", n), ("d", n), ("u", n), ("impulse", r)],
            Function::ImpactHess => vec![
                ("q", n),
                ("d", n),
                ("u", n),
                ("impulse", r),
                ("mu", n),
                ("pi", r),
            ],
            Function::TaskKinematics => vec![("q", n), ("v", n)],
            Function::TaskHess => vec![("q", n), ("v", n), ("wp", r), ("wv", r), ("wc", 3)],
        }
    }

    /// Output blocks `(name, rows, cols)` (`r` as in [`Function::inputs`]).
    pub fn outputs(self, n: usize, r: usize) -> Vec<(&'static str, usize, usize)> {
        match self {
            Function::Rnea => vec![("tau", n, 1)],
            Function::Bias => vec![("c", n, 1)],
            Function::Crba => vec![("h", n, n)],
            Function::ContactJacobian => vec![("jc", r, n)],
            Function::ContactDrift => vec![("drift", r, 1)],
            Function::ContactPositions => vec![("p", r, 1)],
            Function::Mrneac => vec![("s", 1, 1)],
            Function::RneaDerivatives => vec![("dq", n, n), ("dv", n, n)],
            Function::MrneacGrad => vec![
                ("s", 1, 1),
                ("q", n, 1),
                ("v", n, 1),
                ("a", n, 1),
                ("lambda", r, 1),
            ],
            Function::MrneacHess => vec![
                ("qq", n, n),
                ("qv", n, n),
                ("vv", n, n),
                ("qa", n, n),
                ("qlambda", n, r),
            ],
            Function::ContactIdDerivatives => vec![
                ("dtau_dq", n, n),
                ("dtau_dv", n, n),
                ("dacc_dq", r, n),
                ("dacc_dv", r, n),
            ],
            Function::ImpactDerivatives => vec![("dtau_dq", n, n), ("dvel_dq", r, n)],
            Function::ImpactHess => {
                vec![("qq", n, n), ("qd", n, n), ("qu", n, n), ("qimpulse", n, r)]
            }
            Function::TaskKinematics => vec![
                ("pos", r, 1),
                ("vel", r, 1),
                ("com", 3, 1),
                ("pos_dq", r, n),
                ("vel_dq", r, n),
                ("com_dq", 3, n),
            ],
            Function::TaskHess => vec![("qq", n, n), ("qv", n, n)],
        }
    }
}
