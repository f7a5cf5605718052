//! Monodromy matrices and Floquet multipliers against analytic values (README, "Verification"; seed §3.2).

// In tests a panic is the failure report.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;

use gearsfd::analysis::reference::{Linear, Mathieu, StuartLandau};
use gearsfd::analysis::{
    Integrator, MultiplierOptions, Multipliers, Stability, classify_multipliers, monodromy,
};
use gearsfd::integrate::{Limits, Tolerances};
use nalgebra::{Complex, DMatrix};

const RK4: Integrator = Integrator::Rk4 { steps_per_period: 400 };

/// `x' = Ax`: multipliers exp(λ_i T) to 1e-8; stable A → stable, an eigenvalue > 0 → real μ > 1 (saddle-node).
#[test]
fn linear_multipliers_are_exponentials() {
    let t = 1.5;
    for (eigs, seed, expect) in [
        (vec![-0.1, -0.5, -1.3], 21u64, Stability::Stable),
        (vec![0.3, -0.4, -1.1], 22, Stability::SaddleNode),
    ] {
        let mut sys = Linear::with_real_eigenvalues(&eigs, seed).unwrap();
        let m = monodromy(&mut sys, 0.0, &[1.0, 0.0, 0.0], t, 1, &RK4, &Limits::default()).unwrap();
        let mu = Multipliers::of(&m, &MultiplierOptions::default()).unwrap();
        println!("linear {eigs:?}: μ = {:?}, Liouville error {:e}", mu.values, mu.liouville_error);
        for (m, l) in mu.values.iter().zip(&eigs) {
            let exact = (l * t).exp();
            assert!((m - Complex::new(exact, 0.0)).norm() < 1e-8, "μ = {m}, exp(λT) = {exact}");
        }
        assert_eq!(mu.stability, expect);
        assert!(mu.liouville_error < 1e-10);
    }
}

/// Damped Mathieu `x'' + 2ζx' + (δ + ε cos t)x = 0`, T = 2π: det M = exp(−4πζ) to 1e-9 (Liouville).
#[test]
fn mathieu_determinant_and_first_tongue() {
    for (delta, eps, zeta) in [(1.3, 0.4, 0.05), (0.6, 0.1, 0.02), (0.25, 0.2, 0.01)] {
        let mut sys = Mathieu { delta, epsilon: eps, zeta };
        let integ = Integrator::Rk4 { steps_per_period: 2000 };
        let m = monodromy(&mut sys, 0.0, &[0.0, 0.0], 2.0 * PI, 1, &integ, &Limits::default()).unwrap();
        let det = m.phi.determinant();
        let exact = (-4.0 * PI * zeta).exp();
        let mu = Multipliers::of(&m, &MultiplierOptions::default()).unwrap();
        println!(
            "Mathieu δ={delta} ε={eps} ζ={zeta}: det M = {det:.12} (exact {exact:.12}), μ = {:?}, {:?}",
            mu.values, mu.stability
        );
        assert!((det - exact).abs() < 1e-9, "det M = {det}, exp(−4πζ) = {exact}");
        assert!(mu.liouville_error < 1e-9);
    }
    // Inside the first instability tongue (δ ≈ 1/4): a real multiplier < −1, period-doubling.
    let mut sys = Mathieu { delta: 0.25, epsilon: 0.2, zeta: 0.01 };
    let integ = Integrator::Dopri5 {
        tol: Tolerances { abstol: 1e-12, reltol: 1e-12 },
        max_step: f64::INFINITY,
        base_error_only: false,
    };
    let m = monodromy(&mut sys, 0.0, &[0.0, 0.0], 2.0 * PI, 1, &integ, &Limits::default()).unwrap();
    let mu = Multipliers::of(&m, &MultiplierOptions::default()).unwrap();
    assert_eq!(mu.stability, Stability::PeriodDoubling);
    assert!(mu.critical.re < -1.0 && mu.critical.im == 0.0, "critical μ = {}", mu.critical);
    assert!((m.phi.determinant() - (-4.0 * PI * 0.01f64).exp()).abs() < 1e-9);
}

/// Stuart–Landau limit cycle, monodromy over the known period 2π/ω from a point on the cycle (autonomous, no
/// shooting; docs/outputs.md): μ = {1, exp(−4πμ/ω)}; the trivial multiplier is excluded from the classification.
#[test]
fn stuart_landau_multipliers() {
    let (mu_p, omega) = (0.3, 1.7);
    let mut sys = StuartLandau::new(mu_p, omega);
    let t = 2.0 * PI / omega;
    let integ = Integrator::Rk4 { steps_per_period: 1000 };
    let m = monodromy(&mut sys, 0.0, &[0.0, mu_p.sqrt()], t, 1, &integ, &Limits::default()).unwrap();
    let opts = MultiplierOptions { autonomous: true, ..MultiplierOptions::default() };
    let mu = Multipliers::of(&m, &opts).unwrap();
    let exact = (-4.0 * PI * mu_p / omega).exp();
    println!("Stuart–Landau μ = {:?} (exact 1, {exact}), {:?}", mu.values, mu.stability);
    assert!((mu.values[0] - Complex::new(1.0, 0.0)).norm() < 1e-8);
    assert!((mu.values[1] - Complex::new(exact, 0.0)).norm() < 1e-8);
    assert_eq!(mu.stability, Stability::Stable);
    assert!(mu.trivial.is_some_and(|z| (z.re - 1.0).abs() < 1e-8));
    // Closing the orbit: φ_T(y0) = y0.
    assert!((m.y_end[0] - 0.0).abs() < 1e-8 && (m.y_end[1] - mu_p.sqrt()).abs() < 1e-8);
}

/// Classification rules of seed §3.2 on synthetic multipliers.
#[test]
fn classification_rules() {
    let c = Complex::new;
    let o = MultiplierOptions::default();
    let cases = [
        (vec![c(0.9, 0.0), c(-0.5, 0.0)], Stability::Stable),
        (vec![c(1.2, 0.0), c(0.5, 0.0)], Stability::SaddleNode),
        (vec![c(-1.3, 0.0), c(0.2, 0.0)], Stability::PeriodDoubling),
        (vec![c(0.8, 0.9), c(0.8, -0.9), c(0.1, 0.0)], Stability::NeimarkSacker),
        (vec![c(1.0, 0.0), c(0.3, 0.0)], Stability::Marginal),
    ];
    for (values, expect) in cases {
        let (s, critical, _) = classify_multipliers(&values, &o);
        assert_eq!(s, expect, "{values:?} → {s:?} (critical {critical})");
    }
    assert_eq!(Stability::NeimarkSacker.label(), "Neimark–Sacker (generalized Hopf)");
    // Autonomous: the trivial multiplier is ignored, the next one decides.
    let auto = MultiplierOptions { autonomous: true, ..o };
    let (s, critical, trivial) = classify_multipliers(&[c(1.0 + 1e-9, 0.0), c(-1.5, 0.0)], &auto);
    assert_eq!((s, critical, trivial), (Stability::PeriodDoubling, c(-1.5, 0.0), Some(c(1.0 + 1e-9, 0.0))));
    // A matrix with a known complex pair outside the unit circle.
    let m = DMatrix::from_row_slice(2, 2, &[1.0, -1.0, 1.0, 1.0]);
    let mu = Multipliers::of_matrix(&m, 2f64.ln(), &o).unwrap();
    assert_eq!(mu.stability, Stability::NeimarkSacker);
    assert!((mu.max_modulus() - 2f64.sqrt()).abs() < 1e-14 && mu.liouville_error < 1e-14);
}
