//! Shooting for periodic orbits, Floquet multipliers on the converged orbit, and non-periodic inputs.

// In tests a panic is the failure report.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;

use gearsfd::analysis::reference::{Duffing, Lorenz, StuartLandau};
use gearsfd::analysis::{
    FloquetResult, Integrator, LyapunovSettings, MultiplierOptions, Multipliers, ShootingSettings, Stability,
    find_periodic_orbit, lyapunov_spectrum, shoot_period,
};
use gearsfd::integrate::{Limits, Rk4, State, integrate};

const DUFFING: Duffing = Duffing { zeta: 0.05, beta: 0.2, force: 0.3, omega: 1.3 };
const STEPS: u32 = 400;

fn after_transient<S: gearsfd::integrate::OdeSystem>(
    sys: &mut S,
    y0: &[f64],
    period: f64,
    periods: u32,
) -> Vec<f64> {
    let mut rk4 = Rk4::with_steps_per_period(y0.len(), period, STEPS).unwrap();
    let mut state = State::new(0.0, y0.to_vec());
    integrate(sys, &mut rk4, &mut state, f64::from(periods) * period, &Limits::default(), &mut ()).unwrap();
    state.y
}

/// Weakly nonlinear forced Duffing oscillator in its single-periodic regime: shooting converges in ≤ 5 Newton
/// steps from a transient state; the orbit is stable; λ_i = ln|μ_i|/T (by pairs for a complex pair, docs/outputs.md).
#[test]
fn duffing_shooting_converges_and_matches_lyapunov() {
    let mut sys = DUFFING;
    let t = sys.period();
    let y = after_transient(&mut sys, &[0.0, 0.0], t, 20);
    let mut s = ShootingSettings::new(t);
    s.integrator = Integrator::Rk4 { steps_per_period: STEPS };
    let result = find_periodic_orbit(&mut sys, 20.0 * t, &y, &s).unwrap();
    let FloquetResult::Periodic(orbit) = result else { panic!("not periodic: {result:?}") };
    let mu = &orbit.multipliers;
    println!(
        "Duffing: n = {}, {} Newton steps, residual {:e} (rel {:e}), μ = {:?}, |μ| = {}, {:?}, Liouville {:e}",
        orbit.n,
        orbit.iterations,
        orbit.residual,
        orbit.relative_residual,
        mu.values,
        mu.max_modulus(),
        mu.stability,
        mu.liouville_error
    );
    assert_eq!(orbit.n, 1);
    assert!(orbit.iterations <= 5, "{} Newton steps", orbit.iterations);
    assert!(orbit.relative_residual < 1e-8);
    assert_eq!(mu.stability, Stability::Stable);
    assert!(mu.liouville_error < 1e-9);
    // det M = exp(−2ζT).
    let det: f64 = mu.values.iter().map(|m| m.norm()).product();
    assert!((det - (-2.0 * DUFFING.zeta * t).exp()).abs() < 1e-9);

    // Lyapunov exponents on the converged orbit equal ln|μ_i|/T.
    let mut ls = LyapunovSettings::new(t, 400);
    ls.settle_intervals = 50;
    ls.integrator = Integrator::Rk4 { steps_per_period: STEPS };
    let l = lyapunov_spectrum(&mut sys, orbit.t0, &orbit.y0, &ls).unwrap();
    let from_mu = mu.exponents(t);
    println!("Duffing: λ = {:?}, ln|μ|/T = {from_mu:?}", l.exponents);
    let complex_pair = mu.values[0].im.abs() > 1e-8;
    if complex_pair {
        assert!((l.sum - (from_mu[0] + from_mu[1])).abs() < 1e-8);
        assert!((l.exponents[0] - from_mu[0]).abs() < 1e-4 && (l.exponents[1] - from_mu[1]).abs() < 1e-4);
    } else {
        for (a, b) in l.exponents.iter().zip(&from_mu) {
            assert!((a - b).abs() < 1e-6, "λ = {a}, ln|μ|/T = {b}");
        }
    }
}

