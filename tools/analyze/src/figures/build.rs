//! The figures of a recording, built from a scan (see the README for the list).

use std::collections::BTreeMap;
use std::path::Path;

use gearsfd::record::{DamperId, FloquetRole, ImpactRegime, STATE_DIM, STATE_NAMES};

use super::{Cell, Figure, PALETTE, Panel, Rgb, Series, Style, padded};
use crate::cases::{CaseData, Keep, MESH, Scan, ScanOptions, scan};
use crate::recording::{AnalyzeError, Status};
use crate::spectrum::{Reduced, case_spectrum, reduce};
use crate::sweep::{SweepCheck, bistable_ranges_rpm, sweep_checks};

/// Frequency bins per case in the waterfall.
pub const WATERFALL_BINS: usize = 150;
/// Speed columns per waterfall panel at most (every k-th case beyond).
pub const WATERFALL_COLUMNS: usize = 150;
/// The waterfall shows frequencies up to this many stage-1 mesh orders.
pub const WATERFALL_ORDERS: f64 = 4.0;
/// Speeds chosen by default for the per-case figures of a study.
pub const DEFAULT_CHOSEN: usize = 3;

const BAND: Rgb = (255, 160, 0);
/// Colour of the failed-point markers.
pub const FAILED: Rgb = (200, 0, 0);
/// Names of the three supports of `/summary.support_force`.
pub const SUPPORTS: [&str; 3] =
    ["damper 1 (gear-1 journal)", "damper 2 (intermediate shaft)", "gear-4 bearing"];

/// Scale and unit of a state for plotting: µm for displacements, mm/s for velocities.
pub fn unit_of(name: &str) -> (f64, &'static str) {
    if name.ends_with("_m_s") { (1e3, "mm/s") } else { (1e6, "µm") }
}

/// The velocity state that belongs to a displacement state (x1_m → vx1_m_s), if any.
pub fn velocity_of(k: usize) -> Option<usize> {
    k.is_multiple_of(2).then_some(k + 1).filter(|&v| v < STATE_NAMES.len())
}

/// What the figures are built from.
#[derive(Debug)]
pub struct PlotInput {
    /// The scan (per-case results of every case).
    pub scan: Scan,
    /// The sweep-level results per damper (stored and recomputed), for studies.
    pub checks: Vec<SweepCheck>,
    /// Reduced spectra of every case with a history (for the waterfall).
    pub spectra: Vec<Reduced>,
    /// The chosen cases with their rows and pressure fields.
    pub chosen: Vec<CaseData>,
    /// Coordinate plotted.
    pub coord: usize,
    /// Per case id, the plotted coordinate of its stroboscopic points (the bifurcation diagram), taken
    /// as each case finishes; the cases' own `/poincare` sets are dropped unless
    /// [`PlotOptions::keep_sections`], so memory does not grow with 16 states × points × cases.
    pub sections: BTreeMap<u32, Vec<f64>>,
}

/// Options of `plot` and `report`.
#[derive(Debug, Clone, Default)]
pub struct PlotOptions {
    /// Coordinate of the bifurcation diagram, spectra and histories.
    pub coord: usize,
    /// Speeds of the per-case figures (empty: chosen, see [`choose`]).
    pub speeds: Vec<f64>,
    /// No progress.
    pub quiet: bool,
    /// Keep every case's full `/poincare` set in the scan (`report` reclassifies every case from it).
    pub keep_sections: bool,
}

/// The cases of the per-case figures: at the requested speeds, else up to [`DEFAULT_CHOSEN`] speeds (the
/// lowest, the middle and the highest) and, if none of them has film pressure fields, the lowest speed
/// that has (a study records them only at its `--pressure-at` speeds). At each speed the first case in
/// file order with a history, one with pressure fields first.
pub fn choose(scan: &Scan, speeds: &[f64]) -> Vec<u32> {
    let mut all: Vec<f64> = scan.cases.iter().map(CaseData::speed_rpm).collect();
    all.sort_by(f64::total_cmp);
    all.dedup();
    let at = |s: f64| {
        let here =
            |c: &&CaseData| (c.speed_rpm() - s).abs() <= 1e-9 * s.abs().max(1.0) && c.history.samples > 0;
        scan.cases.iter().filter(here).find(|c| c.pressure_count > 0).or_else(|| scan.cases.iter().find(here))
    };
    let mut picked: Vec<f64> = if !speeds.is_empty() {
        speeds.to_vec()
    } else if all.len() <= DEFAULT_CHOSEN {
        all.clone()
    } else {
        vec![all[0], all[all.len() / 2], all[all.len() - 1]]
    };
    if speeds.is_empty() && !picked.iter().any(|&s| at(s).is_some_and(|c| c.pressure_count > 0)) {
        let mut with: Vec<f64> = scan
            .cases
            .iter()
            .filter(|c| c.pressure_count > 0 && c.history.samples > 0)
            .map(CaseData::speed_rpm)
            .collect();
        with.sort_by(f64::total_cmp);
        picked.extend(with.first());
    }
    picked.iter().filter_map(|&s| at(s).map(CaseData::id)).collect()
}

