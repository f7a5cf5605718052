//! `lyapunov = "auto"`: the exponents of a certified stable periodic orbit are ln|μ_i|/(nT) of its Floquet
//! multipliers (the Lyapunov exponents of a periodic orbit, Oseledets 1968), and equal the QR spectrum of
//! the same point — a complex pair by its sum (its two QR exponents converge only as O(1/t) one by one),
//! real exponents singly — within max(2 × spread, 2 %) at 300 + 300 periods and within 1 % at 2000 + 2000.
//! A point that is not certified (unsettled window, |μ|max above the bound) still gets the QR spectrum.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::analysis::reference::{Duffing, MathieuDuffing};
use gearsfd::analysis::{ClassifySettings, Integrator, Multipliers, Stability};
use gearsfd::case::stability::{
    CERTIFY_RETURN_TOL, Exponents, LyapunovOptions, PointStability, StabilityOptions, SystemSettings,
    analyse_case, point_stability,
};
use gearsfd::case::{CaseSpec, Completion, Interrupt, NoSink, Setup, run_case};
use gearsfd::config::RunConfig;
use gearsfd::integrate::{Jacobian, Limits, OdeSystem};
use gearsfd::results::class::ClassRule;
use gearsfd::vocab::{DamperKind, ExponentMethod};

const STEPS: u32 = 200;

