//! Streaming reader of gearsfd recordings: bounded memory for a file of any size.
//!
//! [`super::Reader`] holds the whole file in memory. [`RecordingStream`] reads it from disk record by
//! record instead and holds at most one record (one chunk, ≈ 1 MiB for the gearsfd writer) plus the
//! messages of the chunk being handed out. It frames the records itself (MCAP spec: opcode, u64 length,
//! body; <https://mcap.dev/spec>), parses each body with `mcap::parse_record`, and decodes chunks with the
//! same bounded, CRC-checked decoder as `Reader`, so on any file, damaged or not, it yields exactly the
//! messages `Reader` holds, in the same order, with equivalent warnings.
//!
//! The scan of the data section ends at the data end record, at the first damaged record, or where the
//! file ends. It tells which ([`ScanStop`]): a file that ends inside a record or before the data end
//! record was cut ([`ScanStop::Truncated`], e.g. a killed producer); bytes that do not parse or a chunk
//! whose CRC does not match are damage ([`ScanStop::Damaged`]). [`RecordingStream::finish`] can also
//! check what follows the data (the summary section, the footer, the closing magic and the end of the
//! file), which `Reader` does not look at in detail ([`TailCheck`]).
//!
//! The `gearsfd` metadata record must come before the first message: the gearsfd writer puts it right
//! after the header. Messages are handed out in file order; grouping them per case is the caller's
//! business (every per-case message carries its `case_id`, see [`RawMessage::case_id`]).

use std::collections::{BTreeMap, VecDeque};
use std::fs::File;
use std::io::{BufReader, ErrorKind, Read};
use std::path::{Path, PathBuf};

use mcap::records::{Record, op};

use super::reader::{ChannelTable, MAX_CHUNK_UNCOMPRESSED_BYTES, decode_chunk, parse_metadata};
use super::{
    END_METADATA_NAME, EndStatus, METADATA_NAME, RawMessage, RecordError, RecordingMetadata,
    SUPPORTED_SCHEMA_VERSIONS,
};

/// Longest record the stream accepts (1 GiB plus a chunk header); the gearsfd writer's are ≈ 1 MiB.
const MAX_RECORD_BYTES: u64 = MAX_CHUNK_UNCOMPRESSED_BYTES + 4096;

/// The length a chunk record carries while it is being written: the MCAP writer puts u64::MAX there and
/// patches it when the chunk closes (mcap 0.26, `write_placeholder_header`; MCAP spec, "Chunk"). A record
/// with exactly this length is a chunk cut by a stopped producer — truncation, in every reader and in
/// `tools/python/gearsfd_mcap.py` alike; any other length above [`MAX_RECORD_BYTES`] is damage.
pub const LENGTH_PLACEHOLDER: u64 = u64::MAX;

/// What a record with the length placeholder is.
fn placeholder_what(offset: u64) -> String {
    format!(
        "the record at offset {offset} is a chunk still being written when the producer stopped (length \
         placeholder)"
    )
}

/// Opcode and length prefix of every record.
const RECORD_PREFIX_BYTES: u64 = 9;

/// Why the scan of the data section ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ScanStop {
    /// The data end record was read at `offset`: the data section is whole.
    DataEnd {
        /// File offset of the data end record.
        offset: u64,
        /// CRC-32 of the data section stored in the data end record (0 = not stored).
        stored_crc: u32,
        /// CRC-32 of the data section as read.
        computed_crc: u32,
    },
    /// The file ends at `offset` inside a record or before the data end record.
    Truncated {
        /// Offset of the record that is incomplete (or of the end of the file).
        offset: u64,
        /// What is missing.
        what: String,
    },
    /// The record at `offset` is damaged (does not parse, impossible length, chunk CRC mismatch).
    Damaged {
        /// Offset of the damaged record.
        offset: u64,
        /// What is wrong.
        what: String,
    },
}

