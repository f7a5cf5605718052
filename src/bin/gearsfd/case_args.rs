//! The arguments that select a case, shared by `run` and `stability`.
use anyhow::Context;
use gearsfd::config::{ConfigToml, DamperKind, RunConfig, check_speed_rpm};
use std::path::PathBuf;

/// Speed, configuration and damper choice of one case.
#[derive(Debug, clap::Args)]
pub struct CaseArgs {
    /// Input shaft speed (rpm).
    #[arg(long, allow_negative_numbers = true)]
    pub rpm: f64,
    /// Run configuration (TOML); default: the embedded set (`gearsfd params`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// No film force at the dampers (the squirrel cages remain).
    #[arg(long)]
    pub no_sfd: bool,
}

/// Read a configuration file, or the embedded default.
pub fn load_config(path: Option<&PathBuf>) -> anyhow::Result<RunConfig> {
    match path {
        None => Ok(RunConfig::default()),
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            RunConfig::from_toml_str(&text).with_context(|| format!("in {}", p.display()))
        }
    }
}

impl CaseArgs {
    /// The validated speed and the configuration with `edit` and `--no-sfd` folded in, so that the resolved
    /// configuration alone reproduces the case.
    pub fn resolve(
        &self,
        edit: impl FnOnce(&mut ConfigToml) -> anyhow::Result<()>,
    ) -> anyhow::Result<(f64, RunConfig)> {
        let speed = check_speed_rpm("--rpm", self.rpm)?;
        let mut t = load_config(self.config.as_ref())?.toml;
        edit(&mut t)?;
        if self.no_sfd {
            t.supports.damper = DamperKind::None;
        }
        Ok((speed, RunConfig::from_toml(t)?))
    }
}
