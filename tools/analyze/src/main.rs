//! `gearsfd-analyze`: reanalysis of gearsfd recordings. Thin CLI: parse, call one library function per
//! command, print, and choose the exit code here alone.
//!
//! Exit codes (all commands): 0 complete; 1 failure; 2 usage; 3 finished on a recovered (interrupted or
//! truncated) input; 130 interrupted by the user. A closed stdout pipe exits 0 silently.

mod cmd;

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

/// Reanalyse gearsfd recordings (MCAP) without re-simulating.
#[derive(Debug, Parser)]
#[command(name = "gearsfd-analyze", version, about)]
struct Cli {
    #[command(subcommand)]
    command: cmd::Command,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let _ = ctrlc::set_handler(|| {
        gearsfd_analyze::recording::INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst)
    });
    let mut out = std::io::stdout().lock();
    match cmd::run(cli.command, &mut out).and_then(|code| out.flush().map(|()| code).map_err(Into::into)) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            if let Some(io) = e.downcast_ref::<std::io::Error>()
                && io.kind() == std::io::ErrorKind::BrokenPipe
            {
                return ExitCode::SUCCESS;
            }
            if matches!(
                e.downcast_ref::<gearsfd_analyze::AnalyzeError>(),
                Some(gearsfd_analyze::AnalyzeError::Interrupted)
            ) {
                eprintln!("gearsfd-analyze: interrupted");
                return ExitCode::from(130);
            }
            eprintln!("gearsfd-analyze: {e:#}");
            ExitCode::from(1)
        }
    }
}
