//! `gearsfd-analyze spectrum FILE (--case ID | --rpm N --damper D --direction R) [--coord x1_m]`.
use std::io::Write;

use gearsfd_analyze::cases::Keep;
use gearsfd_analyze::spectrum::{DEFAULT_PEAKS, case_spectrum};
use gearsfd_analyze::{AnalyzeError, ScanOptions, scan};

/// Arguments of `spectrum`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
    #[command(flatten)]
    pub select: super::SelectArgs,
    /// Coordinate (state name).
    #[arg(long, default_value = "x1_m")]
    pub coord: String,
    /// Peaks listed.
    #[arg(long, default_value_t = DEFAULT_PEAKS, allow_negative_numbers = true,
          value_parser = clap::builder::TypedValueParser::map(clap::value_parser!(u64).range(0..=100_000), |n| n as usize))]
    pub peaks: usize,
    /// Print JSON instead of text (with the whole spectrum).
    #[arg(long)]
    pub json: bool,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    let coord = super::coordinate(&a.coord)?;
    let sel = a.select.selector();
    let opts = ScanOptions { rows: Keep::Matching(sel.clone()), quiet: a.common.quiet, ..Default::default() };
    let mut spectra = Vec::new();
    let mut failures = Vec::new();
    let s = scan(&a.common.file, &opts, &mut |c| {
        if sel.matches(c) {
            match case_spectrum(c, coord, a.peaks) {
                Ok(sp) => spectra.push(sp),
                Err(e) => failures.push((c.id(), e)),
            }
        }
        Ok(())
    })?;
    let case = sel.resolve(&s.path, &s.cases)?;
    let Some(sp) = spectra.into_iter().find(|x| x.case_id == case.id()) else {
        let why =
            failures.into_iter().find(|f| f.0 == case.id()).map_or_else(|| "no spectrum".to_owned(), |f| f.1);
        return Err(AnalyzeError::data(&s.path, why).into());
    };
    if a.json {
        let mut doc = serde_json::to_value(&sp)?;
        doc["frequency_hz"] = serde_json::to_value(&sp.spectrum.frequency_hz)?;
        doc["amplitude"] = serde_json::to_value(&sp.spectrum.amplitude)?;
        doc["status"] = s.status.label().into();
        writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        let (scale, unit) = if sp.coordinate.ends_with("_m") { (1e6, "µm") } else { (1.0, "m/s") };
        writeln!(
            out,
            "case {} ({} rpm, damper {}, direction {}), {}: {} samples, dt = {:.6e} s",
            sp.case_id, sp.speed_rpm, sp.damper, sp.direction, sp.coordinate, sp.samples, sp.dt_s
        )?;
        writeln!(out, "window      {}", sp.window_reason)?;
        writeln!(
            out,
            "resolution  {:.6} Hz = 1 / ({:.6} periods × T = {:.6e} s)",
            sp.resolution_hz, sp.recorded_periods, sp.system_period_s
        )?;
        writeln!(
            out,
            "mesh        stage 1 {:.4} Hz, stage 2 {:.4} Hz",
            sp.mesh_frequency_stage1_hz, sp.mesh_frequency_stage2_hz
        )?;
        writeln!(
            out,
            "{:>14} {:>14} {:>10} {:>10} {:>8}",
            "f (Hz)",
            format!("A ({unit})"),
            "× fm1",
            "× fm2",
            "δ (bins)"
        )?;
        for p in &sp.peaks {
            writeln!(
                out,
                "{:>14.4} {:>14.6e} {:>10.4} {:>10.4} {:>8.3}",
                p.frequency_hz,
                p.amplitude * scale,
                p.order_stage1,
                p.order_stage2,
                p.offset_bins
            )?;
        }
    }
    Ok(super::finish_status(s.status, &s.warnings()))
}
