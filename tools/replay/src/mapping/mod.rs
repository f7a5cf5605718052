//! The mapping: a gearsfd recording → a list of [`Item`]s (entity path, timeline values,
//! component arrays). Pure: it reads the [`Reader`] and returns data; nothing here knows Rerun.
//!
//! The entity paths are documented in `tools/replay/README.md`; the tables here (state series,
//! SFD series) and in [`sweep`] (sweep series, bifurcation marks) are the single place that names
//! them, so new message fields plug in as one more table row.
//!
//! Both schema versions are read. Fields that version 2 added (`/case.damper`, `chain_index`,
//! `point_index`, `start`; `/summary.ppv_recorded_um`, `support_force`, `film`, `transient`,
//! `motion_reason`; `/stability/floquet.role` and `periodic_orbit`; `/stability/lyapunov`
//! `spread_1_s` and `pair_spread_1_s`; the `/failure` topic; the version-2 `/sweep` lists) are read
//! where present — from the typed messages or from the messages' JSON — and version-1 files map
//! as before (damper from the label, Floquet results named by their method).
//!
//! Topics outside [`MAPPED_TOPICS`] (a newer schema's, e.g. version 3's `/map`, or another
//! tool's) are left out: [`unknown_topics`] lists them, the binary says so in one line and the
//! `recording/config` document names them. Unknown fields of known messages (version 3's
//! `/case.chain`) are listed in the documents' field lists like every other field.
//!
//! A study writes its cases in completion order, their messages interleaved across cases but
//! contiguous within a point; every lookup here goes by `case_id`, so the order does not matter.

mod sweep;
mod text;

use std::collections::BTreeMap;
use std::f64::consts::PI;

use gearsfd::record::{
    CaseInfo, LyapunovResult, PoincareSet, RawMessage, Reader, RecordError, SfdPressure, StateRow,
};
use serde_json::Value;

use crate::items::{Data, Index, Item, Rgba, SeriesKind};
use gearsfd::vocab::Direction;

pub use sweep::map_sweep_level;
pub use text::map_recording_info;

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

/// The topics this mapping reads: those of schema versions 1 and 2.
pub const MAPPED_TOPICS: [&str; 9] = [
    "/case",
    "/state",
    "/poincare",
    "/sfd/pressure",
    "/stability/floquet",
    "/stability/lyapunov",
    "/summary",
    "/failure",
    "/sweep",
];

/// The topics of the file outside [`MAPPED_TOPICS`], with their message counts, by name.
pub fn unknown_topics(reader: &Reader) -> Vec<(String, usize)> {
    reader
        .topic_counts()
        .into_iter()
        .filter(|(topic, _)| !MAPPED_TOPICS.contains(topic))
        .map(|(topic, n)| (topic.to_owned(), n))
        .collect()
}

/// `/map (3 messages), /x (1 message)`: the unknown topics as one line's list.
pub fn topic_list(topics: &[(String, usize)]) -> String {
    topics
        .iter()
        .map(|(t, n)| format!("{t} ({n} message{})", if *n == 1 { "" } else { "s" }))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The one-line notice for a file with topics this mapping does not know, `None` if it has none.
pub fn unknown_topics_notice(reader: &Reader) -> Option<String> {
    let topics = unknown_topics(reader);
    (!topics.is_empty()).then(|| {
        format!(
            "{}: ignored {} topic{} this replay does not know: {}",
            reader.path().display(),
            topics.len(),
            if topics.len() == 1 { "" } else { "s" },
            topic_list(&topics)
        )
    })
}

/// A case as the selectors and the sweep level see it: its `/case` message plus the damper and
/// direction names used in entity paths.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseView {
    /// The decoded `/case` message.
    pub info: CaseInfo,
    /// Damper variant: `/case.damper` (schema 2: `sfd`, `none`, `linear`), else derived from the
    /// label (schema 1: `with_sfd` → `sfd`, `without_sfd` → `none`, other labels as they are).
    pub damper: String,
    /// `forward`, `backward` or `none`.
    pub direction: String,
    /// Bytes of JSON of all the case's messages (size estimate and progress).
    pub json_bytes: usize,
    /// `/failure.kind` if the point failed (schema 2).
    pub failure: Option<String>,
}

