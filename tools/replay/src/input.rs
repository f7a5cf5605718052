//! The input of a replay: a recording opened with a message that names the file and the problem, and
//! read through the tools' validated stream (`gearsfd_analyze::validated`), so only messages that pass
//! every check of `gearsfd-analyze verify` are replayed and the verdict is `verify`'s.

use std::path::Path;

use gearsfd::record::{Reader, RecordError, RecordingStream};
use gearsfd_analyze::validated::{Validated, Verdict};

/// Open `path` and read it whole through the validated stream: the messages that passed, in file order
/// (their problems are the reader's warnings), and the verdict.
pub fn open(path: &Path) -> anyhow::Result<(Reader, Verdict)> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => {
            anyhow::anyhow!("{shown}: {}", gearsfd::record::missing_recording(path))
        }
        _ => anyhow::anyhow!("{shown}: cannot read: {e}"),
    })?;
    if meta.is_dir() {
        anyhow::bail!("{shown}: is a directory, not an MCAP recording");
    }
    let stream = RecordingStream::open(path).map_err(|e| match e {
        RecordError::Io { source, .. } => anyhow::anyhow!("{shown}: cannot read: {source}"),
        RecordError::SchemaVersion { found, supported } => anyhow::anyhow!(
            "{shown}: recording schema_version {found:?} is not supported (this gearsfd-replay reads {supported:?})"
        ),
        other => anyhow::Error::new(other),
    })?;
    let mut validated = Validated::from_stream(stream)?;
    let mut messages = Vec::new();
    while let Some(m) = validated.next_message()? {
        messages.push(m);
    }
    let checked = validated.finish()?;
    let s = checked.stream;
    let reader = Reader::from_parts(path, s.library, s.metadata, s.end_status, messages, checked.problems);
    Ok((reader, checked.verdict))
}
