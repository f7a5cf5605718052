//! The published message schemas of each recording schema version, by topic.
//!
//! A recording is checked against the schemas of the version its `gearsfd` metadata record names: version 5
//! (current) against `schemas/` of this build (`gearsfd::record::TOPICS`), version 4 against
//! `tools/analyze/schemas/v4/`, version 3 against `tools/analyze/schemas/v3/` and version 2 against `tools/analyze/schemas/v2/` (the schemas of the last
//! commit that wrote that version, verbatim), version 1 against `tools/analyze/schemas/v1/` (those of the
//! last commit that wrote version 1; only three descriptions were shortened, which changes no rule).
//! Versions 3, 4 and 5 only add (`/map` and the optional `chain` of `/case` and `/sweep`; `/modes`;
//! `/stability/lyapunov.method`, whose absence means a QR spectrum), so the current structs read versions
//! 2 to 4 in full. The Python validator (`tools/python/validate_recording.py`)
//! selects the same files.

/// (topic, schema name, schema text) of every topic of a version.
pub type SchemaSet = &'static [(&'static str, &'static str, &'static str)];

/// The version-1 schemas (no `/failure` topic).
pub const V1: [(&str, &str, &str); 8] = [
    ("/case", "gearsfd.Case", include_str!("../schemas/v1/case.json")),
    ("/state", "gearsfd.StateBlock", include_str!("../schemas/v1/state_block.json")),
    ("/poincare", "gearsfd.PoincareSet", include_str!("../schemas/v1/poincare.json")),
    ("/sfd/pressure", "gearsfd.SfdPressure", include_str!("../schemas/v1/sfd_pressure.json")),
    ("/stability/floquet", "gearsfd.FloquetResult", include_str!("../schemas/v1/floquet.json")),
    ("/stability/lyapunov", "gearsfd.LyapunovResult", include_str!("../schemas/v1/lyapunov.json")),
    ("/summary", "gearsfd.CaseSummary", include_str!("../schemas/v1/summary.json")),
    ("/sweep", "gearsfd.SweepResult", include_str!("../schemas/v1/sweep.json")),
];

/// The version-2 schemas (`/failure`, no `/map`).
pub const V2: [(&str, &str, &str); 9] = [
    ("/case", "gearsfd.Case", include_str!("../schemas/v2/case.json")),
    ("/state", "gearsfd.StateBlock", include_str!("../schemas/v2/state_block.json")),
    ("/poincare", "gearsfd.PoincareSet", include_str!("../schemas/v2/poincare.json")),
    ("/sfd/pressure", "gearsfd.SfdPressure", include_str!("../schemas/v2/sfd_pressure.json")),
    ("/stability/floquet", "gearsfd.FloquetResult", include_str!("../schemas/v2/floquet.json")),
    ("/stability/lyapunov", "gearsfd.LyapunovResult", include_str!("../schemas/v2/lyapunov.json")),
    ("/summary", "gearsfd.CaseSummary", include_str!("../schemas/v2/summary.json")),
    ("/sweep", "gearsfd.SweepResult", include_str!("../schemas/v2/sweep.json")),
    ("/failure", "gearsfd.CaseFailure", include_str!("../schemas/v2/failure.json")),
];

/// The version-3 schemas (`/map`, no `/modes`).
pub const V3: [(&str, &str, &str); 10] = [
    ("/case", "gearsfd.Case", include_str!("../schemas/v3/case.json")),
    ("/state", "gearsfd.StateBlock", include_str!("../schemas/v3/state_block.json")),
    ("/poincare", "gearsfd.PoincareSet", include_str!("../schemas/v3/poincare.json")),
    ("/sfd/pressure", "gearsfd.SfdPressure", include_str!("../schemas/v3/sfd_pressure.json")),
    ("/stability/floquet", "gearsfd.FloquetResult", include_str!("../schemas/v3/floquet.json")),
    ("/stability/lyapunov", "gearsfd.LyapunovResult", include_str!("../schemas/v3/lyapunov.json")),
    ("/summary", "gearsfd.CaseSummary", include_str!("../schemas/v3/summary.json")),
    ("/failure", "gearsfd.CaseFailure", include_str!("../schemas/v3/failure.json")),
    ("/sweep", "gearsfd.SweepResult", include_str!("../schemas/v3/sweep.json")),
    ("/map", "gearsfd.MapResult", include_str!("../schemas/v3/map.json")),
];

/// The version-4 schemas (`/modes`; every `/stability/lyapunov` a QR spectrum).
pub const V4: [(&str, &str, &str); 11] = [
    ("/case", "gearsfd.Case", include_str!("../schemas/v4/case.json")),
    ("/state", "gearsfd.StateBlock", include_str!("../schemas/v4/state_block.json")),
    ("/poincare", "gearsfd.PoincareSet", include_str!("../schemas/v4/poincare.json")),
    ("/sfd/pressure", "gearsfd.SfdPressure", include_str!("../schemas/v4/sfd_pressure.json")),
    ("/stability/floquet", "gearsfd.FloquetResult", include_str!("../schemas/v4/floquet.json")),
    ("/stability/lyapunov", "gearsfd.LyapunovResult", include_str!("../schemas/v4/lyapunov.json")),
    ("/summary", "gearsfd.CaseSummary", include_str!("../schemas/v4/summary.json")),
    ("/failure", "gearsfd.CaseFailure", include_str!("../schemas/v4/failure.json")),
    ("/sweep", "gearsfd.SweepResult", include_str!("../schemas/v4/sweep.json")),
    ("/map", "gearsfd.MapResult", include_str!("../schemas/v4/map.json")),
    ("/modes", "gearsfd.ModesResult", include_str!("../schemas/v4/modes.json")),
];

/// The schemas of recording schema version `version`, if this build knows it.
pub fn for_version(version: &str) -> Option<SchemaSet> {
    match version {
        "1" => Some(&V1),
        "2" => Some(&V2),
        "3" => Some(&V3),
        "4" => Some(&V4),
        v if v == gearsfd::record::SCHEMA_VERSION => Some(&gearsfd::record::TOPICS),
        _ => None,
    }
}

/// Whether `version` is an older schema version whose messages the current structs read only partly
/// (version 1: its `/sweep` has another shape).
pub fn is_v1(version: Option<&str>) -> bool {
    version == Some("1")
}