/// Read a recording for its figures: one pass for every case's results and reduced spectrum, a second
/// one for the chosen cases' histories and pressure fields.
pub fn read(path: &Path, opts: &PlotOptions) -> Result<PlotInput, AnalyzeError> {
    let mut spectra = Vec::new();
    let mut sections = BTreeMap::new();
    let first = ScanOptions { rows: Keep::All, points: true, quiet: opts.quiet, ..Default::default() };
    let coord = opts.coord;
    let s = scan(path, &first, &mut |c| {
        if let (Ok(sp), Some(info)) = (case_spectrum(c, coord, 0), c.info.as_ref()) {
            spectra.push(reduce(&sp, WATERFALL_ORDERS * info.mesh_frequency_stage1_hz, WATERFALL_BINS));
        }
        // the point summary is built (ScanOptions::points): only the diagram's coordinate stays
        if let Some(ps) = &c.poincare {
            sections.insert(c.id(), ps.points.iter().map(|row| row[coord]).collect::<Vec<f64>>());
        }
        if !opts.keep_sections {
            c.poincare = None;
        }
        Ok(())
    })?;
    let ids = choose(&s, &opts.speeds);
    if !opts.speeds.is_empty() && ids.len() < opts.speeds.len() {
        let mut have: Vec<f64> = s.cases.iter().map(CaseData::speed_rpm).collect();
        have.sort_by(f64::total_cmp);
        have.dedup();
        return Err(AnalyzeError::Selection {
            path: path.to_path_buf(),
            problem: format!(
                "no case with a history at some of the speeds {:?} rpm (speeds: {have:?})",
                opts.speeds
            ),
        });
    }
    let mut chosen = Vec::new();
    if !ids.is_empty() {
        let keep = Keep::Cases(ids.iter().copied().collect());
        let second =
            ScanOptions { rows: keep.clone(), pressure: keep, quiet: opts.quiet, ..Default::default() };
        scan(path, &second, &mut |c| {
            if ids.contains(&c.id()) {
                chosen.push(c.clone());
            }
            // this pass only picks the chosen cases: the others' results are the first pass's, so they
            // need not be held a second time
            c.poincare = None;
            c.floquet = Vec::new();
            c.lyapunov = None;
            Ok(())
        })?;
    }
    chosen.sort_by_key(|c| ids.iter().position(|&i| i == c.id()));
    let checks = if s.is_study() { sweep_checks(&s) } else { Vec::new() };
    Ok(PlotInput { scan: s, checks, spectra, chosen, coord, sections })
}

fn color(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// The damper variants of a scan: sfd, none, linear (the study's order), then any other label.
fn dampers(scan: &Scan) -> Vec<String> {
    let rank = |d: &str| ["sfd", "none", "linear"].iter().position(|x| *x == d).unwrap_or(3);
    let mut d: Vec<String> = scan.cases.iter().map(CaseData::damper).collect();
    d.sort_by(|a, b| rank(a).cmp(&rank(b)).then_with(|| a.cmp(b)));
    d.dedup();
    d
}

/// The sweep directions of `cases`, forward first.
fn directions(cases: &[&CaseData]) -> Vec<&'static str> {
    ["forward", "backward", "none"]
        .into_iter()
        .filter(|d| cases.iter().any(|c| c.direction() == *d))
        .collect()
}

fn by_speed<'a>(scan: &'a Scan, damper: &str, direction: &str) -> Vec<&'a CaseData> {
    let mut v: Vec<&CaseData> =
        scan.cases.iter().filter(|c| c.damper() == damper && c.direction() == direction).collect();
    v.sort_by(|a, b| a.speed_rpm().total_cmp(&b.speed_rpm()));
    v
}

fn bistable_bands(scan: &Scan, checks: &[SweepCheck], damper: &str) -> Vec<(f64, f64, Rgb)> {
    let mut speeds: Vec<f64> =
        scan.cases.iter().filter(|c| c.damper() == damper).map(CaseData::speed_rpm).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let step = speeds.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    let half = if step.is_finite() { 0.5 * step } else { 0.0 };
    bistable_ranges_rpm(checks, damper).into_iter().map(|(lo, hi)| (lo - half, hi + half, BAND)).collect()
}

/// Failed points of `cases` as crosses at the bottom of the panel's data range (call after autoscale).
fn mark_failed(p: &mut Panel, cases: &[&CaseData]) {
    let speeds: Vec<f64> = cases.iter().filter(|c| c.failure.is_some()).map(|c| c.speed_rpm()).collect();
    if speeds.is_empty() {
        return;
    }
    let y = p.y_range.0 + 0.02 * (p.y_range.1 - p.y_range.0);
    let mut s =
        Series::new("failed point", FAILED, Style::Crosses, speeds.into_iter().map(|x| (x, y)).collect());
    s.radius = 5;
    p.series.push(s);
}

