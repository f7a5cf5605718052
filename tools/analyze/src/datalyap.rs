//! The largest Lyapunov exponent λ1 from a scalar time series, every parameter chosen from the data.
//!
//! 1. The series is standardised (mean 0, standard deviation 1).
//! 2. **Theiler window** w: the mean period, 1 / (mean frequency of the power spectrum), as Rosenstein,
//!    Collins & De Luca (Physica D 65 (1993) 117–134, §3) do; neighbours closer in time than w are excluded
//!    (Theiler, Phys. Rev. A 34 (1986) 2427).
//! 3. **Delay** τ: the first local minimum of the mutual information I(τ) (Fraser & Swinney, Phys. Rev. A 33
//!    (1986) 1134; here a [`MI_BINS`]-bin equiprobable partition), or the first lag at which the
//!    autocorrelation falls below 1/e if that comes earlier (for maps, whose mutual information decays
//!    over several iterates while their samples are already uncorrelated).
//! 4. **Embedding dimension** m: false nearest neighbours (Kennel, Brown & Abarbanel, Phys. Rev. A 45 (1992)
//!    3403): the smallest m ≤ [`MAX_DIM`] whose share of false neighbours (distance ratio > R_tol = 10, or
//!    distance in m + 1 dimensions > A_tol = 2 standard deviations) is below [`FNN_SHARE`]; else the m with
//!    the smallest share.
//! 5. **Attractor size** s: the RMS distance of the delay vectors from their centroid. Neighbour pairs closer
//!    than [`MIN_DISTANCE_FRACTION`] × s are excluded (identical points of an exactly periodic record: the
//!    nearest neighbour is dropped, not replaced by the next); if no pair is left the signal is reported
//!    "not applicable (periodic)".
//! 6. **Rosenstein** (1993): each delay vector's nearest allowed neighbour; the mean over pairs of ln of the
//!    distance after k steps, d(k), k = 0 … L − 1, with L = clamp(10 w, 30, N / 4).
//! 7. **Kantz** (Phys. Lett. A 185 (1994) 77–87): for up to [`KANTZ_REFERENCES`] reference vectors, all
//!    allowed neighbours within ε = [`KANTZ_RADIUS_FRACTION`] × s; S(k) = mean over references of ln of the
//!    mean distance of the neighbours' trajectories after k steps.
//! 8. **Fit range** from the plateau of the local slope: the local slope of the curve (least squares over
//!    ± h steps, h = max(1, L / 40)) is computed before the curve reaches 90 % of its rise; the plateau is
//!    the longest run of consecutive steps whose local slopes stay within ±[`PLATEAU_BAND`] of the run's mean
//!    (and the mean is positive); λ1 is the least-squares slope of the curve over that run. Without a
//!    plateau (a flat or decreasing curve: no exponential divergence), the whole curve after its first step
//!    is fitted (the first value is the minimum over the neighbour candidates, biased low by the selection).
//!
//! λ1 comes out per sample; × the sample rate gives 1/s. A series shorter than [`MIN_SAMPLES`] is refused.

use gearsfd::analysis::Fft;
use nalgebra::Complex;
use serde::Serialize;

use crate::kdtree::{Exclusion, KdTree};

