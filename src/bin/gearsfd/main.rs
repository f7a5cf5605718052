//! `gearsfd` — the producer: simulates the two-stage gear transmission on squeeze-film dampers.
//!
//! Thin CLI (house style §9): parsing here, one module per subcommand, results on stdout, diagnostics on
//! stderr, and `main` alone maps outcomes to exit codes: 0 complete, 1 failure, 2 usage, 3 finished with
//! failed points, 130 interrupted by the user. A closed stdout pipe exits 0 silently when everything
//! else succeeded.

mod case_args;
mod map;
mod modes;
mod output;
mod params;
mod progress;
mod run;
mod sfd;
mod stability;
mod study;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Nonlinear dynamics of a two-stage spur-gear transmission supported by squeeze-film dampers.
#[derive(Debug, Parser)]
#[command(name = "gearsfd", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a complete configuration (TOML): the default set or a preset; edit it and pass it back with
    /// --config.
    Params(params::Args),
    /// Simulate one input speed and print a JSON summary.
    Run(run::Args),
    /// Squeeze-film damper helper: film force, peak pressure and cavitated fraction at one journal state.
    Sfd(sfd::Args),
    /// Stability of one input speed: motion class, Lyapunov spectrum, Floquet multipliers (JSON).
    Stability(stability::Args),
    /// The study: forward and backward speed sweeps of several damper variants side by side, recorded,
    /// with the motion classes, chaotic and bistable ranges, bifurcation events and maxima printed.
    Study(study::StudyArgs),
    /// Forward and backward speed sweeps of one damper variant, recorded.
    Sweep(study::OneSweepArgs),
    /// Linearised natural frequencies, damping ratios and critical speeds (Campbell table).
    Modes(modes::Args),
    /// A stability map: studies over the values of one configuration key (motion class, λ1, max|μ|, PPV,
    /// transmitted force, bistability over value × speed), recorded; `--shard I/N` runs one shard.
    Map(map::MapArgs),
    /// Merge the shards of a map (gearsfd map --shard I/N) into the recording the unsharded map writes.
    Merge(map::MergeArgs),
}

/// How a command ended (errors are separate: exit 1, or 2 for usage).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Everything finished.
    Complete,
    /// Finished, but some points failed (recorded as failed).
    FailedPoints,
    /// Interrupted by the user (Ctrl-C); what finished is kept.
    Interrupted,
}

/// A usage error found after parsing (a flag value out of range): exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Params(a) => params::main(a),
        Command::Run(a) => run::main(a),
        Command::Sfd(a) => sfd::main(a),
        Command::Stability(a) => stability::main(a),
        Command::Study(a) => study::main_study(a),
        Command::Sweep(a) => study::main_sweep(a),
        Command::Modes(a) => modes::main(a),
        Command::Map(a) => map::main_map(a),
        Command::Merge(a) => map::main_merge(a),
    };
    match result {
        Ok(Outcome::Complete) => ExitCode::SUCCESS,
        Ok(Outcome::FailedPoints) => ExitCode::from(3),
        Ok(Outcome::Interrupted) => ExitCode::from(130),
        Err(e) if output::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gearsfd: error: {}", gearsfd::record::chain_text(e.chain().map(ToString::to_string)));
            if e.downcast_ref::<Usage>().is_some() { ExitCode::from(2) } else { ExitCode::FAILURE }
        }
    }
}
