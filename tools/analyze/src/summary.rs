//! `summary`: what a recording holds, recomputed from its messages.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use gearsfd::record::RecordingMetadata;
use serde::Serialize;
use sha2::Digest;

use crate::cases::{CaseData, LATERAL, MESH, Scan, TopicStats};
use crate::sweep::{SweepTable, sweep_tables};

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
pub fn class_name(c: gearsfd::record::MotionClass) -> &'static str {
    use gearsfd::record::MotionClass as M;
    match c {
        M::Periodic => "periodic",
        M::QuasiPeriodic => "quasi_periodic",
        M::Chaotic => "chaotic",
        M::Unclassified => "unclassified",
    }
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
    /// Whether the preset name was recorded or assumed.
    pub preset_recorded: bool,
    /// SHA-256 of the embedded TOML text, hex.
    pub sha256: String,
    /// Keys that differ from the preset.
    pub differences: Vec<ConfigDifference>,
    /// Whether the embedded config parses with this build (`RunConfig::from_toml_str`).
    pub parses: Result<(), String>,
}

/// The `summary` output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// File.
    pub path: String,
    /// Status: complete, interrupted, truncated: N complete chunks recovered, unfinished.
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
    /// Cases.
    pub cases: Vec<CaseRow>,
    /// Messages and bytes per topic.
    pub topics: BTreeMap<String, TopicStats>,
    /// Total messages.
    pub messages: u64,
    /// Size of the file in bytes.
    pub file_bytes: u64,
    /// Per damper: the sweep table recomputed from the stored cases (studies only).
    pub sweeps: Vec<SweepTable>,
    /// Warnings of the reader.
    pub warnings: Vec<String>,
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

/// The configuration block of the summary: digest and differences from the preset.
pub fn config_info(meta: &RecordingMetadata, preset_name: Option<&str>) -> ConfigInfo {
    let sha256 = sha2::Sha256::digest(meta.config_toml.as_bytes()).iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    });
    let preset_toml = gearsfd::config::RunConfig::default().to_toml();
    let mut a = BTreeMap::new();
    let mut b = BTreeMap::new();
    if let Ok(v) = preset_toml.parse::<toml::Value>() {
        toml_flat("", &v, &mut a);
    }
    let parsed = meta.config_toml.parse::<toml::Value>();
    if let Ok(v) = &parsed {
        toml_flat("", v, &mut b);
    }
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    let differences = keys
        .into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| ConfigDifference { key: k.clone(), preset: a.get(k).cloned(), recording: b.get(k).cloned() })
        .collect();
    let parses =
        gearsfd::config::RunConfig::from_toml_str(&meta.config_toml).map(|_| ()).map_err(|e| e.to_string());
    ConfigInfo {
        preset: preset_name.unwrap_or("default").to_owned(),
        preset_recorded: preset_name.is_some(),
        sha256,
        differences,
        parses,
    }
}

/// Build the summary of a scan (the scan needs no kept rows).
pub fn summarize(scan: &Scan) -> Summary {
    let meta = scan.metadata.as_ref();
    Summary {
        path: scan.path.display().to_string(),
        status: scan.status.label(),
        software_version: meta.map(|m| m.software_version.clone()),
        schema_version: meta.map(|m| m.schema_version.clone()),
        command_line: meta.map(|m| m.command_line.clone()),
        library: scan.report.library.clone(),
        config: meta.map(|m| config_info(m, None)),
        cases: scan.cases.iter().map(CaseRow::of).collect(),
        topics: scan.topics.clone(),
        messages: scan.report.messages,
        file_bytes: std::fs::metadata(&scan.path).map_or(0, |m| m.len()),
        sweeps: if scan.is_study() { sweep_tables(scan) } else { Vec::new() },
        warnings: scan.warnings(),
    }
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
            if c.preset_recorded { "" } else { " (assumed: the recording names none)" },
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
    let _ = writeln!(o, "\ncases ({}):", s.cases.len());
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
