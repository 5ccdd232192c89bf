//! Runtime of rbdgen: what a robot (generated or generic) provides, and the
//! contact-constrained dynamics built on it.
//!
//! * [`Robot`] is the trait every robot implements: RNEA, the mass matrix,
//!   contact Jacobians and drift, and mRNEAc, on plain slices and matrix views
//!   so that fixed-size (generated) and run-time-sized (generic) robots share it.
//! * [`ContactDynamics`] solves the KKT system of the fixed conventions
//!   (forward contact dynamics and the touchdown impact map) with a
//!   preallocated workspace: no allocation after [`ContactDynamics::new`].
//!
//! Conventions (binding, see the project's DESIGN notes): gravity is
//! -9.81 m/s² along world z; `H qdd + C = tau + Jcᵀ lambda`,
//! `Jc qdd + drift = 0`; `lambda` is the force the environment applies to the
//! robot, in world axes.

mod contact;
mod derivatives;
pub mod linalg;
mod robot;

pub use contact::{ContactDynamics, DynamicsError};
pub use derivatives::{Derivatives, MrneacArgs, MrneacGrad, MrneacHess};
pub use robot::{Axes, AxesError, Contact, GRAVITY, Robot, RootKind};
