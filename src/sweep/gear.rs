//! The gear model's sweep points: each point of a chain is one recorded case ([`run_recorded_case`]),
//! written as one group of messages; its [`PointSummary`] for the sweep-level analysis is built from those
//! messages ([`point_summary`]) — the same function any reader of the file uses, so the sweep-level
//! results recomputed from a recording equal the recorded ones.

use super::continuation::{PointEnd, PointSolver};
use super::events::{FamilyPoint, FamilyShooter, PointSummary, approach_family_end};
use super::plan::{Chain, Plan};
use crate::analysis::{Multipliers, Stability};
use crate::case::stability::{Class, FamilySeed, StabilityOptions, continue_family, gear_settings};
use crate::case::{CaseSpec, Completion, Interrupt, LATERAL, Setup, Start, TransientSpec, WindowSpec};
use crate::config::RunConfig;
use crate::produce::{
    CaseOutcome, CasePlace, Grouping, ProduceError, RecordedCase, convert, run_recorded_case,
};
use crate::record::{
    AnyMessage, Bifurcation, CaseChain, CaseInfo, CaseSummary, FloquetResult, FloquetRole, MapCell,
    MotionClass, MultiplierRole, PoincareSet, STATE_DIM, StateBlock,
};

fn stability_of(b: Bifurcation) -> Stability {
    match b {
        Bifurcation::None => Stability::Stable,
        Bifurcation::Marginal => Stability::Marginal,
        Bifurcation::SaddleNode => Stability::SaddleNode,
        Bifurcation::PeriodDoubling => Stability::PeriodDoubling,
        Bifurcation::NeimarkSacker => Stability::NeimarkSacker,
    }
}

fn class_of(c: MotionClass) -> Class {
    match c {
        MotionClass::Periodic => Class::Periodic,
        MotionClass::QuasiPeriodic => Class::QuasiPeriodic,
        MotionClass::Chaotic => Class::Chaotic,
        MotionClass::Unclassified => Class::Unresolved,
    }
}

/// Physical (m, m/s) → dimensionless state with the case's scales.
fn dimensionless(case: &CaseInfo, x: &[f64; STATE_DIM]) -> Vec<f64> {
    let (lb, vb) = (case.length_scale_b1_m, case.length_scale_b1_m / case.time_scale_s);
    x.iter().enumerate().map(|(i, v)| v / if i % 2 == 0 { lb } else { vb }).collect()
}

/// The messages of one recorded point, by type.
#[derive(Debug, Default)]
pub struct PointMessages<'a> {
    /// `/case`.
    pub case: Option<&'a CaseInfo>,
    /// `/state` blocks.
    pub states: Vec<&'a StateBlock>,
    /// `/poincare`.
    pub poincare: Option<&'a PoincareSet>,
    /// `/stability/floquet`.
    pub floquet: Vec<&'a FloquetResult>,
    /// `/summary`.
    pub summary: Option<&'a CaseSummary>,
    /// A `/failure` was recorded.
    pub failed: bool,
}

impl<'a> PointMessages<'a> {
    /// Sort a group of messages by type.
    pub fn of(group: &'a [AnyMessage]) -> Self {
        let mut m = Self::default();
        for msg in group {
            match msg {
                AnyMessage::Case(c) => m.case = Some(c),
                AnyMessage::State(s) => m.states.push(s),
                AnyMessage::Poincare(p) => m.poincare = Some(p),
                AnyMessage::Floquet(f) => m.floquet.push(f),
                AnyMessage::Summary(s) => m.summary = Some(s),
                AnyMessage::Failure(_) => m.failed = true,
                AnyMessage::Pressure(_)
                | AnyMessage::Lyapunov(_)
                | AnyMessage::Sweep(_)
                | AnyMessage::Map(_)
                | AnyMessage::Raw { .. } => {}
            }
        }
        m
    }
}

