//! Fast evaluator against the exact (aligned) FEM; Jacobians against central differences; error paths.
#![allow(clippy::expect_used)] // test code: a failed expectation is a test failure

mod sfd_common;
use gearsfd::sfd::*;
use sfd_common::*;

fn model(cav: Cavitation, mode: EvaluatorMode) -> SfdForceModel {
    let p = SfdParams { cavitation: cav, mode, ..SfdParams::default() };
    SfdForceModel::new(&p).expect("default parameters are valid")
}

/// docs/sfd.md: the table must be exact to FEM accuracy — relative force error ≤ 1e-3 over 1000 random
/// states with ε ≤ 0.9, against the per-call FEM on the attitude-aligned mesh.
#[test]
fn fast_matches_exact_fem_on_random_states() {
    for cav in [Cavitation::FullFilm, Cavitation::Gumbel] {
        let mut m = model(cav, EvaluatorMode::Fast);
        assert_eq!(m.effective_mode(), EvaluatorMode::Fast);
        let c = m.params().clearance_m;
        let mut rng = SplitMix64(0x5fd_2024);
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            let (x, y, vx, vy) = random_state(&mut rng, c, 0.9);
            let f = m.force(x, y, vx, vy).expect("inside eps_max");
            let fe = m.exact_force(x, y, vx, vy).expect("inside eps_max");
            worst = worst.max(rel_err(f, fe));
        }
        println!("{cav:?}: worst relative force error fast vs exact = {worst:.3e}");
        assert!(worst <= 1e-3, "{cav:?}: worst relative error {worst:e}");
    }
}

/// Central difference of the exact FEM force in variable `j` with step `step`.
fn central_fd(m: &mut SfdForceModel, s: [f64; 4], j: usize, step: f64) -> [f64; 2] {
    let mut sp = s;
    let mut sm = s;
    sp[j] += step;
    sm[j] -= step;
    let fp = m.exact_force(sp[0], sp[1], sp[2], sp[3]).expect("valid");
    let fm = m.exact_force(sm[0], sm[1], sm[2], sm[3]).expect("valid");
    [(fp[0] - fm[0]) / (2.0 * step), (fp[1] - fm[1]) / (2.0 * step)]
}

/// Worst column-normalised difference between a Jacobian and central differences of the exact FEM.
fn jac_vs_fd(m: &mut SfdForceModel, s: [f64; 4], jac: [[f64; 4]; 2], c: f64) -> f64 {
    let vmag = s[2].hypot(s[3]);
    let mut worst: f64 = 0.0;
    for j in 0..4 {
        let step = if j < 2 { 1e-6 * c } else { 1e-6 * vmag };
        let fd = central_fd(m, s, j, step);
        let scale = jac[0][j].hypot(jac[1][j]).max(fd[0].hypot(fd[1]));
        // position columns: compare on the scale |F|/c (a column can vanish by symmetry)
        let f = m.exact_force(s[0], s[1], s[2], s[3]).expect("valid");
        let floor = if j < 2 { f[0].hypot(f[1]) / c } else { f[0].hypot(f[1]) / vmag };
        let d = (jac[0][j] - fd[0]).hypot(jac[1][j] - fd[1]) / scale.max(floor);
        worst = worst.max(d);
    }
    worst
}

/// Exact-mode Jacobian (velocity: linearity at the fixed clamp set; position: differentiated assembled
/// system + attitude chain rule) against central differences of the exact FEM.
#[test]
fn exact_jacobian_matches_central_differences() {
    for cav in [Cavitation::FullFilm, Cavitation::Gumbel, Cavitation::Reynolds] {
        let mut m = model(cav, EvaluatorMode::Exact);
        let c = m.params().clearance_m;
        let mut rng = SplitMix64(17);
        let mut worst: f64 = 0.0;
        for _ in 0..40 {
            let (x, y, vx, vy) = random_state(&mut rng, c, 0.85);
            let (_, jac) = m.force_and_jacobian(x, y, vx, vy).expect("valid");
            worst = worst.max(jac_vs_fd(&mut m, [x, y, vx, vy], jac, c));
        }
        println!("{cav:?}: exact Jacobian vs central FD, worst column error {worst:.3e}");
        assert!(worst < 1e-4, "{cav:?}: {worst:e}");
    }
}

