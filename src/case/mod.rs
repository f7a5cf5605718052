//! One simulated case: a speed, a damper, a start state → transient, analysis span, summary; and the
//! stability of a finished case ([`stability`]).
//!
//! A case integrates the dimensionless model (seed Eq. (23)) from τ = 0 — excitation phase 0 — through
//! its transient and then a span of whole system periods T = (z2/gcd(z2, z3)) Tm1, so it always ends at
//! phase 0. Its end state is where the next speed of a continuation chain starts (the hand-over).

pub mod core;
pub mod cost;
pub mod sink;
pub mod stability;
mod window;

pub use sink::{CaseSink, NoSink, SinkError};

use crate::analysis::AnalysisError;
use crate::config::{InitialState, Method, RunConfig};
use crate::integrate::{
    DenseOutput, Dopri5, EvalKind, IntegrateError, Limits, OdeSystem, Rk4, State, StepInfo, Stepper,
    Tolerances,
};
use crate::model::{DIM, GearRotor, LinearDamper, SupportForce, modes};
use crate::sfd::{SfdError, SfdForceModel};
use crate::vocab::DamperKind;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use window::{Range, SpanLayout, SupportCoefficients, WindowObserver};

/// The lateral displacements whose peak-to-peak values are reported, by their state names.
pub const LATERAL: [&str; 6] = ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"];

/// Indices of [`LATERAL`] in the state vector.
pub const LATERAL_INDEX: [usize; 6] = [0, 2, 4, 6, 8, 10];

/// A shared interrupt flag (set by Ctrl-C): long computations poll it at period boundaries and stop.
/// A [`child`](Interrupt::child) also stops when its parent is set, and can be set on its own (e.g. to stop
/// the other workers of a schedule after an error) without setting the parent.
#[derive(Debug, Clone, Default)]
pub struct Interrupt {
    own: Arc<AtomicBool>,
    parent: Option<Arc<AtomicBool>>,
}

impl Interrupt {
    /// A flag that is never set.
    pub fn never() -> Self {
        Self::default()
    }

    /// Wrap a flag (e.g. the one a Ctrl-C handler sets).
    pub fn from_flag(flag: Arc<AtomicBool>) -> Self {
        Self { own: flag, parent: None }
    }

    /// A flag that is set when this one is, or on its own.
    pub fn child(&self) -> Self {
        Self { own: Arc::new(AtomicBool::new(false)), parent: Some(Arc::clone(&self.own)) }
    }

    /// Set the flag (not the parent's).
    pub fn set(&self) {
        self.own.store(true, Ordering::SeqCst);
    }

    /// Whether the flag or its parent is set.
    pub fn is_set(&self) -> bool {
        self.own.load(Ordering::SeqCst) || self.parent.as_ref().is_some_and(|p| p.load(Ordering::SeqCst))
    }

    /// The flag itself.
    pub fn flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.own)
    }
}

/// A computation that either finished or was stopped by an [`Interrupt`] (a normal outcome, not an error).
#[derive(Debug, Clone, PartialEq)]
pub enum Completion<T> {
    /// Finished.
    Done(T),
    /// Stopped at a period boundary because the interrupt flag was set.
    Interrupted,
}

impl<T> Completion<T> {
    /// Map the finished value.
    pub fn map<U>(self, f: impl FnOnce(T) -> U) -> Completion<U> {
        match self {
            Self::Done(t) => Completion::Done(f(t)),
            Self::Interrupted => Completion::Interrupted,
        }
    }
}

/// Why a case failed (the kind a sweep records for a failed point).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// A damper journal reached the eccentricity limit `sfd.eps_max` (the film closed).
    FilmEccentricityLimit,
    /// The state became NaN or infinite.
    NonFiniteState,
    /// The integrator's step budget was exhausted.
    StepLimit,
    /// The adaptive step size underflowed.
    StepSizeUnderflow,
    /// An inner solver (film solve, eigenvalues) failed.
    Solver,
    /// The recording sink stopped.
    Recording,
    /// Anything else.
    Other,
}

/// The part of a case an integration failure happened in (the clock restarts at the window).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CasePart {
    /// The discarded transient.
    Transient,
    /// The analysed span after the transient.
    Window,
}

/// Errors of a case run. Each message is one line that already holds its cause (so `source()` is empty
/// and a printed chain never repeats it), with times in seconds.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum CaseError {
    /// The integration failed.
    Integrate {
        /// Speed of the case.
        speed_rpm: f64,
        /// Where in the case.
        part: CasePart,
        /// The time scale ωn (rad/s): the integrator's dimensionless time is τ = ωn t.
        omega_n_rad_s: f64,
        /// The integrator's error.
        source: IntegrateError,
    },
    /// A transient or section analysis failed.
    Analysis {
        /// Speed of the case.
        speed_rpm: f64,
        /// The analysis error.
        source: AnalysisError,
    },
    /// The output sink stopped.
    Sink {
        /// Speed of the case.
        speed_rpm: f64,
        /// The sink's error.
        source: SinkError,
    },
    /// The squeeze-film damper could not be built.
    Damper(SfdError),
    /// The linearised model could not be analysed.
    Modes(crate::integrate::EvalError),
    /// A case asked for a damper the setup was not prepared for.
    DamperNotPrepared {
        /// The damper asked for.
        damper: DamperKind,
        /// The dampers prepared.
        prepared: Vec<DamperKind>,
    },
    /// The automatic RK4 step cannot resolve this speed within [`MAX_STEPS_PER_PERIOD`].
    Unresolved {
        /// Speed of the case.
        speed_rpm: f64,
        /// Steps per system period the automatic rule asks for.
        steps_per_period: f64,
        /// The frequency the step resolves (Hz, [`Setup::step_frequency_hz`]).
        f_max_hz: f64,
        /// System period (s).
        period_s: f64,
    },
}

