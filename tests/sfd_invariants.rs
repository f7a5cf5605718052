//! Physical and discrete invariants of the SFD FEM: dissipation, linearity, scaling laws, the centred
//! limit, frame equivalence, the Reynolds LCP, parameter validation and mesh tables.
#![allow(clippy::expect_used)] // test code: a failed expectation is a test failure

mod sfd_common;
use gearsfd::sfd::*;
use sfd_common::*;

fn exact(cav: Cavitation) -> SfdForceModel {
    SfdForceModel::new(&SfdParams { cavitation: cav, mode: EvaluatorMode::Exact, ..SfdParams::default() })
        .expect("valid")
}

const ALL: [Cavitation; 3] = [Cavitation::FullFilm, Cavitation::Gumbel, Cavitation::Reynolds];

/// The film only dissipates: F·v ≤ 0 (docs/parameters.md invariants), every model, exact and fast.
#[test]
fn film_only_dissipates() {
    for cav in ALL {
        for mode in [EvaluatorMode::Exact, EvaluatorMode::Fast] {
            let mut m = SfdForceModel::new(&SfdParams { cavitation: cav, mode, ..SfdParams::default() })
                .expect("valid");
            let c = m.params().clearance_m;
            let mut rng = SplitMix64(7);
            let mut worst = f64::NEG_INFINITY;
            for _ in 0..300 {
                let (x, y, vx, vy) = random_state(&mut rng, c, 0.9);
                let f = m.force(x, y, vx, vy).expect("valid");
                let pw = (f[0] * vx + f[1] * vy) / (f[0].hypot(f[1]) * vx.hypot(vy));
                worst = worst.max(pw);
            }
            println!("{cav:?} {mode:?}: max normalised power F·v/(|F||v|) = {worst:.3e}");
            assert!(worst <= 1e-12, "{cav:?}: {worst}");
        }
    }
}

