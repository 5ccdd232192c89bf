//! Task-space kinematics: points fixed in links ("frames") and the centre of
//! mass, with their exact first derivatives and contracted second
//! derivatives, for task-space costs (foot tracking, CoM tracking) and for
//! Baumgarte-stabilized contacts.
//!
//! A robot's frames are its compiled contact points first (in
//! [`Robot::contacts`] order of the *full* robot, unaffected by a
//! [`crate::ContactSubset`]), then the sidecar's extra frames. Every frame
//! is a point `o` fixed in a link; its position `p(q)` and linear velocity
//! `ṗ(q, v) = J(q) v` are in world axes (Pinocchio's
//! `LOCAL_WORLD_ALIGNED` linear part). The centre of mass `c(q)` is
//! Pinocchio's `centerOfMass` of the whole robot.
//!
//! Second derivatives come contracted, as the seed paper does for the
//! dynamics: for weights `(w_p, w_v, w_c)` the Hessian of the scalar
//! `s(q, v) = Σ_f w_p,fᵀ p_f(q) + w_v,fᵀ ṗ_f(q, v) + w_cᵀ c(q)`, in O(n²),
//! never the rank-3 tensor. `∂²s/∂v²` is zero (`ṗ` is linear in `v`), and
//! `∂²s/∂q∂v = Σ_f ∂(J_fᵀ w_v,f)/∂q`.

use crate::robot::Robot;
use nalgebra::DMatrixViewMut;

/// A point fixed in a link, tracked in task space.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The frame's name (a contact's name, or the sidecar's).
    pub name: String,
    /// The URDF link the point is fixed in (may be merged by a fixed joint).
    pub link: String,
    /// The point, in the link's frame.
    pub point: [f64; 3],
}

/// Outputs of [`TaskSpace::task_kinematics`] for `F` frames and `nv`
/// coordinates. Frame `f` owns entries `3f..3f + 3` (x, y, z) of the vectors
/// and rows `3f..3f + 3` of the matrices.
#[derive(Debug)]
pub struct TaskKinematics<'a> {
    /// World positions `p_f(q)`, length `3F`.
    pub pos: &'a mut [f64],
    /// World linear velocities `ṗ_f = J_f(q) v`, length `3F`.
    pub vel: &'a mut [f64],
    /// Centre of mass `c(q)`, world.
    pub com: &'a mut [f64; 3],
    /// `J = ∂p/∂q` (also `∂ṗ/∂v`), `3F × nv`.
    pub pos_dq: DMatrixViewMut<'a, f64>,
    /// `∂ṗ/∂q = ∂(J v)/∂q`, `3F × nv`.
    pub vel_dq: DMatrixViewMut<'a, f64>,
    /// `∂c/∂q` (Pinocchio's `jacobianCenterOfMass`), `3 × nv`.
    pub com_dq: DMatrixViewMut<'a, f64>,
}

/// Weights of the contracted Hessian [`TaskSpace::task_hess`].
#[derive(Clone, Copy, Debug)]
pub struct TaskWeights<'a> {
    /// `w_p`, length `3F`.
    pub pos: &'a [f64],
    /// `w_v`, length `3F`.
    pub vel: &'a [f64],
    /// `w_c`.
    pub com: &'a [f64; 3],
}

/// Task-space kinematics on top of [`Robot`]. Allocation-free for generated
/// robots.
pub trait TaskSpace: Robot {
    /// The frames: the full robot's contact points first, then the
    /// sidecar's frames.
    fn frames(&self) -> &[Frame];

    /// Total mass (kg) of the bodies the centre of mass averages.
    fn total_mass(&self) -> f64;

    /// Position limits `(lower, upper)` of each coordinate, from the URDF
    /// (`(-inf, inf)` where there are none: root, continuous joints).
    fn position_limits(&self) -> &[(f64, f64)];

    /// Velocity limits (absolute value bound) of each coordinate from the
    /// URDF (`inf` where there is none).
    fn velocity_limits(&self) -> &[f64];

    /// Positions, velocities and the centre of mass with their first
    /// derivatives at `(q, v)`.
    fn task_kinematics(&mut self, q: &[f64], v: &[f64], out: TaskKinematics<'_>);

    /// The Hessian blocks of `s(q, v)` (module docs) for weights `w`:
    /// `qq = ∂²s/∂q²` (symmetric, `nv × nv`) and `qv = ∂²s/∂q∂v` (rows q,
    /// columns v).
    fn task_hess(
        &mut self,
        q: &[f64],
        v: &[f64],
        w: TaskWeights<'_>,
        qq: DMatrixViewMut<'_, f64>,
        qv: DMatrixViewMut<'_, f64>,
    );

    /// Index of the frame called `name`.
    fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames().iter().position(|f| f.name == name)
    }
}
