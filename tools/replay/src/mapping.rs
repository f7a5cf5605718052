//! The mapping: a gearsfd recording → a list of [`Item`]s (entity path, timeline values,
//! component arrays). Pure: it reads the [`Reader`] and returns data; nothing here knows Rerun.
//!
//! The entity paths are documented in `tools/replay/README.md`; the tables below (state series,
//! SFD series, sweep series) are the single place that names them, so new message fields plug in
//! as one more table row.
//!
//! Fields that newer producers add (schema_version 2: `/case.damper`, `/summary.support_force`,
//! `/summary.ppv_recorded_um`, `/stability/floquet.role`, the `/failure` topic) are read from the
//! messages' JSON where present, so this mapping works on both versions.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use gearsfd::record::{CaseInfo, LyapunovResult, PoincareSet, Reader, RecordError, SfdPressure, StateRow};
use serde_json::Value;

use crate::items::{Data, Index, Item, Rgba};

/// Errors of the mapping.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The recording layer could not decode a message.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A message is not valid JSON (the typed decode succeeded, so this is not expected).
    #[error("{topic} message #{sequence} is not JSON: {source}")]
    Json {
        /// Topic of the message.
        topic: String,
        /// MCAP sequence number.
        sequence: u32,
        /// Underlying error.
        source: serde_json::Error,
    },
}

/// A case as the selectors and the sweep level see it: its `/case` message plus the damper and
/// direction names used in entity paths.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseView {
    /// The decoded `/case` message.
    pub info: CaseInfo,
    /// Damper variant: the `/case.damper` field where present (`sfd`, `none`, `linear`), else
    /// derived from the label (`with_sfd` → `sfd`, `without_sfd` → `none`, other labels as
    /// they are).
    pub damper: String,
    /// `forward`, `backward` or `none`.
    pub direction: String,
    /// Bytes of JSON of all the case's messages (size estimate and progress).
    pub json_bytes: usize,
}

impl CaseView {
    /// Speed on the `speed_rpm` timeline: rounded to the nearest rpm.
    pub fn speed_index(&self) -> i64 {
        self.info.speed_rpm.round() as i64
    }
}

/// Replace characters that are not safe in an entity path part.
pub fn path_part(s: &str) -> String {
    let out: String =
        s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect();
    if out.is_empty() { "_".to_owned() } else { out }
}

fn json_of(raw: &gearsfd::record::RawMessage) -> Result<Value, MapError> {
    serde_json::from_slice(&raw.data).map_err(|source| MapError::Json {
        topic: raw.topic.clone(),
        sequence: raw.sequence,
        source,
    })
}

fn damper_from_label(label: &str) -> String {
    match label {
        "with_sfd" => "sfd".to_owned(),
        "without_sfd" => "none".to_owned(),
        other => path_part(other),
    }
}

/// The cases of the recording, in file order.
pub fn case_views(reader: &Reader) -> Result<Vec<CaseView>, MapError> {
    let mut bytes: BTreeMap<u32, usize> = BTreeMap::new();
    for m in reader.all_messages() {
        if let Some(id) = m.case_id {
            *bytes.entry(id).or_insert(0) += m.data.len();
        }
    }
    let infos = reader.cases()?;
    let raws: Vec<_> = reader.messages("/case").collect();
    let mut views = Vec::with_capacity(infos.len());
    for (info, raw) in infos.into_iter().zip(raws) {
        let json = json_of(raw)?;
        let damper = match json.get("damper").and_then(Value::as_str) {
            Some(d) => path_part(d),
            None => damper_from_label(&info.label),
        };
        let direction = json.get("sweep_direction").and_then(Value::as_str).unwrap_or("none").to_owned();
        let json_bytes = bytes.get(&info.case_id).copied().unwrap_or(0);
        views.push(CaseView { info, damper, direction: path_part(&direction), json_bytes });
    }
    Ok(views)
}

