//! Stability analysis of periodically forced (or autonomous) systems, generic over [`crate::integrate`]'s traits.
//!
//! Layers follow the house style (problem, method, state, driver, observer separate):
//! - [`tangent`]: the variational system `y' = f(t, y)`, `Φ' = J(t, y) Φ` (seed Eqs. (29)–(31)) as an
//!   `OdeSystem` any stepper can integrate, and the flow map `(y(T), Φ(T))`;
//! - [`qr`]: Householder QR with a positive diagonal (Golub–Van Loan, *Matrix Computations*, 4th ed., §5.2);
//! - [`lyapunov`]: the Lyapunov spectrum by repeated QR re-orthonormalisation (Benettin et al., Meccanica 15
//!   (1980) 9–30; seed §3.1, Eqs. (24)–(34)) for flows and for discrete maps;
//! - [`floquet`]: monodromy matrices (seed §3.2, Eqs. (35)–(36)), multipliers and their classification;
//! - [`shooting`]: periodic orbits of period `nT` by damped Newton shooting, with Floquet multipliers;
//! - [`branch`]: pseudo-arclength continuation of those orbits in a parameter, bifurcations located along
//!   the branch, branch switching at period doublings;
//! - [`poincare`]: stroboscopic and hyperplane Poincaré sections as integration observers;
//! - [`classify`]: motion classification (period-n, quasi-periodic, chaotic) from section points;
//! - [`spectrum`]: peak-to-peak values, FFT (Cooley–Tukey radix-2 + Bluestein) and amplitude spectra;
//! - [`reference`](mod@reference): systems with known answers (Lorenz, Hénon, linear, damped Mathieu, Stuart–Landau,
//!   Duffing, logistic map) shared by tests and benchmarks.
//!
//! Nothing here names a particular model: every function takes an `OdeSystem`/`Jacobian` implementation.
//! Times and rates are in the system's own time unit; callers convert (e.g. multiply by ωn for 1/s).

pub mod branch;
pub mod classify;
pub mod floquet;
pub mod lyapunov;
pub mod poincare;
pub mod qr;
pub mod reference;
pub mod shooting;
pub mod spectrum;
pub mod tangent;

pub use branch::{
    Advance, Bifurcation, BifurcationType, Branch, BranchError, BranchOrigin, BranchPoint, BranchSettings,
    BranchStop, ContinuationState, Heading, ParameterFamily, TestFunctions, advance, follow_branches,
    run_branch, start_branch, switch_at_period_doubling,
};
pub use classify::{ClassifySettings, LambdaEstimate, MotionReport, classify_motion};
pub use floquet::{Monodromy, MultiplierOptions, Multipliers, Stability, classify_multipliers, monodromy};
pub use lyapunov::{
    DiscreteMap, LyapunovRun, LyapunovSample, LyapunovSettings, LyapunovSpectrum, MapLyapunovSettings,
    lyapunov_map, lyapunov_spectrum,
};
pub use poincare::{
    Direction, Hyperplane, SectionPoint, Stroboscopic, TransientEnd, TransientReport, TransientSettings,
    run_transient, run_transient_to, stroboscopic_points,
};
pub use qr::HouseholderQr;
pub use shooting::{
    FloquetResult, PeriodicOrbit, SAME_ORBIT_TOL, ShootingAttempt, ShootingSettings, ShootingStop,
    find_periodic_orbit, minimal_period, shoot_period,
};
pub use spectrum::{Fft, Spectrum, Window, amplitude_spectrum, dft, peak_to_peak};
pub use tangent::{Flow, Tangent, tangent_flow};

use crate::integrate::{
    Dopri5, EvalError, IntegrateError, Limits, Observer, OdeSystem, Outcome, Rk4, State, Stats, Tolerances,
    integrate,
};

