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
    /// [`Writer::create`]: replace an existing `FILE` or `FILE.partial` (the command line's `--force`)
    /// instead of refusing.
    pub replace: bool,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self { chunk_size_bytes: 1024 * 1024, zstd_level: 1, compression_threads: 0, replace: false }
    }
}

impl WriterOptions {
    /// Chunks close only where the producer says ([`Writer::flush`], one chunk per finished point),
    /// never on size: what a killed run keeps is then deterministic (the recording lifecycle).
    pub fn groups_only(mut self) -> Self {
        self.chunk_size_bytes = u64::MAX;
        self
    }
}

/// The file a recording is written to while it is open: `FILE.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// The recording a path names: `FILE` for `FILE` and for `FILE.partial` (what `--resume` continues).
pub fn recording_path(given: &Path) -> PathBuf {
    match given.to_str().and_then(|s| s.strip_suffix(".partial")) {
        Some(stem) if !stem.is_empty() && !stem.ends_with(".resume") => PathBuf::from(stem),
        _ => given.to_path_buf(),
    }
}

/// The file a resumed study or map writes while it runs: `FILE.resume.partial`, renamed over `FILE` once
/// finished (so the source, `FILE` or `FILE.partial`, stays untouched until then).
pub fn resume_partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".resume.partial");
    PathBuf::from(name)
}

/// What a reader says of a recording path that does not exist: `no such file`, or, when the recording's
/// `.partial` exists, that the recording is unfinished and which file to read instead.
pub fn missing_recording(path: &Path) -> String {
    let partial = partial_path(path);
    if partial.is_file() {
        format!(
            "no such file, but {} exists: the recording is unfinished (its producer is still writing it, \
             or was killed or failed); give that file to read what it holds",
            partial.display()
        )
    } else {
        "no such file".to_owned()
    }
}

/// A default output name that is free: `base` itself if neither it nor its `.partial` exists, else
/// `stem-2.ext`, `stem-3.ext`, …
pub fn free_default_path(base: &Path) -> PathBuf {
    let taken = |p: &Path| p.exists() || partial_path(p).exists();
    if !taken(base) {
        return base.to_path_buf();
    }
    let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = base.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    let dir = base.parent().unwrap_or_else(|| Path::new(""));
    (2u64..)
        .map(|k| dir.join(format!("{stem}-{k}{ext}")))
        .find(|p| !taken(p))
        .unwrap_or_else(|| base.to_path_buf())
}

/// The file behind a [`Writer::create`] recording: fsync and rename at finish.
#[derive(Debug)]
struct Lifecycle {
    /// A second handle on the open `.partial` file, for fsync.
    file: File,
    partial: PathBuf,
    target: PathBuf,
}

/// What a finished recording holds.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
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
    /// Last log_time per case (and `u32::MAX + 1` for sweep-level messages).
    last_log_time_ns: BTreeMap<u64, u64>,
    /// First slot after the planned cases: sweep-level messages go there.
    sweep_slot: u64,
    sequence: u32,
    message_count: u64,
    interrupt: Arc<AtomicBool>,
    lifecycle: Option<Lifecycle>,
}

