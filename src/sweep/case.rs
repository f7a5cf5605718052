//! One simulated case: a speed, a damper choice, an initial state → transient, analysis window, summary.

use crate::config::{DamperKind, InitialState, Method, RunConfig};
use crate::integrate::{
    DenseOutput, Dopri5, IntegrateError, Limits, Observer, Rk4, State, StepInfo, Stepper, Tolerances,
    integrate,
};
use crate::model::reduced::Coefficients;
use crate::model::{DIM, GearRotor, Journal, LinearDamper, SupportForce, modes};
use crate::sfd::SfdForceModel;
use serde::Serialize;
use std::collections::BTreeMap;
use std::ops::ControlFlow;

/// Errors of a case run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CaseError {
    /// The integration failed.
    #[error("integration failed at {speed_rpm} rpm: {source}")]
    Integrate {
        /// Speed of the case.
        speed_rpm: f64,
        /// The integrator's error.
        source: IntegrateError,
    },
    /// The output sink failed or the run was interrupted.
    #[error("at {speed_rpm} rpm: {message}")]
    Sink {
        #[allow(missing_docs)]
        speed_rpm: f64,
        #[allow(missing_docs)]
        message: String,
    },
    /// The damper could not be built.
    #[error("damper: {0}")]
    Damper(String),
    /// The linearised model could not be analysed.
    #[error("linearised model at {speed_rpm} rpm: {message}")]
    Modes {
        #[allow(missing_docs)]
        speed_rpm: f64,
        #[allow(missing_docs)]
        message: String,
    },
}

/// Receives the recorded output of a case as it is produced (streaming, bounded memory). An error (e.g. a
/// full disk or an interrupt) stops the case with [`CaseError::Sink`].
pub trait CaseSink {
    /// One sample of the analysis window, physical units (m, m/s), in [`crate::model::STATE_NAMES`] order.
    fn state_sample(&mut self, _t_s: f64, _x: &[f64; DIM]) -> Result<(), String> {
        Ok(())
    }
    /// One stroboscopic point at the end of a system period of the analysis window.
    fn poincare_point(&mut self, _t_s: f64, _x: &[f64; DIM]) -> Result<(), String> {
        Ok(())
    }
}

/// The sink that keeps nothing.
#[derive(Debug, Default)]
pub struct NoSink;
impl CaseSink for NoSink {}

/// What a configuration needs once, before any case: the dampers (the SFD's fast tables are built here)
/// and the linearised model's extreme frequencies.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Film-force providers at gear 1 and the intermediate shaft (`None` = no film).
    pub dampers: [Option<Box<dyn SupportForce>>; 2],
    /// Highest linearised natural frequency (Hz), for the automatic RK4 step.
    pub f_max_hz: f64,
    /// Slowest linearised decay rate without film (1/s), for the automatic transient.
    pub slowest_decay_rate_1_s: f64,
    /// Time spent building the dampers (s).
    pub damper_build_s: f64,
}

impl Setup {
    /// Prepare `cfg`.
    pub fn new(cfg: &RunConfig) -> Result<Self, CaseError> {
        let start = std::time::Instant::now();
        let dampers: [Option<Box<dyn SupportForce>>; 2] = match cfg.damper {
            DamperKind::None => [None, None],
            DamperKind::Linear => cfg
                .linear_damping_n_s_m
                .map(|c| Some(Box::new(LinearDamper { damping_n_s_m: c }) as Box<dyn SupportForce>)),
            DamperKind::Sfd => {
                // Same design at both locations: build once, share the tables.
                let m = SfdForceModel::new(&cfg.sfd).map_err(|e| CaseError::Damper(e.to_string()))?;
                [Some(Box::new(m.clone())), Some(Box::new(m))]
            }
        };
        let damper_build_s = start.elapsed().as_secs_f64();
        let modes_err = |message| CaseError::Modes { speed_rpm: 0.0, message };
        let f = modes::natural_frequencies_hz(&cfg.gears).map_err(modes_err)?;
        let rate = modes::slowest_decay_rate_1_s(&cfg.gears).map_err(modes_err)?;
        Ok(Self {
            dampers,
            f_max_hz: f.last().copied().unwrap_or(0.0),
            slowest_decay_rate_1_s: rate,
            damper_build_s,
        })
    }

