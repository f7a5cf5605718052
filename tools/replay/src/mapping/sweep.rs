//! The sweep level: every case of the file grouped by damper and direction, as bifurcation
//! diagrams (`Points2D` in krpm and µm) with the `/sweep` results drawn on them (class, chaotic
//! and bistable ranges and jumps as bars under the diagram, bifurcation events as vertical
//! lines, failed points as markers), and the [`SWEEP_SERIES`] against speed on `speed_rpm`.

use std::collections::BTreeMap;

use gearsfd::record::Reader;
use serde_json::Value;

use super::text::{bifurcation_short, class_short, floquet_role_v2, sig, sweep_group};
use super::{CaseView, MapError, UM, color, damper_number, json_of, of_case, points, rpm_index, series};
use crate::items::{Data, Index, Item, Rgba, SeriesKind};

/// What the sweep series read from one case.
struct CaseData<'a> {
    view: &'a CaseView,
    summary: Option<Value>,
    floquet: Vec<Value>,
    lyapunov: Option<Value>,
    /// Largest |F| of each damper over its sampled pressure fields.
    film_force_sampled_n: BTreeMap<u8, f64>,
}

/// One value of a sweep series: the series' sub-name (empty: the series path itself), how it is
/// drawn, its speed on `speed_rpm` and the value.
#[derive(Debug, Clone, PartialEq)]
struct SweepValue {
    name: String,
    kind: SeriesKind,
    speed_rpm: i64,
    value: f64,
}

type Extract = fn(&CaseData<'_>) -> Vec<SweepValue>;

impl CaseData<'_> {
    fn value(&self, name: impl Into<String>, kind: SeriesKind, value: f64) -> SweepValue {
        SweepValue { name: name.into(), kind, speed_rpm: self.view.speed_index(), value }
    }

    fn summary_field(&self, key: &str) -> Option<&Value> {
        self.summary.as_ref()?.get(key)
    }

    /// Numbers of a `{state name: value}` object of the summary, named without the `_m`.
    fn per_coordinate(&self, key: &str) -> Vec<SweepValue> {
        let Some(Value::Object(map)) = self.summary_field(key) else { return Vec::new() };
        map.iter()
            .filter_map(|(k, v)| {
                Some(self.value(
                    super::path_part(k.trim_end_matches("_m")),
                    SeriesKind::LinesAndMarkers,
                    v.as_f64()?,
                ))
            })
            .collect()
    }

    /// A number of each damper's `/summary.film` record, named `damper{d}`.
    fn film(&self, key: &str) -> Vec<SweepValue> {
        let Some(Value::Array(film)) = self.summary_field("film") else { return Vec::new() };
        film.iter()
            .enumerate()
            .filter_map(|(i, f)| {
                Some(self.value(
                    format!("damper{}", i + 1),
                    SeriesKind::LinesAndMarkers,
                    f.get(key)?.as_f64()?,
                ))
            })
            .collect()
    }
}

/// Names of the supports of `/summary.support_force` in entity paths (as `/sweep.maxima` names
/// them).
const SUPPORT_NAMES: [&str; 3] = ["support_1", "support_2", "gear4_bearing"];

