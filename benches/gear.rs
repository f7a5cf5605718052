//! The full gear model with squeeze-film dampers: one system period (fast evaluator vs per-call FEM), the
//! 16-exponent Lyapunov spectrum over 1000 periods at 8000 rpm, one monodromy matrix, one shooting solve, and
//! the pieces of the spectrum's cost (RHS + Jacobian, tangent RHS = + J·Φ, 16×16 QR).
//! Run: `cargo bench --bench gear`.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use divan::{Bencher, black_box};
use gearsfd::analysis::{
    HouseholderQr, Integrator, LyapunovSettings, ShootingSettings, Tangent, find_periodic_orbit,
    lyapunov_spectrum, monodromy,
};
use gearsfd::case::{CaseSpec, Completion, Interrupt, NoSink, Setup, run_case};
use gearsfd::config::RunConfig;
use gearsfd::integrate::{Jacobian, Limits, OdeSystem, Rk4, State, integrate};
use gearsfd::model::{DIM, GearRotor};
use gearsfd::sfd::EvaluatorMode;

fn main() {
    divan::main();
}

const RPM: f64 = 8000.0;

struct Prepared {
    cfg: RunConfig,
    setup: Setup,
    y: [f64; DIM],
    tau: f64,
}

fn prepared(mode: EvaluatorMode) -> Prepared {
    let mut cfg = RunConfig::default();
    cfg.sfd.mode = mode;
    let setup = Setup::new(&cfg).unwrap();
    // the steady state reached with the fast evaluator (a representative point on the attractor)
    let fast = RunConfig::default();
    let fast_setup = Setup::new(&fast).unwrap();
    let spec = CaseSpec::single(&fast, &fast_setup, RPM);
    let Completion::Done(r) = run_case(&fast, &fast_setup, &spec, &mut NoSink, &Interrupt::never()).unwrap()
    else {
        unreachable!()
    };
    // cases end at excitation phase 0
    Prepared { cfg, setup, y: r.end_state, tau: 0.0 }
}

fn model(p: &Prepared, sfd: bool) -> GearRotor {
    GearRotor::new(
        &p.cfg.gears,
        RPM,
        if sfd { p.setup.dampers(&p.cfg, p.cfg.damper).unwrap() } else { [None, None] },
    )
}

#[divan::bench(args = ["fast", "exact"])]
fn period_rk4_with_two_sfds(b: Bencher, mode: &str) {
    let p = prepared(if mode == "fast" { EvaluatorMode::Fast } else { EvaluatorMode::Exact });
    let mut m = model(&p, true);
    let n = p.setup.rk4_steps_per_period(&p.cfg, RPM);
    let mut rk = Rk4::with_steps_per_period(DIM, m.period(), n).unwrap();
    let mut st = State::new(p.tau, p.y.to_vec());
    let mut k = 0.0;
    let period = m.period();
    b.bench_local(|| {
        k += 1.0;
        integrate(&mut m, &mut rk, &mut st, p.tau + k * period, &Limits::default(), &mut ()).unwrap();
    });
}

#[divan::bench(args = [false, true], sample_count = 5, sample_size = 1)]
fn lyapunov_16_exponents_1000_periods(b: Bencher, sfd: bool) {
    let p = prepared(EvaluatorMode::Fast);
    let mut m = model(&p, sfd);
    let mut ls = LyapunovSettings::new(m.period(), 1000);
    ls.settle_intervals = 0;
    ls.integrator = Integrator::Rk4 { steps_per_period: p.setup.rk4_steps_per_period(&p.cfg, RPM) };
    b.bench_local(|| black_box(lyapunov_spectrum(&mut m, p.tau, &p.y, &ls).unwrap()));
}

#[divan::bench(args = [false, true])]
fn monodromy_one_period(b: Bencher, sfd: bool) {
    let p = prepared(EvaluatorMode::Fast);
    let mut m = model(&p, sfd);
    let integ = Integrator::Rk4 { steps_per_period: p.setup.rk4_steps_per_period(&p.cfg, RPM) };
    let period = m.period();
    b.bench_local(|| {
        black_box(monodromy(&mut m, p.tau, &p.y, period, 1, &integ, &Limits::default()).unwrap())
    });
}

#[divan::bench(args = [false, true])]
fn shooting_from_steady_state(b: Bencher, sfd: bool) {
    let p = prepared(EvaluatorMode::Fast);
    let mut m = model(&p, sfd);
    let mut ss = ShootingSettings::new(m.period());
    ss.integrator = Integrator::Rk4 { steps_per_period: p.setup.rk4_steps_per_period(&p.cfg, RPM) };
    b.bench_local(|| black_box(find_periodic_orbit(&mut m, p.tau, &p.y, &ss).unwrap()));
}

#[divan::bench(args = [false, true])]
fn split_rhs_and_jacobian(b: Bencher, sfd: bool) {
    let p = prepared(EvaluatorMode::Fast);
    let mut m = model(&p, sfd);
    let (mut dy, mut jac) = ([0.0; DIM], [0.0; DIM * DIM]);
    let mut t = p.tau;
    b.bench_local(|| {
        t += 1e-3;
        m.rhs_and_jacobian(t, black_box(&p.y), &mut dy, &mut jac).unwrap();
    });
}

#[divan::bench(args = [false, true])]
fn split_tangent_rhs(b: Bencher, sfd: bool) {
    let p = prepared(EvaluatorMode::Fast);
    let mut m = model(&p, sfd);
    let mut tan = Tangent::new(&mut m, DIM).unwrap();
    let st = tan.initial_state(p.tau, &p.y).unwrap();
    let mut dy = vec![0.0; st.y.len()];
    let mut t = p.tau;
    b.bench_local(|| {
        t += 1e-3;
        tan.rhs(t, black_box(&st.y), &mut dy).unwrap();
    });
}

#[divan::bench]
fn split_qr_16x16(b: Bencher) {
    let mut qr = HouseholderQr::new(DIM, DIM).unwrap();
    let frame: Vec<f64> = (0..DIM * DIM).map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5).collect();
    let mut work = frame.clone();
    let (mut q, mut r) = (vec![0.0; DIM * DIM], vec![0.0; DIM * DIM]);
    let mut rd = vec![0.0; DIM];
    b.bench_local(|| {
        work.copy_from_slice(&frame);
        qr.orthonormalize(&mut work, &mut r, &mut q, &mut rd).unwrap();
    });
}
