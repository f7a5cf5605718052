//! One continuation chain, sequential: each point starts at τ = 0 (excitation phase 0) from the previous
//! point's end state — an integer number of periods after its own start, so at phase 0 too — and
//! continues the previous point's family orbit. The first point starts from the model's own initial
//! state with the full transient. A failed point is kept as failed and the chain continues from the last
//! good state.
//!
//! Generic over a [`PointSolver`]; [`ParametrisedChain`] solves any periodically forced system with a
//! parameter (the continuation tests run the Duffing and Mathieu oscillators through it), and the gear
//! model's recorded points plug in through `sweep::gear`. Both run each point's transient and window
//! through the same core (`case::core`), the shooting and Floquet analysis through the same
//! `case::stability::point_stability`, and the approach to where a family ended through the same
//! `sweep::refine::approach_family_end`.

use super::refine::FamilyShooter;
use crate::analysis::{Integrator, Multipliers};
use crate::case::TransientSpec;
use crate::case::core::{CoreError, SpanObserver, run_point_core};
use crate::case::stability::{StabilityOptions, SystemSettings, continue_family, point_stability};
use crate::case::{Completion, Interrupt};
use crate::integrate::{DenseOutput, Jacobian, Limits, Observer, Rk4, State, StepInfo};
use crate::results::point::{FamilyPoint, FamilySeed, PointSummary};
use std::ops::ControlFlow;

/// How a point ended, for the chain's hand-over.
#[derive(Debug, Clone, PartialEq)]
pub struct PointEnd {
    /// End state (None: the point failed; the chain continues from the last good state).
    pub end_state: Option<Vec<f64>>,
    /// Family orbit to continue at the next point.
    pub family: Option<FamilySeed>,
}

/// Where a chain starts: its first point with a fresh start, or (resume) later with a hand-over.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChainStart {
    /// Index of the first point to compute.
    pub first: usize,
    /// Hand-over state (None = fresh start).
    pub state: Option<Vec<f64>>,
    /// Family seed.
    pub family: Option<FamilySeed>,
}

/// Computes one point of a chain.
pub trait PointSolver {
    /// Errors that stop the chain (not failures of a point, which are outcomes).
    type Error;
    /// Solve point `index` at parameter `param` from `start` (None: the chain's fresh start), continuing
    /// `family`.
    fn solve(
        &mut self,
        index: usize,
        param: f64,
        start: Option<&[f64]>,
        family: Option<&FamilySeed>,
        interrupt: &Interrupt,
    ) -> Result<Completion<PointEnd>, Self::Error>;
}

/// Run the chain over `params` (in chain order) from `start`.
pub fn run_chain<S: PointSolver + ?Sized>(
    solver: &mut S,
    params: &[f64],
    start: ChainStart,
    interrupt: &Interrupt,
) -> Result<Completion<()>, S::Error> {
    let ChainStart { first, mut state, mut family } = start;
    for (index, &param) in params.iter().enumerate().skip(first) {
        if interrupt.is_set() {
            return Ok(Completion::Interrupted);
        }
        match solver.solve(index, param, state.as_deref(), family.as_ref(), interrupt)? {
            Completion::Interrupted => return Ok(Completion::Interrupted),
            Completion::Done(end) => {
                if let Some(s) = end.end_state {
                    state = Some(s);
                    family = end.family;
                }
            }
        }
    }
    Ok(Completion::Done(()))
}

/// A periodically forced system with a parameter.
pub trait Parametrised {
    /// The system at one parameter value.
    type System: Jacobian;
    /// The system at `param`.
    fn system(&self, param: f64) -> Self::System;
    /// Forcing period at `param`.
    fn period(&self, param: f64) -> f64;
    /// RK4 steps per period at `param`.
    fn steps_per_period(&self, param: f64) -> u32;
    /// State of a chain's first point.
    fn initial_state(&self) -> Vec<f64>;
    /// Components whose peak-to-peak values are observed.
    fn observed(&self) -> Vec<usize>;
}

