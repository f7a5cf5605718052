//! Classical fourth-order Runge–Kutta with a fixed step (Hairer–Nørsett–Wanner I, §II.1, Table 1.2).
//!
//! Step times are computed as `t_origin + k·h` (never accumulated), so with an integer number of steps per
//! period the stroboscopic samples land exactly on `t_origin + n·T`. The slope at the end of each step is
//! evaluated once and reused as the next step's first stage (four evaluations per step), and gives a
//! cubic Hermite dense output at no extra cost.

use super::{DenseOutput, IntegrateError, OdeSystem, State, StepInfo, Stepper, hermite};

/// Fixed-step classical RK4.
#[derive(Debug, Clone)]
pub struct Rk4 {
    h: f64,
    origin: f64,
    k: u64,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    // last accepted step, for dense output
    t_old: f64,
    t_new: f64,
    y_old: Vec<f64>,
    f_old: Vec<f64>,
    y_new: Vec<f64>,
}

impl Rk4 {
    /// A stepper of dimension `dim` with step `h > 0`.
    pub fn new(dim: usize, h: f64) -> Result<Self, IntegrateError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(IntegrateError::InvalidSetting { field: "h", value: h, allowed: "finite and > 0" });
        }
        let z = vec![0.0; dim];
        Ok(Self {
            h,
            origin: 0.0,
            k: 0,
            k1: z.clone(),
            k2: z.clone(),
            k3: z.clone(),
            k4: z.clone(),
            tmp: z.clone(),
            t_old: 0.0,
            t_new: 0.0,
            y_old: z.clone(),
            f_old: z.clone(),
            y_new: z,
        })
    }

    /// A stepper with `steps` steps per `period`.
    pub fn with_steps_per_period(dim: usize, period: f64, steps: u32) -> Result<Self, IntegrateError> {
        if steps == 0 {
            return Err(IntegrateError::InvalidSetting {
                field: "steps_per_period",
                value: 0.0,
                allowed: "an integer ≥ 1",
            });
        }
        Self::new(dim, period / f64::from(steps))
    }

    /// The step size.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Number of fixed steps needed to cover `duration` (rounded to the nearest integer).
    pub fn steps_for(&self, duration: f64) -> u64 {
        (duration / self.h).round().max(0.0) as u64
    }
}

impl DenseOutput for Rk4 {
    fn interpolate(&self, t: f64, out: &mut [f64]) {
        // f at the end of the step is the next step's first stage, already in k1.
        hermite(self.t_old, self.t_new, &self.y_old, &self.f_old, &self.y_new, &self.k1, t, out);
    }
}

impl<S: OdeSystem + ?Sized> Stepper<S> for Rk4 {
    fn name(&self) -> &'static str {
        "rk4"
    }

    fn init(&mut self, sys: &mut S, state: &State) -> Result<u32, IntegrateError> {
        // Continuing from the stepper's own last step: keep the time grid and the cached end slope.
        if self.k > 0 && state.t == self.t_new && state.y == self.y_new {
            return Ok(0);
        }
        self.origin = state.t;
        self.k = 0;
        self.t_old = state.t;
        self.t_new = state.t;
        self.y_new.copy_from_slice(&state.y);
        sys.rhs(state.t, &state.y, &mut self.k1)?;
        Ok(1)
    }

    fn step(&mut self, sys: &mut S, state: &mut State, t_end: f64) -> Result<StepInfo, IntegrateError> {
        let t = state.t;
        let mut t_next = self.origin + (self.k + 1) as f64 * self.h;
        // Snap onto t_end when it coincides with the grid up to rounding; shorten the last step otherwise.
        if t_next > t_end || (t_end - t_next).abs() <= 1e-9 * self.h {
            t_next = t_end;
        }
        let h = t_next - t;
        let y = &mut state.y;
        self.y_old.copy_from_slice(y);
        self.f_old.copy_from_slice(&self.k1);
        for i in 0..y.len() {
            self.tmp[i] = y[i] + 0.5 * h * self.k1[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k2)?;
        for i in 0..y.len() {
            self.tmp[i] = y[i] + 0.5 * h * self.k2[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k3)?;
        for i in 0..y.len() {
            self.tmp[i] = y[i] + h * self.k3[i];
        }
        // t_next, not t + h: the same time as the next first stage, so a model's time cache hits
        sys.rhs(t_next, &self.tmp, &mut self.k4)?;
        for i in 0..y.len() {
            y[i] += h / 6.0 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        self.k += 1;
        state.t = t_next;
        self.y_new.copy_from_slice(y);
        self.t_old = t;
        self.t_new = t_next;
        sys.rhs(t_next, y, &mut self.k1)?;
        Ok(StepInfo { t_old: t, t_new: t_next, rejected: 0, rhs_evals: 4 })
    }
}
