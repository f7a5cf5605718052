//! Lyapunov spectra against published and analytic values (README, "Verification").

// In tests a panic is the failure report.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use gearsfd::analysis::reference::{Henon, Linear, Logistic, Lorenz, StuartLandau};
use gearsfd::analysis::{Integrator, LyapunovSettings, MapLyapunovSettings, lyapunov_map, lyapunov_spectrum};
use nalgebra::DMatrix;

/// Lorenz σ=10, ρ=28, β=8/3: λ = 0.9056, 0, −14.5723 (Sprott, *Chaos and Time-Series Analysis*, 2003);
/// Σλ = −(σ + 1 + β) = −41/3 exactly (tr J is constant).
#[test]
fn lorenz_spectrum_matches_sprott() {
    let mut sys = Lorenz::default();
    let mut s = LyapunovSettings::new(1.0, 1000);
    s.transient = 20.0;
    s.settle_intervals = 20;
    s.integrator = Integrator::Rk4 { steps_per_period: 500 };
    let l = lyapunov_spectrum(&mut sys, 0.0, &[1.0, 1.0, 1.0], &s).unwrap();
    let exact_sum = -(10.0 + 1.0 + 8.0 / 3.0);
    println!(
        "Lorenz λ = {:?}, Σ = {:.9}, ⟨tr J⟩ = {:.9}, spread = {:?}",
        l.exponents, l.sum, l.mean_trace, l.spread
    );
    assert!((l.exponents[0] - 0.9056).abs() < 0.02 * 0.9056, "λ1 = {}", l.exponents[0]);
    assert!(l.exponents[1].abs() < 0.01, "λ2 = {}", l.exponents[1]);
    assert!((l.exponents[2] + 14.5723).abs() < 0.02 * 14.5723, "λ3 = {}", l.exponents[2]);
    assert!((l.sum - exact_sum).abs() < 1e-6, "Σλ = {}", l.sum);
    assert!((l.mean_trace - exact_sum).abs() < 1e-9, "⟨tr J⟩ = {}", l.mean_trace);
    assert_eq!(l.history.len(), 1000);
}

/// Hénon a=1.4, b=0.3: λ = 0.41922, −1.62319 (Sprott 2003); Σλ = ln 0.3 (det Dg = −b everywhere).
#[test]
fn henon_spectrum_matches_sprott() {
    let mut map = Henon::default();
    let s = MapLyapunovSettings { iterations: 1_000_000, ..MapLyapunovSettings::default() };
    let l = lyapunov_map(&mut map, &[0.1, 0.1], &s).unwrap();
    println!("Hénon λ = {:?}, Σ = {:.12}, spread = {:?}", l.exponents, l.sum, l.spread);
    assert!((l.exponents[0] - 0.41922).abs() < 2e-3, "λ1 = {}", l.exponents[0]);
    assert!((l.exponents[1] + 1.62319).abs() < 2e-3, "λ2 = {}", l.exponents[1]);
    assert!((l.sum - 0.3f64.ln()).abs() < 1e-10, "Σλ = {}", l.sum);
    assert!((l.mean_trace - 0.3f64.ln()).abs() < 1e-9, "⟨ln|det|⟩ = {}", l.mean_trace);
}

/// Logistic map r = 4: λ = ln 2 (Sprott 2003).
#[test]
fn logistic_exponent_is_ln2() {
    let mut map = Logistic { r: 4.0 };
    let s = MapLyapunovSettings { iterations: 1_000_000, ..MapLyapunovSettings::default() };
    let l = lyapunov_map(&mut map, &[0.3], &s).unwrap();
    println!("logistic λ = {:?}", l.exponents);
    assert!((l.exponents[0] - 2f64.ln()).abs() < 5e-3, "λ = {}", l.exponents[0]);
}

fn linear_spectrum(eigs: &[f64], seed: u64) -> Vec<f64> {
    let mut sys = Linear::with_real_eigenvalues(eigs, seed).unwrap();
    let mut s = LyapunovSettings::new(1.0, 200);
    s.settle_intervals = 60;
    s.integrator = Integrator::Rk4 { steps_per_period: 100 };
    let y0 = vec![0.3; eigs.len()];
    lyapunov_spectrum(&mut sys, 0.0, &y0, &s).unwrap().exponents
}

/// `x' = Ax` with real distinct eigenvalues: λ = sorted eig A to 1e-6 (docs/outputs.md).
#[test]
fn linear_real_eigenvalues_stable_and_unstable() {
    for (eigs, seed) in [(vec![-0.2, -0.7, -1.5, -3.0], 7u64), (vec![0.4, 0.1, -0.6, -2.0], 11)] {
        let l = linear_spectrum(&eigs, seed);
        println!("linear eig {eigs:?}: λ = {l:?}");
        for (a, b) in l.iter().zip(&eigs) {
            assert!((a - b).abs() < 1e-6, "λ = {a}, eig = {b}");
        }
    }
}