/// The sweep-level view of one recorded point (module docs). `None` when the point is incomplete.
pub fn point_summary(m: &PointMessages<'_>) -> Option<PointSummary> {
    let case = m.case?;
    let base = |failed| PointSummary {
        param: case.speed_rpm,
        id: case.case_id,
        failed,
        class: Class::Unresolved,
        period_n: None,
        ppv: Vec::new(),
        orbit_points: Vec::new(),
        size: 0.0,
        family: None,
        extra: Vec::new(),
        settled: false,
        family_end: None,
    };
    if m.failed {
        return Some(base(true));
    }
    let s = m.summary?;
    let class = class_of(s.motion_class);
    let ppv = LATERAL.iter().map(|k| s.ppv_um.get(*k).copied().unwrap_or(0.0)).collect();
    let orbit_points = match (s.period_n, m.poincare) {
        (Some(n), Some(p)) if class == Class::Periodic => p.points
            [p.points.len().saturating_sub(n as usize)..]
            .iter()
            .map(|x| dimensionless(case, x))
            .collect(),
        _ => Vec::new(),
    };
    // Attractor size: norm of the per-component range of the recorded history (or of the stroboscopic
    // points without one), dimensionless.
    let mut lo = [f64::INFINITY; STATE_DIM];
    let mut hi = [f64::NEG_INFINITY; STATE_DIM];
    let mut add = |x: &[f64; STATE_DIM]| {
        let y = dimensionless(case, x);
        for i in 0..STATE_DIM {
            lo[i] = lo[i].min(y[i]);
            hi[i] = hi[i].max(y[i]);
        }
    };
    if m.states.is_empty() {
        m.poincare.iter().flat_map(|p| p.points.iter()).for_each(&mut add);
    } else {
        m.states.iter().flat_map(|b| b.rows.iter()).for_each(&mut add);
    }
    let size = lo.iter().zip(&hi).filter(|(a, b)| b >= a).map(|(a, b)| (b - a) * (b - a)).sum::<f64>().sqrt();
    let family = m.floquet.iter().find(|f| f.role == Some(FloquetRole::Family)).and_then(|f| {
        Some(FamilyPoint {
            stability: stability_of(f.bifurcation),
            critical: (*f.multipliers_re.first()?, *f.multipliers_im.first()?),
            continued: f.continued.unwrap_or(false),
            seed: FamilySeed { param: case.speed_rpm, n: f.period_n, y0: f.orbit_state?.to_vec() },
        })
    });
    let family_end = m
        .floquet
        .iter()
        .find(|f| f.role == Some(FloquetRole::FamilyEnd))
        .and_then(|f| Some((f.at_speed_rpm?, (*f.multipliers_re.first()?, *f.multipliers_im.first()?))));
    let extra = s.support_force.as_ref().map(|f| f.iter().map(|x| x.max_n).collect()).unwrap_or_default();
    Some(PointSummary {
        class,
        period_n: s.period_n,
        ppv,
        orbit_points,
        size,
        family,
        extra,
        settled: s.transient.as_ref().is_some_and(|t| t.settled),
        family_end,
        ..base(false)
    })
}

/// The map's view of one recorded point (a `/map` cell), from its messages like [`point_summary`]. `None`
/// when the point is incomplete.
pub fn map_cell(m: &PointMessages<'_>) -> Option<MapCell> {
    m.case?;
    let empty = MapCell {
        failed: false,
        motion_class: MotionClass::Unclassified,
        period_n: None,
        lambda_1_s: None,
        max_multiplier: None,
        multiplier_role: None,
        ppv_x1_um: None,
        ppv_y1_um: None,
        support_force_max_n: None,
    };
    if m.failed {
        return Some(MapCell { failed: true, ..empty });
    }
    let s = m.summary?;
    let role = |r: FloquetRole| m.floquet.iter().find(|f| f.role == Some(r));
    let (max_multiplier, multiplier_role) =
        match (role(FloquetRole::Attractor), role(FloquetRole::SteadyState)) {
            (Some(f), _) => (Some(f.max_modulus), Some(MultiplierRole::Attractor)),
            (None, Some(f)) => (Some(f.max_modulus), Some(MultiplierRole::SteadyState)),
            (None, None) => (None, None),
        };
    Some(MapCell {
        motion_class: s.motion_class,
        period_n: s.period_n,
        lambda_1_s: s.lambda_max_1_s,
        max_multiplier,
        multiplier_role,
        ppv_x1_um: s.ppv_um.get("x1_m").copied(),
        ppv_y1_um: s.ppv_um.get("y1_m").copied(),
        support_force_max_n: s.support_force.as_ref().map(|f| [f[0].max_n, f[1].max_n, f[2].max_n]),
        ..empty
    })
}