impl CaseView {
    /// The sweep group's path under `sweep/`: the damper, and for a map chain (schema 3,
    /// `/case.chain`) the varied key and value below it ([`chain_tag`]), so that the chains of
    /// a map get one diagram each instead of all drawn over each other.
    pub fn group(&self) -> String {
        match &self.info.chain {
            Some(c) => format!("{}/{}", self.damper, chain_tag(&c.key, c.value)),
            None => self.damper.clone(),
        }
    }

    /// Speed on the `speed_rpm` timeline: rounded to the nearest rpm.
    pub fn speed_index(&self) -> i64 {
        rpm_index(self.info.speed_rpm)
    }
}

/// The entity-path part of a map chain's configuration value: the key (sanitised) and the
/// value in exponent notation with `p` for the decimal point, e.g. `sfd_clearance_m_1p25e-4`
/// for `sfd.clearance_m` = 1.25e-4 m.
pub fn chain_tag(key: &str, value: f64) -> String {
    let v = format!("{value:e}").replace('.', "p");
    format!("{}_{}", path_part(key).trim_end_matches('_'), path_part(&v))
}

/// A speed on the `speed_rpm` timeline: rounded to the nearest rpm (Rerun has no float
/// timeline).
pub fn rpm_index(speed_rpm: f64) -> i64 {
    speed_rpm.round() as i64
}

/// Replace characters that are not safe in an entity path part.
pub fn path_part(s: &str) -> String {
    let out: String =
        s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect();
    if out.is_empty() { "_".to_owned() } else { out }
}

fn json_of(raw: &RawMessage) -> Result<Value, MapError> {
    serde_json::from_slice(&raw.data).map_err(|source| MapError::Json {
        topic: raw.topic.clone(),
        sequence: raw.sequence,
        source,
    })
}

/// The damper name of a schema-1 label.
fn damper_from_label(label: &str) -> String {
    match label {
        "with_sfd" => "sfd".to_owned(),
        "without_sfd" => "none".to_owned(),
        other => path_part(other),
    }
}

/// The messages of one topic and case, in file order.
fn of_case<'a>(reader: &'a Reader, topic: &'a str, id: u32) -> impl Iterator<Item = &'a RawMessage> + 'a {
    reader.messages(topic).filter(move |m| m.case_id == Some(id))
}

/// The cases of the recording, in file order (for a study: the order in which they finished).
pub fn case_views(reader: &Reader) -> Result<Vec<CaseView>, MapError> {
    case_views_sized(reader, &BTreeMap::new())
}

