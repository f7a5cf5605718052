//! Typed conversions from case and stability results to recording messages and to the plan-level
//! results' point facts. Every
//! enum is converted by an exhaustive `match`, so a new variant on either side fails to compile here.

use crate::analysis::Stability;
use crate::case::stability::{Exponents, Family, Orbit, PointStability, SteadyState};
use crate::case::{CaseResult, FailureKind as CaseFailureKind, ImpactRegime as CaseImpact, TransientEnd};
use crate::config::{InitialState, Method, RunConfig};
use crate::record::{
    Bifurcation, CaseChain, CaseFailure, CaseInfo, CaseStart, CaseSummary as SummaryMsg, FailureKind,
    FilmStats, FloquetMethod, FloquetResult, FloquetRole, ImpactRegime, LyapunovHistory, LyapunovResult,
    MeshForceStats, ModeInfo, ModesResult, MultiplierRole, STATE_DIM, StateRow, SupportForceStats,
    TransientEndedBy, TransientInfo,
};
use crate::results::point::{FamilyPoint, LATERAL, PointFacts, Scales, StateRange};
use crate::vocab::{Direction, ExponentMethod, MotionClass};

/// The record's bifurcation type of a multiplier classification.
pub fn bifurcation(s: Stability) -> Bifurcation {
    match s {
        Stability::Stable => Bifurcation::None,
        Stability::Marginal => Bifurcation::Marginal,
        Stability::SaddleNode => Bifurcation::SaddleNode,
        Stability::PeriodDoubling => Bifurcation::PeriodDoubling,
        Stability::NeimarkSacker => Bifurcation::NeimarkSacker,
    }
}

/// The record's failure kind.
pub fn failure_kind(k: CaseFailureKind) -> FailureKind {
    match k {
        CaseFailureKind::FilmEccentricityLimit => FailureKind::FilmEccentricityLimit,
        CaseFailureKind::NonFiniteState => FailureKind::NonFiniteState,
        CaseFailureKind::StepLimit => FailureKind::StepLimit,
        CaseFailureKind::StepSizeUnderflow => FailureKind::StepSizeUnderflow,
        CaseFailureKind::Solver => FailureKind::Solver,
        CaseFailureKind::Recording | CaseFailureKind::Other => FailureKind::Other,
    }
}

fn impact(r: CaseImpact) -> ImpactRegime {
    match r {
        CaseImpact::None => ImpactRegime::None,
        CaseImpact::SingleSided => ImpactRegime::SingleSided,
        CaseImpact::DoubleSided => ImpactRegime::DoubleSided,
    }
}

fn transient_end(e: TransientEnd) -> TransientEndedBy {
    match e {
        TransientEnd::PoincareSettled => TransientEndedBy::PoincareSettled,
        TransientEnd::TimeConstants => TransientEndedBy::TimeConstants,
        TransientEnd::Cap => TransientEndedBy::Cap,
        TransientEnd::ContinuedOrbit => TransientEndedBy::ContinuedOrbit,
    }
}

/// Where a case of a plan sits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CasePlace {
    /// Case id (= plan index = log_time slot).
    pub case_id: u32,
    /// Chain index, for sweeps.
    pub chain: Option<u32>,
    /// Index along the chain.
    pub point_index: Option<u32>,
    /// Sweep direction of the chain.
    pub direction: Option<Direction>,
    /// The case started from a hand-over state.
    pub handover: bool,
}

