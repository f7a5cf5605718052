//! The continuation chain and the sweep-level events on oscillators with known answers: the Duffing
//! oscillator's jumps and folds, and the period doubling of a Mathieu–Duffing oscillator at the boundary of
//! the first instability tongue.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::analysis::reference::{Duffing, MathieuDuffing as RefMathieuDuffing};
use gearsfd::analysis::{ClassifySettings, Integrator, MultiplierOptions, Multipliers, monodromy};
use gearsfd::case::stability::{LyapunovOptions, StabilityOptions};
use gearsfd::case::{Interrupt, TransientSpec};
use gearsfd::integrate::Limits;
use gearsfd::record::BifurcationKind;
use gearsfd::results::class::ClassRule;
use gearsfd::results::point::PointSummary;
use gearsfd::results::rules::{EventOptions, sweep_events};
use gearsfd::sweep::continuation::{ChainSettings, ChainStart, Parametrised, ParametrisedChain, run_chain};
use gearsfd::sweep::refine::refine;
use gearsfd::vocab::Direction;

/// x'' + 0.1x' + x + x³ = γ cos Ωt, parameter Ω.
struct DuffingFamily {
    force: f64,
}

impl Parametrised for DuffingFamily {
    type System = Duffing;
    fn system(&self, omega: f64) -> Duffing {
        Duffing { zeta: 0.05, beta: 1.0, force: self.force, omega }
    }
    fn period(&self, omega: f64) -> f64 {
        std::f64::consts::TAU / omega
    }
    fn steps_per_period(&self, _: f64) -> u32 {
        200
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![0.0, 0.0]
    }
    fn observed(&self) -> Vec<usize> {
        vec![0]
    }
}

fn settings(lyapunov: bool) -> ChainSettings {
    ChainSettings {
        // 5 time constants 1/ζ of the linear oscillator = 100 time units ≈ 30 periods; the continuation cap
        // is the same, extended up to 8 times (the state lingers near a vanished branch)
        fresh: TransientSpec {
            cap_periods: 30,
            min_periods: 2,
            extension: 1,
            settle_tolerance: 1e-9,
            max_settle_n: 8,
            fresh: true,
            orbit_tolerance: 1e-7,
        },
        continued: TransientSpec {
            cap_periods: 30,
            min_periods: 2,
            extension: 8,
            settle_tolerance: 1e-9,
            max_settle_n: 8,
            fresh: false,
            orbit_tolerance: 1e-7,
        },
        window_periods: 50,
        stability: StabilityOptions {
            lyapunov: lyapunov.then_some(LyapunovOptions {
                exponents: 2,
                settle_periods: 50,
                periods: 50,
                max_periods: 400,
                agreement: 0.1,
                history_points: 50,
                certify_max_modulus: None,
            }),
            max_period: 8,
            rule: ClassRule {
                chaos_floor: 1e-3,
                min_correlation_dimension: 1.2,
                classify: ClassifySettings { min_points: 40, ..ClassifySettings::default() },
            },
            newton_iterations: 12,
            newton_backtracks: 6,
        },
        continued_orbit_max_modulus: Some(0.99),
    }
}

fn grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    (0..n).map(|k| lo + k as f64 * step).collect()
}

fn sweep<'a>(model: &'a DuffingFamily, params: &[f64]) -> ParametrisedChain<'a, DuffingFamily> {
    let mut chain = ParametrisedChain { model, settings: settings(false), points: Vec::new() };
    run_chain(&mut chain, params, ChainStart::default(), &Interrupt::never()).unwrap();
    chain
}

#[test]
fn ending_continued_transients_on_the_continued_orbit_keeps_the_sweep_and_shortens_it() {
    // the Duffing sweep through its hysteresis loop with the continued-orbit end (the default settings
    // here) and without it (full transients): the same classes, jumps and folds, the PPVs within 1e-6, and
    // fewer transient periods
    let model = DuffingFamily { force: 0.3 };
    let up = grid(0.80, 2.20, 0.02);
    let with = sweep(&model, &up);
    let mut full = ParametrisedChain { model: &model, settings: settings(false), points: Vec::new() };
    full.settings.continued_orbit_max_modulus = None;
    run_chain(&mut full, &up, ChainStart::default(), &Interrupt::never()).unwrap();
    let (a, b) = (summaries(&with), summaries(&full));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.class, x.period_n), (y.class, y.period_n), "Ω {}", x.param);
        assert!(
            (x.ppv[0] - y.ppv[0]).abs() <= 1e-6 * y.ppv[0],
            "Ω {}: PPV {} vs {}",
            x.param,
            x.ppv[0],
            y.ppv[0]
        );
    }
    let o = EventOptions::default();
    let (ea, eb) = (sweep_events(Some(&a), None, &o), sweep_events(Some(&b), None, &o));
    let jumps =
        |e: &gearsfd::results::rules::SweepEvents| e.jumps.iter().map(|j| (j.from, j.to)).collect::<Vec<_>>();
    assert_eq!(jumps(&ea), jumps(&eb));
    assert!(!jumps(&ea).is_empty(), "the sweep jumps at the upper fold");
    let periods =
        |c: &ParametrisedChain<'_, DuffingFamily>| c.points.iter().map(|p| p.transient_periods).sum::<u64>();
    let (pa, pb) = (periods(&with), periods(&full));
    println!("transient periods: {pa} on the continued orbit, {pb} full");
    // measured: 4471 vs 5538 (−19 %)
    assert!(pa * 100 <= pb * 85, "at least 15 % fewer transient periods: {pa} vs {pb}");
}

