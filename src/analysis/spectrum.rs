//! Peak-to-peak values and single-sided amplitude spectra of sampled histories.
//!
//! FFT: iterative radix-2 Cooley–Tukey (Cooley & Tukey, Math. Comp. 19 (1965) 297–301) for powers of two and
//! Bluestein's chirp-z algorithm (Bluestein, IEEE Trans. Audio Electroacoust. 18 (1970) 451–455) on top of it
//! for any other length; [`dft`] is the plain `O(N²)` definition used as the test oracle.
//!
//! Amplitude spectrum (Heinzel, Rüdiger & Schilling, "Spectrum and spectral density estimation by the DFT",
//! MPI Hannover 2002, §9): `A_k = 2 |X_k| / Σ w_j` for `0 < k < N/2` and `|X_k| / Σ w_j` at DC and Nyquist, so a
//! sinusoid of amplitude `A` at a bin frequency reads `A` whatever the window (coherent-gain correction).
//! The Hann window is the periodic (DFT-even) one, `w_j = ½(1 − cos(2πj/N))`.

use nalgebra::Complex;
use std::f64::consts::PI;

use super::{AnalysisError, check_finite, positive};

/// Peak-to-peak value `max − min` of a history (e.g. a lateral displacement over the last periods).
pub fn peak_to_peak(x: &[f64]) -> Result<f64, AnalysisError> {
    if x.is_empty() {
        return Err(AnalysisError::TooFewSamples { what: "peak-to-peak", needed: 1, found: 0 });
    }
    check_finite("sample", x)?;
    let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    Ok(hi - lo)
}

/// Radix-2 plan of length `m` (a power of two).
#[derive(Debug, Clone)]
struct Radix2 {
    m: usize,
    twiddle: Vec<Complex<f64>>,
    bitrev: Vec<usize>,
}

impl Radix2 {
    fn new(m: usize) -> Self {
        let bits = m.trailing_zeros();
        let bitrev =
            (0..m).map(|i| if m == 1 { 0 } else { i.reverse_bits() >> (usize::BITS - bits) }).collect();
        let twiddle = (0..m / 2).map(|j| Complex::from_polar(1.0, -2.0 * PI * j as f64 / m as f64)).collect();
        Self { m, twiddle, bitrev }
    }

    /// In-place forward transform `X_k = Σ x_j e^{−2πijk/m}`.
    fn forward(&self, a: &mut [Complex<f64>]) {
        let m = self.m;
        for i in 0..m {
            let j = self.bitrev[i];
            if j > i {
                a.swap(i, j);
            }
        }
        let mut len = 2;
        while len <= m {
            let half = len / 2;
            let stride = m / len;
            for start in (0..m).step_by(len) {
                for j in 0..half {
                    let w = self.twiddle[j * stride];
                    let u = a[start + j];
                    let v = a[start + j + half] * w;
                    a[start + j] = u + v;
                    a[start + j + half] = u - v;
                }
            }
            len *= 2;
        }
    }

    /// In-place inverse transform including the `1/m` factor.
    fn inverse(&self, a: &mut [Complex<f64>]) {
        for v in a.iter_mut() {
            *v = v.conj();
        }
        self.forward(a);
        let s = 1.0 / self.m as f64;
        for v in a.iter_mut() {
            *v = v.conj() * s;
        }
    }
}

/// Bluestein data for a length that is not a power of two.
#[derive(Debug, Clone)]
struct Bluestein {
    inner: Radix2,
    chirp: Vec<Complex<f64>>,
    kernel: Vec<Complex<f64>>,
    buf: Vec<Complex<f64>>,
}

/// A forward FFT plan of any length `n ≥ 1`; transforms in place without allocating.
#[derive(Debug, Clone)]
pub struct Fft {
    n: usize,
    radix2: Option<Radix2>,
    bluestein: Option<Bluestein>,
}

impl Fft {
    /// A plan for length `n`.
    pub fn new(n: usize) -> Result<Self, AnalysisError> {
        if n == 0 {
            return Err(AnalysisError::TooFewSamples { what: "FFT", needed: 1, found: 0 });
        }
        if n.is_power_of_two() {
            return Ok(Self { n, radix2: Some(Radix2::new(n)), bluestein: None });
        }
        let m = (2 * n - 1).next_power_of_two();
        let inner = Radix2::new(m);
        // c_j = exp(−iπ j²/n), with j² reduced mod 2n for accuracy.
        let two_n = 2 * n as u128;
        let chirp: Vec<Complex<f64>> = (0..n)
            .map(|j| {
                let q = (j as u128 * j as u128) % two_n;
                Complex::from_polar(1.0, -PI * q as f64 / n as f64)
            })
            .collect();
        let mut kernel = vec![Complex::new(0.0, 0.0); m];
        kernel[0] = chirp[0].conj();
        for l in 1..n {
            kernel[l] = chirp[l].conj();
            kernel[m - l] = chirp[l].conj();
        }
        inner.forward(&mut kernel);
        let buf = vec![Complex::new(0.0, 0.0); m];
        Ok(Self { n, radix2: None, bluestein: Some(Bluestein { inner, chirp, kernel, buf }) })
    }

