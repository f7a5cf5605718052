//! Motion classification from synthetic stroboscopic point sets with known answers.

// In tests a panic is the failure report.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use gearsfd::analysis::reference::{Henon, Logistic};
use gearsfd::analysis::{ClassifySettings, DiscreteMap, LambdaEstimate, classify_motion};
use gearsfd::vocab::MotionClass;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

fn orbit<M: DiscreteMap>(map: &mut M, x0: &[f64], skip: usize, count: usize) -> Vec<Vec<f64>> {
    let mut x = x0.to_vec();
    let mut next = x.clone();
    let mut out = Vec::with_capacity(count);
    for i in 0..skip + count {
        map.apply(&x, &mut next).unwrap();
        std::mem::swap(&mut x, &mut next);
        if i >= skip {
            out.push(x.clone());
        }
    }
    out
}

/// Points on an invariant circle (ellipse in 3-D) under an irrational rotation: quasi-periodic.
fn torus_points(count: usize) -> Vec<Vec<f64>> {
    let rho = (5f64.sqrt() - 1.0) / 2.0;
    (0..count)
        .map(|i| {
            let th = 0.3 + 2.0 * std::f64::consts::PI * rho * i as f64;
            vec![2.0 * th.cos(), 0.5 * th.sin(), 0.3 * th.cos() + 0.1 * th.sin() + 1.0]
        })
        .collect()
}

#[test]
fn period_one_and_period_three() {
    let mut seed = 1;
    let s = ClassifySettings::default();
    let p1: Vec<Vec<f64>> =
        (0..200).map(|_| vec![0.4 + 1e-10 * lcg(&mut seed), -1.2 + 1e-10 * lcg(&mut seed)]).collect();
    let r = classify_motion(&p1, None, &s).unwrap();
    println!("period-1: {r:?}");
    assert_eq!((r.class, r.period_n), (MotionClass::Periodic, Some(1)));
    assert_eq!(r.clusters, 1);

    let base = [[0.1, 0.7, -0.3], [0.9, -0.2, 0.4], [-0.5, 0.3, 0.8]];
    let p3: Vec<Vec<f64>> =
        (0..300).map(|i| base[i % 3].iter().map(|v| v + 1e-10 * lcg(&mut seed)).collect()).collect();
    let r = classify_motion(&p3, Some(LambdaEstimate { value: -0.02, confidence: 1e-3 }), &s).unwrap();
    println!("period-3: {r:?}");
    assert_eq!((r.class, r.period_n), (MotionClass::Periodic, Some(3)));
    assert_eq!(r.clusters, 3);
}

#[test]
fn torus_is_quasi_periodic() {
    let s = ClassifySettings::default();
    let pts = torus_points(1000);
    let r = classify_motion(&pts, None, &s).unwrap();
    println!("torus: {r:?}");
    assert_eq!(r.class, MotionClass::QuasiPeriodic);
    let d2 = r.correlation_dimension.unwrap();
    assert!((d2 - 1.0).abs() < 0.1, "D2 = {d2}");
    assert!(r.divergence_rate.unwrap().abs() < 0.02);
    // With λmax ≈ 0 within its confidence.
    let r = classify_motion(&pts, Some(LambdaEstimate { value: 2e-4, confidence: 1e-3 }), &s).unwrap();
    assert_eq!(r.class, MotionClass::QuasiPeriodic);
}

#[test]
fn logistic_and_henon_are_chaotic() {
    let s = ClassifySettings::default();
    let logistic = orbit(&mut Logistic { r: 4.0 }, &[0.3], 100, 1000);
    let r = classify_motion(&logistic, None, &s).unwrap();
    println!("logistic r=4: {r:?}");
    assert_eq!(r.class, MotionClass::Chaotic);
    assert!(r.divergence_rate.unwrap() > 0.3);

    let henon = orbit(&mut Henon::default(), &[0.1, 0.1], 100, 1500);
    let r = classify_motion(&henon, None, &s).unwrap();
    println!("Hénon: {r:?}");
    assert_eq!(r.class, MotionClass::Chaotic);
    let d2 = r.correlation_dimension.unwrap();
    assert!(d2 > 1.05 && d2 < 1.4, "D2 = {d2} (Grassberger–Procaccia: 1.21)");
    // With λmax from the QR method: decided by λmax.
    let r = classify_motion(&henon, Some(LambdaEstimate { value: 0.419, confidence: 1e-3 }), &s).unwrap();
    assert_eq!(r.class, MotionClass::Chaotic);
}

#[test]
fn period_above_max_is_unresolved() {
    let s = ClassifySettings { max_period: 8, ..ClassifySettings::default() };
    let pts: Vec<Vec<f64>> = (0..300).map(|i| vec![(i % 11) as f64, ((i % 11) * (i % 11)) as f64]).collect();
    let r = classify_motion(&pts, None, &s).unwrap();
    println!("period-11 with max 8: {r:?}");
    assert_eq!(r.class, MotionClass::Unresolved);
    assert_eq!(r.clusters, 11);
}
