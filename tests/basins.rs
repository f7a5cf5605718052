//! Basins of attraction by global continuation on oscillators with known answers: the forced damped linear
//! oscillator (one attractor, the analytic steady state), the forced Duffing oscillator
//! `x'' + 2ζx' + x + βx³ = F cos Ωt` (ζ 0.05, β 1, F 0.3) in and outside its bistable band — its fractions
//! against a brute-force grid integrated by a plain RK4 loop written here — the births and deaths of its
//! two orbits at the folds of its frequency response (Ω ≈ 1.3245 and 1.7795, as refined along the family in
//! `tests/sweep_continuation.rs`), and reproducibility over thread counts.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::analysis::ClassifySettings;
use gearsfd::analysis::reference::{Duffing, StuartLandau};
use gearsfd::case::stability::{LyapunovOptions, StabilityOptions};
use gearsfd::case::{Completion, Interrupt};
use gearsfd::results::class::ClassRule;
use gearsfd::sweep::basins::{
    BasinContinuation, BasinError, BasinFamily, BasinPoint, BasinSettings, EventKind, SampleOutcome,
    SamplingBox, basins_at, continue_basins, draw_samples,
};
use gearsfd::vocab::MotionClass;
use std::f64::consts::TAU;
use std::time::Instant;

const ZETA: f64 = 0.05;
const FORCE: f64 = 0.3;
const STEPS: u32 = 100;

/// The forced oscillator with cubic stiffness `beta` over Ω, sampled in a box over (x, x').
struct Oscillator {
    beta: f64,
    bx: SamplingBox,
}

impl Oscillator {
    fn new(beta: f64, half_x: f64, half_v: f64) -> Self {
        Self { beta, bx: SamplingBox::new(vec![0.0, 0.0], vec![half_x, half_v], vec![50.0, 50.0]).unwrap() }
    }
}

impl BasinFamily for Oscillator {
    type System = Duffing;
    fn system(&self, omega: f64) -> Result<Duffing, BasinError> {
        Ok(Duffing { zeta: ZETA, beta: self.beta, force: FORCE, omega })
    }
    fn period(&self, omega: f64) -> f64 {
        TAU / omega
    }
    fn steps_per_period(&self, _: f64) -> u32 {
        STEPS
    }
    fn sampling_box(&self, _: f64) -> SamplingBox {
        self.bx.clone()
    }
    fn observed(&self) -> Vec<usize> {
        vec![0]
    }
}