impl From<SfdError> for CaseError {
    fn from(e: SfdError) -> Self {
        Self::Damper(e)
    }
}

/// A speed as written in messages.
fn rpm(v: f64) -> String {
    crate::config::fmt_value(v)
}

/// A time in seconds as written in messages.
fn secs(tau: f64, omega_n_rad_s: f64) -> String {
    format!("{:.6} s", tau / omega_n_rad_s)
}

fn describe_integrate(f: &mut std::fmt::Formatter<'_>, e: &IntegrateError, wn: f64) -> std::fmt::Result {
    match e {
        IntegrateError::StepLimit { t, max_steps, .. } => write!(
            f,
            "the step budget integrator.max_steps = {max_steps} ran out {} into it: raise integrator.max_steps \
             (at most 1e10) or shorten the transient or window",
            secs(*t, wn)
        ),
        IntegrateError::NonFiniteState { t, index, value } => write!(
            f,
            "state {} became {value} {} into it: the integration diverged (more RK4 steps with \
             integrator.steps_per_period, or method = \"dopri5\", may help)",
            crate::model::STATE_NAMES.get(*index).copied().unwrap_or("?"),
            secs(*t, wn)
        ),
        IntegrateError::StepSizeUnderflow { t, h, h_min } => write!(
            f,
            "the dopri5 step fell to {} (below {}) {} into it: loosen integrator.abstol and reltol, or use \
             method = \"rk4\"",
            secs(*h, wn),
            secs(*h_min, wn),
            secs(*t, wn)
        ),
        // the model's message already gives the time in seconds
        IntegrateError::Eval(ev) => write!(f, "{}", ev.message),
        other => write!(f, "{other}"),
    }
}

impl std::fmt::Display for CaseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Integrate { speed_rpm, part, omega_n_rad_s, source } => {
                let part = match part {
                    CasePart::Transient => "transient",
                    CasePart::Window => "analysis window",
                };
                write!(f, "integration failed at {} rpm, in the {part}: ", rpm(*speed_rpm))?;
                describe_integrate(f, source, *omega_n_rad_s)
            }
            Self::Analysis { speed_rpm, source } => write!(f, "at {} rpm: {source}", rpm(*speed_rpm)),
            Self::Sink { speed_rpm, source } => write!(f, "at {} rpm: {source}", rpm(*speed_rpm)),
            Self::Damper(e) => write!(f, "building the squeeze-film damper: {e}"),
            Self::Modes(e) => write!(f, "linearised model: {e}"),
            Self::DamperNotPrepared { damper, prepared } => {
                write!(f, "damper {damper:?} was not prepared by this setup (prepared: {prepared:?})")
            }
            Self::Unresolved { speed_rpm, steps_per_period, f_max_hz, period_s } => {
                let steps = format!("{:.3e}", steps_per_period.ceil());
                write!(
                    f,
                    "--rpm {}: the automatic RK4 step needs {steps} steps per system period (the {:.0} Hz mode \
                     over a {} s period), more than the {} allowed: choose a higher speed or give \
                     integrator.steps_per_period",
                    rpm(*speed_rpm),
                    f_max_hz,
                    crate::config::fmt_value(*period_s),
                    crate::config::fmt_value(f64::from(MAX_STEPS_PER_PERIOD)),
                )
            }
        }
    }
}

impl std::error::Error for CaseError {}

impl CaseError {
    /// The failure kind recorded for a failed sweep point.
    pub fn kind(&self) -> FailureKind {
        match self {
            Self::Integrate { source, .. }
            | Self::Analysis { source: AnalysisError::Integrate(source), .. } => integrate_kind(source),
            Self::Analysis { source: AnalysisError::Eval(e), .. } => eval_kind(e.kind),
            Self::Analysis { .. } | Self::Modes(_) => FailureKind::Solver,
            Self::Sink { .. } => FailureKind::Recording,
            Self::Unresolved { .. } => FailureKind::StepLimit,
            Self::Damper(_) | Self::DamperNotPrepared { .. } => FailureKind::Other,
        }
    }
}

fn eval_kind(k: EvalKind) -> FailureKind {
    match k {
        EvalKind::DomainLimit => FailureKind::FilmEccentricityLimit,
        EvalKind::NonFinite => FailureKind::NonFiniteState,
        EvalKind::Solver => FailureKind::Solver,
        EvalKind::Other => FailureKind::Other,
    }
}

/// The failure kind of an integration error.
pub fn integrate_kind(e: &IntegrateError) -> FailureKind {
    match e {
        IntegrateError::Eval(e) => eval_kind(e.kind),
        IntegrateError::NonFiniteState { .. } => FailureKind::NonFiniteState,
        IntegrateError::StepLimit { .. } => FailureKind::StepLimit,
        IntegrateError::StepSizeUnderflow { .. } => FailureKind::StepSizeUnderflow,
        IntegrateError::DimensionMismatch { .. } | IntegrateError::InvalidSetting { .. } => {
            FailureKind::Other
        }
    }
}

