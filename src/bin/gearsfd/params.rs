//! `gearsfd params`.
use gearsfd::config::RunConfig;

/// Arguments of `gearsfd params`.
#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn main(_a: Args) -> anyhow::Result<()> {
    print!("{}", RunConfig::default().to_toml());
    Ok(())
}
