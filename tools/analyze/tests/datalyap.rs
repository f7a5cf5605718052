//! Data-driven λ1: every parameter chosen by the code (`datalyap::estimate`), against published values, a
//! held-out case on which nothing was tuned, a noisy periodic signal, and Python `nolds` 0.6.3.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use gearsfd::analysis::reference::{
    HENON_LAMBDA, LOGISTIC_LAMBDA, LORENZ_LAMBDA, henon_x, logistic, lorenz_x, noisy_periodic,
};
use gearsfd_analyze::datalyap::{
    DataLyapError, MIN_DISTANCE_FRACTION, MIN_SAMPLES, choose_embedding, curve_length, estimate, line_fit,
    rosenstein_curve,
};

fn within(name: &str, got: f64, truth: f64, rel: f64) {
    eprintln!("{name}: λ1 = {got:.4}, reference {truth:.4} ({:+.1} %)", 100.0 * (got / truth - 1.0));
    assert!(
        (got / truth - 1.0).abs() <= rel,
        "{name}: λ1 = {got}, reference {truth} (tolerance {} %)",
        rel * 100.0
    );
}

#[test]
fn lorenz_x_gives_the_published_exponent() {
    // σ 10, ρ 28, β 8/3, dt = 0.01, 20 000 samples after 50 time units; λ1 = 0.9056 per time unit
    let r = estimate(&lorenz_x(20_000, 0.01, 50.0).unwrap(), 0.01).unwrap();
    let ro = r.rosenstein.as_ref().unwrap();
    within("Lorenz, Rosenstein", ro.lambda_1_s, LORENZ_LAMBDA, 0.10);
    within("Lorenz, Kantz", r.kantz.as_ref().unwrap().lambda_1_s, LORENZ_LAMBDA, 0.10);
    assert_eq!(r.embedding.dim, 3, "false nearest neighbours: {:?}", r.embedding.fnn_share);
    assert!(ro.plateau && ro.fit_end > ro.fit_start + 50, "fit {}..{}", ro.fit_start, ro.fit_end);
}

#[test]
fn henon_x_gives_the_published_exponent() {
    let r = estimate(&henon_x(20_000), 1.0).unwrap();
    within("Hénon, Rosenstein", r.rosenstein.as_ref().unwrap().lambda_1_s, HENON_LAMBDA, 0.10);
    within("Hénon, Kantz", r.kantz.as_ref().unwrap().lambda_1_s, HENON_LAMBDA, 0.10);
    assert_eq!((r.embedding.delay, r.embedding.dim), (1, 2));
}

#[test]
fn logistic_map_held_out_gives_ln_2() {
    // held out: no setting was tuned on this case (first run: Rosenstein −0.2 %, Kantz +3.9 %)
    let r = estimate(&logistic(20_000), 1.0).unwrap();
    within("logistic, Rosenstein", r.rosenstein.as_ref().unwrap().lambda_1_s, LOGISTIC_LAMBDA, 0.10);
    within("logistic, Kantz", r.kantz.as_ref().unwrap().lambda_1_s, LOGISTIC_LAMBDA, 0.10);
}

#[test]
fn noise_on_a_periodic_signal_gives_no_positive_exponent() {
    let fs = 32_000.0; // samples per second: 32 per period of a 1 kHz signal
    let r = estimate(&noisy_periodic(20_000, 32, 1e-6, 7), 1.0 / fs).unwrap();
    for e in [r.rosenstein.as_ref().unwrap(), r.kantz.as_ref().unwrap()] {
        assert!(
            e.lambda_1_s.abs() < 0.05 * fs,
            "{}: λ1 = {} 1/s, bound {}",
            e.method,
            e.lambda_1_s,
            0.05 * fs
        );
    }
}

#[test]
fn an_exactly_periodic_signal_is_not_applicable() {
    let r = estimate(&noisy_periodic(10_000, 32, 0.0, 1), 1.0).unwrap();
    assert!(r.rosenstein.is_none());
    assert_eq!(r.verdict(), "not applicable (periodic)");
}