/// Bifurcation diagram of one damper: the Poincaré values of `coord` against speed, one panel per sweep
/// direction; bistable ranges shaded (the stored `/sweep`); failed points marked.
pub fn bifurcation(
    scan: &Scan,
    checks: &[SweepCheck],
    sections: &BTreeMap<u32, Vec<f64>>,
    damper: &str,
    coord: usize,
) -> Figure {
    let name = STATE_NAMES[coord];
    let (scale, unit) = unit_of(name);
    let cases: Vec<&CaseData> = scan.cases.iter().filter(|c| c.damper() == damper).collect();
    let mut panels = Vec::new();
    for (i, dir) in directions(&cases).into_iter().enumerate() {
        let mut p = Panel::new(
            format!("Bifurcation diagram, damper {damper}, {dir}"),
            "input speed (rpm)",
            format!("{name} at the strobe times ({unit})"),
        );
        let list = by_speed(scan, damper, dir);
        let mut pts = Vec::new();
        for c in &list {
            if let Some(values) = sections.get(&c.id()) {
                pts.extend(values.iter().map(|v| (c.speed_rpm(), v * scale)));
            }
        }
        let mut s = Series::new(format!("{dir} sweep"), color(i), Style::Points, pts);
        s.radius = 2;
        p.series.push(s);
        p.bands = bistable_bands(scan, checks, damper);
        p.autoscale();
        mark_failed(&mut p, &list);
        panels.push(p);
    }
    // one vertical scale for the directions
    let y = panels
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.y_range.0), b.max(p.y_range.1)));
    let x = panels
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x_range.0), b.max(p.x_range.1)));
    for p in &mut panels {
        p.y_range = y;
        p.x_range = x;
    }
    Figure {
        name: format!("bifurcation-{damper}"),
        caption: format!(
            "Bifurcation diagrams (damper {damper}): {name} at every recorded Poincaré point against speed, one panel per sweep direction; shaded: bistable ranges (stored /sweep); ×: failed points"
        ),
        panels,
    }
}

fn ppv_panel(scan: &Scan, checks: &[SweepCheck], damper: &str, name: &str) -> Panel {
    let mut p = Panel::new(
        format!("PPV of {name}, damper {damper}"),
        "input speed (rpm)",
        format!("PPV of {name} (µm)"),
    );
    let cases: Vec<&CaseData> = scan.cases.iter().filter(|c| c.damper() == damper).collect();
    for (i, dir) in directions(&cases).into_iter().enumerate() {
        let pts: Vec<(f64, f64)> = by_speed(scan, damper, dir)
            .iter()
            .filter_map(|c| c.summary.as_ref().and_then(|s| s.ppv_um.get(name)).map(|v| (c.speed_rpm(), *v)))
            .collect();
        p.series.push(Series::new(dir, color(i), Style::LinePoints, pts));
    }
    p.bands = bistable_bands(scan, checks, damper);
    p.autoscale();
    p.y_range.0 = p.y_range.0.min(0.0);
    mark_failed(&mut p, &cases);
    p
}

/// PPV against speed, one figure per damper, bistable ranges shaded.
pub fn ppv(scan: &Scan, checks: &[SweepCheck], damper: &str, coord: usize) -> Figure {
    let name = STATE_NAMES[coord];
    let name = if name.ends_with("_m") && !MESH.contains(&name) { name } else { "x1_m" };
    Figure {
        name: format!("ppv-{damper}"),
        caption: format!(
            "Peak-to-peak value of {name} over the analysis window against speed (damper {damper}), forward and backward; shaded: bistable ranges of the stored /sweep; ×: failed points"
        ),
        panels: vec![ppv_panel(scan, checks, damper, name)],
    }
}

/// The Floquet result shown in the stability figure: the attractor's orbit (role `attractor`); else the
/// steady-state monodromy (role `steady_state`) with whether it is a periodic orbit; version 1: the main
/// result, counted as an orbit when it came from shooting.
fn floquet_shown(c: &CaseData) -> Option<(f64, &'static str)> {
    if let Some(f) = c.floquet_role(FloquetRole::Attractor) {
        return Some((f.max_modulus, "attractor orbit"));
    }
    if let Some(f) = c.floquet_role(FloquetRole::SteadyState) {
        let orbit = f.periodic_orbit == Some(true);
        return Some((
            f.max_modulus,
            if orbit { "steady state, periodic orbit" } else { "steady state, not an orbit" },
        ));
    }
    c.main_floquet().map(|f| {
        let kind = if f.method == gearsfd::record::FloquetMethod::Shooting {
            "attractor orbit"
        } else {
            "steady state, periodic orbit"
        };
        (f.max_modulus, kind)
    })
}

