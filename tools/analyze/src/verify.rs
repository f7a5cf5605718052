//! `verify`: the verdict on a recording, shared with `tools/python/validate_recording.py`.
//!
//! Messages are checked against the published schemas of the file's schema version ([`crate::schemas`]:
//! version 2 = `schemas/`, version 1 = `tools/analyze/schemas/v1/`), then decoded into the library's
//! structs and checked with their cross-field rules (`src/record/messages.rs`). A `.partial` file (the
//! live or left-over file of an unfinished recording) is read like any other; a note says what it is.
//!
//! # Verdicts (the same rules, in the same order, in both tools)
//!
//! | verdict | exit | when |
//! |---|---|---|
//! | `unreadable` | 1 | the file cannot be opened, does not start with the MCAP magic, holds no `gearsfd` metadata record before its first message (another producer's file), the record lacks a key, or names an unsupported schema version |
//! | `invalid` | 1 | the MCAP header does not name gearsfd as its library; any recovered message fails its schema or a cross-field rule, precedes its `/case`, repeats a case id, or breaks the strict log_time order within its case; a damaged record or chunk (bytes that do not parse, a CRC mismatch) in the data section; a damaged summary section or footer; bytes after the closing magic; a whole file without the producer's end record, or whose counts disagree with it or with the summary statistics; a `complete` file with no case or a case without `/summary` (or `/failure`) |
//! | `truncated: N complete chunks recovered` | 3 | the file ends early (inside a record, before the data end record, or inside the summary section or footer) and every recovered message is valid; N counts the chunks read whole |
//! | `interrupted` | 3 | whole, end record `interrupted` (Ctrl-C): cases without `/summary` are allowed |
//! | `complete` | 0 | whole, end record `complete`, every case finished |
//!
//! The file is read from the start, record by record (MCAP spec: magic, then records of opcode, u64
//! length and body). A record whose length runs past the end of the file is a cut, not damage. Chunks are
//! accepted whole (decompressed to their stated size, CRC checked) or not at all. After the data end record
//! (whose data-section CRC must match when stored), the summary section must parse, the footer's
//! `summary_start`, `summary_offset_start` and CRC must agree with it, the closing magic must follow the
//! footer and the file must end there (MCAP spec, "Footer": the file ends with the magic). So a flipped
//! byte in the leading magic makes a file `unreadable`; in the header record or elsewhere it makes it
//! `invalid` or `unreadable` (no metadata reached); an appended copy of the file and any appended bytes
//! make it `invalid` ("bytes after the closing magic"), whatever they contain.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use gearsfd::record::reader::decode;
use gearsfd::record::{
    CaseFailure, CaseInfo, CaseSummary, EndStatus, FloquetResult, LyapunovResult, PoincareSet, RawMessage,
    RecordMessage, ScanStop, SfdPressure, StateBlock, SweepResult, TailCheck,
};
use serde_json::Value;

use crate::progress::Progress;
use crate::recording::{AnalyzeError, interrupted, open, partial_note};
use crate::schemas::SchemaSet;

/// At most this many problems are listed.
pub const MAX_PROBLEMS: usize = 20;

/// The verdict on a file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum Verdict {
    /// Whole and finished.
    Complete,
    /// Whole, finished after an interruption.
    Interrupted,
    /// Cut; the complete chunks were recovered and are valid.
    Truncated {
        /// Chunks read whole.
        complete_chunks: usize,
    },
    /// Breaks the contract.
    Invalid,
    /// Cannot be read as a gearsfd recording.
    Unreadable,
}

impl Verdict {
    /// The verdict as printed (and as the Python validator prints it).
    pub fn label(&self) -> String {
        match self {
            Self::Complete => "complete".into(),
            Self::Interrupted => "interrupted".into(),
            Self::Truncated { complete_chunks } => {
                format!("truncated: {complete_chunks} complete chunks recovered")
            }
            Self::Invalid => "invalid".into(),
            Self::Unreadable => "unreadable".into(),
        }
    }

    /// Exit code: 0 complete, 3 recovered (interrupted, truncated), 1 invalid or unreadable.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Complete => 0,
            Self::Interrupted | Self::Truncated { .. } => 3,
            Self::Invalid | Self::Unreadable => 1,
        }
    }
}

/// What `verify` found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VerifyReport {
    /// File checked.
    pub path: String,
    /// The verdict.
    #[serde(flatten)]
    pub verdict: Verdict,
    /// Messages per topic.
    pub messages_per_topic: BTreeMap<String, u64>,
    /// Messages read.
    pub messages: u64,
    /// Problems, the first [`MAX_PROBLEMS`].
    pub problems: Vec<String>,
    /// Problems in all.
    pub problem_count: usize,
    /// Remarks that do not change the verdict (an unfinished `.partial` recording, …).
    pub notes: Vec<String>,
}

