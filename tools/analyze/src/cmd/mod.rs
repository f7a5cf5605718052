//! One module per subcommand.

pub mod classify;
pub mod export;
pub mod lyapunov_data;
pub mod plot;
pub mod report;
pub mod spectrum;
pub mod summary;
pub mod verify;

use std::io::Write;
use std::path::PathBuf;

use gearsfd_analyze::Status;
use gearsfd_analyze::select::Selector;

/// The subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Producer, configuration, cases, topics and status of a recording (and the sweep table of a study).
    Summary(summary::Args),
    /// Check every message against its schema and the file's structure; verdict and exit code.
    Verify(verify::Args),
    /// Amplitude spectrum of a stored history (and a waterfall over a study with --out).
    Spectrum(spectrum::Args),
    /// Motion class recomputed from the stored Poincaré points and exponents, compared with the producer's.
    Classify(classify::Args),
    /// Largest Lyapunov exponent from a stored scalar history (Rosenstein 1993, Kantz 1994).
    LyapunovData(lyapunov_data::Args),
    /// Figures (PNG and SVG) into a directory.
    Plot(plot::Args),
    /// One self-contained index.html with the figures, tables and configuration.
    Report(report::Args),
    /// One row per case (CSV or JSON), or a case's history.
    Export(export::Args),
}

/// Run a subcommand; returns the exit code.
pub fn run(c: Command, out: &mut dyn Write) -> anyhow::Result<u8> {
    match c {
        Command::Summary(a) => summary::main(a, out),
        Command::Verify(a) => verify::main(a, out),
        Command::Spectrum(a) => spectrum::main(a, out),
        Command::Classify(a) => classify::main(a, out),
        Command::LyapunovData(a) => lyapunov_data::main(a, out),
        Command::Plot(a) => plot::main(a, out),
        Command::Report(a) => report::main(a, out),
        Command::Export(a) => export::main(a, out),
    }
}

/// Flags shared by the commands that read a recording.
#[derive(Debug, Clone, clap::Args)]
pub struct Common {
    /// The recording (MCAP).
    pub file: PathBuf,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// `--case ID`, or `--rpm N --damper D --direction R`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SelectArgs {
    /// Case id.
    #[arg(long, conflicts_with_all = ["rpm"], allow_negative_numbers = true,
          value_parser = clap::value_parser!(u32).range(0..=i64::from(u32::MAX)))]
    pub case: Option<u32>,
    /// Speed in rpm.
    #[arg(long)]
    pub rpm: Option<f64>,
    /// Damper variant: sfd, none, linear.
    #[arg(long)]
    pub damper: Option<String>,
    /// Sweep direction: forward, backward, none.
    #[arg(long)]
    pub direction: Option<String>,
}

impl SelectArgs {
    /// As a selector.
    pub fn selector(&self) -> Selector {
        Selector {
            case: self.case,
            rpm: self.rpm,
            damper: self.damper.clone(),
            direction: self.direction.clone(),
        }
    }
}

/// Print the warnings of a recovered input on stderr and return its exit code.
pub fn finish_status(status: Status, warnings: &[String]) -> u8 {
    for w in warnings {
        eprintln!("warning: {w}");
    }
    if status != Status::Complete {
        eprintln!("note: the input is {}; results cover what it holds", status.label());
    }
    status.exit_code()
}

/// A state name given with `--coord`, as an index.
pub fn coordinate(name: &str) -> anyhow::Result<usize> {
    gearsfd_analyze::cases::state_index(name).ok_or_else(|| {
        anyhow::anyhow!(
            "--coord {name:?}: not a state name (one of {})",
            gearsfd::record::STATE_NAMES.join(", ")
        )
    })
}