/// Sweep-level series on the `speed_rpm` timeline: `sweep/{damper}/{direction}/{series}[/{name}]`,
/// one value per case and name (an empty name gives the series path itself).
const SWEEP_SERIES: [(&str, Extract); 8] = [
    // λ1 from the Lyapunov spectrum, else the summary's λmax; ±2 × its spread (schema 2), the
    // band inside which the classification does not call λ1 non-zero.
    ("lambda1_1_s", |c| {
        let lyapunov = c.lyapunov.as_ref();
        let l1 = lyapunov
            .and_then(|l| l.get("exponents_1_s")?.get(0)?.as_f64())
            .or_else(|| c.summary_field("lambda_max_1_s")?.as_f64());
        let mut out: Vec<SweepValue> =
            l1.map(|l| c.value("", SeriesKind::LinesAndMarkers, l)).into_iter().collect();
        // Floquet-derived exponents of a certified orbit (schema 5) are not a running estimate: the class
        // rule reads their spread as 0, and so does the band
        let floquet = lyapunov.and_then(|l| l.get("method")?.as_str()) == Some("floquet");
        let spread =
            if floquet { Some(0.0) } else { lyapunov.and_then(|l| l.get("spread_1_s")?.get(0)?.as_f64()) };
        if let Some(spread) = spread {
            out.push(c.value("plus_two_spread", SeriesKind::Lines, 2.0 * spread));
            out.push(c.value("minus_two_spread", SeriesKind::Lines, -2.0 * spread));
        }
        out
    }),
    // max |μ|: the attractor's orbit where there is one, else the steady-state monodromy — as
    // `steady_state` when it is an orbit's, as markers `non_periodic` when `periodic_orbit` is
    // false (schema 2); the continued family's orbit (stable or not) and where a family ended (at
    // its own speed) as their own series. Schema 1's shooting result counts as the attractor's.
    ("max_modulus", |c| {
        let role = |r: &str| c.floquet.iter().find(|f| floquet_role_v2(f) == r);
        let modulus = |f: &Value| f.get("max_modulus").and_then(Value::as_f64);
        let mut out = Vec::new();
        if let Some(m) = role("attractor").and_then(modulus) {
            out.push(c.value("attractor", SeriesKind::LinesAndMarkers, m));
        } else if let Some(f) = role("steady_state")
            && let Some(m) = modulus(f)
        {
            if f.get("periodic_orbit").and_then(Value::as_bool) == Some(false) {
                out.push(c.value("non_periodic", SeriesKind::Markers, m));
            } else {
                out.push(c.value("steady_state", SeriesKind::LinesAndMarkers, m));
            }
        }
        if let Some(m) = role("family").and_then(modulus) {
            out.push(c.value("family", SeriesKind::LinesAndMarkers, m));
        }
        for f in c.floquet.iter().filter(|f| floquet_role_v2(f) == "family_end") {
            if let Some(m) = modulus(f) {
                let at =
                    f.get("at_speed_rpm").and_then(Value::as_f64).map_or(c.view.speed_index(), rpm_index);
                out.push(SweepValue {
                    name: "family_end".into(),
                    kind: SeriesKind::Markers,
                    speed_rpm: at,
                    value: m,
                });
            }
        }
        out
    }),
    // Peak-to-peak displacement per coordinate over the analysis window.
    ("ppv_um", |c| c.per_coordinate("ppv_um")),
    // Schema 2: peak-to-peak over the recorded history.
    ("ppv_recorded_um", |c| c.per_coordinate("ppv_recorded_um")),
    // Schema 2: force transmitted to the housing, per support: `{support}/{field}`.
    ("transmitted_force_n", |c| {
        let Some(Value::Array(forces)) = c.summary_field("support_force") else { return Vec::new() };
        let mut out = Vec::new();
        for (support, f) in SUPPORT_NAMES.iter().zip(forces) {
            let mut push = |field: &str, v: Option<f64>| {
                if let Some(v) = v {
                    out.push(c.value(format!("{support}/{field}"), SeriesKind::LinesAndMarkers, v));
                }
            };
            push("max", f.get("max_n").and_then(Value::as_f64));
            push("rms_dynamic", f.get("rms_dynamic_n").and_then(Value::as_f64));
            for (key, name) in [("mean_n", "mean"), ("ppv_n", "ppv")] {
                for (i, axis) in ["x", "y"].iter().enumerate() {
                    push(
                        &format!("{name}_{axis}"),
                        f.get(key).and_then(|a| a.get(i)).and_then(Value::as_f64),
                    );
                }
            }
        }
        out
    }),
    // Largest film force |F| per damper: `/summary.film` (schema 2, over the window), else the
    // sampled pressure fields (schema 1).
    ("film_force_peak_n", |c| {
        let film = c.film("max_force_n");
        if !film.is_empty() {
            return film;
        }
        c.film_force_sampled_n
            .iter()
            .map(|(d, f)| c.value(format!("damper{d}"), SeriesKind::LinesAndMarkers, *f))
            .collect()
    }),
    // Schema 2: largest eccentricity ratio per damper (SFD only).
    ("film_eccentricity_max", |c| c.film("max_eccentricity_ratio")),
    // Schema 2: mean power dissipated by each film.
    ("film_power_w", |c| c.film("dissipated_power_w")),
];

/// Coordinates of the bifurcation diagrams (Poincaré points against speed):
/// `sweep/{damper}/{direction}/bifurcation_{name}_um_vs_krpm`, (index in the state row, name).
const BIFURCATION_COORDS: [(usize, &str); 1] = [(0, "x1")];