/// What a configuration needs once, before any case: the dampers (the SFD's fast tables are built here)
/// and the linearised model's extreme frequencies.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The squeeze-film damper model (shared by both locations), when a case may use it.
    sfd: Option<SfdForceModel>,
    /// Dampers prepared.
    prepared: Vec<DamperKind>,
    /// Highest linearised natural frequency (Hz), for the automatic RK4 step.
    pub f_max_hz: f64,
    /// Slowest linearised decay rate without film (1/s), for the automatic transient.
    pub slowest_decay_rate_1_s: f64,
    /// Fastest linearised decay rate (1/s) with the prepared dampers as linear ones (the film at its
    /// centred damping), for the automatic RK4 step.
    pub fastest_decay_rate_1_s: f64,
    /// Time spent building the dampers (s).
    pub damper_build_s: f64,
}

impl Setup {
    /// Prepare `cfg` for cases with its own damper (`supports.damper`).
    pub fn new(cfg: &RunConfig) -> Result<Self, CaseError> {
        Self::for_dampers(cfg, &[cfg.damper])
    }

    /// Prepare `cfg` for cases with any of `dampers` (cases without film need no preparation).
    pub fn for_dampers(cfg: &RunConfig, dampers: &[DamperKind]) -> Result<Self, CaseError> {
        let start = std::time::Instant::now();
        // Same design at both locations: build once, share the tables.
        let sfd = if dampers.contains(&DamperKind::Sfd) { Some(SfdForceModel::new(&cfg.sfd)?) } else { None };
        let damper_build_s = start.elapsed().as_secs_f64();
        let mut setup = Self::modal(cfg, dampers)?;
        setup.sfd = sfd;
        setup.damper_build_s = damper_build_s;
        Ok(setup)
    }

    /// The linearised data alone (no film tables: nothing can run with it, but it knows the steps).
    fn modal(cfg: &RunConfig, dampers: &[DamperKind]) -> Result<Self, CaseError> {
        let f = modes::natural_frequencies_hz(&cfg.gears).map_err(CaseError::Modes)?;
        let rate = modes::slowest_decay_rate_1_s(&cfg.gears).map_err(CaseError::Modes)?;
        // the stiffest damping any prepared damper adds at each location (the film at its centred value)
        let mut support = [0.0f64; 2];
        for d in dampers {
            let c = match d {
                DamperKind::None => [0.0; 2],
                DamperKind::Linear => cfg.linear_damping_n_s_m,
                DamperKind::Sfd => [crate::sfd::closed_form::centred_damping_n_s_m(&cfg.sfd); 2],
            };
            support = [support[0].max(c[0]), support[1].max(c[1])];
        }
        let fastest = modes::fastest_decay_rate_1_s(&cfg.gears, support).map_err(CaseError::Modes)?;
        let mut prepared = dampers.to_vec();
        prepared.sort_by_key(|d| *d as u8);
        prepared.dedup();
        Ok(Self {
            sfd: None,
            prepared,
            f_max_hz: f.last().copied().unwrap_or(0.0),
            slowest_decay_rate_1_s: rate,
            fastest_decay_rate_1_s: fastest,
            damper_build_s: 0.0,
        })
    }

    /// [`Self::check_speed`] for `cfg`'s own damper, before anything is built (the linearised model only:
    /// milliseconds, no film tables), so a command can refuse a speed before it creates a file.
    pub fn check_speed_of(cfg: &RunConfig, speed_rpm: f64) -> Result<(), CaseError> {
        Self::modal(cfg, &[cfg.damper])?.check_speed(cfg, speed_rpm)
    }

    /// Film-force providers at gear 1 and the intermediate shaft for `damper` (`None` = no film).
    pub fn dampers(
        &self,
        cfg: &RunConfig,
        damper: DamperKind,
    ) -> Result<[Option<Box<dyn SupportForce>>; 2], CaseError> {
        // "No film" needs no preparation.
        if damper != DamperKind::None && !self.prepared.contains(&damper) {
            return Err(CaseError::DamperNotPrepared { damper, prepared: self.prepared.clone() });
        }
        Ok(match damper {
            DamperKind::None => [None, None],
            DamperKind::Linear => cfg
                .linear_damping_n_s_m
                .map(|c| Some(Box::new(LinearDamper { damping_n_s_m: c }) as Box<dyn SupportForce>)),
            DamperKind::Sfd => match &self.sfd {
                Some(m) => [Some(Box::new(m.clone())), Some(Box::new(m.clone()))],
                None => return Err(CaseError::DamperNotPrepared { damper, prepared: self.prepared.clone() }),
            },
        })
    }

    /// The gear model at `speed_rpm` with `damper`.
    pub fn model(&self, cfg: &RunConfig, speed_rpm: f64, damper: DamperKind) -> Result<GearRotor, CaseError> {
        Ok(GearRotor::new(&cfg.gears, speed_rpm, self.dampers(cfg, damper)?))
    }