/// Fewest samples accepted. Measured on the Lorenz x series of the tests (dt = 0.01): Rosenstein's estimate
/// is off by −29 % at 2048 samples, +34 % at 4096, +10 % at 5000, +6 % at 8000 and −6 % at 20 000 (see the
/// README). The producer's default history (64 periods × 32 samples + 1 = 2049) is refused: record a longer
/// history at the speed of interest.
pub const MIN_SAMPLES: usize = 8000;
/// Largest embedding dimension tried.
pub const MAX_DIM: usize = 10;
/// False-nearest-neighbour share below which a dimension is accepted.
pub const FNN_SHARE: f64 = 0.01;
/// Kennel et al.'s distance-ratio threshold.
pub const FNN_RTOL: f64 = 10.0;
/// Kennel et al.'s attractor-size threshold.
pub const FNN_ATOL: f64 = 2.0;
/// Reference points of the false-nearest-neighbour test (evenly spaced).
pub const FNN_REFERENCES: usize = 4000;
/// Bins of the mutual-information partition.
pub const MI_BINS: usize = 16;
/// Pairs closer than this fraction of the attractor size are excluded.
pub const MIN_DISTANCE_FRACTION: f64 = 1e-9;
/// Kantz neighbourhood radius as a fraction of the attractor size.
pub const KANTZ_RADIUS_FRACTION: f64 = 0.05;
/// Kantz reference points (evenly spaced).
pub const KANTZ_REFERENCES: usize = 2000;
/// Half-width of the plateau band, relative to the mean local slope.
pub const PLATEAU_BAND: f64 = 0.2;
/// The fit ends where the curve reaches this share of its rise.
pub const SATURATION_SHARE: f64 = 0.9;

/// Errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataLyapError {
    /// Too short.
    #[error("{found} samples; at least {needed} are needed for a data-driven λ1")]
    TooShort {
        /// Samples given.
        found: usize,
        /// Minimum.
        needed: usize,
    },
    /// A constant or non-finite series.
    #[error("{0}")]
    BadSeries(String),
}

/// The parameters chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Embedding {
    /// Delay in samples.
    pub delay: usize,
    /// How the delay was found.
    pub delay_method: String,
    /// Embedding dimension.
    pub dim: usize,
    /// False-neighbour share per dimension 1, 2, ….
    pub fnn_share: Vec<f64>,
    /// Theiler window in samples (mean period).
    pub theiler: usize,
    /// Attractor size (RMS radius of the delay vectors, standardised units).
    pub attractor_size: f64,
}

/// A divergence curve and its fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Method (`rosenstein`, `kantz`).
    pub method: String,
    /// The curve, one value per step (ln distance, standardised units).
    pub curve: Vec<f64>,
    /// Pairs (Rosenstein) or references with neighbours (Kantz).
    pub pairs: usize,
    /// First step of the fit.
    pub fit_start: usize,
    /// Last step of the fit (inclusive).
    pub fit_end: usize,
    /// Whether the fit range is a plateau of the local slope (else the fallback).
    pub plateau: bool,
    /// Slope per sample.
    pub lambda_per_sample: f64,
    /// Slope in 1/s.
    pub lambda_1_s: f64,
}

/// The outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LyapunovData {
    /// Samples.
    pub samples: usize,
    /// Sample interval in s.
    pub dt_s: f64,
    /// Parameters.
    pub embedding: Embedding,
    /// Rosenstein's estimate; `None`: not applicable (no valid pairs: periodic).
    pub rosenstein: Option<Estimate>,
    /// Kantz's estimate; `None` when no reference has a neighbour.
    pub kantz: Option<Estimate>,
}

impl LyapunovData {
    /// "not applicable (periodic)" or the value.
    pub fn verdict(&self) -> String {
        match &self.rosenstein {
            None => "not applicable (periodic)".into(),
            Some(e) => format!("{:.6} 1/s", e.lambda_1_s),
        }
    }
}

fn standardise(x: &[f64]) -> Result<Vec<f64>, DataLyapError> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(DataLyapError::BadSeries(format!("sample {i} is not finite")));
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    if var <= 0.0 || !var.is_finite() {
        return Err(DataLyapError::BadSeries("the series is constant".into()));
    }
    let sd = var.sqrt();
    Ok(x.iter().map(|v| (v - mean) / sd).collect())
}

