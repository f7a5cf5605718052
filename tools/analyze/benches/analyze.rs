//! Benchmarks of gearsfd-analyze: `cargo bench -p gearsfd-analyze`. The data-driven λ1 on 20 000 samples
//! (the size of the tests' Lorenz series), and the per-case spectrum. Whole-file commands (summary, plot,
//! report on a large recording) are timed with `/usr/bin/time -v` (see the README).

use gearsfd::analysis::reference::{henon_x, lorenz_x};
use gearsfd_analyze::datalyap::estimate;

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 5)]
fn lyapunov_data_lorenz_20000(b: divan::Bencher) {
    let x = lorenz_x(20_000, 0.01, 50.0).unwrap_or_default();
    b.bench(|| estimate(divan::black_box(&x), 0.01));
}

#[divan::bench(sample_count = 5)]
fn lyapunov_data_henon_20000(b: divan::Bencher) {
    let x = henon_x(20_000);
    b.bench(|| estimate(divan::black_box(&x), 1.0));
}

#[divan::bench(sample_count = 20)]
fn spectrum_2048_samples(b: divan::Bencher) {
    let x: Vec<f64> = (0..2048).map(|i| (0.37 * i as f64).sin() + 0.2 * (1.9 * i as f64).cos()).collect();
    b.bench(|| {
        gearsfd::analysis::amplitude_spectrum(
            divan::black_box(&x),
            1e-4,
            gearsfd::analysis::Window::Rectangular,
            None,
        )
    });
}
