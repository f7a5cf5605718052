//! `gearsfd-analyze summary FILE [--json]`.
use std::io::Write;

use gearsfd_analyze::{ScanOptions, scan, summary};

/// Arguments of `summary`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    let opts = ScanOptions { quiet: a.common.quiet, ..Default::default() };
    let s = scan(&a.common.file, &opts, &mut |_| Ok(()))?;
    let sum = summary::summarize(&s);
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&sum)?)?;
    } else {
        write!(out, "{}", summary::render_text(&sum))?;
    }
    let warnings: Vec<String> = if a.json { s.warnings() } else { Vec::new() };
    Ok(super::finish_status(s.status, &warnings))
}
