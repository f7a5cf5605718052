//! Stability of one case: motion class from the stroboscopic points, Lyapunov spectrum (seed §3.1), and
//! Floquet multipliers of the shooting-converged periodic orbit and of the steady state (seed §3.2).

use super::case::{CaseError, CaseSink, Setup, run_case};
use crate::analysis::{
    ClassifySettings, FloquetResult, Integrator, LyapunovSettings, MotionClass, MultiplierOptions,
    Multipliers, ShootingSettings, classify_motion, find_periodic_orbit, lyapunov_spectrum, monodromy,
};
use crate::config::RunConfig;
use crate::integrate::Limits;
use crate::model::{DIM, GearRotor};
use serde::Serialize;

/// What to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityOptions {
    /// System periods accumulated for the Lyapunov spectrum (after a settling phase of max(10, n/5)).
    pub lyapunov_periods: u32,
    /// Number of exponents (None = all 16, DESIGN §9).
    pub exponents: Option<usize>,
    /// Stroboscopic points used for the motion classification.
    pub section_points: u32,
    /// Largest period multiple tried by shooting (DESIGN §9: 1 … 8).
    pub max_period: u32,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        Self { lyapunov_periods: 1000, exponents: None, section_points: 200, max_period: 8 }
    }
}

/// Motion class from the stroboscopic points and λmax.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionSummary {
    /// `"periodic"`, `"quasi_periodic"`, `"chaotic"` or `"unresolved"`.
    pub class: &'static str,
    /// Period multiple n for periodic motion.
    pub period_n: Option<usize>,
    /// Why (the classifier's evidence).
    pub reason: &'static str,
    /// Distinct clusters of stroboscopic points.
    pub clusters: usize,
    /// Points used.
    pub points: usize,
}

/// Lyapunov spectrum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LyapunovSummary {
    /// Exponents (1/s), sorted descending.
    pub exponents_1_s: Vec<f64>,
    /// Exponents per system period (λ T).
    pub exponents_per_period: Vec<f64>,
    /// Largest exponent (1/s).
    pub lambda_max_1_s: f64,
    /// Convergence estimate of each exponent: max − min over the last half of the history (1/s).
    pub spread_1_s: Vec<f64>,
    /// Σλ (1/s).
    pub sum_1_s: f64,
    /// Time average of tr J (1/s); equals Σλ for the full spectrum up to integration error.
    pub mean_trace_1_s: f64,
    /// Accumulated system periods.
    pub periods: u32,
    /// Settling periods before accumulation.
    pub settle_periods: u32,
    /// Running estimates (time since the start of accumulation in s, exponents in 1/s, QR order).
    #[serde(skip)]
    pub history: Vec<(f64, Vec<f64>)>,
}

/// Floquet multipliers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloquetSummary {
    /// `"shooting"` (a converged periodic orbit) or `"steady_state"` (the seed's method: Φ(nT) from the state
    /// after the transient, not a converged orbit).
    pub method: &'static str,
    /// Period multiple n of the orbit (the monodromy spans nT).
    pub period_n: u32,
    /// Multipliers (re, im), sorted by modulus, descending.
    pub multipliers: Vec<[f64; 2]>,
    /// Largest modulus.
    pub max_modulus: f64,
    /// `"stable"`, `"saddle_node"`, `"period_doubling"`, `"neimark_sacker"` or `"marginal"`.
    pub bifurcation: &'static str,
    /// The same in words, with the seed's "generalized Hopf" for Neimark–Sacker.
    pub bifurcation_label: &'static str,
    /// Shooting residual ‖φ_nT(y) − y‖ (dimensionless state), absolute and relative to the orbit size.
    pub residual: f64,
    #[allow(missing_docs)]
    pub relative_residual: f64,
    /// Newton iterations.
    pub newton_iterations: u32,
    /// Liouville check |∏μ − exp(∫ tr J)| / exp(∫ tr J).
    pub liouville_error: f64,
}

