//! Gait problems for `rbdgen-ddp`: ready-made quadruped gaits and the TOML
//! gait files, kept apart from the optimizer as Crocoddyl keeps its
//! quadruped gaits (`crocoddyl.utils.quadruped`) apart from its core.
//!
//! * [`problems`]: the gaits as library code — the planar quadruped's bound
//!   (the seed paper's Fig. 3), the Mini Cheetah's 3D bound, Crocoddyl's
//!   bounding phases and Crocoddyl's ANYmal bounding, walking and jumping —
//!   with their warm starts, noise protocol and checks.
//! * [`gait_file`]: a robot's gait, costs, initial state, warm start and
//!   solver options read from a TOML file (`docs/gait-file.md`) and built
//!   into a [`rbdgen_ddp::ShootingProblem`].
//! * [`checks`]: the physical checks of a trajectory on any robot, each
//!   with its limit and verdict ([`checks::PhysicalReport`]).
//! * [`state_file`]: the one reader of `{"q", "v"}` state files (the CLI's,
//!   the gait files' `initial.state`, ANYmal's standing state).
//!
//! # Architecture Invariant
//!
//! A client of `rbdgen-ddp`'s public interface and of `rbdgen-runtime`'s
//! traits only: every problem here is built through
//! [`rbdgen_ddp::GaitBuilder`] with the optimizer's public costs, so a user
//! can write the same problem in their own crate. The file formats (TOML,
//! JSON states) and their dependencies live here, never in the optimizer.
//! Nothing here changes the solver's numerics.
//!
//! # API Boundary
//!
//! The constructors of [`problems`] (generic over the robot) and
//! [`gait_file`]'s `load` / `parse` / `GaitFile::build` are the interface;
//! the `rbdgen` CLI is a client that picks a robot, prints and writes
//! files. Errors are typed ([`gait_file::GaitFileError`],
//! [`rbdgen_ddp::ShootingProblemError`]); nothing here panics on user input.

pub mod checks;
pub mod gait_file;
pub mod problems;
pub mod state_file;