/// Rows of bars under the bifurcation diagram, from the top: the `/sweep` lists drawn as speed
/// ranges (and the failed points, as markers), `bifurcation_{coord}_um_vs_krpm/{mark}`.
const MARK_ROWS: [&str; 5] = ["class_ranges", "chaotic_ranges", "bistable_ranges", "jumps", "failed"];

const CHAOTIC: Rgba = [213, 94, 0, 255];
const BISTABLE: Rgba = [204, 121, 167, 255];
const JUMP: Rgba = [230, 159, 0, 255];
const FAILED: Rgba = [255, 64, 64, 255];

fn class_color(class: &str) -> Rgba {
    match class {
        "periodic" => [0, 114, 178, 255],
        "quasi_periodic" => [0, 158, 115, 255],
        "chaotic" => CHAOTIC,
        _ => [150, 150, 150, 255],
    }
}

fn event_color(kind: &str) -> Rgba {
    match kind {
        "saddle_node" => [240, 228, 66, 255],
        "period_doubling" => [213, 94, 0, 255],
        "neimark_sacker" => [86, 180, 233, 255],
        _ => [200, 200, 200, 255],
    }
}

fn case_data<'a>(reader: &Reader, view: &'a CaseView) -> Result<CaseData<'a>, MapError> {
    let id = view.info.case_id;
    let summary = of_case(reader, "/summary", id).last().map(json_of).transpose()?;
    let floquet = of_case(reader, "/stability/floquet", id).map(json_of).collect::<Result<Vec<_>, _>>()?;
    let lyapunov = of_case(reader, "/stability/lyapunov", id).last().map(json_of).transpose()?;
    let mut film_force_sampled_n = BTreeMap::new();
    for p in reader.sfd_pressure(id)? {
        let f = p.force_n[0].hypot(p.force_n[1]);
        let e = film_force_sampled_n.entry(damper_number(&p)).or_insert(f);
        *e = e.max(f);
    }
    Ok(CaseData { view, summary, floquet, lyapunov, film_force_sampled_n })
}

/// Where the marks of one diagram go: the diagram's vertical extent (µm), and half a grid step
/// (krpm) by which a range's bar extends beyond its first and last speed.
struct Frame {
    y_lo: f64,
    y_hi: f64,
    half_step_krpm: f64,
}

impl Frame {
    fn new(speeds_rpm: &[f64], ys: impl Iterator<Item = f64>) -> Self {
        let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)));
        let (y_lo, y_hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 0.0) };
        let step =
            speeds_rpm.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0.0).fold(f64::INFINITY, f64::min);
        let half_step_krpm = if step.is_finite() { step / 2e3 } else { 0.05 };
        Frame { y_lo, y_hi, half_step_krpm }
    }

    /// Height of the diagram in µm (at least 1 µm).
    fn span(&self) -> f64 {
        (self.y_hi - self.y_lo).max(1.0)
    }

    /// y of a bar row: under the diagram (Rerun's 2-D y axis points down, so larger y).
    fn row_y(&self, row: &str) -> f32 {
        let k = MARK_ROWS.iter().position(|r| *r == row).unwrap_or(MARK_ROWS.len());
        (self.y_hi + self.span() * (0.10 + 0.07 * k as f64)) as f32
    }

    /// A bar from the cell of speed `lo_rpm` to that of `hi_rpm`.
    fn bar(&self, row: &str, lo_rpm: f64, hi_rpm: f64) -> Vec<[f32; 2]> {
        let y = self.row_y(row);
        vec![
            [(lo_rpm / 1e3 - self.half_step_krpm) as f32, y],
            [(hi_rpm / 1e3 + self.half_step_krpm) as f32, y],
        ]
    }

    /// A vertical line over the diagram at `rpm`.
    fn vertical(&self, rpm: f64) -> Vec<[f32; 2]> {
        let pad = 0.04 * self.span();
        let x = (rpm / 1e3) as f32;
        vec![[x, (self.y_lo - pad) as f32], [x, (self.y_hi + pad) as f32]]
    }
}

/// Strips with a colour and a label each.
#[derive(Default)]
struct Marks {
    strips: Vec<Vec<[f32; 2]>>,
    colors: Vec<Rgba>,
    labels: Vec<String>,
}

impl Marks {
    fn push(&mut self, strip: Vec<[f32; 2]>, color: Rgba, label: String) {
        self.strips.push(strip);
        self.colors.push(color);
        self.labels.push(label);
    }

