//! The markdown documents: the recording's config (`recording/config`), its failed points
//! (`recording/failures`), each `/sweep` message (`sweep_results/{label}`) and each case's
//! summary (`cases/{id}/summary`).
//!
//! Known fields get tables with their units (the support forces, the film, the Floquet roles,
//! the Lyapunov spectrum with its spreads, the sweep's ranges, jumps, events and maxima); every
//! message is also listed field by field, so fields of newer schemas show without code here.

use std::collections::BTreeMap;

use gearsfd::record::{LyapunovResult, Reader};
use gearsfd::vocab::ExponentMethod;
use serde_json::Value;

use super::{CaseView, MapError, damper_from_label, json_of, of_case, path_part};
use crate::items::{Data, Index, Item};

/// Names of the three supports of `/summary.support_force`, in order.
pub(super) const SUPPORTS: [&str; 3] =
    ["damper 1 (gear 1)", "damper 2 (intermediate shaft)", "gear-4 bearing"];

/// A number with at most 5 significant digits, trailing zeros dropped (`8000`, `-366.33`,
/// `0.80712`); scientific notation outside 1e-4 … 1e10.
pub(super) fn sig(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let magnitude = v.abs().log10().floor() as i32;
    if !(-4..=9).contains(&magnitude) {
        return format!("{v:.4e}");
    }
    let decimals = (4 - magnitude).max(0) as usize;
    let text = format!("{v:.decimals$}");
    let text = if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.') } else { &text };
    if text == "-0" { "0".to_owned() } else { text.to_owned() }
}

fn num(v: Option<&Value>) -> String {
    match v {
        Some(Value::Number(n)) => n.as_f64().map_or_else(|| n.to_string(), sig),
        Some(Value::String(s)) => s.clone(),
        Some(Value::Bool(b)) => b.to_string(),
        Some(Value::Array(a)) if is_complex(a) => complex(a),
        Some(other) => other.to_string(),
        None => "–".to_owned(),
    }
}

fn is_complex(a: &[Value]) -> bool {
    a.len() == 2 && a.iter().all(Value::is_number)
}

/// `[re, im]` as `re ± |im|i (|μ| m)`, the bars escaped for markdown tables.
fn complex(a: &[Value]) -> String {
    let (re, im) = (a[0].as_f64().unwrap_or(f64::NAN), a[1].as_f64().unwrap_or(f64::NAN));
    let sign = if im < 0.0 { '−' } else { '+' };
    format!("{} {sign} {}i (\\|μ\\| {})", sig(re), sig(im.abs()), sig(re.hypot(im)))
}