/// Errors of the analysis layer. Each variant carries the numbers needed to diagnose it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// The integration failed.
    #[error("integration failed: {0}")]
    Integrate(#[from] IntegrateError),
    /// A system or map evaluation failed outside an integration.
    #[error("evaluation failed: {0}")]
    Eval(#[from] EvalError),
    /// An invalid setting.
    #[error("invalid analysis setting {field} = {value}: {allowed}")]
    InvalidSetting { field: &'static str, value: f64, allowed: &'static str },
    /// A vector or matrix has the wrong size.
    #[error("{what} has {found} entries, expected {expected}")]
    DimensionMismatch { what: &'static str, expected: usize, found: usize },
    /// The tangent frame lost rank: the QR diagonal entry of `column` is zero or not finite.
    #[error("tangent frame degenerate at t = {t}: R[{column},{column}] = {value}")]
    DegenerateFrame { t: f64, column: usize, value: f64 },
    /// The eigenvalue iteration (real Schur form) did not converge.
    #[error("eigenvalues of a {dim}×{dim} matrix did not converge")]
    Eigenvalues { dim: usize },
    /// Too few samples for the requested analysis.
    #[error("{what}: {found} samples, at least {needed} needed")]
    TooFewSamples { what: &'static str, needed: usize, found: usize },
    /// A non-finite input value.
    #[error("non-finite {what} at index {index}: {value}")]
    NonFinite { what: &'static str, index: usize, value: f64 },
}

/// Which integrator the analysis uses for the (tangent) system, and its settings.
///
/// The analysis builds the stepper itself because the tangent system's dimension (`n + n·k + 1`) is
/// its business, not the caller's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Fixed-step classical RK4 with an integer number of steps per *period* of the analysis (the
    /// re-orthonormalisation interval for Lyapunov exponents, the system period `T` for Floquet and shooting),
    /// so period boundaries are step boundaries (docs/outputs.md).
    Rk4 {
        /// Steps per period (≥ 1).
        steps_per_period: u32,
    },
    /// Adaptive Dormand–Prince 5(4) (seed §3.1: abstol = reltol = 1e-8).
    Dopri5 {
        /// Tolerances (applied to the base state and, unless `base_error_only`, to the tangent frame).
        /// The frame is orthonormal at the start of each Lyapunov interval, but a contracting column shrinks
        /// by `e^(λΔt)` within it; `abstol` then bounds its relative accuracy (choose `abstol ≪ e^(λ_min Δt)`).
        tol: Tolerances,
        /// Largest step (`f64::INFINITY` for none).
        max_step: f64,
        /// Measure the local error on the base state only (cheaper). Then nothing controls the accuracy of
        /// Φ: e.g. a linear system integrated from the zero state takes huge steps and a wrong monodromy.
        base_error_only: bool,
    },
}

impl Default for Integrator {
    /// Dormand–Prince with the seed's tolerances (seed §3.1).
    fn default() -> Self {
        Self::Dopri5 { tol: Tolerances::default(), max_step: f64::INFINITY, base_error_only: false }
    }
}

/// A concrete stepper built from an [`Integrator`].
// One stepper per analysis call, never stored in bulk: the size difference does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub(crate) enum AnyStepper {
    Rk4(Rk4),
    /// The stepper, and whether a previous call proposed a step size to start from.
    Dopri5(Dopri5, bool),
}

impl AnyStepper {
    /// A stepper of dimension `dim`; `period` fixes RK4's step; with `base_error_only`, the first `n_err`
    /// components enter Dopri5's error norm.
    pub(crate) fn new(
        integrator: &Integrator,
        dim: usize,
        period: f64,
        n_err: usize,
    ) -> Result<Self, AnalysisError> {
        Ok(match *integrator {
            Integrator::Rk4 { steps_per_period } => {
                Self::Rk4(Rk4::with_steps_per_period(dim, period, steps_per_period)?)
            }
            Integrator::Dopri5 { tol, max_step, base_error_only } => {
                if max_step.is_nan() || max_step <= 0.0 {
                    return Err(AnalysisError::InvalidSetting {
                        field: "max_step",
                        value: max_step,
                        allowed: "> 0 (INFINITY for none)",
                    });
                }
                let n_err = if base_error_only { n_err } else { dim };
                Self::Dopri5(
                    Dopri5::new(dim, tol)?.with_max_step(max_step).with_error_components(n_err),
                    false,
                )
            }
        })
    }

    /// Integrate to `t_end` with the driver loop. Dormand–Prince restarts from the step size its controller
    /// proposed at the end of the previous call (analyses integrate interval by interval), instead of
    /// re-running the initial-step heuristic every interval.
    pub(crate) fn advance<S, O>(
        &mut self,
        sys: &mut S,
        state: &mut State,
        t_end: f64,
        limits: &Limits,
        observer: &mut O,
    ) -> Result<Outcome, IntegrateError>
    where
        S: OdeSystem + ?Sized,
        O: Observer + ?Sized,
    {
        match self {
            Self::Rk4(s) => integrate(sys, s, state, t_end, limits, observer),
            Self::Dopri5(s, started) => {
                let h = s.next_step();
                if *started && h.is_finite() && h > 0.0 {
                    s.set_initial_step(h);
                }
                *started = true;
                integrate(sys, s, state, t_end, limits, observer)
            }
        }
    }
}

/// Add `b` into `a`.
pub(crate) fn add_stats(a: &mut Stats, b: &Stats) {
    a.accepted += b.accepted;
    a.rejected += b.rejected;
    a.rhs_evals += b.rhs_evals;
}

/// Check that a positive finite setting is valid.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, AnalysisError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(AnalysisError::InvalidSetting { field, value, allowed: "finite and > 0" })
    }
}

/// Check a slice for non-finite values.
pub(crate) fn check_finite(what: &'static str, x: &[f64]) -> Result<(), AnalysisError> {
    match x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(AnalysisError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}

/// Euclidean norm.
pub(crate) fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}
