//! A plant to close a controller's loop on: a robot's true dynamics
//! integrated at its own fine step (default 1 ms), driven by whatever
//! control the caller gives each step, typically an MPC tick's policy
//! `u = u₀ + K₀ (x − x₀)` ([`LinearPolicy`], [`Plant::advance`]).
//!
//! ```text
//! Plant::new(true_robot, q0, v0, PlantOptions { pushes, noise, fall, .. })
//! loop { let x = plant.measure();  /* controller → policy */  plant.advance(&policy, tick)?; }
//! plant.log(), plant.events(), plant.slip_stats(), plant.status()
//! ```
//!
//! # What it models
//!
//! * **Dynamics**: semi-implicit (symplectic) Euler, `v⁺ = v + dt q̈`,
//!   `q⁺ = q + dt v⁺`, with `q̈` from the KKT contact dynamics
//!   ([`rbdgen_runtime::ContactDynamics::forward`]) of the contacts that are
//!   active, on a [`rbdgen_runtime::ContactSubset`] per contact mode (all
//!   2ⁿ built at construction). Active feet are rigid point contacts on the
//!   contact's axes; after each step their velocity is projected to zero
//!   (the impact map of the active set at `q`), so they do not drift.
//! * **Touchdown** when a foot actually reaches the ground (a flat,
//!   horizontal plane at `ground_height`): an inactive contact that is at
//!   or below it after a step, having moved down, becomes active through
//!   the plastic impact map ([`rbdgen_runtime::ContactDynamics::impact`]) at
//!   that step. The foot is not moved back up: it stays up to
//!   `dt · |v_z|` below the ground (1 mm at 1 m/s and 1 ms).
//! * **Lift-off** and the contact set: the rigid unilateral contact
//!   problem (every active foot pushes, every other foot on the ground
//!   separates) is solved by enumerating contact sets, the current one
//!   first, for the forward dynamics at every step and for each impact; a
//!   foot that leaves the set lifts off.
//! * **Friction** is not modelled: an active foot never slides, whatever
//!   its force. Forces outside the cone `|f_t| ≤ μ f_n` are reported
//!   ([`EventKind::SlipStart`], [`SlipStats`]) so a run can be judged.
//! * **Disturbances**: pushes ([`Push`], [`Plant::apply_push`]: a change
//!   of the trunk's linear velocity, projected so stance feet stay put),
//!   sensor noise ([`SensorNoise`], seeded, on what [`Plant::measure`]
//!   returns, never on the true state); model error is the caller's: give
//!   the plant a perturbed robot (e.g. `rbdgen_codegen::Model::with_link_mass_scaled`).
//! * **Falls**: trunk height, trunk tilt, watched non-foot frames below the
//!   ground ([`FallOptions`], [`Plant::watch_frames`]); the plant then stops.
//!
//! # What it does not
//!
//! No sliding, rolling or compliant contact; no friction-cone or
//! unilateral limit beyond lift-off; no collision but the watched frames'
//! (which end the run, not bounce); no joint limits, torque limits,
//! actuator dynamics, delays or joint friction (the caller clips `u`);
//! only the robot's declared contact points touch the ground. Energy is
//! conserved to O(dt) without contacts (the integrator is symplectic);
//! impacts dissipate (plastic).
//!
//! # Architecture Invariant
//!
//! Depends on `rbdgen-runtime` and nalgebra only: the plant knows no
//! solver, no URDF and no file format, and the solver knows no plant.
//! After [`Plant::new`] (and [`Plant::watch_frames`]) no step allocates.
//!
//! # API Boundary
//!
//! [`Plant`] over any [`rbdgen_runtime::Robot`] + `Clone` (the generic
//! backend or a generated robot), its options, its records and errors.

mod error;
mod modes;
mod options;
mod plant;
mod policy;
mod record;
mod step;
mod watch;

pub use error::PlantError;
pub use modes::MAX_CONTACTS;
pub use options::{FallOptions, LogOptions, PlantOptions, Push, SensorNoise};
pub use plant::{INITIAL_CONTACT_TOL, Plant};
pub use policy::LinearPolicy;
pub use record::{Event, EventKind, FallReason, Log, Record, SlipStats, Status};