    fn item(self, path: String, radius_ui: f32) -> Option<Item> {
        (!self.strips.is_empty()).then_some(Item {
            path,
            index: Index::Static,
            data: Data::LineStrips2D {
                strips: self.strips,
                colors: self.colors,
                labels: self.labels,
                radius_ui,
            },
        })
    }
}

fn f(v: &Value, key: &str) -> Option<f64> {
    v.get(key).and_then(Value::as_f64)
}

fn s<'a>(v: &'a Value, key: &str) -> &'a str {
    v.get(key).and_then(Value::as_str).unwrap_or("?")
}

/// `6000–7000 rpm`, or `6500 rpm` for a range of one speed.
fn range_label(lo: f64, hi: f64) -> String {
    if lo == hi { format!("{} rpm", sig(lo)) } else { format!("{}–{} rpm", sig(lo), sig(hi)) }
}

/// Speed (rpm) at which an event is drawn: its refined speed, else the middle of its interval.
fn event_speed_rpm(e: &Value) -> Option<f64> {
    f(e, "refined_speed_rpm").or_else(|| Some(0.5 * (f(e, "speed_lo_rpm")? + f(e, "speed_hi_rpm")?)))
}

/// The `/sweep` results of one damper and direction drawn in the diagram's plane:
/// `{base}/{mark}` for the [`MARK_ROWS`] and `events`.
fn sweep_marks(
    base: &str,
    sweep: Option<&Value>,
    direction: &str,
    frame: &Frame,
    failed: &[&CaseView],
) -> Vec<Item> {
    let list = |key: &str| -> Vec<&Value> {
        match sweep.and_then(|s| s.get(key)) {
            Some(Value::Array(a)) => a
                .iter()
                .filter(|e| e.get("direction").and_then(Value::as_str).is_none_or(|d| d == direction))
                .collect(),
            _ => Vec::new(),
        }
    };
    let mut items = Vec::new();

    let mut m = Marks::default();
    for r in list("class_ranges") {
        let (Some(lo), Some(hi)) = (f(r, "lo_rpm"), f(r, "hi_rpm")) else { continue };
        let class = s(r, "class");
        let label = format!(
            "{} {}",
            class_short(class, r.get("period_n").and_then(Value::as_u64)),
            range_label(lo, hi)
        );
        m.push(frame.bar("class_ranges", lo, hi), class_color(class), label);
    }
    items.extend(m.item(format!("{base}/class_ranges"), 3.0));

    let mut m = Marks::default();
    for r in list("chaotic_ranges") {
        let (Some(lo), Some(hi)) = (f(r, "lo_rpm"), f(r, "hi_rpm")) else { continue };
        m.push(frame.bar("chaotic_ranges", lo, hi), CHAOTIC, format!("chaotic {}", range_label(lo, hi)));
    }
    items.extend(m.item(format!("{base}/chaotic_ranges"), 3.0));

    // Bistable ranges compare the two directions: drawn in both directions' diagrams.
    let mut m = Marks::default();
    for r in list("bistable_ranges") {
        let (Some(lo), Some(hi)) = (f(r, "lo_rpm"), f(r, "hi_rpm")) else { continue };
        let label = format!("bistable ({}) {}", s(r, "reason"), range_label(lo, hi));
        m.push(frame.bar("bistable_ranges", lo, hi), BISTABLE, label);
    }
    items.extend(m.item(format!("{base}/bistable_ranges"), 3.0));

    let mut m = Marks::default();
    for j in list("jumps") {
        let (Some(from), Some(to)) = (f(j, "from_rpm"), f(j, "to_rpm")) else { continue };
        let coordinate = s(j, "coordinate").trim_end_matches("_m");
        let label = format!(
            "jump {coordinate} {}→{} rpm: {}→{} µm",
            sig(from),
            sig(to),
            f(j, "from_ppv_um").map_or_else(|| "?".to_owned(), sig),
            f(j, "to_ppv_um").map_or_else(|| "?".to_owned(), sig)
        );
        m.push(frame.bar("jumps", from.min(to), from.max(to)), JUMP, label);
    }
    items.extend(m.item(format!("{base}/jumps"), 3.0));

    let mut m = Marks::default();
    for e in list("bifurcation_events") {
        let Some(at) = event_speed_rpm(e) else { continue };
        let kind = s(e, "bifurcation");
        let mut label = bifurcation_short(kind).to_owned();
        if let Some(change) = e.get("change").and_then(Value::as_str) {
            label.push_str(&format!(" {change}"));
        }
        label.push_str(&match f(e, "refined_speed_rpm") {
            Some(r) => format!(" {} rpm (refined)", sig(r)),
            None => format!(
                " {}",
                range_label(f(e, "speed_lo_rpm").unwrap_or(at), f(e, "speed_hi_rpm").unwrap_or(at))
            ),
        });
        m.push(frame.vertical(at), event_color(kind), label);
    }
    items.extend(m.item(format!("{base}/events"), 1.5));

    if !failed.is_empty() {
        let y = frame.row_y("failed");
        items.push(Item {
            path: format!("{base}/failed"),
            index: Index::Static,
            data: Data::Points2D {
                positions: failed.iter().map(|v| [(v.info.speed_rpm / 1e3) as f32, y]).collect(),
                colors: vec![FAILED],
                labels: failed
                    .iter()
                    .map(|v| format!("failed: {}", v.failure.as_deref().unwrap_or("other")))
                    .collect(),
                radius_ui: 5.0,
            },
        });
    }
    items
}

