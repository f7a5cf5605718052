//! Periodic orbits of period `nT` by damped Newton shooting, with their Floquet multipliers.
//!
//! Solve `G(y) = φ_{nT}(y) − y = 0` by Newton's method with Jacobian `∂G/∂y = M − I` (`M` the monodromy
//! matrix over `nT`), damped by backtracking on `‖G‖` (Armijo rule; Deuflhard, *Newton Methods for
//! Nonlinear Problems*, 2004, §3.1; Seydel, *Practical Bifurcation and Stability Analysis*, 3rd ed., §7.3 for
//! shooting). docs/outputs.md: periods `n = 1 … n_max` (default 8, not only powers of two) are tried in order and
//! the smallest that converges is reported. When none converges, the motion is reported as not periodic
//! ([`FloquetResult::NotPeriodic`]) — never with multipliers.
//!
//! Safeguard: the Newton iterates may not leave a ball of radius `trust_radius · extent` around the initial
//! guess (`extent` = size of the initial trajectory over `nT`). Shooting looks for the periodic orbit the
//! guess lies on, not for some distant unstable orbit (or equilibrium) of the same period.
//!
//! Forced (non-autonomous) systems only: an autonomous orbit needs a phase condition and the period as an
//! unknown (docs/outputs.md); for those use [`super::floquet::monodromy`] over the known period.

use nalgebra::{DMatrix, DVector};

use super::floquet::{Monodromy, MultiplierOptions, Multipliers, monodromy};
use super::{AnalysisError, Integrator, check_finite, norm, positive};
use crate::integrate::{Jacobian, Limits};

/// Settings of [`find_periodic_orbit`] and [`shoot_period`].
#[derive(Debug, Clone, PartialEq)]
pub struct ShootingSettings {
    /// System period `T` (docs/model.md, correction 5: the common period of both meshes, not `Tm1`).
    pub period: f64,
    /// Largest period multiple `n_max` tried (default 8, docs/outputs.md).
    pub max_periods: u32,
    /// Newton iterations per period multiple (default 12).
    pub max_iterations: u32,
    /// Converged when `‖G‖ ≤ abs_tol + rel_tol·extent` (defaults 1e-10 and 1e-8).
    pub abs_tol: f64,
    /// See `abs_tol`.
    pub rel_tol: f64,
    /// Step halvings of the line search (default 10).
    pub max_backtracks: u32,
    /// Iterates stay within `trust_radius · extent` of the initial guess (default 0.25).
    pub trust_radius: f64,
    /// Integrator (RK4's `steps_per_period` counts steps per `T`).
    pub integrator: Integrator,
    /// Step limit per integration call.
    pub limits: Limits,
    /// Classification options of the multipliers.
    pub multipliers: MultiplierOptions,
}

impl ShootingSettings {
    /// Defaults for a system of period `period` (see the field docs).
    pub fn new(period: f64) -> Self {
        Self {
            period,
            max_periods: 8,
            max_iterations: 12,
            abs_tol: 1e-10,
            rel_tol: 1e-8,
            max_backtracks: 10,
            trust_radius: 0.25,
            integrator: Integrator::default(),
            limits: Limits::default(),
            multipliers: MultiplierOptions::default(),
        }
    }
}

/// Why a Newton run for one period multiple stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ShootingStop {
    /// `‖G‖` below tolerance.
    Converged,
    /// Iteration limit reached.
    MaxIterations,
    /// No step length along the Newton direction decreased `‖G‖`.
    LineSearchFailed,
    /// `M − I` is singular to working precision.
    SingularJacobian,
    /// The Newton step left the trust region around the initial guess.
    LeftTrustRegion,
}

/// The outcome of Newton shooting for one period multiple `n`.
#[derive(Debug, Clone, PartialEq)]
pub struct ShootingAttempt {
    /// Period multiple.
    pub n: u32,
    /// Why it stopped.
    pub stop: ShootingStop,
    /// `stop == Converged`.
    pub converged: bool,
    /// Newton iterations done.
    pub iterations: u32,
    /// Final `‖G‖`.
    pub residual: f64,
    /// Final `‖G‖ / extent`.
    pub relative_residual: f64,
    /// Final iterate.
    pub y: Vec<f64>,
}

