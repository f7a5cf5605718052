//! `gearsfd` — the producer: simulates the two-stage gear transmission on squeeze-film dampers.
//!
//! Thin CLI (house style §9): parsing here, one module per subcommand, results on stdout, diagnostics on
//! stderr, and `main` alone decides the exit code (2 for usage errors, 1 for failures).

mod case_args;
mod params;
mod run;
mod sfd;
mod stability;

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
    /// Print the complete default configuration (TOML); edit it and pass it back with --config.
    Params(params::Args),
    /// Simulate one input speed and print a JSON summary.
    Run(run::Args),
    /// Squeeze-film damper helper: film force, peak pressure and cavitated fraction at one journal state.
    Sfd(sfd::Args),
    /// Stability of one input speed: motion class, Lyapunov spectrum, Floquet multipliers (JSON).
    Stability(stability::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Params(a) => params::main(a),
        Command::Run(a) => run::main(a),
        Command::Sfd(a) => sfd::main(a),
        Command::Stability(a) => stability::main(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gearsfd: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
