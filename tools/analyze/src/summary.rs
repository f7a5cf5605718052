//! `summary`: what a recording holds, recomputed from its messages.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use gearsfd::record::RecordingMetadata;
use serde::Serialize;
use sha2::Digest;

use crate::cases::{CaseData, LATERAL, MESH, Scan, TopicStats};
use crate::sweep::{SweepCheck, sweep_checks};

/// One case in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseRow {
    /// Case id.
    pub case_id: u32,
    /// Damper variant.
    pub damper: String,
    /// Sweep direction.
    pub direction: String,
    /// Speed in rpm.
    pub speed_rpm: f64,
    /// Motion class as recorded (`periodic`, …), `failed` for a failed point, absent when unfinished.
    pub motion_class: Option<String>,
    /// The producer's reason for the class (schema 2 `motion_reason`), or the failure kind.
    pub reason: Option<String>,
    /// The failure message of a failed point.
    pub failure: Option<String>,
    /// Period multiple of periodic motion.
    pub period_n: Option<u32>,
    /// Leading Lyapunov exponent in 1/s.
    pub lambda_max_1_s: Option<f64>,
    /// Largest Floquet multiplier modulus.
    pub max_floquet_modulus: Option<f64>,
    /// PPV of x1 in µm over the analysis window (the producer's dense value).
    pub ppv_x1_um: Option<f64>,
    /// PPV of x1 in µm of the recorded samples (recomputed).
    pub ppv_recorded_x1_um: Option<f64>,
    /// Recorded state samples.
    pub samples: usize,
    /// Whether the case finished (has `/summary` or `/failure`).
    pub finished: bool,
}

impl CaseRow {
    /// The row of a case.
    pub fn of(c: &CaseData) -> Self {
        let class = if c.failure.is_some() {
            Some("failed".to_owned())
        } else {
            c.summary.as_ref().map(|s| class_name(s.motion_class).to_owned())
        };
        Self {
            case_id: c.id(),
            damper: c.damper(),
            direction: c.direction().to_owned(),
            speed_rpm: c.speed_rpm(),
            motion_class: class,
            reason: match (&c.failure, &c.summary) {
                (Some(f), _) => serde_json::to_value(f.kind).ok().and_then(|v| v.as_str().map(str::to_owned)),
                (None, Some(s)) => s.motion_reason.clone(),
                _ => None,
            },
            failure: c.failure.as_ref().map(|f| f.message.clone()),
            period_n: c.summary.as_ref().and_then(|s| s.period_n),
            lambda_max_1_s: c.lambda_max_1_s(),
            max_floquet_modulus: c.main_floquet().map(|f| f.max_modulus),
            ppv_x1_um: c.summary.as_ref().and_then(|s| s.ppv_um.get("x1_m").copied()),
            ppv_recorded_x1_um: c.ppv_recorded_um("x1_m"),
            samples: c.history.samples,
            finished: c.finished,
        }
    }
}

/// The schema word of a motion class.
pub fn class_name(c: gearsfd::vocab::MotionClass) -> &'static str {
    c.recorded_name()
}

/// A key whose value differs from the preset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConfigDifference {
    /// Dotted key, e.g. `output.periods`.
    pub key: String,
    /// Value in the preset (TOML), absent if the preset lacks the key.
    pub preset: Option<String>,
    /// Value in the recording.
    pub recording: Option<String>,
}

/// The configuration embedded in the recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConfigInfo {
    /// Preset the run started from: the metadata's `preset` (schema 2), else `default`.
    pub preset: String,
    /// Whether the preset name was recorded (schema 2) or assumed (version 1, or a `--config` file).
    pub preset_recorded: bool,
    /// SHA-256 (FIPS 180-4) of the embedded TOML text, hex.
    pub sha256: String,
    /// Keys whose resolved value differs from the preset's (`gearsfd::config::presets::toml`).
    pub differences: Vec<ConfigDifference>,
    /// Whether the embedded config parses with this build (`RunConfig::from_toml_str`).
    pub parses: Result<(), String>,
}

