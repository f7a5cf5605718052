//! Pseudo-arclength continuation of periodic orbits and the bifurcations along the branches, on oscillators
//! with answers computed independently here: the Duffing oscillator's frequency response against a
//! harmonic-balance solution (Newton on its Fourier coefficients, no time integration), the Mathieu–Duffing
//! oscillator's period doubling against the boundary of the first instability tongue of the linear damped
//! Mathieu equation, its branch points against the boundaries of the second tongue, a family whose orbits
//! form a circle (folds at p = ±1, a closed loop), and a forced Stuart–Landau oscillator whose
//! Neimark–Sacker point follows from the rotating-frame equilibrium in closed form.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::TAU;

use gearsfd::analysis::branch::{
    Advance, BifurcationType, Branch, BranchPoint, BranchSettings, BranchStop, ContinuationState, Heading,
    ParameterFamily, advance, follow_branches, run_branch, start_branch,
};
use gearsfd::analysis::reference::{Duffing, MathieuDuffing};
use gearsfd::analysis::{Integrator, monodromy};
use gearsfd::integrate::{EvalError, Jacobian, Limits, OdeSystem, Rk4, State, integrate};
use nalgebra::{DMatrix, DVector};

// ---------------------------------------------------------------------------------------------------------
// Families.

/// x'' + 2ζx' + x + βx³ = F cos Ωt with ζ 0.05, β 1, F 0.3 (the sweep tests' oscillator), parameter Ω.
struct DuffingOmega;

impl ParameterFamily for DuffingOmega {
    type System = Duffing;
    fn system(&self, omega: f64) -> Duffing {
        Duffing { zeta: 0.05, beta: 1.0, force: 0.3, omega }
    }
    fn period(&self, omega: f64) -> f64 {
        TAU / omega
    }
}

struct MathieuDelta {
    epsilon: f64,
    zeta: f64,
}

impl ParameterFamily for MathieuDelta {
    type System = MathieuDuffing;
    fn system(&self, delta: f64) -> MathieuDuffing {
        MathieuDuffing { delta, epsilon: self.epsilon, zeta: self.zeta, cubic: 1.0 }
    }
    fn period(&self, _: f64) -> f64 {
        TAU
    }
}

/// `det(M − s I)` of the linear damped Mathieu equation over 2π (2000 RK4 steps): zero where a multiplier
/// equals `s`.
fn mathieu_det(delta: f64, epsilon: f64, zeta: f64, s: f64) -> f64 {
    let mut sys = MathieuDuffing { delta, epsilon, zeta, cubic: 0.0 };
    let m = monodromy(
        &mut sys,
        0.0,
        &[0.0, 0.0],
        TAU,
        1,
        &Integrator::Rk4 { steps_per_period: 2000 },
        &Limits::default(),
    )
    .unwrap();
    let (tr, det) = (m.phi[(0, 0)] + m.phi[(1, 1)], m.phi.determinant());
    s * s - s * tr + det
}

/// Bisection of `g` on `[lo, hi]` (a sign change there) to 1e-13.
fn bisect(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let glo = g(lo);
    assert!(glo * g(hi) < 0.0, "no sign change in [{lo}, {hi}]");
    while hi - lo > 1e-13 {
        let mid = 0.5 * (lo + hi);
        if g(mid) * glo > 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

/// x' = (1 − x² − p²)/10 (period 2π, unforced): its periodic orbits are the equilibria x = ±√(1 − p²), a
/// circle in (x, p) with folds at p = ±1 (multiplier e^{−0.4πx} = 1 at x = 0).
#[derive(Clone, Copy)]
struct Circle {
    p: f64,
}

impl OdeSystem for Circle {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        d[0] = 0.1 * (1.0 - y[0] * y[0] - self.p * self.p);
        Ok(())
    }
}

impl Jacobian for Circle {
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        j[0] = -0.2 * y[0];
        Ok(())
    }
}

struct CircleFamily;

impl ParameterFamily for CircleFamily {
    type System = Circle;
    fn system(&self, p: f64) -> Circle {
        Circle { p }
    }
    fn period(&self, _: f64) -> f64 {
        TAU
    }
}

// ---------------------------------------------------------------------------------------------------------
// Helpers.