    /// RK4 steps per system period: the configured number, or the automatic choice — at least
    /// `steps_per_mode_period` steps per period of the highest linearised natural frequency (20 by
    /// default; a heavily damped mode counts with its decay rate over 2π) and at least [`MIN_STEPS_PER_MESH_HARMONIC`] steps per period of
    /// the highest mesh harmonic of either stage, rounded up to an integer per system period. Capped at
    /// [`MAX_STEPS_PER_PERIOD`]; [`Self::check_speed`] refuses the speeds where the cap binds.
    pub fn rk4_steps_per_period(&self, cfg: &RunConfig, speed_rpm: f64) -> u32 {
        if let Some(n) = cfg.integrator.steps_per_period {
            return n;
        }
        self.auto_steps_per_period(cfg, speed_rpm).min(f64::from(MAX_STEPS_PER_PERIOD)) as u32
    }

    /// The automatic step count before the cap (see [`Self::rk4_steps_per_period`]).
    fn auto_steps_per_period(&self, cfg: &RunConfig, speed_rpm: f64) -> f64 {
        let g = &cfg.gears;
        let t = g.system_period_s(speed_rpm);
        let modes = (f64::from(cfg.integrator.steps_per_mode_period) * self.step_frequency_hz() * t).ceil();
        // Mesh periods of each stage per system period: z2/gcd(z2, z3) of stage 1, z3/gcd(z2, z3) of stage 2.
        let n1 = f64::from(g.mesh_periods_per_system_period());
        let n2 = n1 * f64::from(g.teeth[2]) / f64::from(g.teeth[1]);
        let harmonics = |s: usize| {
            g.stiffness_harmonics[s].amplitudes.len().max(g.ste_harmonics[s].amplitudes.len()).max(1) as f64
        };
        let mesh = f64::from(MIN_STEPS_PER_MESH_HARMONIC) * (n1 * harmonics(0)).max(n2 * harmonics(1));
        modes.max(mesh.round()).max(1.0)
    }

    /// The frequency the automatic step resolves with `steps_per_mode_period` steps: the highest natural
    /// frequency, or the fastest decay rate over 2π when a heavily damped mode is faster (Hz).
    pub fn step_frequency_hz(&self) -> f64 {
        self.f_max_hz.max(self.fastest_decay_rate_1_s / std::f64::consts::TAU)
    }

    /// Refuse a speed the automatic RK4 step cannot resolve within [`MAX_STEPS_PER_PERIOD`] (very low
    /// speeds, whose long system period holds too many periods of the highest mode). Explicit
    /// `integrator.steps_per_period` and dopri5 are the caller's choice and always accepted.
    pub fn check_speed(&self, cfg: &RunConfig, speed_rpm: f64) -> Result<(), CaseError> {
        if cfg.integrator.method != Method::Rk4 || cfg.integrator.steps_per_period.is_some() {
            return Ok(());
        }
        let n = self.auto_steps_per_period(cfg, speed_rpm);
        if n > f64::from(MAX_STEPS_PER_PERIOD) {
            return Err(CaseError::Unresolved {
                speed_rpm,
                steps_per_period: n,
                f_max_hz: self.step_frequency_hz(),
                period_s: cfg.gears.system_period_s(speed_rpm),
            });
        }
        Ok(())
    }

    /// The automatic transient: 5 time constants of the slowest linearised mode without film (a
    /// conservative bound: film damping only adds to it), at most [`MAX_AUTO_TRANSIENT_S`] — an undamped
    /// mode (decay rate 0, e.g. `supports.gear4_damping_n_s_m = 0`) gets that maximum, and the settle test
    /// ends it earlier when the stroboscopic points repeat; or `integrator.transient_s`.
    pub fn transient_s(&self, cfg: &RunConfig) -> f64 {
        cfg.integrator.transient_s.unwrap_or_else(|| self.auto_transient_s())
    }

    fn auto_transient_s(&self) -> f64 {
        let rate = self.slowest_decay_rate_1_s;
        // NaN and rates ≤ 0 (an undamped mode) take the maximum as well
        if rate > 5.0 / MAX_AUTO_TRANSIENT_S { 5.0 / rate } else { MAX_AUTO_TRANSIENT_S }
    }

    /// Whether the automatic transient is the maximum duration rather than 5 time constants (an undamped
    /// or nearly undamped mode): such a transient that does not settle is reported `ended_by: cap`.
    pub fn transient_is_capped(&self, cfg: &RunConfig) -> bool {
        cfg.integrator.transient_s.is_none() && self.auto_transient_s() >= MAX_AUTO_TRANSIENT_S
    }
}

/// The fewest RK4 steps per period of the highest mesh harmonic the automatic step takes (16 per mesh
/// period for the default single harmonic). Measured on the default set at 200 000 rpm: the
/// natural-frequency rule alone takes 4 steps per system period and gives a stage-1 dynamic factor of 2.70
/// against the converged 3.564 (−24 %); 16 per mesh period (32 per system period) give 3.563.
pub const MIN_STEPS_PER_MESH_HARMONIC: u32 = 16;

/// The most RK4 steps per system period (the upper bound of `integrator.steps_per_period`).
pub const MAX_STEPS_PER_PERIOD: u32 = 1_000_000;

/// The longest automatic transient (s): 20 times the default set's 5 time constants (0.094 s).
pub const MAX_AUTO_TRANSIENT_S: f64 = 2.0;