/// Entity path prefix of a case.
pub fn case_prefix(case_id: u32) -> String {
    format!("cases/{case_id}")
}

/// Colours of the series, in order (a colour-blind-safe qualitative palette, Okabe & Ito 2008).
const PALETTE: [Rgba; 8] = [
    [0, 114, 178, 255],
    [230, 159, 0, 255],
    [0, 158, 115, 255],
    [204, 121, 167, 255],
    [86, 180, 233, 255],
    [213, 94, 0, 255],
    [240, 228, 66, 255],
    [120, 120, 120, 255],
];

fn color(i: usize) -> Rgba {
    PALETTE[i % PALETTE.len()]
}

/// One state of the 16-state vector as a time series: (index in the state row, group, series
/// name, scale to the unit named by the group).
struct StateSeries {
    index: usize,
    group: &'static str,
    name: &'static str,
    scale: f64,
}

const UM: f64 = 1e6;
const MM_S: f64 = 1e3;

/// The state history entities: `cases/{id}/{group}/{name}`. Order as `STATE_NAMES`.
const STATE_SERIES: [StateSeries; 16] = [
    StateSeries { index: 0, group: "displacement_um", name: "x1", scale: UM },
    StateSeries { index: 1, group: "velocity_mm_s", name: "vx1", scale: MM_S },
    StateSeries { index: 2, group: "displacement_um", name: "y1", scale: UM },
    StateSeries { index: 3, group: "velocity_mm_s", name: "vy1", scale: MM_S },
    StateSeries { index: 4, group: "displacement_um", name: "x2", scale: UM },
    StateSeries { index: 5, group: "velocity_mm_s", name: "vx2", scale: MM_S },
    StateSeries { index: 6, group: "displacement_um", name: "y2", scale: UM },
    StateSeries { index: 7, group: "velocity_mm_s", name: "vy2", scale: MM_S },
    StateSeries { index: 8, group: "displacement_um", name: "x4", scale: UM },
    StateSeries { index: 9, group: "velocity_mm_s", name: "vx4", scale: MM_S },
    StateSeries { index: 10, group: "displacement_um", name: "y4", scale: UM },
    StateSeries { index: 11, group: "velocity_mm_s", name: "vy4", scale: MM_S },
    StateSeries { index: 12, group: "mesh_um", name: "xr1", scale: UM },
    StateSeries { index: 13, group: "mesh_velocity_mm_s", name: "vxr1", scale: MM_S },
    StateSeries { index: 14, group: "mesh_um", name: "xr2", scale: UM },
    StateSeries { index: 15, group: "mesh_velocity_mm_s", name: "vxr2", scale: MM_S },
];

/// Gear centres drawn as orbits and Poincaré sections: (name, x index, y index) in the state row.
const GEARS: [(&str, usize, usize); 3] = [("gear1", 0, 2), ("gear2", 4, 6), ("gear4", 8, 10)];

/// One film quantity of a pressure message.
type SfdValue = fn(&SfdPressure) -> f64;

/// Scalar series of a damper's film, sampled with its pressure fields:
/// `cases/{id}/sfd/damper{d}/{name}`.
const SFD_SERIES: [(&str, SfdValue); 4] = [
    ("eps", |p| p.eps),
    ("peak_kpa", |p| p.peak_pa / 1e3),
    ("film_force_n", |p| p.force_n[0].hypot(p.force_n[1])),
    ("cavitated_fraction", |p| p.cavitated_fraction),
];

/// Points of the unit circle drawn with the Floquet multipliers.
const UNIT_CIRCLE_SEGMENTS: usize = 128;

fn series(path: String, index: Index, values: Vec<f64>, name: &str, color: Rgba, markers: bool) -> [Item; 2] {
    [
        Item { path: path.clone(), index, data: Data::Scalars(values) },
        Item {
            path,
            index: Index::Static,
            data: Data::SeriesStyle { name: name.to_owned(), color, markers },
        },
    ]
}

