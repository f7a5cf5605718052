//! The tangent (variational) system and the flow map with its derivative.
//!
//! `y' = f(t, y)`, `Φ' = J(t, y) Φ`, `Φ(t0) = I` (seed Eqs. (29)–(31); Benettin et al. 1980), extended by one
//! component `z' = tr J(t, y)` so that `z(t) − z(t0) = ∫ tr J dt` is integrated by the same stepper with the
//! same quadrature weights as the frame. By Liouville's formula `det Φ(t) = exp ∫ tr J dt`, which is the
//! built-in accuracy check of both the Lyapunov sum and the product of Floquet multipliers.
//!
//! State layout (length `n + n·k + 1`): `y[0..n]` the base state, then the `k` tangent vectors as the
//! columns of the `n × k` matrix Φ stored column-major (`Φ_ij = y[n + j·n + i]`, the seed's layout of
//! Eq. (31)), and last the trace integral.

use nalgebra::DMatrix;

use super::{AnalysisError, AnyStepper, Integrator, add_stats, check_finite, positive};
use crate::integrate::{EvalError, Jacobian, Limits, OdeSystem, State, Stats};

/// The tangent system of `S` with `k` tangent vectors. Holds a preallocated Jacobian buffer, so
/// [`OdeSystem::rhs`] does not allocate.
#[derive(Debug)]
pub struct Tangent<'a, S: Jacobian + ?Sized> {
    sys: &'a mut S,
    n: usize,
    k: usize,
    jac: Vec<f64>,
    /// Non-zero pattern of the last Jacobian, row by row: (column, value) pairs.
    nz: Vec<(usize, f64)>,
    row_end: Vec<usize>,
}

impl<'a, S: Jacobian + ?Sized> Tangent<'a, S> {
    /// The tangent system of `sys` with `k` tangent vectors, `1 ≤ k ≤ n` (`k = n` for the full spectrum
    /// or the monodromy matrix).
    pub fn new(sys: &'a mut S, k: usize) -> Result<Self, AnalysisError> {
        let n = sys.dim();
        if k == 0 || k > n {
            return Err(AnalysisError::InvalidSetting {
                field: "tangent vectors k",
                value: k as f64,
                allowed: "1 ≤ k ≤ dim",
            });
        }
        Ok(Self { sys, n, k, jac: vec![0.0; n * n], nz: Vec::with_capacity(n * n), row_end: vec![0; n] })
    }

    /// Dimension `n` of the base system.
    pub fn base_dim(&self) -> usize {
        self.n
    }

    /// Number `k` of tangent vectors.
    pub fn vectors(&self) -> usize {
        self.k
    }

    /// Index of the trace-integral component.
    pub fn trace_index(&self) -> usize {
        self.n + self.n * self.k
    }

    /// The underlying system.
    pub fn system(&mut self) -> &mut S {
        self.sys
    }

    /// The extended state at `t` for base state `y0`, frame = the first `k` columns of the identity, and a
    /// zero trace integral.
    pub fn initial_state(&self, t: f64, y0: &[f64]) -> Result<State, AnalysisError> {
        if y0.len() != self.n {
            return Err(AnalysisError::DimensionMismatch {
                what: "initial state",
                expected: self.n,
                found: y0.len(),
            });
        }
        let mut y = vec![0.0; self.n + self.n * self.k + 1];
        y[..self.n].copy_from_slice(y0);
        for j in 0..self.k {
            y[self.n + j * self.n + j] = 1.0;
        }
        Ok(State::new(t, y))
    }

    /// As [`Tangent::initial_state`], but with a generic orthonormal frame when `k < n`: the first `k`
    /// identity columns may lie (almost) in an invariant subspace of a structured system — e.g. the lateral
    /// directions of one gear missing a decoupled, least-damped mode — and the frame then converges onto
    /// the wrong subspace for a long time. The frame is the orthonormalised (Householder QR) first `k`
    /// columns of a fixed pseudo-random matrix (SplitMix64, Steele, Lea & Flood 2014, seed 1), as the
    /// random initial deviation vectors of Benettin et al. (1980) and ChaosTools; deterministic, so
    /// results repeat. With `k = n` it is the identity.
    pub fn initial_state_generic(&self, t: f64, y0: &[f64]) -> Result<State, AnalysisError> {
        let mut s = self.initial_state(t, y0)?;
        if self.k == self.n {
            return Ok(s);
        }
        let (n, k) = (self.n, self.k);
        let mut state = 1u64;
        let mut next = || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let frame = &mut s.y[n..n + n * k];
        for v in frame.iter_mut() {
            *v = next();
        }
        let mut qr = super::qr::HouseholderQr::new(n, k)?;
        let (mut r, mut q, mut d) = (vec![0.0; k * k], vec![0.0; n * k], vec![0.0; k]);
        qr.orthonormalize(frame, &mut r, &mut q, &mut d)?;
        Ok(s)
    }
}