/// The shortest transient (system periods), automatic or explicit: the settle test compares at least
/// two stroboscopic points.
pub const MIN_TRANSIENT_PERIODS: u64 = 2;

/// Where a case starts (always at τ = 0, excitation phase 0).
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// The configured initial state (`integrator.initial_state`: static equilibrium or the seed's 0.1).
    Configured,
    /// A hand-over state: the dimensionless end state of the previous point of a chain.
    Handover([f64; DIM]),
}

/// How long a transient may last.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientSpec {
    /// Longest transient before the extension (system periods).
    pub cap_periods: u64,
    /// Shortest transient (system periods): the settle test starts after it.
    pub min_periods: u64,
    /// An unsettled transient at its cap is extended up to this multiple of the cap (1 = none).
    pub extension: u32,
    /// Settle tolerance (relative to the state's norm; also used as the absolute floor).
    pub settle_tolerance: f64,
    /// Largest period multiple n of the settle test (points repeat after n periods).
    pub max_settle_n: usize,
    /// How a transient that ends unsettled is reported: `time_constants` for a fresh start of 5 time
    /// constants, `cap` under continuation and for the maximum duration of an undamped mode.
    pub fresh: bool,
    /// A continued point whose case carries the continued orbit ([`CaseSpec::continued_orbit`]) ends its
    /// transient once a stroboscopic point is within this fraction of the state's norm of the orbit's
    /// state (`study.transient_orbit_tolerance`; unused otherwise).
    pub orbit_tolerance: f64,
}

impl TransientSpec {
    /// The full automatic transient from the configured start: `integrator.transient_s` (or 5 time
    /// constants, at most [`MAX_AUTO_TRANSIENT_S`]), ended early once successive stroboscopic points repeat
    /// with period n ≤ 8; no extension; never shorter than [`MIN_TRANSIENT_PERIODS`].
    pub fn fresh(cfg: &RunConfig, setup: &Setup, speed_rpm: f64) -> Self {
        let t = cfg.gears.system_period_s(speed_rpm);
        Self {
            cap_periods: ((setup.transient_s(cfg) / t).ceil() as u64).max(MIN_TRANSIENT_PERIODS),
            min_periods: MIN_TRANSIENT_PERIODS,
            extension: 1,
            settle_tolerance: cfg.integrator.settle_tolerance,
            max_settle_n: 8,
            fresh: !setup.transient_is_capped(cfg),
            orbit_tolerance: cfg.study.transient_orbit_tolerance,
        }
    }

    /// The transient of a continuation point (`[study]`: `transient_cap_s`, `transient_extension`).
    pub fn continuation(cfg: &RunConfig, setup: &Setup, speed_rpm: f64) -> Self {
        let t = cfg.gears.system_period_s(speed_rpm);
        let cap_s = cfg.study.transient_cap_s.value().unwrap_or_else(|| setup.transient_s(cfg));
        Self {
            cap_periods: ((cap_s / t).ceil() as u64).max(MIN_TRANSIENT_PERIODS),
            min_periods: MIN_TRANSIENT_PERIODS,
            extension: cfg.study.transient_extension.max(1),
            settle_tolerance: cfg.integrator.settle_tolerance,
            max_settle_n: 8,
            fresh: false,
            orbit_tolerance: cfg.study.transient_orbit_tolerance,
        }
    }
}

/// How the span after the transient is analysed and recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WindowSpec {
    /// Statistics and peak-to-peak values over the last `window_periods` periods.
    pub window_periods: u32,
    /// State history recorded over the last `recorded_periods` periods.
    pub recorded_periods: u32,
    /// Samples per period of the history.
    pub samples_per_period: u32,
    /// Stroboscopic points at the ends of the last `poincare_points` periods.
    pub poincare_points: u32,
}

impl WindowSpec {
    /// The `[output]` section of `cfg`, with one stroboscopic point per window period.
    pub fn output(cfg: &RunConfig) -> Self {
        let o = &cfg.output;
        Self {
            window_periods: o.window_periods,
            recorded_periods: o.recorded_periods,
            samples_per_period: o.samples_per_period,
            poincare_points: o.window_periods,
        }
    }

    /// The `[study]` section of `cfg`.
    pub fn study(cfg: &RunConfig) -> Self {
        let s = &cfg.study;
        Self {
            window_periods: s.window_periods,
            recorded_periods: s.recorded_periods,
            samples_per_period: cfg.output.samples_per_period,
            poincare_points: s.poincare_points,
        }
    }

    /// Periods integrated after the transient: the longest of the three parts (they all end together).
    pub fn span_periods(&self) -> u32 {
        self.window_periods.max(self.recorded_periods).max(self.poincare_points).max(1)
    }
}

/// One case to run.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSpec {
    /// Input speed (rpm).
    pub speed_rpm: f64,
    /// Damper at both locations.
    pub damper: DamperKind,
    /// Start state.
    pub start: Start,
    /// Transient.
    pub transient: TransientSpec,
    /// Analysis span.
    pub window: WindowSpec,
    /// A continued point: the state at phase 0 of the continued family orbit at this speed, when it is
    /// stable with |μ|max ≤ `study.lyapunov_certify_max_modulus` (`sweep::gear`); the transient ends
    /// once the motion reaches it ([`TransientSpec::orbit_tolerance`]). A point whose motion is on
    /// another attractor (after a jump) never comes that close and runs its full transient.
    pub continued_orbit: Option<Vec<f64>>,
}

