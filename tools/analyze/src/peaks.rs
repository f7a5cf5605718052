//! Spectral peaks with the frequency and amplitude corrected by interpolating the peak bin and its two
//! neighbours.
//!
//! A tone at `(k + δ)` bins, |δ| ≤ ½, leaks into the bins next to its nearest bin `k` by the window's
//! kernel; the ratio of the bin magnitudes gives δ, the kernel at δ the amplitude loss:
//! * rectangular window (Jain, Collins & Davis, IEEE Trans. Instrum. Meas. 28 (1979) 113–122): kernel
//!   |sin πd / πd|; with α = |X_{k±1}| / |X_k| for the larger neighbour, δ = ±α / (1 + α), and the amplitude is
//!   |X_k| · πδ / sin πδ;
//! * Hann window (Grandke, IEEE Trans. Instrum. Meas. 32 (1983) 350–355): kernel |sin πd / (πd (1 − d²))|;
//!   with the three bins a = |X_{k−1}|, m = |X_k|, b = |X_{k+1}|, δ = 2 (b − a) / (a + 2m + b), exact for
//!   this kernel, and the amplitude is m · πδ (1 − δ²) / sin πδ.
//!
//! Both kernels are the large-N limits of the discrete ones (relative error O((δ/N)²)); the amplitudes of
//! [`gearsfd::analysis::Spectrum`] are already corrected for the window's coherent gain (Heinzel et al.
//! 2002, §9), so an on-bin tone of amplitude A reads A and the correction only removes the scalloping loss.

use gearsfd::analysis::{Spectrum, Window};
use serde::Serialize;

/// One spectral peak.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Nearest bin.
    pub bin: usize,
    /// Offset from that bin in bins, |δ| ≤ ½.
    pub offset_bins: f64,
    /// Corrected frequency in Hz.
    pub frequency_hz: f64,
    /// Corrected amplitude (unit of the signal).
    pub amplitude: f64,
}

/// Offset and scalloping correction factor of a peak at bin `k` of `amplitude` for `window`.
pub fn interpolate(amplitude: &[f64], k: usize, window: Window) -> (f64, f64) {
    let m = amplitude[k];
    let a = if k > 0 { amplitude[k - 1] } else { 0.0 };
    let b = amplitude.get(k + 1).copied().unwrap_or(0.0);
    if m <= 0.0 {
        return (0.0, 1.0);
    }
    let delta = match window {
        Window::Rectangular => {
            if b >= a {
                let alpha = b / m;
                alpha / (1.0 + alpha)
            } else {
                let alpha = a / m;
                -alpha / (1.0 + alpha)
            }
        }
        Window::Hann => {
            let den = a + 2.0 * m + b;
            if den > 0.0 { 2.0 * (b - a) / den } else { 0.0 }
        }
    }
    .clamp(-0.5, 0.5);
    let x = std::f64::consts::PI * delta;
    let sinc = if delta.abs() < 1e-12 { 1.0 } else { x.sin() / x };
    let factor = match window {
        Window::Rectangular => 1.0 / sinc,
        Window::Hann => (1.0 - delta * delta) / sinc,
    };
    (delta, factor)
}

/// The `max_peaks` largest local maxima of `s` (above DC, at least `min_relative` of the largest bin),
/// corrected, by decreasing amplitude.
pub fn find_peaks(s: &Spectrum, window: Window, max_peaks: usize, min_relative: f64) -> Vec<Peak> {
    let amp = &s.amplitude;
    let n = amp.len();
    if n < 3 {
        return Vec::new();
    }
    let top = amp.iter().skip(1).copied().fold(0.0f64, f64::max);
    let mut candidates: Vec<usize> = (1..n)
        .filter(|&k| {
            let left = amp[k - 1];
            let right = amp.get(k + 1).copied().unwrap_or(0.0);
            amp[k] > left && amp[k] >= right && amp[k] >= min_relative * top && amp[k] > 0.0
        })
        .collect();
    candidates.sort_by(|&x, &y| amp[y].total_cmp(&amp[x]));
    candidates.truncate(max_peaks);
    candidates
        .into_iter()
        .map(|k| {
            let (delta, factor) = interpolate(amp, k, window);
            Peak {
                bin: k,
                offset_bins: delta,
                frequency_hz: (k as f64 + delta) * s.resolution_hz,
                amplitude: amp[k] * factor,
            }
        })
        .collect()
}
