//! Interpolated spectral peaks: tones on a bin and half-way between bins read back within 0.1 bin in
//! frequency and 1 % in amplitude, with both windows; the window choice follows the recorded span.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use gearsfd::analysis::{Window, amplitude_spectrum};
use gearsfd_analyze::peaks::find_peaks;
use gearsfd_analyze::spectrum::choose_window;

fn tones(n: usize, dt: f64, list: &[(f64, f64, f64)]) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            list.iter().map(|&(a, f, ph)| a * (std::f64::consts::TAU * f * t + ph).sin()).sum()
        })
        .collect()
}

#[test]
fn tones_on_bins_and_at_half_bin_offsets_are_recovered() {
    let (n, dt) = (4096usize, 1e-4);
    let bin = 1.0 / (n as f64 * dt);
    for window in [Window::Rectangular, Window::Hann] {
        for offset in [0.0, 0.25, 0.5] {
            let f1 = (300.0 + offset) * bin;
            let f2 = (1000.0 + offset) * bin;
            let x = tones(n, dt, &[(2.0, f1, 0.3), (0.3, f2, 1.1)]);
            let s = amplitude_spectrum(&x, dt, window, None).unwrap();
            let peaks = find_peaks(&s, window, 2, 1e-3);
            assert_eq!(peaks.len(), 2, "{window:?} offset {offset}: {peaks:?}");
            for (p, (a, f)) in peaks.iter().zip([(2.0, f1), (0.3, f2)]) {
                let df = (p.frequency_hz - f).abs() / bin;
                let da = (p.amplitude / a - 1.0).abs();
                assert!(df <= 0.1, "{window:?} offset {offset}: frequency off by {df} bins");
                assert!(
                    da <= 0.01,
                    "{window:?} offset {offset}: amplitude {} for {a} ({:.3} %)",
                    p.amplitude,
                    100.0 * da
                );
            }
        }
    }
}

#[test]
fn the_window_follows_the_span_of_the_history() {
    let t = 6e-4;
    // 8 periods × 32 samples + 1 (both ends recorded): the last sample is left out, rectangular
    let (used, w, periods, _) = choose_window(257, t / 32.0, t);
    assert_eq!((used, w, periods), (256, Window::Rectangular, 8.0));
    let (used, w, _, _) = choose_window(256, t / 32.0, t);
    assert_eq!((used, w), (256, Window::Rectangular));
    let (used, w, periods, why) = choose_window(250, t / 32.0, t);
    assert_eq!((used, w), (250, Window::Hann));
    assert!((periods - 250.0 / 32.0).abs() < 1e-12 && why.starts_with("Hann"), "{why}");
}