fn xy_um(row: &StateRow, ix: usize, iy: usize) -> [f32; 2] {
    [(row[ix] * UM) as f32, (row[iy] * UM) as f32]
}

/// All items of one case: state histories, orbits, Poincaré section, Floquet multipliers,
/// Lyapunov convergence, SFD pressure fields and film series, and the summary document.
pub fn map_case(reader: &Reader, view: &CaseView) -> Result<Vec<Item>, MapError> {
    let id = view.info.case_id;
    let prefix = case_prefix(id);
    let mut items = Vec::new();

    // State histories (sim_time) and orbits.
    let history = reader.state_history(id)?;
    if !history.rows.is_empty() {
        for (k, s) in STATE_SERIES.iter().enumerate() {
            let values = history.rows.iter().map(|r| r[s.index] * s.scale).collect();
            items.extend(series(
                format!("{prefix}/{}/{}", s.group, s.name),
                Index::SimTime(history.t_s.clone()),
                values,
                s.name,
                color(k / 2),
                false,
            ));
        }
        for (k, (gear, ix, iy)) in GEARS.iter().enumerate() {
            let strip = history.rows.iter().map(|r| xy_um(r, *ix, *iy)).collect();
            items.push(Item {
                path: format!("{prefix}/orbit_um/{gear}"),
                index: Index::Static,
                data: Data::LineStrips2D { strips: vec![strip], color: color(k), radius_ui: 1.0 },
            });
        }
    }

    // Poincaré section.
    if let Some(PoincareSet { points, .. }) = reader.poincare(id)? {
        for (k, (gear, ix, iy)) in GEARS.iter().enumerate() {
            items.push(Item {
                path: format!("{prefix}/poincare_um/{gear}"),
                index: Index::Static,
                data: Data::Points2D {
                    positions: points.iter().map(|r| xy_um(r, *ix, *iy)).collect(),
                    color: color(k),
                    radius_ui: 4.0,
                },
            });
        }
    }

    // Floquet multipliers in the complex plane, with the unit circle.
    let floquets: Vec<_> = reader.messages("/stability/floquet").filter(|m| m.case_id == Some(id)).collect();
    if !floquets.is_empty() {
        let circle = (0..=UNIT_CIRCLE_SEGMENTS)
            .map(|i| {
                let a = 2.0 * PI * i as f64 / UNIT_CIRCLE_SEGMENTS as f64;
                [a.cos() as f32, a.sin() as f32]
            })
            .collect();
        items.push(Item {
            path: format!("{prefix}/floquet/unit_circle"),
            index: Index::Static,
            data: Data::LineStrips2D { strips: vec![circle], color: color(7), radius_ui: 0.75 },
        });
    }
    for (k, raw) in floquets.iter().enumerate() {
        let f: gearsfd::record::FloquetResult = gearsfd::record::reader::decode(raw)?;
        let role = floquet_role(&json_of(raw)?);
        items.push(Item {
            path: format!("{prefix}/floquet/{role}"),
            index: Index::Static,
            data: Data::Points2D {
                positions: f
                    .multipliers_re
                    .iter()
                    .zip(&f.multipliers_im)
                    .map(|(re, im)| [*re as f32, *im as f32])
                    .collect(),
                color: color(k),
                radius_ui: 4.0,
            },
        });
    }

    // Lyapunov convergence history (sim_time of the accumulation).
    let lyapunov = reader.lyapunov(id)?;
    if let Some(LyapunovResult { history, .. }) = &lyapunov
        && !history.time_s.is_empty()
    {
        let n = history.exponents_1_s.first().map_or(0, Vec::len);
        for k in 0..n {
            let values =
                history.exponents_1_s.iter().map(|row| row.get(k).copied().unwrap_or(f64::NAN)).collect();
            let name = format!("lambda{}", k + 1);
            items.extend(series(
                format!("{prefix}/lyapunov_1_s/{name}"),
                Index::SimTime(history.time_s.clone()),
                values,
                &name,
                color(k),
                false,
            ));
        }
    }

    // SFD pressure fields: a colour-mapped image over (Θ, z) per sampled instant, and the film
    // series at the same instants.
    let pressures = reader.sfd_pressure(id)?;
    let mut by_damper: BTreeMap<u8, Vec<&SfdPressure>> = BTreeMap::new();
    for p in &pressures {
        by_damper.entry(damper_number(p)).or_default().push(p);
    }
    for (d, fields) in &by_damper {
        let base = format!("{prefix}/sfd/damper{d}");
        for p in fields {
            // Each field on its own min–max: the film's peak varies by orders of magnitude over a
            // period, so a common range would leave most instants in the colormap's first step.
            let (lo, hi) = p
                .pressure_pa
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
            let range_kpa =
                if lo.is_finite() && hi > lo { [lo / 1e3, hi / 1e3] } else { [lo.min(0.0) / 1e3, 1.0] };
            let (width, height) = (p.theta_rad.len(), p.z_m.len());
            // Image row = axial node z_j, column = angular node Θ_i (pressure_pa is Θ-major).
            let mut values = vec![0.0f32; width * height];
            for i in 0..width {
                for j in 0..height {
                    values[j * width + i] = (p.pressure_at_pa(i, j).unwrap_or(0.0) / 1e3) as f32;
                }
            }
            items.push(Item {
                path: format!("{base}/pressure_kpa"),
                index: Index::SimTime(vec![p.t_s]),
                data: Data::DepthImage {
                    width: width as u32,
                    height: height as u32,
                    values,
                    range: range_kpa,
                },
            });
        }
        let times: Vec<f64> = fields.iter().map(|p| p.t_s).collect();
        for (k, (name, f)) in SFD_SERIES.iter().enumerate() {
            items.extend(series(
                format!("{base}/{name}"),
                Index::SimTime(times.clone()),
                fields.iter().map(|p| f(p)).collect(),
                name,
                color(k),
                true,
            ));
        }
    }

    items.push(Item {
        path: format!("{prefix}/summary"),
        index: Index::Static,
        data: Data::TextDocument(case_markdown(reader, view, lyapunov.as_ref())?),
    });
    Ok(items)
}