    /// RK4 steps per system period: the configured number, or at least `steps_per_mode_period` steps per
    /// period of the highest linearised natural frequency, rounded up to an integer per system period
    /// (DESIGN §9).
    pub fn rk4_steps_per_period(&self, cfg: &RunConfig, speed_rpm: f64) -> u32 {
        if let Some(n) = cfg.integrator.steps_per_period {
            return n;
        }
        let t = cfg.gears.system_period_s(speed_rpm);
        ((f64::from(cfg.integrator.steps_per_mode_period) * self.f_max_hz * t).ceil() as u32).max(1)
    }
}

/// Min/max/mean accumulator.
#[derive(Debug, Clone, Copy)]
struct Range {
    min: f64,
    max: f64,
    sum: f64,
    weight: f64,
}

impl Range {
    const EMPTY: Self = Self { min: f64::INFINITY, max: f64::NEG_INFINITY, sum: 0.0, weight: 0.0 };
    fn add(&mut self, v: f64, w: f64) {
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        self.sum += v * w;
        self.weight += w;
    }
    fn stats(&self, scale: f64) -> Stat {
        Stat { mean: self.sum / self.weight * scale, min: self.min * scale, max: self.max * scale }
    }
}

/// Mean, minimum and maximum of a quantity over the analysis window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stat {
    #[allow(missing_docs)]
    pub mean: f64,
    #[allow(missing_docs)]
    pub min: f64,
    #[allow(missing_docs)]
    pub max: f64,
}

/// Mesh results of one stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageSummary {
    /// Relative mesh displacement x_r along the line of action (µm) — the dynamic transmission error.
    pub deflection_um: Stat,
    /// Peak-to-peak of x_r (µm).
    pub dte_ppv_um: f64,
    /// Dynamic mesh force (N).
    pub mesh_force_n: Stat,
    /// Static mesh force T1/Rb1 (stage 1) or T1 Rb2/(Rb1 Rb3) (stage 2), N.
    pub static_force_n: f64,
    /// max dynamic / static mesh force.
    pub dynamic_factor: f64,
    /// Fraction of time with the teeth separated (|x_r| < b).
    pub separated_fraction: f64,
    /// Fraction of time in back-side contact (x_r ≤ −b).
    pub back_side_fraction: f64,
}

/// How the transient ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientSummary {
    /// Discarded duration (s).
    pub duration_s: f64,
    /// Discarded system periods.
    pub periods: u64,
    /// `"time_constants"` (the full transient elapsed) or `"poincare_settled"` (successive stroboscopic
    /// points agreed to `integrator.settle_tolerance` first).
    pub ended_by: &'static str,
}

/// Work done.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct StepSummary {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
}

/// Film results at one damper.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FilmSummary {
    /// Largest eccentricity ratio e/c over the window (SFD only).
    pub max_eccentricity_ratio: Option<f64>,
    /// Largest film force magnitude (N).
    pub max_force_n: f64,
    /// Mean power dissipated by the film, −⟨F·v⟩ (W); ≥ 0 for a passive film.
    pub dissipated_power_w: f64,
    /// Energy dissipated per system period (J).
    pub work_per_period_j: f64,
}

/// Summary of one case (printed as JSON by `gearsfd run`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSummary {
    /// Input speed (rpm).
    pub speed_rpm: f64,
    /// Damper description ("none" or the damper's own description).
    pub damper: String,
    /// `"corrected"` or `"as_printed"`.
    pub equations: crate::model::Equations,
    /// `"rk4"` or `"dopri5"`.
    pub method: &'static str,
    /// RK4 steps per system period (0 for dopri5).
    pub steps_per_period: u32,
    /// Mesh frequencies of stage 1 and 2 (Hz).
    pub mesh_frequency_hz: [f64; 2],
    /// System period T = (z2/gcd(z2, z3)) Tm1 (s).
    pub system_period_s: f64,
    /// The discarded transient.
    pub transient: TransientSummary,
    /// System periods analysed after the transient.
    pub analysis_periods: u32,
    /// Peak-to-peak value of each lateral displacement (µm).
    pub ppv_um: BTreeMap<&'static str, f64>,
    /// Stage 1 and stage 2 mesh results.
    pub stages: [StageSummary; 2],
    /// Film results at gear 1 and the intermediate shaft (absent without dampers).
    pub film: Option<[FilmSummary; 2]>,
    /// Squeeze-film Reynolds number ρ ω_m1 c²/μ with the stage-1 mesh frequency (SFD only; the inertia-free
    /// Reynolds equation is optimistic when it is not small, DESIGN §9).
    pub squeeze_reynolds_number: Option<f64>,
    /// Integration work (transient + analysis).
    pub steps: StepSummary,
}