/// λ1 (and λmin where all 16 exponents were recorded) and max|μ| against speed.
pub fn stability(scan: &Scan) -> Option<Figure> {
    let mut lam = Panel::new("Lyapunov exponents", "input speed (rpm)", "exponent (1/s)");
    let mut mu = Panel::new("Floquet multipliers", "input speed (rpm)", "max |μ|");
    let mut any = false;
    let mut k = 0;
    for d in dampers(scan) {
        let cases: Vec<&CaseData> = scan.cases.iter().filter(|c| c.damper() == d).collect();
        for dir in directions(&cases) {
            let cs = by_speed(scan, &d, dir);
            let l1: Vec<(f64, f64)> =
                cs.iter().filter_map(|c| c.lambda_max_1_s().map(|v| (c.speed_rpm(), v))).collect();
            let lmin: Vec<(f64, f64)> = cs
                .iter()
                .filter(|c| c.lyapunov.as_ref().is_some_and(|l| l.exponents_1_s.len() == STATE_DIM))
                .filter_map(|c| c.lambda_min_1_s().map(|v| (c.speed_rpm(), v)))
                .collect();
            any |= !l1.is_empty();
            lam.series.push(Series::new(format!("λ1 {d} {dir}"), color(k), Style::LinePoints, l1));
            if !lmin.is_empty() {
                let mut s =
                    Series::new(format!("λmin {d} {dir} (16 exponents)"), color(k + 4), Style::Points, lmin);
                s.radius = 4;
                lam.series.push(s);
            }
            let shown: Vec<(f64, f64, &str)> = cs
                .iter()
                .filter_map(|c| floquet_shown(c).map(|(m, kind)| (c.speed_rpm(), m, kind)))
                .collect();
            any |= !shown.is_empty();
            let line: Vec<(f64, f64)> = shown.iter().map(|x| (x.0, x.1)).collect();
            mu.series.push(Series::new("", color(k), Style::Line, line));
            for (kind, style) in [
                ("attractor orbit", Style::Points),
                ("steady state, periodic orbit", Style::Rings),
                ("steady state, not an orbit", Style::Crosses),
            ] {
                let pts: Vec<(f64, f64)> = shown.iter().filter(|x| x.2 == kind).map(|x| (x.0, x.1)).collect();
                if !pts.is_empty() {
                    let mut s = Series::new(format!("{d} {dir}: {kind}"), color(k), style, pts);
                    s.radius = 3;
                    mu.series.push(s);
                }
            }
            k += 1;
        }
    }
    if !any {
        return None;
    }
    lam.series.retain(|s| !s.points.is_empty());
    mu.series.retain(|s| !s.points.is_empty());
    lam.autoscale();
    mu.autoscale();
    let all: Vec<&CaseData> = scan.cases.iter().collect();
    mark_failed(&mut lam, &all);
    let x = mu.x_range;
    mu.series.push(Series::new("|μ| = 1", (120, 120, 120), Style::Line, vec![(x.0, 1.0), (x.1, 1.0)]));
    mu.autoscale();
    mark_failed(&mut mu, &all);
    Some(Figure {
        name: "stability".into(),
        caption: "Leading Lyapunov exponent λ1 (and λmin where all 16 exponents were recorded) and the largest Floquet multiplier modulus against speed: of the attractor's periodic orbit (role attractor, dots), else of the steady-state monodromy (rings: a periodic orbit, ×: not an orbit, its multipliers are not those of an orbit); red ×: failed points".into(),
        panels: vec![lam, mu],
    })
}

fn regime(c: &CaseData, stage: usize) -> Option<&'static str> {
    let s = c.summary.as_ref()?;
    let m = if stage == 0 { &s.mesh_force_stage1 } else { &s.mesh_force_stage2 };
    // schema 2 records the regime; version 1: from the contact fractions, with the same rule
    let r = m.impact_regime.unwrap_or(if m.back_contact_fraction > 0.0 {
        ImpactRegime::DoubleSided
    } else if m.separated_fraction > 0.0 {
        ImpactRegime::SingleSided
    } else {
        ImpactRegime::None
    });
    Some(match r {
        ImpactRegime::None => "no impact",
        ImpactRegime::SingleSided => "single-sided impact",
        ImpactRegime::DoubleSided => "double-sided impact",
    })
}

/// Dynamic factor and DTE against speed, markers by impact regime.
pub fn dynamic(scan: &Scan) -> Option<Figure> {
    let mut df = Panel::new("Dynamic mesh force factor", "input speed (rpm)", "max / static mesh force");
    let mut dte = Panel::new(
        "Dynamic transmission error",
        "input speed (rpm)",
        "PPV of the relative mesh displacement (µm)",
    );
    let regimes = ["no impact", "single-sided impact", "double-sided impact"];
    let mut any = false;
    for stage in 0..2 {
        for (ri, r) in regimes.iter().enumerate() {
            let pts: Vec<(f64, f64)> = scan
                .cases
                .iter()
                .filter(|c| regime(c, stage) == Some(*r))
                .filter_map(|c| {
                    let s = c.summary.as_ref()?;
                    let m = if stage == 0 { &s.mesh_force_stage1 } else { &s.mesh_force_stage2 };
                    Some((c.speed_rpm(), m.dynamic_factor))
                })
                .collect();
            any |= !pts.is_empty();
            let mut s =
                Series::new(format!("stage {} {r}", stage + 1), color(stage * 3 + ri), Style::Points, pts);
            s.radius = 3;
            df.series.push(s);
            let d: Vec<(f64, f64)> = scan
                .cases
                .iter()
                .filter(|c| regime(c, stage) == Some(*r))
                .filter_map(|c| c.dte_ppv_um(stage).map(|v| (c.speed_rpm(), v)))
                .collect();
            let mut s =
                Series::new(format!("stage {} {r}", stage + 1), color(stage * 3 + ri), Style::Points, d);
            s.radius = 3;
            dte.series.push(s);
        }
    }
    if !any {
        return None;
    }
    df.series.retain(|s| !s.points.is_empty());
    dte.series.retain(|s| !s.points.is_empty());
    df.autoscale();
    dte.autoscale();
    let all: Vec<&CaseData> = scan.cases.iter().collect();
    mark_failed(&mut df, &all);
    mark_failed(&mut dte, &all);
    Some(Figure {
        name: "dynamic-factor-dte".into(),
        caption: "Dynamic factor (max/static mesh force) and dynamic transmission error (peak-to-peak relative mesh displacement over the analysis window; version 1: of the recorded samples) per stage against speed; marker colour: tooth-impact regime (Kahraman & Singh 1990: single-sided = teeth separate, double-sided = back-side contact); ×: failed points".into(),
        panels: vec![df, dte],
    })
}

