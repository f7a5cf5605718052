//! `gearsfd-analyze lyapunov-data FILE (--case ID | --rpm N --damper D --direction R) [--coord x1_m]`.
use std::io::Write;

use gearsfd_analyze::cases::Keep;
use gearsfd_analyze::datalyap::{self, DataLyapError};
use gearsfd_analyze::{AnalyzeError, ScanOptions, scan};

/// Arguments of `lyapunov-data`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
    #[command(flatten)]
    pub select: super::SelectArgs,
    /// Coordinate (state name).
    #[arg(long, default_value = "x1_m")]
    pub coord: String,
    /// Print JSON instead of text (with the divergence curves).
    #[arg(long)]
    pub json: bool,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    let coord = super::coordinate(&a.coord)?;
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
    let Some(c) = kept.iter().find(|k| k.id() == case.id()) else {
        return Err(AnalyzeError::data(&s.path, "the selected case was not kept").into());
    };
    if !c.history.uniform {
        return Err(AnalyzeError::data(
            &s.path,
            format!("case {}: the /state blocks are not equally spaced", c.id()),
        )
        .into());
    }
    let x = c.column(coord);
    let r = match datalyap::estimate(&x, c.history.dt_s) {
        Ok(r) => r,
        Err(DataLyapError::TooShort { found, needed }) => {
            return Err(AnalyzeError::data(
                &s.path,
                format!(
                    "case {} ({} rpm) has a history of {found} samples; a data-driven λ1 needs at least {needed} \
                     (record a longer history at this speed with the producer's --history-at flag)",
                    c.id(),
                    c.speed_rpm()
                ),
            )
            .into());
        }
        Err(e) => return Err(AnalyzeError::data(&s.path, format!("case {}: {e}", c.id())).into()),
    };
    let model = c.lambda_max_1_s();
    if a.json {
        let doc = serde_json::json!({
            "case_id": c.id(), "speed_rpm": c.speed_rpm(), "coordinate": a.coord,
            "status": s.status.label(), "result": r, "verdict": r.verdict(), "model_lambda_max_1_s": model,
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        let e = &r.embedding;
        writeln!(
            out,
            "case {} ({} rpm, damper {}, direction {}), {}: {} samples, dt = {:.6e} s",
            c.id(),
            c.speed_rpm(),
            c.damper(),
            c.direction(),
            a.coord,
            r.samples,
            r.dt_s
        )?;
        writeln!(out, "delay        {} samples ({})", e.delay, e.delay_method)?;
        writeln!(
            out,
            "dimension    {} (false nearest neighbours {:?})",
            e.dim,
            e.fnn_share.iter().map(|v| format!("{:.3}", v)).collect::<Vec<_>>()
        )?;
        writeln!(out, "Theiler      {} samples (mean period)", e.theiler)?;
        writeln!(
            out,
            "attractor    size {:.4} (standardised units); pairs closer than {:.1e} × size excluded; Kantz radius {} × size",
            e.attractor_size,
            datalyap::MIN_DISTANCE_FRACTION,
            datalyap::KANTZ_RADIUS_FRACTION
        )?;
        for est in [&r.rosenstein, &r.kantz] {
            match est {
                Some(est) => writeln!(
                    out,
                    "{:<12} λ1 = {:.6} 1/s ({:.6} per sample), fit steps {}..={} ({}), {} pairs",
                    est.method,
                    est.lambda_1_s,
                    est.lambda_per_sample,
                    est.fit_start,
                    est.fit_end,
                    if est.plateau { "plateau of the local slope" } else { "no plateau: whole curve" },
                    est.pairs
                )?,
                None => writeln!(out, "{:<12} not applicable (periodic): no valid neighbour pairs", "")?,
            }
        }
        writeln!(
            out,
            "model        λ1 = {}",
            model.map_or_else(|| "not recorded".to_owned(), |v| format!("{v:.6} 1/s (/stability/lyapunov)"))
        )?;
        writeln!(out, "data-driven  {}", r.verdict())?;
    }
    Ok(super::finish_status(s.status, &s.warnings()))
}