/// Peak-to-peak of x over `periods` periods from `y0` at `p` (RK4, 2000 steps per period, the step ends).
fn ppv<F: ParameterFamily>(family: &F, p: f64, y0: &[f64], periods: u32) -> f64 {
    let period = family.period(p);
    let mut sys = family.system(p);
    let mut rk = Rk4::with_steps_per_period(y0.len(), period, 2000).unwrap();
    let mut st = State::new(0.0, y0.to_vec());
    let (mut lo, mut hi) = (y0[0], y0[0]);
    let mut obs = |_: &gearsfd::integrate::StepInfo, s: &State, _: &dyn gearsfd::integrate::DenseOutput| {
        lo = lo.min(s.y[0]);
        hi = hi.max(s.y[0]);
        std::ops::ControlFlow::Continue(())
    };
    integrate(&mut sys, &mut rk, &mut st, f64::from(periods) * period, &Limits::default(), &mut obs).unwrap();
    hi - lo
}

/// The state after `periods` periods from `y0` at `p` (RK4, 400 steps per period).
fn transient<F: ParameterFamily>(family: &F, p: f64, y0: &[f64], periods: u32) -> Vec<f64> {
    let period = family.period(p);
    let mut sys = family.system(p);
    let mut rk = Rk4::with_steps_per_period(y0.len(), period, 400).unwrap();
    let mut st = State::new(0.0, y0.to_vec());
    integrate(&mut sys, &mut rk, &mut st, f64::from(periods) * period, &Limits::default(), &mut ()).unwrap();
    st.y
}

fn real_above_one(p: &BranchPoint) -> usize {
    p.multipliers.iter().filter(|[re, im]| *im == 0.0 && *re > 1.0).count()
}

fn duffing_branch() -> (Branch, BranchSettings) {
    let mut settings = BranchSettings::new(0.8, 2.2, 256);
    settings.locate_tol = 1e-8;
    let state =
        start_branch(&DuffingOmega, &transient(&DuffingOmega, 0.8, &[0.0, 0.0], 200), 0.8, 1, &settings)
            .unwrap();
    let mut branch = Branch::from_state(&state, None);
    let mut st = state;
    run_branch(&DuffingOmega, &mut st, &settings, &mut branch).unwrap();
    (branch, settings)
}

// ---------------------------------------------------------------------------------------------------------
// Harmonic balance of the Duffing oscillator (the independent reference).

/// Odd harmonics 1, 3, …, 2K − 1 (K = 10 ≥ 9) and the samples per period of the alternating
/// frequency–time scheme (Cameron & Griffin, J. Appl. Mech. 56 (1989) 149): 128 > 4·19, so the cubic term's
/// projection onto the retained harmonics is exact.
const K: usize = 10;
const N: usize = 128;

/// The harmonic-balance residual of x'' + 0.1x' + x + x³ = 0.3 cos(τ + θ), τ = Ωt, for
/// x = A cos τ + Σ_{h = 3, 5, …} (a_h cos hτ + b_h sin hτ): the first harmonic's amplitude A is fixed and its
/// phase is the gauge (the forcing phase θ is an unknown instead), so the unknowns are
/// u = (a_3, b_3, …, a_19, b_19, Ω, θ) and the frequency response is Ω(A). Equations: the cosine and sine
/// coefficients of the residual for each retained harmonic.
fn hb_residual(amp: f64, u: &[f64]) -> Vec<f64> {
    let (zeta, beta, force) = (0.05, 1.0, 0.3);
    let omega = u[2 * K - 2];
    let theta = u[2 * K - 1];
    let mut c = [0.0; K];
    let mut s = [0.0; K];
    c[0] = amp;
    for i in 1..K {
        c[i] = u[2 * (i - 1)];
        s[i] = u[2 * (i - 1) + 1];
    }
    let tau = |j: usize| TAU * j as f64 / N as f64;
    let x: Vec<f64> = (0..N)
        .map(|j| {
            (0..K)
                .map(|i| {
                    let h = (2 * i + 1) as f64;
                    c[i] * (h * tau(j)).cos() + s[i] * (h * tau(j)).sin()
                })
                .sum()
        })
        .collect();
    let mut r = vec![0.0; 2 * K];
    for i in 0..K {
        let h = (2 * i + 1) as f64;
        let (mut cc, mut cs) = (0.0, 0.0);
        for (j, xj) in x.iter().enumerate() {
            let x3 = xj * xj * xj;
            cc += x3 * (h * tau(j)).cos();
            cs += x3 * (h * tau(j)).sin();
        }
        cc *= 2.0 / N as f64;
        cs *= 2.0 / N as f64;
        let lin = 1.0 - h * h * omega * omega;
        let damp = 2.0 * zeta * h * omega;
        r[2 * i] = lin * c[i] + damp * s[i] + beta * cc;
        r[2 * i + 1] = lin * s[i] - damp * c[i] + beta * cs;
    }
    r[0] -= force * theta.cos();
    r[1] += force * theta.sin();
    r
}

