//! Integrators: order conditions, observed orders, dense output, a forced oscillator's analytic steady state,
//! and the driver's typed errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::integrate::dopri5::{A, B, C, E};
use gearsfd::integrate::{
    DenseOutput, Dopri5, EvalError, EvalKind, IntegrateError, Limits, OdeSystem, Rk4, State, StepInfo,
    Stepper, Tolerances, integrate,
};
use std::f64::consts::PI;
use std::ops::ControlFlow;

/// Harmonic oscillator y'' = −y, exact solution (cos t, −sin t).
struct Oscillator;
impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        d[0] = y[1];
        d[1] = -y[0];
        Ok(())
    }
}

/// x'' + 2ζω x' + ω² x = F cos Ωt.
struct Forced {
    zeta: f64,
    omega: f64,
    force: f64,
    big_omega: f64,
}
impl OdeSystem for Forced {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        d[0] = y[1];
        d[1] = -2.0 * self.zeta * self.omega * y[1] - self.omega * self.omega * y[0]
            + self.force * (self.big_omega * t).cos();
        Ok(())
    }
}

fn global_error<M: Stepper<Oscillator>>(mut stepper: M, t_end: f64) -> f64 {
    let mut st = State::new(0.0, vec![1.0, 0.0]);
    integrate(&mut Oscillator, &mut stepper, &mut st, t_end, &Limits::default(), &mut ()).unwrap();
    ((st.y[0] - t_end.cos()).powi(2) + (st.y[1] + t_end.sin()).powi(2)).sqrt()
}

fn fixed_dopri(h: f64) -> Dopri5 {
    // Tolerances so loose that every step is accepted at h_max: a fixed-step DP5.
    Dopri5::new(2, Tolerances { abstol: 1e6, reltol: 0.0 }).unwrap().with_max_step(h).with_initial_step(h)
}

#[test]
fn rk4_observed_order_is_four() {
    let t = 10.0;
    let e1 = global_error(Rk4::new(2, 0.05).unwrap(), t);
    let e2 = global_error(Rk4::new(2, 0.025).unwrap(), t);
    let order = (e1 / e2).log2();
    assert!((order - 4.0).abs() < 0.05, "observed order {order} (errors {e1:e}, {e2:e})");
}

#[test]
fn dopri5_observed_order_is_five() {
    let t = 10.0;
    let e1 = global_error(fixed_dopri(0.2), t);
    let e2 = global_error(fixed_dopri(0.1), t);
    let order = (e1 / e2).log2();
    assert!((order - 5.0).abs() < 0.15, "observed order {order} (errors {e1:e}, {e2:e})");
}

fn mv(a: &[[f64; 6]; 7], v: &[f64; 7]) -> [f64; 7] {
    let mut r = [0.0; 7];
    for i in 0..7 {
        for j in 0..6 {
            r[i] += a[i][j] * v[j];
        }
    }
    r
}
fn dot(b: &[f64; 7], v: &[f64; 7]) -> f64 {
    b.iter().zip(v).map(|(x, y)| x * y).sum()
}
fn had(x: &[f64; 7], y: &[f64; 7]) -> [f64; 7] {
    let mut r = [0.0; 7];
    for i in 0..7 {
        r[i] = x[i] * y[i];
    }
    r
}

/// The 17 order conditions of order ≤ 5 (Butcher trees), as (weights·Φ(tree), 1/γ(tree)).
fn conditions(b: &[f64; 7], order: usize) -> Vec<(f64, f64)> {
    let c = C;
    let one = [1.0; 7];
    let c2 = had(&c, &c);
    let c3 = had(&c2, &c);
    let ac = mv(&A, &c);
    let ac2 = mv(&A, &c2);
    let aac = mv(&A, &ac);
    let mut v = vec![(dot(b, &one), 1.0), (dot(b, &c), 0.5)];
    if order >= 3 {
        v.extend([(dot(b, &c2), 1.0 / 3.0), (dot(b, &ac), 1.0 / 6.0)]);
    }
    if order >= 4 {
        v.extend([
            (dot(b, &c3), 0.25),
            (dot(b, &had(&c, &ac)), 1.0 / 8.0),
            (dot(b, &ac2), 1.0 / 12.0),
            (dot(b, &aac), 1.0 / 24.0),
        ]);
    }
    if order >= 5 {
        v.extend([
            (dot(b, &had(&c3, &c)), 0.2),
            (dot(b, &had(&c2, &ac)), 0.1),
            (dot(b, &had(&c, &ac2)), 1.0 / 15.0),
            (dot(b, &had(&c, &aac)), 1.0 / 30.0),
            (dot(b, &had(&ac, &ac)), 1.0 / 20.0),
            (dot(b, &mv(&A, &c3)), 1.0 / 20.0),
            (dot(b, &mv(&A, &had(&c, &ac))), 1.0 / 40.0),
            (dot(b, &mv(&A, &ac2)), 1.0 / 60.0),
            (dot(b, &mv(&A, &aac)), 1.0 / 120.0),
        ]);
    }
    v
}