impl CaseSpec {
    /// The single case of `gearsfd run`: the configured damper and start, the full transient, the
    /// `[output]` window.
    pub fn single(cfg: &RunConfig, setup: &Setup, speed_rpm: f64) -> Self {
        Self {
            speed_rpm,
            damper: cfg.damper,
            start: Start::Configured,
            transient: TransientSpec::fresh(cfg, setup, speed_rpm),
            window: WindowSpec::output(cfg),
            continued_orbit: None,
        }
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

fn stat(r: &Range, scale: f64) -> Stat {
    Stat { mean: r.mean() * scale, min: r.min * scale, max: r.max * scale }
}

/// Tooth-impact regime of a stage over the window (Kahraman & Singh, JSV 142 (1990) 49–75).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ImpactRegime {
    /// The teeth stay in drive-side contact.
    None,
    /// The teeth separate but never touch the back side.
    SingleSided,
    /// The teeth separate and hit the back side.
    DoubleSided,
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
    /// Impact regime.
    pub impact_regime: ImpactRegime,
}

/// How the transient ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TransientEnd {
    /// Successive stroboscopic points repeated with period n ≤ 8 to the settle tolerance.
    PoincareSettled,
    /// The full automatic transient (or `integrator.transient_s`) elapsed.
    TimeConstants,
    /// The transient's maximum duration elapsed unsettled: the continuation cap (possibly extended), or
    /// [`MAX_AUTO_TRANSIENT_S`] for a fresh start whose slowest mode is undamped.
    Cap,
    /// A continued point's motion reached the continued stable orbit ([`CaseSpec::continued_orbit`]).
    ContinuedOrbit,
}

/// How the transient ended, with its length.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientSummary {
    /// Discarded duration (s).
    pub duration_s: f64,
    /// Discarded system periods.
    pub periods: u64,
    /// Why it ended.
    pub ended_by: TransientEnd,
    /// Whether the stroboscopic points repeated (never true for a transient that ended at its cap).
    pub settled: bool,
    /// Period multiple n of the repetition, when settled.
    pub settle_period_n: Option<u32>,
    /// Periods added beyond the cap by the extension.
    pub extended_periods: u64,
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

impl StepSummary {
    fn add(&mut self, s: &crate::integrate::Stats) {
        self.accepted += s.accepted;
        self.rejected += s.rejected;
        self.rhs_evals += s.rhs_evals;
    }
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

/// The force a support transmits to the housing, k x + c ẋ − F_film (squirrel cage and film in
/// parallel; the gear-4 bearing without film), over the window, from the step ends.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SupportForceSummary {
    /// Mean force (x, y), N — the static load.
    pub mean_n: [f64; 2],
    /// Peak-to-peak of the x and y components (N).
    pub ppv_n: [f64; 2],
    /// RMS of the dynamic part |F − F̄| (N).
    pub rms_dynamic_n: f64,
    /// Largest magnitude |F| (N).
    pub max_n: f64,
}

/// Summary of one case (printed as JSON by `gearsfd run`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSummary {
    /// Input speed (rpm).
    pub speed_rpm: f64,
    /// Damper model at both locations.
    pub damper_kind: DamperKind,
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
    /// System periods analysed (statistics window) after the transient.
    pub analysis_periods: u32,
    /// System periods of recorded history.
    pub recorded_periods: u32,
    /// Peak-to-peak value of each lateral displacement over the window, from the dense output (µm).
    pub ppv_um: BTreeMap<&'static str, f64>,
    /// Peak-to-peak value of each lateral displacement over the recorded samples (µm).
    pub ppv_recorded_um: BTreeMap<&'static str, f64>,
    /// Stage 1 and stage 2 mesh results.
    pub stages: [StageSummary; 2],
    /// Force transmitted to the housing at damper 1 (gear 1), damper 2 (intermediate shaft) and the
    /// gear-4 bearing.
    pub support_force: [SupportForceSummary; 3],
    /// Film results at gear 1 and the intermediate shaft (absent without dampers).
    pub film: Option<[FilmSummary; 2]>,
    /// Squeeze-film Reynolds number ρ ω_m1 c²/μ with the stage-1 mesh frequency (SFD only; the
    /// inertia-free Reynolds equation is optimistic when it is not small).
    pub squeeze_reynolds_number: Option<f64>,
    /// Integration work (transient + analysis).
    pub steps: StepSummary,
}

/// Everything a case produces besides the streamed samples.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The summary.
    pub summary: CaseSummary,
    /// Dimensionless state at the end, at phase 0 (the next speed of a chain starts here at τ = 0).
    pub end_state: [f64; DIM],
    /// Dimensionless stroboscopic points of the last `poincare_points` periods (the last is `end_state`).
    pub poincare: Vec<[f64; DIM]>,
    /// RK4 steps per period used (0 for dopri5).
    pub steps_per_period: u32,
}

enum AnyStepper {
    Rk4(Rk4),
    Dopri5(Dopri5),
}

impl DenseOutput for AnyStepper {
    fn interpolate(&self, t: f64, out: &mut [f64]) {
        match self {
            Self::Rk4(s) => s.interpolate(t, out),
            Self::Dopri5(s) => s.interpolate(t, out),
        }
    }
}

