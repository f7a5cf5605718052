//! `gearsfd stability`.
use crate::case_args::CaseArgs;
use crate::output::print_json;
use crate::{Outcome, Usage};
use gearsfd::case::stability::{StabilityOptions, StabilityReport, analyse_case};
use gearsfd::case::{CaseSpec, Completion, Interrupt, NoSink, Setup, run_case};
use gearsfd::record::install_ctrl_c;

/// The longest Lyapunov accumulation `--lyapunov-periods` may ask for (as `study.lyapunov_periods`).
const MAX_LYAPUNOV_PERIODS: u32 = 1_000_000;

/// Arguments of `gearsfd stability`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// System periods accumulated for the Lyapunov spectrum (after as many settling periods), 1 … 1000000.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true)]
    pub lyapunov_periods: i64,
    /// Compute only the first k Lyapunov exponents (default: all 16).
    #[arg(long, allow_negative_numbers = true)]
    pub exponents: Option<i64>,
    /// Largest period multiple n tried by shooting.
    #[arg(long, default_value_t = 8, allow_negative_numbers = true)]
    pub max_period: i64,
    /// Run although `mesh.damping_in_backlash = false` makes the vector field discontinuous (shooting,
    /// Floquet multipliers and Lyapunov exponents may then be wrong).
    #[arg(long)]
    pub allow_discontinuous: bool,
}

pub fn main(a: Args) -> anyhow::Result<Outcome> {
    let Some(lyapunov_periods) =
        u32::try_from(a.lyapunov_periods).ok().filter(|p| (1..=MAX_LYAPUNOV_PERIODS).contains(p))
    else {
        return Err(Usage(format!(
            "--lyapunov-periods = {}: must be an integer in [1, {MAX_LYAPUNOV_PERIODS}]",
            a.lyapunov_periods
        ))
        .into());
    };
    let exponents = match a.exponents {
        Some(k) if !(1..=16).contains(&k) => {
            return Err(Usage(format!("--exponents = {k}: must be in 1…16")).into());
        }
        k => k.map(|k| k as usize),
    };
    if !(1..=16).contains(&a.max_period) {
        return Err(Usage(format!("--max-period = {}: must be in 1…16", a.max_period)).into());
    }
    let max_period = a.max_period as u32;
    let allow = a.allow_discontinuous;
    let (speed, cfg, _) = a.case.resolve(|t| {
        crate::case_args::refuse_discontinuous(t.mesh.damping_in_backlash, allow, "stability")?;
        Ok(())
    })?;
    // a speed the automatic step cannot resolve is a bad --rpm (exit 2), before the film tables are built
    Setup::check_speed_of(&cfg, speed).map_err(|e| Usage(e.to_string()))?;
    let work = gearsfd::case::cost::StabilityWork {
        settle_periods: lyapunov_periods,
        periods: lyapunov_periods,
        exponents: exponents.unwrap_or(16),
        max_period,
    };
    let _heartbeat = crate::case_args::announce_case(&cfg, speed, Some(work));
    let setup = Setup::new(&cfg)?;
    let mut spec = CaseSpec::single(&cfg, &setup, speed);
    spec.window.poincare_points = spec.window.poincare_points.max(200);
    let interrupt = Interrupt::from_flag(install_ctrl_c()?);
    let r = match run_case(&cfg, &setup, &spec, &mut NoSink, &interrupt)? {
        Completion::Done(r) => r,
        Completion::Interrupted => return Ok(Outcome::Interrupted),
    };
    let opts = StabilityOptions::single(lyapunov_periods, exponents, max_period);
    match analyse_case(&cfg, &setup, spec.damper, &r, None, &opts, &interrupt)? {
        Completion::Done(p) => {
            print_json(&StabilityReport::of(&cfg, &r, &p, max_period))?;
            Ok(Outcome::Complete)
        }
        Completion::Interrupted => Ok(Outcome::Interrupted),
    }
}
