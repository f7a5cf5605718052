//! `gearsfd-analyze summary FILE [--json] [--strict]`.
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
    /// Exit 1 when a stored `/sweep` differs from the one recomputed from the cases.
    #[arg(long)]
    pub strict: bool,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    let opts = ScanOptions { points: true, quiet: a.common.quiet, ..Default::default() };
    let s = scan(&a.common.file, &opts, &mut |_| Ok(()))?;
    let sum = summary::summarize(&s);
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&sum)?)?;
    } else {
        write!(out, "{}", summary::render_text(&sum))?;
    }
    let differing: Vec<&str> =
        sum.sweeps.iter().filter(|c| c.agrees == Some(false)).map(|c| c.damper.as_str()).collect();
    for d in &differing {
        eprintln!(
            "warning: {}: the stored /sweep of damper {d} differs from the one recomputed from the cases",
            s.path.display()
        );
    }
    let warnings: Vec<String> = if a.json { s.warnings() } else { Vec::new() };
    let code = super::finish_status(s.status, &warnings);
    Ok(if a.strict && !differing.is_empty() { 1 } else { code })
}