/// Newton on the harmonic-balance residual at amplitude `amp` from `u` (Jacobian by central differences);
/// `None` unless ‖r‖ < 1e-12 within 30 iterations.
fn hb_solve(amp: f64, mut u: Vec<f64>) -> Option<Vec<f64>> {
    let m = 2 * K;
    for _ in 0..30 {
        let r = hb_residual(amp, &u);
        if r.iter().map(|v| v * v).sum::<f64>().sqrt() < 1e-12 {
            return Some(u);
        }
        let mut jac = DMatrix::<f64>::zeros(m, m);
        for k in 0..m {
            let h = 1e-7 * u[k].abs().max(1.0);
            let (mut up, mut dn) = (u.clone(), u.clone());
            up[k] += h;
            dn[k] -= h;
            let (ru, rd) = (hb_residual(amp, &up), hb_residual(amp, &dn));
            for i in 0..m {
                jac[(i, k)] = (ru[i] - rd[i]) / (2.0 * h);
            }
        }
        let du = jac.lu().solve(&(-DVector::from_vec(r)))?;
        for (a, d) in u.iter_mut().zip(du.iter()) {
            *a += d;
        }
        if u.iter().any(|v| !v.is_finite()) {
            return None;
        }
    }
    None
}

/// The harmonic-balance folds of the frequency response, (upper, lower): the extrema of Ω(A) on the side of
/// the backbone with the larger Ω, found by marching in A and golden-section search.
fn hb_folds() -> (f64, f64) {
    // single-harmonic start at A = 0.15 on the high-frequency side: (κ − Ω²)² + (2ζΩ)² = (F/A)²
    let amp0: f64 = 0.15;
    let kappa = 1.0 + 0.75 * amp0 * amp0;
    let q = (0.3 / amp0).powi(2);
    let b = 2.0 * kappa - 0.01;
    let w2 = 0.5 * (b + (b * b - 4.0 * (kappa * kappa - q)).sqrt());
    let w = w2.sqrt();
    let theta = (0.1 * w * amp0).atan2(amp0 * (kappa - w2));
    let mut u = vec![0.0; 2 * K];
    u[2 * K - 2] = w;
    u[2 * K - 1] = theta;
    let mut samples: Vec<(f64, f64, Vec<f64>)> = Vec::new();
    let (mut amp, mut h) = (amp0, 0.01);
    while h > 1e-7 {
        match hb_solve(amp, u.clone()) {
            Some(sol) => {
                samples.push((amp, sol[2 * K - 2], sol.clone()));
                u = sol;
                amp += h;
            }
            None => {
                amp -= h;
                h *= 0.5;
                amp += h;
            }
        }
    }
    let omegas: Vec<f64> = samples.iter().map(|s| s.1).collect();
    let imin =
        (1..omegas.len() - 1).find(|&i| omegas[i] < omegas[i - 1] && omegas[i] <= omegas[i + 1]).unwrap();
    let imax =
        (imin + 1..omegas.len() - 1).find(|&i| omegas[i] > omegas[i - 1] && omegas[i] >= omegas[i + 1]);
    let imax = imax.expect("Ω(A) has a maximum before the two sides meet");
    let golden = |i: usize, sign: f64| {
        let (mut lo, mut hi) = (samples[i - 1].0, samples[i + 1].0);
        let guess = samples[i].2.clone();
        let f = |a: f64| sign * hb_solve(a, guess.clone()).unwrap()[2 * K - 2];
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (f(x1), f(x2));
        while hi - lo > 1e-9 {
            if f1 > f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - g * (hi - lo);
                f1 = f(x1);
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + g * (hi - lo);
                f2 = f(x2);
            }
        }
        sign * f(0.5 * (lo + hi))
    };
    let lower = golden(imin, -1.0);
    let upper = golden(imax, 1.0);
    (upper, lower)
}

