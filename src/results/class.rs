//! The motion-class decision: the rule that turns a point's evidence — its stroboscopic set, the period of
//! the attractor's orbit when shooting converged on it stable, and λ1 with its spread — into a class, a
//! period and a reason. The producer applies it to what it computed (`case::stability::point_stability`)
//! and a reader to what the file holds ([`classify_evidence`]), with the options of the recorded
//! configuration ([`ClassRule::study`] or [`ClassRule::single`]).
//!
//! Decisions, in order ([`decide`]):
//! 1. A stable converged orbit of period n: periodic (reason `stable_orbit`).
//! 2. Stroboscopic points that repeat with period n: periodic (`points_repeat`).
//! 3. A finite set (at most half as many clusters as points): unresolved (`finite_set`); too few points
//!    for the geometric tests: unresolved (`too_few_points`).
//! 4. Chaotic only if λ1 > max(2 × spread, floor) **and** the section is a continuum whose nearest
//!    neighbours diverge with a correlation dimension above `min_correlation_dimension` (Grassberger &
//!    Procaccia, Physica D 9 (1983) 189–208); quasi-periodic when the section is a continuum and λ1 ≈ 0
//!    within the same bound; the conflicting cases are unresolved with their reason. Without exponents the
//!    set alone decides (`strange_set`, `closed_curve`, `diverging_without_exponent`).

use crate::analysis::{AnalysisError, ClassifySettings, MotionReport, classify_motion};
use crate::config::RunConfig;
use crate::vocab::MotionClass;
use serde::Serialize;

/// Why a point's section is classified as it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionReason {
    /// Shooting converged on the attractor's orbit and all |μ| < 1.
    StableOrbit,
    /// The stroboscopic points repeat with period n (shooting did not confirm a stable orbit).
    PointsRepeat,
    /// Few distinct clusters: a period above `max_period`, or not settled.
    FiniteSet,
    /// λ1 > max(2 × spread, floor), neighbours diverge and the correlation dimension is above the bound.
    PositiveExponentAndStrangeSet,
    /// No Lyapunov exponents: neighbours diverge and the correlation dimension is above the bound.
    StrangeSet,
    /// A continuum with λ1 ≈ 0 (or without exponents, no divergence): a torus.
    ClosedCurve,
    /// λ1 > 0 but the section is a closed curve or its neighbours do not diverge.
    PositiveExponentRegularSet,
    /// λ1 < 0 but the points do not repeat: not settled.
    NegativeExponentNotPeriodic,
    /// Neighbours diverge but λ1 ≈ 0.
    DivergingWithoutExponent,
    /// Too few points for the geometric tests.
    TooFewPoints,
}

impl MotionReason {
    /// The name written to files (snake case, as serialised).
    pub fn name(self) -> &'static str {
        match self {
            Self::StableOrbit => "stable_orbit",
            Self::PointsRepeat => "points_repeat",
            Self::FiniteSet => "finite_set",
            Self::PositiveExponentAndStrangeSet => "positive_exponent_and_strange_set",
            Self::StrangeSet => "strange_set",
            Self::ClosedCurve => "closed_curve",
            Self::PositiveExponentRegularSet => "positive_exponent_regular_set",
            Self::NegativeExponentNotPeriodic => "negative_exponent_not_periodic",
            Self::DivergingWithoutExponent => "diverging_without_exponent",
            Self::TooFewPoints => "too_few_points",
        }
    }
}

/// The motion class of a point with its evidence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Motion {
    /// Class (printed `unresolved` for the fourth class).
    #[serde(with = "crate::vocab::verdict")]
    pub class: MotionClass,
    /// Period multiple n of periodic motion.
    pub period_n: Option<u32>,
    /// Why.
    pub reason: MotionReason,
    /// Distinct clusters of the stroboscopic points.
    pub clusters: usize,
    /// Points used.
    pub points: usize,
    /// Nearest-neighbour divergence rate per point (continuum only).
    pub divergence_rate: Option<f64>,
    /// Correlation dimension (continuum only).
    pub correlation_dimension: Option<f64>,
}