fn damper_number(p: &SfdPressure) -> u8 {
    match p.damper_id {
        gearsfd::record::DamperId::First => 1,
        gearsfd::record::DamperId::Second => 2,
    }
}

/// Name of a Floquet result in entity paths: its `role` (schema 2: `attractor`, `family`,
/// `steady_state`) where present, else its `method` (`shooting`, `steady_state`).
fn floquet_role(json: &Value) -> String {
    let role = json.get("role").or_else(|| json.get("method")).and_then(Value::as_str).unwrap_or("floquet");
    path_part(role)
}

/// Flatten a JSON value into (dotted key, text) rows; long numeric arrays are summarised.
fn json_rows(prefix: &str, value: &Value, skip: &[&str], rows: &mut Vec<(String, String)>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                if skip.contains(&k.as_str()) {
                    continue;
                }
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                json_rows(&key, v, &[], rows);
            }
        }
        Value::Array(a) if a.len() > 6 => rows.push((prefix.to_owned(), format!("[{} values]", a.len()))),
        // A short list of records (e.g. schema 2's `support_force`, one per support): by index.
        Value::Array(a) if a.iter().any(Value::is_object) => {
            for (i, v) in a.iter().enumerate() {
                let key = if prefix.is_empty() { i.to_string() } else { format!("{prefix}.{i}") };
                json_rows(&key, v, &[], rows);
            }
        }
        Value::String(s) => rows.push((prefix.to_owned(), s.clone())),
        other => rows.push((prefix.to_owned(), other.to_string())),
    }
}

/// Fields as a markdown list (`* `field`: value`), which wraps in a narrow view where a table
/// would hide its value column.
fn markdown_fields(rows: &[(String, String)]) -> String {
    rows.iter().map(|(k, v)| format!("* `{k}`: {v}\n")).collect()
}