/// Flatten a JSON value into (dotted key, text) rows; long numeric arrays are summarised.
pub(super) fn json_rows(prefix: &str, value: &Value, skip: &[&str], rows: &mut Vec<(String, String)>) {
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
        // A short list of records (e.g. `support_force`, one per support): by index.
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

fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut md = format!("| {} |\n|{}\n", header.join(" | "), "---|".repeat(header.len()));
    for r in rows {
        md.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    md.push('\n');
    md
}

/// `P1`, `P2`, `QP`, `chaotic`, `unclassified` for a motion class and period.
pub(super) fn class_short(class: &str, period_n: Option<u64>) -> String {
    match (class, period_n) {
        ("periodic", Some(n)) => format!("P{n}"),
        ("periodic", None) => "periodic".to_owned(),
        ("quasi_periodic", _) => "QP".to_owned(),
        (other, _) => other.to_owned(),
    }
}

/// `SN`, `PD`, `NS` for a bifurcation kind.
pub(super) fn bifurcation_short(kind: &str) -> &str {
    match kind {
        "saddle_node" => "SN",
        "period_doubling" => "PD",
        "neimark_sacker" => "NS",
        other => other,
    }
}

/// The role of a Floquet result, with schema 1's method as the role it plays (a converged
/// shooting orbit is the attractor's).
pub(super) fn floquet_role_v2(json: &Value) -> &str {
    match (json.get("role").and_then(Value::as_str), json.get("method").and_then(Value::as_str)) {
        (Some(role), _) => role,
        (None, Some("shooting")) => "attractor",
        (None, Some(method)) => method,
        (None, None) => "floquet",
    }
}

pub(super) fn case_markdown(
    reader: &Reader,
    view: &CaseView,
    lyapunov: Option<&LyapunovResult>,
) -> Result<String, MapError> {
    let id = view.info.case_id;
    let info = &view.info;
    let mut md = format!(
        "# Case {id}: {} rpm, damper {}, direction {}\n\n",
        info.speed_rpm, view.damper, view.direction
    );
    let mut place = Vec::new();
    if let Some(c) = info.chain_index {
        place.push(format!("chain {c}"));
    }
    if let Some(p) = info.point_index {
        place.push(format!("point {p}"));
    }
    if let Some(s) = info.start {
        place.push(format!(
            "start {}",
            serde_json::to_value(s).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
        ));
    }
    if let Some(w) = info.window_periods {
        place.push(format!("window {w} periods"));
    }
    if let Some(n) = info.poincare_points {
        place.push(format!("{n} stroboscopic points"));
    }
    if !place.is_empty() {
        md.push_str(&format!("{}\n\n", place.join(" · ")));
    }
    for raw in of_case(reader, "/failure", id) {
        let f = json_of(raw)?;
        md.push_str(&format!(
            "**Failed** ({}): {}\n\n",
            num(f.get("kind")),
            f.get("message").and_then(Value::as_str).unwrap_or("")
        ));
    }

    let summary = of_case(reader, "/summary", id).last().map(json_of).transpose()?;
    let floquet = of_case(reader, "/stability/floquet", id).map(json_of).collect::<Result<Vec<_>, _>>()?;
    if let Some(s) = &summary {
        md.push_str("## Motion\n\n");
        let class = s.get("motion_class").and_then(Value::as_str).unwrap_or("?");
        let mut line = format!("* class: {}", class_short(class, s.get("period_n").and_then(Value::as_u64)));
        if let Some(r) = s.get("motion_reason").and_then(Value::as_str) {
            line.push_str(&format!(" (`{r}`)"));
        }
        md.push_str(&line);
        md.push('\n');
        if let Some(l) = lyapunov {
            let mut line = format!("* λ1: {} 1/s", sig(l.exponents_1_s.first().copied().unwrap_or(f64::NAN)));
            if let Some(n) = l.period_n.filter(|_| l.method() == ExponentMethod::Floquet) {
                line.push_str(&format!(", from the multipliers of the certified period-{n} orbit"));
            }
            if let Some(s) = l.spread_1_s.as_ref().and_then(|s| s.first()) {
                line.push_str(&format!(", spread {} 1/s", sig(*s)));
            }
            if let Some(p) = l.pair_spread_1_s {
                line.push_str(&format!(", pair spread {} 1/s", sig(p)));
            }
            md.push_str(&line);
            md.push('\n');
        }
        if let Some(t) = s.get("transient") {
            md.push_str(&format!(
                "* transient: {} periods ({} s), ended by `{}`, {}{}\n",
                num(t.get("periods")),
                num(t.get("duration_s")),
                num(t.get("ended_by")),
                if t.get("settled").and_then(Value::as_bool) == Some(true) {
                    "settled"
                } else {
                    "not settled"
                },
                match t.get("extended_periods").and_then(Value::as_u64) {
                    Some(n) if n > 0 => format!(", extended by {n} periods"),
                    _ => String::new(),
                }
            ));
        }
        let ppv = s.get("ppv_um").and_then(Value::as_object);
        let recorded = s.get("ppv_recorded_um").and_then(Value::as_object);
        if let Some(ppv) = ppv {
            md.push_str("\n## PPV (µm)\n\n");
            let rows: Vec<Vec<String>> = ppv
                .iter()
                .map(|(k, v)| {
                    vec![
                        k.trim_end_matches("_m").to_owned(),
                        num(Some(v)),
                        num(recorded.and_then(|r| r.get(k))),
                    ]
                })
                .collect();
            md.push_str(&table(&["coordinate", "window", "recorded history"], &rows));
        }
        if let Some(Value::Array(forces)) = s.get("support_force") {
            md.push_str("## Transmitted force (N)\n\n");
            let rows: Vec<Vec<String>> = forces
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let pair = |k: &str| match f.get(k) {
                        Some(Value::Array(a)) if a.len() == 2 => {
                            format!("{}, {}", num(a.first()), num(a.get(1)))
                        }
                        other => num(other),
                    };
                    vec![
                        SUPPORTS.get(i).map_or_else(|| i.to_string(), |s| (*s).to_owned()),
                        pair("mean_n"),
                        pair("ppv_n"),
                        num(f.get("rms_dynamic_n")),
                        num(f.get("max_n")),
                    ]
                })
                .collect();
            md.push_str(&table(&["support", "mean x, y", "ppv x, y", "rms dynamic", "max \\|F\\|"], &rows));
        }
        if let Some(Value::Array(film)) = s.get("film") {
            md.push_str("## Film\n\n");
            let rows: Vec<Vec<String>> = film
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    vec![
                        format!("damper {}", i + 1),
                        num(f.get("max_eccentricity_ratio")),
                        num(f.get("max_force_n")),
                        num(f.get("dissipated_power_w")),
                    ]
                })
                .collect();
            md.push_str(&table(&["damper", "max ε", "max force (N)", "dissipated power (W)"], &rows));
        }
    }
    if !floquet.is_empty() {
        md.push_str("## Floquet multipliers\n\n");
        let rows: Vec<Vec<String>> = floquet
            .iter()
            .map(|f| {
                let role = floquet_role_v2(f);
                let role = match f.get("at_speed_rpm") {
                    Some(v) => format!("{role} (at {} rpm)", num(Some(v))),
                    None => role.to_owned(),
                };
                vec![
                    role,
                    num(f.get("method")),
                    num(f.get("periodic_orbit")),
                    num(f.get("period_n")),
                    num(f.get("max_modulus")),
                    num(f.get("bifurcation")),
                    num(f.get("orbit_residual")),
                ]
            })
            .collect();
        md.push_str(&table(
            &["role", "method", "periodic orbit", "n", "max \\|μ\\|", "bifurcation", "residual"],
            &rows,
        ));
    }
    if let Some(l) = lyapunov {
        md.push_str("## Lyapunov exponents (1/s)\n\n| i | λ_i | spread |\n|---|---|---|\n");
        for (i, v) in l.exponents_1_s.iter().enumerate() {
            let spread =
                l.spread_1_s.as_ref().and_then(|s| s.get(i)).map_or_else(|| "–".to_owned(), |s| sig(*s));
            md.push_str(&format!("| {} | {v:.6} | {spread} |\n", i + 1));
        }
        match (l.convergence_1_s, l.accumulated_periods, l.settle_periods) {
            (Some(c), Some(a), Some(s)) => md.push_str(&format!(
                "\nsum {:.6} 1/s, ⟨tr J⟩ {:.6} 1/s, convergence ±{c:.3} 1/s over {a} periods after {s} settling \
                 periods\n\n",
                l.sum_1_s, l.mean_trace_1_s
            )),
            _ => md.push_str(&format!(
                "\nsum {:.6} 1/s, ⟨tr J⟩ {:.6} 1/s: ln|μ_i|/(nT) of the Floquet multipliers of the certified \
                 period-{} orbit (no tangent integration)\n\n",
                l.sum_1_s,
                l.mean_trace_1_s,
                l.period_n.unwrap_or(0)
            )),
        }
    }

    // Every field of every message, as recorded.
    let sections: [(&str, &str, &[&str]); 4] = [
        ("Summary", "/summary", &["case_id"]),
        ("Floquet", "/stability/floquet", &["case_id", "multipliers_re", "multipliers_im"]),
        ("Case", "/case", &["case_id"]),
        ("Failure", "/failure", &["case_id"]),
    ];
    for (title, topic, skip) in sections {
        for raw in of_case(reader, topic, id) {
            let json = json_of(raw)?;
            let mut rows = Vec::new();
            json_rows("", &json, skip, &mut rows);
            let title = match (topic, json.get("role").and_then(Value::as_str)) {
                ("/stability/floquet", Some(role)) => format!("{title} ({role})"),
                _ => title.to_owned(),
            };
            md.push_str(&format!("## {title}\n\n{}\n", markdown_fields(&rows)));
        }
    }
    Ok(md)
}

