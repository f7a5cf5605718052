//! Opening a recording: errors that name the file and the problem, and the status of what was read.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use gearsfd::record::{RecordError, RecordingStream};

/// Set by the Ctrl-C handler of the binary; long loops poll it and stop with [`AnalyzeError::Interrupted`].
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether the user asked to stop.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

/// Errors of the analysis tool. Each message names the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// The input cannot be read as a gearsfd recording.
    #[error("{path}: {problem}")]
    Input {
        /// The file given.
        path: PathBuf,
        /// What is wrong, in words.
        problem: String,
    },
    /// The selector matches no case, or several.
    #[error("{path}: {problem}")]
    Selection {
        /// The file given.
        path: PathBuf,
        /// Which selector and what the file holds.
        problem: String,
    },
    /// The data needed by the command are not in the file, or too short.
    #[error("{path}: {problem}")]
    Data {
        /// The file given.
        path: PathBuf,
        /// What is missing.
        problem: String,
    },
    /// Writing an output failed.
    #[error("{path}: {source}")]
    Output {
        /// Output file.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// An output path names something that may not be replaced (a directory, a device, a FIFO).
    #[error(transparent)]
    Target(gearsfd::record::RecordError),
    /// A figure could not be drawn.
    #[error("figure {name}: {problem}")]
    Figure {
        /// Figure name.
        name: String,
        /// What failed.
        problem: String,
    },
    /// The user interrupted (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
}

impl AnalyzeError {
    /// An input problem.
    pub fn input(path: &Path, problem: impl Into<String>) -> Self {
        Self::Input { path: path.to_path_buf(), problem: problem.into() }
    }
    /// A data problem.
    pub fn data(path: &Path, problem: impl Into<String>) -> Self {
        Self::Data { path: path.to_path_buf(), problem: problem.into() }
    }
}

/// Map an error of the recording layer to a message about the file.
pub fn input_error(path: &Path, e: RecordError) -> AnalyzeError {
    let problem = match e {
        RecordError::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => gearsfd::record::missing_recording(path),
            std::io::ErrorKind::IsADirectory => "is a directory, not a recording".to_owned(),
            std::io::ErrorKind::PermissionDenied => "permission denied".to_owned(),
            _ => format!("cannot read: {source}"),
        },
        RecordError::NotMcap { .. } => {
            "not an MCAP file (it does not start with the MCAP magic bytes)".to_owned()
        }
        RecordError::ForeignProducer { library, .. } => format!(
            "not a gearsfd recording: an MCAP file without the `gearsfd` metadata record (its header names the library {library:?})"
        ),
        RecordError::SchemaVersion { found, supported } => format!(
            "recording schema_version {found:?} is not supported by this gearsfd-analyze (it reads {supported:?})"
        ),
        RecordError::MetadataKey { key, .. } => format!("the `gearsfd` metadata record has no key {key:?}"),
        other => other.to_string(),
    };
    AnalyzeError::input(path, problem)
}

/// The recording lifecycle (schemas/README.md): a producer writes `FILE.partial` and renames it to `FILE`
/// when it finishes; a killed or failed producer leaves the `.partial`. A note for such a file, if `path`
/// is one.
pub fn partial_note(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_str()?;
    // a resumed study writes FILE.resume.partial beside its source
    let stem = name.strip_suffix(".resume.partial").or_else(|| name.strip_suffix(".partial"))?;
    Some(format!(
        "{}: a .partial file is an unfinished recording (its producer is still writing it, or was killed or \
         failed before renaming it to {stem}); what it holds is read",
        path.display()
    ))
}

/// Open a recording for streaming.
pub fn open(path: &Path) -> Result<RecordingStream, AnalyzeError> {
    RecordingStream::open(path).map_err(|e| input_error(path, e))
}

/// How complete the input was: the verdict of [`crate::validated::Validated`], the one `verify` prints
/// (an unreadable file never gets as far as a status: opening it is the error).
pub type Status = crate::validated::Verdict;