/// What follows the data section: summary section, footer, closing magic (MCAP spec, "Summary Section",
/// "Footer"). Only checked on request ([`RecordingStream::finish`] with `check_tail`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TailCheck {
    /// Not checked (not asked for, or the data section did not end with a data end record).
    NotChecked,
    /// Summary section and footer parse, the footer's offsets and CRC agree with them, the closing magic
    /// follows the footer and the file ends there.
    Intact {
        /// `message_count` of the summary's statistics record, if it has one.
        statistics_message_count: Option<u64>,
    },
    /// The file ends before the closing magic.
    Truncated {
        /// Where the file ends.
        offset: u64,
        /// What is missing.
        what: String,
    },
    /// The summary section or footer is damaged or inconsistent.
    Damaged {
        /// Offset of the problem.
        offset: u64,
        /// What is wrong.
        what: String,
    },
    /// Bytes follow the closing magic (an appended copy of the file, or any appended data).
    TrailingBytes {
        /// Offset just after the closing magic.
        offset: u64,
        /// How many bytes follow it.
        bytes: u64,
    },
}

/// How the scan found its way back after damage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resync {
    /// From the summary section's chunk index.
    ChunkIndex,
    /// By scanning the bytes after the damage for a chunk that parses with a matching CRC.
    Scan,
}

/// Damage the scan skipped (or stopped at).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Skipped {
    /// Offset of the damaged record.
    pub offset: u64,
    /// What is wrong with it.
    pub what: String,
    /// Where the scan went on (the next intact chunk); `None`: it stopped there.
    pub resumed_at: Option<u64>,
    /// How that chunk was found.
    pub how: Option<Resync>,
}

impl Skipped {
    /// The damage and the skip in words (what every reader prints).
    pub fn describe(&self) -> String {
        match (self.resumed_at, self.how) {
            (Some(at), Some(how)) => format!(
                "damaged record at offset {}: {}; skipped {} bytes to the intact chunk at offset {at} (found {})",
                self.offset,
                self.what,
                at - self.offset,
                match how {
                    Resync::ChunkIndex => "through the summary's chunk index",
                    Resync::Scan => "by scanning for the next chunk with a matching CRC",
                }
            ),
            _ => format!("damaged record at offset {}: {}", self.offset, self.what),
        }
    }
}

/// Everything the stream learnt about the file, once read to the end.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamReport {
    /// The MCAP header's library field.
    pub library: String,
    /// The `gearsfd` metadata record (`None` only for a file cut before it).
    pub metadata: Option<RecordingMetadata>,
    /// The producer's end record, if it was read.
    pub end_status: Option<EndStatus>,
    /// `message_count` of the end record, if present.
    pub end_message_count: Option<u64>,
    /// Chunks read completely.
    pub complete_chunks: usize,
    /// Messages handed out (or skipped by `finish`).
    pub messages: u64,
    /// Why the data scan ended.
    pub stop: ScanStop,
    /// The state of the summary section and footer (when checked).
    pub tail: TailCheck,
    /// Whether the file ends with a footer record and the closing magic after a whole data section (what
    /// `Reader` checks; `false` for a cut file).
    pub footer_ok: bool,
    /// Problems met while reading, as [`super::Reader::warnings`] reports them.
    pub warnings: Vec<String>,
    /// Damage in the data section, in file order: each skipped to the next intact chunk, the last one
    /// possibly where the scan stopped (then also in `stop`).
    pub skipped: Vec<Skipped>,
}

/// A gearsfd recording read from disk record by record (see the module docs).
pub struct RecordingStream {
    path: PathBuf,
    file: BufReader<File>,
    file_len: u64,
    offset: u64,
    table: ChannelTable,
    zstd: zstd::bulk::Decompressor<'static>,
    pending: VecDeque<RawMessage>,
    body: Vec<u8>,
    library: String,
    saw_header: bool,
    metadata: Option<RecordingMetadata>,
    end_status: Option<EndStatus>,
    end_message_count: Option<u64>,
    complete_chunks: usize,
    messages: u64,
    crc: Option<crc32fast::Hasher>,
    stop: Option<ScanStop>,
    warnings: Vec<String>,
    skipped: Vec<Skipped>,
    /// The summary's chunk start offsets, read at the first damage.
    chunk_index: Option<Vec<u64>>,
}

impl std::fmt::Debug for RecordingStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingStream")
            .field("path", &self.path)
            .field("offset", &self.offset)
            .field("file_len", &self.file_len)
            .field("complete_chunks", &self.complete_chunks)
            .field("messages", &self.messages)
            .field("stop", &self.stop)
            .finish_non_exhaustive()
    }
}

fn io_error(path: &Path, source: std::io::Error) -> RecordError {
    RecordError::Io { path: path.to_path_buf(), source }
}