#[test]
fn dopri5_tableau_satisfies_order_conditions() {
    // Row sums c_i = Σ_j a_ij (simplifying assumption of the tableau).
    for i in 0..7 {
        let s: f64 = A[i].iter().sum();
        assert!((s - C[i]).abs() < 1e-15, "row {i}: {s} vs c = {}", C[i]);
    }
    let conds5 = conditions(&B, 5);
    assert_eq!(conds5.len(), 17);
    for (k, (lhs, rhs)) in conds5.iter().enumerate() {
        assert!((lhs - rhs).abs() < 1e-14, "5th-order weights, condition {k}: {lhs} vs {rhs}");
    }
    // The embedded weights b̂ = b − e are of order 4 and violate some order-5 condition.
    let mut bh = [0.0; 7];
    for i in 0..7 {
        bh[i] = B[i] - E[i];
    }
    for (k, (lhs, rhs)) in conditions(&bh, 4).iter().enumerate() {
        assert!((lhs - rhs).abs() < 1e-14, "embedded weights, condition {k}: {lhs} vs {rhs}");
    }
    let worst = conditions(&bh, 5)[8..].iter().map(|(l, r)| (l - r).abs()).fold(0.0, f64::max);
    assert!(worst > 1e-6, "the embedded method must be of order exactly 4");
}

/// Maximum error of the dense output over the whole integration, sampled 16 times per step.
fn dense_error<M: Stepper<Oscillator>>(mut stepper: M, t_end: f64) -> f64 {
    let mut st = State::new(0.0, vec![1.0, 0.0]);
    let mut worst = 0.0f64;
    let mut out = [0.0; 2];
    let mut obs = |info: &StepInfo, _: &State, d: &dyn DenseOutput| {
        for k in 1..16 {
            let t = info.t_old + (info.t_new - info.t_old) * k as f64 / 16.0;
            d.interpolate(t, &mut out);
            worst = worst.max((out[0] - t.cos()).abs()).max((out[1] + t.sin()).abs());
        }
        ControlFlow::Continue(())
    };
    integrate(&mut Oscillator, &mut stepper, &mut st, t_end, &Limits::default(), &mut obs).unwrap();
    worst
}

#[test]
fn dense_output_accuracy_and_order() {
    // Dopri5's continuous extension is of order 4 (HNW I §II.6): error O(h⁵) per step.
    let e1 = dense_error(fixed_dopri(0.2), 5.0);
    let e2 = dense_error(fixed_dopri(0.1), 5.0);
    let order = (e1 / e2).log2();
    assert!(order > 4.5 && order < 5.5, "dopri5 dense order {order} ({e1:e}, {e2:e})");
    assert!(e2 < 1e-6, "{e2:e}");
    // Adaptive: the interpolant stays within a small multiple of the tolerance.
    let tol = 1e-9;
    let dp = Dopri5::new(2, Tolerances { abstol: tol, reltol: tol }).unwrap();
    let e = dense_error(dp, 20.0);
    assert!(e < 100.0 * tol, "adaptive dense error {e:e}");
    // RK4's cubic Hermite interpolant: local error O(h⁴).
    let e1 = dense_error(Rk4::new(2, 0.2).unwrap(), 5.0);
    let e2 = dense_error(Rk4::new(2, 0.1).unwrap(), 5.0);
    let order = (e1 / e2).log2();
    assert!(order > 3.7 && order < 4.3, "rk4 Hermite order {order}");
}