/// [`case_views`] of a reader some of whose messages were left out (a streamed replay keeps the `/state`
/// blocks out of memory): `extra` holds their JSON bytes per case.
pub fn case_views_sized(reader: &Reader, extra: &BTreeMap<u32, usize>) -> Result<Vec<CaseView>, MapError> {
    let mut bytes: BTreeMap<u32, usize> = extra.clone();
    let mut failures: BTreeMap<u32, String> = BTreeMap::new();
    for m in reader.all_messages() {
        if let Some(id) = m.case_id {
            *bytes.entry(id).or_insert(0) += m.data.len();
            if m.topic == "/failure" {
                let kind = json_of(m)?.get("kind").and_then(Value::as_str).unwrap_or("other").to_owned();
                failures.insert(id, kind);
            }
        }
    }
    let views = reader
        .cases()?
        .into_iter()
        .map(|info| {
            let damper = match info.damper {
                Some(d) => d.name().to_owned(),
                None => damper_from_label(&info.label),
            };
            let id = info.case_id;
            CaseView {
                direction: info.sweep_direction.map_or("none", Direction::name).to_owned(),
                damper,
                json_bytes: bytes.get(&id).copied().unwrap_or(0),
                failure: failures.remove(&id),
                info,
            }
        })
        .collect();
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

fn series(
    path: String,
    index: Index,
    values: Vec<f64>,
    name: &str,
    color: Rgba,
    kind: SeriesKind,
) -> [Item; 2] {
    [
        Item { path: path.clone(), index, data: Data::Scalars(values) },
        Item { path, index: Index::Static, data: Data::SeriesStyle { name: name.to_owned(), color, kind } },
    ]
}

fn points(path: String, positions: Vec<[f32; 2]>, color: Rgba, radius_ui: f32) -> Item {
    Item {
        path,
        index: Index::Static,
        data: Data::Points2D { positions, colors: vec![color], labels: Vec::new(), radius_ui },
    }
}

fn xy_um(row: &StateRow, ix: usize, iy: usize) -> [f32; 2] {
    [(row[ix] * UM) as f32, (row[iy] * UM) as f32]
}

/// All items of one case: state histories, orbits, Poincaré section, Floquet multipliers,
/// Lyapunov convergence, SFD pressure fields and film series, and the summary document. A failed
/// point (schema 2) has its `/case` and `/failure` only, so its summary document is its one item.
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
                SeriesKind::Lines,
            ));
        }
        for (k, (gear, ix, iy)) in GEARS.iter().enumerate() {
            let strip = history.rows.iter().map(|r| xy_um(r, *ix, *iy)).collect();
            items.push(Item {
                path: format!("{prefix}/orbit_um/{gear}"),
                index: Index::Static,
                data: Data::LineStrips2D {
                    strips: vec![strip],
                    colors: vec![color(k)],
                    labels: Vec::new(),
                    radius_ui: 1.0,
                },
            });
        }
    }

    // Poincaré section.
    if let Some(PoincareSet { points: section, .. }) = reader.poincare(id)? {
        for (k, (gear, ix, iy)) in GEARS.iter().enumerate() {
            items.push(points(
                format!("{prefix}/poincare_um/{gear}"),
                section.iter().map(|r| xy_um(r, *ix, *iy)).collect(),
                color(k),
                4.0,
            ));
        }
    }

    // Floquet multipliers in the complex plane, with the unit circle.
    let floquets: Vec<_> = of_case(reader, "/stability/floquet", id).collect();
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
            data: Data::LineStrips2D {
                strips: vec![circle],
                colors: vec![color(7)],
                labels: Vec::new(),
                radius_ui: 0.75,
            },
        });
    }
    for (k, raw) in floquets.iter().enumerate() {
        let f: gearsfd::record::FloquetResult = gearsfd::record::reader::decode(raw)?;
        let role = floquet_role(&json_of(raw)?);
        items.push(points(
            format!("{prefix}/floquet/{role}"),
            f.multipliers_re.iter().zip(&f.multipliers_im).map(|(re, im)| [*re as f32, *im as f32]).collect(),
            color(k),
            4.0,
        ));
    }

    // Lyapunov convergence history (sim_time of the accumulation).
    let lyapunov = reader.lyapunov(id)?;
    // (Floquet-derived exponents, schema version 5, have no history)
    if let Some(LyapunovResult { history: Some(history), .. }) = &lyapunov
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
                SeriesKind::Lines,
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
                SeriesKind::LinesAndMarkers,
            ));
        }
    }

    items.push(Item {
        path: format!("{prefix}/summary"),
        index: Index::Static,
        data: Data::TextDocument(text::case_markdown(reader, view, lyapunov.as_ref())?),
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
/// `steady_state`, `family_end`) where present, else its `method` (`shooting`, `steady_state`).
fn floquet_role(json: &Value) -> String {
    let role = json.get("role").or_else(|| json.get("method")).and_then(Value::as_str).unwrap_or("floquet");
    path_part(role)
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
        assert_eq!(rpm_index(7234.5), 7235);
        assert_eq!(rpm_index(7234.49), 7234);
        assert_eq!(chain_tag("sfd.clearance_m", 1.25e-4), "sfd_clearance_m_1p25e-4");
        assert_eq!(chain_tag("supports.cage_stiffness_n_m[*]", 2e7), "supports_cage_stiffness_n_m_2e7");
    }

    #[test]
    fn floquet_results_are_named_by_role_else_method() {
        assert_eq!(
            floquet_role(&serde_json::json!({"method": "shooting", "role": "attractor"})),
            "attractor"
        );
        assert_eq!(floquet_role(&serde_json::json!({"method": "steady_state"})), "steady_state");
        assert_eq!(floquet_role(&serde_json::json!({"method": "shooting"})), "shooting");
    }

    #[test]
    fn mapped_topics_are_the_library_topics() {
        // Every topic mapped is one of the library's (a topic the library adds later is ignored
        // with the notice until the mapping reads it).
        let library: Vec<&str> = gearsfd::record::TOPICS.iter().map(|(t, _, _)| *t).collect();
        for t in MAPPED_TOPICS {
            assert!(library.contains(&t), "{t}");
        }
        let topics = vec![("/map".to_owned(), 3), ("/z".to_owned(), 1)];
        assert_eq!(topic_list(&topics), "/map (3 messages), /z (1 message)");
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
