//! FEM against the closed forms of docs/sfd.md, "Validation" (short bearing, long bearing) and
//! the observed order of mesh convergence.
#![allow(clippy::expect_used)] // test code: a failed expectation is a test failure

mod sfd_common;
use gearsfd::sfd::closed_form::*;
use gearsfd::sfd::*;

const PHI: f64 = 0.7; // attitude angle used for the fixed-frame states (rad)

fn rot(g: [f64; 2], phi: f64) -> [f64; 2] {
    let (s, c) = phi.sin_cos();
    [g[0] * c - g[1] * s, g[0] * s + g[1] * c]
}

fn fem_force(m: &mut SfdForceModel, eps: f64, eps_dot: f64, phi_dot: f64) -> [f64; 2] {
    let c = m.params().clearance_m;
    let (x, y, vx, vy) = film_state_from_polar(eps, PHI, eps_dot, phi_dot, c);
    m.force(x, y, vx, vy).expect("valid state")
}

fn norm(f: [f64; 2]) -> f64 {
    f[0].hypot(f[1])
}

/// Short bearing L/D = 0.05, 144 × 24 cells: |F| within 1 % at ε ≤ 0.5 and 2 % at ε = 0.7
/// (docs/sfd.md; the physical gap to the L/D → 0 solution is itself ≈ 0.5 %). Reference: Booker's
/// integrals by quadrature over the film region, and the analytic special cases.
#[test]
fn short_bearing_limit() {
    for cav in [Cavitation::FullFilm, Cavitation::Gumbel] {
        let p = SfdParams {
            length_m: 0.004, // L/D = 0.05
            n_theta: 144,
            n_z: 24,
            cavitation: cav,
            mode: EvaluatorMode::Exact,
            ..SfdParams::default()
        };
        let pi_film = cav == Cavitation::Gumbel;
        let mut m = SfdForceModel::new(&p).expect("valid");
        for eps in [0.1, 0.3, 0.5, 0.7] {
            let tol = if eps <= 0.5 { 0.01 } else { 0.02 };
            let cases = [
                ("circular", 0.0, 200.0),
                ("squeeze", 60.0, 0.0),
                ("mixed+", 40.0, 150.0),
                ("mixed-", -40.0, 150.0),
            ];
            for (name, ed, pd) in cases {
                let reference = short_bearing_forces(&p, eps, ed, pd, pi_film);
                // analytic special cases agree with the quadrature of Booker's integrals
                let analytic = match (name, pi_film) {
                    ("circular", true) => Some(short_bearing_pi_circular(&p, eps, pd)),
                    ("circular", false) => Some(short_bearing_2pi_circular(&p, eps, pd)),
                    ("squeeze", false) => Some(short_bearing_2pi_squeeze(&p, eps, ed)),
                    _ => None,
                };
                if let Some(a) = analytic {
                    assert!(
                        (a[0] - reference[0]).hypot(a[1] - reference[1]) <= 1e-10 * norm(a),
                        "{name}: {a:?} vs {reference:?}"
                    );
                }
                let f = fem_force(&mut m, eps, ed, pd);
                let fr = rot(reference, PHI);
                let rel = (norm(f) - norm(fr)).abs() / norm(fr);
                println!(
                    "short {cav:?} eps {eps} {name}: |F| fem {:.6e} ref {:.6e} rel {rel:.2e}",
                    norm(f),
                    norm(fr)
                );
                assert!(rel < tol, "{cav:?} eps {eps} {name}: rel {rel:e}");
            }
        }
    }
}

/// Long bearing: zero-flux ends with p pinned to 0 on the maximum-film line (docs/sfd.md), within 1 %:
/// 2π film radial squeeze and tangential motion; π film circular orbits only.
#[test]
fn long_bearing_limit() {
    for cav in [Cavitation::FullFilm, Cavitation::Gumbel] {
        let p = SfdParams {
            ends: EndCondition::ZeroFlux,
            n_theta: 144,
            n_z: 4,
            cavitation: cav,
            mode: EvaluatorMode::Exact,
            ..SfdParams::default()
        };
        let mut m = SfdForceModel::new(&p).expect("valid");
        for eps in [0.1, 0.3, 0.5, 0.7] {
            let cases: &[(&str, f64, f64)] = if cav == Cavitation::FullFilm {
                &[("squeeze", 50.0, 0.0), ("tangential", 0.0, 150.0)]
            } else {
                &[("circular", 0.0, 150.0), ("circular-", 0.0, -150.0)]
            };
            for &(name, ed, pd) in cases {
                let reference = if cav == Cavitation::FullFilm {
                    long_bearing_2pi(&p, eps, ed, pd)
                } else {
                    long_bearing_pi_circular(&p, eps, pd)
                };
                let f = fem_force(&mut m, eps, ed, pd);
                let fr = rot(reference, PHI);
                let rel = (norm(f) - norm(fr)).abs() / norm(fr);
                let vec_rel = (f[0] - fr[0]).hypot(f[1] - fr[1]) / norm(fr);
                println!(
                    "long {cav:?} eps {eps} {name}: |F| fem {:.6e} ref {:.6e} rel {rel:.2e} (vector {vec_rel:.2e})",
                    norm(f),
                    norm(fr)
                );
                assert!(rel < 0.01, "{cav:?} eps {eps} {name}: {rel:e}");
                assert!(vec_rel < 0.01, "{cav:?} eps {eps} {name}: vector {vec_rel:e}");
            }
        }
    }
}

/// Observed order of convergence of the force under uniform refinement (Roache, *Verification and
/// Validation in Computational Science and Engineering*, §5: p = log2(|F_h − F_h/2| / |F_h/2 − F_h/4|)).
#[test]
fn mesh_convergence_order_is_two() {
    for cav in [Cavitation::FullFilm, Cavitation::Gumbel] {
        let mut forces = Vec::new();
        for (nt, nz) in [(36, 6), (72, 12), (144, 24), (288, 48)] {
            let p = SfdParams {
                n_theta: nt,
                n_z: nz,
                cavitation: cav,
                mode: EvaluatorMode::Exact,
                ..SfdParams::default()
            };
            let mut m = SfdForceModel::new(&p).expect("valid");
            forces.push(fem_force(&mut m, 0.5, 30.0, 120.0));
        }
        let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        let mut orders = Vec::new();
        for k in 0..forces.len() - 2 {
            orders.push((d(forces[k], forces[k + 1]) / d(forces[k + 1], forces[k + 2])).log2());
        }
        // Richardson-extrapolated reference from the two finest meshes, and the error of the default mesh
        let n = forces.len();
        let rich = [
            (4.0 * forces[n - 1][0] - forces[n - 2][0]) / 3.0,
            (4.0 * forces[n - 1][1] - forces[n - 2][1]) / 3.0,
        ];
        let e72 = d(forces[1], rich) / norm(rich);
        println!(
            "{cav:?}: observed orders {orders:.3?}; default-mesh (72 x 12) error vs Richardson {e72:.2e}"
        );
        let last = orders[orders.len() - 1];
        assert!((1.7..=2.3).contains(&last), "{cav:?}: order {last}");
    }
}
