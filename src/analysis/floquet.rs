//! Floquet multipliers: monodromy matrix, eigenvalues, classification (seed §3.2).
//!
//! The monodromy matrix `M = Φ(nT)` solves `Φ' = J Φ`, `Φ(t0) = I` along the orbit (seed Eqs. (35)–(36)).
//! Its eigenvalues (the multipliers) come from nalgebra's real Schur form (Francis double-shift QR;
//! Golub–Van Loan §7.5). Classification, seed §3.2 (after Nayfeh & Balachandran, *Applied Nonlinear
//! Dynamics*, 1995, §7.1): all `|μ| < 1` stable; a real `μ < −1` period-doubling; a real `μ > 1` saddle-node
//! (fold); a complex pair outside the unit circle Neimark–Sacker (the seed's "generalized Hopf").
//! Precision check (Liouville): `∏ μ_i = det M = exp ∫ tr J dt`.

use nalgebra::{Complex, DMatrix, linalg::Schur};

use super::AnalysisError;
use super::Integrator;
use super::tangent::{Flow, tangent_flow};
use crate::integrate::{Jacobian, Limits};

/// A monodromy matrix with the orbit it was computed on (see [`Flow`]; `phi` is `M`).
pub type Monodromy = Flow;

/// The monodromy matrix over `periods` periods of length `period` from `(t0, y0)`, e.g. from the steady state
/// after a transient (the seed's method, seed §3.2 step 1), or from a shooting-converged point.
pub fn monodromy<S: Jacobian + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    period: f64,
    periods: u32,
    integrator: &Integrator,
    limits: &Limits,
) -> Result<Monodromy, AnalysisError> {
    tangent_flow(sys, t0, y0, period, periods, integrator, limits)
}

/// Stability of a periodic orbit from its multipliers (seed §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stability {
    /// All (non-trivial) `|μ| < 1`: asymptotically stable.
    Stable,
    /// The largest (non-trivial) `|μ|` equals 1 within the tolerance: a bifurcation point or a
    /// non-hyperbolic orbit.
    Marginal,
    /// The critical multiplier is real and `> 1`: saddle-node (fold) bifurcation / unstable orbit.
    SaddleNode,
    /// The critical multiplier is real and `< −1`: period-doubling bifurcation.
    PeriodDoubling,
    /// The critical multipliers are a complex pair with `|μ| > 1`: Neimark–Sacker bifurcation
    /// (the seed's "generalized Hopf" bifurcation).
    NeimarkSacker,
}

impl Stability {
    /// Human-readable name with the seed's wording.
    pub fn label(&self) -> &'static str {
        match self {
            Self::Stable => "stable",
            Self::Marginal => "marginal (|μ| = 1)",
            Self::SaddleNode => "saddle-node (fold)",
            Self::PeriodDoubling => "period-doubling",
            Self::NeimarkSacker => "Neimark–Sacker (generalized Hopf)",
        }
    }
}

/// Options of the multiplier classification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultiplierOptions {
    /// Autonomous system: exclude the trivial multiplier (the one closest to `1 + 0i`) from the classification.
    pub autonomous: bool,
    /// `|μ|` within `1 ± unit_tol` counts as on the unit circle (default 1e-6).
    pub unit_tol: f64,
    /// `|Im μ| ≤ real_tol·|μ|` counts as real (default 1e-8).
    pub real_tol: f64,
}

impl Default for MultiplierOptions {
    fn default() -> Self {
        Self { autonomous: false, unit_tol: 1e-6, real_tol: 1e-8 }
    }
}

/// Floquet multipliers of one monodromy matrix, classified.
#[derive(Debug, Clone, PartialEq)]
pub struct Multipliers {
    /// All eigenvalues of `M`, sorted by modulus, descending.
    pub values: Vec<Complex<f64>>,
    /// The trivial multiplier excluded from the classification (autonomous systems only).
    pub trivial: Option<Complex<f64>>,
    /// The critical multiplier: the non-trivial one of largest modulus.
    pub critical: Complex<f64>,
    /// Classification (seed §3.2).
    pub stability: Stability,
    /// Liouville precision `|∏μ − exp ∫tr J| / exp ∫tr J` (needs the trace integral; NaN if not given).
    pub liouville_error: f64,
}

