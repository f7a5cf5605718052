//! `gearsfd modes`: linearised natural frequencies and damping ratios, and the critical speeds where mesh
//! orders cross them (a Campbell table).
use crate::Outcome;
use crate::case_args::ConfigArgs;
use crate::output::{print_json, print_text};
use gearsfd::model::modes::natural_frequencies_hz;
use gearsfd::produce::convert;
use gearsfd::results::modes::critical_speeds;
use std::fmt::Write as _;

/// Arguments of `gearsfd modes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Mesh harmonics considered (1 = the mesh frequencies only).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=20), allow_negative_numbers = true)]
    pub orders: u32,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn main(a: Args) -> anyhow::Result<Outcome> {
    let cfg = a.config.validate(a.config.load("default")?.0)?;
    let g = &cfg.gears;
    let undamped = natural_frequencies_hz(g)?;
    // the same record a recording carries (`/modes`), so the table equals a reader's Campbell figure
    let recorded = convert::modes(&cfg, None)?;
    let modes = &recorded.modes;
    let w = &cfg.sweep;
    let crit = critical_speeds(&recorded, a.orders, w.speed_min_rpm, w.speed_max_rpm);
    if a.json {
        print_json(&serde_json::json!({
            "undamped_natural_frequencies_hz": undamped,
            "modes": modes,
            "critical_speeds": crit,
            "speed_range_rpm": [w.speed_min_rpm, w.speed_max_rpm],
        }))?;
        return Ok(Outcome::Complete);
    }
    let mut out = String::new();
    let _ = writeln!(out, "linearised modes (mean mesh stiffness, teeth in contact, no film force)");
    let _ = writeln!(out, "{:>4} {:>12} {:>10}", "mode", "f (Hz)", "ζ");
    for (i, m) in modes.iter().enumerate() {
        let _ = writeln!(out, "{:>4} {:>12.1} {:>10.4}", i, m.frequency_hz, m.damping_ratio);
    }
    let _ = writeln!(
        out,
        "\ncritical speeds in {:.0}…{:.0} rpm (order × mesh frequency = natural frequency)",
        w.speed_min_rpm, w.speed_max_rpm
    );
    let _ = writeln!(out, "{:>10} {:>5} {:>6} {:>12}", "rpm", "stage", "order", "mode f (Hz)");
    for c in &crit {
        let _ = writeln!(out, "{:>10.0} {:>5} {:>6} {:>12.1}", c.speed_rpm, c.stage, c.order, c.frequency_hz);
    }
    print_text(&out)?;
    Ok(Outcome::Complete)
}