/// Mean period in samples: 1 / mean frequency of the power spectrum (Rosenstein et al. 1993, §3).
pub fn mean_period(x: &[f64]) -> usize {
    let n = x.len();
    let Ok(mut fft) = Fft::new(n) else { return 1 };
    let mut data: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v, 0.0)).collect();
    if fft.forward(&mut data).is_err() {
        return 1;
    }
    let (mut num, mut den) = (0.0, 0.0);
    for (k, z) in data.iter().enumerate().take(n / 2 + 1).skip(1) {
        let p = z.norm_sqr();
        num += k as f64 / n as f64 * p;
        den += p;
    }
    if den <= 0.0 || num <= 0.0 {
        return 1;
    }
    ((den / num).ceil() as usize).clamp(1, n / 4)
}

/// Autocorrelation at lags 0 ..= `max_lag` (biased estimator, of the standardised series).
fn autocorrelation(x: &[f64], max_lag: usize) -> Vec<f64> {
    let n = x.len();
    (0..=max_lag.min(n - 1))
        .map(|lag| x[..n - lag].iter().zip(&x[lag..]).map(|(a, b)| a * b).sum::<f64>() / n as f64)
        .collect()
}

/// Mutual information of x(t) and x(t + τ) for τ = 0 ..= `max_lag`, on an equiprobable partition of
/// `bins` cells (Fraser & Swinney 1986, with a fixed instead of an adaptive partition).
pub fn mutual_information(x: &[f64], max_lag: usize, bins: usize) -> Vec<f64> {
    let n = x.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut cell = vec![0usize; n];
    for (rank, &i) in order.iter().enumerate() {
        cell[i] = rank * bins / n;
    }
    let mut joint = vec![0.0f64; bins * bins];
    (0..=max_lag.min(n - 2))
        .map(|lag| {
            joint.fill(0.0);
            let m = n - lag;
            let mut pa = vec![0.0f64; bins];
            let mut pb = vec![0.0f64; bins];
            for i in 0..m {
                joint[cell[i] * bins + cell[i + lag]] += 1.0;
                pa[cell[i]] += 1.0;
                pb[cell[i + lag]] += 1.0;
            }
            let mut mi = 0.0;
            for a in 0..bins {
                for b in 0..bins {
                    let p = joint[a * bins + b];
                    if p > 0.0 {
                        mi += p / m as f64 * (p * m as f64 / (pa[a] * pb[b])).ln();
                    }
                }
            }
            mi
        })
        .collect()
}

/// The delay: first minimum of the mutual information, or the autocorrelation's 1/e lag if earlier.
pub fn choose_delay(x: &[f64], theiler: usize) -> (usize, String) {
    let max_lag = (2 * theiler).max(20).min(x.len() / 10).max(2);
    let mi = mutual_information(x, max_lag, MI_BINS);
    let mi_min = (1..mi.len().saturating_sub(1)).find(|&t| mi[t] < mi[t - 1] && mi[t] <= mi[t + 1]);
    let acf = autocorrelation(x, max_lag);
    let acf_e = (1..acf.len()).find(|&t| acf[t] < acf[0] / std::f64::consts::E);
    match (mi_min, acf_e) {
        (Some(a), Some(b)) if b < a => (
            b,
            format!(
                "autocorrelation below 1/e at lag {b} (before the first mutual-information minimum at {a})"
            ),
        ),
        (Some(a), _) => (a, format!("first minimum of the mutual information at lag {a}")),
        (None, Some(b)) => (
            b,
            format!(
                "autocorrelation below 1/e at lag {b} (no mutual-information minimum up to lag {max_lag})"
            ),
        ),
        (None, None) => {
            (1, format!("no mutual-information minimum and no 1/e decorrelation up to lag {max_lag}: lag 1"))
        }
    }
}

/// Delay vectors of dimension `dim`, delay `delay`: `n − (dim − 1)·delay` rows.
pub fn embed(x: &[f64], dim: usize, delay: usize) -> Vec<f64> {
    let m = x.len().saturating_sub((dim - 1) * delay);
    let mut out = Vec::with_capacity(m * dim);
    for i in 0..m {
        for k in 0..dim {
            out.push(x[i + k * delay]);
        }
    }
    out
}