fn stability(lyapunov: bool) -> StabilityOptions {
    StabilityOptions {
        lyapunov: lyapunov.then_some(LyapunovOptions {
            exponents: 2,
            settle_periods: 50,
            periods: 100,
            max_periods: 100,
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
    }
}

/// Cells and neighbourhoods of 0.05 in (x, x'); 100 consecutive recurrences (the library's default), then
/// 40 settling and 60 recorded periods.
fn settings(samples: u32, lyapunov: bool) -> BasinSettings {
    let mut s = BasinSettings::new(samples, vec![0, 1], vec![0.05, 0.05], stability(lyapunov));
    s.seed = 19;
    s.settle_iterations = 40;
    s.section_points = 60;
    s.max_iterations = 2000;
    s
}

fn at(p: &BasinPoint) -> String {
    let a: Vec<_> = p
        .attractors
        .iter()
        .map(|a| {
            format!(
                "id {} {:?} n={:?} PPV {:.4} f={:.4}±{:.4} first {:?}",
                a.id, a.class, a.period_n, a.ppv[0], a.basin.fraction, a.basin.standard_error, a.first_sample
            )
        })
        .collect();
    format!(
        "Ω = {:.4}: [{}] unresolved {} diverged {} failed {}",
        p.param,
        a.join("; "),
        p.unresolved.count,
        p.diverged.count,
        p.failed.count
    )
}

#[test]
fn the_forced_linear_oscillator_has_one_attractor_the_analytic_steady_state() {
    // x'' + 2ζx' + x = F cos Ωt: x = A cos(Ωt − φ), A = F/√((1 − Ω²)² + (2ζΩ)²), tan φ = 2ζΩ/(1 − Ω²)
    let family = Oscillator::new(0.0, 3.0, 3.0);
    let s = settings(200, true);
    let t0 = Instant::now();
    for omega in [0.8, 1.5] {
        let Completion::Done(p) = basins_at(&family, 0, omega, &[], &s, &Interrupt::never()).unwrap() else {
            unreachable!()
        };
        println!("{} ({:.2} s)", at(&p), t0.elapsed().as_secs_f64());
        assert_eq!(p.attractors.len(), 1, "{}", at(&p));
        assert_eq!((p.unresolved.count, p.diverged.count, p.failed.count), (0, 0, 0));
        let a = &p.attractors[0];
        assert_eq!(a.basin.count, 200);
        assert_eq!(a.basin.fraction, 1.0);
        assert_eq!(a.basin.standard_error, 0.0);
        assert_eq!(a.first_sample, Some(0));
        assert!(p.outcomes.iter().all(|o| *o == SampleOutcome::Attractor(0)));
        assert_eq!((a.class, a.period_n), (MotionClass::Periodic, Some(1)));
        let amp = FORCE / ((1.0 - omega * omega).powi(2) + (2.0 * ZETA * omega).powi(2)).sqrt();
        let phi = (2.0 * ZETA * omega).atan2(1.0 - omega * omega);
        let (x0, v0) = (amp * phi.cos(), amp * omega * phi.sin());
        let r = &a.representative;
        println!(
            "  steady state ({:.7}, {:.7}) vs analytic ({x0:.7}, {v0:.7}); PPV {:.6} vs {:.6}",
            r[0],
            r[1],
            a.ppv[0],
            2.0 * amp
        );
        assert!((r[0] - x0).abs() < 1e-6 && (r[1] - v0).abs() < 1e-6, "{r:?}");
        assert!((a.ppv[0] - 2.0 * amp).abs() < 1e-4 * amp, "PPV {} vs {}", a.ppv[0], 2.0 * amp);
        // λ1 = λ2 = −ζ (eigenvalues −ζ ± i√(1 − ζ²)); Floquet: |μ| = exp(−ζT)
        let l1 = a.lambda1.unwrap();
        println!(
            "  λ1 {l1:.5} vs −ζ = {}, |μ|max {:.6} vs {:.6}",
            -ZETA,
            a.max_multiplier.unwrap(),
            (-ZETA * TAU / omega).exp()
        );
        assert!((l1 + ZETA).abs() < 5e-3, "λ1 = {l1}");
        assert!((a.max_multiplier.unwrap() - (-ZETA * TAU / omega).exp()).abs() < 1e-6);
    }
}

// ---- The independent reference: a plain RK4 loop on x'' + 2ζx' + x + βx³ = F cos Ωt.

/// Steps per period of the reference (not the library's 100: another discretisation of the same flow).
const REF_STEPS: usize = 120;

/// The stroboscopic map of the Duffing oscillator by classical RK4 written out here, with cos Ωt
/// tabulated at the stage times of one period (the same in every period).
struct RefMap {
    h: f64,
    cos: Vec<f64>,
}

impl RefMap {
    fn new(omega: f64) -> Self {
        let h = TAU / omega / REF_STEPS as f64;
        Self { h, cos: (0..=2 * REF_STEPS).map(|k| (omega * 0.5 * h * k as f64).cos()).collect() }
    }

    fn f(&self, c: f64, x: f64, v: f64) -> (f64, f64) {
        (v, -2.0 * ZETA * v - x - x * x * x + FORCE * c)
    }

    fn period(&self, (mut x, mut v): (f64, f64)) -> (f64, f64) {
        let h = self.h;
        for k in 0..REF_STEPS {
            let (c0, c1, c2) = (self.cos[2 * k], self.cos[2 * k + 1], self.cos[2 * k + 2]);
            let (a1, b1) = self.f(c0, x, v);
            let (a2, b2) = self.f(c1, x + 0.5 * h * a1, v + 0.5 * h * b1);
            let (a3, b3) = self.f(c1, x + 0.5 * h * a2, v + 0.5 * h * b2);
            let (a4, b4) = self.f(c2, x + h * a3, v + h * b3);
            x += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
            v += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        }
        (x, v)
    }

    /// The distinct end points after `periods` periods from `starts` (within 1e-6).
    fn attractors(&self, starts: &[(f64, f64)], periods: usize) -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = Vec::new();
        for &s in starts {
            let mut y = s;
            for _ in 0..periods {
                y = self.period(y);
            }
            if !out.iter().any(|a| (a.0 - y.0).hypot(a.1 - y.1) < 1e-6) {
                out.push(y);
            }
        }
        out
    }

    /// The attractor (index into `fixed`) a start converges to: iterated until within 1e-3 of one of
    /// the fixed points (a ball well inside its basin: the map contracts by ≈ e^(−ζT) per period there),
    /// at most `max` periods, then the nearest.
    fn assign(&self, y0: (f64, f64), fixed: &[(f64, f64)], max: usize) -> (usize, bool) {
        let mut y = y0;
        let d = |y: (f64, f64)| fixed.iter().map(|a| (a.0 - y.0).hypot(a.1 - y.1)).collect::<Vec<_>>();
        for _ in 0..max {
            y = self.period(y);
            let dist = d(y);
            if let Some(k) = dist.iter().position(|&x| x < 1e-3) {
                return (k, true);
            }
        }
        let dist = d(y);
        ((0..fixed.len()).min_by(|&a, &b| dist[a].total_cmp(&dist[b])).unwrap(), false)
    }
}

/// Fractions of the `n × n` grid of cell centres over the box `[−hx, hx] × [−hv, hv]` per attractor, on
/// two threads (each row independent); also the number of starts not within 1e-3 after `max` periods.
fn grid_fractions(
    omega: f64,
    fixed: &[(f64, f64)],
    hx: f64,
    hv: f64,
    n: usize,
    max: usize,
) -> (Vec<f64>, usize) {
    let map = RefMap::new(omega);
    let rows: Vec<usize> = (0..n).collect();
    let counts: Vec<(Vec<usize>, usize)> = std::thread::scope(|sc| {
        let hs: Vec<_> = rows
            .chunks(n.div_ceil(2))
            .map(|chunk| {
                let map = &map;
                sc.spawn(move || {
                    let mut c = vec![0usize; fixed.len()];
                    let mut late = 0;
                    for &i in chunk {
                        let x = -hx + (i as f64 + 0.5) * 2.0 * hx / n as f64;
                        for j in 0..n {
                            let v = -hv + (j as f64 + 0.5) * 2.0 * hv / n as f64;
                            let (k, ok) = map.assign((x, v), fixed, max);
                            c[k] += 1;
                            late += usize::from(!ok);
                        }
                    }
                    (c, late)
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut total = vec![0usize; fixed.len()];
    let mut late = 0;
    for (c, l) in counts {
        for k in 0..fixed.len() {
            total[k] += c[k];
        }
        late += l;
    }
    (total.iter().map(|&c| c as f64 / (n * n) as f64).collect(), late)
}

const STARTS: [(f64, f64); 8] =
    [(0.0, 0.0), (2.0, 0.0), (-2.0, 0.0), (0.0, 2.0), (0.0, -2.0), (1.0, 1.0), (3.0, 3.0), (-3.0, 3.0)];

/// The library's attractor nearest to each reference fixed point, with the distance.
fn nearest<'a>(
    p: &'a BasinPoint,
    fixed: &[(f64, f64)],
) -> Vec<(&'a gearsfd::sweep::basins::BasinAttractor, f64)> {
    fixed
        .iter()
        .map(|f| {
            p.attractors
                .iter()
                .map(|a| (a, (a.representative[0] - f.0).hypot(a.representative[1] - f.1)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap()
        })
        .collect()
}

#[test]
fn duffing_basin_fractions_in_the_bistable_band_equal_a_brute_force_grid() {
    let (omega, half, n_grid) = (1.5, 3.0, 240);
    let family = Oscillator::new(1.0, half, half);
    let s = settings(1000, false);
    let t = Instant::now();
    let Completion::Done(p) = basins_at(&family, 0, omega, &[], &s, &Interrupt::never()).unwrap() else {
        unreachable!()
    };
    let lib_s = t.elapsed().as_secs_f64();
    println!("{}", at(&p));
    println!(
        "library: {:.2} s for {} samples, {} sample iterations ({:.1} per sample), {} classified",
        lib_s,
        p.samples,
        p.sample_iterations,
        p.sample_iterations as f64 / f64::from(p.samples),
        p.classified
    );
    // the cost of one new attractor: one sample, found by recurrence (100 + 40 + 60 periods) and classified
    let t = Instant::now();
    let mut found = 0;
    for seed in 0..20 {
        let mut one = settings(1, false);
        one.seed = seed;
        let Completion::Done(q) = basins_at(&family, 0, omega, &[], &one, &Interrupt::never()).unwrap()
        else {
            unreachable!()
        };
        found += q.classified;
    }
    println!(
        "one new attractor (recurrence, settling, recording, classification): {:.2} ms",
        1e3 * t.elapsed().as_secs_f64() / f64::from(found)
    );
    assert_eq!(found, 20);
    // the reference: its own fixed points, then the grid
    let t = Instant::now();
    let map = RefMap::new(omega);
    let fixed = map.attractors(&STARTS, 1500);
    assert_eq!(fixed.len(), 2, "two attractors at Ω = {omega}: {fixed:?}");
    let (f_ref, late) = grid_fractions(omega, &fixed, half, half, n_grid, 3000);
    println!(
        "reference {n_grid}×{n_grid} grid: {f_ref:?} at {fixed:?}, {late} starts not settled ({:.2} s)",
        t.elapsed().as_secs_f64()
    );
    assert_eq!(late, 0);
    // both attractors found, where the reference finds them, periodic with period 1
    assert_eq!(p.attractors.len(), 2, "{}", at(&p));
    assert_eq!((p.unresolved.count, p.diverged.count, p.failed.count), (0, 0, 0), "{}", at(&p));
    let pairs = nearest(&p, &fixed);
    assert_ne!(pairs[0].0.id, pairs[1].0.id);
    for ((a, d), f) in pairs.iter().zip(&f_ref) {
        let se = (f * (1.0 - f) / f64::from(p.samples)).sqrt();
        println!(
            "  id {}: at distance {d:.2e} from the reference point; fraction {:.4} ± {:.4} vs grid {f:.4} \
             (|Δ| = {:.2} standard errors)",
            a.id,
            a.basin.fraction,
            a.basin.standard_error,
            (a.basin.fraction - f).abs() / se
        );
        assert!(*d < 1e-5, "representative {:?}", a.representative);
        assert_eq!((a.class, a.period_n), (MotionClass::Periodic, Some(1)));
        assert!(3.0 * se <= 0.05, "N large enough: 3 SE = {}", 3.0 * se);
        assert!(
            (a.basin.fraction - f).abs() <= 3.0 * se,
            "fraction {} vs grid {f} ± 3 × {se}",
            a.basin.fraction
        );
        assert!(
            (a.basin.standard_error - (a.basin.fraction * (1.0 - a.basin.fraction) / 1000.0).sqrt()).abs()
                < 1e-15
        );
    }
    assert_eq!(p.attractors[0].basin.count + p.attractors[1].basin.count, 1000);
    // the large orbit is the resonant one
    assert!(pairs[1].0.ppv[0] > 3.0 * pairs[0].0.ppv[0]);
}

#[test]
fn duffing_outside_the_bistable_band_has_one_attractor() {
    let family = Oscillator::new(1.0, 3.0, 3.0);
    let s = settings(200, false);
    for omega in [1.2, 2.0] {
        let Completion::Done(p) = basins_at(&family, 0, omega, &[], &s, &Interrupt::never()).unwrap() else {
            unreachable!()
        };
        println!("{}", at(&p));
        let fixed = RefMap::new(omega).attractors(&STARTS, 1500);
        assert_eq!(fixed.len(), 1, "the reference finds one attractor at Ω = {omega}: {fixed:?}");
        assert_eq!(p.attractors.len(), 1, "{}", at(&p));
        let (a, d) = nearest(&p, &fixed)[0];
        assert!(d < 1e-5, "{:?} vs {:?}", a.representative, fixed[0]);
        assert_eq!(a.basin.count, 200);
        assert_eq!((p.unresolved.count, p.diverged.count, p.failed.count), (0, 0, 0));
    }
}

/// Ω_k = 1.212 + 0.02 k, k = 0 … 34: the folds at 1.3245 and 1.7795 fall 0.0075 and 0.0125 before the
/// next grid value, so neither value sits on a fold's ghost.
fn omega_grid() -> Vec<f64> {
    (0..35).map(|k| 1.212 + 0.02 * f64::from(k)).collect()
}

fn continuation(samples: u32, threads: usize, seed: u64, params: &[f64]) -> BasinContinuation {
    let family = Oscillator::new(1.0, 3.0, 3.0);
    let mut s = settings(samples, false);
    s.threads = threads;
    s.seed = seed;
    s.match_threshold = 0.5;
    let Completion::Done(c) = continue_basins(&family, params, &s, &Interrupt::never()).unwrap() else {
        unreachable!()
    };
    c
}

#[test]
fn duffing_ids_persist_through_the_band_the_small_orbit_is_born_and_the_large_one_dies_at_the_folds() {
    // In increasing Ω the hardening frequency response bends right: the resonant (large) orbit continues
    // from low Ω through the band and is lost at the upper fold (Ω ≈ 1.7795); the non-resonant (small)
    // orbit is created at the lower fold (Ω ≈ 1.3245) and continues to high Ω.
    let (lower_fold, upper_fold, step) = (1.3245, 1.7795, 0.02);
    let params = omega_grid();
    let t = Instant::now();
    let c = continuation(200, 2, 19, &params);
    let secs = t.elapsed().as_secs_f64();
    for p in &c.points {
        let d: Vec<_> = p.attractors.iter().map(|a| a.matched_distance).collect();
        println!("{} matched {d:?}", at(p));
    }
    let iters: u64 = c.points.iter().map(|p| p.sample_iterations + p.seed_iterations).sum();
    println!("events {:?}; {secs:.2} s, {iters} map iterations", c.events);
    assert_eq!(c.events.len(), 2, "{:?}", c.events);
    let birth = c.events.iter().find(|e| e.kind == EventKind::Birth).unwrap();
    let death = c.events.iter().find(|e| e.kind == EventKind::Death).unwrap();
    println!(
        "birth of id {} at Ω = {:.3} (fold {lower_fold}); death of id {} at Ω = {:.3} (fold {upper_fold})",
        birth.id, birth.param, death.id, death.param
    );
    assert!(birth.param > lower_fold && birth.param - lower_fold <= step, "birth at {}", birth.param);
    assert!(death.param > upper_fold && death.param - upper_fold <= step, "death at {}", death.param);
    assert!((birth.previous_param - (birth.param - step)).abs() < 1e-12);
    let (large, small) = (death.id, birth.id);
    assert_ne!(large, small);
    for p in &c.points {
        let ids: Vec<u32> = p.attractors.iter().map(|a| a.id).collect();
        let expected: Vec<u32> = match p.param {
            w if w < lower_fold => vec![large],
            w if w < upper_fold => vec![large, small],
            _ => vec![small],
        };
        let mut sorted = ids.clone();
        sorted.sort_unstable();
        let mut exp_sorted = expected.clone();
        exp_sorted.sort_unstable();
        assert_eq!(sorted, exp_sorted, "{}", at(p));
        assert_eq!(p.unresolved.count + p.diverged.count + p.failed.count, 0, "{}", at(p));
        for a in &p.attractors {
            assert_eq!((a.class, a.period_n), (MotionClass::Periodic, Some(1)), "{}", at(p));
        }
        // the large orbit is the larger one wherever both exist
        if let (Some(l), Some(s)) =
            (p.attractors.iter().find(|a| a.id == large), p.attractors.iter().find(|a| a.id == small))
        {
            assert!(l.ppv[0] > 1.5 * s.ppv[0], "{}", at(p));
        }
    }
}

#[test]
fn equal_seeds_give_equal_results_at_one_and_two_threads() {
    let params = &omega_grid()[4..9];
    let t = Instant::now();
    let one = continuation(150, 1, 7, params);
    let t1 = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let two = continuation(150, 2, 7, params);
    let t2 = t.elapsed().as_secs_f64();
    println!("1 thread {t1:.2} s, 2 threads {t2:.2} s; events {:?}", one.events);
    assert!(one.events.iter().any(|e| e.kind == EventKind::Birth), "the range holds the birth");
    assert_eq!(one, two);
    // the serialised results too (what a recording will hold)
    assert_eq!(serde_json::to_string(&one).unwrap(), serde_json::to_string(&two).unwrap());
    let back: BasinContinuation = serde_json::from_str(&serde_json::to_string(&one).unwrap()).unwrap();
    assert_eq!(back, one);
    // another seed draws other samples: the same attractors, other outcomes and fractions
    let other = continuation(150, 2, 8, params);
    assert_eq!(other.events, one.events);
    assert_ne!(
        other.points.iter().map(|p| &p.outcomes).collect::<Vec<_>>(),
        one.points.iter().map(|p| &p.outcomes).collect::<Vec<_>>()
    );
}

/// The linear oscillator whose samples must satisfy |x| ≤ 1 (a third of the box's x range).
struct Restricted(Oscillator);

impl BasinFamily for Restricted {
    type System = Duffing;
    fn system(&self, omega: f64) -> Result<Duffing, BasinError> {
        self.0.system(omega)
    }
    fn period(&self, omega: f64) -> f64 {
        self.0.period(omega)
    }
    fn steps_per_period(&self, omega: f64) -> u32 {
        self.0.steps_per_period(omega)
    }
    fn sampling_box(&self, omega: f64) -> SamplingBox {
        self.0.sampling_box(omega)
    }
    fn accept(&self, _: f64, y: &[f64]) -> bool {
        y[0].abs() <= 1.0
    }
    fn observed(&self) -> Vec<usize> {
        self.0.observed()
    }
}

#[test]
fn samples_are_uniform_in_the_box_pure_functions_of_their_index_and_rejected_draws_are_redrawn_and_counted() {
    let n = 4000u32;
    let plain = Oscillator::new(0.0, 3.0, 2.0);
    let s = settings(n, false);
    let (ys, redrawn) = draw_samples(&plain, 3, 1.5, &s).unwrap();
    assert_eq!(redrawn, 0);
    // uniform on [−h, h]: mean 0 ± 4 h/√(3N), variance h²/3 ± 4 × (h²·2/(3√5))/√N (fourth moment h⁴/5)
    for (c, h) in [(0usize, 3.0f64), (1, 2.0)] {
        let mean = ys.iter().map(|y| y[c]).sum::<f64>() / f64::from(n);
        let var = ys.iter().map(|y| (y[c] - mean).powi(2)).sum::<f64>() / f64::from(n);
        let sd_var = (h.powi(4) / 5.0 - h.powi(4) / 9.0).sqrt() / f64::from(n).sqrt();
        println!("coordinate {c}: mean {mean:.4}, variance {var:.4} vs {:.4} ± {sd_var:.4}", h * h / 3.0);
        assert!(mean.abs() < 4.0 * h / (3.0 * f64::from(n)).sqrt());
        assert!((var - h * h / 3.0).abs() < 4.0 * sd_var);
        assert!(ys.iter().all(|y| y[c].abs() <= h));
    }
    // a prefix: sample i does not depend on N; another parameter index draws other samples
    let (first, _) = draw_samples(&plain, 3, 1.5, &settings(10, false)).unwrap();
    assert_eq!(first[..], ys[..10]);
    let (other, _) = draw_samples(&plain, 4, 1.5, &settings(10, false)).unwrap();
    assert_ne!(other[0], ys[0]);
    // acceptance |x| ≤ 1 of x uniform on [−3, 3]: p = 1/3, redraws per sample geometric with mean
    // (1 − p)/p = 2 and variance (1 − p)/p² = 6
    let restricted = Restricted(Oscillator::new(0.0, 3.0, 2.0));
    let (ys, redrawn) = draw_samples(&restricted, 3, 1.5, &s).unwrap();
    let sd = (6.0 * f64::from(n)).sqrt();
    println!("redrawn {redrawn} vs {} ± {sd:.0}", 2 * n);
    assert!((redrawn as f64 - 2.0 * f64::from(n)).abs() < 4.0 * sd);
    assert!(ys.iter().all(|y| y[0].abs() <= 1.0));
    let Completion::Done(p) =
        basins_at(&restricted, 3, 1.5, &[], &settings(50, false), &Interrupt::never()).unwrap()
    else {
        unreachable!()
    };
    assert_eq!(p.redrawn, draw_samples(&restricted, 3, 1.5, &settings(50, false)).unwrap().1);
    assert!(p.redrawn > 0);
    // a rule that rejects everything is an error naming the sample and the limit
    struct Never(Oscillator);
    impl BasinFamily for Never {
        type System = Duffing;
        fn system(&self, omega: f64) -> Result<Duffing, BasinError> {
            self.0.system(omega)
        }
        fn period(&self, omega: f64) -> f64 {
            self.0.period(omega)
        }
        fn steps_per_period(&self, omega: f64) -> u32 {
            self.0.steps_per_period(omega)
        }
        fn sampling_box(&self, omega: f64) -> SamplingBox {
            self.0.sampling_box(omega)
        }
        fn accept(&self, _: f64, _: &[f64]) -> bool {
            false
        }
        fn observed(&self) -> Vec<usize> {
            vec![0]
        }
    }
    let e = draw_samples(&Never(Oscillator::new(0.0, 1.0, 1.0)), 2, 1.5, &s).unwrap_err();
    assert_eq!(e, BasinError::TooManyRedraws { param_index: 2, sample: 0, max_redraws: 1000 });
}

#[test]
fn a_budget_too_short_leaves_samples_unresolved_and_growing_ones_diverge() {
    // 20 iterations cannot hold 100 consecutive recurrences: every sample unresolved, no attractor
    let family = Oscillator::new(0.0, 3.0, 3.0);
    let mut s = settings(40, false);
    s.max_iterations = 20;
    let Completion::Done(p) = basins_at(&family, 0, 1.5, &[], &s, &Interrupt::never()).unwrap() else {
        unreachable!()
    };
    println!("{}", at(&p));
    assert!(p.attractors.is_empty());
    assert_eq!((p.unresolved.count, p.unresolved.fraction, p.unresolved.standard_error), (40, 1.0, 0.0));
    assert_eq!(p.sample_iterations, 40 * 20);
    assert!(p.outcomes.iter().all(|o| *o == SampleOutcome::Unresolved));
    // negative damping ζ = −0.05 (x'' − 0.1x' + x = F cos Ωt): amplitudes grow as e^(0.05 t) and leave the
    // escape box |x|, |x'| ≤ 50 within ln(50/3)/0.05 ≈ 56 time units ≈ 14 periods at Ω = 1.5
    struct Growing(Oscillator);
    impl BasinFamily for Growing {
        type System = Duffing;
        fn system(&self, omega: f64) -> Result<Duffing, BasinError> {
            Ok(Duffing { zeta: -ZETA, beta: 0.0, force: FORCE, omega })
        }
        fn period(&self, omega: f64) -> f64 {
            self.0.period(omega)
        }
        fn steps_per_period(&self, omega: f64) -> u32 {
            self.0.steps_per_period(omega)
        }
        fn sampling_box(&self, omega: f64) -> SamplingBox {
            self.0.sampling_box(omega)
        }
        fn observed(&self) -> Vec<usize> {
            vec![0]
        }
    }
    let Completion::Done(p) = basins_at(
        &Growing(Oscillator::new(0.0, 3.0, 3.0)),
        0,
        1.5,
        &[],
        &settings(40, false),
        &Interrupt::never(),
    )
    .unwrap() else {
        unreachable!()
    };
    println!("{}: {} iterations per sample", at(&p), p.sample_iterations as f64 / 40.0);
    assert!(p.attractors.is_empty());
    assert_eq!(p.diverged.count, 40);
    assert!(p.sample_iterations < 40 * 40, "they leave within ≈ 14–30 periods");
}

#[test]
fn settings_are_validated_with_the_field_and_its_value() {
    let family = Oscillator::new(0.0, 3.0, 3.0);
    let mut s = settings(10, false);
    s.cell_size = vec![0.05, -1.0];
    let e = basins_at(&family, 0, 1.5, &[], &s, &Interrupt::never()).unwrap_err();
    assert_eq!(e, BasinError::InvalidSetting { field: "cell_size", value: -1.0, allowed: "finite and > 0" });
    let mut s = settings(10, false);
    s.projection = vec![0, 2];
    let e = basins_at(&family, 0, 1.5, &[], &s, &Interrupt::never()).unwrap_err();
    assert!(matches!(e, BasinError::InvalidSetting { field: "projection", value: 2.0, .. }), "{e}");
    let mut s = settings(0, false);
    s.samples = 0;
    let e = basins_at(&family, 0, 1.5, &[], &s, &Interrupt::never()).unwrap_err();
    assert!(matches!(e, BasinError::InvalidSetting { field: "samples", .. }), "{e}");
    let e = SamplingBox::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![0.5, 2.0]).unwrap_err();
    assert!(matches!(e, BasinError::InvalidSetting { field: "escape", value: 0.5, .. }), "{e}");
    println!("{e}");
}

/// The Stuart–Landau oscillator `z' = (μ + iω)z − |z|²z` (μ 1, ω 1) forced by `x' += F cos Ωt`, over Ω.
struct ForcedLimitCycle {
    force: f64,
    bx: SamplingBox,
}

impl BasinFamily for ForcedLimitCycle {
    type System = StuartLandau;
    fn system(&self, omega: f64) -> Result<StuartLandau, BasinError> {
        Ok(StuartLandau { mu: 1.0, omega: 1.0, force: self.force, force_omega: omega })
    }
    fn period(&self, omega: f64) -> f64 {
        TAU / omega
    }
    fn steps_per_period(&self, _: f64) -> u32 {
        STEPS
    }
    fn sampling_box(&self, _: f64) -> SamplingBox {
        self.bx.clone()
    }
    fn observed(&self) -> Vec<usize> {
        vec![0]
    }
}

#[test]
fn a_weakly_forced_limit_cycle_at_a_golden_frequency_ratio_is_one_quasi_periodic_attractor() {
    // Unforced, the stroboscopic map rotates the circle r = √μ = 1 by 2π ω/Ω; at Ω = ω·(1 + √5)/2 the
    // rotation number is the golden mean, outside every Arnold tongue of a weak forcing (F = 0.05): the
    // section is an invariant closed curve near r = 1 and every start off the unstable origin reaches it.
    let golden = 0.5 * (1.0 + 5f64.sqrt());
    let family = ForcedLimitCycle {
        force: 0.05,
        bx: SamplingBox::new(vec![0.0, 0.0], vec![1.5, 1.5], vec![50.0, 50.0]).unwrap(),
    };
    let s = settings(300, false);
    let t = Instant::now();
    let Completion::Done(p) = basins_at(&family, 0, golden, &[], &s, &Interrupt::never()).unwrap() else {
        unreachable!()
    };
    println!(
        "{} ({:.2} s, {} iterations, {} classified)",
        at(&p),
        t.elapsed().as_secs_f64(),
        p.sample_iterations,
        p.classified
    );
    assert_eq!(p.attractors.len(), 1, "one closed curve, not one attractor per sample: {}", at(&p));
    let a = &p.attractors[0];
    assert_eq!(a.class, MotionClass::QuasiPeriodic, "{}", a.reason);
    assert_eq!(a.basin.count + p.unresolved.count, 300);
    assert!(p.unresolved.count <= 3, "{}", at(&p));
    let radii: Vec<f64> = a.section.iter().map(|y| y[0].hypot(y[1])).collect();
    let (lo, hi) = radii.iter().fold((f64::INFINITY, 0.0f64), |(l, h), r| (l.min(*r), h.max(*r)));
    println!("section: {} points, radius {lo:.4} … {hi:.4}; PPV x {:.4}", a.section.len(), a.ppv[0]);
    assert!(lo > 0.9 && hi < 1.1, "the curve lies near r = 1: {lo} … {hi}");
    assert!((a.ppv[0] - 2.0).abs() < 0.2, "PPV {}", a.ppv[0]);
}
