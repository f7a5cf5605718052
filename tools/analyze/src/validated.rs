//! The one reader of every tool: a streaming, validated read of a recording with the verdict of `verify`.
//!
//! [`Validated`] reads the file record by record ([`RecordingStream`], bounded memory) and checks every
//! message as it passes: against the published schema of the file's schema version ([`crate::schemas`]),
//! then decoded into the library's struct and checked with its cross-field rules
//! (`src/record/messages.rs`), then in context (its `/case` first, one `/case` per case id, strictly
//! increasing log_time within a case). A message that fails is held back with its problem; the caller
//! only ever sees messages that pass. Damage in the data section is skipped: the stream goes on from the
//! next intact chunk (the summary's chunk index when it parses, else a scan for the next chunk with a
//! matching CRC) and each skipped offset is a problem. [`Validated::finish`] reads the tail (summary
//! section, footer, closing magic) and gives the verdict table of [`crate::verify`], so `verify`,
//! `summary`, `plot`, `report`, `export`, `spectrum`, `classify`, `lyapunov-data` and `gearsfd-replay` say
//! the same of one file: a reader that met damage prints what it read and ends `invalid` (exit 1).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use gearsfd::record::reader::decode;
use gearsfd::record::{
    CaseFailure, CaseInfo, CaseSummary, EndStatus, FloquetResult, LyapunovResult, MapResult, ModesResult,
    PoincareSet, RawMessage, RecordMessage, RecordingMetadata, RecordingStream, ScanStop, SfdPressure,
    StateBlock, StreamReport, SweepResult, TailCheck,
};
use serde_json::Value;

use crate::recording::{AnalyzeError, input_error};
use crate::schemas::SchemaSet;

/// The verdict on a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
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

    /// Check one message against its schema and the cross-field rules; `None` if valid.
    fn problem(&self, raw: &RawMessage) -> Option<String> {
        let Some((_, schema_name, _)) = self.set.iter().find(|(t, _, _)| *t == raw.topic) else {
            return Some(format!("unknown topic {} (not a gearsfd topic of this schema version)", raw.topic));
        };
        if raw.schema_name != *schema_name {
            return Some(format!("schema {:?}, expected {schema_name:?}", raw.schema_name));
        }
        let value: Value = match serde_json::from_slice(&raw.data) {
            Ok(v) => v,
            Err(e) => return Some(format!("not valid JSON: {e}")),
        };
        if let Some(validator) = self.by_schema.get(schema_name)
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
            SweepResult::TOPIC if !self.v1 => typed_problem::<SweepResult>(raw),
            MapResult::TOPIC => typed_problem::<MapResult>(raw),
            ModesResult::TOPIC => typed_problem::<ModesResult>(raw),
            _ => None,
        }
    }
}

fn typed_problem<M: RecordMessage>(raw: &RawMessage) -> Option<String> {
    match decode::<M>(raw) {
        Ok(m) => m.invariant_violation(),
        Err(e) => Some(e.to_string()),
    }
}

/// What a whole read found (see [`Validated::finish`]).
#[derive(Debug, Clone)]
pub struct Checked {
    /// The verdict.
    pub verdict: Verdict,
    /// Every problem, in the order found (the messages held back, the skipped damage, the file's structure).
    pub problems: Vec<String>,
    /// Messages read (valid or not).
    pub messages: u64,
    /// Messages read per topic (valid or not).
    pub messages_per_topic: BTreeMap<String, u64>,
    /// Messages held back because they failed a check.
    pub rejected: u64,
    /// What the stream saw.
    pub stream: StreamReport,
}

/// A recording being read and checked (see the module docs).
pub struct Validated {
    path: PathBuf,
    stream: RecordingStream,
    validators: Validators,
    cases: BTreeSet<u32>,
    finished: BTreeSet<u32>,
    last_log_time: BTreeMap<u32, u64>,
    problems: Vec<String>,
    rejected: u64,
    /// A `/summary` or `/failure` was held back: "case N has no /summary" is then its symptom.
    rejected_finishing: bool,
    messages: u64,
    messages_per_topic: BTreeMap<String, u64>,
}