/// A converged periodic orbit with its multipliers.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicOrbit {
    /// Minimal period multiple `n` (the orbit has period `nT`).
    pub n: u32,
    /// Start time (phase of the orbit relative to the forcing).
    pub t0: f64,
    /// Point on the orbit at `t0`.
    pub y0: Vec<f64>,
    /// `‖φ_{nT}(y0) − y0‖`.
    pub residual: f64,
    /// `residual / extent` (extent = norm of the per-component range over the orbit).
    pub relative_residual: f64,
    /// Newton iterations of the converged run.
    pub iterations: u32,
    /// Monodromy over `nT` at the converged point.
    pub monodromy: Monodromy,
    /// Its multipliers, classified.
    pub multipliers: Multipliers,
    /// All runs, in order of `n`.
    pub attempts: Vec<ShootingAttempt>,
}

/// Result of the periodic-orbit search.
#[derive(Debug, Clone, PartialEq)]
pub enum FloquetResult {
    /// Shooting converged for period multiple `n` (the smallest that did).
    Periodic(Box<PeriodicOrbit>),
    /// No period `n ≤ n_max` converged: quasi-periodic, chaotic or not yet settled motion. No multipliers.
    NotPeriodic {
        /// Smallest final `‖G‖` over all attempts.
        best_residual: f64,
        /// Its relative value.
        best_relative_residual: f64,
        /// Period multiples tried.
        tried_periods: Vec<u32>,
        /// All runs.
        attempts: Vec<ShootingAttempt>,
    },
}

impl FloquetResult {
    /// The orbit, if periodic.
    pub fn orbit(&self) -> Option<&PeriodicOrbit> {
        match self {
            Self::Periodic(o) => Some(o),
            Self::NotPeriodic { .. } => None,
        }
    }
}

/// Try `n = 1 … max_periods` from `y_guess` at `t0`; return the smallest `n` that converges. A converged orbit
/// whose stroboscopic points already close after a divisor `d` of `n` is reported with its minimal period `d`
/// (and the monodromy over `dT`).
pub fn find_periodic_orbit<S: Jacobian + ?Sized>(
    sys: &mut S,
    t0: f64,
    y_guess: &[f64],
    settings: &ShootingSettings,
) -> Result<FloquetResult, AnalysisError> {
    if settings.max_periods == 0 {
        return Err(AnalysisError::InvalidSetting { field: "max_periods", value: 0.0, allowed: "≥ 1" });
    }
    let mut attempts = Vec::new();
    for n in 1..=settings.max_periods {
        let (attempt, mono) = shoot_period(sys, t0, y_guess, n, settings)?;
        attempts.push(attempt.clone());
        if let (true, Some(mono)) = (attempt.converged, mono) {
            // The orbit may have a smaller period d | n that Newton missed from this guess for d itself.
            let (n, y0, mono) = minimal_period(sys, t0, &attempt.y, n, mono, settings)?;
            let multipliers = Multipliers::of(&mono, &settings.multipliers)?;
            let extent = mono.extent.max(f64::MIN_POSITIVE);
            let residual = norm_diff(&mono.y_end, &y0);
            return Ok(FloquetResult::Periodic(Box::new(PeriodicOrbit {
                n,
                t0,
                y0,
                residual,
                relative_residual: residual / extent,
                iterations: attempt.iterations,
                monodromy: mono,
                multipliers,
                attempts,
            })));
        }
    }
    let best = attempts.iter().min_by(|a, b| a.residual.total_cmp(&b.residual));
    Ok(FloquetResult::NotPeriodic {
        best_residual: best.map_or(f64::NAN, |a| a.residual),
        best_relative_residual: best.map_or(f64::NAN, |a| a.relative_residual),
        tried_periods: (1..=settings.max_periods).collect(),
        attempts,
    })
}

fn norm_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// Two states of one orbit differ by at most this fraction of its extent ([`minimal_period`]): far above
/// the shooting tolerance (1e-8), far below the splitting of a period-2n orbit from its period-n parent
/// anywhere but at the doubling itself.
pub const SAME_ORBIT_TOL: f64 = 1e-6;

