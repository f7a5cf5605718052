//! The gear model's sweep points: each point of a chain is one recorded case ([`run_recorded_case`]),
//! written as one group of messages. Its [`GearPoint`] for the plan-level results is built from the typed
//! values the case computed ([`convert::point_facts`]) by the function every reader applies to the
//! recorded messages ([`crate::results::point::PointFacts::point`]), so the sweep-level results
//! recomputed from a recording equal the recorded ones.

use super::continuation::{PointEnd, PointSolver};
use super::refine::{FamilyShooter, approach_family_end};
use crate::analysis::Multipliers;
use crate::case::stability::{StabilityOptions, continue_family, gear_settings};
use crate::case::{CaseSpec, Completion, Interrupt, Setup, Start, TransientSpec, WindowSpec};
use crate::config::RunConfig;
use crate::produce::{
    CaseOutcome, CasePlace, Grouping, ProduceError, RecordedCase, convert, run_recorded_case,
};
use crate::record::{AnyMessage, CaseChain, STATE_DIM};
use crate::results::plan::{Chain, Plan};
use crate::results::point::{FamilySeed, GearPoint};
use crate::vocab::DamperKind;

/// The continuation of a family orbit of the gear model at any speed (for the fold approach and the
/// refinement).
#[derive(Debug)]
pub struct GearShooter<'a> {
    /// Configuration.
    pub cfg: &'a RunConfig,
    /// Setup.
    pub setup: &'a Setup,
    /// Damper of the chain.
    pub damper: DamperKind,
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
        CaseSpec { speed_rpm, damper: chain.damper, start, transient, window, continued_orbit: None }
    }

    /// The continued family orbit at `speed_rpm` from `seed` when it is stable with |μ|max ≤
    /// `study.lyapunov_certify_max_modulus`: its state at phase 0 ends a continued point's transient
    /// ([`CaseSpec::continued_orbit`]). A shooting that fails or does not converge gives none (the
    /// point's own analysis reports it).
    fn continued_orbit(
        cfg: &RunConfig,
        setup: &Setup,
        damper: crate::vocab::DamperKind,
        opts: &StabilityOptions,
        speed_rpm: f64,
        seed: &FamilySeed,
    ) -> Option<Vec<f64>> {
        let mut shooter = GearShooter { cfg, setup, damper, opts };
        let (orbit, m) = shooter.family_at(speed_rpm, seed).ok()??;
        (m.stability == crate::analysis::Stability::Stable
            && m.max_modulus() <= cfg.study.lyapunov_certify_max_modulus)
            .then_some(orbit.y0)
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
        let mut spec = GearChain::spec(cfg, setup, plan, chain, speed_rpm, start);
        let opts = GearChain::options(cfg, plan, speed_rpm);
        if start.is_some()
            && cfg.study.transient_orbit_tolerance > 0.0
            && let Some(seed) = family
        {
            spec.continued_orbit =
                GearChain::continued_orbit(cfg, setup, chain.damper, &opts, speed_rpm, seed);
        }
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
        let (end, point) = match outcome {
            Completion::Interrupted => return Ok(Completion::Interrupted),
            Completion::Done(CaseOutcome::Failed(_)) => {
                (PointEnd { end_state: None, family: None }, GearPoint::failed(speed_rpm, case_id))
            }
            Completion::Done(CaseOutcome::Done { result, stability, motion, section, history }) => {
                let fam = stability.as_ref().and_then(|p| p.family.as_ref());
                // The previous family did not continue here: approach where it ended.
                let mut family_end = None;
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
                            family_end = Some((at, (m.critical.re, m.critical.im)));
                        }
                        Ok(None) => {}
                        Err(e) => return Err(ProduceError::Setup(e)),
                    }
                }
                let facts = convert::PointInputs {
                    result: &result,
                    motion: &motion,
                    stability: stability.as_deref(),
                };
                let point =
                    convert::point_facts(case_id, cfg, &facts, &section, *history, family_end).point();
                let end = PointEnd {
                    end_state: Some(result.end_state.to_vec()),
                    family: fam.map(|f| f.orbit.seed(speed_rpm)),
                };
                (end, point)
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
        self.points.push(point);
        (self.emit)(group)?;
        (self.on_point)();
        Ok(Completion::Done(end))
    }
}