fn summaries(c: &ParametrisedChain<'_, DuffingFamily>) -> Vec<PointSummary> {
    c.points.iter().map(|p| p.summary.clone()).collect()
}

#[test]
fn duffing_jumps_and_folds_are_found_where_the_frequency_response_bends() {
    let model = DuffingFamily { force: 0.3 };
    let up = grid(0.80, 2.20, 0.01);
    let down: Vec<f64> = up.iter().rev().copied().collect();
    let mut fwd = sweep(&model, &up);
    let bwd = sweep(&model, &down);
    let (f, b) = (summaries(&fwd), summaries(&bwd));
    let o = EventOptions::default();
    let mut ev = sweep_events(Some(&f), Some(&b), &o);
    let jumps: Vec<_> = ev.jumps.iter().map(|j| (j.dir, j.from, j.to)).collect();
    println!("jumps {jumps:?}");
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let fj: Vec<_> = ev.jumps.iter().filter(|j| j.dir == Direction::Forward).collect();
    let bj: Vec<_> = ev.jumps.iter().filter(|j| j.dir == Direction::Backward).collect();
    assert_eq!(fj.len(), 1, "{jumps:?}");
    assert_eq!(bj.len(), 1, "{jumps:?}");
    assert!(close(fj[0].from, 1.77) && close(fj[0].to, 1.78), "forward jump {:?}", fj[0]);
    assert!(fj[0].to_ppv < 0.5 * fj[0].from_ppv, "the forward jump is down");
    assert!(close(bj[0].from, 1.33) && close(bj[0].to, 1.32), "backward jump {:?}", bj[0]);
    assert!(bj[0].to_ppv > 2.0 * bj[0].from_ppv, "the backward jump is up");
    // the point after each jump has a settled transient, although the forward state lingers long
    let after_f = fwd.points.iter().find(|p| close(p.summary.param, 1.78)).unwrap();
    let after_b = bwd.points.iter().find(|p| close(p.summary.param, 1.32)).unwrap();
    println!(
        "transients after the jumps: {} and {} periods",
        after_f.transient_periods, after_b.transient_periods
    );
    assert!(after_f.summary.settled && after_b.summary.settled);
    assert!(after_f.transient_periods > 60, "the state lingers near the vanished branch");
    // both folds, typed saddle-node
    let folds: Vec<_> =
        ev.events.iter().filter(|e| e.kind == BifurcationKind::SaddleNode && e.loss).collect();
    println!(
        "events {:?}",
        ev.events
            .iter()
            .map(|e| (e.dir, e.lo, e.hi, e.kind, e.loss, e.family_lost, e.critical))
            .collect::<Vec<_>>()
    );
    assert!(folds.iter().any(|e| e.dir == Direction::Forward && close(e.lo, 1.77) && close(e.hi, 1.78)));
    assert!(folds.iter().any(|e| e.dir == Direction::Backward && close(e.lo, 1.32) && close(e.hi, 1.33)));
    assert!(
        ev.events.iter().all(|e| e.kind == BifurcationKind::SaddleNode),
        "no other bifurcation of a Duffing oscillator"
    );
    // bistable between the folds
    assert_eq!(ev.bistable_ranges.len(), 1, "{:?}", ev.bistable_ranges);
    let r = &ev.bistable_ranges[0];
    assert!(close(r.lo, 1.33) && close(r.hi, 1.77), "{r:?}");
    // refinement along the family: the folds of the frequency response
    refine(&mut ev, Some(&f), Some(&b), &mut fwd, 1e-6).unwrap();
    for e in ev.events.iter().filter(|e| e.family_lost) {
        let (at, (re, im)) = e.refined.unwrap();
        println!("refined fold {:?}: {at:.5} μ = {re:.4} + {im:.4}i", e.dir);
        let expected = if e.dir == Direction::Forward { 1.7795 } else { 1.3245 };
        assert!((at - expected).abs() < 0.002, "{:?} fold at {at}, expected {expected} ± 0.002", e.dir);
        assert!(im == 0.0 && re > 0.95, "critical multiplier {re} + {im}i");
    }
}

