//! Recording layer: MCAP files with JSON messages described by the JSON Schemas in `schemas/`.
//!
//! `record` knows message types, not physics: it depends on no other module of the crate.
//!
//! * [`Writer`] streams messages into an MCAP file with zstd-compressed chunks, the schemas
//!   embedded at compile time, a `gearsfd` metadata record (software and schema version, command
//!   line, full resolved config as TOML) and a documented log_time convention (below).
//! * [`Reader`] opens a recording, checks that gearsfd wrote it with a supported schema version,
//!   and gives typed access per case. A truncated file yields every message of its complete
//!   chunks plus a warning.
//! * [`RecordingStream`] reads the same files from disk record by record in bounded memory, for files of
//!   any size, and can check the summary section and footer as well.
//!
//! # log_time convention (schema version 2)
//!
//! Each case gets a window of 10¹² ns (1000 s) on the MCAP timeline: its slot is its case id, which is
//! its index in the plan, fixed before anything runs (slot k = case k):
//!
//! `log_time_ns = slot × 10¹² + round(t_s × 10⁹)` (t_s clamped to [0, 1000 s)),
//!
//! where t_s is the message's own simulated time: 0 for `/case`, `t0_s` for `/state`, `t_s` for
//! `/sfd/pressure`, the last point's time for `/poincare`. Messages that describe a whole case
//! (`/stability/*`, `/summary`, `/failure`) carry no time of their own and take the next nanosecond
//! after the case's previous message. Sweep-level messages (`/sweep`, then `/map`, then `/modes`) take the slot after all planned
//! cases. Within a case (and within the sweep level) log_time is strictly increasing:
//! `log_time = max(candidate, previous of the same case + 1)`; across the file it is not, because
//! points are written in completion order (MCAP readers order by log_time through the chunk indexes).
//! publish_time = log_time; sequence = 1-based message count in the file. Physical time always
//! comes from the message fields, never from log_time.

mod json;
pub mod messages;
pub mod reader;
pub mod stream;
pub mod writer;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

pub mod equal;
pub mod target;
pub mod thread;

pub use messages::{
    Bifurcation, BifurcationEvent, BifurcationKind, BistableRange, BistableReason, CaseChain, CaseFailure,
    CaseInfo, CaseStart, CaseSummary, CavitationModel, ClassRange, DamperId, EventSource, FailureKind,
    FilmStats, FloquetMethod, FloquetResult, FloquetRole, ImpactRegime, Jump, LyapunovHistory,
    LyapunovResult, MapCell, MapLayer, MapResult, MapScale, MeshForceStats, ModeInfo, ModesResult,
    MultiplierRole, PoincareSet, RecordMessage, STATE_DIM, STATE_NAMES, SfdPressure, SpeedRange,
    StabilityChange, StateBlock, StateNames, StateRow, SupportForceStats, SweepMax, SweepResult,
    TransientEndedBy, TransientInfo,
};
pub use reader::{RawMessage, Reader, StateHistory};
pub use stream::{RecordingStream, Resync, ScanStop, Skipped, StreamReport, TailCheck};
pub use thread::{AnyMessage, WriterThread};
pub use writer::{
    WriteSummary, Writer, WriterOptions, free_default_path, missing_recording, partial_path, recording_path,
    resume_partial_path,
};

/// Version of the message schemas in `schemas/`, stored in the `gearsfd` metadata record.
/// Bump it on any incompatible schema change.
/// Version 3 adds `/map`, `/case.chain` and `/sweep.chain` (maps); version 4 adds `/modes`; version 5
/// adds `/stability/lyapunov.method` (QR spectrum or Floquet-derived exponents of a certified orbit, whose
/// QR fields are absent).
pub const SCHEMA_VERSION: &str = "5";

/// Schema versions this reader understands (older files are read with the newer fields absent).
pub const SUPPORTED_SCHEMA_VERSIONS: &[&str] = &["1", "2", "3", "4", SCHEMA_VERSION];

/// Name of the MCAP metadata record describing the run.
pub const METADATA_NAME: &str = "gearsfd";

/// Name of the MCAP metadata record written by [`Writer::finish`] (key `status`: `complete` or
/// `interrupted`). Its absence means the producer did not finish the file.
pub const END_METADATA_NAME: &str = "gearsfd.end";

/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";

/// Schema encoding of every schema.
pub const SCHEMA_ENCODING: &str = "jsonschema";

