//! Reference time series with known largest Lyapunov exponents, shared by the tests and the benchmark
//! (built on `gearsfd::analysis::reference`).

use gearsfd::analysis::DiscreteMap;
use gearsfd::analysis::reference::{Henon, Logistic, Lorenz};
use gearsfd::integrate::OdeSystem;

/// λ1 of the Lorenz system (σ 10, ρ 28, β 8/3) per time unit: 0.9056 (Sprott, *Chaos and Time-Series
/// Analysis*, Oxford 2003, Table A.1).
pub const LORENZ_LAMBDA: f64 = 0.9056;
/// λ1 of the Hénon map (a 1.4, b 0.3) per iterate: 0.419 (Sprott 2003, Table A.1).
pub const HENON_LAMBDA: f64 = 0.419;
/// λ1 of the logistic map at r = 4 per iterate: ln 2 (Ulam & von Neumann 1947; Sprott 2003).
pub const LOGISTIC_LAMBDA: f64 = std::f64::consts::LN_2;

/// x of the Lorenz system sampled every `dt` after a transient of `transient` time units, from (1, 1, 1),
/// by classical RK4 with 10 steps per sample.
pub fn lorenz_x(samples: usize, dt: f64, transient: f64) -> Vec<f64> {
    let mut sys = Lorenz::default();
    let mut y = [1.0, 1.0, 1.0];
    let h = dt / 10.0;
    let mut step = |y: &mut [f64; 3]| {
        let (mut k1, mut k2, mut k3, mut k4) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        let mut tmp = [0.0; 3];
        // the Lorenz right-hand side never fails
        let _ = sys.rhs(0.0, y, &mut k1);
        for i in 0..3 {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        let _ = sys.rhs(0.0, &tmp, &mut k2);
        for i in 0..3 {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        let _ = sys.rhs(0.0, &tmp, &mut k3);
        for i in 0..3 {
            tmp[i] = y[i] + h * k3[i];
        }
        let _ = sys.rhs(0.0, &tmp, &mut k4);
        for i in 0..3 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    };
    let settle = (transient / h).round() as usize;
    for _ in 0..settle {
        step(&mut y);
    }
    let mut out = Vec::with_capacity(samples);
    for _ in 0..samples {
        out.push(y[0]);
        for _ in 0..10 {
            step(&mut y);
        }
    }
    out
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