/// With a complex pair α ± iβ only the pair's sum converges fast (docs/outputs.md): λ1 + λ2 = 2α to 1e-6.
#[test]
fn linear_complex_pair_sum() {
    let b = DMatrix::from_row_slice(
        4,
        4,
        &[
            -0.3, 2.0, 0.0, 0.0, //
            -2.0, -0.3, 0.0, 0.0, //
            0.0, 0.0, -1.2, 0.0, //
            0.0, 0.0, 0.0, 0.2,
        ],
    );
    let mut sys = Linear::similar_to(&b, 3).unwrap();
    let mut s = LyapunovSettings::new(1.0, 400);
    s.settle_intervals = 60;
    s.integrator = Integrator::Rk4 { steps_per_period: 100 };
    let l = lyapunov_spectrum(&mut sys, 0.0, &[0.1, 0.2, 0.3, 0.4], &s).unwrap().exponents;
    println!("complex pair: λ = {l:?}");
    assert!((l[0] - 0.2).abs() < 1e-6, "λ1 = {}", l[0]);
    assert!((l[1] + l[2] + 0.6).abs() < 1e-6, "λ2 + λ3 = {}", l[1] + l[2]);
    assert!((l[3] + 1.2).abs() < 1e-6, "λ4 = {}", l[3]);
}

/// Stuart–Landau limit cycle: λ = {0, −2μ}.
#[test]
fn stuart_landau_exponents() {
    let (mu, omega) = (0.5, 2.0);
    let mut sys = StuartLandau::new(mu, omega);
    let period = 2.0 * std::f64::consts::PI / omega;
    let mut s = LyapunovSettings::new(period, 200);
    s.settle_intervals = 20;
    s.integrator = Integrator::Rk4 { steps_per_period: 200 };
    let l = lyapunov_spectrum(&mut sys, 0.0, &[mu.sqrt(), 0.0], &s).unwrap();
    println!("Stuart–Landau λ = {:?} (expected 0, {})", l.exponents, -2.0 * mu);
    assert!(l.exponents[0].abs() < 1e-6, "λ1 = {}", l.exponents[0]);
    assert!((l.exponents[1] + 2.0 * mu).abs() < 1e-6, "λ2 = {}", l.exponents[1]);
}

/// The settling phase removes the O(1/N) bias of a strongly contracting system (docs/outputs.md).
#[test]
fn settling_removes_initial_frame_bias() {
    let eigs = [-0.05, -4.0];
    let run = |settle| {
        let mut sys = Linear::with_real_eigenvalues(&eigs, 5).unwrap();
        let mut s = LyapunovSettings::new(1.0, 100);
        s.settle_intervals = settle;
        s.integrator = Integrator::Rk4 { steps_per_period: 100 };
        lyapunov_spectrum(&mut sys, 0.0, &[1.0, 1.0], &s).unwrap().exponents[0]
    };
    let (raw, settled) = (run(0), run(20));
    println!("λ1 without settling {raw}, with {settled} (exact −0.05)");
    assert!((settled + 0.05).abs() < 1e-8);
    assert!((raw + 0.05).abs() > 100.0 * (settled + 0.05).abs());
}

/// The adaptive path: Lorenz with Dormand–Prince (error controlled on the frame too). Σλ = −41/3 holds to the
/// level the tolerances allow: the contracting column shrinks by e^(λ3·Δt) ≈ 5e-7 within an interval, where
/// abstol = 1e-10 bounds its relative accuracy, so the test asks for 1e-5 here (RK4 above: 1e-6).
#[test]
fn lorenz_sum_with_dopri5() {
    let mut sys = Lorenz::default();
    let mut s = LyapunovSettings::new(1.0, 200);
    s.transient = 20.0;
    s.settle_intervals = 10;
    s.integrator = Integrator::Dopri5 {
        tol: gearsfd::integrate::Tolerances { abstol: 1e-10, reltol: 1e-10 },
        max_step: f64::INFINITY,
        base_error_only: false,
    };
    let l = lyapunov_spectrum(&mut sys, 0.0, &[1.0, 1.0, 1.0], &s).unwrap();
    println!(
        "Lorenz (Dopri5, 200 time units): λ = {:?}, Σ = {:.9}, steps {}",
        l.exponents, l.sum, l.stats.accepted
    );
    assert!((l.sum + 41.0 / 3.0).abs() < 1e-5, "Σλ = {}", l.sum);
    assert!((l.mean_trace + 41.0 / 3.0).abs() < 1e-9, "⟨tr J⟩ = {}", l.mean_trace);
    assert!((l.exponents[0] - 0.9056).abs() < 0.05 * 0.9056, "λ1 = {}", l.exponents[0]);
}
