//! `gearsfd-analyze export FILE --format csv|json [--history (--case ID | --rpm N …)]`.
use std::io::Write;

use gearsfd_analyze::cases::Keep;
use gearsfd_analyze::export::{csv, history_csv, row};
use gearsfd_analyze::{ScanOptions, scan};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Comma-separated values, header first.
    Csv,
    /// A JSON array of objects.
    Json,
}

/// Arguments of `export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
    /// Format.
    #[arg(long, value_enum)]
    pub format: Format,
    /// Export the state history of the selected case instead of one row per case.
    #[arg(long)]
    pub history: bool,
    #[command(flatten)]
    pub select: super::SelectArgs,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    if !a.history {
        let opts = ScanOptions { quiet: a.common.quiet, ..Default::default() };
        let s = scan(&a.common.file, &opts, &mut |_| Ok(()))?;
        let rows: Vec<_> = s.cases.iter().map(row).collect();
        match a.format {
            Format::Csv => write!(out, "{}", csv(&rows))?,
            Format::Json => writeln!(out, "{}", serde_json::to_string_pretty(&rows)?)?,
        }
        return Ok(super::finish_status(s.status, &s.warnings()));
    }
    let sel = a.select.selector();
    let opts = ScanOptions { rows: Keep::Matching(sel.clone()), quiet: a.common.quiet, ..Default::default() };
    let mut kept = Vec::new();
    let s = scan(&a.common.file, &opts, &mut |c| {
        if sel.matches(c) {
            kept.push(c.clone());
        }
        Ok(())
    })?;
    let case = sel.resolve(&s.path, &s.cases)?;
    if let Some(c) = kept.iter().find(|k| k.id() == case.id()) {
        match a.format {
            Format::Csv => write!(out, "{}", history_csv(c))?,
            Format::Json => {
                let t: Vec<f64> =
                    (0..c.rows.len()).map(|i| c.history.t0_s + i as f64 * c.history.dt_s).collect();
                let doc = serde_json::json!({
                    "case_id": c.id(), "speed_rpm": c.speed_rpm(), "state_names": gearsfd::record::STATE_NAMES,
                    "t_s": t, "rows": c.rows,
                });
                writeln!(out, "{}", serde_json::to_string(&doc)?)?;
            }
        }
    }
    Ok(super::finish_status(s.status, &s.warnings()))
}