/// The events of one direction on the max|μ| plot: the critical multiplier's modulus (the refined
/// one where refined) at the event's speed, `max_modulus/events`.
fn event_values(sweep: Option<&Value>, direction: &str) -> Vec<SweepValue> {
    let Some(Value::Array(events)) = sweep.and_then(|s| s.get("bifurcation_events")) else {
        return Vec::new();
    };
    events
        .iter()
        .filter(|e| e.get("direction").and_then(Value::as_str) == Some(direction))
        .filter_map(|e| {
            let mu = e.get("refined_multiplier").or_else(|| e.get("critical_multiplier"))?;
            let modulus = mu.get(0)?.as_f64()?.hypot(mu.get(1)?.as_f64()?);
            Some(SweepValue {
                name: "events".into(),
                kind: SeriesKind::Markers,
                speed_rpm: rpm_index(event_speed_rpm(e)?),
                value: modulus,
            })
        })
        .collect()
}

/// The sweep-level items from all cases of the file, grouped by damper and direction:
/// bifurcation diagrams as `Points2D` in (krpm, µm) with the `/sweep` marks, and the
/// [`SWEEP_SERIES`] (plus the events on max|μ|) on `speed_rpm`.
pub fn map_sweep_level(reader: &Reader, views: &[CaseView]) -> Result<Vec<Item>, MapError> {
    let mut groups: BTreeMap<(String, String), Vec<&CaseView>> = BTreeMap::new();
    for v in views {
        groups.entry((v.group(), v.direction.clone())).or_default().push(v);
    }
    let mut sweeps: BTreeMap<String, Value> = BTreeMap::new();
    for raw in reader.messages("/sweep") {
        let json = json_of(raw)?;
        sweeps.insert(sweep_group(&json), json);
    }
    let mut items = Vec::new();
    for ((damper, direction), mut cases) in groups {
        cases.sort_by(|a, b| {
            a.info.speed_rpm.total_cmp(&b.info.speed_rpm).then(a.info.case_id.cmp(&b.info.case_id))
        });
        let base = format!("sweep/{damper}/{direction}");
        let sweep = sweeps.get(&damper);
        let mut speeds: Vec<f64> = cases.iter().map(|c| c.info.speed_rpm).collect();
        speeds.dedup();
        let failed: Vec<&CaseView> = cases.iter().copied().filter(|c| c.failure.is_some()).collect();
        let sections = cases
            .iter()
            .map(|c| Ok((c, reader.poincare(c.info.case_id)?)))
            .collect::<Result<Vec<_>, MapError>>()?;
        for (k, (ix, name)) in BIFURCATION_COORDS.iter().enumerate() {
            let mut positions = Vec::new();
            for (c, section) in &sections {
                if let Some(p) = section {
                    let krpm = (c.info.speed_rpm / 1e3) as f32;
                    positions.extend(p.points.iter().map(|r| [krpm, (r[*ix] * UM) as f32]));
                }
            }
            let diagram = format!("{base}/bifurcation_{name}_um_vs_krpm");
            let frame = Frame::new(&speeds, positions.iter().map(|p| f64::from(p[1])));
            items.push(points(diagram.clone(), positions, color(k), 2.5));
            items.extend(sweep_marks(&diagram, sweep, &direction, &frame, &failed));
        }
        let data = cases.iter().map(|c| case_data(reader, c)).collect::<Result<Vec<_>, _>>()?;
        for (series_name, extract) in SWEEP_SERIES {
            let mut values: Vec<SweepValue> = data.iter().flat_map(extract).collect();
            if series_name == "max_modulus" {
                values.extend(event_values(sweep, &direction));
            }
            let mut by_name: BTreeMap<String, (SeriesKind, Vec<i64>, Vec<f64>)> = BTreeMap::new();
            for v in values {
                let e = by_name.entry(v.name).or_insert((v.kind, Vec::new(), Vec::new()));
                e.1.push(v.speed_rpm);
                e.2.push(v.value);
            }
            for (k, (name, (kind, speeds, values))) in by_name.into_iter().enumerate() {
                let (path, label) = if name.is_empty() {
                    (format!("{base}/{series_name}"), series_name.to_owned())
                } else {
                    (format!("{base}/{series_name}/{name}"), name.clone())
                };
                // Rows sorted by speed (a family end sits between grid speeds).
                let mut rows: Vec<(i64, f64)> = speeds.into_iter().zip(values).collect();
                rows.sort_by_key(|r| r.0);
                let (speeds, values) = rows.into_iter().unzip();
                items.extend(series(path, Index::SpeedRpm(speeds), values, &label, color(k), kind));
            }
        }
    }
    Ok(items)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view() -> CaseView {
        CaseView {
            info: serde_json::from_value(serde_json::json!({
                "case_id": 1, "label": "with_sfd", "sweep_direction": "forward", "speed_rpm": 1000.0,
                "mesh_frequency_stage1_hz": 1.0, "mesh_frequency_stage2_hz": 1.0, "system_period_s": 1.0,
                "length_scale_b1_m": 1.0, "time_scale_s": 1.0, "integrator": "rk4", "steps_per_period": 1,
                "state_samples_per_period": 1, "state_recorded_periods": 1
            }))
            .unwrap(),
            damper: "sfd".into(),
            direction: "forward".into(),
            json_bytes: 0,
            failure: None,
        }
    }

    fn got(data: &CaseData<'_>) -> BTreeMap<&'static str, Vec<(String, f64)>> {
        SWEEP_SERIES
            .iter()
            .map(|(n, f)| (*n, f(data).into_iter().map(|v| (v.name, v.value)).collect()))
            .collect()
    }

    #[test]
    fn schema_2_fields_give_their_series() {
        let view = view();
        let summary = serde_json::json!({
            "ppv_um": {"x1_m": 2.5},
            "ppv_recorded_um": {"x1_m": 3.5},
            "support_force": [
                {"mean_n": [1.0, 2.0], "ppv_n": [3.0, 4.0], "max_n": 120.0, "rms_dynamic_n": 80.0},
                {"mean_n": [0.0, 0.0], "ppv_n": [0.0, 0.0], "max_n": 60.0, "rms_dynamic_n": 5.0}
            ],
            "film": [{"max_eccentricity_ratio": 0.4, "max_force_n": 800.0, "dissipated_power_w": 20.0}, {"max_force_n": 700.0, "dissipated_power_w": 21.0}]
        });
        let data = CaseData {
            view: &view,
            summary: Some(summary),
            floquet: vec![
                serde_json::json!({"role": "family", "max_modulus": 1.02}),
                serde_json::json!({"role": "steady_state", "max_modulus": 0.97, "periodic_orbit": false}),
                serde_json::json!({"role": "family_end", "max_modulus": 1.0, "at_speed_rpm": 1234.4}),
            ],
            lyapunov: Some(serde_json::json!({"exponents_1_s": [-3.0, -5.0], "spread_1_s": [0.5, 0.25]})),
            film_force_sampled_n: BTreeMap::from([(1, 5.0)]),
        };
        let got = got(&data);
        assert_eq!(got["ppv_recorded_um"], vec![("x1".to_owned(), 3.5)]);
        assert_eq!(got["transmitted_force_n"].len(), 12);
        assert_eq!(got["transmitted_force_n"][0], ("support_1/max".to_owned(), 120.0));
        assert_eq!(got["transmitted_force_n"][5], ("support_1/ppv_y".to_owned(), 4.0));
        assert_eq!(got["transmitted_force_n"][7], ("support_2/rms_dynamic".to_owned(), 5.0));
        // No attractor: the steady state, marked non-periodic.
        assert_eq!(
            got["max_modulus"],
            vec![
                ("non_periodic".to_owned(), 0.97),
                ("family".to_owned(), 1.02),
                ("family_end".to_owned(), 1.0)
            ]
        );
        let end = SWEEP_SERIES[1].1(&data).pop().unwrap();
        assert_eq!((end.speed_rpm, end.kind), (1234, SeriesKind::Markers));
        assert_eq!(
            got["lambda1_1_s"],
            vec![
                ("".to_owned(), -3.0),
                ("plus_two_spread".to_owned(), 1.0),
                ("minus_two_spread".to_owned(), -1.0)
            ]
        );
        // The film from the summary, not from the sampled fields.
        assert_eq!(
            got["film_force_peak_n"],
            vec![("damper1".to_owned(), 800.0), ("damper2".to_owned(), 700.0)]
        );
        assert_eq!(got["film_eccentricity_max"], vec![("damper1".to_owned(), 0.4)]);
        assert_eq!(got["film_power_w"], vec![("damper1".to_owned(), 20.0), ("damper2".to_owned(), 21.0)]);
    }

    #[test]
    fn schema_1_fields_give_their_series() {
        let view = view();
        let data = CaseData {
            view: &view,
            summary: Some(serde_json::json!({"ppv_um": {"y4_m": 1.5}, "lambda_max_1_s": -7.0})),
            floquet: vec![
                serde_json::json!({"method": "shooting", "max_modulus": 0.8}),
                serde_json::json!({"method": "steady_state", "max_modulus": 0.81}),
            ],
            lyapunov: None,
            film_force_sampled_n: BTreeMap::from([(2, 5.0)]),
        };
        let got = got(&data);
        assert_eq!(got["max_modulus"], vec![("attractor".to_owned(), 0.8)]);
        assert_eq!(got["lambda1_1_s"], vec![("".to_owned(), -7.0)]);
        assert_eq!(got["film_force_peak_n"], vec![("damper2".to_owned(), 5.0)]);
        assert_eq!(got["transmitted_force_n"], vec![]);
        assert_eq!(got["ppv_um"], vec![("y4".to_owned(), 1.5)]);
    }

    #[test]
    fn marks_sit_under_the_diagram_and_events_across_it() {
        let frame = Frame::new(&[6000.0, 6500.0, 7000.0], [-10.0, 10.0].into_iter());
        assert_eq!(frame.span(), 20.0);
        assert_eq!(frame.row_y("class_ranges"), 12.0);
        assert_eq!(frame.row_y("failed"), (10.0 + 20.0 * (0.10 + 0.07 * 4.0)) as f32);
        assert_eq!(
            frame.bar("jumps", 6500.0, 6500.0),
            vec![[6.25, frame.row_y("jumps")], [6.75, frame.row_y("jumps")]]
        );
        assert_eq!(frame.vertical(6250.0), vec![[6.25, -10.8], [6.25, 10.8]]);
        let sweep = serde_json::json!({
            "class_ranges": [{"direction": "forward", "class": "periodic", "period_n": 1, "lo_rpm": 6000.0, "hi_rpm": 7000.0},
                             {"direction": "backward", "class": "chaotic", "lo_rpm": 6000.0, "hi_rpm": 7000.0}],
            "bistable_ranges": [{"lo_rpm": 6500.0, "hi_rpm": 6500.0, "reason": "orbit"}],
            "bifurcation_events": [{"direction": "forward", "speed_lo_rpm": 6000.0, "speed_hi_rpm": 6500.0,
                                    "bifurcation": "period_doubling", "change": "loss", "critical_multiplier": [-1.1, 0.0]}]
        });
        let items = sweep_marks("d", Some(&sweep), "forward", &frame, &[]);
        let labels: Vec<(&str, &Vec<String>)> = items
            .iter()
            .map(|i| match &i.data {
                Data::LineStrips2D { labels, .. } => (i.path.as_str(), labels),
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(
            labels,
            vec![
                ("d/class_ranges", &vec!["P1 6000–7000 rpm".to_owned()]),
                ("d/bistable_ranges", &vec!["bistable (orbit) 6500 rpm".to_owned()]),
                ("d/events", &vec!["PD loss 6000–6500 rpm".to_owned()]),
            ]
        );
        assert_eq!(
            event_values(Some(&sweep), "forward"),
            vec![SweepValue {
                name: "events".into(),
                kind: SeriesKind::Markers,
                speed_rpm: 6250,
                value: 1.1
            }]
        );
    }
}