fn case_markdown(
    reader: &Reader,
    view: &CaseView,
    lyapunov: Option<&LyapunovResult>,
) -> Result<String, MapError> {
    let id = view.info.case_id;
    let mut md = format!(
        "# Case {id}: {} rpm, damper {}, direction {}\n\n",
        view.info.speed_rpm, view.damper, view.direction
    );
    let sections: [(&str, &str, &[&str]); 3] = [
        ("Summary", "/summary", &["case_id"]),
        ("Floquet", "/stability/floquet", &["case_id", "multipliers_re", "multipliers_im"]),
        ("Case", "/case", &["case_id"]),
    ];
    for (title, topic, skip) in sections {
        for raw in reader.messages(topic).filter(|m| m.case_id == Some(id)) {
            let mut rows = Vec::new();
            json_rows("", &json_of(raw)?, skip, &mut rows);
            md.push_str(&format!("## {title}\n\n{}\n", markdown_fields(&rows)));
        }
    }
    if let Some(l) = lyapunov {
        md.push_str("## Lyapunov exponents (1/s)\n\n| i | λ_i |\n|---|---|\n");
        for (i, v) in l.exponents_1_s.iter().enumerate() {
            md.push_str(&format!("| {} | {v:.6} |\n", i + 1));
        }
        md.push_str(&format!(
            "\nsum {:.6} 1/s, ⟨tr J⟩ {:.6} 1/s, convergence ±{:.3} 1/s over {} periods after {} settling periods\n",
            l.sum_1_s, l.mean_trace_1_s, l.convergence_1_s, l.accumulated_periods, l.settle_periods
        ));
    }
    for raw in reader.messages("/failure").filter(|m| m.case_id == Some(id)) {
        let mut rows = Vec::new();
        json_rows("", &json_of(raw)?, &["case_id"], &mut rows);
        md.push_str(&format!("## Failure\n\n{}\n", markdown_fields(&rows)));
    }
    Ok(md)
}

/// The recording-level items: `recording/config` (metadata, end status, warnings, the resolved
/// configuration) and, if the file has any, `recording/failures` and `sweep_results/{label}`.
pub fn map_recording_info(reader: &Reader, views: &[CaseView]) -> Result<Vec<Item>, MapError> {
    let mut md = String::from("# Recording\n\n");
    md.push_str(&format!("* file: `{}`\n", reader.path().display()));
    md.push_str(&format!("* cases: {}\n", views.len()));
    md.push_str(&format!(
        "* end status: {}\n",
        match reader.end_status() {
            Some(gearsfd::record::EndStatus::Complete) => "complete",
            Some(gearsfd::record::EndStatus::Interrupted) => "interrupted",
            None => "none (the producer did not finish the file)",
        }
    ));
    for w in reader.warnings() {
        md.push_str(&format!("* warning: {w}\n"));
    }
    if let Some(meta) = reader.metadata() {
        md.push_str(&format!(
            "* software version: {}\n* schema version: {}\n* command line: `{}`\n\n## Configuration\n\n```toml\n{}\n```\n",
            meta.software_version, meta.schema_version, meta.command_line, meta.config_toml
        ));
    }
    let mut items = vec![Item {
        path: "recording/config".to_owned(),
        index: Index::Static,
        data: Data::TextDocument(md),
    }];

    let failures: Vec<_> = reader.messages("/failure").collect();
    if !failures.is_empty() {
        let mut md = format!("# Failed points ({})\n\n", failures.len());
        for raw in failures {
            let mut rows = Vec::new();
            json_rows("", &json_of(raw)?, &[], &mut rows);
            md.push_str(&markdown_fields(&rows));
            md.push('\n');
        }
        items.push(Item {
            path: "recording/failures".to_owned(),
            index: Index::Static,
            data: Data::TextDocument(md),
        });
    }

    let mut sweeps: BTreeMap<String, String> = BTreeMap::new();
    for raw in reader.messages("/sweep") {
        let json = json_of(raw)?;
        let label = path_part(json.get("label").and_then(Value::as_str).unwrap_or("sweep"));
        let md = sweeps.entry(label.clone()).or_insert_with(|| format!("# Sweep {label}\n\n"));
        sweep_markdown(&json, md);
    }
    for (label, md) in sweeps {
        items.push(Item {
            path: format!("sweep_results/{label}"),
            index: Index::Static,
            data: Data::TextDocument(md),
        });
    }
    Ok(items)
}