/// A finished point as the sweep-level and map-level results see it.
#[derive(Debug, Clone, PartialEq)]
pub struct GearPoint {
    /// For `/sweep`.
    pub summary: PointSummary,
    /// For `/map`.
    pub cell: MapCell,
}

/// [`point_summary`] and [`map_cell`] of one recorded point.
pub fn gear_point(m: &PointMessages<'_>) -> Option<GearPoint> {
    Some(GearPoint { summary: point_summary(m)?, cell: map_cell(m)? })
}

/// Names of the extra quantities of a gear [`PointSummary`] (largest transmitted |F| per support).
pub const EXTRA: [&str; 3] = ["support_1", "support_2", "gear4_bearing"];

/// The continuation of a family orbit of the gear model at any speed (for the fold approach and the
/// refinement).
#[derive(Debug)]
pub struct GearShooter<'a> {
    /// Configuration.
    pub cfg: &'a RunConfig,
    /// Setup.
    pub setup: &'a Setup,
    /// Damper of the chain.
    pub damper: crate::config::DamperKind,
    /// Stability options (Newton settings).
    pub opts: &'a StabilityOptions,
}

impl FamilyShooter for GearShooter<'_> {
    type Error = crate::case::CaseError;

    fn family_at(
        &mut self,
        speed_rpm: f64,
        seed: &FamilySeed,
    ) -> Result<Option<(FamilySeed, Multipliers)>, Self::Error> {
        let mut m = self.setup.model(self.cfg, speed_rpm, self.damper)?;
        let st = gear_settings(self.cfg, self.setup, speed_rpm);
        Ok(continue_family(&mut m, &st, self.opts, seed)
            .map_err(|source| crate::case::CaseError::Analysis { speed_rpm, source })?
            .map(|o| (o.seed(speed_rpm), o.multipliers)))
    }
}

/// Solves the points of one chain of a plan, recording each as one group.
pub struct GearChain<'a> {
    /// Configuration.
    pub cfg: &'a RunConfig,
    /// Setup.
    pub setup: &'a Setup,
    /// The plan.
    pub plan: &'a Plan,
    /// The chain.
    pub chain: &'a Chain,
    /// Hands a finished point's group to the recording.
    pub emit: &'a (dyn Fn(Vec<AnyMessage>) -> Result<(), crate::record::thread::WriterStopped> + Sync),
    /// The solved points, in chain order.
    pub points: Vec<GearPoint>,
    /// Called after each finished point (progress).
    pub on_point: &'a (dyn Fn() + Sync),
}

impl std::fmt::Debug for GearChain<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GearChain")
            .field("chain", &self.chain.index)
            .field("points", &self.points.len())
            .finish()
    }
}