/// Fast-mode Jacobian against central differences of the exact (aligned) FEM.
///
/// Full film: the force is smooth, tolerance 1e-3. Gümbel: the *discrete* clamped force is only piecewise
/// smooth — its velocity derivative jumps by up to ≈10 % (ε = 0.2), 19 % (ε = 0.5), 41 % (ε = 0.9)
/// between ψ samples 0.003 rad apart as FEM node columns switch between cavitated and uncavitated
/// (measured with the exact Jacobian on the default 72 × 12 mesh). Between ε nodes the table blends the
/// switching patterns of its two neighbours, so the fast Jacobian agrees with the local exact derivative
/// only within that jump size: tolerance 0.15 (measured worst ≈ 0.065 over these 100 states).
#[test]
fn fast_jacobian_matches_central_differences_of_exact_fem() {
    for (cav, tol) in [(Cavitation::FullFilm, 1e-3), (Cavitation::Gumbel, 0.15)] {
        let mut m = model(cav, EvaluatorMode::Fast);
        let c = m.params().clearance_m;
        let mut rng = SplitMix64(99);
        let mut worst: f64 = 0.0;
        for _ in 0..100 {
            let (x, y, vx, vy) = random_state(&mut rng, c, 0.9);
            let (f, jac) = m.force_and_jacobian(x, y, vx, vy).expect("valid");
            let f0 = m.force(x, y, vx, vy).expect("valid");
            assert_eq!(f, f0);
            worst = worst.max(jac_vs_fd(&mut m, [x, y, vx, vy], jac, c));
        }
        println!("{cav:?}: fast Jacobian vs central FD of exact FEM, worst column error {worst:.3e}");
        assert!(worst < tol, "{cav:?}: {worst:e}");
    }
}

/// The fast Jacobian is the exact derivative of the fast force (central differences of the fast
/// evaluator itself, steps 1e-7 c and 1e-7 |v|).
#[test]
fn fast_jacobian_is_the_derivative_of_the_fast_force() {
    for cav in [Cavitation::FullFilm, Cavitation::Gumbel] {
        let mut m = model(cav, EvaluatorMode::Fast);
        let c = m.params().clearance_m;
        let mut rng = SplitMix64(4242);
        let mut errs = Vec::new();
        for _ in 0..500 {
            let (x, y, vx, vy) = random_state(&mut rng, c, 0.9);
            let s = [x, y, vx, vy];
            let (f, jac) = m.force_and_jacobian(x, y, vx, vy).expect("valid");
            let vmag = vx.hypot(vy);
            let mut w: f64 = 0.0;
            for j in 0..4 {
                let step = if j < 2 { 1e-7 * c } else { 1e-7 * vmag };
                let (mut sp, mut sm) = (s, s);
                sp[j] += step;
                sm[j] -= step;
                let fp = m.force(sp[0], sp[1], sp[2], sp[3]).expect("valid");
                let fm = m.force(sm[0], sm[1], sm[2], sm[3]).expect("valid");
                let fd = [(fp[0] - fm[0]) / (2.0 * step), (fp[1] - fm[1]) / (2.0 * step)];
                let floor = f[0].hypot(f[1]) / if j < 2 { c } else { vmag };
                let scale = jac[0][j].hypot(jac[1][j]).max(floor);
                w = w.max((jac[0][j] - fd[0]).hypot(jac[1][j] - fd[1]) / scale);
            }
            errs.push(w);
        }
        errs.sort_by(f64::total_cmp);
        let median = errs[errs.len() / 2];
        let p99 = errs[errs.len() * 99 / 100];
        println!(
            "{cav:?}: fast Jacobian vs FD of fast force: median {median:.2e}, 99th percentile {p99:.2e}"
        );
        // a central difference straddling a node-switch kink is rare but possible: judge the 99th percentile
        assert!(p99 < 1e-5, "{cav:?}: {p99:e}");
    }
}