/// The stability report printed by `gearsfd stability`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityReport {
    /// Input speed (rpm).
    pub speed_rpm: f64,
    /// Damper description.
    pub damper: String,
    /// System period (s).
    pub system_period_s: f64,
    /// Motion class.
    pub motion: MotionSummary,
    /// Lyapunov spectrum.
    pub lyapunov: LyapunovSummary,
    /// Multipliers of the shooting-converged orbit; absent when shooting did not converge for n ≤ max_period
    /// (quasi-periodic or chaotic motion: no multipliers are reported for a non-periodic "orbit").
    pub floquet: Option<FloquetSummary>,
    /// Why `floquet` is absent, with the best residual reached.
    pub floquet_note: Option<String>,
    /// The seed's method for comparison: monodromy over nT from the steady state (n from the motion class,
    /// 1 otherwise).
    pub steady_state_floquet: FloquetSummary,
}

/// Errors of the stability analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StabilityError {
    /// The case run failed.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// An analysis failed.
    #[error("stability analysis at {speed_rpm} rpm: {source}")]
    Analysis {
        #[allow(missing_docs)]
        speed_rpm: f64,
        #[allow(missing_docs)]
        source: crate::analysis::AnalysisError,
    },
}

#[derive(Default)]
struct Points(Vec<[f64; DIM]>);
impl CaseSink for Points {
    fn poincare_point(&mut self, _t_s: f64, x: &[f64; DIM]) -> Result<(), String> {
        self.0.push(*x);
        Ok(())
    }
}

fn summary(
    method: &'static str,
    n: u32,
    m: &Multipliers,
    residual: f64,
    rel: f64,
    it: u32,
) -> FloquetSummary {
    let (key, label) = stability_names(m.stability);
    FloquetSummary {
        method,
        period_n: n,
        multipliers: m.values.iter().map(|z| [z.re, z.im]).collect(),
        max_modulus: m.max_modulus(),
        bifurcation: key,
        bifurcation_label: label,
        residual,
        relative_residual: rel,
        newton_iterations: it,
        liouville_error: m.liouville_error,
    }
}

fn stability_names(s: crate::analysis::Stability) -> (&'static str, &'static str) {
    use crate::analysis::Stability as S;
    let key = match s {
        S::Stable => "stable",
        S::Marginal => "marginal",
        S::SaddleNode => "saddle_node",
        S::PeriodDoubling => "period_doubling",
        S::NeimarkSacker => "neimark_sacker",
    };
    (key, s.label())
}

