//! What a case will cost, estimated before anything is built: the RK4 steps it integrates (transient,
//! analysis span, and for the stability analysis the tangent integration of the Lyapunov spectrum and the
//! shooting of period-n orbits) times per-step costs from the benchmarks of the README's performance table
//! (the 2-core development machine; see each constant). A start-up line and progress on stderr follow from it
//! for any run it puts above a few seconds (`sfd.mode = "exact"`, a huge `steps_per_period`, a large map).
//!
//! The estimate is an upper bound in its transient (the settle test usually ends it earlier) and a rough
//! one for `dopri5`, whose step count follows its tolerances: it is priced as the RK4 step count.

use super::{CaseError, Setup};
use crate::config::RunConfig;
use crate::sfd::EvaluatorMode;
use crate::vocab::DamperKind;

/// One RK4 step of the 16-state gear model without film (s): one system period at 8000 rpm, 79 steps,
/// takes 20.7 µs (the README's benchmark table, `cargo bench --bench integrate`).
pub const STEP_S: f64 = 0.26e-6;

/// The fast film tables of both dampers, per RK4 step (s, on top of [`STEP_S`]): one period with two SFDs
/// takes 0.25 ms at 8000 rpm (79 steps).
pub const FAST_FILM_STEP_S: f64 = 2.9e-6;

/// Estimated FEM solves (`SfdParams::mesh_cost`) per RK4 step with `sfd.mode = "exact"`: 4 stages × 2
/// dampers = 8 calls, each cheaper than the mesh's cost estimate. Measured: `gearsfd run --rpm 8000` of the
/// default set in exact mode, release build, 30.3 s for 10 981 RK4 steps at an estimated 0.51 ms per solve,
/// 5.4 estimated solves per step.
pub const FILM_CALLS_PER_STEP: f64 = 5.4;

/// The tangent integration of one Lyapunov exponent, per RK4 step (s): 16 exponents over 1000 + 1000
/// periods at 8000 rpm without film take 0.53 s, 3.35 µs per step of which 0.26 µs is the state's.
pub const TANGENT_STEP_S_PER_EXPONENT: f64 = 0.19e-6;

/// One RK4 step of the state and its 16 variational directions for a monodromy matrix (s, on top of the
/// film's cost): one monodromy matrix at 8000 rpm without film takes 1.0 ms (79 steps).
pub const MONODROMY_STEP_S: f64 = 12.7e-6;

/// Shooting: Newton iterations assumed per period multiple tried (each one monodromy matrix of n periods).
pub const SHOOTING_ITERATIONS: f64 = 4.0;

/// An estimate of one case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaseCost {
    /// RK4 steps of the state (transient and span; stability: the Lyapunov and shooting periods too).
    pub steps: f64,
    /// Estimated wall time on one core (s).
    pub seconds: f64,
}

/// The stability analysis to price: Lyapunov settle and accumulation periods, exponents, largest period
/// multiple tried by shooting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StabilityWork {
    /// Settling periods of the spectrum.
    pub settle_periods: u32,
    /// Accumulated periods of the spectrum.
    pub periods: u32,
    /// Exponents computed.
    pub exponents: usize,
    /// Largest period multiple tried by shooting.
    pub max_period: u32,
}

/// Estimate one case of `cfg` at `speed_rpm` with `damper`: `span_periods` analysed after the transient,
/// and `stability` if the case is analysed. Uses only the linearised model (milliseconds).
pub fn case_cost(
    cfg: &RunConfig,
    speed_rpm: f64,
    damper: DamperKind,
    span_periods: u32,
    stability: Option<StabilityWork>,
) -> Result<CaseCost, CaseError> {
    let setup = Setup::modal(cfg, &[damper])?;
    let period_s = cfg.gears.system_period_s(speed_rpm);
    let n = f64::from(setup.rk4_steps_per_period(cfg, speed_rpm));
    let transient = (setup.transient_s(cfg) / period_s).ceil().max(2.0);
    let film_s = match (damper, cfg.sfd.mode) {
        (DamperKind::Sfd, EvaluatorMode::Fast) => FAST_FILM_STEP_S,
        (DamperKind::Sfd, EvaluatorMode::Exact) => FILM_CALLS_PER_STEP * cfg.sfd.mesh_cost().solve_s,
        _ => 0.0,
    };
    let step_s = STEP_S + film_s;
    let mut steps = (transient + f64::from(span_periods)) * n;
    let mut seconds = steps * step_s;
    if let Some(w) = stability {
        let lyapunov = f64::from(w.settle_periods) + f64::from(w.periods);
        let shooting: f64 = (1..=w.max_period).map(|p| SHOOTING_ITERATIONS * f64::from(p)).sum();
        let tangent = lyapunov * n;
        let variational = shooting * n;
        steps += tangent + variational;
        seconds += tangent * (step_s + TANGENT_STEP_S_PER_EXPONENT * w.exponents as f64)
            + variational * (film_s + MONODROMY_STEP_S);
    }
    Ok(CaseCost { steps, seconds })
}