/// Declaring half the forcing period as the system period: no period-1 orbit, the smallest n that converges is 2.
#[test]
fn duffing_half_period_needs_two_periods() {
    let mut sys = DUFFING;
    let t = sys.period();
    let y = after_transient(&mut sys, &[0.0, 0.0], t, 40);
    let mut s = ShootingSettings::new(t / 2.0);
    s.integrator = Integrator::Rk4 { steps_per_period: STEPS / 2 };
    let result = find_periodic_orbit(&mut sys, 40.0 * t, &y, &s).unwrap();
    let orbit = result.orbit().unwrap_or_else(|| panic!("not periodic: {result:?}"));
    println!(
        "half period: n = {}, attempts {:?}",
        orbit.n,
        orbit.attempts.iter().map(|a| a.stop).collect::<Vec<_>>()
    );
    assert_eq!(orbit.n, 2);
}

/// A quasi-periodic input (Stuart–Landau oscillator, ω = 1, weakly forced at the golden-ratio frequency):
/// no n ≤ 8 converges and the result says so, without multipliers.
#[test]
fn quasi_periodic_input_is_not_periodic() {
    let omega_f = (1.0 + 5f64.sqrt()) / 2.0;
    let mut sys = StuartLandau { mu: 0.5, omega: 1.0, force: 0.05, force_omega: omega_f };
    let t = 2.0 * PI / omega_f;
    let y = after_transient(&mut sys, &[0.7, 0.0], t, 60);
    let mut s = ShootingSettings::new(t);
    s.integrator = Integrator::Rk4 { steps_per_period: 200 };
    let result = find_periodic_orbit(&mut sys, 60.0 * t, &y, &s).unwrap();
    match &result {
        FloquetResult::NotPeriodic { best_residual, best_relative_residual, tried_periods, attempts } => {
            println!(
                "quasi-periodic: best residual {best_residual:e} (rel {best_relative_residual:e}), tried {tried_periods:?}, stops {:?}",
                attempts.iter().map(|a| a.stop).collect::<Vec<_>>()
            );
            assert_eq!(tried_periods, &(1..=8).collect::<Vec<_>>());
            assert!(*best_relative_residual > 1e-6);
        }
        FloquetResult::Periodic(o) => {
            panic!("quasi-periodic motion reported periodic: n = {}, y0 = {:?}", o.n, o.y0)
        }
    }
}

/// A chaotic input (Lorenz attractor, arbitrary period 1): not periodic.
#[test]
fn chaotic_input_is_not_periodic() {
    let mut sys = Lorenz::default();
    let y = after_transient(&mut sys, &[1.0, 1.0, 1.0], 1.0, 30);
    let mut s = ShootingSettings::new(1.0);
    s.integrator = Integrator::Rk4 { steps_per_period: 500 };
    let result = find_periodic_orbit(&mut sys, 30.0, &y, &s).unwrap();
    match &result {
        FloquetResult::NotPeriodic { best_residual, attempts, .. } => {
            println!(
                "Lorenz: best residual {best_residual:e}, stops {:?}",
                attempts.iter().map(|a| a.stop).collect::<Vec<_>>()
            );
        }
        FloquetResult::Periodic(o) => {
            panic!("chaotic motion reported periodic: n = {}, y0 = {:?}", o.n, o.y0)
        }
    }
}

/// Shooting over 2T on the period-1 orbit converges to the same orbit, and its multipliers are the squares of
/// the period-1 multipliers (M_2T = M_T²).
#[test]
fn two_period_shooting_squares_the_multipliers() {
    let mut sys = DUFFING;
    let t = sys.period();
    let y = after_transient(&mut sys, &[0.0, 0.0], t, 20);
    let mut s = ShootingSettings::new(t);
    s.integrator = Integrator::Rk4 { steps_per_period: STEPS };
    let (a1, m1) = shoot_period(&mut sys, 20.0 * t, &y, 1, &s).unwrap();
    let (a2, m2) = shoot_period(&mut sys, 20.0 * t, &y, 2, &s).unwrap();
    assert!(a1.converged && a2.converged);
    let d = (a1.y[0] - a2.y[0]).hypot(a1.y[1] - a2.y[1]);
    assert!(d < 1e-9, "orbits differ by {d}");
    let mu1 = Multipliers::of(&m1.unwrap(), &MultiplierOptions::default()).unwrap();
    let mu2 = Multipliers::of(&m2.unwrap(), &MultiplierOptions::default()).unwrap();
    println!("μ(T) = {:?}, μ(2T) = {:?}", mu1.values, mu2.values);
    for m in &mu1.values {
        let sq = m * m;
        assert!(mu2.values.iter().any(|v| (v - sq).norm() < 1e-9), "μ² = {sq} not among {:?}", mu2.values);
    }
}
