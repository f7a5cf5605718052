//! The input of a replay: a recording opened with a message that names the file and the problem, and
//! read through the tools' validated stream (`gearsfd_analyze::validated`), so only messages that pass
//! every check of `gearsfd-analyze verify` are replayed and the verdict is `verify`'s.
//!
//! Memory: the state histories are most of a study's JSON (267 of 300 MB for the `rich` study), so
//! [`open`] keeps every other message and only counts the `/state` blocks; [`Input::states`] streams the
//! file again and hands each case's blocks over as the case's last message arrives, so a replay holds the
//! history of one case at a time.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use gearsfd::record::{
    CaseFailure, CaseSummary, RawMessage, Reader, RecordError, RecordMessage, RecordingStream, StateBlock,
};
use gearsfd_analyze::validated::{Validated, Verdict};

/// An opened recording: its messages without the `/state` blocks, and where to find those.
#[derive(Debug)]
pub struct Input {
    /// Every validated message but the `/state` blocks, in file order (their problems are the warnings).
    pub reader: Reader,
    /// `verify`'s verdict.
    pub verdict: Verdict,
    /// JSON bytes of each case's `/state` blocks (for the progress and the size estimate).
    pub state_bytes: BTreeMap<u32, usize>,
    /// The sequence numbers of the `/state` blocks that passed every check.
    valid_states: BTreeSet<u32>,
    /// The sequence numbers of the kept `/summary` and `/failure` messages (each ends its case).
    finishing: BTreeSet<u32>,
    /// The positions of each case's kept messages in `reader`.
    by_case: BTreeMap<u32, Vec<usize>>,
    path: PathBuf,
}

/// Open `path` and read it through the validated stream (see the module docs).
pub fn open(path: &Path) -> anyhow::Result<Input> {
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
    let stream = open_stream(path)?;
    let mut validated = Validated::from_stream(stream)?;
    let mut messages = Vec::new();
    let (mut state_bytes, mut valid_states) = (BTreeMap::new(), BTreeSet::new());
    while let Some(m) = validated.next_message()? {
        if m.topic == StateBlock::TOPIC {
            if let Some(id) = m.case_id {
                *state_bytes.entry(id).or_insert(0) += m.data.len();
            }
            valid_states.insert(m.sequence);
        } else {
            messages.push(m);
        }
    }
    let checked = validated.finish()?;
    let (mut finishing, mut by_case) = (BTreeSet::new(), BTreeMap::<u32, Vec<usize>>::new());
    for (i, m) in messages.iter().enumerate() {
        if let Some(id) = m.case_id {
            by_case.entry(id).or_default().push(i);
            if m.topic == CaseSummary::TOPIC || m.topic == CaseFailure::TOPIC {
                finishing.insert(m.sequence);
            }
        }
    }
    let s = checked.stream;
    let reader = Reader::from_parts(path, s.library, s.metadata, s.end_status, messages, checked.problems);
    Ok(Input {
        reader,
        verdict: checked.verdict,
        state_bytes,
        valid_states,
        finishing,
        by_case,
        path: path.to_path_buf(),
    })
}

fn open_stream(path: &Path) -> anyhow::Result<RecordingStream> {
    let shown = path.display();
    RecordingStream::open(path).map_err(|e| match e {
        RecordError::Io { source, .. } => anyhow::anyhow!("{shown}: cannot read: {source}"),
        RecordError::SchemaVersion { found, supported } => anyhow::anyhow!(
            "{shown}: recording schema_version {found:?} is not supported (this gearsfd-replay reads {supported:?})"
        ),
        other => anyhow::Error::new(other),
    })
}

impl Input {
    /// Messages that passed every check, the `/state` blocks included.
    pub fn message_count(&self) -> usize {
        self.reader.message_count() + self.valid_states.len()
    }

    /// Stream the file again and call `on_case` with each case in `wanted` and a reader holding all of that
    /// case's messages — the kept ones and its validated `/state` blocks — once its `/summary` or
    /// `/failure` has passed (a case that never finishes, in a cut file, at the end). Cases come in file
    /// order; `on_case` returns `false` to stop.
    pub fn cases(
        &self,
        wanted: &BTreeSet<u32>,
        mut on_case: impl FnMut(u32, &Reader) -> anyhow::Result<bool>,
    ) -> anyhow::Result<()> {
        let mut stream = open_stream(&self.path)?;
        let mut open: BTreeMap<u32, Vec<RawMessage>> = BTreeMap::new();
        let mut done: BTreeSet<u32> = BTreeSet::new();
        let mut finish = |id: u32, states: Vec<RawMessage>| -> anyhow::Result<bool> {
            let all = self.reader.all_messages();
            let mut messages: Vec<RawMessage> =
                self.by_case.get(&id).into_iter().flatten().map(|&i| all[i].clone()).collect();
            messages.extend(states);
            let r = Reader::from_parts(
                &self.path,
                self.reader.library().to_owned(),
                self.reader.metadata().cloned(),
                self.reader.end_status(),
                messages,
                Vec::new(),
            );
            on_case(id, &r)
        };
        while let Some(m) = stream.next_message()? {
            let Some(id) = m.case_id.filter(|id| wanted.contains(id) && !done.contains(id)) else { continue };
            // a /summary or /failure that passed the checks (it is among the kept messages) ends the case
            let finishing = (m.topic == CaseSummary::TOPIC || m.topic == CaseFailure::TOPIC)
                && self.finishing.contains(&m.sequence);
            if m.topic == StateBlock::TOPIC && self.valid_states.contains(&m.sequence) {
                open.entry(id).or_default().push(m);
            } else {
                open.entry(id).or_default();
            }
            if finishing {
                done.insert(id);
                if !finish(id, open.remove(&id).unwrap_or_default())? {
                    return Ok(());
                }
            }
        }
        for id in wanted.iter().filter(|id| !done.contains(id)).copied().collect::<Vec<_>>() {
            if !finish(id, open.remove(&id).unwrap_or_default())? {
                return Ok(());
            }
        }
        Ok(())
    }
}
