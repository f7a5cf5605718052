//! Stability of a finished case (seed §3): motion class from its stroboscopic points, Floquet multipliers
//! of the attractor's periodic orbit (shooting) and of a continued orbit family, Lyapunov exponents with
//! adaptive extension (seed §3.1), and the seed's steady-state monodromy (seed §3.2) for comparison.
//!
//! [`point_stability`] is generic over any periodically forced [`Jacobian`] system (the continuation tests
//! run it on Duffing and Mathieu oscillators); [`analyse_case`] applies it to a finished gear case and
//! converts to SI units.
//!
//! Decisions, in order:
//! 1. The stroboscopic set is classified without λ ([`classify_motion`]): exact repetition with period n, a
//!    finite set (at most half as many clusters as points) or a continuum.
//! 2. Shooting for the attractor's orbit tries only the n the points suggest — all n ≤ `max_period` only
//!    when the set is finite — from the case's end state (Newton from a point on the attractor).
//! 3. The family orbit is the previous point's family orbit continued by shooting with the same n (kept
//!    while Newton converges, stable or not); without one, the attractor's orbit starts a new family.
//! 4. Lyapunov exponents. With `lyapunov = "auto"`, a point whose attractor is a *certified* stable orbit
//!    — shooting converged (residual below the shooting tolerance), |μ|max ≤ `certify_max_modulus`, and the
//!    window's last stroboscopic point within [`CERTIFY_RETURN_TOL`] (relative to the state's norm) of the
//!    orbit's state — takes its exponents from its multipliers, λ_i = ln|μ_i|/(nT) (the Lyapunov exponents
//!    of a periodic orbit are its Floquet exponents' real parts: Oseledets 1968; Parker & Chua, *Practical
//!    Numerical Algorithms for Chaotic Systems*, 1989, §3.2), a complex pair giving both members its
//!    modulus, and runs no tangent integration (`method = floquet`). Every other point runs the QR
//!    spectrum (`method = qr`): it starts on the attractor's orbit when it converged stable, else from the
//!    end state; whenever the first estimate gives λ1 > 0 the accumulation doubles until two successive
//!    estimates agree within `agreement` or `max_periods` are reached (a strongly non-normal tangent map
//!    needs long runs before a positive estimate can be trusted).
//! 5. The class follows from this evidence by the rule that readers share
//!    ([`crate::results::class::decide`]): chaotic only if λ1 > max(2 × spread, floor) **and** the section
//!    is a strange set; quasi-periodic when it is a continuum and λ1 ≈ 0 within the same bound.

use super::{CaseError, CaseResult, Completion, Interrupt, Setup};
use crate::analysis::{
    AnalysisError, FloquetResult as Shot, Integrator, LyapunovRun, LyapunovSettings, MultiplierOptions,
    Multipliers, ShootingSettings, Stability, classify_motion, find_periodic_orbit, minimal_period,
    monodromy, shoot_period,
};
use crate::config::{LyapunovMode, RunConfig};
use crate::integrate::{Jacobian, Limits};
use crate::model::DIM;
use crate::results::class::{ClassRule, Motion, classify_evidence, decide};
use crate::results::point::FamilySeed;
use crate::vocab::{DamperKind, ExponentMethod, MotionClass};
use serde::Serialize;

/// Lyapunov settings of a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LyapunovOptions {
    /// Number of exponents (1 … dim).
    pub exponents: usize,
    /// Settling periods of the tangent frame.
    pub settle_periods: u32,
    /// Accumulated periods of the first estimate.
    pub periods: u32,
    /// Largest accumulation of the extension (= `periods` for none).
    pub max_periods: u32,
    /// Relative agreement of two successive λ1 estimates that ends the extension.
    pub agreement: f64,
    /// Points kept in the convergence history.
    pub history_points: u32,
    /// `lyapunov = "auto"`: the largest |μ| of a stable orbit whose multipliers give the exponents
    /// (`None`: the QR spectrum at every point, `"always"`).
    pub certify_max_modulus: Option<f64>,
}

