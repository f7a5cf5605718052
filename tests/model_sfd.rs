//! The gear model with the finite-element squeeze-film dampers plugged in through `SupportForce`.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::config::RunConfig;
use gearsfd::integrate::{DenseOutput, Limits, Rk4, State, StepInfo, integrate};
use gearsfd::model::{DIM, GearRotor, Journal};
mod common;
use common::simulate;
use gearsfd::case::{NoSink, Setup};

use gearsfd::vocab::DamperKind;
use std::ops::ControlFlow;

#[test]
fn film_only_dissipates_along_a_trajectory_and_its_work_per_period_is_positive() {
    let cfg = RunConfig::default();
    assert_eq!(cfg.damper, DamperKind::Sfd, "the SFD is the default damper");
    let setup = Setup::new(&cfg).unwrap();
    let speed = 6000.0;
    let mut m = GearRotor::new(&cfg.gears, speed, setup.dampers(&cfg, cfg.damper).unwrap());
    let (wn, b1) = (m.c.omega_n, m.c.b1);
    let period = m.period();
    let n = setup.rk4_steps_per_period(&cfg, speed);
    let mut rk = Rk4::with_steps_per_period(DIM, period, n).unwrap();
    let mut y = m.static_state();
    y[13] += 1.0;
    y[1] += 0.5;
    let mut st = State::new(0.0, y.to_vec());
    let mut films = setup.dampers(&cfg, cfg.damper).unwrap();
    let mut work = [0.0f64; 2];
    let mut prev: [Option<f64>; 2] = [None; 2];
    let mut worst_ratio = f64::NEG_INFINITY;
    let mut obs = |info: &StepInfo, s: &State, _: &dyn DenseOutput| {
        for k in 0..2 {
            let b = 4 * k;
            let j = Journal {
                x_m: s.y[b] * b1,
                y_m: s.y[b + 2] * b1,
                vx_m_s: s.y[b + 1] * b1 * wn,
                vy_m_s: s.y[b + 3] * b1 * wn,
            };
            let f = films[k].as_mut().unwrap().evaluate(&j, false).unwrap().force_n;
            let p = f[0] * j.vx_m_s + f[1] * j.vy_m_s;
            let v = j.vx_m_s.hypot(j.vy_m_s);
            if v > 0.0 {
                worst_ratio = worst_ratio.max(p / (f[0].hypot(f[1]) * v + 1e-300));
            }
            if let Some(p0) = prev[k] {
                work[k] -= 0.5 * (p0 + p) * (info.t_new - info.t_old) / wn;
            }
            prev[k] = Some(p);
        }
        ControlFlow::Continue(())
    };
    integrate(&mut m, &mut rk, &mut st, 20.0 * period, &Limits::default(), &mut obs).unwrap();
    // F·v ≤ 0 at every step (the film is passive): F·v/(|F||v|) stays negative.
    assert!(worst_ratio < 0.0, "F·v/(|F||v|) reached {worst_ratio}");
    for (k, w) in work.iter().enumerate() {
        assert!(*w > 0.0, "film work at damper {} over 20 periods: {w} J", k + 1);
    }
    // The case summary integrates the same power: positive dissipation at both dampers.
    let r = simulate(&cfg, &setup, speed, cfg.damper, &mut NoSink);
    let film = r.summary.film.unwrap();
    for f in &film {
        assert!(f.dissipated_power_w > 0.0 && f.work_per_period_j > 0.0, "{f:?}");
        let eps = f.max_eccentricity_ratio.unwrap();
        // docs/parameters.md: static ε ≈ 0.38, dynamic ε ≤ 0.41 for the default set
        assert!(eps > 0.37 && eps < 0.45, "max ε = {eps}");
    }
    let re = r.summary.squeeze_reynolds_number.unwrap();
    let expected = 860.0 * cfg.gears.mesh_frequencies_rad_s(speed)[0] * 1.5e-4f64.powi(2) / 0.020;
    assert!((re - expected).abs() < 1e-12 * expected, "{re} vs {expected}");
}