#[test]
fn without_forcing_there_are_no_jumps_and_no_events() {
    let model = DuffingFamily { force: 0.0 };
    let up = grid(0.80, 2.20, 0.05);
    let down: Vec<f64> = up.iter().rev().copied().collect();
    let (f, b) = (summaries(&sweep(&model, &up)), summaries(&sweep(&model, &down)));
    let ev = sweep_events(Some(&f), Some(&b), &EventOptions::default());
    assert!(ev.jumps.is_empty(), "{:?}", ev.jumps);
    assert!(ev.events.is_empty(), "{:?}", ev.events);
    assert!(ev.bistable_ranges.is_empty());
    assert!(f.iter().all(|p| p.ppv[0] == 0.0), "the rest state stays at rest");
}

/// x'' + 2ζx' + (δ + ε cos t)x + x³ = 0, parameter δ.
struct MathieuDuffing {
    epsilon: f64,
    zeta: f64,
}

impl Parametrised for MathieuDuffing {
    type System = RefMathieuDuffing;
    fn system(&self, delta: f64) -> RefMathieuDuffing {
        RefMathieuDuffing { delta, epsilon: self.epsilon, zeta: self.zeta, cubic: 1.0 }
    }
    fn period(&self, _: f64) -> f64 {
        std::f64::consts::TAU
    }
    fn steps_per_period(&self, _: f64) -> u32 {
        200
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![0.0, 0.0]
    }
    fn observed(&self) -> Vec<usize> {
        vec![0]
    }
}

/// The upper boundary δ* of the first tongue of the linear damped Mathieu equation: where the monodromy
/// has the multiplier −1, tr M = −(1 + det M), found by bisection.
fn tongue_boundary(epsilon: f64, zeta: f64) -> f64 {
    let g = |delta: f64| {
        let mut s = RefMathieuDuffing { delta, epsilon, zeta, cubic: 0.0 };
        let m = monodromy(
            &mut s,
            0.0,
            &[0.0, 0.0],
            std::f64::consts::TAU,
            1,
            &Integrator::Rk4 { steps_per_period: 2000 },
            &Limits::default(),
        )
        .unwrap();
        let (tr, det) = (m.phi[(0, 0)] + m.phi[(1, 1)], m.phi.determinant());
        tr + 1.0 + det
    };
    // above the tongue (δ = 0.5) the trivial solution is stable; at δ = 1/4 it is inside the tongue
    let (mut lo, mut hi) = (0.25, 0.5);
    let glo = g(lo);
    assert!(glo * g(hi) < 0.0, "the boundary lies between 1/4 and 1/2");
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if g(mid) * glo > 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn period_doubling_of_the_mathieu_duffing_oscillator_at_the_tongue_boundary() {
    let (epsilon, zeta) = (0.2, 0.01);
    let boundary = tongue_boundary(epsilon, zeta);
    println!("upper boundary of the first tongue: δ* = {boundary:.6}");
    let model = MathieuDuffing { epsilon, zeta };
    let step = 0.01;
    let params = grid(0.20, 0.45, step).into_iter().rev().collect::<Vec<_>>(); // swept downward
    let mut chain = ParametrisedChain { model: &model, settings: settings(false), points: Vec::new() };
    // start slightly off the trivial solution, so the attractor leaves it inside the tongue
    let start = ChainStart { first: 0, state: None, family: None };
    run_chain(&mut chain, &params, start, &Interrupt::never()).unwrap();
    let pts: Vec<PointSummary> = chain.points.iter().map(|p| p.summary.clone()).collect();
    let ev = sweep_events(None, Some(&pts), &EventOptions::default());
    println!(
        "events {:?}",
        ev.events.iter().map(|e| (e.lo, e.hi, e.kind, e.loss, e.critical)).collect::<Vec<_>>()
    );
    let pd: Vec<_> =
        ev.events.iter().filter(|e| e.kind == BifurcationKind::PeriodDoubling && e.loss).collect();
    assert_eq!(pd.len(), 1, "one period doubling along the trivial family");
    let e = pd[0];
    assert!(
        e.lo - step <= boundary && boundary <= e.hi + step,
        "PD in [{}, {}], boundary {boundary}",
        e.lo,
        e.hi
    );
    assert!(e.critical.0 < -1.0 && e.critical.1 == 0.0, "critical multiplier {:?}", e.critical);
    // the linear monodromy at the boundary has the multiplier −1
    let mut s = RefMathieuDuffing { delta: boundary, epsilon, zeta, cubic: 0.0 };
    let m = monodromy(
        &mut s,
        0.0,
        &[0.0, 0.0],
        std::f64::consts::TAU,
        1,
        &Integrator::Rk4 { steps_per_period: 2000 },
        &Limits::default(),
    )
    .unwrap();
    let mu = Multipliers::of(&m, &MultiplierOptions::default()).unwrap();
    assert!(mu.values.iter().any(|z| (z.re + 1.0).abs() < 1e-6 && z.im == 0.0), "{:?}", mu.values);
}

/// Stroboscopic points and the PPV of x over `periods` periods of the Duffing system at `omega` from `y0`.
fn rerun(omega: f64, y0: &[f64], periods: usize) -> (Vec<Vec<f64>>, f64) {
    use gearsfd::analysis::stroboscopic_points;
    use gearsfd::integrate::{Rk4, State};
    let model = DuffingFamily { force: 0.3 };
    let mut sys = model.system(omega);
    let period = model.period(omega);
    let mut rk = Rk4::with_steps_per_period(2, period, 200).unwrap();
    let mut st = State::new(0.0, y0.to_vec());
    let pts =
        stroboscopic_points(&mut sys, &mut rk, &mut st, period / 200.0, periods * 200, &Limits::default())
            .unwrap();
    let (lo, hi) =
        pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.y[0]), b.max(p.y[0])));
    let strobe = pts.iter().skip(199).step_by(200).map(|p| p.y.clone()).collect();
    (strobe, hi - lo)
}

