//! `gearsfd-analyze plot FILE --out DIR [--coord x1_m] [--rpm N …]`.
use std::io::Write;
use std::path::PathBuf;

use gearsfd_analyze::figures::build::{PlotOptions, plot};

/// Arguments of `plot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    /// Coordinate of the bifurcation diagram, spectra and histories (state name).
    #[arg(long, default_value = "x1_m")]
    pub coord: String,
    /// Speeds of the per-case figures (repeat; default: lowest, middle, highest).
    #[arg(long)]
    pub rpm: Vec<f64>,
}

pub fn main(a: Args, out: &mut dyn Write) -> anyhow::Result<u8> {
    let opts = PlotOptions {
        coord: super::coordinate(&a.coord)?,
        speeds: a.rpm.clone(),
        quiet: a.common.quiet,
        ..Default::default()
    };
    let r = plot(&a.common.file, &a.out, &opts)?;
    for f in &r.figures {
        writeln!(out, "{}\t{}\t{}", f.name, f.png.display(), f.svg.display())?;
    }
    for (name, why) in &r.skipped {
        eprintln!("not drawn: {name}: {why}");
    }
    Ok(super::finish_status(r.status, &r.warnings))
}
