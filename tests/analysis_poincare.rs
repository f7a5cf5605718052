//! Stroboscopic and hyperplane Poincaré sections.

// In tests a panic is the failure report.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;

use gearsfd::analysis::reference::{Duffing, Linear};
use gearsfd::analysis::{Direction, Hyperplane, Stroboscopic, stroboscopic_points};
use gearsfd::integrate::{Dopri5, Limits, Rk4, State, Tolerances, integrate};

const DUFFING: Duffing = Duffing { zeta: 0.05, beta: 0.2, force: 0.3, omega: 1.3 };

/// RK4 with an integer number of steps per period: the observer's samples land exactly on step ends and equal
/// the period-by-period integration bit for bit; times are exact multiples of T.
#[test]
fn stroboscopic_rk4_exact_landing() {
    let t = DUFFING.period();
    let mut sys = DUFFING;
    let mut rk4 = Rk4::with_steps_per_period(2, t, 100).unwrap();
    let mut state = State::new(0.0, vec![0.1, 0.0]);
    let mut strobe = Stroboscopic::new(0.0, t, 1000).unwrap();
    integrate(&mut sys, &mut rk4, &mut state, 30.0 * t, &Limits::default(), &mut strobe).unwrap();
    let obs = strobe.into_points();
    assert_eq!(obs.len(), 31, "samples at 0, T, …, 30T");
    assert_eq!(obs[0].y, vec![0.1, 0.0]);
    let obs = &obs[1..];
    let mut state2 = State::new(0.0, vec![0.1, 0.0]);
    let direct = stroboscopic_points(&mut sys, &mut rk4, &mut state2, t, 30, &Limits::default()).unwrap();
    for (k, (a, b)) in obs.iter().zip(&direct).enumerate() {
        assert!((a.t - (k + 1) as f64 * t).abs() < 1e-12 * t, "t = {}", a.t);
        assert!((a.t - b.t).abs() < 1e-12);
        let d = (a.y[0] - b.y[0]).abs().max((a.y[1] - b.y[1]).abs());
        assert!(d < 1e-13, "sample {k} differs by {d}");
    }
}

/// With Dormand–Prince the samples come from the dense output; they agree with a fine RK4 reference.
#[test]
fn stroboscopic_dopri5_dense_output() {
    let t = DUFFING.period();
    let mut sys = DUFFING;
    let mut dp = Dopri5::new(2, Tolerances { abstol: 1e-10, reltol: 1e-10 }).unwrap();
    let mut state = State::new(0.0, vec![0.1, 0.0]);
    let mut strobe = Stroboscopic::new(0.0, t, 21).unwrap();
    integrate(&mut sys, &mut dp, &mut state, 100.0 * t, &Limits::default(), &mut strobe).unwrap();
    let obs = strobe.into_points();
    assert_eq!(obs.len(), 21);
    assert!((obs[20].t - 20.0 * t).abs() < 1e-12);
    let obs = &obs[1..];
    let mut rk4 = Rk4::with_steps_per_period(2, t, 2000).unwrap();
    let mut state2 = State::new(0.0, vec![0.1, 0.0]);
    let reference = stroboscopic_points(&mut sys, &mut rk4, &mut state2, t, 20, &Limits::default()).unwrap();
    let worst = obs
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a.y[0] - b.y[0]).abs().max((a.y[1] - b.y[1]).abs()))
        .fold(0.0, f64::max);
    println!("Dopri5 dense stroboscopic vs RK4: max difference {worst:e}");
    assert!(worst < 1e-7);
}