/// The plan of a study (metadata key `plan`, schema 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanInfo {
    /// `study` or `sweep`.
    pub kind: String,
    /// Speeds of the grid.
    pub speeds: usize,
    /// Lowest and highest speed in rpm.
    pub speed_range_rpm: [f64; 2],
    /// Damper variants.
    pub dampers: Vec<String>,
    /// Chains: `damper direction (points)`.
    pub chains: Vec<String>,
    /// Planned cases.
    pub cases: usize,
    /// Per-point options (long histories, full spectra, pressure fields, convergence checks).
    pub points: gearsfd::results::plan::PointOptions,
}

/// The `summary` output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// File.
    pub path: String,
    /// Status, `verify`'s verdict: complete, interrupted, truncated: N complete chunks recovered, invalid.
    pub status: String,
    /// Producer version.
    pub software_version: Option<String>,
    /// Schema version.
    pub schema_version: Option<String>,
    /// Command line of the run.
    pub command_line: Option<String>,
    /// MCAP header library.
    pub library: String,
    /// Configuration.
    pub config: Option<ConfigInfo>,
    /// The plan of a study (schema 2).
    pub plan: Option<PlanInfo>,
    /// Failed points (schema 2 `/failure`).
    pub failed_points: usize,
    /// Cases.
    pub cases: Vec<CaseRow>,
    /// Messages and bytes per topic.
    pub topics: BTreeMap<String, TopicStats>,
    /// Total messages.
    pub messages: u64,
    /// Size of the file in bytes.
    pub file_bytes: u64,
    /// Per damper: the sweep-level results recomputed from the stored cases with the library's rules and
    /// compared with the stored `/sweep` (studies only).
    pub sweeps: Vec<SweepCheck>,
    /// Warnings of the reader.
    pub warnings: Vec<String>,
    /// How many points' Lyapunov exponents each method gave (`qr`, `floquet`), for files that record the
    /// method (schema version 5; empty before, when every spectrum is a QR spectrum).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub lyapunov_methods: BTreeMap<String, usize>,
}

fn toml_flat(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                toml_flat(&key, v, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.to_string());
        }
    }
}

fn flat_of<T: Serialize>(t: &T) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    if let Ok(v) = toml::Value::try_from(t) {
        toml_flat("", &v, &mut out);
    }
    out
}