/// A `/sweep` message as markdown: scalar fields as a table, every list of records as its own
/// table (so new range and event lists show up without code here).
fn sweep_markdown(json: &Value, md: &mut String) {
    let Value::Object(map) = json else { return };
    let mut scalars = Vec::new();
    for (k, v) in map {
        match v {
            Value::Array(a) if a.iter().any(Value::is_object) => {
                md.push_str(&format!("## {k} ({})\n\n", a.len()));
                let mut keys: Vec<String> = Vec::new();
                for e in a {
                    if let Value::Object(o) = e {
                        for key in o.keys() {
                            if !keys.contains(key) {
                                keys.push(key.clone());
                            }
                        }
                    }
                }
                md.push_str(&format!("| {} |\n|{}\n", keys.join(" | "), "---|".repeat(keys.len())));
                for e in a {
                    let cells: Vec<String> = keys
                        .iter()
                        .map(|key| match e.get(key) {
                            Some(Value::String(s)) => s.clone(),
                            Some(v) => v.to_string(),
                            None => String::new(),
                        })
                        .collect();
                    md.push_str(&format!("| {} |\n", cells.join(" | ")));
                }
                md.push('\n');
            }
            Value::Array(a) if a.iter().all(Value::is_array) && !a.is_empty() => {
                let ranges: Vec<String> = a.iter().map(Value::to_string).collect();
                scalars.push((k.clone(), ranges.join(", ")));
            }
            other => json_rows(k, other, &[], &mut scalars),
        }
    }
    md.push_str(&markdown_fields(&scalars));
    md.push('\n');
}

/// What the sweep series read from one case.
struct CaseData<'a> {
    view: &'a CaseView,
    summary: Option<Value>,
    floquet: Vec<Value>,
    lyapunov_1_s: Option<f64>,
    film_force_peak_n: BTreeMap<u8, f64>,
}

