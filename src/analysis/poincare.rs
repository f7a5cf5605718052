//! Poincaré sections as integration observers: stroboscopic (every system period `T`, docs/outputs.md) and
//! hyperplane `⟨a, y⟩ = b` crossings located on the stepper's dense output.
//!
//! Stroboscopic sampling: with RK4 and an integer number of steps per period the samples land exactly on step
//! ends (the stepper computes `t_origin + k·h`), and the state is taken as is; any other sample time inside a
//! step is interpolated with the dense output (Hairer–Nørsett–Wanner I, §II.6). Hyperplane crossings are
//! located by the Illinois variant of regula falsi (Dowell & Jarratt, BIT 11 (1971) 168–174) on the dense
//! output, as in Hénon's and ChaosTools' `poincaresos`.
//!
//! [`run_transient`] ends a transient when successive stroboscopic points repeat, or after a maximum duration —
//! whichever comes first, and says which (docs/outputs.md).

use std::ops::ControlFlow;

use super::{AnalysisError, check_finite, positive};
use crate::integrate::{
    DenseOutput, Limits, Observer, OdeSystem, State, Stats, StepInfo, Stepper, integrate,
};

/// A point of a Poincaré section.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SectionPoint {
    /// Time of the point.
    pub t: f64,
    /// State at `t`.
    pub y: Vec<f64>,
}

/// Observer collecting the state at `t0 + k·T`, `k = 0, 1, …`: every sample time inside an integrated step
/// (including `t0` itself when the integration starts there).
#[derive(Debug, Clone)]
pub struct Stroboscopic {
    t0: f64,
    period: f64,
    next: u64,
    max_points: usize,
    points: Vec<SectionPoint>,
}

impl Stroboscopic {
    /// Samples at `t0 + k·period`; stops the integration (`ControlFlow::Break`) after `max_points` points.
    pub fn new(t0: f64, period: f64, max_points: usize) -> Result<Self, AnalysisError> {
        positive("period", period)?;
        if !t0.is_finite() {
            return Err(AnalysisError::InvalidSetting { field: "t0", value: t0, allowed: "finite" });
        }
        Ok(Self { t0, period, next: 0, max_points, points: Vec::with_capacity(max_points.min(1 << 16)) })
    }

    /// Points collected so far.
    pub fn points(&self) -> &[SectionPoint] {
        &self.points
    }

    /// The collected points.
    pub fn into_points(self) -> Vec<SectionPoint> {
        self.points
    }
}

impl Observer for Stroboscopic {
    fn on_step(&mut self, info: &StepInfo, state: &State, dense: &dyn DenseOutput) -> ControlFlow<()> {
        let h = info.t_new - info.t_old;
        let tol = 1e-9 * h.abs();
        loop {
            if self.points.len() >= self.max_points {
                return ControlFlow::Break(());
            }
            let ts = self.t0 + self.next as f64 * self.period;
            if ts > info.t_new + tol {
                return ControlFlow::Continue(());
            }
            self.next += 1;
            if ts < info.t_old - tol {
                continue; // before the integration started
            }
            let y = if (ts - info.t_new).abs() <= tol {
                state.y.clone()
            } else {
                let mut y = vec![0.0; state.y.len()];
                dense.interpolate(ts, &mut y);
                y
            };
            self.points.push(SectionPoint { t: ts, y });
        }
    }
}

/// Integrate `count` periods from `state`, period by period (each period end is hit exactly by any stepper),
/// and return the `count` stroboscopic points at `state.t + k·period`, `k = 1 … count`.
pub fn stroboscopic_points<S, M>(
    sys: &mut S,
    stepper: &mut M,
    state: &mut State,
    period: f64,
    count: usize,
    limits: &Limits,
) -> Result<Vec<SectionPoint>, AnalysisError>
where
    S: OdeSystem + ?Sized,
    M: Stepper<S>,
{
    positive("period", period)?;
    check_finite("initial state", &state.y)?;
    let t0 = state.t;
    let mut points = Vec::with_capacity(count);
    for k in 1..=count {
        integrate(sys, stepper, state, t0 + k as f64 * period, limits, &mut ())?;
        points.push(SectionPoint { t: state.t, y: state.y.clone() });
    }
    Ok(points)
}

/// Crossing direction of a hyperplane section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Direction {
    /// `⟨a, y⟩ − b` goes from negative to non-negative.
    Increasing,
    /// `⟨a, y⟩ − b` goes from positive to non-positive.
    Decreasing,
    /// Both.
    Both,
}