impl std::fmt::Debug for Validated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Validated")
            .field("path", &self.path)
            .field("messages", &self.messages)
            .field("rejected", &self.rejected)
            .finish_non_exhaustive()
    }
}

impl Validated {
    /// Open `path`: an error ([`AnalyzeError::Input`], verdict `unreadable`) when it is not a readable
    /// gearsfd recording. The metadata record's configuration must be TOML and its plan JSON.
    pub fn open(path: &Path) -> Result<Self, AnalyzeError> {
        let stream = RecordingStream::open(path).map_err(|e| input_error(path, e))?;
        Self::from_stream(stream)
    }

    /// Check the recording `stream` reads (opened by a tool that words its own open errors).
    pub fn from_stream(stream: RecordingStream) -> Result<Self, AnalyzeError> {
        let path = stream.path().to_path_buf();
        let path = path.as_path();
        // the schemas of the file's version (a file cut before its metadata: the current version)
        let version = stream
            .metadata()
            .map_or_else(|| gearsfd::record::SCHEMA_VERSION.to_owned(), |m| m.schema_version.clone());
        let validators = Validators::new(&version).map_err(|e| AnalyzeError::data(path, e))?;
        let mut problems = Vec::new();
        if let Some(m) = stream.metadata() {
            problems.extend(metadata_problems(m));
        }
        Ok(Self {
            path: path.to_path_buf(),
            stream,
            validators,
            cases: BTreeSet::new(),
            finished: BTreeSet::new(),
            last_log_time: BTreeMap::new(),
            rejected: problems.len() as u64,
            problems,
            rejected_finishing: false,
            messages: 0,
            messages_per_topic: BTreeMap::new(),
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The `gearsfd` metadata record; `None` only for a file cut before it.
    pub fn metadata(&self) -> Option<&RecordingMetadata> {
        self.stream.metadata()
    }

    /// Size of the file in bytes.
    pub fn file_len(&self) -> u64 {
        self.stream.file_len()
    }

    /// Bytes read so far (for progress reports).
    pub fn bytes_read(&self) -> u64 {
        self.stream.bytes_read()
    }

    /// Problems found so far.
    pub fn problems(&self) -> &[String] {
        &self.problems
    }

    /// The next message that passes every check, in file order; the others are held back with their
    /// problem. Errors are I/O errors only.
    pub fn next_message(&mut self) -> Result<Option<RawMessage>, AnalyzeError> {
        while let Some(raw) = self.stream.next_message().map_err(|e| input_error(&self.path, e))? {
            self.messages += 1;
            *self.messages_per_topic.entry(raw.topic.clone()).or_insert(0) += 1;
            let bad = self.check(&raw);
            if bad.is_empty() {
                return Ok(Some(raw));
            }
            self.rejected += 1;
            if raw.topic == CaseSummary::TOPIC || raw.topic == CaseFailure::TOPIC {
                self.rejected_finishing = true;
            }
            let at = format!("{} message #{} (log_time {})", raw.topic, raw.sequence, raw.log_time_ns);
            self.problems.extend(bad.into_iter().map(|b| format!("{at}: {b}")));
        }
        Ok(None)
    }

    fn check(&mut self, raw: &RawMessage) -> Vec<String> {
        let mut bad = Vec::new();
        if let Some(p) = self.validators.problem(raw) {
            bad.push(p);
        }
        if let Some(id) = raw.case_id {
            if raw.topic == CaseInfo::TOPIC {
                if self.cases.contains(&id) {
                    bad.push(format!("case {id} announced twice (a second /case for one case id)"));
                }
            } else if raw.topic != SweepResult::TOPIC && !self.cases.contains(&id) {
                bad.push(format!("names case {id}, which no /case message before it announces"));
            }
            if let Some(&prev) = self.last_log_time.get(&id)
                && raw.log_time_ns <= prev
            {
                bad.push(format!("log_time not increasing within case {id} (previous {prev})"));
            }
        }
        if bad.is_empty()
            && let Some(id) = raw.case_id
        {
            // only a message that passes enters the context of the ones after it
            if raw.topic == CaseInfo::TOPIC {
                self.cases.insert(id);
            }
            self.last_log_time.insert(id, raw.log_time_ns);
            if raw.topic == CaseSummary::TOPIC || raw.topic == CaseFailure::TOPIC {
                self.finished.insert(id);
            }
        }
        bad
    }

    /// Read the rest (messages are checked and dropped), check the tail, and give the verdict.
    pub fn finish(mut self) -> Result<Checked, AnalyzeError> {
        while self.next_message()?.is_some() {}
        let Self {
            path,
            stream,
            cases,
            finished,
            mut problems,
            rejected,
            rejected_finishing,
            messages,
            messages_per_topic,
            ..
        } = self;
        let end = stream.finish(true).map_err(|e| input_error(&path, e))?;
        let checked = |verdict, problems, stream| Checked {
            verdict,
            problems,
            messages,
            messages_per_topic: messages_per_topic.clone(),
            rejected,
            stream,
        };
        let mut invalid = rejected > 0;
        let n = messages;
        if end.metadata.is_none() {
            problems.insert(
                0,
                "no `gearsfd` metadata record could be read (the file is cut or damaged before it)".into(),
            );
            return Ok(checked(Verdict::Unreadable, problems, end));
        }
        if !end.library.starts_with("gearsfd") {
            problems.push(format!("the MCAP header names the library {:?}, not gearsfd", end.library));
            invalid = true;
        }
        // Structure of the file, then the producer's own records.
        let mut structural: Option<Verdict> = None;
        for s in end.skipped.iter().filter(|s| s.resumed_at.is_some()) {
            problems.push(s.describe());
            structural = Some(Verdict::Invalid);
        }
        match &end.stop {
            ScanStop::Truncated { what, .. } => {
                problems.push(format!("the file is cut: {what}"));
                structural.get_or_insert(Verdict::Truncated { complete_chunks: end.complete_chunks });
            }
            ScanStop::Damaged { offset, what } => {
                problems.push(format!("damaged record at offset {offset}: {what}"));
                structural = Some(Verdict::Invalid);
            }
            ScanStop::DataEnd { stored_crc, computed_crc, .. } => {
                // after skipped damage the data section's CRC cannot be computed
                if end.skipped.is_empty() && *stored_crc != 0 && stored_crc != computed_crc {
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
                        problems
                            .push(format!("summary section or footer damaged at offset {offset}: {what}"));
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
                    "no `gearsfd.end` record: the producer did not finish the file (its writer failed)"
                        .into(),
                ),
                Some(status) => {
                    if let Some(c) = end.end_message_count
                        && c != n
                    {
                        problems.push(format!("read {n} messages but the end record counts {c}"));
                    }
                    if status == EndStatus::Complete {
                        if cases.is_empty() && !invalid {
                            problems.push("a complete recording without any /case message".into());
                        }
                        let open: Vec<u32> = cases.difference(&finished).copied().collect();
                        if rejected_finishing {
                            // the cause is named above; one line for its consequence
                            if !open.is_empty() {
                                problems.push(format!(
                                    "{} cases ({}) have no valid /summary or /failure (see the rejected messages above)",
                                    open.len(),
                                    open.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
                                ));
                            }
                        } else {
                            for id in open {
                                problems.push(format!("case {id} has no /summary in a complete recording"));
                            }
                        }
                    }
                }
            }
        }
        let contract_broken = invalid || (whole && !problems.is_empty());
        let verdict = if contract_broken {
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
        Ok(checked(verdict, problems, end))
    }
}

/// The metadata record's own contract: its configuration is TOML, its plan (and shard) JSON.
fn metadata_problems(m: &RecordingMetadata) -> Vec<String> {
    let mut out = Vec::new();
    if let Err(e) = m.config_toml.parse::<toml::Table>() {
        let first = e.to_string().lines().next().unwrap_or_default().to_owned();
        out.push(format!("the `gearsfd` metadata record's config_toml is not TOML: {first}"));
    }
    for (key, text) in [("plan", &m.plan_json), ("shard", &m.shard_json)] {
        if let Some(t) = text
            && let Err(e) = serde_json::from_str::<Value>(t)
        {
            out.push(format!("the `gearsfd` metadata record's {key} is not JSON: {e}"));
        }
    }
    out
}
