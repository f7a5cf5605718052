//! The one driver loop (house style §1: limits, NaN checks and observers live here, not in steppers).

use super::{IntegrateError, Observer, OdeSystem, State, Stepper};

/// Limits of one integration call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Maximum number of accepted steps.
    pub max_steps: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self { max_steps: 100_000_000 }
    }
}

/// Why an integration ended normally.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// `t_end` was reached.
    ReachedEnd,
    /// The observer asked to stop.
    Observer,
}

/// Work done by one integration call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected step attempts.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
}

/// Normal end of an integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Why it stopped.
    pub reason: StopReason,
    /// Work done.
    pub stats: Stats,
}

/// Integrate `sys` from `state` to `t_end` with `stepper`, calling `observer` after each accepted step.
///
/// The stepper is (re)initialised from `state` first, so the caller may modify the state between calls.
/// On error the state holds the last accepted step.
pub fn integrate<S, M, O>(
    sys: &mut S,
    stepper: &mut M,
    state: &mut State,
    t_end: f64,
    limits: &Limits,
    observer: &mut O,
) -> Result<Outcome, IntegrateError>
where
    S: OdeSystem + ?Sized,
    M: Stepper<S>,
    O: Observer + ?Sized,
{
    if state.y.len() != sys.dim() {
        return Err(IntegrateError::DimensionMismatch { expected: sys.dim(), found: state.y.len() });
    }
    if !t_end.is_finite() {
        return Err(IntegrateError::InvalidSetting { field: "t_end", value: t_end, allowed: "finite" });
    }
    let mut stats = Stats { rhs_evals: u64::from(stepper.init(sys, state)?), ..Stats::default() };
    while state.t < t_end {
        if stats.accepted >= limits.max_steps {
            return Err(IntegrateError::StepLimit {
                t: state.t,
                steps: stats.accepted,
                max_steps: limits.max_steps,
            });
        }
        let info = stepper.step(sys, state, t_end)?;
        stats.accepted += 1;
        stats.rejected += u64::from(info.rejected);
        stats.rhs_evals += u64::from(info.rhs_evals);
        if let Some((index, &value)) = state.y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(IntegrateError::NonFiniteState { t: state.t, index, value });
        }
        if observer.on_step(&info, state, stepper).is_break() {
            return Ok(Outcome { reason: StopReason::Observer, stats });
        }
    }
    Ok(Outcome { reason: StopReason::ReachedEnd, stats })
}