/// A certified orbit's state and the window's last stroboscopic point differ by at most this fraction of
/// the state's Euclidean norm (`lyapunov = "auto"`, module docs).
pub const CERTIFY_RETURN_TOL: f64 = 1e-6;

/// What to compute for a finished case.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityOptions {
    /// Lyapunov exponents (None = skip).
    pub lyapunov: Option<LyapunovOptions>,
    /// Largest period multiple n tried by shooting.
    pub max_period: u32,
    /// The class decision's thresholds (chaos floor in 1/(the system's time unit)).
    pub rule: ClassRule,
    /// Newton settings (period, integrator and limits are filled in per case).
    pub newton_iterations: u32,
    /// Step halvings of Newton's line search.
    pub newton_backtracks: u32,
}

impl StabilityOptions {
    /// The single-case analysis of `gearsfd stability` / `run --stability`: `exponents` exponents (16 by
    /// default) over `periods` accumulated periods after as many settling periods, no extension.
    pub fn single(periods: u32, exponents: Option<usize>, max_period: u32) -> Self {
        let p = periods.max(1);
        Self {
            lyapunov: Some(LyapunovOptions {
                exponents: exponents.unwrap_or(DIM),
                settle_periods: p,
                periods: p,
                max_periods: p,
                agreement: 0.1,
                history_points: 100,
                certify_max_modulus: None,
            }),
            max_period,
            rule: ClassRule::single(),
            newton_iterations: 12,
            newton_backtracks: 10,
        }
    }

    /// The per-point analysis of a study (`[study]` keys), with the chaos floor converted from 1/s to the
    /// model's time unit by `time_scale_s` (= 1/ωn).
    pub fn study(cfg: &RunConfig, time_scale_s: f64) -> Self {
        let s = &cfg.study;
        Self {
            lyapunov: (s.lyapunov != LyapunovMode::Never).then_some(LyapunovOptions {
                exponents: s.lyapunov_exponents as usize,
                settle_periods: s.lyapunov_settle_periods,
                periods: s.lyapunov_periods,
                max_periods: s.lyapunov_max_periods,
                agreement: s.lyapunov_agreement,
                history_points: 100,
                certify_max_modulus: (s.lyapunov == LyapunovMode::Auto)
                    .then_some(s.lyapunov_certify_max_modulus),
            }),
            max_period: s.max_period,
            rule: ClassRule::study(cfg, time_scale_s),
            newton_iterations: 12,
            newton_backtracks: 6,
        }
    }
}

/// A converged periodic orbit with its multipliers.
#[derive(Debug, Clone, PartialEq)]
pub struct Orbit {
    /// Period multiple n (the orbit has period nT).
    pub n: u32,
    /// Point on the orbit at phase 0.
    pub y0: Vec<f64>,
    /// Floquet multipliers of the monodromy over nT.
    pub multipliers: Multipliers,
    /// ‖φ_nT(y0) − y0‖.
    pub residual: f64,
    /// Residual relative to the orbit's size.
    pub relative_residual: f64,
    /// Newton iterations.
    pub iterations: u32,
    /// ∫ tr J dt over nT along the orbit (Liouville: ln|det M|).
    pub trace_integral: f64,
}

impl Orbit {
    /// The seed that continues this orbit, found at `param`, at the next parameter value.
    pub fn seed(&self, param: f64) -> FamilySeed {
        FamilySeed { param, n: self.n, y0: self.y0.clone() }
    }
}

/// The orbit family at a point.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// The orbit.
    pub orbit: Orbit,
    /// Continued from the previous point's family (`false`: a new family started from the attractor).
    pub continued: bool,
}