impl Multipliers {
    /// Multipliers of `m`, classified; `trace_integral = ∫ tr J dt` over the same interval (or NaN).
    pub fn of_matrix(
        m: &DMatrix<f64>,
        trace_integral: f64,
        opts: &MultiplierOptions,
    ) -> Result<Self, AnalysisError> {
        let dim = m.nrows();
        if m.ncols() != dim || dim == 0 {
            return Err(AnalysisError::DimensionMismatch {
                what: "monodromy columns",
                expected: dim,
                found: m.ncols(),
            });
        }
        super::check_finite("monodromy matrix", m.as_slice())?;
        let schur =
            Schur::try_new(m.clone(), f64::EPSILON, 100_000).ok_or(AnalysisError::Eigenvalues { dim })?;
        let mut values: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
        values.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
        let (stability, critical, trivial) = classify_multipliers(&values, opts);
        let liouville_error = liouville_error(&values, trace_integral, opts.real_tol);
        Ok(Self { values, trivial, critical, stability, liouville_error })
    }

    /// Multipliers of a monodromy matrix computed by [`monodromy`] (uses its trace integral).
    pub fn of(m: &Monodromy, opts: &MultiplierOptions) -> Result<Self, AnalysisError> {
        Self::of_matrix(&m.phi, m.trace_integral, opts)
    }

    /// The largest modulus among the non-trivial multipliers.
    pub fn max_modulus(&self) -> f64 {
        self.critical.norm()
    }

    /// `ln|μ_i| / duration`: the Lyapunov exponents of a periodic orbit whose monodromy spans `duration`
    /// (sorted descending like `values`).
    pub fn exponents(&self, duration: f64) -> Vec<f64> {
        self.values.iter().map(|m| m.norm().ln() / duration).collect()
    }
}

/// Classify sorted (or unsorted) multipliers (seed §3.2). Returns the stability, the critical multiplier and the
/// excluded trivial multiplier (autonomous systems).
pub fn classify_multipliers(
    values: &[Complex<f64>],
    opts: &MultiplierOptions,
) -> (Stability, Complex<f64>, Option<Complex<f64>>) {
    let one = Complex::new(1.0, 0.0);
    let trivial_index = if opts.autonomous {
        (0..values.len()).min_by(|&i, &j| (values[i] - one).norm().total_cmp(&(values[j] - one).norm()))
    } else {
        None
    };
    let critical = values
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != trivial_index)
        .map(|(_, v)| *v)
        .max_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)))
        .unwrap_or(Complex::new(0.0, 0.0));
    let r = critical.norm();
    let stability = if r < 1.0 - opts.unit_tol {
        Stability::Stable
    } else if r <= 1.0 + opts.unit_tol {
        Stability::Marginal
    } else if critical.im.abs() <= opts.real_tol * r {
        if critical.re > 0.0 { Stability::SaddleNode } else { Stability::PeriodDoubling }
    } else {
        Stability::NeimarkSacker
    };
    (stability, critical, trivial_index.map(|i| values[i]))
}

/// `|∏μ − exp(z)| / exp(z)` computed in logarithms (no overflow for 16 multipliers spanning many decades).
fn liouville_error(values: &[Complex<f64>], trace_integral: f64, real_tol: f64) -> f64 {
    if !trace_integral.is_finite() {
        return f64::NAN;
    }
    let mut log_abs = 0.0;
    let mut negative = false;
    for v in values {
        let r = v.norm();
        if r == 0.0 {
            return 1.0;
        }
        log_abs += r.ln();
        if v.im.abs() <= real_tol * r && v.re < 0.0 {
            negative = !negative;
        }
    }
    let ratio = (log_abs - trace_integral).exp();
    if negative { ratio + 1.0 } else { (ratio - 1.0).abs() }
}