fn rms_radius(coords: &[f64], dim: usize) -> f64 {
    let m = coords.len() / dim;
    let mut centroid = vec![0.0; dim];
    for row in coords.chunks_exact(dim) {
        for (c, v) in centroid.iter_mut().zip(row) {
            *c += v / m as f64;
        }
    }
    (coords
        .chunks_exact(dim)
        .map(|row| row.iter().zip(&centroid).map(|(v, c)| (v - c) * (v - c)).sum::<f64>())
        .sum::<f64>()
        / m as f64)
        .sqrt()
}

/// Share of false nearest neighbours in dimension `dim` (Kennel et al. 1992).
fn fnn_share(x: &[f64], dim: usize, delay: usize, theiler: usize) -> f64 {
    let n_next = x.len().saturating_sub(dim * delay); // points that have a (dim+1)-th coordinate
    if n_next < 10 {
        return 1.0;
    }
    let coords = embed(&x[..n_next + (dim - 1) * delay], dim, delay);
    let tree = KdTree::new(coords, dim);
    let size = 1.0; // standard deviation of the standardised series
    let ex = Exclusion { window: theiler, limit: n_next, min_distance: MIN_DISTANCE_FRACTION };
    let step = (n_next / FNN_REFERENCES).max(1);
    let (mut false_count, mut total) = (0usize, 0usize);
    for i in (0..n_next).step_by(step) {
        let Some((j, r)) = tree.nearest(i, &ex) else { continue };
        total += 1;
        let extra = (x[i + dim * delay] - x[j + dim * delay]).abs();
        let r_next = (r * r + extra * extra).sqrt();
        if extra / r > FNN_RTOL || r_next / size > FNN_ATOL {
            false_count += 1;
        }
    }
    if total == 0 { 1.0 } else { false_count as f64 / total as f64 }
}

/// Choose delay, dimension and Theiler window for the standardised series `x`.
pub fn choose_embedding(x: &[f64]) -> Embedding {
    let theiler = mean_period(x);
    let (delay, delay_method) = choose_delay(x, theiler);
    let mut shares = Vec::new();
    let mut dim = None;
    for d in 1..=MAX_DIM {
        if (d * delay) * 10 > x.len() {
            break;
        }
        let s = fnn_share(x, d, delay, theiler);
        shares.push(s);
        if s < FNN_SHARE {
            dim = Some(d);
            break;
        }
    }
    let dim = dim.unwrap_or_else(|| {
        shares.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).map_or(1, |(i, _)| i + 1)
    });
    let size = rms_radius(&embed(x, dim, delay), dim);
    Embedding { delay, delay_method, dim, fnn_share: shares, theiler, attractor_size: size }
}

/// Rosenstein's mean log divergence d(k), k < `len`, with neighbours among the vectors that can be
/// followed `len − 1` steps (as `nolds.lyap_r`), excluding |i − j| ≤ `theiler`; a nearest neighbour closer
/// than `min_distance` drops the pair (an exactly periodic record has no pair left). Returns the curve and the number of pairs (`None` without any valid pair).
pub fn rosenstein_curve(
    x: &[f64],
    dim: usize,
    delay: usize,
    theiler: usize,
    len: usize,
    min_distance: f64,
) -> Option<(Vec<f64>, usize)> {
    let coords = embed(x, dim, delay);
    let m = coords.len() / dim;
    if m < len + 2 {
        return None;
    }
    let ntraj = m - len + 1;
    let tree = KdTree::new(coords[..ntraj * dim].to_vec(), dim);
    let ex = Exclusion { window: theiler, limit: ntraj, min_distance: 0.0 };
    // the nearest neighbour, dropped (not replaced) when it is closer than `min_distance`
    let pairs: Vec<(usize, usize)> = (0..ntraj)
        .filter_map(|i| tree.nearest(i, &ex).filter(|&(_, d)| d >= min_distance).map(|(j, _)| (i, j)))
        .collect();
    if pairs.is_empty() {
        return None;
    }
    let dist = |a: usize, b: usize| {
        (0..dim).map(|k| (coords[a * dim + k] - coords[b * dim + k]).powi(2)).sum::<f64>().sqrt()
    };
    let curve = (0..len)
        .map(|k| {
            let (mut sum, mut count) = (0.0, 0usize);
            for &(i, j) in &pairs {
                let d = dist(i + k, j + k);
                if d > 0.0 {
                    sum += d.ln();
                    count += 1;
                }
            }
            if count == 0 { f64::NEG_INFINITY } else { sum / count as f64 }
        })
        .collect();
    Some((curve, pairs.len()))
}