    /// Transform length.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false (a plan has length ≥ 1).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// In-place forward transform `X_k = Σ_j x_j e^{−2πijk/n}`.
    pub fn forward(&mut self, data: &mut [Complex<f64>]) -> Result<(), AnalysisError> {
        if data.len() != self.n {
            return Err(AnalysisError::DimensionMismatch {
                what: "FFT input",
                expected: self.n,
                found: data.len(),
            });
        }
        if let Some(r) = &self.radix2 {
            r.forward(data);
            return Ok(());
        }
        if let Some(b) = &mut self.bluestein {
            // X_k = c_k Σ_j (x_j c_j) conj(c_{k−j}): a convolution done with the inner radix-2 FFT.
            b.buf.fill(Complex::new(0.0, 0.0));
            for j in 0..self.n {
                b.buf[j] = data[j] * b.chirp[j];
            }
            b.inner.forward(&mut b.buf);
            for (v, w) in b.buf.iter_mut().zip(&b.kernel) {
                *v *= w;
            }
            b.inner.inverse(&mut b.buf);
            for k in 0..self.n {
                data[k] = b.buf[k] * b.chirp[k];
            }
        }
        Ok(())
    }
}

/// The plain discrete Fourier transform `X_k = Σ_j x_j e^{−2πijk/n}` (`O(n²)`, exponent reduced mod n).
pub fn dft(x: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let n = x.len();
    (0..n)
        .map(|k| {
            x.iter()
                .enumerate()
                .map(|(j, v)| v * Complex::from_polar(1.0, -2.0 * PI * ((j * k) % n) as f64 / n as f64))
                .sum()
        })
        .collect()
}

/// Analysis window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Window {
    /// No window (exact for bin-centred tones, leaks otherwise).
    Rectangular,
    /// Periodic Hann window.
    Hann,
}

impl Window {
    fn weight(&self, j: usize, n: usize) -> f64 {
        match self {
            Self::Rectangular => 1.0,
            Self::Hann => 0.5 * (1.0 - (2.0 * PI * j as f64 / n as f64).cos()),
        }
    }
}

/// A single-sided amplitude spectrum.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Spectrum {
    /// Bin frequencies `k / (N·dt)`, `k = 0 … ⌊N/2⌋`, in Hz.
    pub frequency_hz: Vec<f64>,
    /// Amplitudes (units of the signal), corrected for the window's coherent gain.
    pub amplitude: Vec<f64>,
    /// Frequencies in orders of the reference frequency (e.g. the mesh frequency), if one was given.
    pub order: Option<Vec<f64>>,
    /// Bin spacing `1/(N·dt)` in Hz.
    pub resolution_hz: f64,
}

impl Spectrum {
    /// Index and amplitude of the largest bin above DC.
    pub fn peak(&self) -> Option<(usize, f64)> {
        self.amplitude.iter().copied().enumerate().skip(1).max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// Single-sided amplitude spectrum of `x` sampled every `dt_s` seconds, with `window`; `reference_hz` adds the
/// frequency axis in orders of that frequency.
pub fn amplitude_spectrum(
    x: &[f64],
    dt_s: f64,
    window: Window,
    reference_hz: Option<f64>,
) -> Result<Spectrum, AnalysisError> {
    let n = x.len();
    if n < 2 {
        return Err(AnalysisError::TooFewSamples { what: "amplitude spectrum", needed: 2, found: n });
    }
    positive("dt_s", dt_s)?;
    if let Some(f) = reference_hz {
        positive("reference_hz", f)?;
    }
    check_finite("sample", x)?;
    let mut data: Vec<Complex<f64>> =
        x.iter().enumerate().map(|(j, &v)| Complex::new(v * window.weight(j, n), 0.0)).collect();
    let gain: f64 = (0..n).map(|j| window.weight(j, n)).sum();
    Fft::new(n)?.forward(&mut data)?;
    let bins = n / 2 + 1;
    let resolution_hz = 1.0 / (n as f64 * dt_s);
    let amplitude = (0..bins)
        .map(|k| {
            let single = if k == 0 || (n.is_multiple_of(2) && k == n / 2) { 1.0 } else { 2.0 };
            single * data[k].norm() / gain
        })
        .collect();
    let frequency_hz: Vec<f64> = (0..bins).map(|k| k as f64 * resolution_hz).collect();
    let order = reference_hz.map(|f| frequency_hz.iter().map(|v| v / f).collect());
    Ok(Spectrum { frequency_hz, amplitude, order, resolution_hz })
}
