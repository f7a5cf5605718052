//! Reference systems with known stability answers (README, "Verification"), shared by the tests and the benchmarks.
//!
//! | system | known answer | source |
//! |---|---|---|
//! | [`Lorenz`] σ=10, ρ=28, β=8/3 | λ = 0.9056, 0, −14.5723; Σλ = −(σ+1+β) | Sprott, *Chaos and Time-Series Analysis* (2003) |
//! | [`Henon`] a=1.4, b=0.3 | λ = 0.41922, −1.62319; Σλ = ln b | Sprott (2003) |
//! | [`Logistic`] r=4 | λ = ln 2 | Sprott (2003) |
//! | [`Linear`] `x' = Ax` | λ = Re eig A, μ = exp(λT) | — |
//! | [`Mathieu`] `x'' + 2ζx' + (δ + ε cos t)x = 0` | det M = exp(−4πζ) over T = 2π | Liouville |
//! | [`StuartLandau`] `r' = r(μ − r²)`, `θ' = ω` | μ = {1, exp(−4πμ/ω)}, λ = {0, −2μ} | — |
//! | [`Duffing`] `x'' + 2ζx' + x + βx³ = F cos Ωt` | Σλ = −2ζ | Liouville |

use nalgebra::DMatrix;

use super::AnalysisError;
use super::lyapunov::DiscreteMap;
use crate::integrate::{EvalError, Jacobian, Limits, OdeSystem, Rk4, State, integrate};

/// The Lorenz system `x' = σ(y − x)`, `y' = x(ρ − z) − y`, `z' = xy − βz` (Lorenz, J. Atmos. Sci. 20 (1963) 130).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lorenz {
    /// σ.
    pub sigma: f64,
    /// ρ.
    pub rho: f64,
    /// β.
    pub beta: f64,
}

impl Default for Lorenz {
    /// The classical chaotic parameters σ = 10, ρ = 28, β = 8/3.
    fn default() -> Self {
        Self { sigma: 10.0, rho: 28.0, beta: 8.0 / 3.0 }
    }
}

impl OdeSystem for Lorenz {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        d[0] = self.sigma * (y[1] - y[0]);
        d[1] = y[0] * (self.rho - y[2]) - y[1];
        d[2] = y[0] * y[1] - self.beta * y[2];
        Ok(())
    }
}

impl Jacobian for Lorenz {
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        j.copy_from_slice(&[
            -self.sigma,
            self.sigma,
            0.0,
            self.rho - y[2],
            -1.0,
            -y[0],
            y[1],
            y[0],
            -self.beta,
        ]);
        Ok(())
    }
}

/// The Hénon map `x ← 1 − a x² + y`, `y ← b x` (Hénon, Commun. Math. Phys. 50 (1976) 69).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Henon {
    /// a.
    pub a: f64,
    /// b.
    pub b: f64,
}

impl Default for Henon {
    /// a = 1.4, b = 0.3.
    fn default() -> Self {
        Self { a: 1.4, b: 0.3 }
    }
}

impl DiscreteMap for Henon {
    fn dim(&self) -> usize {
        2
    }
    fn apply(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        out[0] = 1.0 - self.a * x[0] * x[0] + x[1];
        out[1] = self.b * x[0];
        Ok(())
    }
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        j.copy_from_slice(&[-2.0 * self.a * x[0], 1.0, self.b, 0.0]);
        Ok(())
    }
}

/// The logistic map `x ← r x (1 − x)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Logistic {
    /// r.
    pub r: f64,
}

impl DiscreteMap for Logistic {
    fn dim(&self) -> usize {
        1
    }
    fn apply(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        out[0] = self.r * x[0] * (1.0 - x[0]);
        Ok(())
    }
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        j[0] = self.r * (1.0 - 2.0 * x[0]);
        Ok(())
    }
}

/// A linear system `x' = Ax` (row-major `A`).
#[derive(Debug, Clone, PartialEq)]
pub struct Linear {
    n: usize,
    a: Vec<f64>,
}

impl Linear {
    /// `x' = Ax` with `A` given row-major (`n × n`).
    pub fn new(n: usize, a: Vec<f64>) -> Result<Self, AnalysisError> {
        if a.len() != n * n {
            return Err(AnalysisError::DimensionMismatch {
                what: "matrix A",
                expected: n * n,
                found: a.len(),
            });
        }
        Ok(Self { n, a })
    }