/// The recording-level items: `recording/config` (metadata, end status, warnings, the resolved
/// configuration), `recording/failures` (schema 2, if any point failed) and one
/// `sweep_results/{label}` per `/sweep` message.
pub fn map_recording_info(reader: &Reader, views: &[CaseView]) -> Result<Vec<Item>, MapError> {
    let mut md = String::from("# Recording\n\n");
    md.push_str(&format!("* file: `{}`\n", reader.path().display()));
    let failed = views.iter().filter(|v| v.failure.is_some()).count();
    md.push_str(&format!(
        "* cases: {}{}\n",
        views.len(),
        if failed > 0 { format!(" ({failed} failed)") } else { String::new() }
    ));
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
    let unknown = super::unknown_topics(reader);
    if !unknown.is_empty() {
        md.push_str(&format!(
            "* ignored topics (not known to this replay): {}\n",
            super::topic_list(&unknown)
        ));
    }
    if let Some(meta) = reader.metadata() {
        md.push_str(&format!(
            "* software version: {}\n* schema version: {}\n",
            meta.software_version, meta.schema_version
        ));
        if let Some(p) = &meta.preset {
            md.push_str(&format!("* preset: {p}\n"));
        }
        if let Some(kind) = meta
            .plan_json
            .as_deref()
            .and_then(|p| serde_json::from_str::<Value>(p).ok())
            .and_then(|p| p.get("kind").and_then(Value::as_str).map(str::to_owned))
        {
            md.push_str(&format!("* plan: {kind}\n"));
        }
        md.push_str(&format!(
            "* command line: `{}`\n\n## Configuration\n\n```toml\n{}\n```\n",
            meta.command_line, meta.config_toml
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
        let mut rows = Vec::new();
        for raw in &failures {
            let f = json_of(raw)?;
            let view = raw.case_id.and_then(|id| views.iter().find(|v| v.info.case_id == id));
            rows.push(vec![
                raw.case_id.map_or_else(|| "–".to_owned(), |id| id.to_string()),
                view.map_or_else(|| "–".to_owned(), |v| sig(v.info.speed_rpm)),
                view.map_or_else(|| "–".to_owned(), |v| v.damper.clone()),
                view.map_or_else(|| "–".to_owned(), |v| v.direction.clone()),
                num(f.get("kind")),
                f.get("message").and_then(Value::as_str).unwrap_or("").replace('|', "\\|"),
            ]);
        }
        md.push_str(&table(&["case", "speed (rpm)", "damper", "direction", "kind", "message"], &rows));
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
        let md = sweeps.entry(label.clone()).or_default();
        md.push_str(&sweep_markdown(&json, views));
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

/// The sweep group of a `/sweep` message: [`sweep_damper`], and below it the map chain's
/// configuration value when the message has one (schema 3), as [`super::CaseView::group`].
pub(super) fn sweep_group(json: &Value) -> String {
    let damper = sweep_damper(json);
    let chain = json.get("chain");
    let key = chain.and_then(|c| c.get("key")).and_then(Value::as_str);
    let value = chain.and_then(|c| c.get("value")).and_then(Value::as_f64);
    match (key, value) {
        (Some(k), Some(v)) => format!("{damper}/{}", super::chain_tag(k, v)),
        _ => damper,
    }
}

/// The damper of a `/sweep` message: its `damper` (schema 2), else from its label.
pub(super) fn sweep_damper(json: &Value) -> String {
    match json.get("damper").and_then(Value::as_str) {
        Some(d) => path_part(d),
        None => damper_from_label(json.get("label").and_then(Value::as_str).unwrap_or("")),
    }
}

/// A list's key in the message, its section title and its (key, header) columns.
type SweepList = (&'static str, &'static str, &'static [(&'static str, &'static str)]);

/// Columns of the known `/sweep` lists (schema 2), in order, with their headers. Keys an entry
/// has beyond these (schema 1, or a newer schema) are appended as further columns.
const SWEEP_LISTS: [SweepList; 6] = [
    (
        "class_ranges",
        "Motion classes",
        &[
            ("direction", "direction"),
            ("class", "class"),
            ("period_n", "n"),
            ("lo_rpm", "from (rpm)"),
            ("hi_rpm", "to (rpm)"),
        ],
    ),
    (
        "chaotic_ranges",
        "Chaotic ranges",
        &[("direction", "direction"), ("lo_rpm", "from (rpm)"), ("hi_rpm", "to (rpm)")],
    ),
    (
        "bistable_ranges",
        "Bistable ranges",
        &[("lo_rpm", "from (rpm)"), ("hi_rpm", "to (rpm)"), ("reason", "reason")],
    ),
    (
        "jumps",
        "Jumps",
        &[
            ("direction", "direction"),
            ("from_rpm", "from (rpm)"),
            ("to_rpm", "to (rpm)"),
            ("coordinate", "coordinate"),
            ("from_ppv_um", "PPV before (µm)"),
            ("to_ppv_um", "PPV after (µm)"),
        ],
    ),
    (
        "bifurcation_events",
        "Bifurcation events",
        &[
            ("direction", "direction"),
            ("speed_lo_rpm", "from (rpm)"),
            ("speed_hi_rpm", "to (rpm)"),
            ("bifurcation", "bifurcation"),
            ("change", "change"),
            ("source", "source"),
            ("critical_multiplier", "critical μ"),
            ("refined_speed_rpm", "refined speed (rpm)"),
            ("refined_multiplier", "refined μ"),
        ],
    ),
    (
        "maxima",
        "Maxima",
        &[
            ("quantity", "quantity"),
            ("direction", "direction"),
            ("speed_rpm", "speed (rpm)"),
            ("value", "value (µm or N)"),
        ],
    ),
];

fn list_table(entries: &[Value], columns: &[(&str, &str)]) -> String {
    let mut keys: Vec<(String, String)> =
        columns.iter().map(|(k, h)| ((*k).to_owned(), (*h).to_owned())).collect();
    for e in entries {
        if let Value::Object(o) = e {
            for key in o.keys() {
                if !keys.iter().any(|(k, _)| k == key) {
                    keys.push((key.clone(), key.clone()));
                }
            }
        }
    }
    // Known columns no entry has (e.g. `refined_speed_rpm` without `--refine`) are left out.
    keys.retain(|(k, _)| entries.iter().any(|e| e.get(k).is_some()));
    let header: Vec<&str> = keys.iter().map(|(_, h)| h.as_str()).collect();
    let rows: Vec<Vec<String>> =
        entries.iter().map(|e| keys.iter().map(|(k, _)| num(e.get(k))).collect()).collect();
    table(&header, &rows)
}

fn case_list(ids: &[Value], views: &[CaseView]) -> String {
    if ids.is_empty() {
        return "none".to_owned();
    }
    ids.iter()
        .map(|id| {
            let view = id.as_u64().and_then(|id| views.iter().find(|v| u64::from(v.info.case_id) == id));
            match view {
                Some(v) => format!("{} ({} rpm)", v.info.case_id, sig(v.info.speed_rpm)),
                None => id.to_string(),
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A `/sweep` message as markdown: its grid and cases, then its record lists as tables (the known
/// lists of schema 2 with fixed columns, any other list with its keys as columns) and the
/// remaining fields as a list.
pub(super) fn sweep_markdown(json: &Value, views: &[CaseView]) -> String {
    let Value::Object(map) = json else { return String::new() };
    let label = map.get("label").and_then(Value::as_str).unwrap_or("sweep");
    let mut md = format!("# Sweep {label} (damper {})\n\n", sweep_damper(json));
    if let Some(Value::Array(speeds)) = map.get("speeds_rpm") {
        let (lo, hi) = (speeds.first(), speeds.last());
        md.push_str(&format!("* speeds: {} from {} to {} rpm\n", speeds.len(), num(lo), num(hi)));
    }
    let mut done: Vec<&str> = vec!["label", "damper", "speeds_rpm"];
    if let Some(Value::Array(ids)) = map.get("failed_case_ids") {
        md.push_str(&format!("* failed cases: {}\n", case_list(ids, views)));
        done.push("failed_case_ids");
    }
    for key in ["forward_case_ids", "backward_case_ids"] {
        if let Some(Value::Array(ids)) = map.get(key) {
            md.push_str(&format!(
                "* `{key}`: {}\n",
                if ids.is_empty() { "none".to_owned() } else { num(map.get(key)) }
            ));
            done.push(key);
        }
    }
    md.push('\n');
    for (key, title, columns) in SWEEP_LISTS {
        if let Some(Value::Array(entries)) = map.get(key) {
            done.push(key);
            if entries.is_empty() {
                md.push_str(&format!("## {title}: none\n\n"));
            } else {
                md.push_str(&format!("## {title} ({})\n\n{}", entries.len(), list_table(entries, columns)));
            }
        }
    }
    let mut scalars = Vec::new();
    for (k, v) in map {
        if done.contains(&k.as_str()) {
            continue;
        }
        match v {
            Value::Array(a) if a.iter().any(Value::is_object) => {
                md.push_str(&format!("## {k} ({})\n\n{}", a.len(), list_table(a, &[])));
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
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_five_significant_digits() {
        assert_eq!(sig(-366.3280597847133), "-366.33");
        assert_eq!(sig(0.8071180284082676), "0.80712");
        assert_eq!(sig(15450.370332388253), "15450");
        assert_eq!(sig(8000.0), "8000");
        assert_eq!(sig(0.0), "0");
        assert_eq!(sig(1.5608532574023803e-14), "1.5609e-14");
        assert_eq!(sig(5.0), "5");
        assert_eq!(sig(-0.00001), "-1.0000e-5");
        assert_eq!(complex(&[Value::from(-1.05), Value::from(-0.02)]), "-1.05 − 0.02i (\\|μ\\| 1.0502)");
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
    fn fields_a_newer_schema_adds_are_listed() {
        // Version 3's `/case.chain` object, once the library reads it: two dotted rows.
        let case = serde_json::json!({"case_id": 3, "chain": {"key": "supports.cage_stiffness_n_m[*]", "value": 2.0e7}});
        let mut rows = Vec::new();
        json_rows("", &case, &["case_id"], &mut rows);
        assert_eq!(
            markdown_fields(&rows),
            "* `chain.key`: supports.cage_stiffness_n_m[*]\n* `chain.value`: 20000000.0\n"
        );
    }

    #[test]
    fn sweep_lists_of_either_schema_become_tables() {
        // Schema 1: `bistable_ranges_rpm` pairs, jumps at one speed.
        let v1 = serde_json::json!({
            "label": "with_sfd", "speeds_rpm": [1000.0, 2000.0], "case_ids": [0, 1],
            "bistable_ranges_rpm": [[1500.0, 2500.0]],
            "jumps": [{"speed_rpm": 2000.0, "direction": "forward", "coordinate": "x1_m", "from_ppv_um": 5.0, "to_ppv_um": 25.0}],
            "bifurcation_events": []
        });
        let md = sweep_markdown(&v1, &[]);
        assert!(
            md.starts_with("# Sweep with_sfd (damper sfd)\n\n* speeds: 2 from 1000 to 2000 rpm\n"),
            "{md}"
        );
        assert!(
            md.contains(
                "## Jumps (1)\n\n| direction | coordinate | PPV before (µm) | PPV after (µm) | speed_rpm |\n"
            ),
            "{md}"
        );
        assert!(md.contains("| forward | x1_m | 5 | 25 | 2000 |\n"), "{md}");
        assert!(md.contains("## Bifurcation events: none\n"), "{md}");
        assert!(md.contains("* `bistable_ranges_rpm`: [1500.0,2500.0]\n"), "{md}");
        assert!(md.contains("* `case_ids`: [0,1]\n"), "{md}");
    }
}
