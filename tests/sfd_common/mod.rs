//! Shared helpers of the `sfd_*` integration tests: a deterministic RNG and random journal states.
#![allow(dead_code)]

#[path = "../common/mod.rs"]
mod common;
pub use common::SplitMix64;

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
