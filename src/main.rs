//! The `rbdgen` command line: inspect, evaluate and compile robots,
//! optimize their gaits. Every module of the command line is private to
//! this binary (the library `rbdgen` is the shipped robots).
//!
//! Input bounds: a state file is at most [`cli::MAX_STATE_BYTES`], a URDF
//! at most [`cli::MAX_MODEL_BYTES`], a sidecar at most
//! [`cli::MAX_SIDECAR_BYTES`] (checked before reading); model files must be
//! regular files; `gen` compiles at most [`eval::MAX_CONTACTS`] contacts.
//! Output: every number printed is finite, or the command fails naming it.
//! A closed standard output ends a command quietly, after every file it
//! writes has been written.

#[macro_use]
extern crate rbdgen;

mod args;
mod cli;
mod commands;
mod ddp;
mod figures;
mod info;
mod info_json;
mod player;

use args::{Cli, Command};
use clap::Parser;
use cli::{CliError, note};
use ddp::command::DdpError;
use rbdgen::{bench, eval, finite, pinocchio_export, robots};
use std::process::ExitCode;

/// Runs the parsed command.
fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Info { model, robot, json } => {
            commands::info(model.model(), robot.as_deref(), json)
        }
        Command::Eval {
            model,
            robot,
            input,
            pretty,
        } => commands::eval(model.model(), robot.as_deref(), &input, pretty),
        Command::Gen {
            model,
            out,
            functions,
            lanes,
        } => commands::gen_module(&model, out, &functions, lanes.into()),
        Command::Bench {
            robot,
            json,
            function,
            samples,
            sample_ms,
        } => commands::bench(&robot, json, &function, samples, sample_ms),
        Command::Ddp(a) => ddp::command::ddp(a).map_err(|e| match e {
            DdpError::Gait(e) => CliError::Gait(e),
            DdpError::Cli(e) => CliError::Ddp(e),
        }),
        Command::BenchDdp(a) => Ok(ddp::command::bench_ddp(a)?),
        Command::ReplotBench { dir } => Ok(ddp::replot::replot(&dir)?),
        Command::Pendubot { n, out_dir } => commands::pendubot(n as usize, &out_dir),
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            note(&format!("{e}\n"));
            ExitCode::FAILURE
        }
    }
}
