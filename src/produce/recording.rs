//! The recording lifecycle of every producer command: the output path (a default name gets a numeric
//! suffix when taken; an explicit one is refused when it exists unless `--force`), the `.partial` file
//! created with create-new, the writer thread, and the rename at finish (complete or interrupted).

use crate::case::Interrupt;
use crate::record::thread::{ThreadError, ThreadSummary, WriterStopped};
use crate::record::{
    AnyMessage, RecordError, RunInfo, Writer, WriterOptions, WriterThread, free_default_path,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How a finished recording ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordingStatus {
    /// Everything was computed.
    Complete,
    /// Interrupted (Ctrl-C); the finished parts are in the file.
    Interrupted,
}

/// What a finished recording holds (printed by the commands; never written into the file).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingReport {
    /// The file.
    pub path: String,
    /// Messages written.
    pub messages: u64,
    /// Messages per topic.
    pub messages_per_topic: BTreeMap<String, u64>,
    /// File size in bytes.
    pub bytes: u64,
    /// Complete or interrupted.
    pub status: RecordingStatus,
    /// Groups (chunks) written.
    pub groups: u64,
    /// Time the writer thread was busy (s).
    pub writer_busy_s: f64,
}

/// Why a recording could not be started.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StartError {
    /// The file could not be created or its header written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The linearised modes of the configuration could not be computed.
    #[error(transparent)]
    Modes(crate::case::CaseError),
}

/// An open recording.
#[derive(Debug)]
pub struct Recording {
    thread: WriterThread,
    path: PathBuf,
    interrupt: Interrupt,
}

impl Recording {
    /// The path to record to: `explicit`, or the free variant of `default` (numeric suffix).
    pub fn choose_path(explicit: Option<&Path>, default: &Path) -> PathBuf {
        match explicit {
            Some(p) => p.to_path_buf(),
            None => free_default_path(default),
        }
    }

    /// Create `path.partial` (refused if `path` or `path.partial` exists, unless `force`), write and
    /// fsync the header, metadata and plan, and start the writer thread. The interrupt flag marks the
    /// file `interrupted` at finish.
    pub fn start(
        path: &Path,
        run: &RunInfo,
        force: bool,
        interrupt: &Interrupt,
    ) -> Result<Self, RecordError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|source| RecordError::Io { path: dir.to_path_buf(), source })?;
        }
        let options = WriterOptions { replace: force, ..WriterOptions::default() }.groups_only();
        let writer = Writer::create(path, run, options)?.with_interrupt(interrupt.flag());
        Ok(Self {
            thread: WriterThread::spawn(writer, 8)?,
            path: path.to_path_buf(),
            interrupt: interrupt.clone(),
        })
    }

    /// A resumed recording: written at `partial` (refused if it exists), renamed over `path` at finish.
    pub fn start_beside(
        path: &Path,
        partial: &Path,
        run: &RunInfo,
        interrupt: &Interrupt,
    ) -> Result<Self, RecordError> {
        let options = WriterOptions::default().groups_only();
        let writer = Writer::create_beside(path, partial, run, options)?.with_interrupt(interrupt.flag());
        Ok(Self {
            thread: WriterThread::spawn(writer, 8)?,
            path: path.to_path_buf(),
            interrupt: interrupt.clone(),
        })
    }

    /// The recording of `gearsfd run`: one case at `speed_rpm` (plan kind `run`), its metadata written,
    /// and the configuration's `/modes` as its first sweep-level message.
    pub fn start_run(
        path: &Path,
        cfg: &crate::config::RunConfig,
        preset: Option<String>,
        command_line: String,
        speed_rpm: f64,
        force: bool,
        interrupt: &Interrupt,
    ) -> Result<Self, StartError> {
        let plan = serde_json::json!({
            "kind": "run",
            "cases": [{"case_id": 0, "speed_rpm": speed_rpm, "damper": cfg.damper}],
        });
        let run = RunInfo {
            command_line,
            config_toml: cfg.to_toml(),
            preset,
            plan_json: Some(plan.to_string()),
            case_slots: 1,
            ..RunInfo::default()
        };
        let rec = Self::start(path, &run, force, interrupt)?;
        match super::convert::modes(cfg, None) {
            // a stopped writer reports its own error when the file is finished
            Ok(m) => drop(rec.emit(vec![AnyMessage::Modes(m)])),
            Err(e) => {
                drop(rec.finish());
                return Err(StartError::Modes(crate::case::CaseError::Modes(e)));
            }
        }
        Ok(rec)
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Hand over one group of messages (written contiguously, closing a chunk).
    pub fn emit(&self, group: Vec<AnyMessage>) -> Result<(), WriterStopped> {
        self.thread.send_group(group)
    }

    /// Abandon the recording: what was handed over is written, then the file is deleted, never renamed
    /// into place (a failed resume).
    pub fn discard(self) -> Result<(), ThreadError> {
        self.thread.discard()
    }

    /// Finish the file and rename it into place.
    pub fn finish(self) -> Result<RecordingReport, ThreadError> {
        let ThreadSummary { summary, groups, busy } = self.thread.finish()?;
        let bytes = std::fs::metadata(&self.path).map(|m| m.len()).unwrap_or(0);
        Ok(RecordingReport {
            path: self.path.display().to_string(),
            messages: summary.message_count,
            messages_per_topic: summary.messages_per_topic,
            bytes,
            status: if self.interrupt.is_set() {
                RecordingStatus::Interrupted
            } else {
                RecordingStatus::Complete
            },
            groups,
            writer_busy_s: busy.as_secs_f64(),
        })
    }
}
