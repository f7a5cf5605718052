//! Streaming MCAP writer for gearsfd recordings.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use mcap::records::{MessageHeader, Metadata};

use super::json::{EncodeFailure, encode_finite};
use super::messages::{CaseInfo, RecordMessage};
use super::{
    END_METADATA_NAME, MESSAGE_ENCODING, METADATA_NAME, RecordError, RunInfo, SCHEMA_ENCODING, SCHEMA_VERSION,
};

/// Width of one case's window on the log_time axis: 10¹² ns = 1000 s (see the module docs).
pub const CASE_WINDOW_NS: u64 = 1_000_000_000_000;

/// Size of an MCAP message record besides its data: opcode, length, channel id, sequence,
/// log_time, publish_time (MCAP spec, "Message").
const MESSAGE_RECORD_OVERHEAD_BYTES: u64 = 1 + 8 + 2 + 4 + 8 + 8;

/// Writer settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriterOptions {
    /// Target uncompressed chunk size in bytes. A chunk is closed, compressed and flushed to the
    /// file once it holds at least this much; memory use is bounded by about one chunk.
    pub chunk_size_bytes: u64,
    /// zstd level; 0 = zstd's default (3). Default 1: on JSON state blocks it compresses as
    /// well as 3 and writes ~15 % faster (`benches/record.rs`); 9 gives ~13 % smaller files at
    /// a quarter of the speed.
    pub zstd_level: u32,
    /// zstd worker threads; 0 = compress on the calling thread.
    pub compression_threads: u32,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self { chunk_size_bytes: 1024 * 1024, zstd_level: 1, compression_threads: 0 }
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriteSummary {
    /// Messages written.
    pub message_count: u64,
    /// Messages per topic.
    pub messages_per_topic: BTreeMap<String, u64>,
    /// Chunks written.
    pub chunk_count: u32,
}

/// Streaming writer of a gearsfd recording (MCAP, JSON messages, zstd chunks).
///
/// Messages are written as results are produced; each chunk is compressed and flushed to the
/// file as soon as it fills, so a killed producer leaves a file whose complete chunks are
/// readable ([`super::Reader`] recovers them). Call [`Writer::finish`] and check its result; if
/// a writer is dropped unfinished, `Drop` finishes the file best-effort (without the end record)
/// and never panics.
pub struct Writer<W: Write + Seek = BufWriter<File>> {
    mcap: Option<mcap::Writer<W>>,
    path: PathBuf,
    channel_ids: BTreeMap<&'static str, u16>,
    buf: Vec<u8>,
    chunk_size_bytes: u64,
    bytes_in_chunk: u64,
    last_log_time_ns: Option<u64>,
    case_slots: BTreeMap<u32, u64>,
    sequence: u32,
    message_count: u64,
    interrupt: Arc<AtomicBool>,
}

impl<W: Write + Seek> std::fmt::Debug for Writer<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Writer")
            .field("path", &self.path)
            .field("open", &self.mcap.is_some())
            .field("message_count", &self.message_count)
            .field("last_log_time_ns", &self.last_log_time_ns)
            .finish_non_exhaustive()
    }
}

impl Writer<BufWriter<File>> {
    /// Create (truncate) the recording at `path` and write its `gearsfd` metadata record.
    pub fn create(
        path: impl AsRef<Path>,
        run: &RunInfo,
        options: WriterOptions,
    ) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let file =
            File::create(path).map_err(|source| RecordError::Io { path: path.to_path_buf(), source })?;
        Self::new(BufWriter::new(file), path, run, options)
    }

    /// Finish the file: close the last chunk, write the end record, the summary section and
    /// footer, and flush everything to the operating system.
    pub fn finish(self) -> Result<WriteSummary, RecordError> {
        let path = self.path.clone();
        let (buffered, summary) = self.finish_into_inner()?;
        buffered
            .into_inner()
            .map_err(|e| RecordError::Io { path: path.clone(), source: e.into_error() })?
            .flush()
            .map_err(|source| RecordError::Io { path, source })?;
        Ok(summary)
    }
}

