//! A background writer thread: producers hand over groups of messages through a bounded channel; the
//! thread encodes (JSON), compresses (zstd) and writes each group, then closes its chunk, so every
//! finished group is one contiguous, self-contained piece of the file that survives a later kill.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::messages::{
    CaseFailure, CaseInfo, CaseSummary, FloquetResult, LyapunovResult, MapResult, ModesResult, PoincareSet,
    SfdPressure, StateBlock, SweepResult,
};
use super::{RecordError, WriteSummary, Writer};

/// Any message of a recording, or one copied unchanged from another recording.
// Each message is moved once into its group; boxing the larger variants would only add allocations.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum AnyMessage {
    #[allow(missing_docs)]
    Case(CaseInfo),
    #[allow(missing_docs)]
    State(StateBlock),
    #[allow(missing_docs)]
    Poincare(PoincareSet),
    #[allow(missing_docs)]
    Pressure(SfdPressure),
    #[allow(missing_docs)]
    Floquet(FloquetResult),
    #[allow(missing_docs)]
    Lyapunov(LyapunovResult),
    #[allow(missing_docs)]
    Summary(CaseSummary),
    #[allow(missing_docs)]
    Failure(CaseFailure),
    #[allow(missing_docs)]
    Sweep(SweepResult),
    #[allow(missing_docs)]
    Map(MapResult),
    #[allow(missing_docs)]
    Modes(ModesResult),
    /// A message copied from another recording with its log_time (resume, merge).
    Raw {
        /// Topic.
        topic: String,
        /// log_time in ns.
        log_time_ns: u64,
        /// Its case, if any.
        case_id: Option<u32>,
        /// JSON bytes.
        data: Vec<u8>,
    },
}

impl AnyMessage {
    /// Write this message with `w`.
    pub fn write_to<W: std::io::Write + std::io::Seek>(&self, w: &mut Writer<W>) -> Result<(), RecordError> {
        match self {
            Self::Case(m) => w.write(m).map(drop),
            Self::State(m) => w.write(m).map(drop),
            Self::Poincare(m) => w.write(m).map(drop),
            Self::Pressure(m) => w.write(m).map(drop),
            Self::Floquet(m) => w.write(m).map(drop),
            Self::Lyapunov(m) => w.write(m).map(drop),
            Self::Summary(m) => w.write(m).map(drop),
            Self::Failure(m) => w.write(m).map(drop),
            Self::Sweep(m) => w.write(m).map(drop),
            Self::Map(m) => w.write(m).map(drop),
            Self::Modes(m) => w.write(m).map(drop),
            Self::Raw { topic, log_time_ns, case_id, data } => {
                w.write_raw(topic, *log_time_ns, *case_id, data)
            }
        }
    }
}

/// The writer thread stopped (its error is returned by [`WriterThread::finish`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the recording thread stopped; its error is reported when the file is finished")]
pub struct WriterStopped;

/// What a finished writer thread reports.
#[derive(Debug, Clone, PartialEq)]
pub struct ThreadSummary {
    /// The file's summary.
    pub summary: WriteSummary,
    /// Groups written completely.
    pub groups: u64,
    /// Time the thread spent encoding, compressing and writing (not waiting).
    pub busy: Duration,
}

/// Why a writer thread failed, with what it had written.
#[derive(Debug, thiserror::Error)]
#[error("{error}; the {groups} complete groups of messages written before it stay readable")]
pub struct ThreadError {
    /// The error.
    #[source]
    pub error: RecordError,
    /// Groups written completely before the error.
    pub groups: u64,
}

/// A [`Writer`] on its own thread.
#[derive(Debug)]
pub struct WriterThread {
    tx: Option<SyncSender<Vec<AnyMessage>>>,
    /// Set by [`WriterThread::discard`]: delete the file instead of finishing it.
    discard: Arc<AtomicBool>,
    handle: Option<JoinHandle<Result<ThreadSummary, ThreadError>>>,
}

fn run(
    mut w: Writer,
    rx: Receiver<Vec<AnyMessage>>,
    discard: &AtomicBool,
) -> Result<ThreadSummary, ThreadError> {
    let mut groups = 0;
    let mut busy = Duration::ZERO;
    for group in rx {
        let start = Instant::now();
        let r = group.iter().try_for_each(|m| m.write_to(&mut w)).and_then(|()| w.flush());
        busy += start.elapsed();
        if let Err(error) = r {
            // Keep what is complete: the writer is dropped unfinished (no end record, the `.partial` stays),
            // so readers recover every complete group and see that the producer did not finish.
            drop(w);
            return Err(ThreadError { error, groups });
        }
        groups += 1;
    }
    if discard.load(Ordering::SeqCst) {
        w.discard().map_err(|error| ThreadError { error, groups })?;
        return Ok(ThreadSummary { summary: WriteSummary::default(), groups, busy });
    }
    let start = Instant::now();
    let summary = w.finish().map_err(|error| ThreadError { error, groups })?;
    busy += start.elapsed();
    Ok(ThreadSummary { summary, groups, busy })
}

impl WriterThread {
    /// Move `writer` to a new thread; at most `capacity` groups wait in the channel.
    pub fn spawn(writer: Writer, capacity: usize) -> Result<Self, RecordError> {
        let (tx, rx) = sync_channel(capacity.max(1));
        let discard = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&discard);
        let handle = std::thread::Builder::new()
            .name("gearsfd-record".into())
            .spawn(move || run(writer, rx, &flag))
            .map_err(|source| RecordError::Io { path: "recording thread".into(), source })?;
        Ok(Self { tx: Some(tx), discard, handle: Some(handle) })
    }

    /// Hand over one group: its messages are written contiguously and close a chunk.
    pub fn send_group(&self, group: Vec<AnyMessage>) -> Result<(), WriterStopped> {
        match &self.tx {
            Some(tx) => tx.send(group).map_err(|_| WriterStopped),
            None => Err(WriterStopped),
        }
    }

    /// Close the channel, wait for the thread and delete the file instead of finishing it (what was
    /// handed over is still written first; see [`Writer::discard`]).
    pub fn discard(self) -> Result<(), ThreadError> {
        self.discard.store(true, Ordering::SeqCst);
        self.finish().map(drop)
    }

    /// Close the channel, wait for the thread and finish the file.
    pub fn finish(mut self) -> Result<ThreadSummary, ThreadError> {
        self.tx = None;
        match self.handle.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) | None => Err(ThreadError {
                error: RecordError::Io {
                    path: "recording thread".into(),
                    source: std::io::Error::other("the recording thread panicked"),
                },
                groups: 0,
            }),
        }
    }
}

impl Drop for WriterThread {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