/// The seed's steady-state monodromy (seed §3.2): Φ(nT) from the end state, not a converged orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// Period multiple n (the class's period for periodic motion, 1 otherwise).
    pub n: u32,
    /// Multipliers.
    pub multipliers: Multipliers,
    /// Return residual ‖φ_nT(y) − y‖.
    pub residual: f64,
    /// Residual relative to the trajectory's size.
    pub relative_residual: f64,
    /// Whether the motion is periodic (otherwise these are not multipliers of an orbit and never used for
    /// events).
    pub periodic_orbit: bool,
}

/// Lyapunov exponents of a point, in 1/(the system's time unit).
#[derive(Debug, Clone, PartialEq)]
pub struct Exponents {
    /// How they were obtained; a [`ExponentMethod::Floquet`] spectrum has no spread, history, settling or
    /// accumulation (those fields are empty or zero and are not recorded).
    pub method: ExponentMethod,
    /// The certified orbit's period multiple n ([`ExponentMethod::Floquet`] only).
    pub period_n: Option<u32>,
    /// Exponents, descending.
    pub values: Vec<f64>,
    /// Spread of each (max − min of its running estimate over the last half of the history: a full range;
    /// empty for [`ExponentMethod::Floquet`]).
    pub spread: Vec<f64>,
    /// Spread of the running mean of the first two exponents, (λ1 + λ2)/2, over the last half of the
    /// history: the estimate of a complex leading pair, whose two exponents converge only as O(1/t)
    /// individually while their mean (the growth of the pair's area) converges fast.
    pub pair_spread: Option<f64>,
    /// Σλ.
    pub sum: f64,
    /// ⟨tr J⟩ along the accumulated trajectory.
    pub mean_trace: f64,
    /// Settling periods.
    pub settle_periods: u32,
    /// Accumulated periods.
    pub periods: u32,
    /// Doublings of the accumulation by the extension.
    pub extensions: u32,
    /// (time since the start of accumulation, exponents) in the QR order.
    pub history: Vec<(f64, Vec<f64>)>,
    /// Started on the attractor's converged orbit (else from the end state).
    pub from_orbit: bool,
}

impl Exponents {
    /// λ1 and its spread (0 for [`ExponentMethod::Floquet`]: the exponents of a certified orbit are not a
    /// running estimate).
    pub fn leading(&self) -> (f64, f64) {
        let spread = match self.method {
            ExponentMethod::Floquet => 0.0,
            ExponentMethod::Qr => self.spread.first().copied().unwrap_or(f64::INFINITY),
        };
        (self.values.first().copied().unwrap_or(f64::NAN), spread)
    }

    /// The exponents of a certified stable orbit from its multipliers: λ_i = ln|μ_i|/(nT), the leading
    /// `k` (a complex pair gives both members ln|μ|/(nT)); Σλ of those `k`, ⟨tr J⟩ = ∫tr J/(nT).
    pub fn of_orbit(orbit: &Orbit, period: f64, k: usize) -> Self {
        let duration = f64::from(orbit.n) * period;
        let mut values = orbit.multipliers.exponents(duration);
        values.truncate(k.max(1));
        Self {
            method: ExponentMethod::Floquet,
            period_n: Some(orbit.n),
            sum: values.iter().sum(),
            values,
            spread: Vec::new(),
            pair_spread: None,
            mean_trace: orbit.trace_integral / duration,
            settle_periods: 0,
            periods: 0,
            extensions: 0,
            history: Vec::new(),
            from_orbit: true,
        }
    }
}

/// Whether `orbit` certifies its Floquet-derived exponents (module docs, decision 4): converged (it is an
/// [`Orbit`] only then), stable with |μ|max ≤ `max_modulus`, and `end_state` (the window's last
/// stroboscopic point) within [`CERTIFY_RETURN_TOL`] of its state.
pub fn certifies(orbit: &Orbit, end_state: &[f64], max_modulus: f64) -> bool {
    let norm = orbit.y0.iter().map(|v| v * v).sum::<f64>().sqrt();
    let gap = orbit.y0.iter().zip(end_state).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    orbit.multipliers.stability == Stability::Stable
        && orbit.multipliers.max_modulus() <= max_modulus
        && gap <= CERTIFY_RETURN_TOL * norm
}