/// Transmitted support force against speed, one panel per damper: the largest |F| at each support
/// (schema 2 `support_force`), per direction.
pub fn support_force(scan: &Scan) -> Result<Figure, String> {
    let mut panels = Vec::new();
    for d in dampers(scan) {
        let cases: Vec<&CaseData> = scan.cases.iter().filter(|c| c.damper() == d).collect();
        let mut p = Panel::new(
            format!("Transmitted support force, damper {d}"),
            "input speed (rpm)",
            "largest transmitted |F| (N)",
        );
        let mut any = false;
        for (j, dir) in directions(&cases).into_iter().enumerate() {
            for (k, support) in SUPPORTS.iter().enumerate() {
                let pts: Vec<(f64, f64)> = by_speed(scan, &d, dir)
                    .iter()
                    .filter_map(|c| {
                        let f = c.summary.as_ref()?.support_force.as_ref()?;
                        Some((c.speed_rpm(), f[k].max_n))
                    })
                    .collect();
                any |= !pts.is_empty();
                let style = if j == 0 { Style::LinePoints } else { Style::Rings };
                p.series.push(Series::new(format!("{support}, {dir}"), color(k), style, pts));
            }
        }
        if !any {
            continue;
        }
        p.series.retain(|s| !s.points.is_empty());
        p.autoscale();
        p.y_range.0 = p.y_range.0.min(0.0);
        mark_failed(&mut p, &cases);
        panels.push(p);
    }
    if panels.is_empty() {
        return Err(
            "no case records a transmitted support force (`/summary.support_force`, schema version 2)".into(),
        );
    }
    let y = panels
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.y_range.0), b.max(p.y_range.1)));
    for p in &mut panels {
        p.y_range = y;
    }
    Ok(Figure {
        name: "support-force".into(),
        caption: "Largest force transmitted to the housing at damper 1, damper 2 and the gear-4 bearing against speed, one panel per damper variant on a common scale (lines: forward, rings: backward); ×: failed points".into(),
        panels,
    })
}

/// Campbell diagram: the damped natural frequencies of the linearised model as recorded in `/modes`
/// (mean mesh stiffness, no film force; the base configuration's in a map), mesh orders 1–3 of both
/// stages, and the critical speeds where they cross (`gearsfd::results::modes::critical_speeds`), with
/// the recorded speeds. Files without `/modes` (schema versions 1–3) get no Campbell figure.
pub fn campbell(scan: &Scan) -> Result<Figure, String> {
    use gearsfd::results::modes::{critical_speeds, modes_for};
    let recorded = modes_for(&scan.modes, None)
        .or(scan.modes.first())
        .ok_or("the file has no /modes message (schema version 4 records the linearised modes)")?;
    let modes = &recorded.modes;
    let c0 = scan.cases.iter().find_map(|c| c.info.as_ref()).ok_or("no /case message")?;
    let (k1, k2) = (c0.mesh_frequency_stage1_hz / c0.speed_rpm, c0.mesh_frequency_stage2_hz / c0.speed_rpm);
    let speeds: Vec<f64> = scan.cases.iter().map(CaseData::speed_rpm).collect();
    let hi = speeds.iter().copied().fold(0.0f64, f64::max) * 1.25;
    let mut p = Panel::new("Campbell diagram", "input speed (rpm)", "frequency (Hz)");
    let f_top = (3.0 * k1 * hi).max(modes.iter().map(|m| m.frequency_hz).fold(0.0, f64::max)) * 1.05;
    for (i, m) in modes.iter().enumerate() {
        if m.frequency_hz > 0.0 && m.frequency_hz <= f_top {
            p.series.push(Series::new(
                if i == 0 { "damped natural frequencies" } else { "" },
                (90, 90, 90),
                Style::Line,
                vec![(0.0, m.frequency_hz), (hi, m.frequency_hz)],
            ));
        }
    }
    for order in 1..=3 {
        let o = f64::from(order);
        p.series.push(Series::new(
            format!("{order} × stage-1 mesh"),
            color(0),
            Style::Line,
            vec![(0.0, 0.0), (hi, o * k1 * hi)],
        ));
        p.series.push(Series::new(
            format!("{order} × stage-2 mesh"),
            color(1),
            Style::Line,
            vec![(0.0, 0.0), (hi, o * k2 * hi)],
        ));
    }
    let crit = critical_speeds(recorded, 3, 0.0, hi);
    let mut cs = Series::new(
        "critical speeds",
        color(3),
        Style::Rings,
        crit.iter().map(|c| (c.speed_rpm, c.frequency_hz)).filter(|c| c.1 <= f_top).collect(),
    );
    cs.radius = 5;
    p.series.push(cs);
    let marks: Vec<(f64, f64)> = speeds.iter().map(|&s| (s, k1 * s)).collect();
    let mut m = Series::new("recorded speeds (stage-1 mesh)", color(2), Style::Points, marks);
    m.radius = 3;
    p.series.push(m);
    p.x_range = (0.0, hi);
    p.y_range = (0.0, f_top);
    if let Some(least) = modes.iter().min_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio)) {
        p.notes.push(format!(
            "{} modes; least damped ζ = {:.3} at {:.0} Hz",
            modes.len(),
            least.damping_ratio,
            least.frequency_hz
        ));
    }
    Ok(Figure {
        name: "campbell".into(),
        caption: "Campbell diagram: damped natural frequencies of the linearised model at mean mesh stiffness without film force (as recorded in /modes), mesh orders 1–3 of both stages, the critical speeds where they cross (rings) and the recorded speeds".into(),
        panels: vec![p],
    })
}