// ---------------------------------------------------------------------------------------------------------
// Tests.

#[test]
fn duffing_frequency_response_through_both_folds_matches_harmonic_balance() {
    let (upper_hb, lower_hb) = hb_folds();
    println!("harmonic balance (10 odd harmonics): folds at Ω = {upper_hb:.9} and {lower_hb:.9}");
    assert!((upper_hb - 1.77972).abs() < 5e-4 && (lower_hb - 1.32424).abs() < 5e-4);
    let (branch, settings) = duffing_branch();
    let iters: u32 = branch.points.iter().map(|p| p.iterations).sum();
    println!(
        "{} points, {} Newton iterations, stop {:?}, bifurcations {:?}",
        branch.points.len(),
        iters,
        branch.stop,
        branch
            .bifurcations
            .iter()
            .map(|b| (b.kind, b.p, b.tolerance, b.critical.clone()))
            .collect::<Vec<_>>()
    );
    assert_eq!(branch.stop, BranchStop::RangeEnd);
    assert_eq!(branch.points.last().unwrap().p, settings.hi);
    let kinds: Vec<_> = branch.bifurcations.iter().map(|b| b.kind).collect();
    assert_eq!(kinds, [BifurcationType::Fold, BifurcationType::Fold], "two folds and nothing else");
    let (f1, f2) = (&branch.bifurcations[0], &branch.bifurcations[1]);
    println!(
        "fold Ω found {:.9} vs HB {upper_hb:.9} (Δ {:.1e}); {:.9} vs HB {lower_hb:.9} (Δ {:.1e})",
        f1.p,
        f1.p - upper_hb,
        f2.p,
        f2.p - lower_hb
    );
    assert!((f1.p - upper_hb).abs() < 5e-4 && (f2.p - lower_hb).abs() < 5e-4);
    // what the two independent formulations actually share: RK4 at 256 steps per period against 19 harmonics
    assert!((f1.p - upper_hb).abs() < 1e-6 && (f2.p - lower_hb).abs() < 1e-6);
    // the test function and dp/ds change sign at each fold; the critical multiplier is +1
    for f in [f1, f2] {
        let (a, b) = (&branch.points[f.after], &branch.points[f.after + 1]);
        assert!(
            a.tests.plus_one * b.tests.plus_one < 0.0,
            "ψ_+1 {} → {}",
            a.tests.plus_one,
            b.tests.plus_one
        );
        assert!(a.dp_ds() * b.dp_ds() < 0.0, "dp/ds {} → {}", a.dp_ds(), b.dp_ds());
        assert!(f.located && f.tolerance <= settings.locate_tol);
        let [re, im] = f.critical[0];
        assert!((re - 1.0).abs() < 1e-5 && im == 0.0, "critical μ = {re} + {im}i");
    }
    // stable outside the folds, one real multiplier > 1 on the middle branch
    for (i, p) in branch.points.iter().enumerate() {
        if i <= f1.after || i > f2.after {
            assert!(p.stable, "point {i} at Ω = {} should be stable: {:?}", p.p, p.multipliers);
        } else {
            assert!(!p.stable && real_above_one(p) == 1, "point {i} at Ω = {}: {:?}", p.p, p.multipliers);
        }
    }
    // amplitude on the stable parts equals a long transient's: from rest below and above the bistable range,
    // from a perturbed orbit on the upper branch inside it
    let pick = |target: f64, range: std::ops::Range<usize>| {
        range
            .min_by(|&i, &j| {
                (branch.points[i].p - target).abs().total_cmp(&(branch.points[j].p - target).abs())
            })
            .unwrap()
    };
    let n = branch.points.len();
    for (i, from_rest) in
        [(pick(1.0, 0..f1.after), true), (pick(1.6, 0..f1.after), false), (pick(2.0, f2.after + 1..n), true)]
    {
        let pt = &branch.points[i];
        let start = if from_rest { vec![0.0, 0.0] } else { pt.y0.iter().map(|v| 1.1 * v).collect() };
        let settled = transient(&DuffingOmega, pt.p, &start, 600);
        let (a_branch, a_sim) = (ppv(&DuffingOmega, pt.p, &pt.y0, 1), ppv(&DuffingOmega, pt.p, &settled, 1));
        println!("Ω = {:.5}: PPV branch {a_branch:.8}, transient {a_sim:.8}", pt.p);
        assert!((a_branch - a_sim).abs() < 1e-6 * a_branch, "Ω = {}: {a_branch} vs {a_sim}", pt.p);
    }
}