/// Everything a case produces besides the streamed samples.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The summary.
    pub summary: CaseSummary,
    /// Dimensionless state at the end (the next speed of a sweep starts here).
    pub final_state: [f64; DIM],
    /// End time τ of the run.
    pub final_tau: f64,
}

/// Accumulates statistics over the analysis window from the dense output (endpoint and three interior points
/// of every step), emits samples at a fixed rate and the stroboscopic points.
struct WindowObserver<'a> {
    c: Coefficients,
    sink: &'a mut dyn CaseSink,
    lateral: [Range; 6],
    xr: [Range; 2],
    force: [Range; 2],
    separated: [f64; 2],
    back: [f64; 2],
    total: f64,
    next_sample: u64,
    t0: f64,
    dt_sample: f64,
    period: f64,
    next_period: u64,
    buf: [f64; DIM],
    dampers: [Option<Box<dyn SupportForce>>; 2],
    clearance_m: Option<f64>,
    film_eps: [f64; 2],
    film_force: [f64; 2],
    film_work_j: [f64; 2],
    film_power: [Option<f64>; 2],
    sink_error: Option<String>,
}

impl WindowObserver<'_> {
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
}

impl WindowObserver<'_> {
    /// Film power F·v at the end of each step, integrated by the trapezoidal rule.
    fn film(&mut self, h_tau: f64, y: &[f64]) {
        let (lb, vb) = (self.c.b1, self.c.b1 * self.c.omega_n);
        for k in 0..2 {
            let Some(d) = self.dampers[k].as_mut() else { continue };
            let b = 4 * k;
            let j =
                Journal { x_m: y[b] * lb, y_m: y[b + 2] * lb, vx_m_s: y[b + 1] * vb, vy_m_s: y[b + 3] * vb };
            // The integrator has just evaluated this state successfully, so the film accepts it.
            let Ok(v) = d.evaluate(&j, false) else { continue };
            let power = v.force_n[0] * j.vx_m_s + v.force_n[1] * j.vy_m_s;
            if let Some(p0) = self.film_power[k] {
                self.film_work_j[k] -= 0.5 * (p0 + power) * h_tau / self.c.omega_n;
            }
            self.film_power[k] = Some(power);
            self.film_force[k] = self.film_force[k].max(v.force_n[0].hypot(v.force_n[1]));
            if let Some(c) = self.clearance_m {
                self.film_eps[k] = self.film_eps[k].max(j.x_m.hypot(j.y_m) / c);
            }
        }
    }
}

impl Observer for WindowObserver<'_> {
    fn on_step(&mut self, info: &StepInfo, state: &State, dense: &dyn DenseOutput) -> ControlFlow<()> {
        let h = info.t_new - info.t_old;
        let mut buf = self.buf;
        for k in 1..4 {
            let tau = info.t_old + h * f64::from(k) / 4.0;
            dense.interpolate(tau, &mut buf);
            self.point(tau, &buf, h / 4.0);
        }
        self.point(state.t, &state.y, h / 4.0);
        self.film(h, &state.y);
        let eps = 1e-9 * h;
        loop {
            let ts = self.t0 + self.next_sample as f64 * self.dt_sample;
            if ts > info.t_new + eps {
                break;
            }
            if ts >= info.t_old - eps {
                dense.interpolate(ts.min(info.t_new), &mut buf);
                let x = self.c.to_physical(&buf);
                if let Err(e) = self.sink.state_sample(ts / self.c.omega_n, &x) {
                    self.sink_error = Some(e);
                    return ControlFlow::Break(());
                }
            }
            self.next_sample += 1;
        }
        let tp = self.t0 + self.next_period as f64 * self.period;
        if (info.t_new - tp).abs() <= eps || info.t_new > tp {
            dense.interpolate(tp.min(info.t_new), &mut buf);
            let x = self.c.to_physical(&buf);
            if let Err(e) = self.sink.poincare_point(tp / self.c.omega_n, &x) {
                self.sink_error = Some(e);
                return ControlFlow::Break(());
            }
            self.next_period += 1;
        }
        self.buf = buf;
        ControlFlow::Continue(())
    }
}

