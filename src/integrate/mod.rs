//! Time integration: problem traits, caller-owned state, steppers and one driver loop.
//!
//! Separation of concerns follows the house style (problem, method, state, driver, observer):
//! - [`OdeSystem`] / [`Jacobian`] describe the problem `y' = f(t, y)` and its derivative `∂f/∂y`;
//! - a [`Stepper`] ([`Rk4`], [`Dopri5`]) owns only coefficients and scratch buffers;
//! - the caller owns the [`State`];
//! - [`integrate`] is the single driver loop: it enforces limits, checks for non-finite states,
//!   and calls an [`Observer`] after every accepted step with access to the stepper's dense output.
//!
//! Nothing in this module knows about gears, films or any particular model.

pub mod dopri5;
mod driver;
mod rk4;

pub use dopri5::{Dopri5, Tolerances};
pub use driver::{Limits, Outcome, Stats, StopReason, integrate};
pub use rk4::Rk4;

use std::ops::ControlFlow;

/// Failure of a right-hand-side or Jacobian evaluation (e.g. a damper driven beyond its clearance).
/// The message names the quantity and its value; `t` is the model time of the evaluation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message} (at model time t = {t})")]
pub struct EvalError {
    /// Time of the failed evaluation, in the system's own time unit.
    pub t: f64,
    /// What kind of failure, for callers that react to it (a sweep records a failed point with it).
    pub kind: EvalKind,
    /// What went wrong, with the offending value and the allowed range.
    pub message: String,
}

/// The kind of an [`EvalError`], in terms any model can use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EvalKind {
    /// The state left the domain where the model is defined (e.g. a damper journal at its
    /// eccentricity limit).
    DomainLimit,
    /// A non-finite input reached the model.
    NonFinite,
    /// An inner solver of the model failed (e.g. a film solve that did not converge).
    Solver,
    /// Anything else.
    Other,
}

/// A first-order system `y' = f(t, y)` of fixed dimension.
///
/// `rhs` writes into a caller-provided buffer and must not allocate (house style §8).
pub trait OdeSystem {
    /// Number of state components.
    fn dim(&self) -> usize;
    /// Evaluate `f(t, y)` into `dydt` (both of length [`OdeSystem::dim`]).
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), EvalError>;
}

/// A system that also provides its Jacobian `J = ∂f/∂y`, row-major (`jac[i * dim + j] = ∂f_i/∂y_j`).
pub trait Jacobian: OdeSystem {
    /// Evaluate `∂f/∂y` at `(t, y)` into `jac` (length `dim²`, row-major).
    fn jacobian(&mut self, t: f64, y: &[f64], jac: &mut [f64]) -> Result<(), EvalError>;

    /// Evaluate `f` and `∂f/∂y` together; systems that share work between them override this.
    fn rhs_and_jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), EvalError> {
        self.rhs(t, y, dydt)?;
        self.jacobian(t, y, jac)
    }
}

/// The integration state, owned by the caller: time and state vector.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Current time.
    pub t: f64,
    /// Current state vector.
    pub y: Vec<f64>,
}

impl State {
    /// A state at time `t` with components `y`.
    pub fn new(t: f64, y: Vec<f64>) -> Self {
        Self { t, y }
    }
}

/// Errors of the driver and steppers. Each variant carries the numbers needed to diagnose it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntegrateError {
    /// The system could not be evaluated.
    #[error("right-hand side failed: {0}")]
    Eval(#[from] EvalError),
    /// A state component became NaN or infinite.
    #[error("non-finite state component {index} (value {value}) at t = {t}")]
    NonFiniteState { t: f64, index: usize, value: f64 },
    /// The adaptive step size fell below the smallest representable useful step.
    #[error("step size underflow at t = {t}: h = {h:e} < h_min = {h_min:e}")]
    StepSizeUnderflow { t: f64, h: f64, h_min: f64 },
    /// More accepted steps than allowed.
    #[error("step limit reached at t = {t}: {steps} steps (max_steps = {max_steps})")]
    StepLimit { t: f64, steps: u64, max_steps: u64 },
    /// The state vector does not have the system's dimension.
    #[error("state has {found} components but the system has dimension {expected}")]
    DimensionMismatch { expected: usize, found: usize },
    /// Invalid integrator settings.
    #[error("invalid integrator setting {field} = {value}: {allowed}")]
    InvalidSetting { field: &'static str, value: f64, allowed: &'static str },
}

/// What a stepper reports about one accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Time at the start of the step.
    pub t_old: f64,
    /// Time at the end of the step (= the state's new time).
    pub t_new: f64,
    /// Number of rejected attempts before this step was accepted.
    pub rejected: u32,
    /// Right-hand-side evaluations spent on this step (including rejected attempts).
    pub rhs_evals: u32,
}

/// Continuous output over the last accepted step `[t_old, t_new]`.
pub trait DenseOutput {
    /// Interpolated state at `t ∈ [t_old, t_new]` of the last accepted step, written into `out`.
    fn interpolate(&self, t: f64, out: &mut [f64]);
}

/// A one-step method. It owns only coefficients and scratch buffers; the caller owns the state.
pub trait Stepper<S: OdeSystem + ?Sized>: DenseOutput {
    /// Short name for summaries ("rk4", "dopri5").
    fn name(&self) -> &'static str;
    /// Prepare to integrate from `state` (sizes buffers' contents, evaluates the first slope).
    /// Must be called whenever the state was changed outside the stepper.
    fn init(&mut self, sys: &mut S, state: &State) -> Result<u32, IntegrateError>;
    /// Advance `state` by one accepted step without passing `t_end`.
    fn step(&mut self, sys: &mut S, state: &mut State, t_end: f64) -> Result<StepInfo, IntegrateError>;
}

/// Receives every accepted step. Return `ControlFlow::Break(())` to stop the integration early
/// (a normal end, reported as [`StopReason::Observer`]).
pub trait Observer {
    /// Called after each accepted step with the new state and the step's dense output.
    fn on_step(&mut self, info: &StepInfo, state: &State, dense: &dyn DenseOutput) -> ControlFlow<()>;
}

/// The no-op observer.
impl Observer for () {
    fn on_step(&mut self, _: &StepInfo, _: &State, _: &dyn DenseOutput) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl<F> Observer for F
where
    F: FnMut(&StepInfo, &State, &dyn DenseOutput) -> ControlFlow<()>,
{
    fn on_step(&mut self, info: &StepInfo, state: &State, dense: &dyn DenseOutput) -> ControlFlow<()> {
        self(info, state, dense)
    }
}

/// Cubic Hermite interpolation between `(t0, y0, f0)` and `(t1, y1, f1)` (Hairer–Nørsett–Wanner I, §II.6,
/// Eq. (6.7)); third order accurate, used as RK4's dense output.
pub(crate) fn hermite(
    t0: f64,
    t1: f64,
    y0: &[f64],
    f0: &[f64],
    y1: &[f64],
    f1: &[f64],
    t: f64,
    out: &mut [f64],
) {
    let h = t1 - t0;
    if h == 0.0 {
        out.copy_from_slice(y1);
        return;
    }
    let s = (t - t0) / h;
    let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
    let h10 = s * (1.0 - s) * (1.0 - s);
    let h01 = s * s * (3.0 - 2.0 * s);
    let h11 = s * s * (s - 1.0);
    for i in 0..out.len() {
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
    }
}