/// The hex SHA-256 of `text`.
pub fn sha256_hex(text: &str) -> String {
    sha2::Sha256::digest(text.as_bytes()).iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// The configuration block of the summary: digest and the keys that differ from the preset. Both sides are
/// compared resolved (a version-1 configuration is read as the library reads it: to version 2).
pub fn config_info(meta: &RecordingMetadata) -> ConfigInfo {
    let preset_name = meta.preset.as_deref();
    let name = preset_name.unwrap_or(gearsfd::config::presets::STUDY_DEFAULT);
    let parsed = gearsfd::config::RunConfig::from_toml_str(&meta.config_toml);
    let recording = match &parsed {
        Ok(c) => flat_of(&c.toml),
        Err(_) => meta.config_toml.parse::<toml::Value>().map(|v| flat_of(&v)).unwrap_or_default(),
    };
    let preset = gearsfd::config::presets::toml(name).map(|t| flat_of(&t)).unwrap_or_default();
    let mut keys: Vec<&String> = preset.keys().chain(recording.keys()).collect();
    keys.sort();
    keys.dedup();
    let differences = keys
        .into_iter()
        .filter(|k| preset.get(*k) != recording.get(*k))
        .map(|k| ConfigDifference {
            key: k.clone(),
            preset: preset.get(k).cloned(),
            recording: recording.get(k).cloned(),
        })
        .collect();
    ConfigInfo {
        preset: name.to_owned(),
        preset_recorded: preset_name.is_some(),
        sha256: sha256_hex(&meta.config_toml),
        differences,
        parses: parsed.map(|_| ()).map_err(|e| e.to_string()),
    }
}

/// The plan block of the summary.
pub fn plan_info(meta: &RecordingMetadata) -> Option<PlanInfo> {
    let plan: gearsfd::results::plan::Plan = serde_json::from_str(meta.plan_json.as_ref()?).ok()?;
    let name = |d: gearsfd::vocab::DamperKind| d.name().to_owned();
    Some(PlanInfo {
        kind: serde_json::to_value(plan.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default(),
        speeds: plan.speeds_rpm.len(),
        speed_range_rpm: [
            plan.speeds_rpm.first().copied().unwrap_or(f64::NAN),
            plan.speeds_rpm.last().copied().unwrap_or(f64::NAN),
        ],
        dampers: plan.dampers.iter().map(|d| name(*d)).collect(),
        chains: plan
            .chains
            .iter()
            .map(|c| {
                let d = serde_json::to_value(c.direction).ok().and_then(|v| v.as_str().map(str::to_owned));
                format!("{} {} ({} points)", name(c.damper), d.unwrap_or_default(), c.case_ids.len())
            })
            .collect(),
        cases: plan.cases.len(),
        points: plan.points,
    })
}

/// Build the summary of a scan (made with [`crate::cases::ScanOptions::points`] for the sweep tables).
pub fn summarize(scan: &Scan) -> Summary {
    let meta = scan.metadata.as_ref();
    Summary {
        path: scan.path.display().to_string(),
        status: scan.status.label(),
        software_version: meta.map(|m| m.software_version.clone()),
        schema_version: meta.map(|m| m.schema_version.clone()),
        command_line: meta.map(|m| m.command_line.clone()),
        library: scan.report.library.clone(),
        config: meta.map(config_info),
        plan: meta.and_then(plan_info),
        failed_points: scan.cases.iter().filter(|c| c.failure.is_some()).count(),
        cases: scan.cases.iter().map(CaseRow::of).collect(),
        topics: scan.topics.clone(),
        messages: scan.report.messages,
        file_bytes: std::fs::metadata(&scan.path).map_or(0, |m| m.len()),
        sweeps: if scan.is_study() { sweep_checks(scan) } else { Vec::new() },
        warnings: scan.warnings(),
        lyapunov_methods: lyapunov_methods(scan),
    }
}

/// Points per recorded Lyapunov method (none for files before version 5, which record no method).
fn lyapunov_methods(scan: &Scan) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for l in scan.cases.iter().filter_map(|c| c.lyapunov.as_ref()) {
        if let Some(m) = l.method {
            *out.entry(m.name().to_owned()).or_insert(0) += 1;
        }
    }
    out
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_owned(), |x| format!("{x:.digits$}"))
}