impl<S: OdeSystem + ?Sized> Stepper<S> for AnyStepper {
    fn name(&self) -> &'static str {
        match self {
            Self::Rk4(s) => Stepper::<S>::name(s),
            Self::Dopri5(s) => Stepper::<S>::name(s),
        }
    }
    fn init(&mut self, sys: &mut S, state: &State) -> Result<u32, IntegrateError> {
        match self {
            Self::Rk4(s) => s.init(sys, state),
            Self::Dopri5(s) => s.init(sys, state),
        }
    }
    fn step(&mut self, sys: &mut S, state: &mut State, t_end: f64) -> Result<StepInfo, IntegrateError> {
        match self {
            Self::Rk4(s) => s.step(sys, state, t_end),
            Self::Dopri5(s) => s.step(sys, state, t_end),
        }
    }
}

/// A stepper with a step budget for the whole case (`integrator.max_steps`), over every integration call
/// of the transient and the window.
struct Budgeted {
    inner: AnyStepper,
    used: u64,
    max_steps: u64,
}

impl DenseOutput for Budgeted {
    fn interpolate(&self, t: f64, out: &mut [f64]) {
        self.inner.interpolate(t, out);
    }
}

impl<S: OdeSystem + ?Sized> Stepper<S> for Budgeted {
    fn name(&self) -> &'static str {
        Stepper::<S>::name(&self.inner)
    }
    fn init(&mut self, sys: &mut S, state: &State) -> Result<u32, IntegrateError> {
        self.inner.init(sys, state)
    }
    fn step(&mut self, sys: &mut S, state: &mut State, t_end: f64) -> Result<StepInfo, IntegrateError> {
        if self.used >= self.max_steps {
            return Err(IntegrateError::StepLimit {
                t: state.t,
                steps: self.used,
                max_steps: self.max_steps,
            });
        }
        self.used += 1;
        self.inner.step(sys, state, t_end)
    }
}