/// All topics with their schema names and schema text, in documentation order.
pub const TOPICS: [(&str, &str, &str); 11] = [
    (CaseInfo::TOPIC, CaseInfo::SCHEMA_NAME, CaseInfo::SCHEMA_JSON),
    (StateBlock::TOPIC, StateBlock::SCHEMA_NAME, StateBlock::SCHEMA_JSON),
    (PoincareSet::TOPIC, PoincareSet::SCHEMA_NAME, PoincareSet::SCHEMA_JSON),
    (SfdPressure::TOPIC, SfdPressure::SCHEMA_NAME, SfdPressure::SCHEMA_JSON),
    (FloquetResult::TOPIC, FloquetResult::SCHEMA_NAME, FloquetResult::SCHEMA_JSON),
    (LyapunovResult::TOPIC, LyapunovResult::SCHEMA_NAME, LyapunovResult::SCHEMA_JSON),
    (CaseSummary::TOPIC, CaseSummary::SCHEMA_NAME, CaseSummary::SCHEMA_JSON),
    (CaseFailure::TOPIC, CaseFailure::SCHEMA_NAME, CaseFailure::SCHEMA_JSON),
    (SweepResult::TOPIC, SweepResult::SCHEMA_NAME, SweepResult::SCHEMA_JSON),
    (MapResult::TOPIC, MapResult::SCHEMA_NAME, MapResult::SCHEMA_JSON),
    (ModesResult::TOPIC, ModesResult::SCHEMA_NAME, ModesResult::SCHEMA_JSON),
];

/// What the producer tells the writer about the run; stored in the `gearsfd` metadata record.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunInfo {
    /// The command line of the run, as one string.
    pub command_line: String,
    /// The full resolved run configuration as TOML text.
    pub config_toml: String,
    /// The embedded preset the configuration came from (`None` for a configuration file).
    pub preset: Option<String>,
    /// The plan (cases, chains and settings fixed before anything runs), as JSON.
    pub plan_json: Option<String>,
    /// Number of planned cases: case k has log_time slot k; sweep-level messages take slot `case_slots`.
    pub case_slots: u64,
    /// v3: SHA-256 (hex) of the resolved configuration, the plan and the software version (maps): shards
    /// of one map share it.
    pub plan_digest: Option<String>,
    /// v3: the shard this file holds, as JSON (a shard of a map; absent in complete and merged files).
    pub shard_json: Option<String>,
}

/// The `gearsfd` metadata record of a recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingMetadata {
    /// Version of the producer (`CARGO_PKG_VERSION`).
    pub software_version: String,
    /// Schema version of the messages.
    pub schema_version: String,
    /// Command line of the run.
    pub command_line: String,
    /// Full resolved run configuration as TOML text.
    pub config_toml: String,
    /// v2: the preset name, if the configuration came from one.
    pub preset: Option<String>,
    /// v2: the plan as JSON.
    pub plan_json: Option<String>,
    /// v3: the plan digest (maps).
    pub plan_digest: Option<String>,
    /// v3: the shard this file holds, as JSON (shards of a map only).
    pub shard_json: Option<String>,
}

/// How the producer ended the file (the `gearsfd.end` metadata record).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndStatus {
    /// The run completed.
    Complete,
    /// The run was interrupted (e.g. Ctrl-C) and the file was finished cleanly.
    Interrupted,
}