/// Read exactly `buf.len()` bytes or as many as the file still has; returns how many.
fn read_up_to(file: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match file.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

impl RecordingStream {
    /// Open the recording at `path`: check the MCAP magic, and read up to the `gearsfd` metadata record
    /// (which checks the producer and the schema version, as [`super::Reader::open`] does).
    pub fn open(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref().to_path_buf();
        let file = File::open(&path).map_err(|e| io_error(&path, e))?;
        let meta = file.metadata().map_err(|e| io_error(&path, e))?;
        if meta.is_dir() {
            return Err(io_error(&path, std::io::Error::new(ErrorKind::IsADirectory, "is a directory")));
        }
        let mut file = BufReader::with_capacity(1 << 20, file);
        let mut magic = [0u8; 8];
        let n = read_up_to(&mut file, &mut magic).map_err(|e| io_error(&path, e))?;
        if n < magic.len() || magic != *mcap::MAGIC {
            return Err(RecordError::NotMcap { path });
        }
        let mut crc = crc32fast::Hasher::new();
        crc.update(&magic);
        let zstd = zstd::bulk::Decompressor::new().map_err(|e| io_error(&path, e))?;
        let mut stream = Self {
            path,
            file,
            file_len: meta.len(),
            offset: magic.len() as u64,
            table: ChannelTable::default(),
            zstd,
            pending: VecDeque::new(),
            body: Vec::new(),
            library: String::new(),
            saw_header: false,
            metadata: None,
            end_status: None,
            end_message_count: None,
            complete_chunks: 0,
            messages: 0,
            crc: Some(crc),
            stop: None,
            warnings: Vec::new(),
            skipped: Vec::new(),
            chunk_index: None,
        };
        let mut metadata_map = None;
        while metadata_map.is_none() && stream.pending.is_empty() && stream.stop.is_none() {
            metadata_map = stream.step()?;
        }
        match metadata_map {
            Some(map) => {
                let meta = parse_metadata(&map, &stream.path)?;
                if !SUPPORTED_SCHEMA_VERSIONS.contains(&meta.schema_version.as_str()) {
                    return Err(RecordError::SchemaVersion {
                        found: meta.schema_version,
                        supported: SUPPORTED_SCHEMA_VERSIONS.iter().map(|s| (*s).to_owned()).collect(),
                    });
                }
                stream.metadata = Some(meta);
            }
            None => {
                // As `Reader`: a file cut or damaged before its metadata record may still be ours (its
                // header says so); anything else without the record is another producer's.
                let damaged = !stream.skipped.is_empty()
                    || !matches!(stream.stop, None | Some(ScanStop::DataEnd { .. }));
                let ours = !stream.saw_header || stream.library.starts_with("gearsfd");
                if !(damaged && ours) {
                    return Err(RecordError::ForeignProducer { path: stream.path, library: stream.library });
                }
            }
        }
        Ok(stream)
    }

    /// Path of the recording.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Size of the file in bytes.
    pub fn file_len(&self) -> u64 {
        self.file_len
    }

    /// Bytes of the file read so far (for progress reports).
    pub fn bytes_read(&self) -> u64 {
        self.offset
    }

    /// The MCAP header's library field.
    pub fn library(&self) -> &str {
        &self.library
    }

    /// The `gearsfd` metadata record; `None` only for a file cut before it.
    pub fn metadata(&self) -> Option<&RecordingMetadata> {
        self.metadata.as_ref()
    }

    /// Complete chunks read so far.
    pub fn complete_chunks(&self) -> usize {
        self.complete_chunks
    }

    /// The next message in file order; `Ok(None)` once the data section is read or the scan stopped at
    /// damage or at the end of a cut file (see [`RecordingStream::finish`]). Errors are I/O errors only.
    pub fn next_message(&mut self) -> Result<Option<RawMessage>, RecordError> {
        loop {
            if let Some(m) = self.pending.pop_front() {
                self.messages += 1;
                return Ok(Some(m));
            }
            if self.stop.is_some() {
                return Ok(None);
            }
            if let Some(map) = self.step()? {
                // A second `gearsfd` record: `Reader` keeps the last one; so does the stream.
                let meta = parse_metadata(&map, &self.path)?;
                self.metadata = Some(meta);
            }
        }
    }

    /// Read the rest of the data section (skipping messages), optionally check the summary section and
    /// footer, and report.
    pub fn finish(mut self, check_tail: bool) -> Result<StreamReport, RecordError> {
        while self.next_message()?.is_some() {}
        let stop = self.stop.clone().unwrap_or(ScanStop::Truncated {
            offset: self.offset,
            what: "scan ended without a reason".into(),
        });
        let tail = match (&stop, check_tail) {
            (ScanStop::DataEnd { .. }, true) => self.check_tail()?,
            _ => TailCheck::NotChecked,
        };
        let footer_ok = match (&stop, &tail) {
            (ScanStop::DataEnd { .. }, TailCheck::NotChecked) => self.footer_parses()?,
            (ScanStop::DataEnd { .. }, TailCheck::Intact { .. }) => true,
            // As `Reader`: only the footer at the end of the file is looked at.
            (ScanStop::DataEnd { .. }, _) => self.footer_parses()?,
            _ => false,
        };
        let n = self.messages;
        let path = self.path.display().to_string();
        let mut warnings = std::mem::take(&mut self.warnings);
        // every skip but one the scan stopped at (that one is the stop's warning below)
        for s in self.skipped.iter().filter(|s| s.resumed_at.is_some()) {
            warnings.push(format!("{path}: {}", s.describe()));
        }
        let damaged = !self.skipped.is_empty()
            | match &stop {
                ScanStop::DataEnd { .. } => {
                    if !footer_ok {
                        warnings.push(format!(
                        "{path}: summary section or footer missing or damaged (truncated after the data); all {n} messages were read"
                    ));
                    }
                    !footer_ok
                }
                ScanStop::Truncated { what, .. } if what == END_OF_FILE => {
                    warnings.push(format!(
                        "{path}: recording ends without a data end record (truncated); read {n} messages"
                    ));
                    true
                }
                ScanStop::Truncated { what, .. } | ScanStop::Damaged { what, .. } => {
                    warnings.push(format!(
                    "{path}: recording is truncated or damaged ({what}); read the {n} messages before the damage"
                ));
                    true
                }
            };
        if self.metadata.is_none() {
            warnings.push(format!("{path}: the `gearsfd` metadata record is missing (file cut before it)"));
        }
        if self.end_status.is_none() && !damaged {
            warnings.push(format!(
                "{path}: no `{END_METADATA_NAME}` record: the producer did not finish the file"
            ));
        }
        Ok(StreamReport {
            library: self.library,
            metadata: self.metadata,
            end_status: self.end_status,
            end_message_count: self.end_message_count,
            complete_chunks: self.complete_chunks,
            messages: self.messages,
            stop,
            tail,
            footer_ok,
            warnings,
            skipped: self.skipped,
        })
    }

    /// Read `n` bytes of the file into `self.body` (and the data-section CRC); `false` if the file ends
    /// first.
    fn read_body(&mut self, n: u64) -> Result<bool, RecordError> {
        let n = usize::try_from(n).map_err(|_| {
            io_error(&self.path, std::io::Error::new(ErrorKind::InvalidData, "record too long"))
        })?;
        self.body.clear();
        self.body.resize(n, 0);
        let got = read_up_to(&mut self.file, &mut self.body).map_err(|e| io_error(&self.path, e))?;
        self.body.truncate(got);
        if let Some(crc) = self.crc.as_mut() {
            crc.update(&self.body);
        }
        Ok(got == n)
    }

    /// Read one top-level record of the data section. Returns the `gearsfd` metadata map when that record
    /// was read; queues messages in `pending`; sets `stop` when the scan ends.
    fn step(&mut self) -> Result<Option<BTreeMap<String, String>>, RecordError> {
        let start = self.offset;
        let mut prefix = [0u8; RECORD_PREFIX_BYTES as usize];
        let got = read_up_to(&mut self.file, &mut prefix).map_err(|e| io_error(&self.path, e))?;
        if got < prefix.len() {
            self.offset += got as u64;
            let what = if got == 0 {
                END_OF_FILE.to_owned()
            } else {
                format!("the file ends inside the prefix of the record at offset {start}")
            };
            self.stop = Some(ScanStop::Truncated { offset: start, what });
            return Ok(None);
        }
        let opcode = prefix[0];
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&prefix[1..]);
        let len = u64::from_le_bytes(len_bytes);
        let left = self.file_len.saturating_sub(start + RECORD_PREFIX_BYTES);
        if opcode == op::DATA_END {
            // The data section CRC covers everything before this record (MCAP spec, "Data End").
            let computed_crc = self.crc.take().map_or(0, crc32fast::Hasher::finalize);
            if len > left {
                self.stop = Some(ScanStop::Truncated {
                    offset: start,
                    what: format!("the data end record at offset {start} is cut"),
                });
                return Ok(None);
            }
            if !self.read_body(len)? {
                self.stop = Some(ScanStop::Truncated {
                    offset: start,
                    what: format!("the data end record at offset {start} is cut"),
                });
                return Ok(None);
            }
            self.offset = start + RECORD_PREFIX_BYTES + len;
            self.stop = Some(match mcap::parse_record(opcode, &self.body) {
                Ok(Record::DataEnd(end)) => {
                    ScanStop::DataEnd { offset: start, stored_crc: end.data_section_crc, computed_crc }
                }
                Ok(_) => ScanStop::Damaged { offset: start, what: "data end record".into() },
                Err(e) => ScanStop::Damaged {
                    offset: start,
                    what: format!("damaged or incomplete record after chunk {}: {e}", self.complete_chunks),
                },
            });
            return Ok(None);
        }
        if let Some(crc) = self.crc.as_mut() {
            crc.update(&prefix);
        }
        if len == LENGTH_PLACEHOLDER {
            // the writer's placeholder, patched when the chunk closes: a producer stopped while writing it
            self.offset = self.file_len;
            self.stop = Some(ScanStop::Truncated { offset: start, what: placeholder_what(start) });
            return Ok(None);
        }
        if len > MAX_RECORD_BYTES {
            let what = format!(
                "damaged or incomplete record after chunk {}: record at offset {start} declares {len} bytes",
                self.complete_chunks
            );
            self.damaged(start, what)?;
            return Ok(None);
        }
        if len > left {
            self.stop = Some(ScanStop::Truncated {
                offset: start,
                what: format!(
                    "damaged or incomplete record after chunk {}: the record at offset {start} declares {len} bytes, the file has {left} more",
                    self.complete_chunks
                ),
            });
            return Ok(None);
        }
        if !self.read_body(len)? {
            self.stop = Some(ScanStop::Truncated {
                offset: start,
                what: format!("the file ends inside the record at offset {start}"),
            });
            return Ok(None);
        }
        self.offset = start + RECORD_PREFIX_BYTES + len;
        let body = std::mem::take(&mut self.body);
        let result = self.take_record(start, opcode, &body);
        self.body = body;
        result
    }

    fn take_record(
        &mut self,
        start: u64,
        opcode: u8,
        body: &[u8],
    ) -> Result<Option<BTreeMap<String, String>>, RecordError> {
        let record = match mcap::parse_record(opcode, body) {
            Ok(r) => r,
            Err(e) => {
                let what = format!("damaged or incomplete record after chunk {}: {e}", self.complete_chunks);
                self.damaged(start, what)?;
                return Ok(None);
            }
        };
        if self.table.take(&record) {
            return Ok(None);
        }
        match record {
            Record::Header(header) => {
                self.saw_header = true;
                self.library = header.library;
            }
            Record::Metadata(meta) if meta.name == METADATA_NAME => return Ok(Some(meta.metadata)),
            Record::Metadata(meta) if meta.name == END_METADATA_NAME => {
                self.end_message_count = meta.metadata.get("message_count").and_then(|c| c.parse().ok());
                self.end_status = match meta.metadata.get("status").map(String::as_str) {
                    Some("complete") => Some(EndStatus::Complete),
                    Some("interrupted") => Some(EndStatus::Interrupted),
                    other => {
                        self.warnings.push(format!("unknown end status {other:?}"));
                        None
                    }
                };
            }
            Record::Message { header, data } => match self.table.message(&header, &data) {
                Ok(m) => self.pending.push_back(m),
                Err(e) => self.damaged(start, e)?,
            },
            Record::Chunk { header, data } => {
                let decoded = match chunk_fills(&header, body.len()) {
                    Err(e) => Err(e),
                    Ok(()) => decode_chunk(header, &data, &mut self.table, &mut self.zstd),
                };
                match decoded {
                    Ok(msgs) => {
                        self.pending.extend(msgs);
                        self.complete_chunks += 1;
                    }
                    Err(e) => {
                        self.damaged(start, format!("chunk {} is damaged: {e}", self.complete_chunks))?
                    }
                }
            }
            _ => {}
        }
        Ok(None)
    }

    /// Damage in the data section at `offset`: note it, and go on from the next intact chunk after it — the
    /// first of the summary's chunk index that is whole (when the summary section parses), else the first
    /// offset where a chunk record frames, parses, fills its record and decompresses with a matching CRC —
    /// or, when there is none, end the scan there ([`ScanStop::Damaged`]). Every skip is in
    /// [`StreamReport::skipped`]; a file with one is damage whatever follows.
    fn damaged(&mut self, offset: u64, what: String) -> Result<(), RecordError> {
        let resume = self.resync_after(offset)?;
        self.skipped.push(Skipped {
            offset,
            what: what.clone(),
            resumed_at: resume.map(|(at, _)| at),
            how: resume.map(|(_, h)| h),
        });
        match resume {
            Some((at, _)) => {
                use std::io::{Seek, SeekFrom};
                self.file.seek(SeekFrom::Start(at)).map_err(|e| io_error(&self.path, e))?;
                self.offset = at;
                // the data section's CRC cannot be checked any more
                self.crc = None;
            }
            None => self.stop = Some(ScanStop::Damaged { offset, what }),
        }
        Ok(())
    }

    /// The next intact chunk after `offset` and how it was found.
    fn resync_after(&mut self, offset: u64) -> Result<Option<(u64, Resync)>, RecordError> {
        if self.chunk_index.is_none() {
            self.chunk_index = Some(self.read_chunk_index()?);
        }
        let indexed: Vec<u64> =
            self.chunk_index.iter().flatten().copied().filter(|&at| at > offset).collect();
        for at in indexed {
            if self.chunk_at(at)? {
                return Ok(Some((at, Resync::ChunkIndex)));
            }
        }
        // scan the bytes after the damage for a chunk record, a window at a time
        const WINDOW: u64 = 1 << 20;
        let mut from = offset + 1;
        while from + RECORD_PREFIX_BYTES <= self.file_len {
            let buf = read_at(&self.path, from, WINDOW + RECORD_PREFIX_BYTES)?;
            let last = buf.len().saturating_sub(RECORD_PREFIX_BYTES as usize - 1).min(WINDOW as usize);
            for i in 0..last {
                if buf[i] != op::CHUNK {
                    continue;
                }
                let mut len_bytes = [0u8; 8];
                len_bytes.copy_from_slice(&buf[i + 1..i + RECORD_PREFIX_BYTES as usize]);
                let len = u64::from_le_bytes(len_bytes);
                let at = from + i as u64;
                if len <= MAX_RECORD_BYTES
                    && at + RECORD_PREFIX_BYTES + len <= self.file_len
                    && self.chunk_at(at)?
                {
                    return Ok(Some((at, Resync::Scan)));
                }
            }
            from += WINDOW;
        }
        Ok(None)
    }

    /// Whether a whole, intact chunk record starts at `at` (checked on a copy of the channel table).
    fn chunk_at(&mut self, at: u64) -> Result<bool, RecordError> {
        let prefix = read_at(&self.path, at, RECORD_PREFIX_BYTES)?;
        if prefix.len() < RECORD_PREFIX_BYTES as usize || prefix[0] != op::CHUNK {
            return Ok(false);
        }
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&prefix[1..]);
        let len = u64::from_le_bytes(len_bytes);
        if len > MAX_RECORD_BYTES || at + RECORD_PREFIX_BYTES + len > self.file_len {
            return Ok(false);
        }
        let body = read_at(&self.path, at + RECORD_PREFIX_BYTES, len)?;
        let Ok(Record::Chunk { header, data }) = mcap::parse_record(op::CHUNK, &body) else {
            return Ok(false);
        };
        if chunk_fills(&header, body.len()).is_err() {
            return Ok(false);
        }
        let mut table = self.table.clone();
        Ok(decode_chunk(header, &data, &mut table, &mut self.zstd).is_ok())
    }

    /// The chunk start offsets of the summary's chunk index records, if the footer and the summary section
    /// parse (MCAP spec, "Footer", "Chunk Index"); empty otherwise.
    fn read_chunk_index(&mut self) -> Result<Vec<u64>, RecordError> {
        let tail_len = RECORD_PREFIX_BYTES + FOOTER_BODY_BYTES + 8;
        if self.file_len < 8 + tail_len {
            return Ok(Vec::new());
        }
        let tail = read_at(&self.path, self.file_len - tail_len, tail_len)?;
        let footer_at = self.file_len - tail_len;
        let summary_start = match mcap::parse_record(
            op::FOOTER,
            tail.get(RECORD_PREFIX_BYTES as usize..tail.len() - 8).unwrap_or_default(),
        ) {
            Ok(Record::Footer(f))
                if tail[0] == op::FOOTER && f.summary_start != 0 && f.summary_start < footer_at =>
            {
                f.summary_start
            }
            _ => return Ok(Vec::new()),
        };
        let summary = read_at(&self.path, summary_start, footer_at - summary_start)?;
        let mut starts = Vec::new();
        let mut rest: &[u8] = &summary;
        while let Some((&opcode, after)) = rest.split_first() {
            let Some((len_bytes, body)) = after.split_first_chunk::<8>() else { return Ok(Vec::new()) };
            let Some(len) = usize::try_from(u64::from_le_bytes(*len_bytes)).ok().filter(|&l| l <= body.len())
            else {
                return Ok(Vec::new());
            };
            if opcode == op::CHUNK_INDEX {
                match mcap::parse_record(opcode, &body[..len]) {
                    Ok(Record::ChunkIndex(ix)) => starts.push(ix.chunk_start_offset),
                    _ => return Ok(Vec::new()),
                }
            }
            rest = &body[len..];
        }
        starts.sort_unstable();
        Ok(starts)
    }

    /// Whether the last bytes of the file are a footer record and the closing magic (what
    /// `mcap::read::footer` checks for `Reader`).
    fn footer_parses(&mut self) -> Result<bool, RecordError> {
        let tail_len = RECORD_PREFIX_BYTES + FOOTER_BODY_BYTES + 8;
        if self.file_len < 8 + tail_len {
            return Ok(false);
        }
        let tail = read_at(&self.path, self.file_len - tail_len, tail_len)?;
        let Some((footer, magic)) = tail.split_last_chunk::<8>() else { return Ok(false) };
        Ok(*magic == *mcap::MAGIC
            && footer.len() as u64 == RECORD_PREFIX_BYTES + FOOTER_BODY_BYTES
            && mcap::parse_record(op::FOOTER, &footer[RECORD_PREFIX_BYTES as usize..]).is_ok())
    }

    /// Check the summary section, footer, closing magic and end of file after the data end record.
    fn check_tail(&mut self) -> Result<TailCheck, RecordError> {
        let summary_start = self.offset;
        let mut summary_crc = crc32fast::Hasher::new();
        let mut first_summary_offset: Option<u64> = None;
        let mut stats_count = None;
        let mut offset = summary_start;
        loop {
            let mut prefix = [0u8; RECORD_PREFIX_BYTES as usize];
            let got = read_up_to(&mut self.file, &mut prefix).map_err(|e| io_error(&self.path, e))?;
            if got < prefix.len() {
                return Ok(TailCheck::Truncated {
                    offset: offset + got as u64,
                    what: "the file ends before the footer record".into(),
                });
            }
            let opcode = prefix[0];
            let mut len_bytes = [0u8; 8];
            len_bytes.copy_from_slice(&prefix[1..]);
            let len = u64::from_le_bytes(len_bytes);
            let left = self.file_len.saturating_sub(offset + RECORD_PREFIX_BYTES);
            if len > left {
                return Ok(TailCheck::Truncated {
                    offset,
                    what: format!(
                        "the summary record at offset {offset} declares {len} bytes, the file has {left} more"
                    ),
                });
            }
            if len > MAX_RECORD_BYTES {
                return Ok(TailCheck::Damaged { offset, what: format!("record of {len} bytes") });
            }
            summary_crc.update(&prefix);
            if !self.read_body(len)? {
                return Ok(TailCheck::Truncated { offset, what: "cut summary record".into() });
            }
            let record = match mcap::parse_record(opcode, &self.body) {
                Ok(r) => r,
                Err(e) => return Ok(TailCheck::Damaged { offset, what: format!("summary record: {e}") }),
            };
            match record {
                Record::Footer(footer) => {
                    let body_16 = self.body.get(..16).unwrap_or_default();
                    summary_crc.update(body_16);
                    let expected_start = if offset == summary_start { 0 } else { summary_start };
                    if footer.summary_start != expected_start {
                        return Ok(TailCheck::Damaged {
                            offset,
                            what: format!(
                                "footer summary_start is {}, the summary section starts at {expected_start}",
                                footer.summary_start
                            ),
                        });
                    }
                    let expected_offsets = first_summary_offset.unwrap_or(0);
                    if footer.summary_offset_start != expected_offsets {
                        return Ok(TailCheck::Damaged {
                            offset,
                            what: format!(
                                "footer summary_offset_start is {}, expected {expected_offsets}",
                                footer.summary_offset_start
                            ),
                        });
                    }
                    let computed = summary_crc.finalize();
                    if footer.summary_crc != 0 && footer.summary_start != 0 && footer.summary_crc != computed
                    {
                        return Ok(TailCheck::Damaged {
                            offset,
                            what: format!(
                                "summary CRC {computed:08x} does not match the footer's {:08x}",
                                footer.summary_crc
                            ),
                        });
                    }
                    let magic_at = offset + RECORD_PREFIX_BYTES + len;
                    let mut magic = [0u8; 8];
                    let got = read_up_to(&mut self.file, &mut magic).map_err(|e| io_error(&self.path, e))?;
                    if got < magic.len() {
                        return Ok(TailCheck::Truncated {
                            offset: magic_at + got as u64,
                            what: "the file ends inside the closing magic".into(),
                        });
                    }
                    if magic != *mcap::MAGIC {
                        return Ok(TailCheck::Damaged {
                            offset: magic_at,
                            what: "the closing magic is wrong".into(),
                        });
                    }
                    let end = magic_at + 8;
                    return Ok(if self.file_len > end {
                        TailCheck::TrailingBytes { offset: end, bytes: self.file_len - end }
                    } else {
                        TailCheck::Intact { statistics_message_count: stats_count }
                    });
                }
                Record::Statistics(s) => stats_count = Some(s.message_count),
                Record::SummaryOffset(_) => {
                    first_summary_offset.get_or_insert(offset);
                }
                Record::Schema { .. }
                | Record::Channel(_)
                | Record::ChunkIndex(_)
                | Record::AttachmentIndex(_)
                | Record::MetadataIndex(_) => {}
                other => {
                    return Ok(TailCheck::Damaged {
                        offset,
                        what: format!(
                            "unexpected record (opcode {:#04x}) in the summary section",
                            other.opcode()
                        ),
                    });
                }
            }
            summary_crc.update(&self.body);
            offset += RECORD_PREFIX_BYTES + len;
        }
    }
}

