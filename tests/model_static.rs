//! Static equilibrium, linearised modes and the as-printed / corrected variants of the reduced model.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::integrate::{Jacobian, OdeSystem};
use gearsfd::model::{DIM, Equations, GearParams, GearRotor, Harmonics, modes, physical};
use nalgebra::{DMatrix, SymmetricEigen};

fn time_invariant() -> GearParams {
    let mut p = GearParams::default();
    p.stiffness_harmonics = [Harmonics::default(), Harmonics::default()];
    p.ste_harmonics = [Harmonics::default(), Harmonics::default()];
    p
}

#[test]
fn static_state_has_zero_rhs_mean_mesh_force_t1_over_rb1_and_deflections_f_over_k() {
    for eq in [Equations::Corrected, Equations::AsPrinted] {
        let mut p = time_invariant();
        p.equations = eq;
        let mut m = GearRotor::new(&p, 6000.0, [None, None]);
        let y = m.static_state();
        let mut dy = [0.0; DIM];
        m.rhs(0.0, &y, &mut dy).unwrap();
        // accelerations relative to the largest single term, here the mesh force per unit mass
        let scale = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for (i, d) in dy.iter().enumerate() {
            assert!(d.abs() <= 1e-10 * scale, "{eq:?}: rhs[{i}] = {d:e}");
        }
        let ms = m.mesh_state(0.0, &y);
        let rb = p.base_radii_m();
        let f1 = p.input_torque_n_m / rb[0];
        assert!((ms.force_n[0] - f1).abs() <= 1e-10 * f1, "Fm1 = {} vs {}", ms.force_n[0], f1);
        let f2 = f1 * rb[1] / rb[2];
        assert!((ms.force_n[1] - f2).abs() <= 1e-10 * f2);
        // lateral deflection of gear 1 = −Fm1 (sin α, cos α)/k_e1
        let phys = m.to_physical(&y);
        let a = p.pressure_angle_rad[0];
        let x1 = -f1 * a.sin() / p.cage_stiffness_n_m[0];
        let y1 = -f1 * a.cos() / p.cage_stiffness_n_m[0];
        assert!((phys[0] - x1).abs() <= 1e-12 * x1.abs(), "x1 {} vs {}", phys[0], x1);
        assert!((phys[2] - y1).abs() <= 1e-12 * y1.abs());
        let x4 = f2 * p.pressure_angle_rad[1].sin() / p.gear4_stiffness_n_m;
        assert!((phys[8] - x4).abs() <= 1e-12 * x4.abs());
    }
    // docs/parameters.md: static mesh forces 2838 N and 5676 N.
    let [f1, f2] = GearParams::default().static_mesh_forces_n();
    assert!((f1 - 2838.0).abs() < 1.0 && (f2 - 5676.0).abs() < 1.0, "{f1} {f2}");
}

#[test]
fn reduced_modes_equal_nine_dof_eigenproblem_without_rigid_body_mode() {
    let p = time_invariant();
    let reduced = modes::natural_frequencies_hz(&p).unwrap();
    let (mass, k) = physical::mass_stiffness(&p);
    // symmetric form M^{-1/2} K M^{-1/2}
    let a = DMatrix::from_fn(9, 9, |i, j| k[i][j] / (mass[i] * mass[j]).sqrt());
    let mut w2: Vec<f64> = SymmetricEigen::new(a).eigenvalues.iter().copied().collect();
    w2.sort_by(f64::total_cmp);
    let scale = w2[8];
    assert!(w2[0].abs() < 1e-10 * scale, "rigid-body eigenvalue {}", w2[0]);
    let nine: Vec<f64> = w2[1..].iter().map(|l| l.sqrt() / (2.0 * std::f64::consts::PI)).collect();
    assert_eq!(reduced.len(), 8);
    for (r, n) in reduced.iter().zip(&nine) {
        assert!((r - n).abs() <= 1e-8 * n, "reduced {r} Hz vs 9-DOF {n} Hz");
    }
    // docs/outputs.md: the highest linearised natural frequency of the default set is ≈ 6.5 kHz.
    assert!((6.0e3..7.0e3).contains(&reduced[7]), "highest mode {} Hz", reduced[7]);
}

