//! The core of every point, generic over the system: a transient from τ = 0 that ends when successive
//! stroboscopic points repeat or at its cap (extended while unsettled, [`TransientSpec`]), then the clock
//! restarted at τ = 0 — the transient is a whole number of periods, so the phase is 0 again — and the
//! analysis span integrated with the caller's observer. [`super::run_case`] runs the gear model through it
//! and `sweep::continuation::ParametrisedChain` any periodically forced [`OdeSystem`] (the Duffing and
//! Mathieu continuation tests), so the reference tests exercise the product's path.

use super::{Completion, TransientSpec};
use crate::analysis::{AnalysisError, TransientEnd as StrobeEnd, TransientSettings, run_transient_to};
use crate::integrate::{IntegrateError, Limits, Observer, OdeSystem, State, Stats, Stepper, integrate};

/// How a transient ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientRun {
    /// Periods integrated.
    pub periods: u64,
    /// Periods added beyond the cap by the extension (0 when it settled).
    pub extended_periods: u64,
    /// Period multiple n of the repetition, when the points repeated.
    pub settle_n: Option<u32>,
    /// A stroboscopic point came within the spec's `orbit_tolerance` of the given orbit's state.
    pub on_orbit: bool,
    /// Integration work.
    pub stats: Stats,
}

/// An observer of the analysis span that can end it early.
pub trait SpanObserver: Observer {
    /// Asked after each integration call of the span: `false` ends the span (an interrupt or an output
    /// error the caller reads back from the observer).
    fn keep_going(&self) -> bool {
        true
    }
}

/// Why the core stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// The transient's settle test or integration failed.
    #[error(transparent)]
    Transient(AnalysisError),
    /// The span's integration failed.
    #[error(transparent)]
    Span(IntegrateError),
}

/// What the core did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreReport {
    /// The transient.
    pub transient: TransientRun,
    /// Integration work of the span.
    pub span_stats: Stats,
    /// The observer ended the span early ([`SpanObserver::keep_going`]).
    pub halted: bool,
}

fn add(a: &mut Stats, b: &Stats) {
    a.accepted += b.accepted;
    a.rejected += b.rejected;
    a.rhs_evals += b.rhs_evals;
}

/// The transient of `spec` from `state` (at τ = 0, forcing period `period`), with its extension: an
/// unsettled transient at its cap runs the settle test again, `cap_periods` at a time, up to
/// `extension × cap_periods`. With `orbit` (a continued stable orbit's state at phase 0) it ends also
/// when a stroboscopic point comes within `spec.orbit_tolerance` of it (`analysis::run_transient_to`).
/// `Interrupted` when `stop` answers true at a period boundary.
pub fn run_point_transient<S, M>(
    sys: &mut S,
    stepper: &mut M,
    state: &mut State,
    period: f64,
    spec: &TransientSpec,
    orbit: Option<&[f64]>,
    limits: &Limits,
    stop: &dyn Fn() -> bool,
) -> Result<Completion<TransientRun>, AnalysisError>
where
    S: OdeSystem + ?Sized,
    M: Stepper<S>,
{
    let mut settings = TransientSettings::new(period, spec.cap_periods.max(spec.min_periods));
    settings.min_periods = spec.min_periods;
    settings.rel_tol = spec.settle_tolerance;
    settings.abs_tol = spec.settle_tolerance;
    settings.max_n = spec.max_settle_n;
    settings.orbit_tol = spec.orbit_tolerance;
    let mut run = TransientRun {
        periods: 0,
        extended_periods: 0,
        settle_n: None,
        on_orbit: false,
        stats: Stats::default(),
    };
    loop {
        let report = run_transient_to(sys, stepper, state, &settings, orbit, limits, stop)?;
        run.periods += report.periods;
        add(&mut run.stats, &report.stats);
        match report.end {
            StrobeEnd::Settled { n } => {
                run.settle_n = Some(n as u32);
                run.extended_periods = 0;
                return Ok(Completion::Done(run));
            }
            StrobeEnd::OnOrbit => {
                run.on_orbit = true;
                run.extended_periods = 0;
                return Ok(Completion::Done(run));
            }
            StrobeEnd::Stopped => return Ok(Completion::Interrupted),
            StrobeEnd::MaxDuration => {
                let limit = spec.cap_periods.saturating_mul(u64::from(spec.extension.max(1)));
                if run.periods >= limit {
                    return Ok(Completion::Done(run));
                }
                // Extend: another run of the settle test, up to the extension limit.
                let more = (limit - run.periods).min(spec.cap_periods.max(1));
                run.extended_periods += more;
                settings.max_periods = more;
                settings.min_periods = spec.min_periods.min(more);
            }
        }
    }
}

/// The core of a point (module docs): the transient of `spec`, the clock restarted at τ = 0, then the span
/// integrated with `observer` through the times `stops` (increasing, from τ = 0; e.g. the window's start
/// and end), asking [`SpanObserver::keep_going`] after each.
#[allow(clippy::too_many_arguments)]
pub fn run_point_core<S, M, O>(
    sys: &mut S,
    stepper: &mut M,
    state: &mut State,
    period: f64,
    spec: &TransientSpec,
    orbit: Option<&[f64]>,
    stops: &[f64],
    limits: &Limits,
    observer: &mut O,
    stop: &dyn Fn() -> bool,
) -> Result<Completion<CoreReport>, CoreError>
where
    S: OdeSystem + ?Sized,
    M: Stepper<S>,
    O: SpanObserver,
{
    let transient = match run_point_transient(sys, stepper, state, period, spec, orbit, limits, stop)
        .map_err(CoreError::Transient)?
    {
        Completion::Done(t) => t,
        Completion::Interrupted => return Ok(Completion::Interrupted),
    };
    state.t = 0.0;
    let (span_stats, halted) = run_point_span(sys, stepper, state, stops, limits, observer)?;
    Ok(Completion::Done(CoreReport { transient, span_stats, halted }))
}

/// The span after a transient (the clock at τ = 0): integrate with `observer` through the times `stops`,
/// asking [`SpanObserver::keep_going`] after each. The integration work, and whether the observer ended
/// the span early.
pub fn run_point_span<S, M, O>(
    sys: &mut S,
    stepper: &mut M,
    state: &mut State,
    stops: &[f64],
    limits: &Limits,
    observer: &mut O,
) -> Result<(Stats, bool), CoreError>
where
    S: OdeSystem + ?Sized,
    M: Stepper<S>,
    O: SpanObserver,
{
    let mut stats = Stats::default();
    for &t in stops {
        if state.t < t {
            let out = integrate(sys, stepper, state, t, limits, observer).map_err(CoreError::Span)?;
            add(&mut stats, &out.stats);
        }
        if !observer.keep_going() {
            return Ok((stats, true));
        }
    }
    Ok((stats, false))
}
