//! The observer of a case's analysis span: statistics over the last `window_periods` periods (from the
//! dense output at the end and three interior points of every step), samples at a fixed rate over the last
//! `recorded_periods` periods, and the stroboscopic points of the last `poincare_points` periods.

use super::sink::{CaseSink, SinkError};
use crate::integrate::{DenseOutput, Observer, State, StepInfo};
use crate::model::reduced::Coefficients;
use crate::model::{DIM, Journal, SupportForce};
use std::ops::ControlFlow;

/// Min/max/weighted-mean accumulator.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Range {
    pub(crate) min: f64,
    pub(crate) max: f64,
    sum: f64,
    sum_sq: f64,
    weight: f64,
}

impl Range {
    pub(crate) const EMPTY: Self =
        Self { min: f64::INFINITY, max: f64::NEG_INFINITY, sum: 0.0, sum_sq: 0.0, weight: 0.0 };

    pub(crate) fn add(&mut self, v: f64, w: f64) {
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        self.sum += v * w;
        self.sum_sq += v * v * w;
        self.weight += w;
    }

    pub(crate) fn mean(&self) -> f64 {
        self.sum / self.weight
    }

    /// Peak-to-peak value (0 for an empty range).
    pub(crate) fn ppv(&self) -> f64 {
        if self.max >= self.min { self.max - self.min } else { 0.0 }
    }

    /// Root mean square of the deviation from the mean.
    pub(crate) fn rms_dynamic(&self) -> f64 {
        let m = self.mean();
        (self.sum_sq / self.weight - m * m).max(0.0).sqrt()
    }
}

/// Support data for the transmitted forces (SI): cage stiffness and damping at the two damper
/// locations and the gear-4 bearing.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SupportCoefficients {
    pub(crate) stiffness_n_m: [f64; 3],
    pub(crate) damping_n_s_m: [f64; 3],
}

/// Where the span's parts start and end, in whole system periods after the transient.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SpanLayout {
    /// Periods integrated after the transient.
    pub(crate) span: u32,
    /// Statistics over the last `window` periods.
    pub(crate) window: u32,
    /// Samples over the last `recorded` periods.
    pub(crate) recorded: u32,
    /// Stroboscopic points at the ends of the last `poincare` periods.
    pub(crate) poincare: u32,
    /// Samples per period.
    pub(crate) samples_per_period: u32,
}

pub(crate) struct WindowObserver<'a> {
    pub(crate) c: Coefficients,
    pub(crate) sink: &'a mut dyn CaseSink,
    pub(crate) layout: SpanLayout,
    /// τ at the start of the span.
    pub(crate) t_start: f64,
    pub(crate) period: f64,
    pub(crate) stop: &'a dyn Fn() -> bool,
    pub(crate) lateral: [Range; 6],
    pub(crate) recorded_lateral: [Range; 6],
    pub(crate) xr: [Range; 2],
    pub(crate) force: [Range; 2],
    pub(crate) separated: [f64; 2],
    pub(crate) back: [f64; 2],
    pub(crate) total: f64,
    next_sample: u64,
    next_period: u64,
    buf: [f64; DIM],
    pub(crate) dampers: [Option<Box<dyn SupportForce>>; 2],
    pub(crate) clearance_m: Option<f64>,
    pub(crate) supports: SupportCoefficients,
    pub(crate) film_eps: [f64; 2],
    pub(crate) film_force: [f64; 2],
    pub(crate) film_work_j: [f64; 2],
    film_power: [Option<f64>; 2],
    window_started: bool,
    /// Transmitted force components (x, y) at damper 1, damper 2 and the gear-4 bearing, sampled at step
    /// ends; and its magnitude.
    pub(crate) transmitted: [[Range; 2]; 3],
    pub(crate) transmitted_abs: [Range; 3],
    pub(crate) strobe: Vec<[f64; DIM]>,
    pub(crate) sink_error: Option<SinkError>,
    pub(crate) interrupted: bool,
}

