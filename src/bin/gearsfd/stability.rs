//! `gearsfd stability`.
use crate::case_args::CaseArgs;
use gearsfd::sweep::{Setup, StabilityOptions, analyse};

/// Arguments of `gearsfd stability`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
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
    anyhow::ensure!(a.lyapunov_periods >= 1, "--lyapunov-periods = 0: must be ≥ 1");
    if let Some(k) = a.exponents {
        anyhow::ensure!((1..=16).contains(&k), "--exponents = {k}: must be in 1…16");
    }
    anyhow::ensure!((1..=64).contains(&a.max_period), "--max-period = {}: must be in 1…64", a.max_period);
    let (speed, cfg) = a.case.resolve(|_| Ok(()))?;
    let setup = Setup::new(&cfg)?;
    let opts = StabilityOptions {
        lyapunov_periods: a.lyapunov_periods,
        exponents: a.exponents,
        max_period: a.max_period,
        ..StabilityOptions::default()
    };
    let r = analyse(&cfg, &setup, speed, true, &opts)?;
    println!("{}", serde_json::to_string_pretty(&r)?);
    Ok(())
}