/// Everything [`point_stability`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct PointStability {
    /// Motion class.
    pub motion: Motion,
    /// The attractor's periodic orbit, when shooting converged.
    pub attractor: Option<Orbit>,
    /// Period multiples tried for the attractor and the best relative residual when none converged.
    pub attractor_tries: (Vec<u32>, f64),
    /// The continued orbit family.
    pub family: Option<Family>,
    /// The seed's steady-state monodromy.
    pub steady_state: SteadyState,
    /// Lyapunov exponents.
    pub lyapunov: Option<Exponents>,
}

/// The numerical settings of one system for [`point_stability`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemSettings {
    /// Forcing period T (system time).
    pub period: f64,
    /// Integrator of the tangent systems.
    pub integrator: Integrator,
    /// Step limit per integration call.
    pub limits: Limits,
}

fn shooting(sys: &SystemSettings, opts: &StabilityOptions) -> ShootingSettings {
    let mut ss = ShootingSettings::new(sys.period);
    ss.max_periods = opts.max_period;
    ss.max_iterations = opts.newton_iterations;
    ss.max_backtracks = opts.newton_backtracks;
    ss.integrator = sys.integrator;
    ss.limits = sys.limits;
    ss
}

fn orbit_of(
    attempt_y: Vec<f64>,
    n: u32,
    iterations: u32,
    mono: &crate::analysis::Monodromy,
) -> Result<Orbit, AnalysisError> {
    let multipliers = Multipliers::of(mono, &MultiplierOptions::default())?;
    let residual = mono.y_end.iter().zip(&attempt_y).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    Ok(Orbit {
        n,
        relative_residual: residual / mono.extent.max(f64::MIN_POSITIVE),
        residual,
        y0: attempt_y,
        multipliers,
        iterations,
        trace_integral: mono.trace_integral,
    })
}

/// Shoot period `n` from `guess` at phase 0.
fn shoot<S: Jacobian + ?Sized>(
    sys: &mut S,
    guess: &[f64],
    n: u32,
    ss: &ShootingSettings,
) -> Result<(Option<Orbit>, f64), AnalysisError> {
    let (attempt, mono) = shoot_period(sys, 0.0, guess, n, ss)?;
    let rel = attempt.relative_residual;
    let Some(m) = mono else { return Ok((None, rel)) };
    // An nT orbit that already closes after a divisor d of n has minimal period dT (e.g. a period-1 orbit
    // found by shooting over 2T): report it with its monodromy over dT.
    let (n, y, m) = minimal_period(sys, 0.0, &attempt.y, n, m, ss)?;
    Ok((Some(orbit_of(y, n, attempt.iterations, &m)?), rel))
}

/// Relative return distance below which a stroboscopic set counts as converging to a period-n orbit.
const NEAR_RETURN_TOL: f64 = 1e-3;

/// The smallest n ≤ `max_n` for which the last point returns close to the point n periods before it,
/// `‖p_K − p_{K−n}‖ ≤ tol · max(‖p_K‖, spread)`, and the return distances over the last 2n points are not
/// growing: a set still settling onto a period-n orbit (its points are then distinct to the cluster
/// tolerance, but Newton from the last point converges to the orbit).
fn near_return_period(points: &[Vec<f64>], max_n: u32, tol: f64) -> Option<u32> {
    let k = points.len();
    let d = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
    let last = points.last()?;
    let scale = last.iter().map(|v| v * v).sum::<f64>().sqrt().max(f64::MIN_POSITIVE);
    (1..=max_n as usize)
        .find(|&n| {
            if k < 2 * n + 1 {
                return false;
            }
            let now = d(&points[k - 1], &points[k - 1 - n]);
            let before = d(&points[k - 1 - n], &points[k - 1 - 2 * n]);
            now <= tol * scale && now <= before
        })
        .map(|n| n as u32)
}