/// A chunk record's fields must fill its record: message start and end time, uncompressed size (u64),
/// uncompressed CRC (u32), compression (u32 length + bytes) and records (u64 length + bytes) (MCAP spec,
/// "Chunk"). Bytes left over (a zeroed body parses as an empty chunk) are damage.
fn chunk_fills(header: &mcap::records::ChunkHeader, record_len: usize) -> Result<(), String> {
    let fields = 8 + 8 + 8 + 4 + 4 + header.compression.len() as u64 + 8 + header.compressed_size;
    if fields == record_len as u64 {
        Ok(())
    } else {
        Err(format!("its fields take {fields} of the {record_len} bytes its record declares"))
    }
}

/// Marker of a scan that ended exactly at a record boundary at the end of the file.
const END_OF_FILE: &str = "the file ends before the data end record";

/// Size of the footer record's body: summary_start, summary_offset_start (u64), summary_crc (u32).
const FOOTER_BODY_BYTES: u64 = 20;

fn read_at(path: &Path, offset: u64, len: u64) -> Result<Vec<u8>, RecordError> {
    use std::io::{Seek, SeekFrom};
    let mut f = File::open(path).map_err(|e| io_error(path, e))?;
    f.seek(SeekFrom::Start(offset)).map_err(|e| io_error(path, e))?;
    let mut buf = vec![0u8; usize::try_from(len).unwrap_or(0)];
    let got = read_up_to(&mut f, &mut buf).map_err(|e| io_error(path, e))?;
    buf.truncate(got);
    Ok(buf)
}
