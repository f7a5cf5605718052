//! Motion classification from `K` stroboscopic (Poincaré) points and, if available, `λmax`
//! (docs/outputs.md: period-n = n distinct clusters; quasi-periodic = λmax ≈ 0 and points on a closed curve;
//! chaotic = λmax > 0 beyond its confidence).
//!
//! Tests, in order (thresholds are fields of [`ClassifySettings`]):
//! 1. **Period-n** (`n = 1 … max_period`): `‖p_{i+n} − p_i‖ ≤ tol` for all `i`, with
//!    `tol = rel_tol · scale + abs_tol`, `scale = max(spread, mean ‖p_i‖)`, `spread` = Euclidean norm of the
//!    per-component range of the points. Defaults `rel_tol = 1e-6`, `abs_tol = 1e-10`. The smallest `n` wins.
//! 2. **Chaotic**: `λmax > max(confidence, lambda_floor)` when `λmax` is given; otherwise (and unless the points
//!    form at most `K/2` distinct clusters, which is a finite set: unresolved) the
//!    nearest-neighbour divergence rate of the points (Rosenstein, Collins & De Luca, Physica D 65 (1993)
//!    117–134: mean of `ln(d_i(m)/d_i(0))/m` over nearest-neighbour pairs, `m = divergence_steps`, default 5)
//!    exceeds `divergence_threshold` (default 0.05 per section point; a rotation on an invariant circle gives 0,
//!    chaos gives ≈ λmax·T).
//! 3. **Quasi-periodic**: not periodic, not chaotic, neighbours do not diverge (rate ≤ threshold) and the points
//!    form a continuum (more than `K/2` distinct clusters). The correlation dimension (Grassberger & Procaccia,
//!    Phys. Rev. Lett. 50 (1983) 346) is reported: ≈ 1 for points on a closed curve (a 2-torus of the flow).
//! 4. Otherwise **unresolved** (too few points, few clusters with period > `max_period`, or conflicting evidence),
//!    with the reason.

use super::AnalysisError;
use crate::vocab::MotionClass;

/// `λmax` with its confidence (same units, e.g. per period; `confidence` e.g. the spread of
/// [`super::LyapunovSpectrum`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LambdaEstimate {
    /// Largest Lyapunov exponent.
    pub value: f64,
    /// Half-width of its uncertainty (≥ 0).
    pub confidence: f64,
}

/// Thresholds of [`classify_motion`] (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassifySettings {
    /// Largest period tested (default 16).
    pub max_period: usize,
    /// Relative cluster tolerance (default 1e-6).
    pub rel_tol: f64,
    /// Absolute cluster tolerance floor (default 1e-10).
    pub abs_tol: f64,
    /// Iterations over which nearest neighbours are followed (default 5).
    pub divergence_steps: usize,
    /// Divergence rate per point above which the points are chaotic (default 0.05).
    pub divergence_threshold: f64,
    /// `λmax` must also exceed this to count as positive (default 0, same units as the estimate).
    pub lambda_floor: f64,
    /// Fewest points for the quasi-periodic / chaotic tests (default 100).
    pub min_points: usize,
    /// At most this many points enter the O(K²) geometric tests (default 2000, the first ones).
    pub max_geometry_points: usize,
}

impl Default for ClassifySettings {
    fn default() -> Self {
        Self {
            max_period: 16,
            rel_tol: 1e-6,
            abs_tol: 1e-10,
            divergence_steps: 5,
            divergence_threshold: 0.05,
            lambda_floor: 0.0,
            min_points: 100,
            max_geometry_points: 2000,
        }
    }
}