impl<'a> WindowObserver<'a> {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        c: Coefficients,
        sink: &'a mut dyn CaseSink,
        layout: SpanLayout,
        t_start: f64,
        stop: &'a dyn Fn() -> bool,
        dampers: [Option<Box<dyn SupportForce>>; 2],
        clearance_m: Option<f64>,
        supports: SupportCoefficients,
    ) -> Self {
        let period = c.period;
        let first_sample = if layout.recorded == 0 {
            u64::MAX
        } else {
            u64::from(layout.span - layout.recorded) * u64::from(layout.samples_per_period)
        };
        let first_period = u64::from(layout.span - layout.poincare) + 1;
        Self {
            c,
            sink,
            layout,
            t_start,
            period,
            stop,
            lateral: [Range::EMPTY; 6],
            recorded_lateral: [Range::EMPTY; 6],
            xr: [Range::EMPTY; 2],
            force: [Range::EMPTY; 2],
            separated: [0.0; 2],
            back: [0.0; 2],
            total: 0.0,
            next_sample: first_sample,
            next_period: first_period,
            buf: [0.0; DIM],
            dampers,
            clearance_m,
            supports,
            film_eps: [0.0; 2],
            film_force: [0.0; 2],
            film_work_j: [0.0; 2],
            film_power: [None; 2],
            window_started: false,
            transmitted: [[Range::EMPTY; 2]; 3],
            transmitted_abs: [Range::EMPTY; 3],
            strobe: Vec::with_capacity(layout.poincare as usize),
            sink_error: None,
            interrupted: false,
        }
    }

    /// τ at which the statistics window starts (the caller integrates to it first, so that it is a step
    /// boundary for any stepper).
    pub(crate) fn window_start(&self) -> f64 {
        self.t_start + f64::from(self.layout.span - self.layout.window) * self.period
    }

    fn dt_sample(&self) -> f64 {
        self.period / f64::from(self.layout.samples_per_period)
    }

    fn point(&mut self, tau: f64, y: &[f64], w: f64) {
        for (k, idx) in [0, 2, 4, 6, 8, 10].into_iter().enumerate() {
            self.lateral[k].add(y[idx], w);
        }
        let ms = self.c.mesh_state(tau, y);
        for s in 0..2 {
            self.xr[s].add(ms.deflection_m[s], w);
            self.force[s].add(ms.force_n[s], w);
            if ms.separated[s] {
                self.separated[s] += w;
            }
            if ms.back_side[s] {
                self.back[s] += w;
            }
        }
        self.total += w;
    }

    /// Film power F·v at a step end, integrated by the trapezoidal rule over the step `h_tau`, and the force transmitted to the housing by each support, −(cage + film force on the
    /// journal) = k x + c ẋ − F_film.
    fn support_point(&mut self, h_tau: f64, y: &[f64]) {
        let (lb, vb) = (self.c.b1, self.c.b1 * self.c.omega_n);
        for k in 0..3 {
            let b = 4 * k;
            let j =
                Journal { x_m: y[b] * lb, y_m: y[b + 2] * lb, vx_m_s: y[b + 1] * vb, vy_m_s: y[b + 3] * vb };
            let (ks, cs) = (self.supports.stiffness_n_m[k], self.supports.damping_n_s_m[k]);
            let mut f = [ks * j.x_m + cs * j.vx_m_s, ks * j.y_m + cs * j.vy_m_s];
            if let Some(d) = self.dampers.get_mut(k).and_then(Option::as_mut) {
                // The integrator has just evaluated this state successfully, so the film accepts it.
                if let Ok(v) = d.evaluate(&j, false) {
                    let power = v.force_n[0] * j.vx_m_s + v.force_n[1] * j.vy_m_s;
                    if let Some(p0) = self.film_power[k] {
                        self.film_work_j[k] -= 0.5 * (p0 + power) * h_tau / self.c.omega_n;
                    }
                    self.film_power[k] = Some(power);
                    self.film_force[k] = self.film_force[k].max(v.force_n[0].hypot(v.force_n[1]));
                    if let Some(c) = self.clearance_m {
                        self.film_eps[k] = self.film_eps[k].max(j.x_m.hypot(j.y_m) / c);
                    }
                    f[0] -= v.force_n[0];
                    f[1] -= v.force_n[1];
                }
            }
            self.transmitted[k][0].add(f[0], 1.0);
            self.transmitted[k][1].add(f[1], 1.0);
            self.transmitted_abs[k].add(f[0].hypot(f[1]), 1.0);
        }
    }

    fn emit_sample(&mut self, ts: f64, y: &[f64]) -> Result<(), SinkError> {
        let x = self.c.to_physical(y);
        for (k, idx) in [0, 2, 4, 6, 8, 10].into_iter().enumerate() {
            self.recorded_lateral[k].add(x[idx], 1.0);
        }
        self.sink.state_sample(ts / self.c.omega_n, &x)
    }

    /// Emit the sample that falls on `t_start` itself, when the recorded history starts there.
    pub(crate) fn start(&mut self, y: &[f64]) -> Result<(), SinkError> {
        let ts = self.t_start + self.next_sample as f64 * self.dt_sample();
        if (ts - self.t_start).abs() <= 1e-9 * self.dt_sample() {
            self.emit_sample(ts, y)?;
            self.next_sample += 1;
        }
        Ok(())
    }
}

impl super::core::SpanObserver for WindowObserver<'_> {
    fn keep_going(&self) -> bool {
        self.sink_error.is_none() && !self.interrupted
    }
}

impl Observer for WindowObserver<'_> {
    fn on_step(&mut self, info: &StepInfo, state: &State, dense: &dyn DenseOutput) -> ControlFlow<()> {
        let h = info.t_new - info.t_old;
        let eps = 1e-9 * h;
        let mut buf = self.buf;
        let ws = self.window_start();
        if info.t_old >= ws - eps {
            if !self.window_started {
                // the window's first point starts the trapezoidal power integral
                self.window_started = true;
                dense.interpolate(info.t_old, &mut buf);
                self.support_point(0.0, &buf);
            }
            for k in 1..4 {
                let tau = info.t_old + h * f64::from(k) / 4.0;
                dense.interpolate(tau, &mut buf);
                self.point(tau, &buf, h / 4.0);
            }
            self.point(state.t, &state.y, h / 4.0);
            self.support_point(h, &state.y);
        }
        let dt = self.dt_sample();
        loop {
            let ts = self.t_start + self.next_sample as f64 * dt;
            if ts > info.t_new + eps {
                break;
            }
            if ts >= info.t_old - eps {
                dense.interpolate(ts.min(info.t_new), &mut buf);
                if let Err(e) = self.emit_sample(ts, &buf) {
                    self.sink_error = Some(e);
                    return ControlFlow::Break(());
                }
            }
            self.next_sample += 1;
        }
        let tp = self.t_start + self.next_period as f64 * self.period;
        if (info.t_new - tp).abs() <= eps || info.t_new > tp {
            dense.interpolate(tp.min(info.t_new), &mut buf);
            self.strobe.push(buf);
            let x = self.c.to_physical(&buf);
            if let Err(e) = self.sink.poincare_point(tp / self.c.omega_n, &x) {
                self.sink_error = Some(e);
                return ControlFlow::Break(());
            }
            self.next_period += 1;
            // stop promptly at a period boundary when interrupted
            if (self.stop)() {
                self.interrupted = true;
                return ControlFlow::Break(());
            }
        }
        self.buf = buf;
        ControlFlow::Continue(())
    }
}