/// Settings of [`ParametrisedChain`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSettings {
    /// Transient of a chain's first point (the gear model's is `TransientSpec::fresh`).
    pub fresh: TransientSpec,
    /// Transient of a continued point (the gear model's is `TransientSpec::continuation`).
    pub continued: TransientSpec,
    /// Window periods (PPV) = stroboscopic points recorded.
    pub window_periods: u32,
    /// Stability analysis.
    pub stability: StabilityOptions,
    /// End a continued point's transient on the continued family orbit when it is stable with |μ|max ≤
    /// this (the gear chain's `study.lyapunov_certify_max_modulus`; `None`: never, the full transient).
    pub continued_orbit_max_modulus: Option<f64>,
}

/// A point of a [`ParametrisedChain`].
#[derive(Debug, Clone, PartialEq)]
pub struct SolvedPoint {
    /// Summary for the sweep-level analysis.
    pub summary: PointSummary,
    /// Periods of its transient.
    pub transient_periods: u64,
    /// λ1 and its spread (per time unit), if computed.
    pub lambda: Option<(f64, f64)>,
    /// End state (the hand-over to the next point).
    pub end_state: Vec<f64>,
}

/// Solves the points of a chain of a [`Parametrised`] system and keeps their summaries.
#[derive(Debug)]
pub struct ParametrisedChain<'a, P: Parametrised> {
    /// The system family.
    pub model: &'a P,
    /// Settings.
    pub settings: ChainSettings,
    /// Solved points, in chain order.
    pub points: Vec<SolvedPoint>,
}

/// The span's observer: PPV of the observed components and the range of every component from the step
/// ends and three dense-output points per step, and the stroboscopic points at the multiples of the
/// period (as the gear model's window observer takes them).
struct Window<'a> {
    observed: &'a [usize],
    period: f64,
    next_period: u32,
    min: Vec<f64>,
    max: Vec<f64>,
    all_min: Vec<f64>,
    all_max: Vec<f64>,
    points: Vec<Vec<f64>>,
    buf: Vec<f64>,
}

impl Observer for Window<'_> {
    fn on_step(&mut self, info: &StepInfo, state: &State, dense: &dyn DenseOutput) -> ControlFlow<()> {
        let h = info.t_new - info.t_old;
        for k in 1..=4 {
            let t = info.t_old + h * f64::from(k) / 4.0;
            if k == 4 {
                self.buf.copy_from_slice(&state.y);
            } else {
                dense.interpolate(t, &mut self.buf);
            }
            for (j, &c) in self.observed.iter().enumerate() {
                self.min[j] = self.min[j].min(self.buf[c]);
                self.max[j] = self.max[j].max(self.buf[c]);
            }
            for (c, v) in self.buf.iter().enumerate() {
                self.all_min[c] = self.all_min[c].min(*v);
                self.all_max[c] = self.all_max[c].max(*v);
            }
        }
        let eps = 1e-9 * h;
        let tp = f64::from(self.next_period) * self.period;
        if (info.t_new - tp).abs() <= eps || info.t_new > tp {
            dense.interpolate(tp.min(info.t_new), &mut self.buf);
            self.points.push(self.buf.clone());
            self.next_period += 1;
        }
        ControlFlow::Continue(())
    }
}

impl SpanObserver for Window<'_> {}

impl<P: Parametrised> ParametrisedChain<'_, P> {
    fn settings_at(&self, param: f64) -> SystemSettings {
        SystemSettings {
            period: self.model.period(param),
            integrator: Integrator::Rk4 { steps_per_period: self.model.steps_per_period(param) },
            limits: Limits::default(),
        }
    }
}