#[test]
fn mathieu_duffing_period_doubling_at_the_tongue_boundary_and_its_period_two_branch() {
    let (epsilon, zeta) = (0.2, 0.01);
    let boundary = bisect(|d| mathieu_det(d, epsilon, zeta, -1.0), 0.25, 0.5);
    println!("first tongue's upper boundary (μ = −1 of the linear equation): δ* = {boundary:.8}");
    assert!((boundary - 0.34424).abs() < 5e-6);
    let family = MathieuDelta { epsilon, zeta };
    let mut settings = BranchSettings::new(0.25, 0.45, 200);
    settings.heading = Heading::Decreasing;
    settings.max_doublings = 1;
    settings.locate_tol = 1e-8;
    let state = start_branch(&family, &[0.0, 0.0], 0.45, 1, &settings).unwrap();
    let branches = follow_branches(&family, state, &settings).unwrap();
    let trivial = &branches[0];
    println!(
        "trivial branch: {} points, stop {:?}, bifurcations {:?}",
        trivial.points.len(),
        trivial.stop,
        trivial.bifurcations.iter().map(|b| (b.kind, b.p, b.tolerance)).collect::<Vec<_>>()
    );
    assert!(trivial.points.iter().all(|p| p.y0 == [0.0, 0.0]), "the trivial orbit stays trivial");
    assert_eq!(trivial.bifurcations.len(), 1);
    let pd = &trivial.bifurcations[0];
    assert_eq!(pd.kind, BifurcationType::PeriodDoubling);
    println!(
        "period doubling at δ = {:.9} (located to {:.1e}), tongue boundary {boundary:.9} (Δ {:.1e})",
        pd.p,
        pd.tolerance,
        pd.p - boundary
    );
    // the documented tolerance: locate_tol, plus RK4 at 200 steps against 2000 (≈ 1e-8 here)
    assert!((pd.p - boundary).abs() < 1e-7, "{} vs {boundary}", pd.p);
    assert!((pd.critical[0][0] + 1.0).abs() < 1e-5 && pd.critical[0][1] == 0.0);
    // the period-2 branch: switched on there, stable just past it, with amplitude growing from zero
    assert_eq!(branches.len(), 2, "one period-2 branch");
    let two = &branches[1];
    assert_eq!(two.n, 2);
    assert_eq!(two.origin.map(|o| (o.branch, o.bifurcation)), Some((0, 0)));
    println!(
        "period-2 branch: {} points from δ = {:.6} to {:.6}, stop {:?}, bifurcations {:?}",
        two.points.len(),
        two.points[0].p,
        two.points.last().unwrap().p,
        two.stop,
        two.bifurcations.iter().map(|b| (b.kind, b.p)).collect::<Vec<_>>()
    );
    let first = &two.points[0];
    // started at amplitude ≈ switch_amplitude: δ* − δ = O(a²) = 3a²/4 to first order (averaging)
    assert!((first.p - pd.p).abs() < 1e-3, "starts next to the doubling: {}", first.p);
    let past: Vec<&BranchPoint> =
        two.points.iter().filter(|p| p.p < boundary && p.p > boundary - 0.02).collect();
    assert!(past.len() >= 3, "{} points within 0.02 past the doubling", past.len());
    assert!(past.iter().all(|p| p.stable), "stable just past the doubling");
    // a genuine period-2 orbit, the attractor a long transient from near rest settles on
    let pt = past.last().unwrap();
    let one_period = transient(&family, pt.p, &pt.y0, 1);
    let gap = ((one_period[0] - pt.y0[0]).powi(2) + (one_period[1] - pt.y0[1]).powi(2)).sqrt();
    assert!(gap > 1e-2, "φ_T(y0) − y0 = {gap}: not period 1");
    let settled = transient(&family, pt.p, &[1e-3, 0.0], 6000);
    let (a_branch, a_sim) = (ppv(&family, pt.p, &pt.y0, 2), ppv(&family, pt.p, &settled, 2));
    println!("δ = {:.6}: PPV branch {a_branch:.8}, transient from near rest {a_sim:.8}", pt.p);
    assert!((a_branch - a_sim).abs() < 1e-6 * a_branch);
}

