//! `gearsfd-analyze report FILE --out DIR`.
use std::io::Write;
use std::path::PathBuf;

use gearsfd_analyze::figures::build::PlotOptions;
use gearsfd_analyze::report::report;

/// Arguments of `report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
    /// Output directory (created); the report is DIR/index.html.
    #[arg(long)]
    pub out: PathBuf,
    /// Coordinate of the figures (state name).
    #[arg(long, default_value = "x1_m")]
    pub coord: String,
    /// Speeds of the per-case figures (repeat).
    #[arg(long)]
    pub rpm: Vec<f64>,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    let opts =
        // report reclassifies every case from its stroboscopic points: keep them
        PlotOptions {
            coord: super::coordinate(&a.coord)?,
            speeds: a.rpm.clone(),
            quiet: a.common.quiet,
            keep_sections: true,
        };
    let r = report(&a.common.file, &a.out, &opts)?;
    writeln!(out, "{} ({} figures)", r.index.display(), r.figures)?;
    Ok(super::finish_status(r.status, &r.warnings))
}
