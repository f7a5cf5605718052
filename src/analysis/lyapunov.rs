//! Lyapunov spectrum by QR re-orthonormalisation of the tangent frame.
//!
//! Benettin, Galgani, Giorgilli & Strelcyn, Meccanica 15 (1980) 9–30, as in seed §3.1, Eqs. (24)–(34):
//! integrate `y' = f`, `Φ' = JΦ` over an interval Δt (default: the system period), factor `Φ = QR`,
//! restart from `Φ = Q`, and accumulate `ln R_ii`; `λ_i = Σ ln R_ii / elapsed`.
//!
//! Departures from the seed, deliberate:
//! - Householder QR instead of Gram–Schmidt (see [`super::qr`]).
//! - A *settling phase* (docs/outputs.md, as ChaosTools' `Ttr` for deviation vectors): the frame is evolved and
//!   re-orthonormalised for `settle_intervals` intervals before accumulation starts, so that it has aligned
//!   with the Lyapunov basis. Without it the exponents of a strongly contracting orbit carry an `O(1/N)`
//!   bias from the initial frame (a factor of 2–3 on the leading exponent after ~100 periods).
//! - The trace integral `∫ tr J dt` is integrated along and reported as `⟨tr J⟩`, which `Σλ` must equal
//!   (for `k = n`) up to integration error (Liouville).

use super::qr::HouseholderQr;
use super::tangent::Tangent;
use super::{AnalysisError, AnyStepper, Integrator, add_stats, check_finite, positive};
use crate::integrate::{EvalError, Jacobian, Limits, OdeSystem, State, Stats};

/// Settings of [`lyapunov_spectrum`].
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovSettings {
    /// Number of exponents `k` (the first `k`); `None` = all (docs/outputs.md: all 16 by default).
    pub exponents: Option<usize>,
    /// Re-orthonormalisation interval Δt (docs/outputs.md: the system period).
    pub interval: f64,
    /// Transient duration integrated for the base state only, before the tangent frame starts.
    pub transient: f64,
    /// Intervals of the settling phase (frame evolved and re-orthonormalised, nothing accumulated).
    pub settle_intervals: u32,
    /// Intervals accumulated.
    pub intervals: u32,
    /// Integrator (RK4's `steps_per_period` counts steps per interval Δt).
    pub integrator: Integrator,
    /// Step limit of each integration call.
    pub limits: Limits,
    /// Record the running estimate every `history_every` re-orthonormalisations (≥ 1; default 1).
    pub history_every: u32,
}

impl LyapunovSettings {
    /// `intervals` accumulated intervals of length `interval`, all exponents, no transient, a settling phase of
    /// `max(10, intervals/5)` intervals, Dormand–Prince with the seed's tolerances (seed §3.1).
    pub fn new(interval: f64, intervals: u32) -> Self {
        Self {
            exponents: None,
            interval,
            transient: 0.0,
            settle_intervals: (intervals / 5).max(10),
            intervals,
            integrator: Integrator::default(),
            limits: Limits::default(),
            history_every: 1,
        }
    }
}

/// One point of the convergence history.
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovSample {
    /// Time (flows) or iteration count (maps) at the end of the interval.
    pub t: f64,
    /// Running estimate of the exponents after this interval.
    pub exponents: Vec<f64>,
}

/// A Lyapunov spectrum with its diagnostics. Exponents are per time unit of the system (per iteration for
/// maps); use [`LyapunovSpectrum::scaled`] to convert (e.g. `ωn` for 1/s, `T` for per period).
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovSpectrum {
    /// Exponents, in the order of the QR columns (descending for a converged spectrum).
    pub exponents: Vec<f64>,
    /// `Σ λ_i`.
    pub sum: f64,
    /// Time average of `tr J` along the accumulated trajectory (maps: average of `ln|det Dg|`). With all
    /// exponents, `sum` must equal it up to integration error.
    pub mean_trace: f64,
    /// Running estimates after every re-orthonormalisation of the accumulation phase.
    pub history: Vec<LyapunovSample>,
    /// Convergence estimate per exponent: max − min of its running estimate over the last half of `history`.
    pub spread: Vec<f64>,
    /// Accumulated time (flows) or iterations (maps).
    pub elapsed: f64,
    /// Base state at the end.
    pub end: State,
    /// Integration work (flows; zero for maps).
    pub stats: Stats,
}