/// The minimal period of an orbit converged over `nT` at `y` (`mono` its monodromy over `nT`): the
/// smallest divisor `d` of `n` whose stroboscopic point `φ_dT(y)` returns to `y` — within the shooting
/// tolerance, or within [`SAME_ORBIT_TOL`]·extent when Newton for `dT` from `y` converges on a state within
/// that distance of `y` (a period-d orbit whose multipliers rotate by nearly 2π/(n/d) makes
/// I + M + … + M^(n/d−1) nearly singular, so Newton over nT stops short of the period-d orbit in that
/// direction). Returns `(d, state, monodromy over dT)`; `(n, y, mono)` when no divisor closes.
pub fn minimal_period<S: Jacobian + ?Sized>(
    sys: &mut S,
    t0: f64,
    y: &[f64],
    n: u32,
    mono: Monodromy,
    settings: &ShootingSettings,
) -> Result<(u32, Vec<f64>, Monodromy), AnalysisError> {
    let tol = settings.abs_tol + settings.rel_tol * mono.extent;
    let same = SAME_ORBIT_TOL * mono.extent;
    for d in (1..n).filter(|d| n.is_multiple_of(*d)) {
        let gap = norm_diff(&mono.strobe[d as usize], &mono.strobe[0]);
        if gap <= tol {
            let m = monodromy(sys, t0, y, settings.period, d, &settings.integrator, &settings.limits)?;
            return Ok((d, y.to_vec(), m));
        }
        if gap <= same {
            let (attempt, m) = shoot_period(sys, t0, y, d, settings)?;
            if let (true, Some(m)) = (attempt.converged, m)
                && norm_diff(&attempt.y, y) <= same
            {
                return Ok((d, attempt.y, m));
            }
        }
    }
    Ok((n, y.to_vec(), mono))
}

/// Damped Newton shooting for period `nT` from `y_guess` at `t0`. Returns the attempt and, when converged,
/// the monodromy matrix at the converged point. Integration failures at trial points count as rejected
/// steps (the line search halves the step); a failure at the initial guess is an error.
pub fn shoot_period<S: Jacobian + ?Sized>(
    sys: &mut S,
    t0: f64,
    y_guess: &[f64],
    n: u32,
    settings: &ShootingSettings,
) -> Result<(ShootingAttempt, Option<Monodromy>), AnalysisError> {
    let period = positive("period", settings.period)?;
    positive("trust_radius", settings.trust_radius)?;
    check_finite("initial guess", y_guess)?;
    let dim = y_guess.len();
    let flow =
        |sys: &mut S, y: &[f64]| monodromy(sys, t0, y, period, n, &settings.integrator, &settings.limits);
    let mut mono = flow(sys, y_guess)?;
    let extent0 = mono.extent;
    let radius = settings.trust_radius * extent0;
    let mut y = y_guess.to_vec();
    let mut g: Vec<f64> = mono.y_end.iter().zip(&y).map(|(a, b)| a - b).collect();
    let mut r = norm(&g);
    let mut iterations = 0;
    let stop = loop {
        let extent = mono.extent.max(f64::MIN_POSITIVE);
        if r <= settings.abs_tol + settings.rel_tol * extent {
            break ShootingStop::Converged;
        }
        if iterations == settings.max_iterations {
            break ShootingStop::MaxIterations;
        }
        iterations += 1;
        let a = &mono.phi - DMatrix::<f64>::identity(dim, dim);
        let rhs = -DVector::from_column_slice(&g);
        let Some(dy) = a.lu().solve(&rhs) else { break ShootingStop::SingularJacobian };
        if dy.iter().any(|v| !v.is_finite()) {
            break ShootingStop::SingularJacobian;
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        let mut outside = true;
        for _ in 0..=settings.max_backtracks {
            let y_try: Vec<f64> = y.iter().zip(dy.iter()).map(|(a, d)| a + alpha * d).collect();
            let dist = norm(&y_try.iter().zip(y_guess).map(|(a, b)| a - b).collect::<Vec<_>>());
            if dist <= radius {
                outside = false;
                if let Ok(m) = flow(sys, &y_try) {
                    let g_try: Vec<f64> = m.y_end.iter().zip(&y_try).map(|(a, b)| a - b).collect();
                    let r_try = norm(&g_try);
                    if r_try <= (1.0 - 1e-4 * alpha) * r {
                        accepted = Some((y_try, m, g_try, r_try));
                        break;
                    }
                }
            }
            alpha *= 0.5;
        }
        match accepted {
            Some((y_new, m, g_new, r_new)) => {
                y = y_new;
                mono = m;
                g = g_new;
                r = r_new;
            }
            None if outside => break ShootingStop::LeftTrustRegion,
            None => break ShootingStop::LineSearchFailed,
        }
    };
    let converged = stop == ShootingStop::Converged;
    let attempt = ShootingAttempt {
        n,
        stop,
        converged,
        iterations,
        residual: r,
        relative_residual: r / mono.extent.max(f64::MIN_POSITIVE),
        y,
    };
    Ok((attempt, converged.then_some(mono)))
}
