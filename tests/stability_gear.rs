//! The stability analysis applied to the gear model: shooting, Floquet multipliers and Lyapunov exponents
//! agree with each other on stable periodic orbits.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::analysis::{FloquetResult, Integrator, ShootingSettings, Stability, find_periodic_orbit};
use gearsfd::config::RunConfig;
use gearsfd::model::GearRotor;
mod common;
use common::{analyse, simulate};
use gearsfd::case::{NoSink, Setup};
use gearsfd::vocab::DamperKind;
use gearsfd::vocab::MotionClass;

#[test]
fn shooting_converges_fast_in_the_linear_regime_and_all_multipliers_are_inside_the_unit_circle() {
    let cfg = RunConfig::default();
    let setup = Setup::new(&cfg).unwrap();
    for speed in [3000.0, 6000.0] {
        // contact is kept at these speeds (linear regime)
        let case = simulate(&cfg, &setup, speed, DamperKind::None, &mut NoSink);
        assert_eq!(case.summary.stages[0].separated_fraction, 0.0);
        assert_eq!(case.summary.stages[1].separated_fraction, 0.0);
        let mut m = GearRotor::new(&cfg.gears, speed, [None, None]);
        let mut ss = ShootingSettings::new(m.period());
        ss.integrator = Integrator::Rk4 { steps_per_period: setup.rk4_steps_per_period(&cfg, speed) };
        // from the static state, not from the end of a transient: Newton does the work
        let y0 = m.static_state();
        let FloquetResult::Periodic(orbit) = find_periodic_orbit(&mut m, 0.0, &y0, &ss).unwrap() else {
            panic!("{speed} rpm: shooting must converge in the linear regime");
        };
        assert_eq!(orbit.n, 1);
        assert!(orbit.iterations <= 5, "{speed} rpm: {} Newton steps", orbit.iterations);
        assert!(orbit.relative_residual < 1e-8, "{}", orbit.relative_residual);
        assert_eq!(orbit.multipliers.stability, Stability::Stable);
        assert!(orbit.multipliers.max_modulus() < 1.0);
        // Liouville: ∏μ = exp(∫ tr J) up to the RK4 discretisation
        assert!(orbit.multipliers.liouville_error < 1e-3, "{}", orbit.multipliers.liouville_error);
        // the converged orbit is the attractor the transient run reached
        let y_end = m.to_physical(&orbit.y0);
        let x_case = m.to_physical(&case.end_state);
        for i in [0, 2, 12] {
            assert!(
                (y_end[i] - x_case[i]).abs() < 1e-3 * x_case[i].abs(),
                "state {i}: {} vs {}",
                y_end[i],
                x_case[i]
            );
        }
    }
}

#[test]
fn liouville_error_falls_like_h4_with_the_rk4_step() {
    let cfg = RunConfig::default();
    let mut m = GearRotor::new(&cfg.gears, 5000.0, [None, None]);
    let y0 = m.static_state();
    let mut errs = Vec::new();
    // (below ≈ 200 steps per period the error terms are not yet asymptotic: 100 steps happens to cancel)
    for steps in [400, 800, 1600] {
        let mut ss = ShootingSettings::new(m.period());
        ss.integrator = Integrator::Rk4 { steps_per_period: steps };
        let FloquetResult::Periodic(o) = find_periodic_orbit(&mut m, 0.0, &y0, &ss).unwrap() else {
            panic!()
        };
        let det = o.monodromy.phi.determinant();
        let ex = o.monodromy.trace_integral.exp();
        // ∏μ (eigenvalues) and det M (LU) agree: the multipliers are accurate, the gap is the integrator's
        let prod: f64 = o.multipliers.values.iter().map(|z| z.norm()).product();
        assert!((prod - det).abs() < 1e-10 * det.abs(), "{prod} vs {det}");
        assert!(((prod - ex) / ex).abs() - o.multipliers.liouville_error < 1e-12);
        errs.push(((det - ex) / ex).abs());
    }
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(order > 3.5 && order < 4.5, "Liouville error {errs:?}: observed order {order}");
    }
}

#[test]
fn lyapunov_exponents_equal_floquet_exponents_by_pairs_without_sfd() {
    // docs/outputs.md: on a stable periodic orbit λ_i = ln|μ_i|/T; complex pairs converge only as O(1/t), so
    // compare pair sums. The gear model's tangent map is strongly non-normal: 2000 settling + 2000 accumulated
    // periods sort the vectors into the Oseledets subspaces.
    let cfg = RunConfig::default();
    let setup = Setup::new(&cfg).unwrap();
    let r = analyse(&cfg, &setup, 8000.0, DamperKind::None, 2000);
    assert_eq!(r.motion.class, MotionClass::Periodic);
    assert_eq!(r.motion.period_n, Some(1));
    let f = r.floquet.as_ref().expect("a stable periodic orbit");
    assert_eq!(f.bifurcation, Stability::Stable);
    let t = r.system_period_s;
    let mut floquet: Vec<f64> = f.multipliers.iter().map(|[re, im]| re.hypot(*im).ln() / t).collect();
    floquet.sort_by(|a, b| b.total_cmp(a));
    let l = r.lyapunov.as_ref().unwrap();
    let lyap = &l.exponents_1_s;
    assert_eq!(lyap.len(), 16);
    // the first four pairs (the slowest modes)
    for p in 0..4 {
        let (a, b) = (lyap[2 * p] + lyap[2 * p + 1], floquet[2 * p] + floquet[2 * p + 1]);
        assert!((a - b).abs() < 0.01 * b.abs(), "pair {p}: Lyapunov {a} vs Floquet {b} (1/s)");
    }
    // all 16: Σλ = ln|det M|/T = ⟨tr J⟩
    let sum_f: f64 = floquet.iter().sum();
    assert!((l.sum_1_s - sum_f).abs() < 1e-3 * sum_f.abs(), "{} vs {sum_f}", l.sum_1_s);
    assert!((l.sum_1_s - l.mean_trace_1_s).abs() < 1e-4 * sum_f.abs());
}

#[test]
fn with_sfd_the_orbit_is_stable_and_more_damped_than_without() {
    let cfg = RunConfig::default();
    let setup = Setup::for_dampers(&cfg, &[DamperKind::Sfd, DamperKind::None]).unwrap();
    let with = analyse(&cfg, &setup, 8000.0, DamperKind::Sfd, 200);
    let without = analyse(&cfg, &setup, 8000.0, DamperKind::None, 200);
    let (fw, fo) = (with.floquet.unwrap(), without.floquet.unwrap());
    assert_eq!(fw.bifurcation, Stability::Stable);
    assert!(fw.max_modulus < fo.max_modulus, "{} vs {}", fw.max_modulus, fo.max_modulus);
    assert!(with.lyapunov.as_ref().unwrap().lambda_max_1_s < 0.0);
    // the steady-state (seed) monodromy agrees with the shooting one once the transient has decayed
    assert!((with.steady_state_floquet.max_modulus - fw.max_modulus).abs() < 1e-3);
}
