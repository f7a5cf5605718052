//! The arguments that select a configuration and a case, shared by the commands.
use crate::Usage;
use anyhow::Context;
use gearsfd::config::{ConfigToml, MAX_CONFIG_BYTES, RunConfig, check_speed_rpm, presets};
use gearsfd::vocab::DamperKind;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Configuration: a file or an embedded preset.
#[derive(Debug, Clone, clap::Args)]
pub struct ConfigArgs {
    /// Run configuration (TOML); default: the command's preset (`rich` for `study` and `map`, `default`
    /// for the others).
    #[arg(long, conflicts_with = "preset")]
    pub config: Option<PathBuf>,
    /// Embedded preset (`gearsfd params --preset NAME` prints it): default (the documented set),
    /// as_printed (the seed's printed Eq. (8) signs), rich (a searched set with the seed's chaotic and
    /// bistable ranges; the default of `study` and `map`).
    #[arg(long)]
    pub preset: Option<String>,
}

/// Read a configuration file, refusing one larger than any configuration (e.g. `/dev/zero`).
fn read_config(p: &Path) -> anyhow::Result<String> {
    let file = std::fs::File::open(p).with_context(|| format!("reading {}", p.display()))?;
    let mut bytes = Vec::new();
    file.take(MAX_CONFIG_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("reading {}", p.display()))?;
    if bytes.len() > MAX_CONFIG_BYTES {
        anyhow::bail!(
            "--config {}: more than {MAX_CONFIG_BYTES} bytes; a configuration is about 6 kB (`gearsfd params` \
             prints one)",
            p.display()
        );
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "--config {}: not UTF-8 text (invalid byte at offset {}); a configuration is TOML text",
            p.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

impl ConfigArgs {
    /// The configuration as written (read, not yet range-checked: edits from flags come first, then
    /// [`Self::validate`]), and the preset name it came from.
    pub fn load(&self, default_preset: &str) -> anyhow::Result<(ConfigToml, Option<String>)> {
        match (&self.config, &self.preset) {
            (Some(p), _) => {
                let text = read_config(p)?;
                let t = ConfigToml::from_toml_str(&text).with_context(|| format!("in {}", p.display()))?;
                Ok((t, None))
            }
            (None, preset) => {
                let name = preset.as_deref().unwrap_or(default_preset);
                let t = presets::toml(name).map_err(|e| Usage(e.to_string()))?;
                Ok((t, Some(name.to_string())))
            }
        }
    }

    /// Validate the configuration that will run (after the flags' edits); errors name the file.
    pub fn validate(&self, t: ConfigToml) -> anyhow::Result<RunConfig> {
        if !t.mesh.damping_in_backlash {
            eprintln!("gearsfd: warning: {DISCONTINUOUS}");
        }
        match &self.config {
            Some(p) => RunConfig::from_toml(t).with_context(|| format!("in {}", p.display())),
            None => Ok(RunConfig::from_toml(t)?),
        }
    }
}

/// Speed, configuration and damper choice of one case.
#[derive(Debug, clap::Args)]
pub struct CaseArgs {
    /// Input shaft speed (rpm), in (0, 1e6].
    #[arg(long, allow_hyphen_values = true)]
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
        Ok((speed, self.config.validate(t)?, preset))
    }
}

/// The command line of the run for the recording: the program by its name, not its install path
/// (recordings travel between machines).
pub fn command_line() -> String {
    std::iter::once("gearsfd".to_string()).chain(arguments()).collect::<Vec<_>>().join(" ")
}

/// The arguments after the program name, each rendered lossily (an argument that is not UTF-8, e.g. a
/// file name in another encoding, is recorded with U+FFFD in place of its invalid bytes; the run itself
/// uses the exact bytes).
pub fn arguments() -> impl Iterator<Item = String> {
    std::env::args_os().skip(1).map(|a| a.to_string_lossy().into_owned())
}

/// What `mesh.damping_in_backlash = false` does to the analyses.
pub const DISCONTINUOUS: &str = "mesh.damping_in_backlash = false switches the mesh damping off where the teeth \
     separate: the vector field jumps there, and shooting, Floquet multipliers and Lyapunov exponents, which \
     need a smooth flow (no saltation matrices are applied), can be wrong without a sign";

/// `stability`, `study`, `sweep`, `map` and `run --stability` refuse a discontinuous vector field unless
/// `--allow-discontinuous` (exit 2).
pub fn refuse_discontinuous(damping_in_backlash: bool, allow: bool, command: &str) -> Result<(), Usage> {
    if damping_in_backlash || allow {
        return Ok(());
    }
    Err(Usage(format!(
        "{DISCONTINUOUS}; `gearsfd {command}` computes them: pass --allow-discontinuous to run it anyway, or set \
         mesh.damping_in_backlash = true"
    )))
}

/// The start-up estimate of one case (`run`, `stability`) and its heartbeat, if it is above a few seconds.
pub fn announce_case(
    cfg: &gearsfd::config::RunConfig,
    speed_rpm: f64,
    stability: Option<gearsfd::case::cost::StabilityWork>,
) -> Option<crate::progress::Heartbeat> {
    let o = &cfg.output;
    let span = o.window_periods.max(o.recorded_periods).max(if stability.is_some() { 200 } else { 1 });
    let c = gearsfd::case::cost::case_cost(cfg, speed_rpm, cfg.damper, span, stability).ok()?;
    let film = match (cfg.damper, cfg.sfd.mode) {
        (gearsfd::vocab::DamperKind::Sfd, gearsfd::sfd::EvaluatorMode::Exact) => {
            format!(
                ", the film solved by FEM at every call: ≈ {:.2} ms each",
                cfg.sfd.mesh_cost().solve_s * 1e3
            )
        }
        _ => String::new(),
    };
    let detail = format!("{:.2e} RK4 steps at {} rpm{film}", c.steps, gearsfd::config::fmt_value(speed_rpm));
    crate::progress::Heartbeat::announce("this case", c.seconds, &detail)
}

/// The start-up estimate of a study, sweep or map (`plan` on `threads` threads), if it is above a few
/// seconds; its progress is the per-point progress of the command.
pub fn announce_plan(
    cfg: &gearsfd::config::RunConfig,
    plan: &gearsfd::results::plan::Plan,
    threads: usize,
    what: &str,
) {
    let st = &cfg.study;
    let span = st.window_periods.max(st.recorded_periods).max(st.poincare_points);
    // With lyapunov = "auto" the QR spectrum is priced at every point: an upper bound, as most points
    // of a study are certified stable orbits that run none.
    let qr = st.lyapunov != gearsfd::config::LyapunovMode::Never;
    let work = qr.then_some(gearsfd::case::cost::StabilityWork {
        settle_periods: st.lyapunov_settle_periods,
        periods: st.lyapunov_periods,
        exponents: st.lyapunov_exponents as usize,
        max_period: st.max_period,
    });
    let mut total = 0.0;
    for c in &plan.cases {
        let damper = plan.chains[c.chain as usize].damper;
        match gearsfd::case::cost::case_cost(cfg, c.speed_rpm, damper, span, work) {
            Ok(cost) => total += cost.seconds,
            Err(_) => return,
        }
    }
    let per_thread = total / threads.max(1) as f64;
    if per_thread > crate::progress::NOTICE_S {
        eprintln!(
            "gearsfd: {what} of {}: estimated ≈ {} on {} ({} of work on one core; the transients and the Lyapunov \
             spectra are priced in full, so a continued study usually takes less)",
            crate::study::counted(plan.cases.len(), "point"),
            crate::progress::duration(per_thread),
            crate::study::counted(threads, "thread"),
            crate::progress::duration(total),
        );
    }
}