/// Observer collecting the crossings of the hyperplane `⟨a, y⟩ = b` in a given direction.
#[derive(Debug, Clone)]
pub struct Hyperplane {
    normal: Vec<f64>,
    offset: f64,
    direction: Direction,
    max_points: usize,
    prev: Option<(f64, f64)>,
    buf: Vec<f64>,
    points: Vec<SectionPoint>,
}

impl Hyperplane {
    /// The section `⟨normal, y⟩ = offset`. A normal shorter than the state acts on the leading components
    /// (e.g. the base state of a tangent system). Stops the integration after `max_points` crossings.
    pub fn new(
        normal: Vec<f64>,
        offset: f64,
        direction: Direction,
        max_points: usize,
    ) -> Result<Self, AnalysisError> {
        check_finite("section normal", &normal)?;
        if normal.iter().all(|v| *v == 0.0) {
            return Err(AnalysisError::InvalidSetting {
                field: "section normal",
                value: 0.0,
                allowed: "non-zero",
            });
        }
        let dim = normal.len();
        Ok(Self {
            normal,
            offset,
            direction,
            max_points,
            prev: None,
            buf: vec![0.0; dim],
            points: Vec::new(),
        })
    }

    /// Crossings so far.
    pub fn points(&self) -> &[SectionPoint] {
        &self.points
    }

    /// The crossings.
    pub fn into_points(self) -> Vec<SectionPoint> {
        self.points
    }

    fn level(&self, y: &[f64]) -> f64 {
        self.normal.iter().zip(y).map(|(a, b)| a * b).sum::<f64>() - self.offset
    }

    fn crosses(&self, s0: f64, s1: f64) -> bool {
        let up = s0 < 0.0 && s1 >= 0.0;
        let down = s0 > 0.0 && s1 <= 0.0;
        match self.direction {
            Direction::Increasing => up,
            Direction::Decreasing => down,
            Direction::Both => up || down,
        }
    }
}

impl Observer for Hyperplane {
    fn on_step(&mut self, info: &StepInfo, state: &State, dense: &dyn DenseOutput) -> ControlFlow<()> {
        if self.points.len() >= self.max_points {
            return ControlFlow::Break(());
        }
        let s0 = match self.prev {
            Some((t, s)) if t == info.t_old => s,
            _ => {
                dense.interpolate(info.t_old, &mut self.buf);
                self.level(&self.buf)
            }
        };
        let s1 = self.level(&state.y);
        self.prev = Some((info.t_new, s1));
        if !self.crosses(s0, s1) {
            return ControlFlow::Continue(());
        }
        // Illinois regula falsi on s(t) = ⟨a, y(t)⟩ − b over [t_old, t_new].
        let (mut a, mut fa, mut b, mut fb) = (info.t_old, s0, info.t_new, s1);
        let tol = 1e-13 * (info.t_new.abs().max(info.t_old.abs()).max(info.t_new - info.t_old));
        let mut side = 0i8;
        let mut t = b;
        for _ in 0..100 {
            if fb == 0.0 || (b - a).abs() <= tol {
                break;
            }
            t = (a * fb - b * fa) / (fb - fa);
            dense.interpolate(t, &mut self.buf);
            let ft = self.level(&self.buf);
            if ft == 0.0 {
                break;
            }
            if (ft > 0.0) == (fb > 0.0) {
                b = t;
                fb = ft;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            } else {
                a = t;
                fa = ft;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            }
        }
        let mut y = vec![0.0; state.y.len()];
        dense.interpolate(t, &mut y);
        self.points.push(SectionPoint { t, y });
        if self.points.len() >= self.max_points { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    }
}

impl AsRef<[f64]> for SectionPoint {
    fn as_ref(&self) -> &[f64] {
        &self.y
    }
}

/// Settings of [`run_transient`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientSettings {
    /// System period `T` (the stroboscopic sampling period).
    pub period: f64,
    /// Longest transient, in periods (e.g. 5 time constants of the slowest mode, docs/outputs.md).
    pub max_periods: u64,
    /// Shortest transient, in periods, before the settling test is applied.
    pub min_periods: u64,
    /// Settled when `‖p_k − p_{k−n}‖ ≤ abs_tol + rel_tol·‖p_k‖` (defaults 1e-10, 1e-8) …
    pub rel_tol: f64,
    /// … (see `rel_tol`) …
    pub abs_tol: f64,
    /// … for one whole cycle of some `n ≤ max_n` (default 8): `n` consecutive points repeat.
    pub max_n: usize,
    /// A known orbit's state at phase 0 ends the transient as soon as a stroboscopic point comes within
    /// `orbit_tol·‖p_k‖` of it ([`run_transient_to`]); unused by [`run_transient`].
    pub orbit_tol: f64,
}

