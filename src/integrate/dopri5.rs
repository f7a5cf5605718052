//! Dormand–Prince 5(4) with PI step-size control and fourth-order dense output.
//!
//! Tableau: Dormand & Prince, J. Comput. Appl. Math. 6 (1980) 19–26. Error estimate, PI controller
//! (β = 0.04, safety 0.9, step ratio limits 0.2…10), initial step selection and the dense-output
//! coefficients follow Hairer–Nørsett–Wanner I, §II.4–II.6 and their code `dopri5.f`.

use super::{DenseOutput, IntegrateError, OdeSystem, State, StepInfo, Stepper};

/// Nodes c_i.
pub const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
/// Coupling coefficients a_ij (row i, lower triangle).
pub const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// Fifth-order weights b_i (= last row of A: first same as last).
pub const B: [f64; 7] =
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0];
/// Error weights e_i = b_i − b̂_i (dopri5.f `e1…e7`).
pub const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];
/// Dense-output coefficients d_i (dopri5.f `d1…d7`).
pub const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Error tolerances, applied per component as `abstol + reltol·max(|y_old|, |y_new|)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Absolute tolerance (seed §3.1: 1e-8).
    pub abstol: f64,
    /// Relative tolerance (seed §3.1: 1e-8).
    pub reltol: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self { abstol: 1e-8, reltol: 1e-8 }
    }
}

/// Adaptive Dormand–Prince 5(4).
#[derive(Debug, Clone)]
pub struct Dopri5 {
    tol: Tolerances,
    /// Components entering the error norm (the first `n_err`; all by default).
    n_err: usize,
    h_max: f64,
    h_init: Option<f64>,
    h: f64,
    err_old: f64,
    k: [Vec<f64>; 7],
    ytmp: Vec<f64>,
    ynew: Vec<f64>,
    // dense output of the last accepted step
    t_old: f64,
    t_new: f64,
    h_last: f64,
    rc: [Vec<f64>; 5],
}

const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;

impl Dopri5 {
    /// A stepper of dimension `dim` with the given tolerances.
    pub fn new(dim: usize, tol: Tolerances) -> Result<Self, IntegrateError> {
        for (field, value) in [("abstol", tol.abstol), ("reltol", tol.reltol)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(IntegrateError::InvalidSetting { field, value, allowed: "finite and ≥ 0" });
            }
        }
        if tol.abstol == 0.0 && tol.reltol == 0.0 {
            return Err(IntegrateError::InvalidSetting {
                field: "abstol",
                value: 0.0,
                allowed: "abstol and reltol not both 0",
            });
        }
        let z = || vec![0.0; dim];
        Ok(Self {
            tol,
            n_err: dim,
            h_max: f64::INFINITY,
            h_init: None,
            h: 0.0,
            err_old: 1e-4,
            k: [z(), z(), z(), z(), z(), z(), z()],
            ytmp: z(),
            ynew: z(),
            t_old: 0.0,
            t_new: f64::NAN,
            h_last: 0.0,
            rc: [z(), z(), z(), z(), z()],
        })
    }

    /// Limit the step size (e.g. to a fraction of the forcing period).
    pub fn with_max_step(mut self, h_max: f64) -> Self {
        self.h_max = h_max;
        self
    }

    /// Use `h` as the first step instead of the automatic choice.
    pub fn with_initial_step(mut self, h: f64) -> Self {
        self.h_init = Some(h);
        self
    }

    /// Start the next integration with step `h` (e.g. the step the controller proposed at the end of a
    /// previous call, when the caller has modified the state in between).
    pub fn set_initial_step(&mut self, h: f64) {
        self.h_init = Some(h);
    }

    /// Measure the error on the first `n` components only (e.g. the base state of a tangent system).
    pub fn with_error_components(mut self, n: usize) -> Self {
        self.n_err = n.min(self.ynew.len()).max(1);
        self
    }

    /// The step size the controller proposes next.
    pub fn next_step(&self) -> f64 {
        self.h
    }

    fn scale(&self, y0: f64, y1: f64) -> f64 {
        self.tol.abstol + self.tol.reltol * y0.abs().max(y1.abs())
    }

    /// Initial step selection, Hairer–Nørsett–Wanner I, §II.4, p. 169 (dopri5.f `hinit`).
    fn initial_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        state: &State,
    ) -> Result<f64, IntegrateError> {
        let n = self.n_err as f64;
        let (mut d0, mut d1) = (0.0, 0.0);
        for i in 0..self.n_err {
            let sk = self.scale(state.y[i], state.y[i]);
            d0 += (state.y[i] / sk).powi(2);
            d1 += (self.k[0][i] / sk).powi(2);
        }
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let mut h0 = if d0 < 1e-10 || d1 < 1e-10 { 1e-6 } else { 0.01 * d0 / d1 };
        h0 = h0.min(self.h_max);
        for i in 0..state.y.len() {
            self.ytmp[i] = state.y[i] + h0 * self.k[0][i];
        }
        sys.rhs(state.t + h0, &self.ytmp, &mut self.k[1])?;
        let mut d2 = 0.0;
        for i in 0..self.n_err {
            let sk = self.scale(state.y[i], state.y[i]);
            d2 += ((self.k[1][i] - self.k[0][i]) / sk).powi(2);
        }
        let d2 = (d2 / n).sqrt() / h0;
        let h1 = if d1.max(d2) <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d1.max(d2)).powf(0.2) };
        Ok((100.0 * h0).min(h1).min(self.h_max))
    }
}

impl DenseOutput for Dopri5 {
    /// Hairer–Nørsett–Wanner I, §II.6, dopri5.f `contd5`.
    fn interpolate(&self, t: f64, out: &mut [f64]) {
        let s = if self.h_last == 0.0 { 1.0 } else { (t - self.t_old) / self.h_last };
        let s1 = 1.0 - s;
        let [r1, r2, r3, r4, r5] = &self.rc;
        for i in 0..out.len() {
            out[i] = r1[i] + s * (r2[i] + s1 * (r3[i] + s * (r4[i] + s1 * r5[i])));
        }
    }
}

impl<S: OdeSystem + ?Sized> Stepper<S> for Dopri5 {
    fn name(&self) -> &'static str {
        "dopri5"
    }

    fn init(&mut self, sys: &mut S, state: &State) -> Result<u32, IntegrateError> {
        // Continuing from the stepper's own last step: keep the FSAL slope and the controller's step size.
        if self.h_last > 0.0 && state.t == self.t_new && state.y == self.ynew && self.h > 0.0 {
            return Ok(0);
        }
        sys.rhs(state.t, &state.y, &mut self.k[0])?;
        self.err_old = 1e-4;
        self.t_old = state.t;
        self.h_last = 0.0;
        self.rc[0].copy_from_slice(&state.y);
        for r in &mut self.rc[1..] {
            r.fill(0.0);
        }
        match self.h_init {
            Some(h) => {
                self.h = h.min(self.h_max);
                Ok(1)
            }
            None => {
                self.h = self.initial_step(sys, state)?;
                Ok(2)
            }
        }
    }

    fn step(&mut self, sys: &mut S, state: &mut State, t_end: f64) -> Result<StepInfo, IntegrateError> {
        let n = state.y.len();
        let t = state.t;
        let mut rejected = 0u32;
        let mut evals = 0u32;
        loop {
            let h_min = 16.0 * f64::EPSILON * t.abs().max(1e-300);
            let mut h = self.h.min(self.h_max);
            let last = t + h >= t_end - h_min;
            if last {
                h = t_end - t;
            }
            if (h <= h_min || h.is_nan()) && !last {
                return Err(IntegrateError::StepSizeUnderflow { t, h, h_min });
            }
            // Stages 2..7 (stage 1 is FSAL from the previous step).
            for s in 1..7 {
                for i in 0..n {
                    let mut acc = 0.0;
                    for j in 0..s {
                        acc += A[s][j] * self.k[j][i];
                    }
                    self.ytmp[i] = state.y[i] + h * acc;
                }
                let (_, rest) = self.k.split_at_mut(s);
                if s == 6 {
                    self.ynew.copy_from_slice(&self.ytmp);
                }
                sys.rhs(t + C[s] * h, &self.ytmp, &mut rest[0])?;
            }
            evals += 6;
            // Error estimate (dopri5.f, norm over the first n_err components).
            let mut err = 0.0;
            for i in 0..self.n_err {
                let mut e = 0.0;
                for j in 0..7 {
                    e += E[j] * self.k[j][i];
                }
                let sk = self.scale(state.y[i], self.ynew[i]);
                err += (h * e / sk).powi(2);
            }
            let err = (err / self.n_err as f64).sqrt();
            if !err.is_finite() {
                rejected += 1;
                self.h = h * FAC_MIN;
                if self.h < h_min {
                    return Err(IntegrateError::StepSizeUnderflow { t, h: self.h, h_min });
                }
                continue;
            }
            // PI controller (Hairer–Nørsett–Wanner I, §II.4, Eq. (4.13); dopri5.f).
            let expo1 = 0.2 - BETA * 0.75;
            let fac11 = err.powf(expo1);
            let fac = (fac11 / self.err_old.powf(BETA)) / SAFE;
            let fac = fac.clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
            if err <= 1.0 {
                self.err_old = err.max(1e-4);
                // Dense output coefficients (dopri5.f).
                for i in 0..n {
                    let y0 = state.y[i];
                    let y1 = self.ynew[i];
                    let ydiff = y1 - y0;
                    let bspl = h * self.k[0][i] - ydiff;
                    self.rc[0][i] = y0;
                    self.rc[1][i] = ydiff;
                    self.rc[2][i] = bspl;
                    self.rc[3][i] = ydiff - h * self.k[6][i] - bspl;
                    let mut d = 0.0;
                    for j in 0..7 {
                        d += D[j] * self.k[j][i];
                    }
                    self.rc[4][i] = h * d;
                }
                self.t_old = t;
                self.h_last = h;
                state.y.copy_from_slice(&self.ynew);
                state.t = if last { t_end } else { t + h };
                self.t_new = state.t;
                let (first, rest) = self.k.split_at_mut(1);
                first[0].copy_from_slice(&rest[5]);
                let mut h_new = h / fac;
                if rejected > 0 {
                    h_new = h_new.min(h);
                }
                if !last {
                    self.h = h_new.min(self.h_max);
                }
                return Ok(StepInfo { t_old: t, t_new: state.t, rejected, rhs_evals: evals });
            }
            rejected += 1;
            self.h = h / (fac11 / SAFE).min(1.0 / FAC_MIN);
            if self.h < h_min {
                return Err(IntegrateError::StepSizeUnderflow { t, h: self.h, h_min });
            }
        }
    }
}