impl<W: Write + Seek> Writer<W> {
    /// Start a recording on any seekable sink (`path` only labels errors).
    pub fn new(
        sink: W,
        path: impl AsRef<Path>,
        run: &RunInfo,
        options: WriterOptions,
    ) -> Result<Self, RecordError> {
        let path = path.as_ref().to_path_buf();
        let mcap_err = |source| RecordError::Mcap { path: path.clone(), source };
        let write_options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(options.zstd_level)
            .compression_threads(options.compression_threads)
            .library(format!("gearsfd {}; {}", env!("CARGO_PKG_VERSION"), mcap::LIBRARY_IDENTIFIER))
            // The writer closes chunks itself (see `write`), so every closed chunk is flushed.
            .chunk_size(None);
        let mut mcap = mcap::Writer::with_options(sink, write_options).map_err(mcap_err)?;

        // Metadata first, right after the header: a truncated file still names its producer.
        let metadata = BTreeMap::from([
            ("software_version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
            ("schema_version".to_owned(), SCHEMA_VERSION.to_owned()),
            ("command_line".to_owned(), run.command_line.clone()),
            ("config_toml".to_owned(), run.config_toml.clone()),
        ]);
        mcap.write_metadata(&Metadata { name: METADATA_NAME.to_owned(), metadata }).map_err(mcap_err)?;

        // All channels up front, so channel ids are the same in every recording.
        let mut channel_ids = BTreeMap::new();
        for (topic, schema_name, schema_json) in super::TOPICS {
            let schema_id =
                mcap.add_schema(schema_name, SCHEMA_ENCODING, schema_json.as_bytes()).map_err(mcap_err)?;
            let channel_id =
                mcap.add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new()).map_err(mcap_err)?;
            channel_ids.insert(topic, channel_id);
        }
        Ok(Self {
            mcap: Some(mcap),
            path,
            channel_ids,
            buf: Vec::with_capacity(64 * 1024),
            chunk_size_bytes: options.chunk_size_bytes.max(1),
            bytes_in_chunk: 0,
            last_log_time_ns: None,
            case_slots: BTreeMap::new(),
            sequence: 0,
            message_count: 0,
            interrupt: Arc::new(AtomicBool::new(false)),
        })
    }

