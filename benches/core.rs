//! Core benchmarks: right-hand side, Jacobian, one system period with RK4 and Dopri5 (no film force).
//! Run: `cargo bench --bench core`.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use divan::{Bencher, black_box};
use gearsfd::case::Setup;
use gearsfd::config::RunConfig;
use gearsfd::integrate::{Dopri5, Jacobian, Limits, OdeSystem, Rk4, State, Tolerances, integrate};
use gearsfd::model::{DIM, GearRotor};

fn main() {
    divan::main();
}

fn model(rpm: f64) -> (GearRotor, [f64; DIM]) {
    let cfg = RunConfig::default();
    let m = GearRotor::new(&cfg.gears, rpm, [None, None]);
    let mut y = m.static_state();
    y[13] += 0.3;
    (m, y)
}

#[divan::bench]
fn rhs(b: Bencher) {
    let (mut m, y) = model(8000.0);
    let mut dy = [0.0; DIM];
    let mut t = 0.0;
    b.bench_local(|| {
        t += 0.01; // a new time each call: no excitation cache hit
        m.rhs(black_box(t), black_box(&y), &mut dy).unwrap();
        black_box(&dy);
    });
}

#[divan::bench]
fn rhs_and_jacobian(b: Bencher) {
    let (mut m, y) = model(8000.0);
    let mut dy = [0.0; DIM];
    let mut jac = [0.0; DIM * DIM];
    let mut t = 0.0;
    b.bench_local(|| {
        t += 0.01;
        m.rhs_and_jacobian(black_box(t), black_box(&y), &mut dy, &mut jac).unwrap();
        black_box(&jac);
    });
}

#[divan::bench(args = [4000.0, 8000.0, 16000.0])]
fn period_rk4_default_steps(b: Bencher, rpm: f64) {
    let cfg = RunConfig::default();
    let (mut m, y) = model(rpm);
    let n = Setup::new(&cfg).unwrap().rk4_steps_per_period(&cfg, rpm);
    let mut rk = Rk4::with_steps_per_period(DIM, m.period(), n).unwrap();
    let mut st = State::new(0.0, y.to_vec());
    let mut k = 0.0;
    b.bench_local(|| {
        k += 1.0;
        let t_end = k * m.period();
        integrate(&mut m, &mut rk, &mut st, t_end, &Limits::default(), &mut ()).unwrap();
    });
}

#[divan::bench(args = [4000.0, 8000.0, 16000.0])]
fn period_dopri5_1e_8(b: Bencher, rpm: f64) {
    let (mut m, y) = model(rpm);
    let mut dp =
        Dopri5::new(DIM, Tolerances { abstol: 1e-8, reltol: 1e-8 }).unwrap().with_max_step(m.period() / 8.0);
    let mut st = State::new(0.0, y.to_vec());
    let mut k = 0.0;
    b.bench_local(|| {
        k += 1.0;
        let t_end = k * m.period();
        integrate(&mut m, &mut dp, &mut st, t_end, &Limits::default(), &mut ()).unwrap();
    });
}
