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

use std::collections::BTreeMap;
use std::path::Path;

use crate::progress::Progress;
use crate::recording::{AnalyzeError, interrupted, partial_note};
use crate::validated::Validated;
pub use crate::validated::Verdict;

/// At most this many problems are listed.
pub const MAX_PROBLEMS: usize = 20;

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

/// Verify the recording at `path` ([`Validated`], the reader of every tool).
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
    let mut reader = match Validated::open(path) {
        Ok(r) => r,
        Err(AnalyzeError::Input { problem, .. }) => {
            report.problems.push(problem);
            report.problem_count = 1;
            return Ok(report);
        }
        Err(e) => return Err(e),
    };
    let mut progress = Progress::new(&format!("verifying {}", path.display()), reader.file_len(), quiet);
    let mut n = 0u64;
    while reader.next_message()?.is_some() {
        n += 1;
        if n.is_multiple_of(64) {
            if interrupted() {
                return Err(AnalyzeError::Interrupted);
            }
            progress.set(reader.bytes_read());
        }
    }
    progress.finish();
    let checked = reader.finish()?;
    report.verdict = checked.verdict;
    report.messages = checked.messages;
    report.messages_per_topic = checked.messages_per_topic;
    report.problem_count = checked.problems.len();
    report.problems = checked.problems.into_iter().take(MAX_PROBLEMS).collect();
    Ok(report)
}
