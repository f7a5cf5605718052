//! The reduced model against the independent 9-DOF physical form, and its analytic Jacobian against
//! central finite differences.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;
use common::SplitMix64;
use gearsfd::integrate::{Dopri5, Jacobian, Limits, OdeSystem, State, Tolerances, integrate};
use gearsfd::model::physical::PhysicalModel;
use gearsfd::model::{DIM, GearParams, GearRotor, LinearDamper, SupportForce};
use std::ops::ControlFlow;

fn dampers(c: Option<f64>) -> [Option<Box<dyn SupportForce>>; 2] {
    match c {
        None => [None, None],
        Some(c) => [
            Some(Box::new(LinearDamper { damping_n_s_m: c })),
            Some(Box::new(LinearDamper { damping_n_s_m: 0.7 * c })),
        ],
    }
}

/// Integrate both forms for 50 system periods from the same physical initial state and compare
/// x_r1, x_r2 and the six lateral displacements, sampled 20 times per period, relative to each signal's
/// peak-to-peak value (docs/outputs.md). Returns the separated-time fraction of stage 1 seen by the reduced model.
fn compare(speed_rpm: f64, damper: Option<f64>, kick: f64) -> f64 {
    let p = GearParams::default();
    let mut red = GearRotor::new(&p, speed_rpm, dampers(damper));
    let mut phys = PhysicalModel::new(&p, speed_rpm, dampers(damper));
    let wn = red.c.omega_n;
    let mut y0 = red.static_state();
    y0[13] += kick; // an impulsive relative velocity to excite the transient and contact loss
    y0[1] += 0.3 * kick;
    let tol = Tolerances { abstol: 1e-13, reltol: 1e-12 };
    let period = red.period();
    let samples = 50 * 20;
    let mut ra = Vec::with_capacity(samples);
    let mut sep = 0usize;
    let mut st = State::new(0.0, y0.to_vec());
    let mut dp = Dopri5::new(DIM, tol).unwrap().with_max_step(period / 40.0);
    for k in 1..=samples {
        let t_end = k as f64 * period / 20.0;
        integrate(&mut red, &mut dp, &mut st, t_end, &Limits::default(), &mut ()).unwrap();
        let ms = red.mesh_state(st.t, &st.y);
        sep += usize::from(ms.separated[0] || ms.separated[1]);
        ra.push(red.to_physical(&st.y));
    }
    let r0 = red.to_physical(&y0);
    let mut sp = State::new(0.0, phys.from_reduced_si(0.0, &r0).to_vec());
    let mut dp9 = Dopri5::new(18, tol).unwrap().with_max_step(period / wn / 40.0);
    let mut pb = Vec::with_capacity(samples);
    for k in 1..=samples {
        let t_end = k as f64 * period / 20.0 / wn;
        integrate(&mut phys, &mut dp9, &mut sp, t_end, &Limits::default(), &mut ()).unwrap();
        pb.push(phys.reduced_si(sp.t, &sp.y));
    }
    for idx in [0, 2, 4, 6, 8, 10, 12, 14] {
        let (lo, hi) = ra.iter().fold((f64::MAX, f64::MIN), |(l, h), r| (l.min(r[idx]), h.max(r[idx])));
        let ppv = hi - lo;
        let err = ra.iter().zip(&pb).map(|(a, b)| (a[idx] - b[idx]).abs()).fold(0.0, f64::max);
        assert!(err <= 1e-6 * ppv, "{speed_rpm} rpm, state {idx}: max diff {err:e} vs PPV {ppv:e}");
    }
    sep as f64 / samples as f64
}

#[test]
fn reduced_equals_nine_dof_with_teeth_in_contact() {
    for rpm in [3000.0, 7000.0] {
        let sep = compare(rpm, None, 0.0);
        assert_eq!(sep, 0.0, "{rpm} rpm should keep contact");
    }
    compare(5000.0, Some(2000.0), 0.0);
}

#[test]
fn reduced_equals_nine_dof_with_contact_loss() {
    // A strong initial kick drives the teeth through the backlash (double-sided impacts) before settling.
    for (rpm, damper) in [(4000.0, None), (12000.0, None), (9000.0, Some(3000.0))] {
        let sep = compare(rpm, damper, 6.0);
        assert!(sep > 0.01, "{rpm} rpm: the kick must produce contact loss (fraction {sep})");
    }
}

#[test]
fn analytic_jacobian_matches_central_differences_inside_and_outside_backlash() {
    let mut rng = SplitMix64(42);
    for case in 0..60 {
        let mut p = GearParams::default();
        p.damping_in_backlash = case % 3 != 0;
        let mut m = GearRotor::new(&p, rng.range(2000.0, 20000.0), dampers(Some(rng.range(100.0, 5000.0))));
        let mut y = m.static_state();
        for v in y.iter_mut() {
            *v += rng.range(-0.5, 0.5);
        }
        // Place the mesh coordinates inside (|X| < β) or outside the dead zones, away from the kinks.
        let beta = m.c.beta;
        let inside = case % 2 == 0;
        y[12] = if inside { rng.range(-0.8, 0.8) * beta[0] } else { beta[0] + rng.range(0.1, 2.0) };
        y[14] = if inside { -beta[1] - rng.range(0.1, 2.0) } else { rng.range(-0.8, 0.8) * beta[1] };
        let t = rng.range(0.0, 100.0);
        let mut jac = vec![0.0; DIM * DIM];
        m.jacobian(t, &y, &mut jac).unwrap();
        for j in 0..DIM {
            let h = 1e-6;
            let (mut yp, mut ym) = (y, y);
            yp[j] += h;
            ym[j] -= h;
            let (mut fp, mut fm) = ([0.0; DIM], [0.0; DIM]);
            m.rhs(t, &yp, &mut fp).unwrap();
            m.rhs(t, &ym, &mut fm).unwrap();
            for i in 0..DIM {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                let an = jac[i * DIM + j];
                assert!(
                    (fd - an).abs() <= 1e-6 * (1.0 + an.abs()),
                    "case {case}: J[{i}][{j}] = {an} vs FD {fd}"
                );
            }
        }
    }
}

#[test]
fn observer_sees_contact_loss_fraction_consistent_with_mesh_state() {
    // The driver's observer gets every accepted step; stop as soon as the teeth separate.
    let p = GearParams::default();
    let mut m = GearRotor::new(&p, 4000.0, [None, None]);
    let mut y = m.static_state();
    y[13] += 3.0;
    let mut st = State::new(0.0, y.to_vec());
    let mut dp = Dopri5::new(DIM, Tolerances::default()).unwrap();
    let beta = m.c.beta[0];
    let mut obs = |_: &gearsfd::integrate::StepInfo, s: &State, _: &dyn gearsfd::integrate::DenseOutput| {
        if s.y[12].abs() < beta { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    };
    let t_end = 100.0 * m.period();
    let out = integrate(&mut m, &mut dp, &mut st, t_end, &Limits::default(), &mut obs).unwrap();
    assert_eq!(out.reason, gearsfd::integrate::StopReason::Observer);
    assert!(st.y[12].abs() < beta);
    assert!(m.mesh_state(st.t, &st.y).separated[0]);
    assert!(st.t < t_end);
}