/// Errors of the recording layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// Error from the MCAP library while writing.
    #[error("{path}: MCAP write failed: {}", with_causes(source))]
    Mcap {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: mcap::McapError,
    },
    /// The file does not start with the MCAP magic bytes.
    #[error("{path}: not an MCAP file (missing MCAP magic bytes at the start)")]
    NotMcap {
        /// File concerned.
        path: PathBuf,
    },
    /// An MCAP file without the `gearsfd` metadata record.
    #[error("{path}: not a gearsfd recording (no `gearsfd` metadata record; header library {library:?})")]
    ForeignProducer {
        /// File concerned.
        path: PathBuf,
        /// The MCAP header's library field.
        library: String,
    },
    /// A gearsfd recording with a schema version this reader does not know.
    #[error("unsupported recording schema_version {found:?} (this gearsfd reads {supported:?})")]
    SchemaVersion {
        /// Version in the file.
        found: String,
        /// Versions this build reads.
        supported: Vec<String>,
    },
    /// The `gearsfd` metadata record lacks a key.
    #[error("{path}: `gearsfd` metadata record has no key {key:?}")]
    MetadataKey {
        /// File concerned.
        path: PathBuf,
        /// Missing key.
        key: &'static str,
    },
    /// A non-finite number in a message about to be written. Nothing was written.
    #[error("non-finite number in {topic} message at field `{field}`; message not written")]
    NonFinite {
        /// Topic of the message.
        topic: &'static str,
        /// Path of the field, e.g. `rows[3][7]`.
        field: String,
    },
    /// A message breaks an invariant that its schema cannot express. Nothing was written.
    #[error("invalid {topic} message: {reason}; message not written")]
    Invalid {
        /// Topic of the message.
        topic: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A per-case message for a case whose `/case` message was not written first.
    #[error("{topic} message for case {case_id} before its /case message")]
    UnknownCase {
        /// Topic of the message.
        topic: &'static str,
        /// The unknown case.
        case_id: u32,
    },
    /// serde_json failed to encode a message (not expected for the message structs).
    #[error("cannot encode {topic} message: {source}")]
    Encode {
        /// Topic of the message.
        topic: &'static str,
        /// Underlying error.
        source: serde_json::Error,
    },
    /// A message in the file does not decode as its type.
    #[error("{topic} message #{sequence} (log_time {log_time_ns} ns) does not decode: {source}")]
    Decode {
        /// Topic of the message.
        topic: String,
        /// MCAP sequence number of the message.
        sequence: u32,
        /// log_time of the message in ns.
        log_time_ns: u64,
        /// Underlying error.
        source: serde_json::Error,
    },
    /// A topic in the file carries a different schema than this build expects.
    #[error("topic {topic} has schema {found:?}, expected {expected:?}")]
    WrongSchema {
        /// Topic concerned.
        topic: String,
        /// Schema name in the file.
        found: String,
        /// Schema name this build expects.
        expected: &'static str,
    },
    /// The writer was already finished, or a previous write failed.
    #[error("{path}: writer is finished or failed earlier; nothing more can be written")]
    Finished {
        /// File concerned.
        path: PathBuf,
    },
    /// The output file (or its `.partial`) exists and replacing it was not asked for.
    #[error(
        "{}: {} exists; pass --force to replace it{}",
        path.display(),
        if *partial { "an unfinished recording (.partial)" } else { "the file" },
        if *partial { ", or --resume to continue it (study or map)" } else { "" }
    )]
    Exists {
        /// The existing file.
        path: PathBuf,
        /// It is the `.partial` of an open or killed recording.
        partial: bool,
    },
    /// The output path names something that is not a regular file; nothing replaces it.
    #[error(
        "{}: is {what}, not a regular file; gearsfd writes its outputs only to new or regular files and never \
         replaces anything else, --force or not (choose another output path)",
        path.display()
    )]
    NotRegular {
        /// The path.
        path: PathBuf,
        /// What it is ("a directory", "a character device", …).
        what: &'static str,
    },
    /// A recording's `.partial` is locked by the process writing it.
    #[error(
        "{}: process {pid} is writing this recording (it holds the file's lock); wait for it to finish, or \
         stop it (Ctrl-C or kill -TERM {pid} leaves an interrupted file that --resume continues)",
        path.display()
    )]
    Locked {
        /// The `.partial` file.
        path: PathBuf,
        /// The holder's process id (0 if it left between the two looks).
        pid: i32,
    },
    /// A copied message names a topic this build does not write.
    #[error("unknown topic {topic:?}")]
    UnknownTopic {
        /// The topic.
        topic: String,
    },
    /// Installing the Ctrl-C handler failed (e.g. one is installed already).
    #[error("cannot install the Ctrl-C handler: {source}")]
    Signal {
        /// Underlying error.
        source: ctrlc::Error,
    },
}

/// An error with its chain of causes ("a: b: c"), for library errors whose message alone is generic
/// (e.g. the MCAP writer's "I/O error from writing" around "No space left on device").
fn with_causes(e: &dyn std::error::Error) -> String {
    chain_text(std::iter::successors(Some(e), |c| c.source()).map(ToString::to_string))
}

/// The messages of an error chain joined by ": ", each cause once: a cause whose text the message
/// already holds (`{path}: {source}` errors repeat their source) is not printed again. What every
/// gearsfd binary prints after `error: `.
pub fn chain_text(messages: impl IntoIterator<Item = String>) -> String {
    let mut text = String::new();
    for m in messages {
        if text.is_empty() {
            text = m;
        } else if !text.contains(&m) {
            text = format!("{text}: {m}");
        }
    }
    text
}

/// Install a handler of Ctrl-C (SIGINT), SIGTERM (what Slurm's `scancel` and time limits send) and SIGHUP
/// (a closed terminal) that sets the returned flag: all three end a run alike. The producer checks the flag
/// between cases or blocks, stops computing, and calls [`Writer::finish`]; a writer given the flag
/// with [`Writer::with_interrupt`] then records the end status `interrupted`. Can be installed
/// once per process.
pub fn install_ctrl_c() -> Result<Arc<AtomicBool>, RecordError> {
    let flag = Arc::new(AtomicBool::new(false));
    let handler_flag = Arc::clone(&flag);
    ctrlc::set_handler(move || {
        handler_flag.store(true, std::sync::atomic::Ordering::SeqCst);
    })
    .map_err(|source| RecordError::Signal { source })?;
    Ok(flag)
}