/// The summary as text.
pub fn render_text(s: &Summary) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "file            {}", s.path);
    let _ = writeln!(o, "status          {}", s.status);
    let _ = writeln!(o, "producer        gearsfd {}", s.software_version.as_deref().unwrap_or("?"));
    let _ = writeln!(o, "schema_version  {}", s.schema_version.as_deref().unwrap_or("?"));
    let _ = writeln!(o, "command line    {}", s.command_line.as_deref().unwrap_or("?"));
    if let Some(c) = &s.config {
        let _ = writeln!(
            o,
            "config          preset {}{}, sha256 {}",
            c.preset,
            if c.preset_recorded {
                ""
            } else {
                " (assumed: the recording names none — a version-1 file or a --config file)"
            },
            c.sha256
        );
        if c.differences.is_empty() {
            let _ = writeln!(o, "                identical to the preset");
        } else {
            let _ = writeln!(o, "                {} keys differ from the preset:", c.differences.len());
            for d in &c.differences {
                let _ = writeln!(
                    o,
                    "                  {} = {} (preset {})",
                    d.key,
                    d.recording.as_deref().unwrap_or("(absent)"),
                    d.preset.as_deref().unwrap_or("(absent)")
                );
            }
        }
        if let Err(e) = &c.parses {
            let _ = writeln!(o, "                does not parse with this build: {e}");
        }
    }
    if let Some(p) = &s.plan {
        let _ = writeln!(
            o,
            "plan            {}: {} speeds {}…{} rpm, {} cases in {} chains: {}",
            p.kind,
            p.speeds,
            p.speed_range_rpm[0],
            p.speed_range_rpm[1],
            p.cases,
            p.chains.len(),
            p.chains.join(", ")
        );
        let q = &p.points;
        for (what, list) in [
            ("long histories", &q.history_at_rpm),
            ("all 16 exponents", &q.full_spectrum_at_rpm),
            ("pressure fields", &q.pressure_at_rpm),
            ("convergence check", &q.check_convergence_at_rpm),
        ] {
            if !list.is_empty() {
                let extra = if what == "long histories" {
                    format!(" ({} periods)", q.history_periods)
                } else {
                    String::new()
                };
                let _ = writeln!(o, "                {what}{extra} at {list:?} rpm");
            }
        }
    }
    let _ = writeln!(o, "\ncases ({}, {} failed):", s.cases.len(), s.failed_points);
    let _ = writeln!(
        o,
        "  {:>5} {:<8} {:<9} {:>9} {:<15} {:>3} {:>11} {:>8} {:>11} {:>11} {:>7}",
        "id",
        "damper",
        "direction",
        "rpm",
        "class",
        "n",
        "λ1 (1/s)",
        "max|μ|",
        "PPV x1 µm",
        "rec. x1 µm",
        "samples"
    );
    for c in &s.cases {
        let _ = writeln!(
            o,
            "  {:>5} {:<8} {:<9} {:>9.1} {:<15} {:>3} {:>11} {:>8} {:>11} {:>11} {:>7}",
            c.case_id,
            c.damper,
            c.direction,
            c.speed_rpm,
            c.motion_class.as_deref().unwrap_or(if c.finished { "?" } else { "(unfinished)" }),
            c.period_n.map_or_else(|| "–".into(), |n| n.to_string()),
            opt(c.lambda_max_1_s, 3),
            opt(c.max_floquet_modulus, 4),
            opt(c.ppv_x1_um, 4),
            opt(c.ppv_recorded_x1_um, 4),
            c.samples
        );
    }
    if !s.lyapunov_methods.is_empty() {
        let count = |m: &str| s.lyapunov_methods.get(m).copied().unwrap_or(0);
        let _ = writeln!(
            o,
            "  Lyapunov exponents: {} QR spectra, {} from the Floquet multipliers of certified stable orbits",
            count("qr"),
            count("floquet")
        );
    }
    for c in s.cases.iter().filter(|c| c.failure.is_some()) {
        let _ = writeln!(
            o,
            "  failed: case {} ({} {} {} rpm): {} — {}",
            c.case_id,
            c.damper,
            c.direction,
            c.speed_rpm,
            c.reason.as_deref().unwrap_or("?"),
            c.failure.as_deref().unwrap_or("")
        );
    }
    let _ = writeln!(o, "\ntopics:");
    for (t, st) in &s.topics {
        let _ = writeln!(o, "  {t:<20} {:>8} messages {:>12} bytes", st.messages, st.bytes);
    }
    let _ = writeln!(o, "  {:<20} {:>8} messages, file {} bytes", "total", s.messages, s.file_bytes);
    for t in &s.sweeps {
        let _ = write!(o, "\n{}", crate::sweep::render_text(t));
    }
    for w in &s.warnings {
        let _ = writeln!(o, "\nwarning: {w}");
    }
    o
}

/// The lateral coordinates and the mesh coordinates, for tables.
pub fn coordinates() -> impl Iterator<Item = &'static str> {
    LATERAL.iter().chain(MESH.iter()).copied()
}