type Extract = fn(&CaseData<'_>) -> Vec<(String, f64)>;

fn numbers_in(value: Option<&Value>) -> Vec<(String, f64)> {
    let mut rows = Vec::new();
    if let Some(v) = value {
        json_rows("", v, &[], &mut rows);
    }
    rows.into_iter()
        .filter_map(|(k, v)| v.parse::<f64>().ok().map(|x| (path_part(k.trim_end_matches("_m")), x)))
        .collect()
}

/// Sweep-level series on the `speed_rpm` timeline: `sweep/{damper}/{direction}/{series}[/{name}]`,
/// one value per case (an empty name gives the series path itself).
const SWEEP_SERIES: [(&str, Extract); 6] = [
    // λ1 from the Lyapunov spectrum, else the summary's λmax.
    ("lambda1_1_s", |c| {
        let l = c.lyapunov_1_s.or_else(|| c.summary.as_ref()?.get("lambda_max_1_s")?.as_f64());
        l.map(|l| (String::new(), l)).into_iter().collect()
    }),
    // max |μ| of each Floquet result, named by role (schema 2) or method.
    ("max_modulus", |c| {
        c.floquet.iter().filter_map(|f| Some((floquet_role(f), f.get("max_modulus")?.as_f64()?))).collect()
    }),
    // Peak-to-peak displacement per coordinate (the analysis window).
    ("ppv_um", |c| numbers_in(c.summary.as_ref().and_then(|s| s.get("ppv_um")))),
    // Schema 2: peak-to-peak over the recorded history.
    ("ppv_recorded_um", |c| numbers_in(c.summary.as_ref().and_then(|s| s.get("ppv_recorded_um")))),
    // Schema 2: transmitted support force (every numeric field of `support_force`).
    ("transmitted_force_n", |c| numbers_in(c.summary.as_ref().and_then(|s| s.get("support_force")))),
    // Peak film force |F| of each damper over its sampled pressure fields.
    ("film_force_peak_n", |c| c.film_force_peak_n.iter().map(|(d, f)| (format!("damper{d}"), *f)).collect()),
];

/// Coordinates of the bifurcation diagrams (Poincaré points against speed):
/// `sweep/{damper}/{direction}/bifurcation_{name}_um_vs_krpm`, (index in the state row, name).
const BIFURCATION_COORDS: [(usize, &str); 1] = [(0, "x1")];

fn case_data<'a>(reader: &Reader, view: &'a CaseView) -> Result<CaseData<'a>, MapError> {
    let id = view.info.case_id;
    let of_case = |topic: &'static str| reader.messages(topic).filter(move |m| m.case_id == Some(id));
    let summary = of_case("/summary").last().map(json_of).transpose()?;
    let floquet = of_case("/stability/floquet").map(json_of).collect::<Result<Vec<_>, _>>()?;
    let lyapunov_1_s = reader.lyapunov(id)?.and_then(|l| l.exponents_1_s.first().copied());
    let mut film_force_peak_n = BTreeMap::new();
    for p in reader.sfd_pressure(id)? {
        let f = p.force_n[0].hypot(p.force_n[1]);
        let e = film_force_peak_n.entry(damper_number(&p)).or_insert(f);
        *e = e.max(f);
    }
    Ok(CaseData { view, summary, floquet, lyapunov_1_s, film_force_peak_n })
}

/// The sweep-level items from all cases of the file, grouped by damper and direction:
/// bifurcation diagrams as `Points2D` in (krpm, µm) and the [`SWEEP_SERIES`] on `speed_rpm`.
pub fn map_sweep_level(reader: &Reader, views: &[CaseView]) -> Result<Vec<Item>, MapError> {
    let mut groups: BTreeMap<(String, String), Vec<&CaseView>> = BTreeMap::new();
    for v in views {
        groups.entry((v.damper.clone(), v.direction.clone())).or_default().push(v);
    }
    let mut items = Vec::new();
    for ((damper, direction), mut cases) in groups {
        cases.sort_by(|a, b| {
            a.info.speed_rpm.total_cmp(&b.info.speed_rpm).then(a.info.case_id.cmp(&b.info.case_id))
        });
        let base = format!("sweep/{damper}/{direction}");
        for (k, (ix, name)) in BIFURCATION_COORDS.iter().enumerate() {
            let mut positions = Vec::new();
            for c in &cases {
                if let Some(p) = reader.poincare(c.info.case_id)? {
                    let krpm = (c.info.speed_rpm / 1e3) as f32;
                    positions.extend(p.points.iter().map(|r| [krpm, (r[*ix] * UM) as f32]));
                }
            }
            items.push(Item {
                path: format!("{base}/bifurcation_{name}_um_vs_krpm"),
                index: Index::Static,
                data: Data::Points2D { positions, color: color(k), radius_ui: 2.5 },
            });
        }
        let data = cases.iter().map(|c| case_data(reader, c)).collect::<Result<Vec<_>, _>>()?;
        for (series_name, extract) in SWEEP_SERIES {
            let mut by_name: BTreeMap<String, (Vec<i64>, Vec<f64>)> = BTreeMap::new();
            for c in &data {
                for (name, value) in extract(c) {
                    let e = by_name.entry(name).or_default();
                    e.0.push(c.view.speed_index());
                    e.1.push(value);
                }
            }
            for (k, (name, (speeds, values))) in by_name.into_iter().enumerate() {
                let (path, label) = if name.is_empty() {
                    (format!("{base}/{series_name}"), series_name.to_owned())
                } else {
                    (format!("{base}/{series_name}/{name}"), name.clone())
                };
                items.extend(series(path, Index::SpeedRpm(speeds), values, &label, color(k), true));
            }
        }
    }
    Ok(items)
}