#[test]
fn single_stage_on_rigid_supports_has_torsional_frequency_sqrt_k_sum_rb2_over_i() {
    // Rigid supports (very stiff cages and bearings) and a negligible second stage: the stage-1 torsional
    // mode tends to sqrt(k (Rb1²/I1 + Rb2²/I23)) — with the corrected sign; the seed's printed Eq. (8)
    // gives the difference instead.
    let mut p = time_invariant();
    p.cage_stiffness_n_m = [1e16, 1e16];
    p.gear4_stiffness_n_m = 1e16;
    p.mean_stiffness_n_m[1] = 1.0; // decouple stage 2
    let rb = p.base_radii_m();
    let k = p.mean_stiffness_n_m[0];
    let expected = (k * (rb[0] * rb[0] / p.inertia_kg_m2[0] + rb[1] * rb[1] / p.i23())).sqrt()
        / (2.0 * std::f64::consts::PI);
    let f = modes::natural_frequencies_hz(&p).unwrap();
    let closest =
        f.iter().copied().min_by(|a, b| (a - expected).abs().total_cmp(&(b - expected).abs())).unwrap();
    assert!((closest - expected).abs() <= 1e-5 * expected, "{closest} vs {expected}");
    p.equations = Equations::AsPrinted;
    let wrong = (k * (rb[0] * rb[0] / p.inertia_kg_m2[0] - rb[1] * rb[1] / p.i23())).sqrt()
        / (2.0 * std::f64::consts::PI);
    let f = modes::natural_frequencies_hz(&p).unwrap();
    let closest = f.iter().copied().min_by(|a, b| (a - wrong).abs().total_cmp(&(b - wrong).abs())).unwrap();
    assert!((closest - wrong).abs() <= 1e-5 * wrong, "as printed {closest} vs {wrong}");
}

#[test]
fn as_printed_differs_from_corrected_only_in_the_f3_f4_f5_terms() {
    let p = GearParams::default();
    let mut q = p.clone();
    q.equations = Equations::AsPrinted;
    let mut a = GearRotor::new(&p, 7000.0, [None, None]);
    let mut b = GearRotor::new(&q, 7000.0, [None, None]);
    let rb = p.base_radii_m();
    let i23 = p.i23();
    let (i1, i4) = (p.inertia_kg_m2[0], p.inertia_kg_m2[3]);
    // The coefficients that differ, with their documented values.
    assert!((a.c.f3 - (rb[0].powi(2) / i1 + rb[1].powi(2) / i23)).abs() < 1e-12 * a.c.f3);
    assert!((b.c.f3 - (rb[0].powi(2) / i1 - rb[1].powi(2) / i23)).abs() < 1e-12 * a.c.f3);
    assert!((a.c.f4 - (rb[2].powi(2) / i23 + rb[3].powi(2) / i4)).abs() < 1e-12 * a.c.f4);
    assert!((b.c.f4 - (rb[3].powi(2) / i4 - rb[2].powi(2) / i23)).abs() < 1e-12 * a.c.f4);
    assert_eq!((a.c.sigma, b.c.sigma), (1.0, -1.0));
    // At an arbitrary state, only the Xr1'' and Xr2'' rows differ, by exactly the f3/f4/f5 terms.
    let mut y = a.static_state();
    for (i, v) in y.iter_mut().enumerate() {
        *v += 0.01 * (i as f64 + 1.0).sin();
    }
    let (mut da, mut db) = ([0.0; DIM], [0.0; DIM]);
    a.rhs(0.3, &y, &mut da).unwrap();
    b.rhs(0.3, &y, &mut db).unwrap();
    for i in 0..12 {
        assert_eq!(da[i], db[i], "row {i} must not depend on the Eq. (8) sign");
    }
    let ms = a.mesh_state(0.3, &y);
    let g = ms.force_n.map(|f| f / (a.c.omega_n.powi(2) * a.c.b1));
    let d1 = -(a.c.f3 - b.c.f3) * g[0] + 2.0 * a.c.f5 * g[1];
    let d2 = 2.0 * a.c.f5 * g[0] - (a.c.f4 - b.c.f4) * g[1];
    assert!((da[13] - db[13] - d1).abs() < 1e-9 * d1.abs(), "{} vs {d1}", da[13] - db[13]);
    assert!((da[15] - db[15] - d2).abs() < 1e-9 * d2.abs());
    // and the Jacobians differ only in rows 13 and 15
    let (mut ja, mut jb) = (vec![0.0; DIM * DIM], vec![0.0; DIM * DIM]);
    a.jacobian(0.3, &y, &mut ja).unwrap();
    b.jacobian(0.3, &y, &mut jb).unwrap();
    for r in 0..DIM {
        let same = (0..DIM).all(|c| ja[r * DIM + c] == jb[r * DIM + c]);
        assert_eq!(same, r != 13 && r != 15, "Jacobian row {r}");
    }
}