    /// `A = V B V⁻¹` with a pseudo-random well-conditioned `V = I + 0.3·R` (entries of `R` uniform in
    /// (−0.5, 0.5), from a 64-bit LCG with `seed`). `A` has the eigenvalues of the (block-diagonal) `B`.
    pub fn similar_to(b: &DMatrix<f64>, seed: u64) -> Result<Self, AnalysisError> {
        let n = b.nrows();
        let mut s = seed;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let v = DMatrix::<f64>::identity(n, n) + DMatrix::from_fn(n, n, |_, _| 0.3 * rnd());
        let vi = v.clone().try_inverse().ok_or(AnalysisError::InvalidSetting {
            field: "seed",
            value: seed as f64,
            allowed: "a seed giving an invertible V",
        })?;
        let a = &v * b * vi;
        Self::new(n, (0..n * n).map(|k| a[(k / n, k % n)]).collect())
    }

    /// `A = V diag(eigenvalues) V⁻¹` (see [`Linear::similar_to`]).
    pub fn with_real_eigenvalues(eigenvalues: &[f64], seed: u64) -> Result<Self, AnalysisError> {
        Self::similar_to(&DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(eigenvalues)), seed)
    }

    /// The matrix `A`, row-major.
    pub fn matrix(&self) -> &[f64] {
        &self.a
    }
}

impl OdeSystem for Linear {
    fn dim(&self) -> usize {
        self.n
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        for i in 0..self.n {
            d[i] = self.a[i * self.n..(i + 1) * self.n].iter().zip(y).map(|(a, b)| a * b).sum();
        }
        Ok(())
    }
}

impl Jacobian for Linear {
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        j.copy_from_slice(&self.a);
        Ok(())
    }
}

/// The damped Mathieu equation `x'' + 2ζx' + (δ + ε cos t)x = 0`, state `(x, x')`, period 2π.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mathieu {
    /// δ.
    pub delta: f64,
    /// ε.
    pub epsilon: f64,
    /// ζ.
    pub zeta: f64,
}

impl OdeSystem for Mathieu {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        d[0] = y[1];
        d[1] = -2.0 * self.zeta * y[1] - (self.delta + self.epsilon * t.cos()) * y[0];
        Ok(())
    }
}

impl Jacobian for Mathieu {
    fn jacobian(&mut self, t: f64, _y: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        j.copy_from_slice(&[0.0, 1.0, -(self.delta + self.epsilon * t.cos()), -2.0 * self.zeta]);
        Ok(())
    }
}

/// The Mathieu–Duffing oscillator `x'' + 2ζx' + (δ + ε cos t)x + c x³ = 0`, state `(x, x')`, period 2π:
/// the damped Mathieu equation ([`Mathieu`], `c = 0`) with a cubic stiffness, whose trivial orbit loses
/// stability at the boundaries of the instability tongues (period doubling at the first, branch points at
/// the second) and whose doubled orbit the cubic term bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MathieuDuffing {
    /// δ.
    pub delta: f64,
    /// ε.
    pub epsilon: f64,
    /// ζ.
    pub zeta: f64,
    /// c (0: the linear Mathieu equation).
    pub cubic: f64,
}

impl OdeSystem for MathieuDuffing {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        d[0] = y[1];
        d[1] = -2.0 * self.zeta * y[1]
            - (self.delta + self.epsilon * t.cos()) * y[0]
            - self.cubic * y[0].powi(3);
        Ok(())
    }
}

impl Jacobian for MathieuDuffing {
    fn jacobian(&mut self, t: f64, y: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        j.copy_from_slice(&[
            0.0,
            1.0,
            -(self.delta + self.epsilon * t.cos()) - 3.0 * self.cubic * y[0] * y[0],
            -2.0 * self.zeta,
        ]);
        Ok(())
    }
}

/// The Stuart–Landau oscillator in Cartesian form, `z' = (μ + iω) z − |z|² z` (`r' = r(μ − r²)`, `θ' = ω`),
/// optionally forced: `x' += F cos(Ω t)`. Unforced, the limit cycle `r = √μ` has period `2π/ω`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StuartLandau {
    /// μ (> 0 for a limit cycle).
    pub mu: f64,
    /// ω.
    pub omega: f64,
    /// Forcing amplitude F (0: autonomous).
    pub force: f64,
    /// Forcing frequency Ω.
    pub force_omega: f64,
}

impl StuartLandau {
    /// The autonomous oscillator.
    pub fn new(mu: f64, omega: f64) -> Self {
        Self { mu, omega, force: 0.0, force_omega: 0.0 }
    }
}

impl OdeSystem for StuartLandau {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        let r2 = y[0] * y[0] + y[1] * y[1];
        d[0] = self.mu * y[0] - self.omega * y[1] - y[0] * r2 + self.force * (self.force_omega * t).cos();
        d[1] = self.omega * y[0] + self.mu * y[1] - y[1] * r2;
        Ok(())
    }
}