/// A classification with the evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionReport {
    /// The class.
    pub class: MotionClass,
    /// Period multiple n of periodic motion (n section points repeat).
    pub period_n: Option<usize>,
    /// Why.
    pub reason: &'static str,
    /// Number of points used.
    pub points: usize,
    /// Euclidean norm of the per-component range.
    pub spread: f64,
    /// Cluster tolerance used.
    pub tolerance: f64,
    /// Distinct clusters within `tolerance` (greedy leader clustering; capped at the number of points).
    pub clusters: usize,
    /// Nearest-neighbour divergence rate per point (non-periodic sets only).
    pub divergence_rate: Option<f64>,
    /// Correlation dimension (non-periodic sets only).
    pub correlation_dimension: Option<f64>,
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// Classify the motion from section points `points` (all of one dimension) and optionally `λmax`.
pub fn classify_motion<P: AsRef<[f64]>>(
    points: &[P],
    lambda: Option<LambdaEstimate>,
    settings: &ClassifySettings,
) -> Result<MotionReport, AnalysisError> {
    let k = points.len();
    if k < 2 {
        return Err(AnalysisError::TooFewSamples { what: "motion classification", needed: 2, found: k });
    }
    let dim = points[0].as_ref().len();
    for (i, p) in points.iter().enumerate() {
        let p = p.as_ref();
        if p.len() != dim {
            return Err(AnalysisError::DimensionMismatch {
                what: "section point",
                expected: dim,
                found: p.len(),
            });
        }
        if let Some(v) = p.iter().find(|v| !v.is_finite()) {
            return Err(AnalysisError::NonFinite { what: "section point", index: i, value: *v });
        }
    }
    let spread = (0..dim)
        .map(|c| {
            let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let v = p.as_ref()[c];
                (lo.min(v), hi.max(v))
            });
            (hi - lo) * (hi - lo)
        })
        .sum::<f64>()
        .sqrt();
    let mean_norm =
        points.iter().map(|p| p.as_ref().iter().map(|v| v * v).sum::<f64>().sqrt()).sum::<f64>() / k as f64;
    let tolerance = settings.rel_tol * spread.max(mean_norm) + settings.abs_tol;
    let clusters = count_clusters(points, tolerance);
    let report = |class, reason, divergence_rate, correlation_dimension| MotionReport {
        class,
        period_n: None,
        reason,
        points: k,
        spread,
        tolerance,
        clusters,
        divergence_rate,
        correlation_dimension,
    };

    // 1. Period-n.
    for n in 1..=settings.max_period.min(k - 1) {
        if (0..k - n).all(|i| dist(points[i].as_ref(), points[i + n].as_ref()) <= tolerance) {
            let periodic = report(MotionClass::Periodic, "section points repeat with period n", None, None);
            return Ok(MotionReport { period_n: Some(n), ..periodic });
        }
    }
    if k < settings.min_points {
        return Ok(report(
            MotionClass::Unresolved,
            "not periodic and too few points for the geometric tests",
            None,
            None,
        ));
    }
    let g = &points[..k.min(settings.max_geometry_points.max(settings.min_points))];
    let rate = divergence_rate(g, settings.divergence_steps, tolerance);
    let d2 = correlation_dimension(g);

    // 2. Chaotic by λmax; a finite set of clusters is not a continuum.
    if let Some(l) = lambda
        && l.value > l.confidence.max(settings.lambda_floor)
    {
        return Ok(report(MotionClass::Chaotic, "λmax > 0 beyond its confidence", rate, d2));
    }
    if clusters <= k / 2 {
        return Ok(report(
            MotionClass::Unresolved,
            "few distinct clusters: period above max_period or not settled",
            rate,
            d2,
        ));
    }
    if lambda.is_none() && rate.is_some_and(|r| r > settings.divergence_threshold) {
        return Ok(report(MotionClass::Chaotic, "nearest neighbours diverge exponentially", rate, d2));
    }
    // 3. Quasi-periodic.
    if let Some(l) = lambda
        && l.value < -l.confidence
    {
        return Ok(report(MotionClass::Unresolved, "λmax < 0 but the points are not periodic", rate, d2));
    }
    match rate {
        Some(r) if r <= settings.divergence_threshold => Ok(report(
            MotionClass::QuasiPeriodic,
            "no divergence, points on a continuum (λmax ≈ 0)",
            rate,
            d2,
        )),
        Some(_) => Ok(report(MotionClass::Unresolved, "λmax ≈ 0 but nearest neighbours diverge", rate, d2)),
        None => Ok(report(MotionClass::Unresolved, "divergence rate not computable", rate, d2)),
    }
}

/// Greedy leader clustering: a point joins the first cluster whose leader is within `tol`.
fn count_clusters<P: AsRef<[f64]>>(points: &[P], tol: f64) -> usize {
    let mut leaders: Vec<usize> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        if !leaders.iter().any(|&l| dist(points[l].as_ref(), p.as_ref()) <= tol) {
            leaders.push(i);
        }
    }
    leaders.len()
}

/// Mean of `ln(d(p_{i+m}, p_{j+m}) / d(p_i, p_j)) / m` over `i`, `j` the nearest neighbour of `i` among the
/// points that have `m` successors (Rosenstein et al. 1993). Pairs closer than `tol` are skipped.
fn divergence_rate<P: AsRef<[f64]>>(points: &[P], m: usize, tol: f64) -> Option<f64> {
    let m = m.max(1);
    if points.len() <= m + 1 {
        return None;
    }
    let usable = points.len() - m;
    let (mut sum, mut count) = (0.0, 0usize);
    for i in 0..usable {
        let mut best = (f64::INFINITY, usize::MAX);
        for j in 0..usable {
            if j == i {
                continue;
            }
            let d = dist(points[i].as_ref(), points[j].as_ref());
            if d > tol && d < best.0 {
                best = (d, j);
            }
        }
        if best.1 == usize::MAX {
            continue;
        }
        let dm = dist(points[i + m].as_ref(), points[best.1 + m].as_ref());
        if dm > 0.0 {
            sum += (dm / best.0).ln();
            count += 1;
        }
    }
    (count > 0).then(|| sum / (count as f64 * m as f64))
}

/// Correlation dimension from two quantiles of the pair distances, i.e. two levels of the correlation sum
/// `C(r)`: `D2 = ln(q2/q1) / ln(r(q2)/r(q1))` (Grassberger & Procaccia 1983), `q1 = max(1e-3, 10/K)` (each
/// point has ≳ 5 neighbours within `r(q1)`, so low-discrepancy sets such as a golden-ratio rotation do not
/// bias it), `q2 = 10·q1`. `None` with fewer than 100 points or coincident quantiles.
fn correlation_dimension<P: AsRef<[f64]>>(points: &[P]) -> Option<f64> {
    let k = points.len();
    if k < 100 {
        return None;
    }
    let mut d = Vec::with_capacity(k * (k - 1) / 2);
    for i in 0..k {
        for j in i + 1..k {
            d.push(dist(points[i].as_ref(), points[j].as_ref()));
        }
    }
    d.sort_by(f64::total_cmp);
    let q1 = (10.0 / k as f64).max(1e-3);
    let q2 = 10.0 * q1;
    let r1 = d[((q1 * d.len() as f64) as usize).min(d.len() - 1)];
    let r2 = d[((q2 * d.len() as f64) as usize).min(d.len() - 1)];
    (r1 > 0.0 && r2 > r1).then(|| (q2 / q1).ln() / (r2 / r1).ln())
}