impl LyapunovSpectrum {
    /// The largest exponent.
    pub fn max(&self) -> f64 {
        self.exponents.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// `λmax` with the convergence spread of that exponent as its confidence, for [`super::classify_motion`].
    pub fn max_estimate(&self) -> super::LambdaEstimate {
        let i = (0..self.exponents.len())
            .max_by(|&a, &b| self.exponents[a].total_cmp(&self.exponents[b]))
            .unwrap_or(0);
        super::LambdaEstimate {
            value: self.exponents.get(i).copied().unwrap_or(f64::NAN),
            confidence: self.spread.get(i).copied().unwrap_or(f64::INFINITY),
        }
    }

    /// Exponents multiplied by `factor` (e.g. `ωn` for 1/s when time is `τ = ωn t`, or `T` for per period).
    pub fn scaled(&self, factor: f64) -> Vec<f64> {
        self.exponents.iter().map(|l| l * factor).collect()
    }

    fn finish(
        exponents: Vec<f64>,
        mean_trace: f64,
        history: Vec<LyapunovSample>,
        elapsed: f64,
        end: State,
        stats: Stats,
    ) -> Self {
        let k = exponents.len();
        let half = &history[history.len() / 2..];
        let spread = (0..k)
            .map(|i| {
                let (lo, hi) = half.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                    (lo.min(s.exponents[i]), hi.max(s.exponents[i]))
                });
                if half.is_empty() { f64::INFINITY } else { hi - lo }
            })
            .collect();
        Self { sum: exponents.iter().sum(), exponents, mean_trace, history, spread, elapsed, end, stats }
    }
}

/// The Lyapunov spectrum of the flow of `sys` from `(t0, y0)` (Benettin et al. 1980; seed §3.1).
///
/// Phases: transient (`settings.transient`, base state only), settling (`settle_intervals`, frame evolved and
/// re-orthonormalised), accumulation (`intervals`). Interval boundaries are `t_start + m·Δt` computed, not summed.
pub fn lyapunov_spectrum<S: Jacobian + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    settings: &LyapunovSettings,
) -> Result<LyapunovSpectrum, AnalysisError> {
    if settings.intervals == 0 {
        return Err(AnalysisError::InvalidSetting { field: "intervals", value: 0.0, allowed: "≥ 1" });
    }
    let mut run = LyapunovRun::new(sys, t0, y0, settings)?;
    run.advance(settings.settle_intervals + settings.intervals, &|| false)?;
    Ok(run.spectrum())
}

/// A Lyapunov computation that can be continued: [`lyapunov_spectrum`] in resumable steps, so a caller can
/// extend the accumulation (e.g. until two successive estimates agree) or stop at an interval boundary.
pub struct LyapunovRun<'a, S: Jacobian + ?Sized> {
    tangent: Tangent<'a, S>,
    state: State,
    stepper: AnyStepper,
    qr: HouseholderQr,
    r: Vec<f64>,
    q: Vec<f64>,
    r_diag: Vec<f64>,
    sum_log: Vec<f64>,
    history: Vec<LyapunovSample>,
    t_start: f64,
    /// Intervals done (settling + accumulation).
    done: u64,
    settle: u64,
    z_start: f64,
    t_acc: f64,
    dt: f64,
    limits: Limits,
    history_every: u32,
    n: usize,
    k: usize,
    trace_index: usize,
    stats: Stats,
}

impl<S: Jacobian + ?Sized> std::fmt::Debug for LyapunovRun<'_, S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LyapunovRun")
            .field("done", &self.done)
            .field("settle", &self.settle)
            .field("k", &self.k)
            .finish_non_exhaustive()
    }
}

impl<'a, S: Jacobian + ?Sized> LyapunovRun<'a, S> {
    /// Validate the settings, integrate the transient and set up the tangent frame (`settings.intervals`
    /// is not used: the caller says how far to go with [`LyapunovRun::advance`]).
    pub fn new(
        sys: &'a mut S,
        t0: f64,
        y0: &[f64],
        settings: &LyapunovSettings,
    ) -> Result<Self, AnalysisError> {
        let dt = positive("interval", settings.interval)?;
        if settings.history_every == 0 {
            return Err(AnalysisError::InvalidSetting {
                field: "history_every", value: 0.0, allowed: "≥ 1"
            });
        }
        if !(settings.transient.is_finite() && settings.transient >= 0.0) {
            return Err(AnalysisError::InvalidSetting {
                field: "transient",
                value: settings.transient,
                allowed: "finite and ≥ 0",
            });
        }
        let n = sys.dim();
        if y0.len() != n {
            return Err(AnalysisError::DimensionMismatch {
                what: "initial state",
                expected: n,
                found: y0.len(),
            });
        }
        check_finite("initial state", y0)?;
        let k = settings.exponents.unwrap_or(n);
        let mut stats = Stats::default();

        // Transient: base system only.
        let mut base = State::new(t0, y0.to_vec());
        if settings.transient > 0.0 {
            let mut stepper = AnyStepper::new(&settings.integrator, n, dt, n)?;
            let out = stepper.advance(sys, &mut base, t0 + settings.transient, &settings.limits, &mut ())?;
            add_stats(&mut stats, &out.stats);
        }

        let tangent = Tangent::new(sys, k)?;
        let state = tangent.initial_state_generic(base.t, &base.y)?;
        let trace_index = tangent.trace_index();
        let stepper = AnyStepper::new(&settings.integrator, tangent.dim(), dt, n)?;
        let t_start = state.t;
        Ok(Self {
            tangent,
            stepper,
            qr: HouseholderQr::new(n, k)?,
            r: vec![0.0; k * k],
            q: vec![0.0; n * k],
            r_diag: vec![0.0; k],
            sum_log: vec![0.0; k],
            history: Vec::with_capacity(settings.intervals as usize),
            t_start,
            done: 0,
            settle: u64::from(settings.settle_intervals),
            z_start: state.y[trace_index],
            t_acc: t_start,
            dt,
            limits: settings.limits,
            history_every: settings.history_every,
            n,
            k,
            trace_index,
            stats,
            state,
        })
    }