/// Everything for the given cases: recording info, the cases' items (in the order given) and the
/// sweep level (always from all cases of the file).
pub fn map_recording(reader: &Reader, selected: &[u32]) -> Result<Vec<Item>, MapError> {
    let views = case_views(reader)?;
    let mut items = map_recording_info(reader, &views)?;
    for id in selected {
        if let Some(v) = views.iter().find(|v| v.info.case_id == *id) {
            items.extend(map_case(reader, v)?);
        }
    }
    items.extend(map_sweep_level(reader, &views)?);
    Ok(items)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_parts_are_sanitised() {
        assert_eq!(path_part("with sfd/2"), "with_sfd_2");
        assert_eq!(path_part(""), "_");
        assert_eq!(damper_from_label("with_sfd"), "sfd");
        assert_eq!(damper_from_label("without_sfd"), "none");
    }

    #[test]
    fn newer_schema_fields_are_read_where_present() {
        assert_eq!(
            floquet_role(&serde_json::json!({"method": "shooting", "role": "attractor"})),
            "attractor"
        );
        assert_eq!(floquet_role(&serde_json::json!({"method": "steady_state"})), "steady_state");
        let summary = serde_json::json!({
            "ppv_um": {"x1_m": 2.5},
            "ppv_recorded_um": {"x1_m": 3.5},
            "support_force": [{"mean_n": [1.0, 2.0], "max_n": 120.0, "rms_dynamic_n": 80.0}, {"max_n": 60.0}]
        });
        let view = CaseView {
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
        };
        let data = CaseData {
            view: &view,
            summary: Some(summary),
            floquet: vec![serde_json::json!({"role": "family", "max_modulus": 1.02})],
            lyapunov_1_s: None,
            film_force_peak_n: BTreeMap::new(),
        };
        let got: BTreeMap<&str, Vec<(String, f64)>> =
            SWEEP_SERIES.iter().map(|(n, f)| (*n, f(&data))).collect();
        assert_eq!(got["ppv_recorded_um"], vec![("x1".to_owned(), 3.5)]);
        assert_eq!(
            got["transmitted_force_n"],
            vec![
                ("0_max_n".to_owned(), 120.0),
                ("0_rms_dynamic_n".to_owned(), 80.0),
                ("1_max_n".to_owned(), 60.0)
            ]
        );
        assert_eq!(got["max_modulus"], vec![("family".to_owned(), 1.02)]);
        assert_eq!(got["lambda1_1_s"], vec![]);
        assert_eq!(got["film_force_peak_n"], vec![]);
    }

    #[test]
    fn json_rows_flatten_and_summarise() {
        let v: Value = serde_json::json!({"a": 1, "b": {"c": "x"}, "d": [1, 2, 3, 4, 5, 6, 7], "case_id": 3});
        let mut rows = Vec::new();
        json_rows("", &v, &["case_id"], &mut rows);
        assert_eq!(
            rows,
            vec![
                ("a".to_owned(), "1".to_owned()),
                ("b.c".to_owned(), "x".to_owned()),
                ("d".to_owned(), "[7 values]".to_owned())
            ]
        );
    }

    #[test]
    fn state_series_cover_the_state_vector_in_order() {
        for (i, s) in STATE_SERIES.iter().enumerate() {
            assert_eq!(s.index, i);
            let state = gearsfd::record::STATE_NAMES[i];
            assert_eq!(state.trim_end_matches("_m_s").trim_end_matches("_m"), s.name);
            assert_eq!(s.scale, if state.ends_with("_m_s") { 1e3 } else { 1e6 }, "{state}");
        }
    }
}
