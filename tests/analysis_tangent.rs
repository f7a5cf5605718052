//! The tangent system: reference Jacobians against finite differences, the monodromy matrix against
//! finite differences of the flow map, and a partial frame (k < n) against the full one.

// In tests a panic is the failure report.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use gearsfd::analysis::reference::{Duffing, Lorenz, Mathieu, StuartLandau};
use gearsfd::analysis::{Integrator, Tangent, monodromy};
use gearsfd::integrate::{Jacobian, Limits, OdeSystem, Rk4, State, integrate};

fn check_jacobian<S: Jacobian>(sys: &mut S, t: f64, y: &[f64]) {
    let n = sys.dim();
    let mut jac = vec![0.0; n * n];
    sys.jacobian(t, y, &mut jac).unwrap();
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = 1e-6 * y[j].abs().max(1.0);
        let (mut yp, mut ym) = (y.to_vec(), y.to_vec());
        yp[j] += h;
        ym[j] -= h;
        sys.rhs(t, &yp, &mut fp).unwrap();
        sys.rhs(t, &ym, &mut fm).unwrap();
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            assert!(
                (fd - jac[i * n + j]).abs() < 1e-6 * fd.abs().max(1.0),
                "J[{i}][{j}] = {} vs FD {fd}",
                jac[i * n + j]
            );
        }
    }
}

#[test]
fn reference_jacobians_match_finite_differences() {
    check_jacobian(&mut Lorenz::default(), 0.0, &[1.3, -2.1, 17.0]);
    check_jacobian(&mut Duffing { zeta: 0.05, beta: 0.2, force: 0.3, omega: 1.3 }, 0.7, &[0.8, -0.4]);
    check_jacobian(&mut Mathieu { delta: 0.3, epsilon: 0.2, zeta: 0.01 }, 1.1, &[0.5, 0.2]);
    check_jacobian(
        &mut StuartLandau { mu: 0.5, omega: 1.0, force: 0.1, force_omega: 1.6 },
        0.4,
        &[0.6, -0.3],
    );
}

/// `M = ∂φ_T/∂y0` against central differences of the flow map (same RK4 grid), to 1e-6.
#[test]
fn monodromy_matches_finite_differences_of_the_flow() {
    let mut sys = Duffing { zeta: 0.05, beta: 0.2, force: 0.3, omega: 1.3 };
    let t = sys.period();
    let y0 = [0.9, -0.3];
    let steps = 400;
    let m =
        monodromy(&mut sys, 0.0, &y0, t, 1, &Integrator::Rk4 { steps_per_period: steps }, &Limits::default())
            .unwrap();
    let flow = |sys: &mut Duffing, y: &[f64]| {
        let mut rk4 = Rk4::with_steps_per_period(2, t, steps).unwrap();
        let mut s = State::new(0.0, y.to_vec());
        integrate(sys, &mut rk4, &mut s, t, &Limits::default(), &mut ()).unwrap();
        s.y
    };
    assert!((flow(&mut sys, &y0)[0] - m.y_end[0]).abs() < 1e-14, "base state of the tangent system differs");
    for j in 0..2 {
        let h = 1e-6;
        let (mut yp, mut ym) = (y0.to_vec(), y0.to_vec());
        yp[j] += h;
        ym[j] -= h;
        let (fp, fm) = (flow(&mut sys, &yp), flow(&mut sys, &ym));
        for i in 0..2 {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            assert!((fd - m.phi[(i, j)]).abs() < 1e-6, "M[{i}][{j}] = {} vs FD {fd}", m.phi[(i, j)]);
        }
    }
}

/// A tangent system with k = 1 vector evolves the first column of the full one, and carries ∫ tr J dt.
#[test]
fn partial_frame_equals_first_column() {
    let mut sys = Lorenz::default();
    let y0 = [1.0, 2.0, 20.0];
    let run = |sys: &mut Lorenz, k: usize| {
        let mut tangent = Tangent::new(sys, k).unwrap();
        let mut state = tangent.initial_state(0.0, &y0).unwrap();
        let mut rk4 = Rk4::new(tangent.dim(), 1e-3).unwrap();
        integrate(&mut tangent, &mut rk4, &mut state, 0.5, &Limits::default(), &mut ()).unwrap();
        state.y
    };
    let full = run(&mut sys, 3);
    let one = run(&mut sys, 1);
    assert_eq!(one.len(), 3 + 3 + 1);
    for i in 0..6 {
        assert!((full[i] - one[i]).abs() < 1e-12);
    }
    let trace = -(10.0 + 1.0 + 8.0 / 3.0) * 0.5;
    assert!((full[12] - trace).abs() < 1e-12 && (one[6] - trace).abs() < 1e-12);
    assert!(Tangent::new(&mut sys, 0).is_err() && Tangent::new(&mut sys, 4).is_err());
}
