//! Benchmarks of the analysis layer on the shared reference systems (`gearsfd::analysis::reference`).

use divan::{Bencher, black_box};
use gearsfd::analysis::reference::{Duffing, Lorenz};
use gearsfd::analysis::{
    Fft, HouseholderQr, Integrator, LyapunovSettings, ShootingSettings, find_periodic_orbit,
    lyapunov_spectrum, monodromy,
};
use gearsfd::integrate::{Limits, Rk4, State, integrate};
use nalgebra::Complex;

const DUFFING: Duffing = Duffing { zeta: 0.05, beta: 0.2, force: 0.3, omega: 1.3 };
const STEPS: u32 = 400;

fn main() {
    divan::main();
}

/// Full Lorenz spectrum over 100 time units (RK4, h = 0.002, Δt = 1, 10 settling intervals).
#[divan::bench(sample_count = 10)]
fn lyapunov_lorenz_100() -> f64 {
    let mut sys = Lorenz::default();
    let mut s = LyapunovSettings::new(1.0, 100);
    s.settle_intervals = 10;
    s.integrator = Integrator::Rk4 { steps_per_period: 500 };
    lyapunov_spectrum(&mut sys, 0.0, black_box(&[1.0, 1.0, 20.0]), &s).map_or(f64::NAN, |l| l.exponents[0])
}

fn duffing_transient() -> Vec<f64> {
    let mut sys = DUFFING;
    let t = sys.period();
    let mut rk4 = Rk4::with_steps_per_period(2, t, STEPS).unwrap_or_else(|e| panic!("{e}"));
    let mut state = State::new(0.0, vec![0.0, 0.0]);
    integrate(&mut sys, &mut rk4, &mut state, 20.0 * t, &Limits::default(), &mut ())
        .unwrap_or_else(|e| panic!("{e}"));
    state.y
}

/// One monodromy matrix of the Duffing oscillator (RK4, 400 steps per period).
#[divan::bench]
fn monodromy_duffing(bencher: Bencher) {
    let y = duffing_transient();
    let t = DUFFING.period();
    let integ = Integrator::Rk4 { steps_per_period: STEPS };
    bencher.bench(|| {
        let mut sys = DUFFING;
        monodromy(&mut sys, 20.0 * t, black_box(&y), t, 1, &integ, &Limits::default())
            .map_or(f64::NAN, |m| m.phi[0])
    });
}

/// One shooting solve (n = 1) of the Duffing oscillator from a transient state.
#[divan::bench]
fn shooting_duffing(bencher: Bencher) {
    let y = duffing_transient();
    let t = DUFFING.period();
    let mut s = ShootingSettings::new(t);
    s.integrator = Integrator::Rk4 { steps_per_period: STEPS };
    s.max_periods = 1;
    bencher.bench(|| {
        let mut sys = DUFFING;
        find_periodic_orbit(&mut sys, 20.0 * t, black_box(&y), &s).map(|r| r.orbit().map(|o| o.iterations))
    });
}

/// Householder QR of a 16×16 matrix (thin Q and R).
#[divan::bench]
fn qr_16x16(bencher: Bencher) {
    let n = 16;
    let a: Vec<f64> = (0..n * n)
        .map(|k| ((k * 7919) % 101) as f64 / 101.0 - 0.5 + if k % 17 == 0 { 2.0 } else { 0.0 })
        .collect();
    let mut qr = HouseholderQr::new(n, n).unwrap_or_else(|e| panic!("{e}"));
    let (mut q, mut r) = (vec![0.0; n * n], vec![0.0; n * n]);
    bencher.bench_local(|| {
        let ok = qr.decompose(black_box(&a), &mut q, &mut r).is_ok();
        black_box((ok, r[0]))
    });
}

/// FFT of 4096 complex points (radix-2).
#[divan::bench]
fn fft_4096(bencher: Bencher) {
    let n = 4096;
    let x: Vec<Complex<f64>> = (0..n).map(|j| Complex::new((j as f64 * 0.37).sin(), 0.0)).collect();
    let mut fft = Fft::new(n).unwrap_or_else(|e| panic!("{e}"));
    let mut buf = x.clone();
    bencher.bench_local(|| {
        buf.copy_from_slice(&x);
        let ok = fft.forward(black_box(&mut buf)).is_ok();
        black_box((ok, buf[1]))
    });
}