    /// Use `flag` (e.g. from [`super::install_ctrl_c`]) as this writer's interrupt flag.
    #[must_use]
    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = flag;
        self
    }

    /// The interrupt flag: set it to mark the run as interrupted; the producer polls
    /// [`Writer::is_interrupted`] and calls `finish`.
    pub fn interrupt_handle(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.interrupt)
    }

    /// Whether the interrupt flag is set.
    pub fn is_interrupted(&self) -> bool {
        self.interrupt.load(Ordering::SeqCst)
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// Write one message; returns its log_time in ns.
    ///
    /// Fails without writing anything if the message holds a non-finite number
    /// ([`RecordError::NonFinite`]), breaks a length invariant ([`RecordError::Invalid`]) or
    /// belongs to a case whose `/case` message was not written ([`RecordError::UnknownCase`]).
    /// The file stays valid after such an error and later messages can still be written.
    pub fn write<M: RecordMessage>(&mut self, msg: &M) -> Result<u64, RecordError> {
        let topic = M::TOPIC;
        if let Some(reason) = msg.invariant_violation() {
            return Err(RecordError::Invalid { topic, reason });
        }
        encode_finite(msg, &mut self.buf).map_err(|failure| match failure {
            EncodeFailure::NonFinite(field) => RecordError::NonFinite { topic, field },
            EncodeFailure::Json(source) => RecordError::Encode { topic, source },
        })?;
        let (log_time_ns, new_slot) = self.log_time_for(msg)?;
        let channel_id =
            *self.channel_ids.get(topic).ok_or_else(|| RecordError::Finished { path: self.path.clone() })?;
        let sequence = self.sequence.wrapping_add(1);
        let header = MessageHeader { channel_id, sequence, log_time: log_time_ns, publish_time: log_time_ns };
        let path = &self.path;
        let mcap = self.mcap.as_mut().ok_or_else(|| RecordError::Finished { path: path.clone() })?;
        mcap.write_to_known_channel(&header, &self.buf)
            .map_err(|source| RecordError::Mcap { path: path.clone(), source })?;

        self.sequence = sequence;
        self.message_count += 1;
        self.last_log_time_ns = Some(log_time_ns);
        if let Some((case_id, slot)) = new_slot {
            self.case_slots.insert(case_id, slot);
        }
        self.bytes_in_chunk += self.buf.len() as u64 + MESSAGE_RECORD_OVERHEAD_BYTES;
        if self.bytes_in_chunk >= self.chunk_size_bytes {
            self.flush()?;
        }
        Ok(log_time_ns)
    }

    /// Close the current chunk (compress it, write its index) and flush the sink: everything
    /// written so far survives a crash from here on.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        let path = &self.path;
        let mcap = self.mcap.as_mut().ok_or_else(|| RecordError::Finished { path: path.clone() })?;
        mcap.flush().map_err(|source| RecordError::Mcap { path: path.clone(), source })?;
        self.bytes_in_chunk = 0;
        Ok(())
    }

    /// log_time of `msg` under the convention of the module docs, and the case slot it opens.
    fn log_time_for<M: RecordMessage>(&self, msg: &M) -> Result<(u64, Option<(u32, u64)>), RecordError> {
        let next_free = self.last_log_time_ns.map_or(0, |t| t.saturating_add(1));
        let (candidate, new_slot) = match msg.case_id() {
            None => (next_free, None),
            Some(case_id) => {
                let (slot, new_slot) = match self.case_slots.get(&case_id) {
                    Some(&slot) => (slot, None),
                    None if M::TOPIC == CaseInfo::TOPIC => {
                        let slot = self.case_slots.len() as u64;
                        (slot, Some((case_id, slot)))
                    }
                    None => return Err(RecordError::UnknownCase { topic: M::TOPIC, case_id }),
                };
                let candidate = match msg.time_s() {
                    Some(t_s) => slot.saturating_mul(CASE_WINDOW_NS).saturating_add(time_in_window_ns(t_s)),
                    None => next_free,
                };
                (candidate, new_slot)
            }
        };
        let log_time = match self.last_log_time_ns {
            None => candidate,
            Some(_) => candidate.max(next_free),
        };
        Ok((log_time, new_slot))
    }

    /// Finish the file (end record with status `complete`, or `interrupted` if the interrupt
    /// flag is set; summary; footer) and hand back the sink.
    pub fn finish_into_inner(mut self) -> Result<(W, WriteSummary), RecordError> {
        let path = self.path.clone();
        let mcap_err = |source| RecordError::Mcap { path: path.clone(), source };
        let mut mcap = self.mcap.take().ok_or_else(|| RecordError::Finished { path: path.clone() })?;
        let status = if self.is_interrupted() { "interrupted" } else { "complete" };
        let end = BTreeMap::from([
            ("status".to_owned(), status.to_owned()),
            ("message_count".to_owned(), self.message_count.to_string()),
        ]);
        mcap.write_metadata(&Metadata { name: END_METADATA_NAME.to_owned(), metadata: end })
            .map_err(mcap_err)?;
        let summary = mcap.finish().map_err(mcap_err)?;
        let stats = summary.stats.unwrap_or_default();
        let mut messages_per_topic = BTreeMap::new();
        for (topic, channel_id) in &self.channel_ids {
            let n = stats.channel_message_counts.get(channel_id).copied().unwrap_or(0);
            messages_per_topic.insert((*topic).to_owned(), n);
        }
        let mut sink = mcap.into_inner();
        sink.flush().map_err(|source| RecordError::Io { path: path.clone(), source })?;
        Ok((
            sink,
            WriteSummary {
                message_count: stats.message_count,
                messages_per_topic,
                chunk_count: stats.chunk_count,
            },
        ))
    }
}

/// Nanoseconds of `t_s` inside a case window, clamped to [0, window).
fn time_in_window_ns(t_s: f64) -> u64 {
    let ns = (t_s * 1e9).round();
    if ns.is_nan() || ns <= 0.0 {
        0
    } else if ns >= (CASE_WINDOW_NS - 1) as f64 {
        CASE_WINDOW_NS - 1
    } else {
        ns as u64
    }
}

impl<W: Write + Seek> Drop for Writer<W> {
    fn drop(&mut self) {
        // The caller forgot `finish` (or left by `?`): close the file best-effort. The mcap
        // writer's own Drop finishes the summary and ignores errors; the end record stays out so
        // readers can tell the file was not finished by the producer.
        if let Some(mut mcap) = self.mcap.take() {
            let _ = mcap.finish();
            let mut sink = mcap.into_inner();
            let _ = sink.flush();
        }
    }
}
