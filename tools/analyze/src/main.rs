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
    let mut out = Stdout(std::io::stdout().lock());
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
            eprintln!("gearsfd-analyze: {}", gearsfd::record::chain_text(e.chain().map(ToString::to_string)));
            ExitCode::from(1)
        }
    }
}

/// Standard output whose write errors name the stream (`writing stdout: No space left on device`), with
/// the error kind kept (a closed pipe is still recognised).
struct Stdout<'a>(std::io::StdoutLock<'a>);

impl Stdout<'_> {
    fn named(e: std::io::Error) -> std::io::Error {
        std::io::Error::new(e.kind(), format!("writing stdout: {e}"))
    }
}

impl Write for Stdout<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf).map_err(Self::named)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush().map_err(Self::named)
    }
}