#[test]
fn symmetric_pitchforks_of_the_trivial_orbit_are_branch_points_not_folds() {
    // the second tongue of the damped Mathieu equation: the trivial orbit of x'' + 2ζx' + (δ + ε cos t)x + x³
    // = 0 (symmetric under x → −x) loses and regains stability through μ = +1 without the branch turning
    let (epsilon, zeta) = (0.8, 0.01);
    let g = |d: f64| mathieu_det(d, epsilon, zeta, 1.0);
    let grid: Vec<f64> = (0..=80).map(|k| 0.8 + 0.01 * f64::from(k)).collect();
    let references: Vec<f64> =
        grid.windows(2).filter(|w| g(w[0]) * g(w[1]) < 0.0).map(|w| bisect(g, w[0], w[1])).collect();
    println!("second tongue (μ = +1 of the linear equation): δ = {references:?}");
    assert_eq!(references.len(), 2);
    let family = MathieuDelta { epsilon, zeta };
    let mut settings = BranchSettings::new(0.8, 1.6, 200);
    settings.locate_tol = 1e-8;
    let mut state = start_branch(&family, &[0.0, 0.0], 0.8, 1, &settings).unwrap();
    let mut branch = Branch::from_state(&state, None);
    run_branch(&family, &mut state, &settings, &mut branch).unwrap();
    println!(
        "{} points, stop {:?}, bifurcations {:?}",
        branch.points.len(),
        branch.stop,
        branch.bifurcations.iter().map(|b| (b.kind, b.p, b.critical.clone())).collect::<Vec<_>>()
    );
    assert_eq!(branch.stop, BranchStop::RangeEnd);
    let kinds: Vec<_> = branch.bifurcations.iter().map(|b| b.kind).collect();
    assert_eq!(kinds, [BifurcationType::BranchPoint, BifurcationType::BranchPoint]);
    for (b, r) in branch.bifurcations.iter().zip(&references) {
        println!("branch point at δ = {:.8} vs {r:.8}", b.p);
        assert!((b.p - r).abs() < 1e-7, "{} vs {r}", b.p);
        assert!((b.critical[0][0] - 1.0).abs() < 1e-5 && b.critical[0][1] == 0.0);
        // the branch does not turn: dp/ds = 1 on both sides
        let (a, c) = (&branch.points[b.after], &branch.points[b.after + 1]);
        assert!(a.dp_ds() > 0.999 && c.dp_ds() > 0.999);
        assert!(a.tests.plus_one * c.tests.plus_one < 0.0);
    }
    // unstable between the two, stable outside
    let (b1, b2) = (branch.bifurcations[0].p, branch.bifurcations[1].p);
    for p in &branch.points {
        assert_eq!(p.stable, !(b1..b2).contains(&p.p), "δ = {}: {:?}", p.p, p.multipliers);
    }
}

#[test]
fn continuing_from_a_saved_state_reproduces_the_uninterrupted_branch() {
    let (full, settings) = duffing_branch();
    let mut state =
        start_branch(&DuffingOmega, &transient(&DuffingOmega, 0.8, &[0.0, 0.0], 200), 0.8, 1, &settings)
            .unwrap();
    let mut resumed = Branch::from_state(&state, None);
    // interrupt before the first fold, save the state as JSON, continue from the parsed copy
    let mut saved = String::new();
    for _ in 0..12 {
        match advance(&DuffingOmega, &mut state, &settings).unwrap() {
            Advance::Accepted { point, bifurcations } => {
                resumed.points.push(point);
                resumed.bifurcations.extend(bifurcations);
            }
            Advance::Stopped(s) => panic!("stopped early: {s:?}"),
        }
        saved = serde_json::to_string(&state).unwrap();
    }
    assert!(resumed.bifurcations.is_empty(), "interrupted before the folds");
    drop(state);
    let mut restored: ContinuationState = serde_json::from_str(&saved).unwrap();
    run_branch(&DuffingOmega, &mut restored, &settings, &mut resumed).unwrap();
    println!(
        "{} points, {} bifurcations, resumed after 12 steps",
        resumed.points.len(),
        resumed.bifurcations.len()
    );
    assert_eq!(resumed.bifurcations.len(), 2);
    assert_eq!(resumed, full, "bit for bit");
    assert_eq!(serde_json::to_string(&resumed).unwrap(), serde_json::to_string(&full).unwrap());
}

