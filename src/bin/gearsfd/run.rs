//! `gearsfd run`.
use anyhow::Context;
use gearsfd::config::{InitialState, RunConfig, check_speed_rpm};
use gearsfd::sweep::case::Setup;
use gearsfd::sweep::{NoSink, run_case};
use std::path::PathBuf;

/// Arguments of `gearsfd run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input shaft speed (rpm).
    #[arg(long, allow_negative_numbers = true)]
    pub rpm: f64,
    /// Run configuration (TOML); default: the embedded set (`gearsfd params`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// No film force at the dampers (the squirrel cages remain).
    #[arg(long)]
    pub no_sfd: bool,
    /// System periods analysed after the transient (overrides output.periods).
    #[arg(long)]
    pub periods: Option<u32>,
    /// Start from the seed's initial state (0.1 in every dimensionless component) instead of the static one.
    #[arg(long)]
    pub seed_initial: bool,
}

pub fn load_config(path: Option<&PathBuf>) -> anyhow::Result<RunConfig> {
    match path {
        None => Ok(RunConfig::default()),
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            RunConfig::from_toml_str(&text).with_context(|| format!("in {}", p.display()))
        }
    }
}

pub fn main(a: Args) -> anyhow::Result<()> {
    let speed = check_speed_rpm("--rpm", a.rpm)?;
    let mut cfg = load_config(a.config.as_ref())?;
    if let Some(p) = a.periods {
        anyhow::ensure!(p >= 1, "--periods = {p}: must be ≥ 1");
        cfg.output.periods = p;
    }
    if a.seed_initial {
        cfg.integrator.initial_state = InitialState::Seed;
    }
    let setup = Setup::new(&cfg)?;
    let r = run_case(&cfg, &setup, speed, !a.no_sfd, None, &mut NoSink)?;
    println!("{}", serde_json::to_string_pretty(&r.summary)?);
    Ok(())
}
