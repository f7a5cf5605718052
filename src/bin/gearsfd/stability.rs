//! `gearsfd stability`.
use crate::run::load_config;
use gearsfd::config::check_speed_rpm;
use gearsfd::sweep::{Setup, StabilityOptions, analyse};
use std::path::PathBuf;

/// Arguments of `gearsfd stability`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input shaft speed (rpm).
    #[arg(long, allow_negative_numbers = true)]
    pub rpm: f64,
    /// Run configuration (TOML); default: the embedded set.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// No film force at the dampers.
    #[arg(long)]
    pub no_sfd: bool,
    /// System periods accumulated for the Lyapunov spectrum.
    #[arg(long, default_value_t = 1000)]
    pub lyapunov_periods: u32,
    /// Compute only the first k Lyapunov exponents (default: all 16).
    #[arg(long)]
    pub exponents: Option<usize>,
    /// Largest period multiple n tried by shooting.
    #[arg(long, default_value_t = 8)]
    pub max_period: u32,
}

pub fn main(a: Args) -> anyhow::Result<()> {
    let speed = check_speed_rpm("--rpm", a.rpm)?;
    anyhow::ensure!(a.lyapunov_periods >= 1, "--lyapunov-periods = 0: must be ≥ 1");
    if let Some(k) = a.exponents {
        anyhow::ensure!((1..=16).contains(&k), "--exponents = {k}: must be in 1…16");
    }
    anyhow::ensure!((1..=64).contains(&a.max_period), "--max-period = {}: must be in 1…64", a.max_period);
    let cfg = load_config(a.config.as_ref())?;
    let setup = Setup::new(&cfg)?;
    let opts = StabilityOptions {
        lyapunov_periods: a.lyapunov_periods,
        exponents: a.exponents,
        max_period: a.max_period,
        ..StabilityOptions::default()
    };
    let r = analyse(&cfg, &setup, speed, !a.no_sfd, &opts)?;
    println!("{}", serde_json::to_string_pretty(&r)?);
    Ok(())
}