/// Stroboscopic points after `transient` periods from `y0` (classical RK4, `STEPS` steps per period —
/// written here, independent of the library's integrators).
fn strobe<S: OdeSystem>(
    sys: &mut S,
    period: f64,
    y0: &[f64],
    transient: usize,
    points: usize,
) -> Vec<Vec<f64>> {
    let n = y0.len();
    let h = period / f64::from(STEPS);
    let mut y = y0.to_vec();
    let mut out = Vec::new();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for p in 0..transient + points {
        for s in 0..STEPS {
            let t0 = f64::from(s).mul_add(h, p as f64 * period);
            sys.rhs(t0, &y, &mut k1).unwrap();
            for i in 0..n {
                tmp[i] = y[i] + 0.5 * h * k1[i];
            }
            sys.rhs(t0 + 0.5 * h, &tmp, &mut k2).unwrap();
            for i in 0..n {
                tmp[i] = y[i] + 0.5 * h * k2[i];
            }
            sys.rhs(t0 + 0.5 * h, &tmp, &mut k3).unwrap();
            for i in 0..n {
                tmp[i] = y[i] + h * k3[i];
            }
            sys.rhs(t0 + h, &tmp, &mut k4).unwrap();
            for i in 0..n {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        if p >= transient {
            out.push(y.clone());
        }
    }
    out
}

fn options(settle: u32, periods: u32, exponents: usize, certify: Option<f64>) -> StabilityOptions {
    StabilityOptions {
        lyapunov: Some(LyapunovOptions {
            exponents,
            settle_periods: settle,
            periods,
            max_periods: periods,
            agreement: 0.1,
            history_points: 100,
            certify_max_modulus: certify,
        }),
        max_period: 8,
        rule: ClassRule {
            chaos_floor: 0.0,
            min_correlation_dimension: 1.2,
            classify: ClassifySettings::default(),
        },
        newton_iterations: 12,
        newton_backtracks: 6,
    }
}

fn stability<S: Jacobian>(
    sys: &mut S,
    period: f64,
    points: &[Vec<f64>],
    opts: &StabilityOptions,
) -> PointStability {
    let settings = SystemSettings {
        period,
        integrator: Integrator::Rk4 { steps_per_period: STEPS },
        limits: Limits::default(),
    };
    let end = points.last().unwrap().clone();
    match point_stability(sys, &settings, &end, points, None, opts, &Interrupt::never()).unwrap() {
        Completion::Done(p) => p,
        Completion::Interrupted => panic!("not interrupted"),
    }
}

/// Compare Floquet-derived exponents with a QR spectrum by pairs (complex pair: the sum; real: singly),
/// within max(`spread_factor` × spread, `rel`) relative; returns the number of complex pairs compared.
fn compare_by_pairs(
    floquet: &Exponents,
    mult: &Multipliers,
    qr: &Exponents,
    spread_factor: f64,
    rel: f64,
    what: &str,
) -> usize {
    let k = qr.values.len().min(floquet.values.len());
    let (mut i, mut complex) = (0, 0);
    while i < k {
        let z = mult.values[i];
        let is_pair = z.im.abs() > 1e-8 * z.norm() && i + 1 < k;
        if is_pair {
            let (f, q) = (floquet.values[i] + floquet.values[i + 1], qr.values[i] + qr.values[i + 1]);
            // the QR sum's spread: twice the spread of the pair's running mean (first pair), else the sum of
            // the two spreads
            let spread = if i == 0 { 2.0 * qr.pair_spread.unwrap() } else { qr.spread[i] + qr.spread[i + 1] };
            let tol = (spread_factor * spread).max(rel * f.abs());
            assert!((f - q).abs() <= tol, "{what}: pair {i}: Floquet {f} vs QR {q} (tolerance {tol})");
            complex += 1;
            i += 2;
        } else {
            let (f, q) = (floquet.values[i], qr.values[i]);
            let tol = (spread_factor * qr.spread[i]).max(rel * f.abs());
            assert!((f - q).abs() <= tol, "{what}: exponent {i}: Floquet {f} vs QR {q} (tolerance {tol})");
            i += 1;
        }
    }
    complex
}

#[test]
fn floquet_derived_exponents_equal_the_qr_spectrum_on_duffing_and_mathieu_duffing() {
    // (system, its period, ζ: tr J = −2ζ exactly, so Σλ = ⟨tr J⟩ = −2ζ)
    let duffing = |zeta: f64, omega: f64| Duffing { zeta, beta: 1.0, force: 0.3, omega };
    let mut complex_pairs = 0;
    let mut real = 0;
    // inside the first instability tongue (δ* ≈ 0.34 at ε 0.2): the trivial solution has doubled into a
    // stable period-2 orbit
    let md = MathieuDuffing { delta: 0.25, epsilon: 0.2, zeta: 0.02, cubic: 1.0 };
    for (name, zeta) in [
        ("duffing Ω 1.0", 0.05),
        ("duffing Ω 2.0", 0.05),
        ("overdamped duffing", 1.5),
        ("mathieu-duffing", 0.02),
    ] {
        let run = |opts: &StabilityOptions| -> (PointStability, Vec<Vec<f64>>) {
            match name {
                "mathieu-duffing" => {
                    let mut s = md;
                    let pts = strobe(&mut s, std::f64::consts::TAU, &[0.1, 0.0], 600, 200);
                    (stability(&mut s, std::f64::consts::TAU, &pts, opts), pts)
                }
                _ => {
                    let omega = if name == "duffing Ω 2.0" { 2.0 } else { 1.0 };
                    let mut s = duffing(zeta, omega);
                    let t = s.period();
                    let pts = strobe(&mut s, t, &[0.0, 0.0], 600, 200);
                    (stability(&mut s, t, &pts, opts), pts)
                }
            }
        };
        let (auto, _) = run(&options(300, 300, 2, Some(0.99)));
        let att = auto.attractor.clone().unwrap_or_else(|| panic!("{name}: shooting converges"));
        assert_eq!(att.multipliers.stability, Stability::Stable, "{name}");
        let f = auto.lyapunov.clone().unwrap();
        assert_eq!(f.method, ExponentMethod::Floquet, "{name}: a settled stable orbit is certified");
        assert_eq!(f.period_n, Some(att.n));
        let n_expected = if name == "mathieu-duffing" { 2 } else { 1 };
        assert_eq!(att.n, n_expected, "{name}: period multiple");
        assert_eq!((f.spread.len(), f.history.len(), f.periods), (0, 0, 0), "{name}: no running estimate");
        assert_eq!(f.leading().1, 0.0, "{name}: the class rule reads the spread as 0");
        // exact: both exponents of a 2-D system sum to ⟨tr J⟩ = −2ζ (Liouville), up to RK4's error
        assert!(
            (f.sum - f.mean_trace).abs() <= 1e-6 * f.mean_trace.abs(),
            "{name}: Σλ {} vs ⟨tr J⟩ {}",
            f.sum,
            f.mean_trace
        );
        assert!((f.mean_trace + 2.0 * zeta).abs() <= 1e-9, "{name}: ⟨tr J⟩ {} vs −2ζ", f.mean_trace);
        for (settle, periods, spread_factor, rel) in [(300, 300, 2.0, 0.02), (2000, 2000, 0.0, 0.01)] {
            let (always, _) = run(&options(settle, periods, 2, None));
            let q = always.lyapunov.unwrap();
            assert_eq!(q.method, ExponentMethod::Qr);
            assert_eq!(q.periods, periods);
            let c = compare_by_pairs(
                &f,
                &att.multipliers,
                &q,
                spread_factor,
                rel,
                &format!("{name} at {settle} + {periods}"),
            );
            if settle == 300 {
                complex_pairs += c;
                real += usize::from(c == 0);
            }
        }
    }
    assert!(complex_pairs >= 2 && real >= 1, "{complex_pairs} complex-pair cases, {real} real cases");
}

#[test]
fn a_point_that_is_not_certified_gets_the_qr_spectrum() {
    let mut s = Duffing { zeta: 0.05, beta: 1.0, force: 0.3, omega: 1.0 };
    let t = s.period();
    // |μ| = exp(−ζT) for the complex pair of a lightly damped orbit
    let modulus = (-0.05 * t).exp();
    let settled = strobe(&mut s, t, &[0.0, 0.0], 600, 200);
    // the bound: just above |μ|max certifies, just below does not
    let above = stability(&mut s, t, &settled, &options(300, 300, 2, Some(modulus * 1.001)));
    let mu = above.attractor.as_ref().unwrap().multipliers.max_modulus();
    assert!((mu - modulus).abs() < 1e-6, "|μ| {mu} vs exp(−ζT) {modulus}");
    assert_eq!(above.lyapunov.unwrap().method, ExponentMethod::Floquet);
    let below = stability(&mut s, t, &settled, &options(300, 300, 2, Some(modulus * 0.999)));
    assert!(below.attractor.is_some(), "the orbit still converges");
    let l = below.lyapunov.unwrap();
    assert_eq!((l.method, l.periods), (ExponentMethod::Qr, 300), "|μ|max above the bound");
    // an unsettled window: after 30 periods the state is still ≈ exp(−30ζT) ≈ 8e-5 of its initial distance
    // from the orbit (Newton from the last point still converges on it)
    let unsettled = strobe(&mut s, t, &[0.0, 0.0], 0, 30);
    let last = unsettled.last().unwrap();
    let orbit = settled.last().unwrap();
    let gap = last.iter().zip(orbit).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    let norm = orbit.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(gap > CERTIFY_RETURN_TOL * norm, "the window has not settled: {gap} vs {norm}");
    let p = stability(&mut s, t, &unsettled, &options(300, 300, 2, Some(0.99)));
    assert_eq!(
        p.attractor.as_ref().unwrap().multipliers.stability,
        Stability::Stable,
        "Newton finds the orbit"
    );
    assert_eq!(p.lyapunov.unwrap().method, ExponentMethod::Qr, "unsettled section points");
    // and without a bound ("always") a certified orbit runs QR too
    let always = stability(&mut s, t, &settled, &options(300, 300, 2, None));
    assert_eq!(always.lyapunov.unwrap().method, ExponentMethod::Qr);
}

/// The gear model: one single case, analysed with both methods.
fn gear(
    cfg: &RunConfig,
    setup: &Setup,
    speed: f64,
    damper: DamperKind,
    opts: &StabilityOptions,
) -> PointStability {
    let mut spec = CaseSpec::single(cfg, setup, speed);
    spec.damper = damper;
    spec.window.poincare_points = spec.window.poincare_points.max(200);
    let Completion::Done(r) = run_case(cfg, setup, &spec, &mut NoSink, &Interrupt::never()).unwrap() else {
        panic!("not interrupted")
    };
    let Completion::Done(p) = analyse_case(cfg, setup, damper, &r, None, opts, &Interrupt::never()).unwrap()
    else {
        panic!("not interrupted")
    };
    p
}

#[test]
fn floquet_derived_exponents_equal_the_qr_spectrum_on_three_gear_points() {
    let cfg = RunConfig::default();
    let setup = Setup::for_dampers(&cfg, &[DamperKind::Sfd, DamperKind::None]).unwrap();
    let mut complex_leading = 0;
    for (speed, damper) in [(3000.0, DamperKind::None), (8000.0, DamperKind::None), (8000.0, DamperKind::Sfd)]
    {
        let what = format!("{speed} rpm {}", damper.name());
        let auto = gear(&cfg, &setup, speed, damper, &options(300, 300, 16, Some(0.99)));
        let att = auto.attractor.clone().unwrap_or_else(|| panic!("{what}: a converged orbit"));
        let f = auto.lyapunov.clone().unwrap();
        assert_eq!(f.method, ExponentMethod::Floquet, "{what}: certified");
        let m = &att.multipliers;
        if m.values[0].im.abs() > 1e-8 * m.values[0].norm() {
            complex_leading += 1;
        }
        // Σλ of all 16 = ⟨tr J⟩ (Liouville) where no multiplier is lost below 1e-10 |μ|max; else on the
        // leading k against the QR sum below
        let min = m.values.last().unwrap().norm();
        if min > 1e-10 * m.max_modulus() {
            assert!(
                (f.sum - f.mean_trace).abs() <= 1e-3 * f.mean_trace.abs(),
                "{what}: Σλ {} vs ⟨tr J⟩ {}",
                f.sum,
                f.mean_trace
            );
        }
        let q = gear(&cfg, &setup, speed, damper, &options(300, 300, 16, None)).lyapunov.unwrap();
        assert_eq!(q.method, ExponentMethod::Qr);
        // the first two pairs (the slowest modes: the QR frame sorts the fast ones slowly)
        let lead = |e: &Exponents| Exponents {
            values: e.values[..4].to_vec(),
            spread: e.spread.iter().take(4).copied().collect(),
            ..e.clone()
        };
        compare_by_pairs(&lead(&f), m, &lead(&q), 2.0, 0.02, &format!("{what} at 300 + 300"));
        assert!((f.sum - q.sum).abs() <= 0.01 * q.sum.abs(), "{what}: Σλ Floquet {} vs QR {}", f.sum, q.sum);
        let long = gear(&cfg, &setup, speed, damper, &options(2000, 2000, 4, None)).lyapunov.unwrap();
        compare_by_pairs(&lead(&f), m, &long, 0.0, 0.01, &format!("{what} at 2000 + 2000"));
    }
    assert!(complex_leading >= 1, "one point has a complex leading pair");
}