/// Floquet multipliers in the complex plane with the unit circle, at the chosen cases.
pub fn floquet(cases: &[&CaseData]) -> Option<Figure> {
    let mut p = Panel::new("Floquet multipliers", "Re μ", "Im μ");
    let circle: Vec<(f64, f64)> = (0..=180)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 180.0;
            (a.cos(), a.sin())
        })
        .collect();
    p.series.push(Series::new("unit circle", (120, 120, 120), Style::Line, circle));
    let mut any = false;
    for (i, c) in cases.iter().enumerate() {
        if let Some(f) = c.main_floquet() {
            any = true;
            let pts = f.multipliers_re.iter().zip(&f.multipliers_im).map(|(&r, &m)| (r, m)).collect();
            let mut s = Series::new(
                format!("{} rpm ({:?})", c.speed_rpm(), f.method).to_lowercase(),
                color(i + 1),
                Style::Points,
                pts,
            );
            s.radius = 4;
            p.series.push(s);
        }
    }
    if !any {
        return None;
    }
    p.autoscale();
    let r = p.x_range.0.abs().max(p.x_range.1.abs()).max(p.y_range.0.abs()).max(p.y_range.1.abs()).max(1.1);
    p.x_range = (-r * 1.55, r * 1.55);
    p.y_range = (-r, r);
    Some(Figure {
        name: "floquet".into(),
        caption: "Floquet multipliers in the complex plane with the unit circle at the chosen speeds".into(),
        panels: vec![p],
    })
}

/// Time history, phase portrait and Poincaré section of one case.
pub fn history(c: &CaseData, coord: usize) -> Option<Figure> {
    if c.rows.is_empty() {
        return None;
    }
    let name = STATE_NAMES[coord];
    let (scale, unit) = unit_of(name);
    let dt = c.history.dt_s;
    let t0 = c.history.t0_s;
    let mut h =
        Panel::new(format!("{name} at {} rpm", c.speed_rpm()), "time (s)", format!("{name} ({unit})"));
    h.series.push(Series::new(
        "",
        color(0),
        Style::Line,
        c.rows.iter().enumerate().map(|(i, r)| (t0 + i as f64 * dt, r[coord] * scale)).collect(),
    ));
    h.autoscale();
    let mut panels = vec![h];
    if let Some(v) = velocity_of(coord) {
        let vname = STATE_NAMES[v];
        let (vs, vu) = unit_of(vname);
        let mut ph = Panel::new("Phase portrait", format!("{name} ({unit})"), format!("{vname} ({vu})"));
        ph.series.push(Series::new(
            "trajectory",
            color(0),
            Style::Line,
            c.rows.iter().map(|r| (r[coord] * scale, r[v] * vs)).collect(),
        ));
        let mut ps = Panel::new("Poincaré section", format!("{name} ({unit})"), format!("{vname} ({vu})"));
        if let Some(p) = &c.poincare {
            let pts: Vec<(f64, f64)> = p.points.iter().map(|r| (r[coord] * scale, r[v] * vs)).collect();
            let mut s = Series::new("strobe points", color(1), Style::Points, pts.clone());
            s.radius = 3;
            ph.series.push(s.clone());
            ps.series.push(s);
        }
        ph.autoscale();
        ps.autoscale();
        panels.push(ph);
        panels.push(ps);
    }
    Some(Figure {
        name: format!("history-case{}", c.id()),
        caption: format!(
            "Case {} at {} rpm (damper {}, {}): time history, phase portrait and Poincaré section of {name}",
            c.id(),
            c.speed_rpm(),
            c.damper(),
            c.direction()
        ),
        panels,
    })
}

