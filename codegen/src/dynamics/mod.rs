//! The dynamics stage: the scalar trait, spatial algebra, the algorithms
//! written once over it (RNEA, CRBA, contact Jacobian/drift, mRNEAc,
//! task-space kinematics, the world-frame analytical RNEA derivatives), the
//! `f64` generic backend behind the runtime's traits, and the built-in
//! pendubot model generator.

pub mod algo;
pub mod generic;
pub mod pendubot;
pub mod rnea_derivs;
pub mod scalar;
pub mod spatial;
pub mod task;