/// Kantz's S(k), k < `len`, radius `radius`; `None` if no reference has a neighbour.
pub fn kantz_curve(
    x: &[f64],
    dim: usize,
    delay: usize,
    theiler: usize,
    len: usize,
    radius: f64,
    min_distance: f64,
) -> Option<(Vec<f64>, usize)> {
    let coords = embed(x, dim, delay);
    let m = coords.len() / dim;
    if m < len + 2 {
        return None;
    }
    let ntraj = m - len + 1;
    let tree = KdTree::new(coords[..ntraj * dim].to_vec(), dim);
    let ex = Exclusion { window: theiler, limit: ntraj, min_distance };
    let step = (ntraj / KANTZ_REFERENCES).max(1);
    let dist = |a: usize, b: usize| {
        (0..dim).map(|k| (coords[a * dim + k] - coords[b * dim + k]).powi(2)).sum::<f64>().sqrt()
    };
    let mut sums = vec![0.0; len];
    let mut counts = vec![0usize; len];
    let mut refs = 0usize;
    let mut nb = Vec::new();
    for i in (0..ntraj).step_by(step) {
        nb.clear();
        tree.within(i, radius, &ex, &mut nb);
        if nb.is_empty() {
            continue;
        }
        refs += 1;
        for k in 0..len {
            let mean = nb.iter().map(|&j| dist(i + k, j + k)).sum::<f64>() / nb.len() as f64;
            if mean > 0.0 {
                sums[k] += mean.ln();
                counts[k] += 1;
            }
        }
    }
    if refs == 0 {
        return None;
    }
    let curve = sums
        .iter()
        .zip(&counts)
        .map(|(s, &c)| if c == 0 { f64::NEG_INFINITY } else { s / c as f64 })
        .collect();
    Some((curve, refs))
}

/// Least-squares slope and intercept of `y[a..=b]` against the step index.
pub fn line_fit(y: &[f64], a: usize, b: usize) -> (f64, f64) {
    let n = (b - a + 1) as f64;
    let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
    for k in a..=b {
        let (xk, yk) = (k as f64, y[k]);
        sx += xk;
        sy += yk;
        sxx += xk * xk;
        sxy += xk * yk;
    }
    let den = n * sxx - sx * sx;
    if den == 0.0 {
        return (0.0, sy / n);
    }
    let slope = (n * sxy - sx * sy) / den;
    (slope, (sy - slope * sx) / n)
}

