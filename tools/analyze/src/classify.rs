//! `classify`: the motion class recomputed from the stored Poincaré points and exponents, compared with
//! the producer's.
//!
//! The producer's rule (`gearsfd` `sweep::stability`, `sweep::recording`): with a stability analysis, a
//! shooting-converged orbit with every |μ| < 1 is periodic with its period; otherwise
//! `gearsfd::analysis::classify_motion` decides from the stroboscopic points and λmax (per period, with its
//! convergence estimate as confidence); without stability, `classify_motion` on the recorded points alone.
//! The same function with the same default settings runs here on the points read back bit-exactly, so the
//! result is the producer's wherever the producer classified the recorded set.

use gearsfd::analysis::{ClassifySettings, LambdaEstimate, MotionClass as Motion, classify_motion};
use gearsfd::record::{Bifurcation, FloquetMethod, MotionClass};
use serde::Serialize;

use crate::cases::CaseData;
use crate::summary::class_name;

/// One case, recorded and recomputed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassRow {
    /// Case id.
    pub case_id: u32,
    /// Speed in rpm.
    pub speed_rpm: f64,
    /// Damper.
    pub damper: String,
    /// Direction.
    pub direction: String,
    /// The producer's class (absent without `/summary`).
    pub recorded_class: Option<String>,
    /// The producer's period.
    pub recorded_period_n: Option<u32>,
    /// Recomputed class.
    pub class: Option<String>,
    /// Recomputed period.
    pub period_n: Option<u32>,
    /// What decided.
    pub basis: String,
    /// The classifier's reason.
    pub reason: String,
    /// Poincaré points used.
    pub points: usize,
    /// Whether recorded and recomputed agree.
    pub agrees: bool,
}

/// Recompute the class of one case.
pub fn classify_case(c: &CaseData) -> ClassRow {
    let info = c.info.as_ref();
    let (recorded_class, recorded_period_n) = match &c.summary {
        Some(s) => (Some(class_name(s.motion_class).to_owned()), s.period_n),
        None => (None, None),
    };
    let mut row = ClassRow {
        case_id: c.id(),
        speed_rpm: c.speed_rpm(),
        damper: c.damper(),
        direction: c.direction().to_owned(),
        recorded_class,
        recorded_period_n,
        class: None,
        period_n: None,
        basis: String::new(),
        reason: String::new(),
        points: c.poincare.as_ref().map_or(0, |p| p.points.len()),
        agrees: false,
    };
    // A stable orbit found by shooting decides first (the producer's order).
    let stable_orbit = c.floquet.iter().map(|(f, _)| f).find(|f| {
        f.method == FloquetMethod::Shooting && f.bifurcation == Bifurcation::None && f.max_modulus < 1.0
    });
    if let Some(f) = stable_orbit {
        row.class = Some(class_name(MotionClass::Periodic).into());
        row.period_n = Some(f.period_n);
        row.basis = "shooting".into();
        row.reason = format!(
            "a shooting-converged orbit of period {}T with max|μ| = {} < 1",
            f.period_n, f.max_modulus
        );
    } else {
        match &c.poincare {
            None => {
                row.basis = "none".into();
                row.reason = "no /poincare points recorded".into();
            }
            Some(p) => {
                let lambda = match (&c.lyapunov, info) {
                    (Some(l), Some(i)) => l.exponents_1_s.first().map(|&v| LambdaEstimate {
                        value: v * i.system_period_s,
                        confidence: l.convergence_1_s * i.system_period_s,
                    }),
                    _ => None,
                };
                row.basis = if lambda.is_some() { "poincare+lyapunov".into() } else { "poincare".into() };
                match classify_motion(&p.points, lambda, &ClassifySettings::default()) {
                    Ok(r) => {
                        let (class, n) = match r.class {
                            Motion::Periodic { n } => (MotionClass::Periodic, Some(n as u32)),
                            Motion::QuasiPeriodic => (MotionClass::QuasiPeriodic, None),
                            Motion::Chaotic => (MotionClass::Chaotic, None),
                            Motion::Unresolved => (MotionClass::Unclassified, None),
                        };
                        row.class = Some(class_name(class).into());
                        row.period_n = n;
                        row.reason = r.reason.into();
                    }
                    Err(e) => {
                        row.class = Some(class_name(MotionClass::Unclassified).into());
                        row.reason = e.to_string();
                    }
                }
            }
        }
    }
    row.agrees = row.recorded_class.is_some()
        && row.recorded_class == row.class
        && row.recorded_period_n == row.period_n;
    row
}