impl<P: Parametrised> PointSolver for ParametrisedChain<'_, P> {
    type Error = crate::analysis::AnalysisError;

    fn solve(
        &mut self,
        index: usize,
        param: f64,
        start: Option<&[f64]>,
        family: Option<&FamilySeed>,
        interrupt: &Interrupt,
    ) -> Result<Completion<PointEnd>, Self::Error> {
        let mut sys = self.model.system(param);
        let st = self.settings_at(param);
        let n = self.model.initial_state().len();
        let mut rk = Rk4::with_steps_per_period(n, st.period, self.model.steps_per_period(param))?;
        let y0 = start.map_or_else(|| self.model.initial_state(), <[f64]>::to_vec);
        let mut state = State::new(0.0, y0);
        let s = &self.settings;
        let spec = if start.is_none() { &s.fresh } else { &s.continued };
        let observed = self.model.observed();
        let mut w = Window {
            observed: &observed,
            period: st.period,
            next_period: 1,
            min: vec![f64::INFINITY; observed.len()],
            max: vec![f64::NEG_INFINITY; observed.len()],
            all_min: vec![f64::INFINITY; n],
            all_max: vec![f64::NEG_INFINITY; n],
            points: Vec::with_capacity(s.window_periods as usize),
            buf: vec![0.0; n],
        };
        let stop = || interrupt.is_set();
        let t_end = f64::from(s.window_periods) * st.period;
        // a continued point ends its transient on the continued stable orbit (as the gear chain does)
        let orbit = match (start, family) {
            (Some(_), Some(seed)) => continue_family(&mut sys, &st, &s.stability, seed)?
                .filter(|o| {
                    o.multipliers.stability == crate::analysis::Stability::Stable
                        && s.continued_orbit_max_modulus.is_some_and(|b| o.multipliers.max_modulus() <= b)
                })
                .map(|o| o.y0),
            _ => None,
        };
        let report = match run_point_core(
            &mut sys,
            &mut rk,
            &mut state,
            st.period,
            spec,
            orbit.as_deref(),
            &[t_end],
            &st.limits,
            &mut w,
            &stop,
        ) {
            Ok(Completion::Done(r)) => r,
            Ok(Completion::Interrupted) => return Ok(Completion::Interrupted),
            Err(CoreError::Transient(e)) => return Err(e),
            Err(CoreError::Span(e)) => return Err(e.into()),
        };
        let (periods, settled) = (report.transient.periods, report.transient.settle_n.is_some());
        let points = std::mem::take(&mut w.points);
        let end = state.y.clone();
        let p = match point_stability(&mut sys, &st, &end, &points, family, &s.stability, interrupt)? {
            Completion::Done(p) => p,
            Completion::Interrupted => return Ok(Completion::Interrupted),
        };
        // A family that did not continue to this point: approach where it ended (a fold ends a branch there).
        let family_end = match (family, &p.family) {
            (Some(seed), f) if !f.as_ref().is_some_and(|f| f.continued) => {
                let tol = (param - seed.param).abs() / 1024.0;
                super::refine::approach_family_end(self, seed, param, tol)?
                    .map(|(at, _, m)| (at, (m.critical.re, m.critical.im)))
            }
            _ => None,
        };
        let family_point = p.family.as_ref().map(|f| FamilyPoint {
            stability: f.orbit.multipliers.stability,
            critical: (f.orbit.multipliers.critical.re, f.orbit.multipliers.critical.im),
            continued: f.continued,
            seed: f.orbit.seed(param),
        });
        let orbit_points = match p.motion.period_n {
            Some(k) => points[points.len().saturating_sub(k as usize)..].to_vec(),
            None => Vec::new(),
        };
        let size = w.all_min.iter().zip(&w.all_max).map(|(a, b)| (b - a) * (b - a)).sum::<f64>().sqrt();
        let summary = PointSummary {
            param,
            id: index as u32,
            failed: false,
            class: p.motion.class,
            period_n: p.motion.period_n,
            ppv: w.min.iter().zip(&w.max).map(|(a, b)| b - a).collect(),
            orbit_points,
            size,
            family: family_point,
            extra: Vec::new(),
            settled,
            family_end,
        };
        let lambda = p.lyapunov.as_ref().map(|l| l.leading());
        self.points.push(SolvedPoint { summary, transient_periods: periods, lambda, end_state: end.clone() });
        Ok(Completion::Done(PointEnd { end_state: Some(end), family: p.family.map(|f| f.orbit.seed(param)) }))
    }
}

impl<P: Parametrised> FamilyShooter for ParametrisedChain<'_, P> {
    type Error = crate::analysis::AnalysisError;

    fn family_at(
        &mut self,
        param: f64,
        seed: &FamilySeed,
    ) -> Result<Option<(FamilySeed, Multipliers)>, Self::Error> {
        let mut sys = self.model.system(param);
        let st = self.settings_at(param);
        Ok(continue_family(&mut sys, &st, &self.settings.stability, seed)?
            .map(|o| (o.seed(param), o.multipliers)))
    }
}
