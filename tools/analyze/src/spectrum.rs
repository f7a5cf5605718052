//! Amplitude spectrum of a stored state history.
//!
//! Window: rectangular when the history spans an integer number of system periods (the producer records
//! whole periods, so every forced harmonic falls on a bin and nothing leaks), Hann otherwise (Heinzel,
//! Rüdiger & Schilling 2002, §4). Peaks are corrected by interpolation ([`crate::peaks`]) and given in Hz and
//! in orders of both mesh frequencies. The resolution is 1 / (N·dt) = 1 / (recorded periods × T). The mean
//! is removed first and reported apart.

use gearsfd::analysis::{Spectrum, Window, amplitude_spectrum};
use gearsfd::record::STATE_NAMES;
use serde::Serialize;

use crate::cases::CaseData;
use crate::peaks::find_peaks;

/// Peaks listed by default.
pub const DEFAULT_PEAKS: usize = 10;
/// Peaks below this share of the largest are not listed.
pub const PEAK_FLOOR: f64 = 1e-3;
/// A span within this relative distance of an integer number of periods counts as integer.
pub const INTEGER_PERIODS_TOLERANCE: f64 = 1e-6;

/// A peak in the report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PeakRow {
    /// Corrected frequency in Hz.
    pub frequency_hz: f64,
    /// Corrected amplitude in the state's unit (m or m/s).
    pub amplitude: f64,
    /// Frequency in orders of the stage-1 mesh frequency.
    pub order_stage1: f64,
    /// Frequency in orders of the stage-2 mesh frequency.
    pub order_stage2: f64,
    /// Interpolated offset from the nearest bin, in bins.
    pub offset_bins: f64,
}

/// The spectrum of one coordinate of one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSpectrum {
    /// Case id.
    pub case_id: u32,
    /// Speed in rpm.
    pub speed_rpm: f64,
    /// Damper variant.
    pub damper: String,
    /// Sweep direction.
    pub direction: String,
    /// State name.
    pub coordinate: String,
    /// Samples transformed.
    pub samples: usize,
    /// Mean of the samples (removed before the transform), in the state's unit.
    pub mean: f64,
    /// Sampling interval in s.
    pub dt_s: f64,
    /// System period T in s.
    pub system_period_s: f64,
    /// Span of the history in system periods, N·dt / T.
    pub recorded_periods: f64,
    /// Window used.
    pub window: Window,
    /// Why.
    pub window_reason: String,
    /// Bin spacing 1 / (N·dt) in Hz.
    pub resolution_hz: f64,
    /// Stage-1 mesh frequency in Hz.
    pub mesh_frequency_stage1_hz: f64,
    /// Stage-2 mesh frequency in Hz.
    pub mesh_frequency_stage2_hz: f64,
    /// Largest peaks, by decreasing amplitude.
    pub peaks: Vec<PeakRow>,
    /// The spectrum itself.
    #[serde(skip)]
    pub spectrum: Spectrum,
}

fn whole_periods(samples: usize, dt_s: f64, period_s: f64) -> Option<f64> {
    let periods = samples as f64 * dt_s / period_s;
    let nearest = periods.round();
    (nearest >= 1.0 && (periods - nearest).abs() <= INTEGER_PERIODS_TOLERANCE * periods).then_some(nearest)
}

/// The samples to transform and the window, for `samples` samples every `dt_s` of a system period
/// `period_s`: (samples used, window, periods spanned by them, why).
///
/// The producer records both ends of its window (periods × samples per period + 1 samples), so the last
/// sample repeats the phase of the first; without it the history spans whole periods and the
/// rectangular window is exact for every forced harmonic.
pub fn choose_window(samples: usize, dt_s: f64, period_s: f64) -> (usize, Window, f64, String) {
    if let Some(p) = whole_periods(samples, dt_s, period_s) {
        return (
            samples,
            Window::Rectangular,
            p,
            format!(
                "rectangular: the {samples} samples span {p} whole system periods (no leakage of the forced harmonics)"
            ),
        );
    }
    if samples > 2
        && let Some(p) = whole_periods(samples - 1, dt_s, period_s)
    {
        return (
            samples - 1,
            Window::Rectangular,
            p,
            format!(
                "rectangular: the first {} samples span {p} whole system periods (the last sample repeats the first one's phase and is left out)",
                samples - 1
            ),
        );
    }
    let periods = samples as f64 * dt_s / period_s;
    (
        samples,
        Window::Hann,
        periods,
        format!("Hann: the history spans {periods:.6} system periods, not a whole number"),
    )
}