struct Validators {
    set: SchemaSet,
    by_schema: BTreeMap<&'static str, jsonschema::Validator>,
    /// Version 1: its `/sweep` is not the current struct's shape (schema check only).
    v1: bool,
}

impl Validators {
    fn new(version: &str) -> Result<Self, String> {
        let set = crate::schemas::for_version(version)
            .ok_or_else(|| format!("no schemas for recording schema version {version:?}"))?;
        let mut by_schema = BTreeMap::new();
        for (_, name, text) in set {
            let schema: Value = serde_json::from_str(text).map_err(|e| format!("schema {name}: {e}"))?;
            let v = jsonschema::validator_for(&schema).map_err(|e| format!("schema {name}: {e}"))?;
            by_schema.insert(*name, v);
        }
        Ok(Self { set, by_schema, v1: version == "1" })
    }
}

fn typed_problem<M: RecordMessage>(raw: &RawMessage) -> Option<String> {
    match decode::<M>(raw) {
        Ok(m) => m.invariant_violation(),
        Err(e) => Some(e.to_string()),
    }
}

/// Check one message against its schema and the cross-field rules; `None` if valid.
fn message_problem(v: &Validators, raw: &RawMessage) -> Option<String> {
    let Some((_, schema_name, _)) = v.set.iter().find(|(t, _, _)| *t == raw.topic) else {
        return Some(format!("unknown topic {}", raw.topic));
    };
    if raw.schema_name != *schema_name {
        return Some(format!("schema {:?}, expected {schema_name:?}", raw.schema_name));
    }
    let value: Value = match serde_json::from_slice(&raw.data) {
        Ok(v) => v,
        Err(e) => return Some(format!("not valid JSON: {e}")),
    };
    if let Some(validator) = v.by_schema.get(schema_name)
        && let Some(err) = validator.iter_errors(&value).next()
    {
        let at = err.instance_path().to_string();
        return Some(format!(
            "{schema_name} at {}: {err}",
            if at.is_empty() { "(message)".into() } else { at }
        ));
    }
    match raw.topic.as_str() {
        CaseInfo::TOPIC => typed_problem::<CaseInfo>(raw),
        StateBlock::TOPIC => typed_problem::<StateBlock>(raw),
        PoincareSet::TOPIC => typed_problem::<PoincareSet>(raw),
        SfdPressure::TOPIC => typed_problem::<SfdPressure>(raw),
        FloquetResult::TOPIC => typed_problem::<FloquetResult>(raw),
        LyapunovResult::TOPIC => typed_problem::<LyapunovResult>(raw),
        CaseSummary::TOPIC => typed_problem::<CaseSummary>(raw),
        CaseFailure::TOPIC => typed_problem::<CaseFailure>(raw),
        SweepResult::TOPIC if !v.v1 => typed_problem::<SweepResult>(raw),
        _ => None,
    }
}

