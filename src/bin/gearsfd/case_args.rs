//! The arguments that select a configuration and a case, shared by the commands.
use crate::Usage;
use anyhow::Context;
use gearsfd::config::{ConfigToml, DamperKind, RunConfig, check_speed_rpm, presets};
use std::path::PathBuf;

/// Configuration: a file or an embedded preset.
#[derive(Debug, Clone, clap::Args)]
pub struct ConfigArgs {
    /// Run configuration (TOML); default: the embedded set (`gearsfd params`).
    #[arg(long, conflicts_with = "preset")]
    pub config: Option<PathBuf>,
    /// Embedded preset (`gearsfd params --preset NAME` prints it): default, as_printed.
    #[arg(long)]
    pub preset: Option<String>,
}

impl ConfigArgs {
    /// The configuration as text, and the preset name it came from.
    pub fn load(&self, default_preset: &str) -> anyhow::Result<(ConfigToml, Option<String>)> {
        match (&self.config, &self.preset) {
            (Some(p), _) => {
                let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
                let cfg = RunConfig::from_toml_str(&text).with_context(|| format!("in {}", p.display()))?;
                Ok((cfg.toml, None))
            }
            (None, preset) => {
                let name = preset.as_deref().unwrap_or(default_preset);
                let t = presets::toml(name).map_err(|e| Usage(e.to_string()))?;
                Ok((t, Some(name.to_string())))
            }
        }
    }
}

/// Speed, configuration and damper choice of one case.
#[derive(Debug, clap::Args)]
pub struct CaseArgs {
    /// Input shaft speed (rpm).
    #[arg(long, allow_negative_numbers = true)]
    pub rpm: f64,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// No film force at the dampers (the squirrel cages remain).
    #[arg(long)]
    pub no_sfd: bool,
}

impl CaseArgs {
    /// The validated speed and the configuration with `edit` and `--no-sfd` folded in (so that the
    /// resolved configuration alone reproduces the case), and the preset name.
    pub fn resolve(
        &self,
        edit: impl FnOnce(&mut ConfigToml) -> anyhow::Result<()>,
    ) -> anyhow::Result<(f64, RunConfig, Option<String>)> {
        let speed = check_speed_rpm("--rpm", self.rpm).map_err(|e| Usage(e.to_string()))?;
        let (mut t, preset) = self.config.load("default")?;
        edit(&mut t)?;
        if self.no_sfd {
            t.supports.damper = DamperKind::None;
        }
        Ok((speed, RunConfig::from_toml(t)?, preset))
    }
}

/// The command line of the run for the recording: the program by its name, not its install path
/// (recordings travel between machines).
pub fn command_line() -> String {
    std::iter::once("gearsfd".to_string()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ")
}