#[test]
fn full_film_is_linear_in_velocity() {
    let mut m = exact(Cavitation::FullFilm);
    let c = m.params().clearance_m;
    let mut rng = SplitMix64(8);
    for _ in 0..50 {
        let (x, y, vx, vy) = random_state(&mut rng, c, 0.9);
        let (a, b) = (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        let f1 = m.force(x, y, vx, 0.0).expect("valid");
        let f2 = m.force(x, y, 0.0, vy).expect("valid");
        let f = m.force(x, y, a * vx, b * vy).expect("valid");
        let lin = [a * f1[0] + b * f2[0], a * f1[1] + b * f2[1]];
        assert!(rel_err(f, lin) < 1e-10, "{f:?} vs {lin:?}");
    }
}

/// Forces ∝ μ, and ∝ c⁻² at fixed (ε, ε̇, φ̇) (docs/sfd.md), for every model.
#[test]
fn viscosity_and_clearance_scaling() {
    for cav in ALL {
        let base = SfdParams { cavitation: cav, mode: EvaluatorMode::Exact, ..SfdParams::default() };
        let mut m0 = SfdForceModel::new(&base).expect("valid");
        let mut mmu = SfdForceModel::new(&SfdParams { viscosity_pa_s: 0.05, ..base.clone() }).expect("valid");
        let c2 = 2.5e-4;
        let mut mc = SfdForceModel::new(&SfdParams { clearance_m: c2, ..base.clone() }).expect("valid");
        for (eps, att, ed, pd) in [(0.3, 0.2, 20.0, 100.0), (0.8, -2.0, -30.0, 80.0), (0.6, 1.0, 50.0, -40.0)]
        {
            let (x, y, vx, vy) = film_state_from_polar(eps, att, ed, pd, base.clearance_m);
            let f0 = m0.force(x, y, vx, vy).expect("valid");
            let fmu = mmu.force(x, y, vx, vy).expect("valid");
            let r = 0.05 / base.viscosity_pa_s;
            assert!(rel_err(fmu, [r * f0[0], r * f0[1]]) < 1e-12, "{cav:?} mu");
            let (x, y, vx, vy) = film_state_from_polar(eps, att, ed, pd, c2);
            let fc = mc.force(x, y, vx, vy).expect("valid");
            let s = (base.clearance_m / c2).powi(2);
            let e = rel_err(fc, [s * f0[0], s * f0[1]]);
            assert!(e < 1e-10, "{cav:?} clearance scaling {e:e}");
        }
    }
}

/// ε → 0: F → −C0 v with C0 = (12πμR³L/c³)[1 − tanh(L/D)/(L/D)] (2π film), half of it for the π film
/// (docs/sfd.md). Mesh 144 × 24, ε = 1e-6; tolerance 0.3 % (2π) and 0.5 % (π film, nodal clamp).
#[test]
fn centred_limit_gives_c0() {
    for (cav, tol) in [(Cavitation::FullFilm, 3e-3), (Cavitation::Gumbel, 5e-3)] {
        let p = SfdParams {
            cavitation: cav,
            n_theta: 144,
            n_z: 24,
            mode: EvaluatorMode::Exact,
            ..SfdParams::default()
        };
        let mut m = SfdForceModel::new(&p).expect("valid");
        let c0 = m.centred_damping_n_s_m();
        let short = closed_form::short_bearing_centred_damping_n_s_m(&p);
        let mut worst: f64 = 0.0;
        for dir in [0.0, 0.4, 1.3, 2.9, -2.0] {
            let (vx, vy) = (0.1 * f64::cos(dir), 0.1 * f64::sin(dir));
            let f = m.force(1e-6 * p.clearance_m, 0.0, vx, vy).expect("valid");
            worst = worst.max(rel_err(f, [-c0 * vx, -c0 * vy]));
        }
        println!(
            "{cav:?}: C0 = {c0:.6e} N s/m (short-bearing estimate {:.6e}); worst |F + C0 v|/|C0 v| = {worst:.2e}",
            if cav == Cavitation::Gumbel { 0.5 * short } else { short }
        );
        assert!(worst < tol, "{cav:?}: {worst:e}");
    }
}

/// Fixed frame (Θ from x, h = c − x cos Θ − y sin Θ, F = −∬ p (cos Θ, sin Θ)) against the eccentricity
/// frame (θ from the maximum film, h = c(1 + ε cos θ), F_x = F_r cos φ − F_t sin φ, …). With φ + π a
/// multiple of Δθ both meshes hold the same nodes: agreement to rounding for every model; at a generic
/// attitude the full-film forces differ only by the mesh orientation (O(h²)).
#[test]
fn fixed_and_eccentricity_frames_agree() {
    for cav in ALL {
        let p = SfdParams { cavitation: cav, ..SfdParams::default() };
        let mut s = FilmSolver::new(&p);
        let dth = s.mesh().dtheta_rad;
        let c = p.clearance_m;
        for (m_col, generic, eps, ed, pd) in
            [(10usize, false, 0.6, 30.0, 90.0), (47, false, 0.85, -20.0, 60.0), (3, true, 0.5, 10.0, 100.0)]
        {
            let phi = if generic { 0.123 } else { m_col as f64 * dth - std::f64::consts::PI };
            let (x, y, vx, vy) = film_state_from_polar(eps, phi, ed, pd, c);
            let g = s.solve(LocalFilm { a_m: -x, b_m: -y, c_m_s: -vx, d_m_s: -vy }, false).expect("solve").g;
            let f_fixed = [-g[0], -g[1]];
            let g = s
                .solve(LocalFilm { a_m: eps * c, b_m: 0.0, c_m_s: ed * c, d_m_s: eps * pd * c }, false)
                .expect("solve")
                .g;
            let (fr, ft) = (g[0], g[1]);
            let f_ecc = [fr * phi.cos() - ft * phi.sin(), fr * phi.sin() + ft * phi.cos()];
            let e = rel_err(f_fixed, f_ecc);
            println!("{cav:?} phi {phi:.4} (generic {generic}): fixed vs eccentricity frame rel {e:.2e}");
            if !generic {
                assert!(e < 1e-10, "{cav:?}: {e:e}");
            } else if cav == Cavitation::FullFilm {
                assert!(e < 2e-3, "{cav:?}: {e:e}");
            }
        }
    }
}

/// Reynolds LCP (Cottle–Pang–Stone): finite termination, complementarity `p ≥ 0`, `r = Kp − b ≥ 0`,
/// `p·r ≈ 0`, and the monotone bound `p_LCP ≥ max(p_full_film, 0)` pointwise (docs/sfd.md).
#[test]
fn reynolds_lcp_complementarity_and_bound() {
    for ends in [EndCondition::Open, EndCondition::ZeroFlux] {
        let p = SfdParams { cavitation: Cavitation::Reynolds, ends, ..SfdParams::default() };
        let mut s = FilmSolver::new(&p);
        let c = p.clearance_m;
        let mut rng = SplitMix64(2024);
        let mut max_it = 0;
        for _ in 0..60 {
            let eps = 0.9 * rng.uniform();
            let dir = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
            let v = rng.range(0.01, 1.0);
            let film = LocalFilm { a_m: eps * c, b_m: 0.0, c_m_s: v * dir.cos(), d_m_s: v * dir.sin() };
            let sol = s.solve(film, false).expect("LCP terminates").clone();
            let r = s.residual();
            let fixed = s.fixed_mask().to_vec();
            let pmax = sol.p.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let rmax = r.iter().zip(&fixed).filter(|(_, f)| !**f).fold(0.0f64, |a, (b, _)| a.max(b.abs()));
            let mut prod = 0.0;
            for n in 0..sol.p.len() {
                if fixed[n] {
                    continue;
                }
                assert!(sol.p[n] >= -1e-12 * pmax, "p < p_cav at node {n}: {}", sol.p[n]);
                assert!(r[n] >= -1e-9 * rmax, "negative multiplier at node {n}: {} (scale {rmax})", r[n]);
                prod += (sol.p[n] * r[n]).abs();
                assert!(sol.p[n] >= sol.p_full[n].max(0.0) - 1e-10 * pmax, "bound violated at node {n}");
            }
            assert!(prod <= 1e-9 * pmax * rmax, "complementarity {prod:e}");
            assert!(sol.lcp_iterations <= 25, "iterations {}", sol.lcp_iterations);
            max_it = max_it.max(sol.lcp_iterations);
        }
        println!("{ends:?}: Reynolds LCP active-set iterations, max over 60 states = {max_it}");
        assert!(max_it >= 1);
    }
}

#[test]
fn validate_names_field_value_and_range() {
    let d = SfdParams::default();
    assert!(d.validate().is_ok());
    let cases: Vec<(SfdParams, &str)> = vec![
        (
            SfdParams { clearance_m: -1e-4, ..d.clone() },
            "SFD-001 invalid SFD parameter `clearance_m` = -0.0001: must be finite and > 0",
        ),
        (
            SfdParams { radius_m: f64::NAN, ..d.clone() },
            "SFD-001 invalid SFD parameter `radius_m` = NaN: must be finite and > 0",
        ),
        (
            SfdParams { length_m: 0.0, ..d.clone() },
            "SFD-001 invalid SFD parameter `length_m` = 0: must be finite and > 0",
        ),
        (
            SfdParams { viscosity_pa_s: -0.02, ..d.clone() },
            "SFD-001 invalid SFD parameter `viscosity_pa_s` = -0.02: must be finite and > 0",
        ),
        (
            SfdParams { eps_max: 1.0, ..d.clone() },
            "SFD-001 invalid SFD parameter `eps_max` = 1: must be in (0, 1)",
        ),
        (
            SfdParams { n_theta: 4, ..d.clone() },
            "SFD-001 invalid SFD parameter `n_theta` = 4: must be an integer in [8, 4096]",
        ),
        (
            SfdParams { n_z: 1, ..d.clone() },
            "SFD-001 invalid SFD parameter `n_z` = 1: must be an integer in [2, 1024]",
        ),
        (
            SfdParams { cavitation_pressure_pa: 1e5, ..d.clone() },
            "SFD-001 invalid SFD parameter `cavitation_pressure_pa` = 100000: must be finite and <= 0 gauge (at most the end pressure)",
        ),
        (
            SfdParams { supply_pressure_pa: -1.0, ..d.clone() },
            "SFD-001 invalid SFD parameter `supply_pressure_pa` = -1: must be finite and >= 0",
        ),
        (
            SfdParams { supply_pressure_pa: 2e5, n_z: 11, ..d.clone() },
            "SFD-001 invalid SFD parameter `n_z` = 11: must be even when supply_pressure_pa != 0 (groove on the node row z = 0)",
        ),
        (
            SfdParams { clearance_m: 0.05, ..d.clone() },
            "SFD-001 invalid SFD parameter `clearance_m` = 0.05: must be smaller than radius_m",
        ),
    ];
    for (p, msg) in cases {
        let e = p.validate().expect_err("invalid");
        assert_eq!(e.to_string(), msg);
        assert_eq!(SfdForceModel::new(&p).expect_err("invalid").to_string(), msg);
    }
}

#[test]
fn mesh_tables_and_band() {
    let m = mesh::Mesh::new(72, 12, 0.04, 0.02);
    assert_eq!(m.n_nodes(), 72 * 13);
    assert_eq!(m.n_elements(), 2 * 72 * 12);
    let els = m.elements();
    let mut seen = vec![false; m.n_nodes()];
    for e in &els {
        for a in e {
            seen[*a] = true;
            for b in e {
                assert!(a.abs_diff(*b) <= m.half_bandwidth(), "coupling outside the band");
            }
        }
    }
    assert!(seen.iter().all(|&s| s), "every node belongs to an element");
    let lo = m.end_nodes(false);
    let hi = m.end_nodes(true);
    assert_eq!(lo.len(), 72);
    assert!(lo.iter().all(|&d| hi.iter().all(|&u| u != d)));
    // the lumped nodal areas sum to the film area 2πRL
    let a: f64 = (0..m.n_nodes()).map(|n| m.lumped_area_m2(n)).sum();
    assert!((a - 2.0 * std::f64::consts::PI * 0.04 * 0.02).abs() < 1e-15);
}

#[test]
fn pressure_field_and_supply_groove() {
    let mut m = exact(Cavitation::Gumbel);
    let c = m.params().clearance_m;
    let (x, y, vx, vy) = film_state_from_polar(0.5, 0.9, 20.0, 150.0, c);
    let pf = m.pressure_field(x, y, vx, vy).expect("valid");
    assert_eq!(pf.theta_rad.len(), 72);
    assert_eq!(pf.z_m.len(), 13);
    assert_eq!(pf.p_pa.len(), 72 * 13);
    assert!((pf.theta_rad[0] - (0.9 + std::f64::consts::PI)).abs() < 1e-12);
    let f = m.force(x, y, vx, vy).expect("valid");
    assert!(rel_err(pf.force_n, f) < 1e-14);
    assert_eq!(pf.peak_pressure_pa, pf.p_pa.iter().cloned().fold(f64::MIN, f64::max));
    assert!(pf.p_pa.iter().all(|&p| p >= 0.0));
    println!("Gumbel cavitated fraction at eps 0.5: {:.3}", pf.cavitated_fraction);
    assert!((0.3..0.7).contains(&pf.cavitated_fraction));
    // supply groove: no velocity → p = p_s (1 − 2|z|/L) exactly (h depends on θ only), zero force
    let p = SfdParams { supply_pressure_pa: 2.0e5, cavitation: Cavitation::FullFilm, ..SfdParams::default() };
    let mut ms = SfdForceModel::new(&p).expect("valid");
    assert_eq!(ms.effective_mode(), EvaluatorMode::Exact);
    let pf = ms.pressure_field(0.6 * c, 0.0, 0.0, 0.0).expect("valid");
    for (i, _) in pf.theta_rad.iter().enumerate() {
        for (k, z) in pf.z_m.iter().enumerate() {
            let exact = 2.0e5 * (1.0 - 2.0 * z.abs() / p.length_m);
            assert!((pf.p_pa[i * 13 + k] - exact).abs() < 1e-6, "{} vs {exact}", pf.p_pa[i * 13 + k]);
        }
    }
    assert!(pf.force_n[0].abs() < 1e-9 && pf.force_n[1].abs() < 1e-9);
}

/// Why the exact solve is aligned with the attitude (docs/sfd.md): on a *fixed* mesh the nodal Gümbel
/// clamp makes |F| depend on the journal's angle relative to the mesh — ≈1.3 % at ε = 0.9 on 72 θ cells
/// for a circular orbit, falling as h² (ratio ≈ 4 per refinement).
#[test]
fn gumbel_mesh_angle_dependence_falls_as_h_squared() {
    let mut spread = Vec::new();
    for (nt, nz) in [(72, 12), (144, 24)] {
        let p = SfdParams { n_theta: nt, n_z: nz, ..SfdParams::default() };
        let mut s = FilmSolver::new(&p);
        let dth = s.mesh().dtheta_rad;
        let (mut lo, mut hi) = (f64::MAX, 0.0f64);
        for k in 0..40 {
            let phi = 1.0 + dth * k as f64 / 40.0;
            let (x, y, vx, vy) = film_state_from_polar(0.9, phi, 0.0, 100.0, p.clearance_m);
            let g = s.solve(LocalFilm { a_m: -x, b_m: -y, c_m_s: -vx, d_m_s: -vy }, false).expect("solve").g;
            let n = g[0].hypot(g[1]);
            lo = lo.min(n);
            hi = hi.max(n);
        }
        spread.push((hi - lo) / hi);
    }
    println!(
        "fixed-mesh Gümbel |F| spread over one cell of attitude: 72x12 {:.3e}, 144x24 {:.3e}",
        spread[0], spread[1]
    );
    assert!((5e-3..2e-2).contains(&spread[0]), "{spread:?}");
    let ratio = spread[0] / spread[1];
    assert!((3.0..5.5).contains(&ratio), "ratio {ratio}");
}