#[test]
fn a_circle_of_orbits_closes_on_itself_with_folds_at_plus_and_minus_one() {
    let mut settings = BranchSettings::new(-2.0, 2.0, 64);
    settings.locate_tol = 1e-9;
    let mut state = start_branch(&CircleFamily, &[1.0], 0.0, 1, &settings).unwrap();
    let mut branch = Branch::from_state(&state, None);
    run_branch(&CircleFamily, &mut state, &settings, &mut branch).unwrap();
    let iters: u32 = branch.points.iter().map(|p| p.iterations).sum();
    println!("{iters} Newton iterations");
    println!(
        "{} points, stop {:?}, length {:.6}, folds {:?}",
        branch.points.len(),
        branch.stop,
        branch.points.last().unwrap().s,
        branch.bifurcations.iter().map(|b| (b.kind, b.p, b.y0[0])).collect::<Vec<_>>()
    );
    assert_eq!(branch.stop, BranchStop::ClosedLoop);
    let kinds: Vec<_> = branch.bifurcations.iter().map(|b| (b.kind, b.p.signum())).collect();
    assert_eq!(kinds, [(BifurcationType::Fold, 1.0), (BifurcationType::Fold, -1.0)]);
    for b in &branch.bifurcations {
        assert!((b.p.abs() - 1.0).abs() < 1e-9, "fold at p = {}", b.p);
        assert!(b.y0[0].abs() < 1e-4, "fold at x = {}", b.y0[0]);
    }
    // every point on the circle; stable exactly where x > 0; μ = e^{−0.4πx} as RK4 gives it, the growth
    // factor R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 of z = −0.2x·2π/64 to the power 64
    for p in &branch.points {
        assert!((p.y0[0] * p.y0[0] + p.p * p.p - 1.0).abs() < 1e-7, "({}, {})", p.y0[0], p.p);
        if p.y0[0].abs() > 1e-3 {
            assert_eq!(p.stable, p.y0[0] > 0.0);
        }
        let z = -0.2 * p.y0[0] * TAU / 64.0;
        let mu = (1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0).powi(64);
        assert!((p.multipliers[0][0] - mu).abs() < 1e-9 * mu.max(1.0), "{} vs {mu}", p.multipliers[0][0]);
    }
    // a full turn: the length of the secants is close to the circumference in the arclength norm
    // (an ellipse with semi-axes 1 in p and (HI − LO)/1 = 4 in x, Ramanujan's approximation)
    let (a, b) = (4.0f64, 1.0f64);
    let h = ((a - b) / (a + b)).powi(2);
    let ellipse = std::f64::consts::PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()));
    let length = branch.points.last().unwrap().s;
    println!("arclength {length:.5} vs ellipse circumference {ellipse:.5}");
    assert!((length - ellipse).abs() < 0.02 * ellipse);
}

/// z' = (μ + iω)z − |z|²z + F e^{iΩt} (μ 1, ω 1, F 0.6) in real form, parameter Ω. In the rotating frame
/// w = z e^{−iΩt}, w' = (μ + iν)w − |w|²w + F with ν = ω − Ω is autonomous: its equilibria are the
/// period-2π/Ω orbits, and since e^{iΩT} = 1 their monodromy is exp(J_w T). J_w has the eigenvalues
/// μ − 2ρ ± √(ρ² − ν²), ρ = |w|²; they cross the imaginary axis as a complex pair at ρ = μ/2 where the
/// equilibrium condition ρ((μ − ρ)² + ν²) = F² gives ν² = 2F²/μ − μ²/4 = 0.47: a Neimark–Sacker point at
/// Ω = 1 + √0.47, with multipliers exp(±i√(ν² − ρ²) T). For ν² > 1/3 the equilibrium is unique (no folds).
#[derive(Clone, Copy)]
struct RotatingForcedStuartLandau {
    omega_f: f64,
}