/// Continue a family orbit at the current parameter from `seed` (shooting with the seed's n).
pub fn continue_family<S: Jacobian + ?Sized>(
    sys: &mut S,
    settings: &SystemSettings,
    opts: &StabilityOptions,
    seed: &FamilySeed,
) -> Result<Option<Orbit>, AnalysisError> {
    Ok(shoot(sys, &seed.y0, seed.n, &shooting(settings, opts))?.0)
}

/// Stability of a finished case of a periodically forced system: `end_state` at phase 0 (τ = 0) and the
/// case's stroboscopic `points` (the last is `end_state`).
pub fn point_stability<S: Jacobian + ?Sized>(
    sys: &mut S,
    settings: &SystemSettings,
    end_state: &[f64],
    points: &[Vec<f64>],
    family_seed: Option<&FamilySeed>,
    opts: &StabilityOptions,
    interrupt: &Interrupt,
) -> Result<Completion<PointStability>, AnalysisError> {
    let period = settings.period;
    let ss = shooting(settings, opts);
    let section = classify_motion(points, None, &opts.rule.classify)?;
    let finite = section.clusters <= section.points / 2;
    let periodic_points = match section.class {
        MotionClass::Periodic => section.period_n.map(|n| n as u32),
        _ => None,
    };

    // Attractor: shoot only the suggested n — the points' period, or the period to which they are still
    // converging — and all n ≤ max_period for a finite set.
    let suggested = periodic_points.or_else(|| near_return_period(points, opts.max_period, NEAR_RETURN_TOL));
    let (attractor, attractor_tries) = match suggested {
        Some(n) if n <= opts.max_period => {
            let (o, rel) = shoot(sys, end_state, n, &ss)?;
            (o, (vec![n], rel))
        }
        Some(_) => (None, (vec![], f64::NAN)),
        None if finite => match find_periodic_orbit(sys, 0.0, end_state, &ss)? {
            Shot::Periodic(o) => {
                let tried = (1..=o.n).collect();
                let rel = o.relative_residual;
                (
                    Some(Orbit {
                        n: o.n,
                        y0: o.y0,
                        multipliers: o.multipliers,
                        residual: o.residual,
                        relative_residual: rel,
                        iterations: o.iterations,
                        trace_integral: o.monodromy.trace_integral,
                    }),
                    (tried, rel),
                )
            }
            Shot::NotPeriodic { best_relative_residual, tried_periods, .. } => {
                (None, (tried_periods, best_relative_residual))
            }
        },
        None => (None, (vec![], f64::NAN)),
    };
    if interrupt.is_set() {
        return Ok(Completion::Interrupted);
    }

    // Family: continue the previous point's orbit, else start from the attractor's.
    let continued = match family_seed {
        Some(seed) => continue_family(sys, settings, opts, seed)?,
        None => None,
    };
    let family = match (continued, &attractor) {
        (Some(orbit), _) => Some(Family { orbit, continued: true }),
        (None, Some(a)) => Some(Family { orbit: a.clone(), continued: false }),
        (None, None) => None,
    };
    let stable_attractor = attractor
        .as_ref()
        .filter(|o| o.multipliers.stability == Stability::Stable)
        .map(|o| (o.n, o.y0.clone()));

    // Lyapunov exponents, extended while a positive estimate has not converged.
    let certified = opts.lyapunov.as_ref().and_then(|lo| {
        let max_modulus = lo.certify_max_modulus?;
        attractor
            .as_ref()
            .filter(|o| certifies(o, end_state, max_modulus))
            .map(|o| Exponents::of_orbit(o, period, lo.exponents.min(end_state.len())))
    });
    let lyapunov = match &opts.lyapunov {
        None => None,
        Some(_) if certified.is_some() => certified,
        Some(lo) => {
            let y_start = stable_attractor.as_ref().map_or(end_state, |(_, y)| y.as_slice());
            let mut ls = LyapunovSettings::new(period, lo.periods.max(1));
            ls.exponents = Some(lo.exponents.min(end_state.len()));
            ls.integrator = settings.integrator;
            ls.limits = settings.limits;
            ls.settle_intervals = lo.settle_periods;
            ls.history_every = (lo.periods / lo.history_points.max(1)).max(1);
            let mut run = LyapunovRun::new(sys, 0.0, y_start, &ls)?;
            let stop = || interrupt.is_set();
            if !run.advance(lo.settle_periods + lo.periods.max(1), &stop)? {
                return Ok(Completion::Interrupted);
            }
            let lead = |r: &LyapunovRun<'_, S>| r.spectrum().max();
            let mut prev = lead(&run);
            let mut extensions = 0;
            if prev > 0.0 {
                while run.accumulated() < u64::from(lo.max_periods) {
                    let target = (2 * run.accumulated()).min(u64::from(lo.max_periods));
                    let more = (target - run.accumulated()) as u32;
                    if !run.advance(more, &stop)? {
                        return Ok(Completion::Interrupted);
                    }
                    extensions += 1;
                    let now = lead(&run);
                    if (now - prev).abs() <= lo.agreement * now.abs() {
                        break;
                    }
                    prev = now;
                }
            }
            let spec = run.spectrum();
            let mut order: Vec<usize> = (0..spec.exponents.len()).collect();
            order.sort_by(|&a, &b| spec.exponents[b].total_cmp(&spec.exponents[a]));
            let half = &spec.history[spec.history.len() / 2..];
            let pair_spread = (spec.exponents.len() >= 2 && !half.is_empty()).then(|| {
                let (lo, hi) = half.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
                    let m = 0.5 * (h.exponents[0] + h.exponents[1]);
                    (lo.min(m), hi.max(m))
                });
                hi - lo
            });
            Some(Exponents {
                method: ExponentMethod::Qr,
                period_n: None,
                values: order.iter().map(|&i| spec.exponents[i]).collect(),
                spread: order.iter().map(|&i| spec.spread[i]).collect(),
                pair_spread,
                sum: spec.sum,
                mean_trace: spec.mean_trace,
                settle_periods: run.settled() as u32,
                periods: run.accumulated() as u32,
                extensions,
                history: spec
                    .history
                    .iter()
                    .map(|h| (h.t - spec.end.t + spec.elapsed, h.exponents.clone()))
                    .collect(),
                from_orbit: stable_attractor.is_some(),
            })
        }
    };

    let lambda = lyapunov.as_ref().map(Exponents::leading);
    let motion = decide(&section, stable_attractor.as_ref().map(|(n, _)| *n), lambda, &opts.rule);

    // The seed's method: Φ(nT) from the end state.
    let n_ss = motion.period_n.unwrap_or(1);
    let mono = monodromy(sys, 0.0, end_state, period, n_ss, &settings.integrator, &settings.limits)?;
    let multipliers = Multipliers::of(&mono, &MultiplierOptions::default())?;
    let res = mono.y_end.iter().zip(end_state).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    let steady_state = SteadyState {
        n: n_ss,
        multipliers,
        residual: res,
        relative_residual: res / mono.extent.max(f64::MIN_POSITIVE),
        periodic_orbit: motion.period_n.is_some(),
    };
    Ok(Completion::Done(PointStability {
        motion,
        attractor,
        attractor_tries,
        family,
        steady_state,
        lyapunov,
    }))
}

