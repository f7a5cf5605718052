//! `gearsfd params`.
use crate::Outcome;
use crate::output::print_text;
use gearsfd::config::presets;

/// Arguments of `gearsfd params`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print an embedded preset instead of the default set.
    #[arg(long, default_value = "default")]
    pub preset: String,
}

pub fn main(a: Args) -> anyhow::Result<Outcome> {
    let cfg = presets::get(&a.preset).map_err(|e| crate::Usage(e.to_string()))?;
    print_text(&cfg.to_toml())?;
    Ok(Outcome::Complete)
}