/// Analyse one case: transient and stroboscopic points (as `gearsfd run`), then Lyapunov spectrum, shooting
/// and the steady-state monodromy, all with RK4 at the case's step count (period boundaries land exactly).
pub fn analyse(
    cfg: &RunConfig,
    setup: &Setup,
    speed_rpm: f64,
    with_damper: bool,
    opts: &StabilityOptions,
) -> Result<StabilityReport, StabilityError> {
    let fail = |source| StabilityError::Analysis { speed_rpm, source };
    let mut window = cfg.clone();
    window.output.periods = opts.section_points.max(2);
    let mut points = Points::default();
    let case = run_case(&window, setup, speed_rpm, with_damper, None, &mut points)?;
    let dampers = if with_damper { setup.dampers.clone() } else { [None, None] };
    let mut m = GearRotor::new(&cfg.gears, speed_rpm, dampers);
    let (period, wn) = (m.period(), m.c.omega_n);
    let steps = setup.rk4_steps_per_period(cfg, speed_rpm);
    let integrator = Integrator::Rk4 { steps_per_period: steps };
    let limits = Limits { max_steps: cfg.integrator.max_steps };
    let (t0, y0) = (case.final_tau, case.final_state);

    // Shooting first (seed §3.2, improved): a converged stable orbit is the attractor, and starting the
    // Lyapunov run on it removes the slow transient that would otherwise bias the exponents.
    let mut ss = ShootingSettings::new(period);
    ss.max_periods = opts.max_period;
    ss.integrator = integrator;
    ss.limits = limits;
    let (floquet, floquet_note, stable_orbit) = match find_periodic_orbit(&mut m, t0, &y0, &ss)
        .map_err(fail)?
    {
        FloquetResult::Periodic(o) => {
            let f = summary("shooting", o.n, &o.multipliers, o.residual, o.relative_residual, o.iterations);
            let stable = (o.multipliers.stability == crate::analysis::Stability::Stable).then(|| {
                let mut y = [0.0; DIM];
                y.copy_from_slice(&o.y0);
                (o.n, y)
            });
            (Some(f), None, stable)
        }
        FloquetResult::NotPeriodic { best_residual, best_relative_residual, tried_periods, .. } => (
            None,
            Some(format!(
                "shooting did not converge for n = {}…{}: best residual {best_residual:.3e} \
                 ({best_relative_residual:.3e} of the orbit size); the motion is not periodic with period ≤ {}T",
                tried_periods.first().unwrap_or(&1),
                tried_periods.last().unwrap_or(&1),
                opts.max_period
            )),
            None,
        ),
    };
    let y_start = stable_orbit.map_or(y0, |(_, y)| y);

    let mut ls = LyapunovSettings::new(period, opts.lyapunov_periods.max(1));
    ls.exponents = opts.exponents;
    ls.integrator = integrator;
    ls.limits = limits;
    // A settling phase as long as the accumulation: the gear model's tangent map is strongly non-normal and
    // its vectors need hundreds of periods to sort into the Oseledets subspaces (DESIGN §5).
    ls.settle_intervals = ls.intervals;
    ls.history_every = (opts.lyapunov_periods / 100).max(1);
    let spec = lyapunov_spectrum(&mut m, t0, &y_start, &ls).map_err(fail)?;
    // Report descending; before the frame has sorted into the Oseledets subspaces the QR order may differ.
    let mut order: Vec<usize> = (0..spec.exponents.len()).collect();
    order.sort_by(|&a, &b| spec.exponents[b].total_cmp(&spec.exponents[a]));
    let lyapunov = LyapunovSummary {
        exponents_1_s: order.iter().map(|&i| spec.exponents[i] * wn).collect(),
        exponents_per_period: order.iter().map(|&i| spec.exponents[i] * period).collect(),
        lambda_max_1_s: spec.max() * wn,
        spread_1_s: order.iter().map(|&i| spec.spread[i] * wn).collect(),
        sum_1_s: spec.sum * wn,
        mean_trace_1_s: spec.mean_trace * wn,
        periods: ls.intervals,
        settle_periods: ls.settle_intervals,
        history: spec
            .history
            .iter()
            .map(|h| (h.t / wn, h.exponents.iter().map(|l| l * wn).collect()))
            .collect(),
    };
    let motion = match stable_orbit {
        Some((n, _)) => MotionSummary {
            class: "periodic",
            period_n: Some(n as usize),
            reason: "shooting converged to an orbit of period nT with all |μ| < 1",
            clusters: n as usize,
            points: points.0.len(),
        },
        None => {
            let mut lambda = spec.max_estimate();
            lambda.value *= period;
            lambda.confidence *= period;
            let report =
                classify_motion(&points.0, Some(lambda), &ClassifySettings::default()).map_err(fail)?;
            let (class, period_n) = match report.class {
                MotionClass::Periodic { n } => ("periodic", Some(n)),
                MotionClass::QuasiPeriodic => ("quasi_periodic", None),
                MotionClass::Chaotic => ("chaotic", None),
                MotionClass::Unresolved => ("unresolved", None),
            };
            MotionSummary {
                class,
                period_n,
                reason: report.reason,
                clusters: report.clusters,
                points: report.points,
            }
        }
    };
    let n_ss = motion.period_n.map_or(1, |n| n as u32);
    let mono = monodromy(&mut m, t0, &y0, period, n_ss, &integrator, &limits).map_err(fail)?;
    let mult = Multipliers::of(&mono, &MultiplierOptions::default()).map_err(fail)?;
    let res = mono.y_end.iter().zip(&y0).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    let steady_state_floquet =
        summary("steady_state", n_ss, &mult, res, res / mono.extent.max(f64::MIN_POSITIVE), 0);
    Ok(StabilityReport {
        speed_rpm,
        damper: case.summary.damper,
        system_period_s: case.summary.system_period_s,
        motion,
        lyapunov,
        floquet,
        floquet_note,
        steady_state_floquet,
    })
}