/// The motion class of a stroboscopic set alone (no shooting, no exponents): periodic when the points
/// repeat, else chaotic only if neighbours diverge with a correlation dimension above the bound.
pub fn classify_section(points: &[Vec<f64>], opts: &StabilityOptions) -> Result<Motion, AnalysisError> {
    classify_evidence(points, None, None, &opts.rule)
}

/// The numerical settings of the gear model at a case's speed: RK4 at the case's step count for every
/// tangent system (period boundaries land exactly).
pub fn gear_settings(cfg: &RunConfig, setup: &Setup, speed_rpm: f64) -> SystemSettings {
    let t = cfg.gears.system_period_s(speed_rpm) * cfg.gears.omega_n_rad_s();
    SystemSettings {
        period: t,
        integrator: Integrator::Rk4 { steps_per_period: setup.rk4_steps_per_period(cfg, speed_rpm) },
        limits: Limits { max_steps: cfg.integrator.max_steps },
    }
}

/// Stability of a finished gear case (dimensionless analysis; [`StabilityReport`] converts to 1/s).
pub fn analyse_case(
    cfg: &RunConfig,
    setup: &Setup,
    damper: DamperKind,
    case: &CaseResult,
    family_seed: Option<&FamilySeed>,
    opts: &StabilityOptions,
    interrupt: &Interrupt,
) -> Result<Completion<PointStability>, CaseError> {
    let speed_rpm = case.summary.speed_rpm;
    let mut m = setup.model(cfg, speed_rpm, damper)?;
    let settings = gear_settings(cfg, setup, speed_rpm);
    let points: Vec<Vec<f64>> = case.poincare.iter().map(|p| p.to_vec()).collect();
    point_stability(&mut m, &settings, &case.end_state, &points, family_seed, opts, interrupt)
        .map_err(|source| CaseError::Analysis { speed_rpm, source })
}