/// The `/case` message of a case about to run.
pub fn case_info(
    cfg: &RunConfig,
    steps_per_period: u32,
    place: &CasePlace,
    spec: &crate::case::CaseSpec,
) -> CaseInfo {
    let g = &cfg.gears;
    let speed_rpm = spec.speed_rpm;
    let wm = g.mesh_frequencies_rad_s(speed_rpm);
    let integrator = match cfg.integrator.method {
        Method::Rk4 => "rk4",
        Method::Dopri5 => "dopri5",
    };
    CaseInfo {
        case_id: place.case_id,
        label: spec.damper.label().into(),
        sweep_direction: place.direction,
        speed_rpm,
        mesh_frequency_stage1_hz: wm[0] / std::f64::consts::TAU,
        mesh_frequency_stage2_hz: wm[1] / std::f64::consts::TAU,
        system_period_s: g.system_period_s(speed_rpm),
        length_scale_b1_m: g.half_backlash_m[0],
        time_scale_s: 1.0 / g.omega_n_rad_s(),
        integrator: integrator.into(),
        steps_per_period: if cfg.integrator.method == Method::Rk4 { steps_per_period } else { 0 },
        state_samples_per_period: spec.window.samples_per_period,
        state_recorded_periods: spec.window.recorded_periods,
        damper: Some(spec.damper),
        chain_index: place.chain,
        chain: None,
        point_index: place.point_index,
        start: Some(if place.handover {
            CaseStart::Handover
        } else {
            match cfg.integrator.initial_state {
                InitialState::Static => CaseStart::Static,
                InitialState::Seed => CaseStart::Seed,
            }
        }),
        window_periods: Some(spec.window.window_periods),
        poincare_points: Some(spec.window.poincare_points),
    }
}

/// The `/summary` message of a finished case, with the motion class of its stability analysis (or of
/// its stroboscopic points alone).
pub fn summary(
    case_id: u32,
    r: &CaseResult,
    motion: &crate::results::class::Motion,
    lambda_max_1_s: Option<f64>,
) -> SummaryMsg {
    let s = &r.summary;
    let to_map = |m: &std::collections::BTreeMap<&'static str, f64>| {
        m.iter().map(|(k, v)| ((*k).to_string(), *v)).collect::<std::collections::BTreeMap<_, _>>()
    };
    let stats = |k: usize| {
        let st = &s.stages[k];
        MeshForceStats {
            mean_n: st.mesh_force_n.mean,
            max_n: st.mesh_force_n.max,
            dynamic_factor: st.dynamic_factor,
            separated_fraction: st.separated_fraction,
            back_contact_fraction: st.back_side_fraction,
            dte_ppv_um: Some(st.dte_ppv_um),
            impact_regime: Some(impact(st.impact_regime)),
        }
    };
    let class = motion.class;
    let t = &s.transient;
    SummaryMsg {
        case_id,
        ppv_um: to_map(&s.ppv_um),
        motion_class: class,
        period_n: if class == MotionClass::Periodic { motion.period_n } else { None },
        lambda_max_1_s,
        mesh_force_stage1: stats(0),
        mesh_force_stage2: stats(1),
        squeeze_reynolds_number: s.squeeze_reynolds_number,
        steps: s.steps.accepted,
        ppv_recorded_um: (s.recorded_periods > 0).then(|| to_map(&s.ppv_recorded_um)),
        window_periods: Some(s.analysis_periods),
        transient: Some(TransientInfo {
            periods: t.periods,
            duration_s: t.duration_s,
            ended_by: transient_end(t.ended_by),
            settled: t.settled,
            settle_period_n: t.settle_period_n,
            extended_periods: t.extended_periods,
        }),
        motion_reason: Some(motion.reason.name().to_owned()),
        clusters: Some(motion.clusters as u32),
        divergence_rate: motion.divergence_rate.filter(|v| v.is_finite()),
        correlation_dimension: motion.correlation_dimension.filter(|v| v.is_finite()),
        support_force: Some(s.support_force.clone().map(|f| SupportForceStats {
            mean_n: f.mean_n,
            ppv_n: f.ppv_n,
            rms_dynamic_n: f.rms_dynamic_n,
            max_n: f.max_n,
        })),
        film: s.film.clone().map(|f| {
            f.map(|x| FilmStats {
                max_eccentricity_ratio: x.max_eccentricity_ratio,
                max_force_n: x.max_force_n,
                dissipated_power_w: x.dissipated_power_w,
            })
        }),
        end_state: Some(r.end_state),
    }
}

fn state16(y: &[f64]) -> Option<[f64; STATE_DIM]> {
    <[f64; STATE_DIM]>::try_from(y).ok()
}

