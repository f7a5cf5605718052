//! Peak-to-peak value, FFT against the plain DFT, amplitude spectrum of a known two-tone signal.

// In tests a panic is the failure report.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;

use gearsfd::analysis::{Fft, Window, amplitude_spectrum, dft, peak_to_peak};
use nalgebra::Complex;

#[test]
fn peak_to_peak_of_known_signal() {
    // 1 + 3 sin(2πj/40): 40 samples per cycle include both extremes, so PPV = 6.
    let x: Vec<f64> = (0..400).map(|j| 1.0 + 3.0 * (2.0 * PI * j as f64 / 40.0).sin()).collect();
    let ppv = peak_to_peak(&x).unwrap();
    assert!((ppv - 6.0).abs() < 1e-12, "PPV = {ppv}");
    assert!(peak_to_peak(&[]).is_err());
    assert!(peak_to_peak(&[1.0, f64::NAN]).is_err());
}

fn random(n: usize, seed: &mut u64) -> Vec<Complex<f64>> {
    let mut r = || {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..n).map(|_| Complex::new(r(), r())).collect()
}

/// Radix-2 and Bluestein FFT agree with the O(N²) DFT to 1e-12 (relative to the largest coefficient).
#[test]
fn fft_matches_dft() {
    let mut seed = 99;
    for n in [1usize, 2, 8, 1024, 3, 97, 1000, 1536] {
        let x = random(n, &mut seed);
        let reference = dft(&x);
        let mut y = x.clone();
        Fft::new(n).unwrap().forward(&mut y).unwrap();
        let scale = reference.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let err = y.iter().zip(&reference).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max) / scale;
        println!("n = {n}: max relative FFT−DFT difference {err:e}");
        assert!(err < 1e-12, "n = {n}: {err:e}");
    }
}

/// Two tones at bin-centred frequencies read their amplitudes (Hann, coherent-gain corrected) to 1e-3 relative
/// (here to ~1e-12) at their frequencies; also with a non-power-of-two length and in mesh orders.
#[test]
fn two_tone_amplitudes_and_frequencies() {
    for n in [4096usize, 3000] {
        let dt = 1e-4; // 10 kHz
        let df = 1.0 / (n as f64 * dt);
        let (k1, k2) = (100usize, 347usize);
        let (a1, a2) = (2.5, 0.4);
        let x: Vec<f64> = (0..n)
            .map(|j| {
                let t = j as f64 * dt;
                0.7 + a1 * (2.0 * PI * k1 as f64 * df * t).cos()
                    + a2 * (2.0 * PI * k2 as f64 * df * t + 1.0).sin()
            })
            .collect();
        let f_mesh = k1 as f64 * df;
        let s = amplitude_spectrum(&x, dt, Window::Hann, Some(f_mesh)).unwrap();
        assert_eq!(s.frequency_hz.len(), n / 2 + 1);
        assert!((s.resolution_hz - df).abs() < 1e-12);
        let (kp, ap) = s.peak().unwrap();
        assert_eq!(kp, k1);
        assert!((ap - a1).abs() < 1e-3 * a1, "A1 = {ap}");
        assert!((s.amplitude[k2] - a2).abs() < 1e-3 * a2, "A2 = {}", s.amplitude[k2]);
        assert!((s.amplitude[0] - 0.7).abs() < 1e-3 * 0.7, "DC = {}", s.amplitude[0]);
        assert!((s.frequency_hz[k2] - k2 as f64 * df).abs() < 1e-9);
        let orders = s.order.as_ref().unwrap();
        assert!((orders[k1] - 1.0).abs() < 1e-12 && (orders[k2] - 3.47).abs() < 1e-12);
        println!(
            "n = {n}: A({:.3} Hz) = {:.12}, A({:.3} Hz) = {:.12}, DC {:.12}",
            s.frequency_hz[k1], ap, s.frequency_hz[k2], s.amplitude[k2], s.amplitude[0]
        );
        // Rectangular window: exact too at bin centres.
        let r = amplitude_spectrum(&x, dt, Window::Rectangular, None).unwrap();
        assert!((r.amplitude[k1] - a1).abs() < 1e-9 && (r.amplitude[k2] - a2).abs() < 1e-9);
    }
}