/// Floquet multipliers in the printed reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloquetSummary {
    /// `"shooting"` (a converged periodic orbit) or `"steady_state"` (the seed's method).
    pub method: &'static str,
    /// Period multiple n (the monodromy spans nT).
    pub period_n: u32,
    /// Multipliers (re, im), by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Largest modulus.
    pub max_modulus: f64,
    /// Classification (seed §3.2).
    pub bifurcation: Stability,
    /// The same in words, with the seed's "generalized Hopf" for Neimark–Sacker.
    pub bifurcation_label: &'static str,
    /// ‖φ_nT(y) − y‖ (dimensionless state).
    pub residual: f64,
    /// Residual relative to the orbit's size.
    pub relative_residual: f64,
    /// Newton iterations (0 for the steady-state method).
    pub newton_iterations: u32,
    /// Liouville check |∏μ − exp(∫ tr J)| / exp(∫ tr J).
    pub liouville_error: f64,
    /// Whether these are the multipliers of a periodic orbit (false for the steady-state monodromy of
    /// non-periodic motion).
    pub periodic_orbit: bool,
}

impl FloquetSummary {
    fn of(method: &'static str, n: u32, m: &Multipliers, residual: f64, rel: f64, iterations: u32) -> Self {
        Self {
            method,
            period_n: n,
            multipliers: m.values.iter().map(|z| [z.re, z.im]).collect(),
            max_modulus: m.max_modulus(),
            bifurcation: m.stability,
            bifurcation_label: m.stability.label(),
            residual,
            relative_residual: rel,
            newton_iterations: iterations,
            liouville_error: m.liouville_error,
            periodic_orbit: true,
        }
    }

    /// The summary of a shooting-converged orbit.
    pub fn of_orbit(o: &Orbit) -> Self {
        Self::of("shooting", o.n, &o.multipliers, o.residual, o.relative_residual, o.iterations)
    }

    /// The summary of the steady-state monodromy.
    pub fn of_steady_state(s: &SteadyState) -> Self {
        Self {
            periodic_orbit: s.periodic_orbit,
            ..Self::of("steady_state", s.n, &s.multipliers, s.residual, s.relative_residual, 0)
        }
    }
}