    /// Integrate `intervals` more intervals (the settling phase first, then accumulation). `stop` is asked
    /// after every interval; returns `false` when it stopped the run early.
    pub fn advance(&mut self, intervals: u32, stop: &dyn Fn() -> bool) -> Result<bool, AnalysisError> {
        let (n, k) = (self.n, self.k);
        for _ in 0..intervals {
            let m = self.done + 1;
            let t_end = self.t_start + m as f64 * self.dt;
            let out =
                self.stepper.advance(&mut self.tangent, &mut self.state, t_end, &self.limits, &mut ())?;
            add_stats(&mut self.stats, &out.stats);
            self.qr
                .orthonormalize(&mut self.state.y[n..n + n * k], &mut self.r, &mut self.q, &mut self.r_diag)
                .map_err(|e| with_time(e, self.state.t))?;
            self.done = m;
            if m == self.settle {
                self.z_start = self.state.y[self.trace_index];
                self.t_acc = self.state.t;
            }
            if m > self.settle {
                for (s, d) in self.sum_log.iter_mut().zip(&self.r_diag) {
                    *s += d.ln();
                }
                if (m - self.settle).is_multiple_of(u64::from(self.history_every)) {
                    let elapsed = self.state.t - self.t_acc;
                    self.history.push(LyapunovSample {
                        t: self.state.t,
                        exponents: self.sum_log.iter().map(|s| s / elapsed).collect(),
                    });
                }
            }
            if stop() {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Intervals accumulated so far (after the settling phase).
    pub fn accumulated(&self) -> u64 {
        self.done.saturating_sub(self.settle)
    }

    /// Settling intervals done.
    pub fn settled(&self) -> u64 {
        self.done.min(self.settle)
    }

    /// The current estimate (exponents of the accumulated intervals; NaN before any accumulation).
    pub fn spectrum(&self) -> LyapunovSpectrum {
        let elapsed = self.state.t - self.t_acc;
        let exponents = self.sum_log.iter().map(|s| s / elapsed).collect();
        let mean_trace = (self.state.y[self.trace_index] - self.z_start) / elapsed;
        let end = State::new(self.state.t, self.state.y[..self.n].to_vec());
        LyapunovSpectrum::finish(exponents, mean_trace, self.history.clone(), elapsed, end, self.stats)
    }
}

fn with_time(e: AnalysisError, t: f64) -> AnalysisError {
    match e {
        AnalysisError::DegenerateFrame { column, value, .. } => {
            AnalysisError::DegenerateFrame { t, column, value }
        }
        other => other,
    }
}

/// A discrete map `x_{m+1} = g(x_m)` with its Jacobian `Dg` (row-major), e.g. the Hénon map or a
/// Poincaré map.
pub trait DiscreteMap {
    /// Dimension of `x`.
    fn dim(&self) -> usize;
    /// `out = g(x)`.
    fn apply(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), EvalError>;
    /// `jac = Dg(x)`, row-major (`jac[i·n + j] = ∂g_i/∂x_j`).
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) -> Result<(), EvalError>;
}

/// Settings of [`lyapunov_map`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapLyapunovSettings {
    /// Number of exponents `k`; `None` = all.
    pub exponents: Option<usize>,
    /// Iterations of the map alone before the frame starts.
    pub transient: u64,
    /// Settling iterations (frame evolved and re-orthonormalised, not accumulated).
    pub settle: u64,
    /// Accumulated iterations (the frame is re-orthonormalised after every iteration).
    pub iterations: u64,
    /// Record the running estimate every `history_every` iterations (≥ 1).
    pub history_every: u64,
}

impl Default for MapLyapunovSettings {
    fn default() -> Self {
        Self { exponents: None, transient: 1000, settle: 1000, iterations: 100_000, history_every: 100 }
    }
}

/// The Lyapunov spectrum of a discrete map by the same QR method (Benettin et al. 1980; seed §3.1 with
/// `Φ_{m+1} = Dg(x_m) Q_m`). Exponents are per iteration; `mean_trace` holds `⟨ln|det Dg|⟩`.
pub fn lyapunov_map<G: DiscreteMap + ?Sized>(
    map: &mut G,
    x0: &[f64],
    settings: &MapLyapunovSettings,
) -> Result<LyapunovSpectrum, AnalysisError> {
    let n = map.dim();
    if x0.len() != n {
        return Err(AnalysisError::DimensionMismatch { what: "initial state", expected: n, found: x0.len() });
    }
    if settings.iterations == 0 || settings.history_every == 0 {
        return Err(AnalysisError::InvalidSetting {
            field: "iterations / history_every",
            value: settings.iterations.min(settings.history_every) as f64,
            allowed: "≥ 1",
        });
    }
    check_finite("initial state", x0)?;
    let k = settings.exponents.unwrap_or(n);
    let mut qr = HouseholderQr::new(n, k)?;
    let mut x = x0.to_vec();
    let mut next = vec![0.0; n];
    for _ in 0..settings.transient {
        map.apply(&x, &mut next)?;
        std::mem::swap(&mut x, &mut next);
    }
    check_finite("state after transient", &x)?;
    let mut frame = vec![0.0; n * k];
    for j in 0..k {
        frame[j + j * n] = 1.0;
    }
    let mut jac = vec![0.0; n * n];
    let mut lu = vec![0.0; n * n];
    let mut moved = vec![0.0; n * k];
    let (mut r, mut q, mut r_diag) = (vec![0.0; k * k], vec![0.0; n * k], vec![0.0; k]);
    let mut sum_log = vec![0.0; k];
    let mut sum_det = 0.0;
    let mut history = Vec::new();
    let total = settings.settle + settings.iterations;
    for m in 1..=total {
        map.jacobian(&x, &mut jac)?;
        for c in 0..k {
            for i in 0..n {
                moved[i + c * n] = (0..n).map(|j| jac[i * n + j] * frame[j + c * n]).sum();
            }
        }
        frame.copy_from_slice(&moved);
        qr.orthonormalize(&mut frame, &mut r, &mut q, &mut r_diag).map_err(|e| with_time(e, m as f64))?;
        if m > settings.settle {
            for (s, d) in sum_log.iter_mut().zip(&r_diag) {
                *s += d.ln();
            }
            lu.copy_from_slice(&jac);
            sum_det += ln_abs_det(&mut lu, n);
            let done = m - settings.settle;
            if done.is_multiple_of(settings.history_every) {
                history.push(LyapunovSample {
                    t: done as f64,
                    exponents: sum_log.iter().map(|s| s / done as f64).collect(),
                });
            }
        }
        map.apply(&x, &mut next)?;
        std::mem::swap(&mut x, &mut next);
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(AnalysisError::NonFinite { what: "map iterate", index, value });
        }
    }
    let elapsed = settings.iterations as f64;
    let exponents = sum_log.iter().map(|s| s / elapsed).collect();
    let end = State::new(total as f64, x);
    Ok(LyapunovSpectrum::finish(exponents, sum_det / elapsed, history, elapsed, end, Stats::default()))
}

/// `ln|det A|` by Gaussian elimination with partial pivoting, in place on a row-major `n × n` buffer
/// (Golub–Van Loan Alg. 3.4.1). `-∞` for a singular matrix.
fn ln_abs_det(a: &mut [f64], n: usize) -> f64 {
    let mut acc = 0.0;
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs())).unwrap_or(c);
        let piv = a[p * n + c];
        if piv == 0.0 {
            return f64::NEG_INFINITY;
        }
        if p != c {
            for j in 0..n {
                a.swap(p * n + j, c * n + j);
            }
        }
        acc += piv.abs().ln();
        for i in c + 1..n {
            let f = a[i * n + c] / piv;
            for j in c..n {
                a[i * n + j] -= f * a[c * n + j];
            }
        }
    }
    acc
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::ln_abs_det;

    #[test]
    fn log_det_of_small_matrix() {
        let mut a = [0.0, 2.0, 3.0, 1.0];
        assert!((ln_abs_det(&mut a, 2) - 6f64.ln()).abs() < 1e-15);
    }
}