fn floquet(
    case_id: u32,
    method: FloquetMethod,
    role: FloquetRole,
    n: u32,
    m: &crate::analysis::Multipliers,
    residual: f64,
    iterations: u32,
) -> FloquetResult {
    FloquetResult {
        case_id,
        method,
        period_n: n,
        multipliers_re: m.values.iter().map(|z| z.re).collect(),
        multipliers_im: m.values.iter().map(|z| z.im).collect(),
        max_modulus: m.max_modulus(),
        bifurcation: bifurcation(m.stability),
        seed_wording: m.stability.label().to_string(),
        orbit_residual: residual,
        newton_iterations: iterations,
        precision: m.liouville_error,
        role: Some(role),
        periodic_orbit: Some(true),
        continued: None,
        orbit_state: None,
        at_speed_rpm: None,
    }
}

/// The `/stability/floquet` message of where a family ended (found at `speed_rpm`).
pub fn family_end(
    case_id: u32,
    speed_rpm: f64,
    n: u32,
    y0: &[f64],
    m: &crate::analysis::Multipliers,
) -> FloquetResult {
    let mut f = floquet(case_id, FloquetMethod::Shooting, FloquetRole::FamilyEnd, n, m, 0.0, 0);
    f.orbit_state = state16(y0);
    f.at_speed_rpm = Some(speed_rpm);
    f
}

/// The `/stability/floquet` message of the attractor's orbit.
pub fn attractor(case_id: u32, o: &Orbit) -> FloquetResult {
    let mut f = floquet(
        case_id,
        FloquetMethod::Shooting,
        FloquetRole::Attractor,
        o.n,
        &o.multipliers,
        o.residual,
        o.iterations,
    );
    f.orbit_state = state16(&o.y0);
    f
}

/// The `/stability/floquet` message of the family orbit.
pub fn family(case_id: u32, fam: &Family) -> FloquetResult {
    let o = &fam.orbit;
    let mut f = floquet(
        case_id,
        FloquetMethod::Shooting,
        FloquetRole::Family,
        o.n,
        &o.multipliers,
        o.residual,
        o.iterations,
    );
    f.orbit_state = state16(&o.y0);
    f.continued = Some(fam.continued);
    f
}

/// The `/stability/floquet` message of the seed's steady-state monodromy.
pub fn steady_state(case_id: u32, s: &SteadyState) -> FloquetResult {
    let mut f = floquet(
        case_id,
        FloquetMethod::SteadyState,
        FloquetRole::SteadyState,
        s.n,
        &s.multipliers,
        s.residual,
        0,
    );
    f.periodic_orbit = Some(s.periodic_orbit);
    f
}

/// The `/stability/lyapunov` message (exponents in the model's time unit converted with `wn`; `period`
/// = T in the model's time).
pub fn lyapunov(case_id: u32, e: &Exponents, wn: f64, period: f64) -> LyapunovResult {
    let qr = e.method == ExponentMethod::Qr;
    LyapunovResult {
        case_id,
        method: Some(e.method),
        period_n: e.period_n.filter(|_| !qr),
        exponents_1_s: e.values.iter().map(|l| l * wn).collect(),
        exponents_per_period: e.values.iter().map(|l| l * period).collect(),
        sum_1_s: e.sum * wn,
        mean_trace_1_s: e.mean_trace * wn,
        // the running estimate's fields exist only for a QR spectrum (schema: required by method)
        settle_periods: qr.then_some(e.settle_periods),
        accumulated_periods: qr.then_some(e.periods),
        convergence_1_s: qr.then(|| e.spread.first().copied().unwrap_or(0.0) * wn),
        history: qr.then(|| LyapunovHistory {
            time_s: e.history.iter().map(|h| h.0 / wn).collect(),
            exponents_1_s: e.history.iter().map(|h| h.1.iter().map(|l| l * wn).collect()).collect(),
        }),
        spread_1_s: qr.then(|| e.spread.iter().map(|s| s * wn).collect()),
        pair_spread_1_s: e.pair_spread.filter(|_| qr).map(|s| s * wn),
        extensions: qr.then_some(e.extensions),
        from_orbit: qr.then_some(e.from_orbit),
    }
}