/// The mean of `x` removed (the mean is reported apart; with the Hann window it would leak into bin 1).
pub fn remove_mean(x: &mut [f64]) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    for v in x.iter_mut() {
        *v -= mean;
    }
    mean
}

/// The spectrum of state `coord` of `case` (whose rows must have been kept).
pub fn case_spectrum(case: &CaseData, coord: usize, max_peaks: usize) -> Result<CaseSpectrum, String> {
    let info = case.info.as_ref().ok_or("case without /case message")?;
    if case.rows.is_empty() {
        return Err(format!("case {} has no recorded state history (/state)", info.case_id));
    }
    if !case.history.uniform {
        return Err(format!(
            "case {}: the /state blocks are not equally spaced in time; no spectrum of a non-uniform history",
            info.case_id
        ));
    }
    let mut x = case.column(coord);
    let dt = case.history.dt_s;
    let (used, window, periods, reason) = choose_window(x.len(), dt, info.system_period_s);
    x.truncate(used);
    let mean = remove_mean(&mut x);
    let s = amplitude_spectrum(&x, dt, window, None).map_err(|e| e.to_string())?;
    let peaks = find_peaks(&s, window, max_peaks, PEAK_FLOOR)
        .into_iter()
        .map(|p| PeakRow {
            frequency_hz: p.frequency_hz,
            amplitude: p.amplitude,
            order_stage1: p.frequency_hz / info.mesh_frequency_stage1_hz,
            order_stage2: p.frequency_hz / info.mesh_frequency_stage2_hz,
            offset_bins: p.offset_bins,
        })
        .collect();
    Ok(CaseSpectrum {
        case_id: info.case_id,
        speed_rpm: info.speed_rpm,
        damper: case.damper(),
        direction: case.direction().to_owned(),
        coordinate: STATE_NAMES[coord].to_owned(),
        samples: x.len(),
        mean,
        dt_s: dt,
        system_period_s: info.system_period_s,
        recorded_periods: periods,
        window,
        window_reason: reason,
        resolution_hz: s.resolution_hz,
        mesh_frequency_stage1_hz: info.mesh_frequency_stage1_hz,
        mesh_frequency_stage2_hz: info.mesh_frequency_stage2_hz,
        peaks,
        spectrum: s,
    })
}

/// A spectrum reduced for the waterfall: at most `bins` values (the largest of each group of bins) up to
/// `f_max_hz`.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Reduced {
    /// Speed in rpm.
    pub speed_rpm: f64,
    /// Direction.
    pub direction: String,
    /// Damper.
    pub damper: String,
    /// Centre frequency of each group in Hz.
    pub frequency_hz: Vec<f64>,
    /// Largest amplitude in each group.
    pub amplitude: Vec<f64>,
    /// Stage-1 mesh frequency in Hz.
    pub mesh_frequency_stage1_hz: f64,
}

/// Reduce a case spectrum for the waterfall.
pub fn reduce(s: &CaseSpectrum, f_max_hz: f64, bins: usize) -> Reduced {
    let f = &s.spectrum.frequency_hz;
    let a = &s.spectrum.amplitude;
    let last = f.iter().position(|&v| v > f_max_hz).unwrap_or(f.len());
    let group = last.div_ceil(bins.max(1)).max(1);
    let mut out_f = Vec::new();
    let mut out_a = Vec::new();
    for chunk in (0..last).collect::<Vec<_>>().chunks(group) {
        let (Some(&lo), Some(&hi)) = (chunk.first(), chunk.last()) else { continue };
        out_f.push(0.5 * (f[lo] + f[hi]));
        out_a.push(chunk.iter().map(|&k| a[k]).fold(0.0f64, f64::max));
    }
    Reduced {
        speed_rpm: s.speed_rpm,
        direction: s.direction.clone(),
        damper: s.damper.clone(),
        frequency_hz: out_f,
        amplitude: out_a,
        mesh_frequency_stage1_hz: s.mesh_frequency_stage1_hz,
    }
}