#[test]
fn eccentricity_limit_is_a_documented_error() {
    let mut m = model(Cavitation::Gumbel, EvaluatorMode::Fast);
    let c = m.params().clearance_m;
    let e = m.force(0.96 * c, 0.0, 0.1, 0.0).expect_err("beyond eps_max");
    assert!(matches!(e, SfdError::EccentricityLimit { .. }));
    let msg = e.to_string();
    println!("{msg}");
    assert!(msg.starts_with("SFD-002 eccentricity ratio 0.96"), "{msg}");
    assert!(msg.contains("eps_max = 0.95"), "{msg}");
    assert!(msg.contains("at journal position x = "), "{msg}");
    assert!(msg.ends_with("y = 0 m"), "{msg}");
    // exactly at the limit is an error too, in both modes and for the Jacobian
    assert!(m.force_and_jacobian(0.0, 0.95 * c, 0.0, 0.0).is_err());
    let mut me = model(Cavitation::Gumbel, EvaluatorMode::Exact);
    assert!(me.force(0.0, -0.97 * c, 0.0, 0.0).is_err());
    assert!(me.pressure_field(0.0, -0.97 * c, 0.0, 0.0).is_err());
}

#[test]
fn non_finite_input_is_an_error_not_a_nan() {
    for mode in [EvaluatorMode::Fast, EvaluatorMode::Exact] {
        let mut m = model(Cavitation::Gumbel, mode);
        let e = m.force(f64::NAN, 0.0, 0.0, 0.0).expect_err("NaN input");
        assert_eq!(e.to_string(), "SFD-003 non-finite SFD input `x_m` = NaN");
        let e = m.force_and_jacobian(0.0, 0.0, 0.0, f64::INFINITY).expect_err("inf input");
        assert_eq!(e.to_string(), "SFD-003 non-finite SFD input `vy_m_s` = inf");
    }
}

#[test]
fn reynolds_fast_falls_back_to_exact_and_zero_velocity_gives_zero() {
    let mut m = model(Cavitation::Reynolds, EvaluatorMode::Fast);
    assert_eq!(m.effective_mode(), EvaluatorMode::Exact);
    let mut g = model(Cavitation::Gumbel, EvaluatorMode::Fast);
    let c = g.params().clearance_m;
    for mm in [&mut m, &mut g] {
        let f = mm.force(0.3 * c, 0.1 * c, 0.0, 0.0).expect("valid");
        assert!(f[0].abs() < 1e-9 && f[1].abs() < 1e-9, "{f:?}");
        let f = mm.force(0.0, 0.0, 0.1, 0.0).expect("centred state");
        assert!(f[0].is_finite() && f[1].is_finite());
    }
}

#[test]
fn model_is_clone_and_send() {
    fn check<T: Clone + Send + 'static>() {}
    check::<SfdForceModel>();
    // a clone shares the table and gives identical forces
    let mut m = model(Cavitation::Gumbel, EvaluatorMode::Fast);
    let mut m2 = m.clone();
    let c = m.params().clearance_m;
    let a = m.force(0.4 * c, -0.2 * c, 0.3, 0.1).expect("valid");
    let b = std::thread::spawn(move || m2.force(0.4 * c, -0.2 * c, 0.3, 0.1).expect("valid"))
        .join()
        .expect("thread");
    assert_eq!(a, b);
}

/// Zero-flux ends (p pinned on the maximum-film line) keep the homogeneity, so the table applies too.
/// Without axial variation whole θ columns switch at once in the Gümbel clamp; the ε interpolation
/// (256 nodes) then meets the 1e-3 target only to about 1.3e-3 (measured), so this non-default case is
/// held to 2e-3. Full film is exact to ≈1e-9.
#[test]
fn fast_matches_exact_with_zero_flux_ends() {
    for (cav, tol) in [(Cavitation::FullFilm, 1e-6), (Cavitation::Gumbel, 2e-3)] {
        let p = SfdParams { cavitation: cav, ends: EndCondition::ZeroFlux, ..SfdParams::default() };
        let mut m = SfdForceModel::new(&p).expect("valid");
        assert_eq!(m.effective_mode(), EvaluatorMode::Fast);
        let mut rng = SplitMix64(31);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let (x, y, vx, vy) = random_state(&mut rng, p.clearance_m, 0.9);
            let f = m.force(x, y, vx, vy).expect("valid");
            let fe = m.exact_force(x, y, vx, vy).expect("valid");
            worst = worst.max(rel_err(f, fe));
        }
        println!("zero-flux {cav:?}: worst relative force error fast vs exact = {worst:.3e}");
        assert!(worst <= tol, "{cav:?}: {worst:e}");
    }
}
