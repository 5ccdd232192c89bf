//! `rbdgen ddp` and `rbdgen bench-ddp`: glue around the optimizer crate
//! `rbdgen_ddp` (which holds the problems themselves). One module per
//! command or concern, over the leaf [`io`] (errors, console, the held
//! output folder, atomic writes); no module imports one that imports it
//! back (`tests/tidy.rs` checks every `use crate::` of `src/`).

pub mod anchor;
pub mod anymal;
pub mod bench;
pub mod choice;
pub mod command;
pub mod files;
pub mod frames;
pub mod gait;
pub mod io;
pub mod noise;
pub mod output;
pub mod replot;
pub mod run;
pub mod solve;