/// The pressure field of each damper at the instant of its largest peak pressure, as a heat map.
pub fn pressure(c: &CaseData) -> Vec<Figure> {
    let mut out = Vec::new();
    for damper in [DamperId::First, DamperId::Second] {
        let Some(f) = c
            .pressure
            .iter()
            .filter(|p| p.damper_id == damper)
            .max_by(|a, b| a.peak_pa.total_cmp(&b.peak_pa))
        else {
            continue;
        };
        let (nt, nz) = (f.theta_rad.len(), f.z_m.len());
        if nt < 2 || nz < 2 {
            continue;
        }
        let edge = |v: &[f64], i: usize, period: Option<f64>| -> (f64, f64) {
            let lo = if i == 0 { v[0] - 0.5 * (v[1] - v[0]) } else { 0.5 * (v[i - 1] + v[i]) };
            let hi = if i + 1 < v.len() {
                0.5 * (v[i] + v[i + 1])
            } else {
                period.map_or(v[i] + 0.5 * (v[i] - v[i - 1]), |p| 0.5 * (v[i] + v[0] + p))
            };
            (lo, hi)
        };
        let deg = 180.0 / std::f64::consts::PI;
        let mut cells = Vec::with_capacity(nt * nz);
        for i in 0..nt {
            let (a, b) = edge(&f.theta_rad, i, Some(std::f64::consts::TAU));
            for j in 0..nz {
                let (za, zb) = edge(&f.z_m, j, None);
                cells.push(Cell {
                    x: (a * deg, b * deg),
                    y: (za * 1e3, zb * 1e3),
                    value: f.pressure_pa[i * nz + j] / 1e6,
                    hatched: false,
                });
            }
        }
        let (lo, hi) = padded(&cells.iter().map(|c| c.value).collect::<Vec<_>>(), 0.0);
        let d = if damper == DamperId::First { 1 } else { 2 };
        let mut p = Panel::new(
            format!("Film pressure, damper {d}, t = {:.6} s", f.t_s),
            "circumferential angle θ (°)",
            "axial position z (mm)",
        );
        p.cells = cells;
        p.color_scale = Some((lo, hi, "p (MPa)".into()));
        p.notes.push(format!(
            "ε = {:.3}, peak {:.3} MPa, cavitated {:.1} %",
            f.eps,
            f.peak_pa / 1e6,
            100.0 * f.cavitated_fraction
        ));
        p.autoscale();
        out.push(Figure {
            name: format!("pressure-case{}-damper{d}", c.id()),
            caption: format!("Squeeze-film pressure field of damper {d} at {} rpm (case {}), at the recorded instant of largest peak pressure", c.speed_rpm(), c.id()),
            panels: vec![p],
        });
    }
    out
}

/// Spectrum waterfall: speed × frequency, colour = log10 amplitude, one panel per damper and direction.
pub fn waterfall(spectra: &[Reduced], coord: usize) -> Option<Figure> {
    if spectra.is_empty() {
        return None;
    }
    let name = STATE_NAMES[coord];
    let (scale, unit) = unit_of(name);
    let mut groups: BTreeMap<(String, String), Vec<&Reduced>> = BTreeMap::new();
    for s in spectra {
        groups.entry((s.damper.clone(), s.direction.clone())).or_default().push(s);
    }
    let logs: Vec<f64> =
        spectra.iter().flat_map(|s| s.amplitude.iter().map(|a| (a * scale).max(1e-12).log10())).collect();
    let top = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = (top - 4.0, top);
    let mut panels = Vec::new();
    for ((damper, dir), mut list) in groups {
        list.sort_by(|a, b| a.speed_rpm.total_cmp(&b.speed_rpm));
        let every = list.len().div_ceil(WATERFALL_COLUMNS).max(1);
        let list: Vec<&Reduced> = list.into_iter().step_by(every).collect();
        let step = list
            .windows(2)
            .map(|w| w[1].speed_rpm - w[0].speed_rpm)
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min);
        let half = if step.is_finite() { 0.5 * step } else { (0.02 * list[0].speed_rpm).max(1.0) };
        let mut p =
            Panel::new(format!("Spectrum of {name}, {damper} {dir}"), "input speed (rpm)", "frequency (Hz)");
        for s in &list {
            let df = s.frequency_hz.windows(2).next().map_or(1.0, |w| w[1] - w[0]);
            for (f, a) in s.frequency_hz.iter().zip(&s.amplitude) {
                p.cells.push(Cell {
                    x: (s.speed_rpm - half, s.speed_rpm + half),
                    y: (f - 0.5 * df, f + 0.5 * df),
                    value: (a * scale).max(1e-12).log10(),
                    hatched: false,
                });
            }
        }
        p.color_scale = Some((lo, hi, format!("log10 A ({unit})")));
        p.autoscale();
        p.y_range.0 = p.y_range.0.max(0.0);
        panels.push(p);
    }
    Some(Figure {
        name: "waterfall".into(),
        caption: format!(
            "Spectrum waterfall of {name}: amplitude (log scale, 4 decades) against speed and frequency up to {WATERFALL_ORDERS} stage-1 mesh orders"
        ),
        panels,
    })
}