/// All Floquet and Lyapunov messages of a point's stability, in a fixed order: attractor, family,
/// steady state, Lyapunov.
pub fn stability_messages(
    case_id: u32,
    p: &PointStability,
    wn: f64,
    period: f64,
) -> Vec<crate::record::AnyMessage> {
    use crate::record::AnyMessage as A;
    let mut out = Vec::new();
    if let Some(o) = &p.attractor {
        out.push(A::Floquet(attractor(case_id, o)));
    }
    if let Some(f) = &p.family {
        out.push(A::Floquet(family(case_id, f)));
    }
    out.push(A::Floquet(steady_state(case_id, &p.steady_state)));
    if let Some(l) = &p.lyapunov {
        out.push(A::Lyapunov(lyapunov(case_id, l, wn, period)));
    }
    out
}

/// The `/failure` message of a failed point.
pub fn failure(case_id: u32, e: &crate::case::CaseError) -> CaseFailure {
    CaseFailure { case_id, kind: failure_kind(e.kind()), message: e.to_string() }
}

/// The `/modes` message of a configuration (`chain`: the map chain value it belongs to): the linearised
/// model's modes (`model::modes::damped_modes`) and the mesh frequencies per rpm.
pub fn modes(cfg: &RunConfig, chain: Option<CaseChain>) -> Result<ModesResult, crate::integrate::EvalError> {
    let modes = crate::model::modes::damped_modes(&cfg.gears)?
        .into_iter()
        .map(|m| ModeInfo { frequency_hz: m.frequency_hz, damping_ratio: m.damping_ratio })
        .collect();
    let per_rpm = cfg.gears.mesh_frequencies_rad_s(1.0).map(|w| w / std::f64::consts::TAU);
    Ok(ModesResult { chain, mesh_frequency_per_rpm_hz: per_rpm, modes })
}

/// What a finished case computed, for [`point_facts`].
#[derive(Debug, Clone, Copy)]
pub struct PointInputs<'a> {
    /// The case.
    pub result: &'a CaseResult,
    /// Its motion class (as recorded in its `/summary`).
    pub motion: &'a crate::results::class::Motion,
    /// Its stability, when analysed.
    pub stability: Option<&'a PointStability>,
}

/// The typed facts of a finished point for the plan-level results ([`PointFacts`]): the values its
/// `/summary`, `/poincare`, `/state` and `/stability/floquet` messages are written from, handed on
/// without reading a message back. `section` and `history` are the recorded (physical) stroboscopic
/// points and the range of the recorded history; `family_end` where the previous family ended.
pub fn point_facts<'a>(
    case_id: u32,
    cfg: &RunConfig,
    inputs: &PointInputs<'_>,
    section: &'a [StateRow],
    history: StateRange,
    family_end: Option<(f64, (f64, f64))>,
) -> PointFacts<'a> {
    let s = &inputs.result.summary;
    let (motion, p) = (inputs.motion, inputs.stability);
    let wn = cfg.gears.omega_n_rad_s();
    let critical = |m: &crate::analysis::Multipliers| (m.critical.re, m.critical.im);
    let family = p.and_then(|p| p.family.as_ref()).map(|f| FamilyPoint {
        stability: f.orbit.multipliers.stability,
        critical: critical(&f.orbit.multipliers),
        continued: f.continued,
        seed: f.orbit.seed(s.speed_rpm),
    });
    let max_multiplier = p.map(|p| match &p.attractor {
        Some(o) => (o.multipliers.max_modulus(), MultiplierRole::Attractor),
        None => (p.steady_state.multipliers.max_modulus(), MultiplierRole::SteadyState),
    });
    let class = motion.class;
    PointFacts {
        speed_rpm: s.speed_rpm,
        case_id,
        scales: Scales { length_m: cfg.gears.half_backlash_m[0], time_s: 1.0 / wn },
        class,
        period_n: if class == MotionClass::Periodic { motion.period_n } else { None },
        lambda_1_s: p.and_then(|p| p.lyapunov.as_ref()).map(|l| l.leading().0 * wn),
        ppv_um: LATERAL.map(|k| s.ppv_um.get(k).copied().unwrap_or(0.0)),
        support_force_max_n: Some(s.support_force.clone().map(|f| f.max_n)),
        section,
        history,
        family,
        family_end,
        settled: s.transient.settled,
        max_multiplier,
    }
}