enum AnyStepper {
    Rk4(Rk4),
    Dopri5(Dopri5),
}

impl AnyStepper {
    fn run<O: Observer + ?Sized>(
        &mut self,
        m: &mut GearRotor,
        st: &mut State,
        t_end: f64,
        limits: &Limits,
        obs: &mut O,
        steps: &mut StepSummary,
    ) -> Result<(), IntegrateError> {
        let out = match self {
            AnyStepper::Rk4(s) => integrate(m, s, st, t_end, limits, obs)?,
            AnyStepper::Dopri5(s) => integrate(m, s, st, t_end, limits, obs)?,
        };
        steps.accepted += out.stats.accepted;
        steps.rejected += out.stats.rejected;
        steps.rhs_evals += out.stats.rhs_evals;
        Ok(())
    }

    fn name(&self) -> &'static str {
        match self {
            AnyStepper::Rk4(s) => Stepper::<GearRotor>::name(s),
            AnyStepper::Dopri5(s) => Stepper::<GearRotor>::name(s),
        }
    }
}

/// Simulate one case: from `initial` (dimensionless state at τ = `tau0`, or the configured initial state)
/// through the transient, then `cfg.output.periods` system periods analysed and streamed to `sink`.
pub fn run_case(
    cfg: &RunConfig,
    setup: &Setup,
    speed_rpm: f64,
    with_damper: bool,
    initial: Option<(f64, [f64; DIM])>,
    sink: &mut dyn CaseSink,
) -> Result<CaseResult, CaseError> {
    let fail = |source| CaseError::Integrate { speed_rpm, source };
    let ds = if with_damper { setup.dampers.clone() } else { [None, None] };
    let damper = ds[0].as_ref().map_or_else(|| "none".to_string(), |d| d.describe());
    let observer_dampers = ds.clone();
    let mut m = GearRotor::new(&cfg.gears, speed_rpm, ds);
    let period = m.period();
    let wn = m.c.omega_n;
    let period_s = period / wn;
    let (tau0, y0) = match initial {
        Some(s) => s,
        None => match cfg.integrator.initial_state {
            InitialState::Static => (0.0, m.static_state()),
            InitialState::Seed => (0.0, [0.1; DIM]),
        },
    };
    let ig = &cfg.integrator;
    let mut n_steps = 0;
    let mut stepper = match ig.method {
        Method::Rk4 => {
            n_steps = setup.rk4_steps_per_period(cfg, speed_rpm);
            AnyStepper::Rk4(Rk4::with_steps_per_period(DIM, period, n_steps).map_err(fail)?)
        }
        Method::Dopri5 => AnyStepper::Dopri5(
            Dopri5::new(DIM, Tolerances { abstol: ig.abstol, reltol: ig.reltol })
                .map_err(fail)?
                .with_max_step(period / 8.0),
        ),
    };
    let limits = Limits { max_steps: ig.max_steps };
    let mut steps = StepSummary::default();
    // Transient: 5 time constants of the slowest linearised mode without film (a conservative bound, DESIGN §9)
    // unless configured, ended early once successive stroboscopic points agree.
    let transient_s = ig.transient_s.unwrap_or(5.0 / setup.slowest_decay_rate_1_s);
    let n_transient = (transient_s / period_s).ceil() as u64;
    let mut st = State::new(tau0, y0.to_vec());
    let mut prev = y0;
    let mut ended_by = "time_constants";
    let mut done = 0;
    for k in 1..=n_transient {
        stepper.run(&mut m, &mut st, tau0 + k as f64 * period, &limits, &mut (), &mut steps).map_err(fail)?;
        done = k;
        let size = st.y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let diff = st.y.iter().zip(&prev).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        if diff <= ig.settle_tolerance * (1.0 + size) {
            ended_by = "poincare_settled";
            break;
        }
        prev.copy_from_slice(&st.y);
    }
    let t_start = st.t;
    let spp = cfg.output.samples_per_period;
    let mut obs = WindowObserver {
        c: m.c.clone(),
        sink,
        lateral: [Range::EMPTY; 6],
        xr: [Range::EMPTY; 2],
        force: [Range::EMPTY; 2],
        separated: [0.0; 2],
        back: [0.0; 2],
        total: 0.0,
        next_sample: 0,
        t0: t_start,
        dt_sample: period / f64::from(spp),
        period,
        next_period: 1,
        buf: [0.0; DIM],
        dampers: observer_dampers,
        clearance_m: (cfg.damper == DamperKind::Sfd).then_some(cfg.sfd.clearance_m),
        film_eps: [0.0; 2],
        film_force: [0.0; 2],
        film_work_j: [0.0; 2],
        film_power: [None; 2],
        sink_error: None,
    };
    let y_start = st.y.clone();
    obs.film(0.0, &y_start);
    // the first sample is the window's initial state
    let x0 = obs.c.to_physical(&st.y);
    let sink_fail = |message| CaseError::Sink { speed_rpm, message };
    obs.sink.state_sample(t_start / wn, &x0).map_err(sink_fail)?;
    obs.next_sample = 1;
    let periods = cfg.output.periods;
    let t_end = t_start + f64::from(periods) * period;
    stepper.run(&mut m, &mut st, t_end, &limits, &mut obs, &mut steps).map_err(fail)?;
    if let Some(message) = obs.sink_error.take() {
        return Err(sink_fail(message));
    }
    let b1 = m.c.b1;
    let names = ["x1", "y1", "x2", "y2", "x4", "y4"];
    let ppv_um = names.iter().zip(&obs.lateral).map(|(n, r)| (*n, (r.max - r.min) * b1 * 1e6)).collect();
    let statics = cfg.gears.static_mesh_forces_n();
    let stages = [0, 1].map(|s| {
        let f = obs.force[s].stats(1.0);
        StageSummary {
            deflection_um: obs.xr[s].stats(1e6),
            dte_ppv_um: (obs.xr[s].max - obs.xr[s].min) * 1e6,
            mesh_force_n: f,
            static_force_n: statics[s],
            dynamic_factor: f.max / statics[s],
            separated_fraction: obs.separated[s] / obs.total,
            back_side_fraction: obs.back[s] / obs.total,
        }
    });
    let has_film = obs.dampers.iter().any(Option::is_some);
    let window_s = f64::from(periods) * period_s;
    let film = has_film.then(|| {
        [0, 1].map(|k| FilmSummary {
            max_eccentricity_ratio: obs.clearance_m.map(|_| obs.film_eps[k]),
            max_force_n: obs.film_force[k],
            dissipated_power_w: obs.film_work_j[k] / window_s,
            work_per_period_j: obs.film_work_j[k] / f64::from(periods),
        })
    });
    let squeeze_reynolds_number = (has_film && cfg.damper == DamperKind::Sfd).then(|| {
        let wm = cfg.gears.mesh_frequencies_rad_s(speed_rpm)[0];
        cfg.oil_density_kg_m3 * wm * cfg.sfd.clearance_m.powi(2) / cfg.sfd.viscosity_pa_s
    });
    let mut final_state = [0.0; DIM];
    final_state.copy_from_slice(&st.y);
    let summary = CaseSummary {
        speed_rpm,
        damper,
        equations: cfg.gears.equations,
        method: stepper.name(),
        steps_per_period: n_steps,
        mesh_frequency_hz: cfg
            .gears
            .mesh_frequencies_rad_s(speed_rpm)
            .map(|w| w / (2.0 * std::f64::consts::PI)),
        system_period_s: period_s,
        transient: TransientSummary { duration_s: done as f64 * period_s, periods: done, ended_by },
        analysis_periods: periods,
        ppv_um,
        stages,
        film,
        squeeze_reynolds_number,
        steps,
    };
    Ok(CaseResult { summary, final_state, final_tau: st.t })
}