/// PPV against speed for every damper side by side, on one scale.
pub fn side_by_side(scan: &Scan, checks: &[SweepCheck], coord: usize) -> Figure {
    let name = STATE_NAMES[coord];
    let name = if name.ends_with("_m") && !MESH.contains(&name) { name } else { "x1_m" };
    let mut panels: Vec<Panel> = dampers(scan).iter().map(|d| ppv_panel(scan, checks, d, name)).collect();
    let y = panels
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.y_range.0), b.max(p.y_range.1)));
    let x = panels
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x_range.0), b.max(p.x_range.1)));
    for p in &mut panels {
        p.y_range = y;
        p.x_range = x;
    }
    Figure {
        name: "dampers-side-by-side".into(),
        caption: format!(
            "PPV of {name} against speed for each damper variant side by side, on a common scale"
        ),
        panels,
    }
}

/// Every figure of the input, and the ones that could not be made with the reason.
pub fn all(input: &PlotInput) -> (Vec<Figure>, Vec<(String, String)>) {
    let scan = &input.scan;
    let checks = &input.checks;
    let mut figs = Vec::new();
    let mut skipped = Vec::new();
    if !scan.maps.is_empty() {
        // a map holds one chain pair per value: the per-damper sweep figures would draw every row over
        // the others, so a map is shown by its heat maps
        figs.extend(super::maps::figures(&scan.maps));
        skipped.push((
            "sweep figures".into(),
            "a map recording: the heat maps show every row; select one value's cases with a study of that value".into(),
        ));
        return (figs, skipped);
    }
    for d in dampers(scan) {
        figs.push(bifurcation(scan, checks, &input.sections, &d, input.coord));
        figs.push(ppv(scan, checks, &d, input.coord));
    }
    match stability(scan) {
        Some(f) => figs.push(f),
        None => skipped.push(("stability".into(), "no Lyapunov or Floquet results recorded".into())),
    }
    match dynamic(scan) {
        Some(f) => figs.push(f),
        None => skipped.push(("dynamic-factor-dte".into(), "no /summary recorded".into())),
    }
    match support_force(scan) {
        Ok(f) => figs.push(f),
        Err(e) => skipped.push(("support-force".into(), e)),
    }
    match campbell(scan) {
        Ok(f) => figs.push(f),
        Err(e) => skipped.push(("campbell".into(), e)),
    }
    let chosen: Vec<&CaseData> = input.chosen.iter().collect();
    match floquet(&chosen) {
        Some(f) => figs.push(f),
        None => {
            skipped.push(("floquet".into(), "no Floquet multipliers recorded at the chosen speeds".into()))
        }
    }
    for c in &chosen {
        match history(c, input.coord) {
            Some(f) => figs.push(f),
            None => skipped.push((format!("history-case{}", c.id()), "no state history recorded".into())),
        }
        let p = pressure(c);
        if p.is_empty() {
            skipped.push((
                format!("pressure-case{}", c.id()),
                if c.damper() == "sfd" {
                    "no pressure field recorded at this speed (a study records them at its --pressure-at speeds)"
                        .into()
                } else {
                    "no pressure field: no squeeze-film damper".into()
                },
            ));
        }
        figs.extend(p);
    }
    match waterfall(&input.spectra, input.coord) {
        Some(f) => figs.push(f),
        None => skipped.push(("waterfall".into(), "no case has a uniform state history".into())),
    }
    figs.push(side_by_side(scan, checks, input.coord));
    (figs, skipped)
}

/// What `plot` wrote.
#[derive(Debug, serde::Serialize)]
pub struct PlotReport {
    /// Figures written.
    pub figures: Vec<super::Written>,
    /// Figures not made, with the reason.
    pub skipped: Vec<(String, String)>,
    /// Status of the input.
    pub status: Status,
    /// Warnings.
    pub warnings: Vec<String>,
}

/// `plot`: read `path` and write every figure into `dir`.
pub fn plot(path: &Path, dir: &Path, opts: &PlotOptions) -> Result<PlotReport, AnalyzeError> {
    let input = read(path, opts)?;
    std::fs::create_dir_all(dir)
        .map_err(|source| AnalyzeError::Output { path: dir.to_path_buf(), source })?;
    let (figs, skipped) = all(&input);
    let mut written = Vec::new();
    for f in &figs {
        if crate::recording::interrupted() {
            return Err(AnalyzeError::Interrupted);
        }
        written.push(
            super::write(f, dir).map_err(|problem| AnalyzeError::Figure { name: f.name.clone(), problem })?,
        );
    }
    Ok(PlotReport { figures: written, skipped, status: input.scan.status, warnings: input.scan.warnings() })
}