impl Jacobian for StuartLandau {
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        let (x, v) = (y[0], y[1]);
        j.copy_from_slice(&[
            self.mu - 3.0 * x * x - v * v,
            -self.omega - 2.0 * x * v,
            self.omega - 2.0 * x * v,
            self.mu - x * x - 3.0 * v * v,
        ]);
        Ok(())
    }
}

/// The forced Duffing oscillator `x'' + 2ζx' + x + βx³ = F cos Ωt`, state `(x, x')`, period `2π/Ω`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Duffing {
    /// ζ.
    pub zeta: f64,
    /// β.
    pub beta: f64,
    /// F.
    pub force: f64,
    /// Ω.
    pub omega: f64,
}

impl Duffing {
    /// The forcing period `2π/Ω`.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }
}

impl OdeSystem for Duffing {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        d[0] = y[1];
        d[1] =
            -2.0 * self.zeta * y[1] - y[0] - self.beta * y[0].powi(3) + self.force * (self.omega * t).cos();
        Ok(())
    }
}

impl Jacobian for Duffing {
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        j.copy_from_slice(&[0.0, 1.0, -1.0 - 3.0 * self.beta * y[0] * y[0], -2.0 * self.zeta]);
        Ok(())
    }
}

// ---- Sampled series with known largest exponents (the data-driven λ1 of `gearsfd-analyze` is tested and
// benchmarked on them).

/// λ1 of the Lorenz system (σ 10, ρ 28, β 8/3) per time unit: 0.9056 (Sprott, *Chaos and Time-Series
/// Analysis*, Oxford 2003, Table A.1).
pub const LORENZ_LAMBDA: f64 = 0.9056;
/// λ1 of the Hénon map (a 1.4, b 0.3) per iterate: 0.419 (Sprott 2003, Table A.1).
pub const HENON_LAMBDA: f64 = 0.419;
/// λ1 of the logistic map at r = 4 per iterate: ln 2 (Ulam & von Neumann 1947; Sprott 2003).
pub const LOGISTIC_LAMBDA: f64 = std::f64::consts::LN_2;

/// x of the Lorenz system sampled every `dt` after a transient of `transient` time units, from (1, 1, 1),
/// by the library's classical RK4 ([`Rk4`]) with 10 steps per sample. `None` only if the integration
/// fails (it does not for the default parameters).
pub fn lorenz_x(samples: usize, dt: f64, transient: f64) -> Option<Vec<f64>> {
    let mut sys = Lorenz::default();
    let mut rk = Rk4::new(3, dt / 10.0).ok()?;
    let mut state = State::new(0.0, vec![1.0, 1.0, 1.0]);
    let limits = Limits::default();
    integrate(&mut sys, &mut rk, &mut state, transient, &limits, &mut ()).ok()?;
    let mut out = Vec::with_capacity(samples);
    for i in 0..samples {
        out.push(state.y[0]);
        integrate(&mut sys, &mut rk, &mut state, transient + (i + 1) as f64 * dt, &limits, &mut ()).ok()?;
    }
    Some(out)
}

fn iterate(map: &mut dyn DiscreteMap, x0: &[f64], transient: usize, samples: usize) -> Vec<f64> {
    let mut x = x0.to_vec();
    let mut next = x.clone();
    let mut out = Vec::with_capacity(samples);
    for i in 0..transient + samples {
        if i >= transient {
            out.push(x[0]);
        }
        // the reference maps never fail
        let _ = map.apply(&x, &mut next);
        std::mem::swap(&mut x, &mut next);
    }
    out
}

/// x of the Hénon map (a 1.4, b 0.3) from (0.1, 0.1) after 1000 iterates.
pub fn henon_x(samples: usize) -> Vec<f64> {
    iterate(&mut Henon::default(), &[0.1, 0.1], 1000, samples)
}

/// The logistic map at r = 4 from x0 = 0.2024 after 1000 iterates.
pub fn logistic(samples: usize) -> Vec<f64> {
    iterate(&mut Logistic { r: 4.0 }, &[0.2024], 1000, samples)
}

/// SplitMix64 (Steele, Lea & Flood, OOPSLA 2014).
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal (Box & Muller, Ann. Math. Stat. 29 (1958) 610).
    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A periodic signal with two harmonics, exactly `samples_per_period` samples per period (as the producer
/// records), plus Gaussian noise of standard deviation `noise` (relative to a unit amplitude).
pub fn noisy_periodic(samples: usize, samples_per_period: usize, noise: f64, seed: u64) -> Vec<f64> {
    let mut rng = SplitMix64(seed);
    (0..samples)
        .map(|i| {
            let ph = std::f64::consts::TAU * (i % samples_per_period) as f64 / samples_per_period as f64;
            ph.sin() + 0.4 * (2.0 * ph + 1.0).sin() + noise * rng.normal()
        })
        .collect()
}
