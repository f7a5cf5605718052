//! `gearsfd-analyze classify FILE [--json]`.
use std::io::Write;

use gearsfd_analyze::classify::classify_all;
use gearsfd_analyze::{ScanOptions, scan};

/// Arguments of `classify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Exit 1 when a recomputed class disagrees with the recorded one.
    #[arg(long)]
    pub strict: bool,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    let opts = ScanOptions { quiet: a.common.quiet, ..Default::default() };
    let s = scan(&a.common.file, &opts, &mut |_| Ok(()))?;
    let rows = classify_all(&s);
    let disagreements: Vec<_> = rows.iter().filter(|r| r.recorded_class.is_some() && !r.agrees).collect();
    if a.json {
        let doc = serde_json::json!({
            "path": s.path.display().to_string(),
            "status": s.status.label(),
            "cases": rows,
            "disagreements": disagreements.iter().map(|r| r.case_id).collect::<Vec<_>>(),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        writeln!(
            out,
            "{:>5} {:<8} {:<9} {:>9}  {:<18} {:<18} {:<18} reason (recorded / recomputed)",
            "id", "damper", "direction", "rpm", "recorded", "recomputed", "basis"
        )?;
        let show = |c: &Option<String>, n: Option<u32>| match (c, n) {
            (Some(c), Some(n)) => format!("{c} (n = {n})"),
            (Some(c), None) => c.clone(),
            (None, _) => "–".into(),
        };
        for r in &rows {
            writeln!(
                out,
                "{:>5} {:<8} {:<9} {:>9.1}  {:<18} {:<18} {:<18} {}",
                r.case_id,
                r.damper,
                r.direction,
                r.speed_rpm,
                show(&r.recorded_class, r.recorded_period_n),
                show(&r.class, r.period_n),
                r.basis,
                match &r.recorded_reason {
                    Some(rec) if *rec != r.reason => format!("{rec} / {}", r.reason),
                    _ => r.reason.clone(),
                }
            )?;
        }
        if disagreements.is_empty() {
            writeln!(out, "recomputed classes agree with the recorded ones ({} cases)", rows.len())?;
        } else {
            writeln!(out, "{} disagreements:", disagreements.len())?;
            for r in &disagreements {
                writeln!(
                    out,
                    "  case {} at {} rpm: recorded {}, recomputed {} ({})",
                    r.case_id,
                    r.speed_rpm,
                    show(&r.recorded_class, r.recorded_period_n),
                    show(&r.class, r.period_n),
                    r.reason
                )?;
            }
        }
    }
    let code = super::finish_status(s.status, &s.warnings());
    Ok(if a.strict && !disagreements.is_empty() { 1 } else { code })
}