/// Verify the recording at `path`.
pub fn verify(path: &Path, quiet: bool) -> Result<VerifyReport, AnalyzeError> {
    let mut report = VerifyReport {
        path: path.display().to_string(),
        verdict: Verdict::Unreadable,
        messages_per_topic: BTreeMap::new(),
        messages: 0,
        problems: Vec::new(),
        problem_count: 0,
        notes: partial_note(path).into_iter().collect(),
    };
    let mut problems: Vec<String> = Vec::new();
    let mut stream = match open(path) {
        Ok(s) => s,
        Err(AnalyzeError::Input { problem, .. }) => {
            report.problems.push(problem);
            report.problem_count = 1;
            return Ok(report);
        }
        Err(e) => return Err(e),
    };
    // the schemas of the file's version (a file cut before its metadata: the current version)
    let version = stream
        .metadata()
        .map_or_else(|| gearsfd::record::SCHEMA_VERSION.to_owned(), |m| m.schema_version.clone());
    let validators = Validators::new(&version).map_err(|e| AnalyzeError::data(path, e))?;
    let mut progress = Progress::new(&format!("verifying {}", path.display()), stream.file_len(), quiet);
    let mut cases: BTreeSet<u32> = BTreeSet::new();
    let mut finished: BTreeSet<u32> = BTreeSet::new();
    let mut last_log_time: BTreeMap<u32, u64> = BTreeMap::new();
    let mut invalid_messages = 0usize;
    while let Some(raw) = stream.next_message().map_err(|e| crate::recording::input_error(path, e))? {
        report.messages += 1;
        if report.messages.is_multiple_of(64) {
            if interrupted() {
                return Err(AnalyzeError::Interrupted);
            }
            progress.set(stream.bytes_read());
        }
        *report.messages_per_topic.entry(raw.topic.clone()).or_insert(0) += 1;
        let at = format!("{} message #{} (log_time {})", raw.topic, raw.sequence, raw.log_time_ns);
        let mut bad = Vec::new();
        if let Some(p) = message_problem(&validators, &raw) {
            bad.push(p);
        }
        if let Some(id) = raw.case_id {
            if raw.topic == CaseInfo::TOPIC {
                if !cases.insert(id) {
                    bad.push(format!("case {id} announced twice"));
                }
            } else if raw.topic != SweepResult::TOPIC && !cases.contains(&id) {
                bad.push(format!("case {id} has no /case message before it"));
            }
            if let Some(&prev) = last_log_time.get(&id)
                && raw.log_time_ns <= prev
            {
                bad.push(format!("log_time not increasing within case {id} (previous {prev})"));
            }
            last_log_time.insert(id, raw.log_time_ns);
            if raw.topic == CaseSummary::TOPIC || raw.topic == CaseFailure::TOPIC {
                finished.insert(id);
            }
        }
        if !bad.is_empty() {
            invalid_messages += 1;
            problems.extend(bad.into_iter().map(|b| format!("{at}: {b}")));
        }
    }
    progress.finish();
    let end = stream.finish(true).map_err(|e| crate::recording::input_error(path, e))?;
    if end.metadata.is_none() {
        problems.insert(
            0,
            "no `gearsfd` metadata record could be read (the file is cut or damaged before it)".into(),
        );
        report.verdict = Verdict::Unreadable;
        return Ok(finish_report(report, problems));
    }
    if !end.library.starts_with("gearsfd") {
        problems.push(format!("the MCAP header names the library {:?}, not gearsfd", end.library));
        invalid_messages += 1;
    }
    let n = report.messages;
    // Structure of the file, then the producer's own records.
    let mut structural: Option<Verdict> = None;
    match &end.stop {
        ScanStop::Truncated { what, .. } => {
            problems.push(format!("the file is cut: {what}"));
            structural = Some(Verdict::Truncated { complete_chunks: end.complete_chunks });
        }
        ScanStop::Damaged { offset, what } => {
            problems.push(format!("damaged record at offset {offset}: {what}"));
            structural = Some(Verdict::Invalid);
        }
        ScanStop::DataEnd { stored_crc, computed_crc, .. } => {
            if *stored_crc != 0 && stored_crc != computed_crc {
                problems.push(format!(
                    "data section CRC {computed_crc:08x} does not match the data end record's {stored_crc:08x}"
                ));
                structural = Some(Verdict::Invalid);
            }
            match &end.tail {
                TailCheck::Intact { statistics_message_count } => {
                    if let Some(c) = statistics_message_count
                        && *c != n
                    {
                        problems.push(format!("read {n} messages but the summary statistics count {c}"));
                        structural = Some(Verdict::Invalid);
                    }
                }
                TailCheck::Truncated { what, .. } => {
                    problems.push(format!("the file is cut after the data: {what}"));
                    structural.get_or_insert(Verdict::Truncated { complete_chunks: end.complete_chunks });
                }
                TailCheck::Damaged { offset, what } => {
                    problems.push(format!("summary section or footer damaged at offset {offset}: {what}"));
                    structural = Some(Verdict::Invalid);
                }
                TailCheck::TrailingBytes { offset, bytes } => {
                    problems.push(format!(
                        "{bytes} bytes after the closing magic at offset {offset} (an appended copy or appended data): an MCAP file ends with its closing magic"
                    ));
                    structural = Some(Verdict::Invalid);
                }
                TailCheck::NotChecked => {}
            }
        }
    }
    let whole = structural.is_none();
    if whole {
        match end.end_status {
            None => problems.push(
                "no `gearsfd.end` record: the producer did not finish the file (its writer failed)".into(),
            ),
            Some(status) => {
                if let Some(c) = end.end_message_count
                    && c != n
                {
                    problems.push(format!("read {n} messages but the end record counts {c}"));
                }
                if status == EndStatus::Complete {
                    if cases.is_empty() {
                        problems.push("a complete recording without any /case message".into());
                    }
                    for id in cases.difference(&finished) {
                        problems.push(format!("case {id} has no /summary in a complete recording"));
                    }
                }
            }
        }
    }
    let contract_broken = invalid_messages > 0 || (whole && !problems.is_empty());
    report.verdict = if contract_broken {
        Verdict::Invalid
    } else {
        match structural {
            Some(v) => v,
            None => match end.end_status {
                Some(EndStatus::Complete) => Verdict::Complete,
                Some(EndStatus::Interrupted) => Verdict::Interrupted,
                None => Verdict::Invalid,
            },
        }
    };
    Ok(finish_report(report, problems))
}

fn finish_report(mut report: VerifyReport, problems: Vec<String>) -> VerifyReport {
    report.problem_count = problems.len();
    report.problems = problems.into_iter().take(MAX_PROBLEMS).collect();
    report
}