#[test]
fn inside_a_bistable_range_both_attractors_persist_and_outside_they_merge() {
    let model = DuffingFamily { force: 0.3 };
    let up = grid(0.80, 2.20, 0.01);
    let down: Vec<f64> = up.iter().rev().copied().collect();
    let (fwd, bwd) = (sweep(&model, &up), sweep(&model, &down));
    let (f, b) = (summaries(&fwd), summaries(&bwd));
    let ev = sweep_events(Some(&f), Some(&b), &EventOptions::default());
    let r = &ev.bistable_ranges[0];
    let at = |c: &ParametrisedChain<'_, DuffingFamily>, omega: f64| {
        c.points.iter().find(|p| (p.summary.param - omega).abs() < 1e-9).unwrap().clone()
    };
    let window = settings(false).window_periods as usize;
    // inside: each attractor, re-run from its hand-over state for twice the window, stays itself
    for omega in [r.lo, 0.5 * (r.lo + r.hi), r.hi] {
        let omega = (omega * 100.0).round() / 100.0;
        let (pf, pb) = (at(&fwd, omega), at(&bwd, omega));
        let (sf, ppv_f) = rerun(omega, &pf.end_state, 2 * window);
        let (sb, ppv_b) = rerun(omega, &pb.end_state, 2 * window);
        let h = gearsfd::results::rules::hausdorff(&sf[sf.len() - 1..], &sb[sb.len() - 1..]);
        let size = pf.summary.size.max(pb.summary.size);
        println!("Ω = {omega}: PPV {ppv_f:.4} vs {ppv_b:.4}, Hausdorff {h:.4} (size {size:.3})");
        assert!(h > 1e-3 * size, "Ω = {omega}: the two attractors merged");
        assert!((ppv_f - pf.summary.ppv[0]).abs() < 1e-3 * ppv_f, "the forward attractor persists");
        assert!((ppv_b - pb.summary.ppv[0]).abs() < 1e-3 * ppv_b, "the backward attractor persists");
    }
    // outside: the forward case started from the backward state converges to the forward attractor
    for omega in [1.00, 2.00] {
        let (pf, pb) = (at(&fwd, omega), at(&bwd, omega));
        let (sf, _) = rerun(omega, &pb.end_state, 4 * window);
        let d = gearsfd::results::rules::hausdorff(&sf[sf.len() - 1..], std::slice::from_ref(&pf.end_state));
        println!("Ω = {omega}: from the backward state, distance {d:.2e} to the forward attractor");
        assert!(d < 1e-6 * pf.summary.size.max(1e-9) + 1e-9, "Ω = {omega}: {d}");
    }
}