#[test]
fn a_short_history_is_refused() {
    let e = estimate(&henon_x(MIN_SAMPLES - 1), 1.0).unwrap_err();
    assert_eq!(e, DataLyapError::TooShort { found: MIN_SAMPLES - 1, needed: MIN_SAMPLES });
}

/// nolds 0.6.3 loads its data sets with `importlib.resources.files(module)`, which Python 3.11 refuses
/// for a module (3.12 accepts it): give it the package instead.
const NOLDS_IMPORT: &str = r#"
import importlib.resources as _r
_files = _r.files
def _files_of_module(anchor):
    try:
        return _files(anchor)
    except TypeError:
        return _files(anchor.rpartition(".")[0])
_r.files = _files_of_module
import numpy, nolds
"#;

const NOLDS: &str = r#"
import json, sys, warnings
import numpy as np
warnings.simplefilter("ignore")
p = json.load(open(sys.argv[1]))
le, (ks, div, poly) = nolds.lyap_r(np.array(p["x"]), emb_dim=p["dim"], lag=p["delay"], min_tsep=p["theiler"],
                                   trajectory_len=p["len"], fit="poly", debug_data=True)
print(json.dumps({"le": float(le), "ks": [int(k) for k in ks], "div": [float(d) for d in div]}))
"#;

#[test]
fn rosenstein_curve_matches_nolds() {
    let py = support::python_with(NOLDS_IMPORT, "nolds 0.6.3 and numpy");
    // 5000 samples (nolds holds the N² distance matrix); parameters chosen by this code, given to nolds
    let raw = lorenz_x(5000, 0.01, 50.0).unwrap();
    let mean = raw.iter().sum::<f64>() / raw.len() as f64;
    let sd = (raw.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / raw.len() as f64).sqrt();
    let x: Vec<f64> = raw.iter().map(|v| (v - mean) / sd).collect();
    let emb = choose_embedding(&x);
    let len = curve_length(emb.theiler, x.len());
    let (curve, _) = rosenstein_curve(
        &x,
        emb.dim,
        emb.delay,
        emb.theiler,
        len,
        MIN_DISTANCE_FRACTION * emb.attractor_size,
    )
    .unwrap();
    let dir = support::tmp("nolds");
    let input = dir.join("in.json");
    std::fs::write(
        &input,
        serde_json::json!({"x": x, "dim": emb.dim, "delay": emb.delay, "theiler": emb.theiler, "len": len})
            .to_string(),
    )
    .unwrap();
    let script = format!("{NOLDS_IMPORT}{NOLDS}");
    let out = std::process::Command::new(&py).args(["-c", &script]).arg(&input).output().unwrap();
    assert!(out.status.success(), "nolds failed: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ks: Vec<usize> = serde_json::from_value(v["ks"].clone()).unwrap();
    let div: Vec<f64> = serde_json::from_value(v["div"].clone()).unwrap();
    assert_eq!(ks.len(), len, "nolds dropped steps");
    // point by point: the geometric-mean distances within 2 %
    let worst = ks.iter().zip(&div).map(|(&k, &d)| (curve[k] - d).abs()).fold(0.0f64, f64::max);
    eprintln!("nolds: largest |Δ ln d(k)| {worst:.3e} over {} steps", ks.len());
    assert!(worst <= 1.02f64.ln(), "largest difference of ln d(k): {worst} (2 % is {})", 1.02f64.ln());
    // slopes over nolds' own fit range (its whole curve, fit = poly)
    let (ours, _) = line_fit(&curve, ks[0], ks[ks.len() - 1]);
    let theirs = v["le"].as_f64().unwrap();
    eprintln!(
        "nolds: slope {theirs:.6} per sample, ours {ours:.6} ({:+.3} %)",
        100.0 * (ours / theirs - 1.0)
    );
    assert!((ours / theirs - 1.0).abs() <= 0.05, "slope {ours} vs nolds {theirs}");
}