#[test]
fn sfd_lowers_lateral_ppv_at_4000_rpm() {
    let cfg = RunConfig::default();
    let setup = Setup::new(&cfg).unwrap();
    let with = simulate(&cfg, &setup, 4000.0, cfg.damper, &mut NoSink).summary;
    let without = simulate(&cfg, &setup, 4000.0, DamperKind::None, &mut NoSink).summary;
    assert!(with.damper.starts_with("sfd gumbel"), "{}", with.damper);
    assert_eq!(without.damper, "none");
    // the journals carried by the dampers: gear 1 (x1, y1) and the intermediate shaft (x2, y2)
    for k in ["x1_m", "y1_m", "x2_m", "y2_m"] {
        let (a, b) = (with.ppv_um[k], without.ppv_um[k]);
        assert!(a < b, "{k}: PPV with SFD {a} µm, without {b} µm");
    }
    // at gear 1 the reduction is large (docs/parameters.md: "roughly 2–4 times" at low speed)
    let ratio = without.ppv_um["y1_m"] / with.ppv_um["y1_m"];
    assert!(ratio > 2.0 && ratio < 4.0, "y1 reduction {ratio}");
}

#[test]
fn eccentricity_limit_is_a_clear_error_naming_time_and_position() {
    // A tiny clearance and a violent kick push the journal to ε_max: the run stops with the film's message.
    let mut cfg = RunConfig::default();
    cfg.sfd.clearance_m = 7.0e-5; // static ε ≈ 0.81, still accepted
    let setup = Setup::new(&cfg).unwrap();
    let mut m = GearRotor::new(&cfg.gears, 5000.0, setup.dampers(&cfg, cfg.damper).unwrap());
    let mut y = m.static_state();
    y[1] += 40.0;
    let mut st = State::new(0.0, y.to_vec());
    let mut rk = Rk4::with_steps_per_period(DIM, m.period(), 200).unwrap();
    let t_end = 50.0 * m.period();
    let err =
        integrate(&mut m, &mut rk, &mut st, t_end, &Limits::default(), &mut ()).unwrap_err().to_string();
    assert!(err.starts_with("right-hand side failed: damper 1 at t = "), "{err}");
    assert!(
        err.contains("SFD-002 eccentricity ratio") && err.contains("eps_max = 0.95 at journal position x = "),
        "{err}"
    );
}

#[test]
fn dopri5_and_rk4_runs_agree_with_and_without_sfd() {
    // The same case through both integrators (DP5 at tight tolerances): the summaries must agree to the RK4
    // discretisation error.
    let mut cfg = RunConfig::default();
    cfg.output.window_periods = 16;
    cfg.output.recorded_periods = 16;
    cfg.integrator.transient_s = Some(0.05);
    let setup = Setup::new(&cfg).unwrap();
    let mut dp = cfg.clone();
    dp.integrator.method = gearsfd::config::Method::Dopri5;
    dp.integrator.abstol = 1e-11;
    dp.integrator.reltol = 1e-11;
    for with in [true, false] {
        let a = simulate(&cfg, &setup, 6000.0, if with { cfg.damper } else { DamperKind::None }, &mut NoSink)
            .summary;
        let b = simulate(&dp, &setup, 6000.0, if with { dp.damper } else { DamperKind::None }, &mut NoSink)
            .summary;
        assert_eq!(a.method, "rk4");
        assert_eq!(b.method, "dopri5");
        assert!(b.steps.rejected < b.steps.accepted / 10, "{:?}", b.steps);
        for k in ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"] {
            let (x, y) = (a.ppv_um[k], b.ppv_um[k]);
            assert!((x - y).abs() < 2e-3 * y, "with SFD {with}, {k}: RK4 {x} µm vs DP5 {y} µm");
        }
        let (fa, fb) = (a.stages[0].mesh_force_n.max, b.stages[0].mesh_force_n.max);
        assert!((fa - fb).abs() < 2e-3 * fb, "{fa} vs {fb}");
    }
}