/// Lyapunov spectrum in the printed reports (1/s).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LyapunovSummary {
    /// Exponents (1/s), descending.
    pub exponents_1_s: Vec<f64>,
    /// Exponents per system period (λ T).
    pub exponents_per_period: Vec<f64>,
    /// Largest exponent (1/s).
    pub lambda_max_1_s: f64,
    /// Spread of each exponent: max − min of its running estimate over the last half of the history (1/s).
    pub spread_1_s: Vec<f64>,
    /// Spread of the running mean (λ1 + λ2)/2 over the last half of the history (1/s): the estimate of a
    /// complex leading pair of multipliers.
    pub pair_spread_1_s: Option<f64>,
    /// Σλ (1/s).
    pub sum_1_s: f64,
    /// Time average of tr J (1/s); equals Σλ for the full spectrum up to integration error.
    pub mean_trace_1_s: f64,
    /// Accumulated system periods.
    pub periods: u32,
    /// Settling periods before accumulation.
    pub settle_periods: u32,
    /// Doublings of the accumulation by the extension.
    pub extensions: u32,
    /// Running estimates (time since the start of accumulation in s, exponents in 1/s, QR order).
    #[serde(skip)]
    pub history: Vec<(f64, Vec<f64>)>,
}

impl LyapunovSummary {
    /// Convert from the model's time unit (`wn` = 1/time scale, `period` = T in the model's time).
    pub fn of(e: &Exponents, wn: f64, period: f64) -> Self {
        Self {
            exponents_1_s: e.values.iter().map(|l| l * wn).collect(),
            exponents_per_period: e.values.iter().map(|l| l * period).collect(),
            lambda_max_1_s: e.leading().0 * wn,
            spread_1_s: e.spread.iter().map(|s| s * wn).collect(),
            pair_spread_1_s: e.pair_spread.map(|s| s * wn),
            sum_1_s: e.sum * wn,
            mean_trace_1_s: e.mean_trace * wn,
            periods: e.periods,
            settle_periods: e.settle_periods,
            extensions: e.extensions,
            history: e.history.iter().map(|(t, l)| (t / wn, l.iter().map(|x| x * wn).collect())).collect(),
        }
    }
}

/// The stability report printed by `gearsfd stability` and `run --stability`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityReport {
    /// Input speed (rpm).
    pub speed_rpm: f64,
    /// Damper description.
    pub damper: String,
    /// System period (s).
    pub system_period_s: f64,
    /// Motion class.
    pub motion: Motion,
    /// Lyapunov spectrum.
    pub lyapunov: Option<LyapunovSummary>,
    /// Multipliers of the attractor's shooting-converged orbit; absent when shooting did not converge
    /// (no multipliers are reported for a non-periodic "orbit").
    pub floquet: Option<FloquetSummary>,
    /// Why `floquet` is absent, with the best residual reached.
    pub floquet_note: Option<String>,
    /// The seed's method for comparison: monodromy over nT from the steady state (n from the motion
    /// class, 1 otherwise).
    pub steady_state_floquet: FloquetSummary,
}

impl StabilityReport {
    /// The report of a finished gear case.
    pub fn of(cfg: &RunConfig, case: &CaseResult, p: &PointStability, max_period: u32) -> Self {
        let wn = cfg.gears.omega_n_rad_s();
        let period = case.summary.system_period_s * wn;
        let floquet_note = p.attractor.is_none().then(|| {
            let (tried, rel) = &p.attractor_tries;
            match (tried.first(), tried.last()) {
                (Some(a), Some(b)) => format!(
                    "shooting did not converge for n = {a}…{b}: best relative residual {rel:.3e}; the motion is \
                     not periodic with period ≤ {max_period}T"
                ),
                _ => "no shooting: the stroboscopic points form a continuum (not periodic)".to_string(),
            }
        });
        Self {
            speed_rpm: case.summary.speed_rpm,
            damper: case.summary.damper.clone(),
            system_period_s: case.summary.system_period_s,
            motion: p.motion.clone(),
            lyapunov: p.lyapunov.as_ref().map(|l| LyapunovSummary::of(l, wn, period)),
            floquet: p.attractor.as_ref().map(FloquetSummary::of_orbit),
            floquet_note,
            steady_state_floquet: FloquetSummary::of_steady_state(&p.steady_state),
        }
    }
}