impl TransientSettings {
    /// Defaults for period `period` and at most `max_periods` periods (see the field docs; `min_periods` = 2).
    pub fn new(period: f64, max_periods: u64) -> Self {
        Self { period, max_periods, min_periods: 2, rel_tol: 1e-8, abs_tol: 1e-10, max_n: 8, orbit_tol: 1e-7 }
    }
}

/// How a transient ended (docs/outputs.md: "whichever comes first; report which").
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum TransientEnd {
    /// The stroboscopic points repeated with period `n` to tolerance.
    Settled {
        /// Period multiple of the repetition.
        n: usize,
    },
    /// `max_periods` elapsed without the points repeating (quasi-periodic, chaotic or slow decay).
    MaxDuration,
    /// The caller's stop test asked to stop (checked after every period).
    Stopped,
    /// A stroboscopic point came within `orbit_tol` of the given orbit's state ([`run_transient_to`]).
    OnOrbit,
}

/// Outcome of [`run_transient`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientReport {
    /// Periods integrated.
    pub periods: u64,
    /// Why the transient ended.
    pub end: TransientEnd,
    /// Last relative change `min_n ‖p_k − p_{k−n}‖ / ‖p_k‖`.
    pub change: f64,
    /// Integration work.
    pub stats: Stats,
}

/// Integrate period by period from `state` until successive stroboscopic points repeat (period `n ≤ max_n`,
/// `n` consecutive points within tolerance) or `max_periods` have elapsed, whichever comes first. `stop` is
/// asked after every period (e.g. an interrupt flag); when it answers `true` the transient ends
/// [`TransientEnd::Stopped`].
pub fn run_transient<S, M>(
    sys: &mut S,
    stepper: &mut M,
    state: &mut State,
    settings: &TransientSettings,
    limits: &Limits,
    stop: &dyn Fn() -> bool,
) -> Result<TransientReport, AnalysisError>
where
    S: OdeSystem + ?Sized,
    M: Stepper<S>,
{
    run_transient_to(sys, stepper, state, settings, None, limits, stop)
}

/// [`run_transient`], ended also when a stroboscopic point comes within `settings.orbit_tol·‖p_k‖` of
/// `orbit` (a known stable orbit's state at phase 0, e.g. the continued orbit of a sweep: a trajectory
/// converging on a period-n orbit visits that state every n periods), [`TransientEnd::OnOrbit`]. A
/// trajectory on another attractor never comes that close and runs the full transient.
pub fn run_transient_to<S, M>(
    sys: &mut S,
    stepper: &mut M,
    state: &mut State,
    settings: &TransientSettings,
    orbit: Option<&[f64]>,
    limits: &Limits,
    stop: &dyn Fn() -> bool,
) -> Result<TransientReport, AnalysisError>
where
    S: OdeSystem + ?Sized,
    M: Stepper<S>,
{
    let period = positive("period", settings.period)?;
    check_finite("initial state", &state.y)?;
    let keep = 2 * settings.max_n.max(1) + 1;
    // Ring buffer of the last `keep` points, preallocated.
    let mut ring = vec![state.y.clone(); keep];
    let t0 = state.t;
    let mut change = f64::INFINITY;
    let mut stats = Stats::default();
    for k in 1..=settings.max_periods {
        let out = integrate(sys, stepper, state, t0 + k as f64 * period, limits, &mut ())?;
        super::add_stats(&mut stats, &out.stats);
        if stop() {
            return Ok(TransientReport { periods: k, end: TransientEnd::Stopped, change, stats });
        }
        let slot = (k as usize) % keep;
        ring[slot].copy_from_slice(&state.y);
        if k < settings.min_periods {
            continue;
        }
        let scale = state.y.iter().map(|v| v * v).sum::<f64>().sqrt();
        let tol = settings.abs_tol + settings.rel_tol * scale;
        let at = |back: usize| &ring[(k as usize + keep - back % keep) % keep];
        let d = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
        if let Some(o) = orbit
            && d(&state.y, o) <= settings.orbit_tol * scale
        {
            return Ok(TransientReport { periods: k, end: TransientEnd::OnOrbit, change, stats });
        }
        change = f64::INFINITY;
        for n in 1..=settings.max_n.max(1) {
            if (k as usize) < 2 * n {
                break;
            }
            change = change.min(d(at(0), at(n)) / scale.max(f64::MIN_POSITIVE));
            if (0..n).all(|j| d(at(j), at(j + n)) <= tol) {
                return Ok(TransientReport { periods: k, end: TransientEnd::Settled { n }, change, stats });
            }
        }
    }
    Ok(TransientReport { periods: settings.max_periods, end: TransientEnd::MaxDuration, change, stats })
}