/// Simulate one case and stream its history and stroboscopic points to `sink`.
pub fn run_case(
    cfg: &RunConfig,
    setup: &Setup,
    spec: &CaseSpec,
    sink: &mut dyn CaseSink,
    interrupt: &Interrupt,
) -> Result<Completion<CaseResult>, CaseError> {
    let speed_rpm = spec.speed_rpm;
    setup.check_speed(cfg, speed_rpm)?;
    let omega_n_rad_s = cfg.gears.omega_n_rad_s();
    let fail_in = |part| move |source| CaseError::Integrate { speed_rpm, part, omega_n_rad_s, source };
    let fail = fail_in(CasePart::Window);
    let ds = setup.dampers(cfg, spec.damper)?;
    let damper = ds[0].as_ref().map_or_else(|| "none".to_string(), |d| d.describe());
    let observer_dampers = ds.clone();
    let mut m = GearRotor::new(&cfg.gears, speed_rpm, ds);
    let period = m.period();
    let wn = m.c.omega_n;
    let period_s = period / wn;
    let y0 = match &spec.start {
        Start::Handover(y) => *y,
        Start::Configured => match cfg.integrator.initial_state {
            InitialState::Static => m.static_state(),
            InitialState::Seed => [0.1; DIM],
        },
    };
    let ig = &cfg.integrator;
    let mut n_steps = 0;
    let inner = match ig.method {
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
    // integrator.max_steps is the budget of the whole case, not of one integration call
    let mut stepper = Budgeted { inner, used: 0, max_steps: ig.max_steps };
    let method = Stepper::<GearRotor>::name(&stepper);
    let limits = Limits { max_steps: ig.max_steps };
    let mut steps = StepSummary::default();
    let mut st = State::new(0.0, y0.to_vec());

    // Transient: whichever comes first of the cap and repeating stroboscopic points; report which (the
    // generic core every point runs, `core::run_point_transient`).
    let tr = &spec.transient;
    let stop = || interrupt.is_set();
    let analysis_fail = |source| match source {
        // an integration error of the transient is reported with the case's time scale
        AnalysisError::Integrate(e) => fail_in(CasePart::Transient)(e),
        source => CaseError::Analysis { speed_rpm, source },
    };
    let orbit = spec.continued_orbit.as_deref().filter(|_| tr.orbit_tolerance > 0.0);
    let run =
        match core::run_point_transient(&mut m, &mut stepper, &mut st, period, tr, orbit, &limits, &stop)
            .map_err(analysis_fail)?
        {
            Completion::Done(r) => r,
            Completion::Interrupted => return Ok(Completion::Interrupted),
        };
    steps.add(&run.stats);
    let (transient_periods, extended_periods, settle_n) = (run.periods, run.extended_periods, run.settle_n);
    let settled = settle_n.is_some() || run.on_orbit;
    // The transient ends at a whole number of periods: restart the clock at τ = 0 (phase 0), so the span and
    // everything after it do not depend on the transient's length.
    st.t = 0.0;
    let transient = TransientSummary {
        duration_s: transient_periods as f64 * period_s,
        periods: transient_periods,
        ended_by: match (settle_n, run.on_orbit, tr.fresh) {
            (Some(_), _, _) => TransientEnd::PoincareSettled,
            (None, true, _) => TransientEnd::ContinuedOrbit,
            (None, false, true) => TransientEnd::TimeConstants,
            (None, false, false) => TransientEnd::Cap,
        },
        settled,
        settle_period_n: settle_n,
        extended_periods: if settled { 0 } else { extended_periods },
    };

    let w = &spec.window;
    let layout = SpanLayout {
        span: w.span_periods(),
        window: w.window_periods.max(1),
        recorded: w.recorded_periods,
        poincare: w.poincare_points,
        samples_per_period: w.samples_per_period.max(1),
    };
    let g = &cfg.gears;
    let supports = SupportCoefficients {
        stiffness_n_m: [g.cage_stiffness_n_m[0], g.cage_stiffness_n_m[1], g.gear4_stiffness_n_m],
        damping_n_s_m: [g.cage_damping_n_s_m[0], g.cage_damping_n_s_m[1], g.gear4_damping_n_s_m],
    };
    let clearance_m = (spec.damper == DamperKind::Sfd).then_some(cfg.sfd.clearance_m);
    let mut obs =
        WindowObserver::new(m.c.clone(), sink, layout, st.t, &stop, observer_dampers, clearance_m, supports);
    let sink_fail = |source| CaseError::Sink { speed_rpm, source };
    obs.start(&st.y).map_err(sink_fail)?;
    let ws = obs.window_start();
    let t_end = f64::from(layout.span) * period;
    let (span_stats, _) =
        match core::run_point_span(&mut m, &mut stepper, &mut st, &[ws, t_end], &limits, &mut obs) {
            Ok(r) => r,
            Err(core::CoreError::Span(e)) => return Err(fail(e)),
            Err(core::CoreError::Transient(e)) => return Err(CaseError::Analysis { speed_rpm, source: e }),
        };
    steps.add(&span_stats);
    if let Some(e) = obs.sink_error.take() {
        return Err(sink_fail(e));
    }
    if obs.interrupted {
        return Ok(Completion::Interrupted);
    }
    let b1 = m.c.b1;
    let ppv_um = LATERAL.iter().zip(&obs.lateral).map(|(n, r)| (*n, r.ppv() * b1 * 1e6)).collect();
    // From the recorded (physical) samples: max − min, then µm — what a reader of the file recomputes.
    let ppv_recorded_um =
        LATERAL.iter().zip(&obs.recorded_lateral).map(|(n, r)| (*n, r.ppv() * 1e6)).collect();
    let statics = g.static_mesh_forces_n();
    let stages = [0, 1].map(|s| {
        let f = stat(&obs.force[s], 1.0);
        let separated = obs.separated[s] / obs.total;
        let back = obs.back[s] / obs.total;
        StageSummary {
            deflection_um: stat(&obs.xr[s], 1e6),
            dte_ppv_um: obs.xr[s].ppv() * 1e6,
            mesh_force_n: f,
            static_force_n: statics[s],
            dynamic_factor: f.max / statics[s],
            separated_fraction: separated,
            back_side_fraction: back,
            impact_regime: if back > 0.0 {
                ImpactRegime::DoubleSided
            } else if separated > 0.0 {
                ImpactRegime::SingleSided
            } else {
                ImpactRegime::None
            },
        }
    });
    let support_force = [0, 1, 2].map(|k| {
        let [fx, fy] = &obs.transmitted[k];
        let (mx, my) = (fx.mean(), fy.mean());
        // RMS of |F − F̄| from the component variances.
        let rms = (fx.rms_dynamic().powi(2) + fy.rms_dynamic().powi(2)).sqrt();
        SupportForceSummary {
            mean_n: [mx, my],
            ppv_n: [fx.ppv(), fy.ppv()],
            rms_dynamic_n: rms,
            max_n: obs.transmitted_abs[k].max,
        }
    });
    let has_film = obs.dampers.iter().any(Option::is_some);
    let window_s = f64::from(layout.window) * period_s;
    let film = has_film.then(|| {
        [0, 1].map(|k| FilmSummary {
            max_eccentricity_ratio: obs.clearance_m.map(|_| obs.film_eps[k]),
            max_force_n: obs.film_force[k],
            dissipated_power_w: obs.film_work_j[k] / window_s,
            work_per_period_j: obs.film_work_j[k] / f64::from(layout.window),
        })
    });
    let squeeze_reynolds_number = (spec.damper == DamperKind::Sfd).then(|| {
        let wm = g.mesh_frequencies_rad_s(speed_rpm)[0];
        cfg.oil_density_kg_m3 * wm * cfg.sfd.clearance_m.powi(2) / cfg.sfd.viscosity_pa_s
    });
    let poincare = std::mem::take(&mut obs.strobe);
    let mut end_state = [0.0; DIM];
    end_state.copy_from_slice(&st.y);
    let summary = CaseSummary {
        speed_rpm,
        damper_kind: spec.damper,
        damper,
        equations: g.equations,
        method,
        steps_per_period: n_steps,
        mesh_frequency_hz: g.mesh_frequencies_rad_s(speed_rpm).map(|w| w / std::f64::consts::TAU),
        system_period_s: period_s,
        transient,
        analysis_periods: layout.window,
        recorded_periods: layout.recorded,
        ppv_um,
        ppv_recorded_um,
        stages,
        support_force,
        film,
        squeeze_reynolds_number,
        steps,
    };
    Ok(Completion::Done(CaseResult { summary, end_state, poincare, steps_per_period: n_steps }))
}