/// The key of sweep-level messages in `last_log_time_ns`.
const SWEEP_KEY: u64 = 1 << 32;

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
    /// Start the recording `path` (the recording lifecycle): the file written is `path.partial`, created
    /// with create-new and locked (`fcntl` write lock, [`super::target`]) for the writer's whole life. An
    /// existing `path` or `path.partial` is refused ([`RecordError::Exists`]) unless `options.replace`; a
    /// `.partial` that another process holds is refused naming it ([`RecordError::Locked`]), and a path that
    /// is not a regular file (a directory, a device, a FIFO) is refused whatever `options.replace` says
    /// ([`RecordError::NotRegular`]). The header, the `gearsfd` metadata record (with the plan) and the
    /// channels are written and fsynced before this returns. [`Writer::finish`] fsyncs and renames
    /// `path.partial` to `path`.
    pub fn create(
        path: impl AsRef<Path>,
        run: &RunInfo,
        options: WriterOptions,
    ) -> Result<Self, RecordError> {
        let target = path.as_ref().to_path_buf();
        let partial = partial_path(&target);
        super::target::check_replaceable(&target, options.replace, false)?;
        Self::create_beside(&target, &partial, run, options)
    }

    /// [`Writer::create`] with the file written at `partial` instead of `target.partial`; `target` is not
    /// looked at (a resumed study replaces its source, checked by the caller). `partial` is refused if
    /// another process holds it, replaced if `options.replace`, else refused when it exists.
    pub fn create_beside(
        target: &Path,
        partial: &Path,
        run: &RunInfo,
        options: WriterOptions,
    ) -> Result<Self, RecordError> {
        let io = |p: &Path| {
            let p = p.to_path_buf();
            move |source| RecordError::Io { path: p, source }
        };
        match super::target::found(partial)? {
            super::target::Found::Nothing => {}
            super::target::Found::Special(what) => {
                return Err(RecordError::NotRegular { path: partial.to_path_buf(), what });
            }
            super::target::Found::Regular | super::target::Found::Symlink => {
                super::target::refuse_locked(partial)?;
                if !options.replace {
                    return Err(RecordError::Exists { path: partial.to_path_buf(), partial: true });
                }
                std::fs::remove_file(partial).map_err(io(partial))?;
            }
        }
        let file =
            std::fs::OpenOptions::new().write(true).create_new(true).open(partial).map_err(|source| {
                if source.kind() == std::io::ErrorKind::AlreadyExists {
                    RecordError::Exists { path: partial.to_path_buf(), partial: true }
                } else {
                    RecordError::Io { path: partial.to_path_buf(), source }
                }
            })?;
        // The lock of this writer: held while `file` (and every descriptor of it) stays open.
        if !super::target::lock(&file).map_err(io(partial))? {
            let pid = super::target::lock_holder(partial)?.unwrap_or(0);
            return Err(RecordError::Locked { path: partial.to_path_buf(), pid });
        }
        let sync = file.try_clone().map_err(io(partial))?;
        let mut w = Self::new(BufWriter::new(file), partial, run, options)?;
        w.flush()?;
        sync.sync_all().map_err(io(partial))?;
        w.lifecycle =
            Some(Lifecycle { file: sync, partial: partial.to_path_buf(), target: target.to_path_buf() });
        Ok(w)
    }

    /// Abandon the file: close it without an end record and delete it (a failed resume's new output,
    /// whose source stays as it was). Files not from [`Writer::create`] are only closed.
    pub fn discard(mut self) -> Result<(), RecordError> {
        if let Some(l) = self.lifecycle.take() {
            // deleted while still open (and locked), so no other process can take it over in between
            std::fs::remove_file(&l.partial)
                .map_err(|source| RecordError::Io { path: l.partial.clone(), source })?;
            drop(self);
            drop(l);
        }
        Ok(())
    }

    /// Finish the file: close the last chunk, write the end record, the summary section and
    /// footer, flush and fsync, and rename `FILE.partial` to `FILE` (files from [`Writer::create`]).
    pub fn finish(mut self) -> Result<WriteSummary, RecordError> {
        let path = self.path.clone();
        let lifecycle = self.lifecycle.take();
        let (buffered, summary) = self.finish_into_inner()?;
        // the file stays open (and so locked, see `create`) until it has been renamed into place
        let mut file = buffered
            .into_inner()
            .map_err(|e| RecordError::Io { path: path.clone(), source: e.into_error() })?;
        file.flush().map_err(|source| RecordError::Io { path: path.clone(), source })?;
        if let Some(l) = lifecycle {
            l.file.sync_all().map_err(|source| RecordError::Io { path: l.partial.clone(), source })?;
            // what the target names may have changed while the recording ran (a FIFO put there): a rename
            // never replaces anything but a regular file or a symbolic link
            super::target::check_replaceable(&l.target, true, false)?;
            std::fs::rename(&l.partial, &l.target)
                .map_err(|source| RecordError::Io { path: l.target.clone(), source })?;
            // make the rename itself durable
            if let Some(dir) = l.target.parent().filter(|d| !d.as_os_str().is_empty())
                && let Ok(d) = File::open(dir)
            {
                let _ = d.sync_all();
            }
        }
        Ok(summary)
    }

    /// fsync what has been flushed (no-op for sinks without a file).
    pub fn sync(&mut self) -> Result<(), RecordError> {
        self.flush()?;
        if let Some(l) = &self.lifecycle {
            l.file.sync_data().map_err(|source| RecordError::Io { path: l.partial.clone(), source })?;
        }
        Ok(())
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
        let mut metadata = BTreeMap::from([
            ("software_version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
            ("schema_version".to_owned(), SCHEMA_VERSION.to_owned()),
            ("command_line".to_owned(), run.command_line.clone()),
            ("config_toml".to_owned(), run.config_toml.clone()),
        ]);
        if let Some(p) = &run.preset {
            metadata.insert("preset".to_owned(), p.clone());
        }
        if let Some(p) = &run.plan_json {
            metadata.insert("plan".to_owned(), p.clone());
        }
        if let Some(p) = &run.plan_digest {
            metadata.insert("plan_digest".to_owned(), p.clone());
        }
        if let Some(p) = &run.shard_json {
            metadata.insert("shard".to_owned(), p.clone());
        }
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
            last_log_time_ns: BTreeMap::new(),
            sweep_slot: run.case_slots,
            sequence: 0,
            message_count: 0,
            interrupt: Arc::new(AtomicBool::new(false)),
            lifecycle: None,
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
        let (key, log_time_ns) = self.log_time_for(msg)?;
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
        self.last_log_time_ns.insert(key, log_time_ns);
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

    /// Copy a message read from another recording (resume, merge) unchanged: same topic, JSON bytes
    /// and log_time. The message's case must have been announced (its `/case` copied first).
    pub fn write_raw(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        case_id: Option<u32>,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let key = match case_id {
            Some(id) => {
                if topic != super::CaseInfo::TOPIC && !self.last_log_time_ns.contains_key(&u64::from(id)) {
                    return Err(RecordError::UnknownCase { topic: "copied message", case_id: id });
                }
                u64::from(id)
            }
            None => SWEEP_KEY,
        };
        let channel_id = *self
            .channel_ids
            .get(topic)
            .ok_or_else(|| RecordError::UnknownTopic { topic: topic.to_owned() })?;
        let sequence = self.sequence.wrapping_add(1);
        let header = MessageHeader { channel_id, sequence, log_time: log_time_ns, publish_time: log_time_ns };
        let path = &self.path;
        let mcap = self.mcap.as_mut().ok_or_else(|| RecordError::Finished { path: path.clone() })?;
        mcap.write_to_known_channel(&header, data)
            .map_err(|source| RecordError::Mcap { path: path.clone(), source })?;
        self.sequence = sequence;
        self.message_count += 1;
        let last = self.last_log_time_ns.entry(key).or_insert(log_time_ns);
        *last = (*last).max(log_time_ns);
        self.bytes_in_chunk += data.len() as u64 + MESSAGE_RECORD_OVERHEAD_BYTES;
        Ok(())
    }

    /// log_time of `msg` under the convention of the module docs, with the key of its time line (the
    /// case id, or the sweep level).
    fn log_time_for<M: RecordMessage>(&self, msg: &M) -> Result<(u64, u64), RecordError> {
        let (key, slot) = match msg.case_id() {
            None => (SWEEP_KEY, self.sweep_slot),
            Some(case_id) => {
                let key = u64::from(case_id);
                if M::TOPIC != CaseInfo::TOPIC && !self.last_log_time_ns.contains_key(&key) {
                    return Err(RecordError::UnknownCase { topic: M::TOPIC, case_id });
                }
                (key, key)
            }
        };
        let base = slot.saturating_mul(CASE_WINDOW_NS);
        let last = self.last_log_time_ns.get(&key).copied();
        let candidate = match (msg.time_s(), msg.case_id()) {
            (Some(t_s), Some(_)) => base.saturating_add(time_in_window_ns(t_s)),
            _ => last.map_or(base, |t| t.saturating_add(1)),
        };
        let log_time = match last {
            None => candidate,
            Some(t) => candidate.max(t.saturating_add(1)),
        };
        Ok((key, log_time))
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