/// Harmonic oscillator `x' = v, v' = −x` from (1, 0): x = cos t crosses x = 0.5 downwards at t = π/3 + 2πk
/// and upwards at t = 5π/3 + 2πk.
#[test]
fn hyperplane_crossings_of_harmonic_oscillator() {
    let mut sys = Linear::new(2, vec![0.0, 1.0, -1.0, 0.0]).unwrap();
    for (direction, first) in [(Direction::Decreasing, PI / 3.0), (Direction::Increasing, 5.0 * PI / 3.0)] {
        let mut dp = Dopri5::new(2, Tolerances { abstol: 1e-11, reltol: 1e-11 }).unwrap();
        let mut state = State::new(0.0, vec![1.0, 0.0]);
        let mut section = Hyperplane::new(vec![1.0, 0.0], 0.5, direction, 5).unwrap();
        integrate(&mut sys, &mut dp, &mut state, 100.0, &Limits::default(), &mut section).unwrap();
        let points = section.into_points();
        assert_eq!(points.len(), 5);
        for (k, p) in points.iter().enumerate() {
            let exact = first + 2.0 * PI * k as f64;
            assert!((p.t - exact).abs() < 1e-8, "{direction:?} crossing {k}: t = {}, exact {exact}", p.t);
            assert!((p.y[0] - 0.5).abs() < 1e-9);
        }
    }
    // Both directions interleave.
    let mut dp = Dopri5::new(2, Tolerances { abstol: 1e-11, reltol: 1e-11 }).unwrap();
    let mut state = State::new(0.0, vec![1.0, 0.0]);
    let mut section = Hyperplane::new(vec![1.0, 0.0], 0.5, Direction::Both, 4).unwrap();
    integrate(&mut sys, &mut dp, &mut state, 100.0, &Limits::default(), &mut section).unwrap();
    let t: Vec<f64> = section.points().iter().map(|p| p.t).collect();
    for (a, b) in t.iter().zip([PI / 3.0, 5.0 * PI / 3.0, 7.0 * PI / 3.0, 11.0 * PI / 3.0]) {
        assert!((a - b).abs() < 1e-8);
    }
}

/// A transient ends when the stroboscopic points repeat (period 1 for the Duffing orbit, period 2 when half the
/// forcing period is declared as the period) or at the maximum duration for quasi-periodic motion.
#[test]
fn transient_ends_when_points_repeat() {
    use gearsfd::analysis::reference::StuartLandau;
    use gearsfd::analysis::{TransientEnd, TransientSettings, run_transient};
    let t = DUFFING.period();
    for (period, steps, n) in [(t, 200, 1), (t / 2.0, 100, 2)] {
        let mut sys = DUFFING;
        let mut rk4 = Rk4::with_steps_per_period(2, period, steps).unwrap();
        let mut state = State::new(0.0, vec![0.0, 0.0]);
        let r = run_transient(
            &mut sys,
            &mut rk4,
            &mut state,
            &TransientSettings::new(period, 2000),
            &Limits::default(),
            &|| false,
        )
        .unwrap();
        println!("Duffing transient (period {period:.4}): {r:?}");
        assert_eq!(r.end, TransientEnd::Settled { n });
        assert!(r.periods < 2000);
    }
    let omega_f = (1.0 + 5f64.sqrt()) / 2.0;
    let mut sys = StuartLandau { mu: 0.5, omega: 1.0, force: 0.05, force_omega: omega_f };
    let period = 2.0 * PI / omega_f;
    let mut rk4 = Rk4::with_steps_per_period(2, period, 100).unwrap();
    let mut state = State::new(0.0, vec![0.7, 0.0]);
    let r = run_transient(
        &mut sys,
        &mut rk4,
        &mut state,
        &TransientSettings::new(period, 300),
        &Limits::default(),
        &|| false,
    )
    .unwrap();
    println!("quasi-periodic transient: {r:?}");
    assert_eq!((r.end, r.periods), (TransientEnd::MaxDuration, 300));
    // a stop request ends the transient after the period in which it came
    let calls = std::cell::Cell::new(0);
    let stop = || {
        calls.set(calls.get() + 1);
        calls.get() >= 7
    };
    let mut state = State::new(0.0, vec![0.7, 0.0]);
    let r = run_transient(
        &mut sys,
        &mut rk4,
        &mut state,
        &TransientSettings::new(period, 300),
        &Limits::default(),
        &stop,
    )
    .unwrap();
    assert_eq!((r.end, r.periods), (TransientEnd::Stopped, 7));
    assert_eq!(r.stats.accepted, 700, "7 periods of 100 RK4 steps");
}
