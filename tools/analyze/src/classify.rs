//! `classify`: the motion class recomputed from the stored evidence, compared with the producer's.
//!
//! Schema version 2: the producer's own rules, `gearsfd::results::class::classify_evidence`, on what the
//! file holds — the recorded stroboscopic points converted back to the model's dimensionless state
//! (displacements / `length_scale_b1_m`, velocities / (`length_scale_b1_m` / `time_scale_s`)), the period
//! of the attractor's orbit when its Floquet result (role `attractor`) is stable (bifurcation `none`), and
//! λ1 with its spread (`/stability/lyapunov` `exponents_1_s[0]`, `spread_1_s[0]`) converted to the
//! model's time unit (× `time_scale_s`). The options are those of the producer: for a study point (a case
//! with `/case.chain`) `ClassRule::study` of the recorded configuration and the case's time scale,
//! for a single run `ClassRule::single` (its decision uses no Lyapunov settings). The producer
//! classified exactly the recorded set, so the class, period and reason agree wherever the file is
//! unchanged; a disagreement is listed.
//!
//! Version 1: that producer ran `gearsfd::analysis::classify_motion` on the physical Poincaré points with
//! λmax × T and its convergence estimate × T as the confidence, after a shooting-converged stable orbit;
//! the same function and order run here. With `run --stability` it classified a separate section that
//! was not recorded, so a disagreement there is expected and listed, not an error.

use gearsfd::analysis::{ClassifySettings, LambdaEstimate, classify_motion};
use gearsfd::config::RunConfig;
use gearsfd::record::{Bifurcation, CaseInfo, FloquetMethod, FloquetRole, STATE_DIM};
use gearsfd::results::class::{ClassRule, classify_evidence};
use gearsfd::results::point::Scales;
use serde::Serialize;

use crate::cases::{CaseData, Scan};
use crate::summary::class_name;
use gearsfd::vocab::MotionClass;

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
    /// The producer's reason (schema 2 `motion_reason`).
    pub recorded_reason: Option<String>,
    /// Recomputed class.
    pub class: Option<String>,
    /// Recomputed period.
    pub period_n: Option<u32>,
    /// What decided: `evidence` (schema 2: points, attractor orbit, λ1), `shooting`, `poincare`,
    /// `poincare+lyapunov` (version 1), `none`.
    pub basis: String,
    /// The reason of the recomputed class (schema 2: the `motion_reason` word).
    pub reason: String,
    /// Poincaré points used.
    pub points: usize,
    /// Distinct clusters of the points (recomputed, schema 2).
    pub clusters: Option<usize>,
    /// Whether recorded and recomputed agree (class, period and, where recorded, reason).
    pub agrees: bool,
}

/// What classifying the cases of one recording needs besides the cases.
#[derive(Debug, Clone)]
pub struct Context {
    /// Schema version 1 (the old rules).
    pub v1: bool,
    /// The recorded configuration (for a study's options).
    pub config: Option<RunConfig>,
}

impl Context {
    /// The context of a scan.
    pub fn of(scan: &Scan) -> Self {
        Self {
            v1: crate::schemas::is_v1(scan.schema_version()),
            config: scan.metadata.as_ref().and_then(|m| RunConfig::from_toml_str(&m.config_toml).ok()),
        }
    }
}

/// Every case of a scan.
pub fn classify_all(scan: &Scan) -> Vec<ClassRow> {
    let ctx = Context::of(scan);
    scan.cases.iter().map(|c| classify_case(c, &ctx)).collect()
}

/// A recorded physical state (m, m/s) as the model's dimensionless state (the inverse of the producer's
/// `Coefficients::to_physical`, with the scales of `/case`).
pub fn dimensionless(info: &CaseInfo, x: &[f64; STATE_DIM]) -> Vec<f64> {
    Scales { length_m: info.length_scale_b1_m, time_s: info.time_scale_s }.dimensionless(x)
}

