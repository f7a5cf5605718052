//! `gearsfd-analyze verify FILE [--json]`.
use std::io::Write;

use gearsfd_analyze::verify;

/// Arguments of `verify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    let r = verify::verify(&a.common.file, a.common.quiet)?;
    for n in &r.notes {
        eprintln!("note: {n}");
    }
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&r)?)?;
    } else {
        for (topic, n) in &r.messages_per_topic {
            writeln!(out, "{topic}\t{n}")?;
        }
        writeln!(out, "total\t{}", r.messages)?;
        for p in &r.problems {
            eprintln!("problem: {p}");
        }
        if r.problem_count > r.problems.len() {
            eprintln!("problem: … and {} more", r.problem_count - r.problems.len());
        }
        writeln!(out, "{}: {}", r.path, r.verdict.label())?;
    }
    Ok(r.verdict.exit_code())
}