#[test]
fn forced_oscillator_reaches_analytic_amplitude_and_phase() {
    let sys = Forced { zeta: 0.05, omega: 2.0, force: 1.5, big_omega: 1.3 };
    let (w, z, f, ww) = (sys.omega, sys.zeta, sys.force, sys.big_omega);
    let amp = f / ((w * w - ww * ww).powi(2) + (2.0 * z * w * ww).powi(2)).sqrt();
    let phase = (2.0 * z * w * ww).atan2(w * w - ww * ww);
    let period = 2.0 * PI / ww;
    let n_periods = 150.0; // e^(−ζω t) ≈ e^(−72): transient gone
    for method in ["rk4", "dopri5"] {
        let mut s = Forced { ..sys };
        let mut st = State::new(0.0, vec![0.0, 0.0]);
        let t_end = n_periods * period;
        match method {
            "rk4" => {
                let mut m = Rk4::with_steps_per_period(2, period, 400).unwrap();
                integrate(&mut s, &mut m, &mut st, t_end, &Limits::default(), &mut ()).unwrap();
                // exact landing on the period grid
                assert_eq!(st.t, t_end);
            }
            _ => {
                let mut m = Dopri5::new(2, Tolerances { abstol: 1e-12, reltol: 1e-12 }).unwrap();
                integrate(&mut s, &mut m, &mut st, t_end, &Limits::default(), &mut ()).unwrap();
            }
        }
        let t = st.t;
        let x = amp * (ww * t - phase).cos();
        let v = -amp * ww * (ww * t - phase).sin();
        assert!((st.y[0] - x).abs() < 1e-8 * amp, "{method}: x {} vs {x}", st.y[0]);
        assert!((st.y[1] - v).abs() < 1e-8 * amp * ww, "{method}: v {} vs {v}", st.y[1]);
    }
}

/// y' = 1/(1 − t): blows up at t = 1.
struct Blowup;
impl OdeSystem for Blowup {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        d[0] = 1.0 / (1.0 - t);
        Ok(())
    }
}

/// Fails beyond y = 2, naming the value.
struct Fails;
impl OdeSystem for Fails {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), EvalError> {
        if y[0] > 2.0 {
            return Err(EvalError {
                t,
                kind: EvalKind::DomainLimit,
                message: format!("y = {} exceeds 2", y[0]),
            });
        }
        d[0] = 1.0;
        Ok(())
    }
}

#[test]
fn driver_reports_typed_errors() {
    // Non-finite state: RK4 stepping exactly onto the pole.
    let mut st = State::new(0.0, vec![0.0]);
    let err =
        integrate(&mut Blowup, &mut Rk4::new(1, 0.25).unwrap(), &mut st, 2.0, &Limits::default(), &mut ())
            .unwrap_err();
    assert!(matches!(err, IntegrateError::NonFiniteState { index: 0, .. }), "{err}");
    // Step-size underflow: the adaptive method cannot pass the pole.
    let mut st = State::new(0.0, vec![0.0]);
    let dp = &mut Dopri5::new(1, Tolerances { abstol: 1e-10, reltol: 1e-10 }).unwrap();
    let err = integrate(&mut Blowup, dp, &mut st, 2.0, &Limits::default(), &mut ()).unwrap_err();
    match err {
        IntegrateError::StepSizeUnderflow { t, h, h_min } => {
            assert!(t < 1.0 && t > 0.99, "t = {t}");
            assert!(h < h_min);
        }
        IntegrateError::NonFiniteState { t, .. } => assert!(t < 1.0 + 1e-9),
        e => panic!("unexpected {e}"),
    }
    // Step limit.
    let mut st = State::new(0.0, vec![1.0, 0.0]);
    let err = integrate(
        &mut Oscillator,
        &mut Rk4::new(2, 0.01).unwrap(),
        &mut st,
        10.0,
        &Limits { max_steps: 100 },
        &mut (),
    )
    .unwrap_err();
    assert_eq!(err.to_string(), format!("step limit reached at t = {}: 100 steps (max_steps = 100)", st.t));
    assert!((st.t - 1.0).abs() < 1e-12);
    // Evaluation failure carries the system's message and time.
    let mut st = State::new(0.0, vec![0.0]);
    let err =
        integrate(&mut Fails, &mut Rk4::new(1, 0.5).unwrap(), &mut st, 10.0, &Limits::default(), &mut ())
            .unwrap_err();
    assert_eq!(err.to_string(), "right-hand side failed: y = 2.25 exceeds 2 (at model time t = 2.25)");
    // Bad settings.
    assert_eq!(
        Rk4::with_steps_per_period(2, 1.0, 0).unwrap_err().to_string(),
        "invalid integrator setting steps_per_period = 0: an integer ≥ 1"
    );
    assert_eq!(
        Dopri5::new(2, Tolerances { abstol: -1.0, reltol: 1e-8 }).unwrap_err().to_string(),
        "invalid integrator setting abstol = -1: finite and ≥ 0"
    );
    let mut st = State::new(0.0, vec![0.0; 3]);
    let err =
        integrate(&mut Oscillator, &mut Rk4::new(2, 0.1).unwrap(), &mut st, 1.0, &Limits::default(), &mut ())
            .unwrap_err();
    assert_eq!(err.to_string(), "state has 3 components but the system has dimension 2");
}