impl GearChain<'_> {
    /// The stability options of a point at `speed_rpm` (all 16 exponents at the plan's full-spectrum speeds).
    pub fn options(cfg: &RunConfig, plan: &Plan, speed_rpm: f64) -> StabilityOptions {
        let mut opts = StabilityOptions::study(cfg, 1.0 / cfg.gears.omega_n_rad_s());
        if let Some(l) = opts.lyapunov.as_mut()
            && Plan::listed(&plan.points.full_spectrum_at_rpm, speed_rpm)
        {
            l.exponents = STATE_DIM;
        }
        opts
    }

    /// The case of point `index` at `speed_rpm`.
    pub fn spec(
        cfg: &RunConfig,
        setup: &Setup,
        plan: &Plan,
        chain: &Chain,
        speed_rpm: f64,
        start: Option<&[f64]>,
    ) -> CaseSpec {
        let mut window = WindowSpec::study(cfg);
        if Plan::listed(&plan.points.history_at_rpm, speed_rpm) {
            window.recorded_periods = window.recorded_periods.max(plan.points.history_periods);
        }
        let (start, transient) = match start.and_then(|s| <[f64; STATE_DIM]>::try_from(s).ok()) {
            Some(s) => (Start::Handover(s), TransientSpec::continuation(cfg, setup, speed_rpm)),
            None => (Start::Configured, TransientSpec::fresh(cfg, setup, speed_rpm)),
        };
        CaseSpec { speed_rpm, damper: chain.damper, start, transient, window }
    }
}

impl PointSolver for GearChain<'_> {
    type Error = ProduceError;

    fn solve(
        &mut self,
        index: usize,
        speed_rpm: f64,
        start: Option<&[f64]>,
        family: Option<&FamilySeed>,
        interrupt: &Interrupt,
    ) -> Result<Completion<PointEnd>, Self::Error> {
        let (cfg, setup, plan, chain) = (self.cfg, self.setup, self.plan, self.chain);
        let spec = GearChain::spec(cfg, setup, plan, chain, speed_rpm, start);
        let opts = GearChain::options(cfg, plan, speed_rpm);
        let case_id = chain.case_ids[index];
        let req = RecordedCase {
            cfg,
            setup,
            place: CasePlace {
                case_id,
                chain: Some(chain.index),
                point_index: Some(index as u32),
                direction: Some(chain.direction),
                handover: start.is_some(),
            },
            spec,
            stability: Some(&opts),
            family_seed: family,
            pressure_fields: Plan::listed(&plan.points.pressure_at_rpm, speed_rpm),
        };
        let mut group = Vec::new();
        let outcome = run_recorded_case(
            &req,
            Grouping::PerPoint,
            &mut |g| {
                group.extend(g);
                Ok(())
            },
            interrupt,
        )?;
        let end = match outcome {
            Completion::Interrupted => return Ok(Completion::Interrupted),
            Completion::Done(CaseOutcome::Failed(_)) => PointEnd { end_state: None, family: None },
            Completion::Done(CaseOutcome::Done { result, stability }) => {
                let fam = stability.as_ref().and_then(|p| p.family.as_ref());
                // The previous family did not continue here: approach where it ended.
                if let Some(seed) = family
                    && !fam.is_some_and(|f| f.continued)
                {
                    let mut shooter = GearShooter { cfg, setup, damper: chain.damper, opts: &opts };
                    let tol = (speed_rpm - seed.param).abs() / 1024.0;
                    match approach_family_end(&mut shooter, seed, speed_rpm, tol) {
                        Ok(Some((at, s, m))) => {
                            let msg = AnyMessage::Floquet(convert::family_end(case_id, at, s.n, &s.y0, &m));
                            // before the /summary, which closes the point's group
                            let last = group.len().saturating_sub(1);
                            group.insert(last, msg);
                        }
                        Ok(None) => {}
                        Err(e) => return Err(ProduceError::Setup(e)),
                    }
                }
                PointEnd {
                    end_state: Some(result.end_state.to_vec()),
                    family: fam.map(|f| f.orbit.seed(speed_rpm)),
                }
            }
        };
        // A map chain's configuration value belongs to the chain: it goes on the point's /case here.
        if let Some(v) = &chain.variant {
            for m in &mut group {
                if let AnyMessage::Case(c) = m {
                    c.chain = Some(CaseChain { key: v.key.clone(), value: v.value });
                }
            }
        }
        if let Some(p) = gear_point(&PointMessages::of(&group)) {
            self.points.push(p);
        }
        (self.emit)(group)?;
        (self.on_point)();
        Ok(Completion::Done(end))
    }
}