/// The thresholds of the decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassRule {
    /// Thresholds of the section classification (clusters, divergence, correlation dimension).
    pub classify: ClassifySettings,
    /// Chaos floor for λ1, in 1/(the system's time unit).
    pub chaos_floor: f64,
    /// Smallest correlation dimension of a chaotic section.
    pub min_correlation_dimension: f64,
}

impl ClassRule {
    /// The single-case analysis of `gearsfd stability` / `run --stability`: no floor, D2 > 1.2.
    pub fn single() -> Self {
        Self { classify: ClassifySettings::default(), chaos_floor: 0.0, min_correlation_dimension: 1.2 }
    }

    /// A study point's (`[study]` keys), with the chaos floor converted from 1/s to the model's time unit
    /// by `time_scale_s` (= 1/ωn).
    pub fn study(cfg: &RunConfig, time_scale_s: f64) -> Self {
        let s = &cfg.study;
        Self {
            classify: ClassifySettings::default(),
            chaos_floor: s.chaos_floor_1_s * time_scale_s,
            min_correlation_dimension: s.chaos_min_correlation_dimension,
        }
    }
}

/// The class of a stroboscopic set (module docs): `section` is the set's classification without λ,
/// `stable_attractor` the period of a converged stable orbit, `lambda` λ1 and its spread.
pub fn decide(
    section: &MotionReport,
    stable_attractor: Option<u32>,
    lambda: Option<(f64, f64)>,
    rule: &ClassRule,
) -> Motion {
    let evidence = |class, period_n, reason| Motion {
        class,
        period_n,
        reason,
        clusters: section.clusters,
        points: section.points,
        divergence_rate: section.divergence_rate,
        correlation_dimension: section.correlation_dimension,
    };
    let periodic_points = match section.class {
        MotionClass::Periodic => section.period_n.map(|n| n as u32),
        _ => None,
    };
    if let Some(n) = stable_attractor {
        return evidence(MotionClass::Periodic, Some(n), MotionReason::StableOrbit);
    }
    if let Some(n) = periodic_points {
        return evidence(MotionClass::Periodic, Some(n), MotionReason::PointsRepeat);
    }
    if section.clusters <= section.points / 2 {
        return evidence(MotionClass::Unresolved, None, MotionReason::FiniteSet);
    }
    if section.points < rule.classify.min_points {
        return evidence(MotionClass::Unresolved, None, MotionReason::TooFewPoints);
    }
    let diverging = section.divergence_rate.is_some_and(|r| r > rule.classify.divergence_threshold);
    let strange =
        diverging && section.correlation_dimension.is_some_and(|d| d > rule.min_correlation_dimension);
    match lambda {
        Some((l1, spread)) => {
            let bound = (2.0 * spread).max(rule.chaos_floor);
            if l1 > bound && strange {
                evidence(MotionClass::Chaotic, None, MotionReason::PositiveExponentAndStrangeSet)
            } else if l1 > bound {
                evidence(MotionClass::Unresolved, None, MotionReason::PositiveExponentRegularSet)
            } else if l1 < -bound {
                evidence(MotionClass::Unresolved, None, MotionReason::NegativeExponentNotPeriodic)
            } else if diverging {
                evidence(MotionClass::Unresolved, None, MotionReason::DivergingWithoutExponent)
            } else {
                evidence(MotionClass::QuasiPeriodic, None, MotionReason::ClosedCurve)
            }
        }
        None if strange => evidence(MotionClass::Chaotic, None, MotionReason::StrangeSet),
        None if diverging => evidence(MotionClass::Unresolved, None, MotionReason::DivergingWithoutExponent),
        None => evidence(MotionClass::QuasiPeriodic, None, MotionReason::ClosedCurve),
    }
}

/// The motion class from recorded evidence, with the rules the producer applies: the stroboscopic points
/// (dimensionless, as the producer classified them), the period of the attractor's orbit when shooting
/// converged on it stable, and λ1 with its spread (in 1/(the model's time unit)). A reader of a recording
/// reproduces the producer's class with it.
pub fn classify_evidence(
    points: &[Vec<f64>],
    stable_attractor: Option<u32>,
    lambda: Option<(f64, f64)>,
    rule: &ClassRule,
) -> Result<Motion, AnalysisError> {
    let section = classify_motion(points, None, &rule.classify)?;
    Ok(decide(&section, stable_attractor, lambda, rule))
}