/// Recompute the class of one case.
pub fn classify_case(c: &CaseData, ctx: &Context) -> ClassRow {
    let (recorded_class, recorded_period_n, recorded_reason) = match &c.summary {
        Some(s) => (Some(class_name(s.motion_class).to_owned()), s.period_n, s.motion_reason.clone()),
        None => (None, None, None),
    };
    let mut row = ClassRow {
        case_id: c.id(),
        speed_rpm: c.speed_rpm(),
        damper: c.damper(),
        direction: c.direction().to_owned(),
        recorded_class,
        recorded_period_n,
        recorded_reason,
        class: None,
        period_n: None,
        basis: String::new(),
        reason: String::new(),
        points: c.poincare.as_ref().map_or(0, |p| p.points.len()),
        clusters: None,
        agrees: false,
    };
    if ctx.v1 {
        classify_v1(c, &mut row)
    } else {
        classify_v2(c, ctx, &mut row)
    }
    let reason_agrees = row.recorded_reason.as_ref().is_none_or(|r| *r == row.reason);
    row.agrees = row.recorded_class.is_some()
        && row.recorded_class == row.class
        && row.recorded_period_n == row.period_n
        && reason_agrees;
    row
}

fn classify_v2(c: &CaseData, ctx: &Context, row: &mut ClassRow) {
    let (Some(info), Some(p)) = (&c.info, &c.poincare) else {
        row.basis = "none".into();
        row.reason =
            if c.failure.is_some() { "a failed point".into() } else { "no /poincare points recorded".into() };
        return;
    };
    let points: Vec<Vec<f64>> = p.points.iter().map(|x| dimensionless(info, x)).collect();
    let stable_attractor = c
        .floquet_role(FloquetRole::Attractor)
        .filter(|f| f.bifurcation == Bifurcation::None)
        .map(|f| f.period_n);
    let ts = info.time_scale_s;
    let lambda = c.lyapunov.as_ref().and_then(|l| {
        let l1 = *l.exponents_1_s.first()?;
        // Floquet-derived exponents (v5) are not a running estimate: the rule reads their spread as 0
        Some((l1 * ts, l.leading_spread_1_s() * ts))
    });
    let rule = match (&ctx.config, c.in_chain()) {
        (Some(cfg), true) => ClassRule::study(cfg, ts),
        // a single run: `run` classifies with the single-case rule (whatever its Lyapunov settings)
        _ => ClassRule::single(),
    };
    row.basis = "evidence".into();
    match classify_evidence(&points, stable_attractor, lambda, &rule) {
        Ok(m) => {
            row.class = Some(m.class.recorded_name().into());
            row.period_n = m.period_n;
            row.reason = m.reason.name().into();
            row.clusters = Some(m.clusters);
        }
        Err(e) => {
            row.class = Some(class_name(MotionClass::Unresolved).into());
            row.reason = e.to_string();
        }
    }
}

fn classify_v1(c: &CaseData, row: &mut ClassRow) {
    let info = c.info.as_ref();
    // A stable orbit found by shooting decides first (the version-1 producer's order).
    let stable_orbit = c.floquet.iter().find(|f| {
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
        return;
    }
    let Some(p) = &c.poincare else {
        row.basis = "none".into();
        row.reason = "no /poincare points recorded".into();
        return;
    };
    let lambda = match (&c.lyapunov, info) {
        (Some(l), Some(i)) => l.exponents_1_s.first().map(|&v| LambdaEstimate {
            value: v * i.system_period_s,
            confidence: l.convergence_1_s.unwrap_or(0.0) * i.system_period_s,
        }),
        _ => None,
    };
    row.basis = if lambda.is_some() { "poincare+lyapunov".into() } else { "poincare".into() };
    match classify_motion(&p.points, lambda, &ClassifySettings::default()) {
        Ok(r) => {
            row.class = Some(class_name(r.class).into());
            row.period_n = r.period_n.map(|n| n as u32);
            row.reason = r.reason.into();
            row.clusters = Some(r.clusters);
        }
        Err(e) => {
            row.class = Some(class_name(MotionClass::Unresolved).into());
            row.reason = e.to_string();
        }
    }
}
