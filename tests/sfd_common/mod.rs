//! Shared helpers of the `sfd_*` integration tests: a deterministic RNG and random journal states.
#![allow(dead_code)]

/// SplitMix64 (Steele, Lea & Flood, OOPSLA 2014), the reference `splitmix64.c` constants.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
}

/// Random fixed-frame state `(x, y, ẋ, ẏ)` with `ε ≤ eps_hi`, any attitude and velocity direction,
/// speed in [0.01, 1] m/s.
pub fn random_state(rng: &mut SplitMix64, c: f64, eps_hi: f64) -> (f64, f64, f64, f64) {
    let eps = eps_hi * rng.uniform();
    let phi = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
    let dir = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
    let v = rng.range(0.01, 1.0);
    (eps * c * phi.cos(), eps * c * phi.sin(), v * dir.cos(), v * dir.sin())
}

pub fn rel_err(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1]) / b[0].hypot(b[1])
}