impl OdeSystem for RotatingForcedStuartLandau {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        let r2 = y[0] * y[0] + y[1] * y[1];
        let (s, c) = (self.omega_f * t).sin_cos();
        d[0] = y[0] - y[1] - r2 * y[0] + 0.6 * c;
        d[1] = y[0] + y[1] - r2 * y[1] + 0.6 * s;
        Ok(())
    }
}

impl Jacobian for RotatingForcedStuartLandau {
    fn jacobian(&mut self, _t: f64, y: &[f64], j: &mut [f64]) -> Result<(), EvalError> {
        let (x, v) = (y[0], y[1]);
        j.copy_from_slice(&[
            1.0 - 3.0 * x * x - v * v,
            -1.0 - 2.0 * x * v,
            1.0 - 2.0 * x * v,
            1.0 - x * x - 3.0 * v * v,
        ]);
        Ok(())
    }
}

struct StuartLandauOmega;

impl ParameterFamily for StuartLandauOmega {
    type System = RotatingForcedStuartLandau;
    fn system(&self, omega_f: f64) -> RotatingForcedStuartLandau {
        RotatingForcedStuartLandau { omega_f }
    }
    fn period(&self, omega_f: f64) -> f64 {
        TAU / omega_f
    }
}

#[test]
fn the_entrained_orbit_of_a_forced_stuart_landau_oscillator_loses_stability_at_the_closed_form_neimark_sacker_point()
 {
    let (nu2, rho) = (0.47f64, 0.5f64);
    let omega_ns = 1.0 + nu2.sqrt();
    let angle = (nu2 - rho * rho).sqrt() * TAU / omega_ns;
    let mut settings = BranchSettings::new(1.6, 2.2, 256);
    settings.locate_tol = 1e-9;
    let y = transient(&StuartLandauOmega, 1.6, &[1.0, 0.0], 100);
    let mut state = start_branch(&StuartLandauOmega, &y, 1.6, 1, &settings).unwrap();
    let mut branch = Branch::from_state(&state, None);
    run_branch(&StuartLandauOmega, &mut state, &settings, &mut branch).unwrap();
    println!(
        "{} points, stop {:?}, bifurcations {:?}",
        branch.points.len(),
        branch.stop,
        branch.bifurcations.iter().map(|b| (b.kind, b.p, b.critical.clone())).collect::<Vec<_>>()
    );
    assert_eq!(branch.stop, BranchStop::RangeEnd);
    let kinds: Vec<_> = branch.bifurcations.iter().map(|b| b.kind).collect();
    assert_eq!(kinds, [BifurcationType::NeimarkSacker]);
    let ns = &branch.bifurcations[0];
    let [re, im] = ns.critical[0];
    let (modulus, arg) = (re.hypot(im), im.atan2(re));
    println!(
        "Neimark–Sacker at Ω = {:.9} vs 1 + √0.47 = {omega_ns:.9} (Δ {:.1e}); |μ| = {modulus:.9}, arg μ = {arg:.7} vs {angle:.7}",
        ns.p,
        ns.p - omega_ns
    );
    assert!((ns.p - omega_ns).abs() < 1e-6, "{} vs {omega_ns}", ns.p);
    assert!((modulus - 1.0).abs() < 1e-6 && (arg - angle).abs() < 1e-5);
    assert_eq!(ns.critical[1], [re, -im], "the pair");
    // a complex eigenvector, unit length
    let len: f64 = ns.eigenvector_re.iter().chain(&ns.eigenvector_im).map(|v| v * v).sum::<f64>().sqrt();
    assert!((len - 1.0).abs() < 1e-12 && ns.eigenvector_im.iter().any(|v| v.abs() > 1e-3));
    // stable before it, a complex pair outside the unit circle after it; the orbit is on the circle |z|² = ρ(Ω)
    for p in &branch.points {
        assert_eq!(p.stable, p.p < ns.p, "Ω = {}: {:?}", p.p, p.multipliers);
        let r2 = p.y0[0] * p.y0[0] + p.y0[1] * p.y0[1];
        let nu = 1.0 - p.p;
        assert!((r2 * ((1.0 - r2).powi(2) + nu * nu) - 0.36).abs() < 1e-6, "Ω = {}: ρ = {r2}", p.p);
    }
}