/// The fit range of a divergence curve: (start, end inclusive, whether it is a plateau). See the module
/// docs, step 8.
pub fn fit_range(y: &[f64]) -> (usize, usize, bool) {
    let finite: Vec<usize> = (0..y.len()).filter(|&k| y[k].is_finite()).collect();
    let (Some(&first), Some(&last)) = (finite.first(), finite.last()) else { return (0, 0, false) };
    let lo = y[first];
    let hi = finite.iter().map(|&k| y[k]).fold(f64::NEG_INFINITY, f64::max);
    let end = if hi > lo {
        (first..=last)
            .find(|&k| y[k].is_finite() && y[k] >= lo + SATURATION_SHARE * (hi - lo))
            .unwrap_or(last)
    } else {
        last
    };
    let h = (y.len() / 40).max(1);
    // local slopes where the window fits in [first, end]
    let ks: Vec<usize> =
        (first + h..=end.saturating_sub(h)).filter(|&k| (k - h..=k + h).all(|j| y[j].is_finite())).collect();
    let slopes: Vec<f64> = ks.iter().map(|&k| line_fit(y, k - h, k + h).0).collect();
    let min_len = 3usize.max(ks.len() / 10);
    let mut best: Option<(usize, usize)> = None;
    for a in 0..slopes.len() {
        let (mut sum, mut smin, mut smax) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
        for b in a..slopes.len() {
            if ks[b] != ks[a] + (b - a) {
                break;
            }
            sum += slopes[b];
            smin = smin.min(slopes[b]);
            smax = smax.max(slopes[b]);
            let mean = sum / (b - a + 1) as f64;
            if mean <= 0.0 || smax > mean * (1.0 + PLATEAU_BAND) || smin < mean * (1.0 - PLATEAU_BAND) {
                break;
            }
            let len = b - a + 1;
            if len >= min_len && best.is_none_or(|(x, y)| len > y - x + 1) {
                best = Some((a, b));
            }
        }
    }
    match best {
        Some((a, b)) => (ks[a], ks[b], true),
        // no growth phase: fit the whole curve after its first step (the first step is the minimum over
        // neighbour candidates, biased low by the selection)
        None => ((first + 1).min(last), last, false),
    }
}

fn estimate_from(method: &str, curve: Vec<f64>, pairs: usize, dt_s: f64) -> Estimate {
    let (a, b, plateau) = fit_range(&curve);
    let (slope, _) = if b > a { line_fit(&curve, a, b) } else { (0.0, 0.0) };
    Estimate {
        method: method.into(),
        curve,
        pairs,
        fit_start: a,
        fit_end: b,
        plateau,
        lambda_per_sample: slope,
        lambda_1_s: slope / dt_s,
    }
}

/// Curve length for a Theiler window `theiler` and `n` samples.
pub fn curve_length(theiler: usize, n: usize) -> usize {
    (10 * theiler).clamp(30, (n / 4).max(30))
}

/// λ1 of `x` sampled every `dt_s` seconds, every parameter chosen from the data.
pub fn estimate(x: &[f64], dt_s: f64) -> Result<LyapunovData, DataLyapError> {
    if x.len() < MIN_SAMPLES {
        return Err(DataLyapError::TooShort { found: x.len(), needed: MIN_SAMPLES });
    }
    estimate_any_length(x, dt_s)
}

/// [`estimate`] without the length check (for measuring how the estimate degrades with length).
pub fn estimate_any_length(x: &[f64], dt_s: f64) -> Result<LyapunovData, DataLyapError> {
    if x.len() < 64 {
        return Err(DataLyapError::TooShort { found: x.len(), needed: 64 });
    }
    let z = standardise(x)?;
    let emb = choose_embedding(&z);
    let len = curve_length(emb.theiler, z.len());
    let min_distance = MIN_DISTANCE_FRACTION * emb.attractor_size;
    let rosenstein = rosenstein_curve(&z, emb.dim, emb.delay, emb.theiler, len, min_distance)
        .map(|(c, p)| estimate_from("rosenstein", c, p, dt_s));
    let kantz = kantz_curve(
        &z,
        emb.dim,
        emb.delay,
        emb.theiler,
        len,
        KANTZ_RADIUS_FRACTION * emb.attractor_size,
        min_distance,
    )
    .map(|(c, p)| estimate_from("kantz", c, p, dt_s));
    Ok(LyapunovData { samples: x.len(), dt_s, embedding: emb, rosenstein, kantz })
}