impl<S: Jacobian + ?Sized> OdeSystem for Tangent<'_, S> {
    fn dim(&self) -> usize {
        self.n + self.n * self.k + 1
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), EvalError> {
        let n = self.n;
        let (base, rest) = y.split_at(n);
        let (dbase, drest) = dydt.split_at_mut(n);
        self.sys.rhs_and_jacobian(t, base, dbase, &mut self.jac)?;
        // J·Φ over the non-zeros of J only: mechanical Jacobians are sparse (the gear model's has ≈ 40 % of
        // its entries non-zero, half its rows a single 1). The capacity is n², so this never allocates.
        self.nz.clear();
        for i in 0..n {
            for (c, &a) in self.jac[i * n..(i + 1) * n].iter().enumerate() {
                if a != 0.0 {
                    self.nz.push((c, a));
                }
            }
            self.row_end[i] = self.nz.len();
        }
        for j in 0..self.k {
            let col = &rest[j * n..(j + 1) * n];
            let out = &mut drest[j * n..(j + 1) * n];
            let mut start = 0;
            for i in 0..n {
                let end = self.row_end[i];
                out[i] = self.nz[start..end].iter().map(|&(c, a)| a * col[c]).sum();
                start = end;
            }
        }
        drest[n * self.k] = (0..n).map(|i| self.jac[i * n + i]).sum();
        Ok(())
    }
}

/// The flow over `periods` periods of length `period` from `(t0, y0)` with its derivative.
#[derive(Debug, Clone, PartialEq)]
pub struct Flow {
    /// Start time.
    pub t0: f64,
    /// Base state at `t0`.
    pub y0: Vec<f64>,
    /// Base state at `t0 + periods·period`.
    pub y_end: Vec<f64>,
    /// `Φ = ∂y_end/∂y0` (the monodromy matrix when `periods·period` is a period of the system).
    pub phi: DMatrix<f64>,
    /// `∫ tr J dt` over the interval (quadrature with the stepper's weights).
    pub trace_integral: f64,
    /// Base states at `t0 + j·period`, `j = 0 ..= periods` (stroboscopic points of the interval).
    pub strobe: Vec<Vec<f64>>,
    /// Size of the trajectory: Euclidean norm of the per-component range (max − min) over all accepted steps.
    pub extent: f64,
    /// Work done.
    pub stats: Stats,
}

/// Integrate the tangent system with `k = n` from `(t0, y0)` over `periods` periods of length `period`,
/// period by period (so every period boundary is hit exactly), and return `(y(T), Φ(T))` and the trace
/// integral. This is the seed's construction of the monodromy matrix (seed §3.2, Eqs. (35)–(36)), done for all
/// 16 columns at once instead of column by column.
pub fn tangent_flow<S: Jacobian + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    period: f64,
    periods: u32,
    integrator: &Integrator,
    limits: &Limits,
) -> Result<Flow, AnalysisError> {
    positive("period", period)?;
    if periods == 0 {
        return Err(AnalysisError::InvalidSetting { field: "periods", value: 0.0, allowed: "≥ 1" });
    }
    check_finite("initial state", y0)?;
    let n = sys.dim();
    let mut tangent = Tangent::new(sys, n)?;
    let mut state = tangent.initial_state(t0, y0)?;
    let mut stepper = AnyStepper::new(integrator, tangent.dim(), period, n)?;
    let mut lo = y0.to_vec();
    let mut hi = y0.to_vec();
    let mut strobe = Vec::with_capacity(periods as usize + 1);
    strobe.push(y0.to_vec());
    let mut stats = Stats::default();
    {
        let mut observer =
            |_: &crate::integrate::StepInfo, s: &State, _: &dyn crate::integrate::DenseOutput| {
                for i in 0..n {
                    lo[i] = lo[i].min(s.y[i]);
                    hi[i] = hi[i].max(s.y[i]);
                }
                std::ops::ControlFlow::Continue(())
            };
        for j in 1..=periods {
            let t_end = t0 + f64::from(j) * period;
            let out = stepper.advance(&mut tangent, &mut state, t_end, limits, &mut observer)?;
            add_stats(&mut stats, &out.stats);
            strobe.push(state.y[..n].to_vec());
        }
    }
    let extent = lo.iter().zip(&hi).map(|(a, b)| (b - a) * (b - a)).sum::<f64>().sqrt();
    let phi = DMatrix::from_column_slice(n, n, &state.y[n..n + n * n]);
    Ok(Flow {
        t0,
        y0: y0.to_vec(),
        y_end: state.y[..n].to_vec(),
        phi,
        trace_integral: state.y[n + n * n],
        strobe,
        extent,
        stats,
    })
}
