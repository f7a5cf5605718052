//! Reader of gearsfd recordings, tolerant of truncated files.
//!
//! The whole file is read into memory and scanned record by record with the mcap crate's linear
//! reader (no summary or index needed). Chunks are decoded one at a time and accepted whole; the
//! scan stops at the first damaged or incomplete record and leaves a warning. So a file cut at
//! any byte offset (a killed producer) reads back every message of its complete chunks.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::Record;

use super::messages::{
    CaseInfo, CaseSummary, FloquetResult, LyapunovResult, PoincareSet, RecordMessage, SfdPressure,
    StateBlock, StateRow, SweepResult,
};
use super::{
    END_METADATA_NAME, EndStatus, METADATA_NAME, RecordError, RecordingMetadata, SUPPORTED_SCHEMA_VERSIONS,
};

/// Largest uncompressed chunk the reader accepts (1 GiB); the writer's chunks are ~1 MiB.
pub(super) const MAX_CHUNK_UNCOMPRESSED_BYTES: u64 = 1 << 30;

/// One message as stored: topic, schema name, timing and JSON bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawMessage {
    /// Topic of the channel.
    pub topic: String,
    /// Schema name of the channel (empty if the channel has no schema).
    pub schema_name: String,
    /// MCAP sequence number.
    pub sequence: u32,
    /// log_time in ns (see the module docs of `record` for the convention).
    pub log_time_ns: u64,
    /// The message's top-level `case_id`, if it has one (indexed once when the file is read).
    pub case_id: Option<u32>,
    /// The JSON message.
    pub data: Vec<u8>,
}

/// A case's state history, all `/state` blocks concatenated in file order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StateHistory {
    /// Time of each sample in s (t0_s + i·dt_s of its block).
    pub t_s: Vec<f64>,
    /// Physical states, ordered as [`super::STATE_NAMES`].
    pub rows: Vec<StateRow>,
}

/// A gearsfd recording opened for reading.
#[derive(Debug)]
pub struct Reader {
    path: PathBuf,
    library: String,
    metadata: Option<RecordingMetadata>,
    end_status: Option<EndStatus>,
    messages: Vec<RawMessage>,
    warnings: Vec<String>,
}

#[derive(Debug, Default, Clone)]
pub(super) struct ChannelTable {
    schemas: BTreeMap<u16, String>,
    channels: BTreeMap<u16, (String, u16)>,
}

impl ChannelTable {
    pub(super) fn message(
        &self,
        header: &mcap::records::MessageHeader,
        data: &[u8],
    ) -> Result<RawMessage, String> {
        let (topic, schema_id) = self.channels.get(&header.channel_id).ok_or_else(|| {
            format!("message #{} on unknown channel {}", header.sequence, header.channel_id)
        })?;
        Ok(RawMessage {
            topic: topic.clone(),
            schema_name: self.schemas.get(schema_id).cloned().unwrap_or_default(),
            sequence: header.sequence,
            log_time_ns: header.log_time,
            case_id: peek_case_id(data),
            data: data.to_vec(),
        })
    }

    /// Take a schema or channel record; `false` if the record is neither.
    pub(super) fn take(&mut self, record: &Record<'_>) -> bool {
        match record {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name.clone());
                true
            }
            Record::Channel(channel) => {
                self.channels.insert(channel.id, (channel.topic.clone(), channel.schema_id));
                true
            }
            _ => false,
        }
    }
}

impl Reader {
    /// Open the recording at `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let bytes =
            std::fs::read(path).map_err(|source| RecordError::Io { path: path.to_path_buf(), source })?;
        Self::from_bytes(&bytes, path)
    }

    /// A reader over messages another reader has already read and checked (the validated stream of the
    /// tools: `gearsfd-replay` reads through it), in file order, with that reader's problems as warnings.
    pub fn from_parts(
        path: impl AsRef<Path>,
        library: String,
        metadata: Option<RecordingMetadata>,
        end_status: Option<EndStatus>,
        messages: Vec<RawMessage>,
        warnings: Vec<String>,
    ) -> Self {
        Self { path: path.as_ref().to_path_buf(), library, metadata, end_status, messages, warnings }
    }

    /// Read a recording held in memory (`path` only labels errors and warnings).
    pub fn from_bytes(bytes: &[u8], path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref().to_path_buf();
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(RecordError::NotMcap { path });
        }
        let mut reader = Reader {
            path,
            library: String::new(),
            metadata: None,
            end_status: None,
            messages: Vec::new(),
            warnings: Vec::new(),
        };
        let mut table = ChannelTable::default();
        let mut metadata_map: Option<BTreeMap<String, String>> = None;
        let mut saw_header = false;
        let mut data_end = false;
        let mut damage: Option<String> = None;

        let records =
            mcap::read::LinearReader::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
                .map_err(|_| RecordError::NotMcap { path: reader.path.clone() })?;
        let mut zstd = zstd::bulk::Decompressor::new()
            .map_err(|source| RecordError::Io { path: reader.path.clone(), source })?;
        let mut chunk_index = 0usize;
        for record in records {
            let record = match record {
                Ok(record) => record,
                Err(e) => {
                    damage = Some(format!("damaged or incomplete record after chunk {chunk_index}: {e}"));
                    break;
                }
            };
            if table.take(&record) {
                continue;
            }
            match record {
                Record::Header(header) => {
                    saw_header = true;
                    reader.library = header.library;
                }
                Record::Metadata(meta) if meta.name == METADATA_NAME => {
                    metadata_map = Some(meta.metadata);
                }
                Record::Metadata(meta) if meta.name == END_METADATA_NAME => {
                    reader.end_status = match meta.metadata.get("status").map(String::as_str) {
                        Some("complete") => Some(EndStatus::Complete),
                        Some("interrupted") => Some(EndStatus::Interrupted),
                        other => {
                            reader.warnings.push(format!("unknown end status {other:?}"));
                            None
                        }
                    };
                }
                Record::Message { header, data } => match table.message(&header, &data) {
                    Ok(m) => reader.messages.push(m),
                    Err(e) => {
                        damage = Some(e);
                        break;
                    }
                },
                Record::Chunk { header, data } => {
                    // Decode the whole chunk before accepting any of its messages.
                    match decode_chunk(header, &data, &mut table, &mut zstd) {
                        Ok(mut msgs) => reader.messages.append(&mut msgs),
                        Err(e) => {
                            damage = Some(format!("chunk {chunk_index} is damaged: {e}"));
                            break;
                        }
                    }
                    chunk_index += 1;
                }
                Record::DataEnd(_) => {
                    data_end = true;
                    break;
                }
                _ => {}
            }
        }

        let n = reader.messages.len();
        match (&damage, data_end) {
            (Some(what), _) => reader.warnings.push(format!(
                "{}: recording is truncated or damaged ({what}); read the {n} messages before the damage",
                reader.path.display()
            )),
            (None, false) => reader.warnings.push(format!(
                "{}: recording ends without a data end record (truncated); read {n} messages",
                reader.path.display()
            )),
            (None, true) => {
                if mcap::read::footer(bytes).is_err() {
                    reader.warnings.push(format!(
                        "{}: summary section or footer missing or damaged (truncated after the data); all {n} messages were read",
                        reader.path.display()
                    ));
                }
            }
        }
        let damaged = !reader.warnings.is_empty();

        match metadata_map {
            Some(map) => {
                let meta = parse_metadata(&map, &reader.path)?;
                if !SUPPORTED_SCHEMA_VERSIONS.contains(&meta.schema_version.as_str()) {
                    return Err(RecordError::SchemaVersion {
                        found: meta.schema_version,
                        supported: SUPPORTED_SCHEMA_VERSIONS.iter().map(|s| (*s).to_owned()).collect(),
                    });
                }
                reader.metadata = Some(meta);
            }
            None => {
                // A file cut before its metadata record may still be ours (the header says so);
                // anything else without the record is another producer's.
                let ours = !saw_header || reader.library.starts_with("gearsfd");
                if !(damaged && ours) {
                    return Err(RecordError::ForeignProducer { path: reader.path, library: reader.library });
                }
                reader.warnings.push(format!(
                    "{}: the `gearsfd` metadata record is missing (file cut before it)",
                    reader.path.display()
                ));
            }
        }
        if reader.end_status.is_none() && !damaged {
            reader.warnings.push(format!(
                "{}: no `{END_METADATA_NAME}` record: the producer did not finish the file",
                reader.path.display()
            ));
        }
        Ok(reader)
    }

    /// Path (or label) of the recording.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The `gearsfd` metadata record; `None` only for a file cut before it (see
    /// [`Reader::warnings`]).
    pub fn metadata(&self) -> Option<&RecordingMetadata> {
        self.metadata.as_ref()
    }

    /// The full resolved run configuration (TOML text), if the metadata record was read.
    pub fn config_toml(&self) -> Option<&str> {
        self.metadata.as_ref().map(|m| m.config_toml.as_str())
    }

    /// How the producer ended the file; `None` if it did not (killed, or truncated file).
    pub fn end_status(&self) -> Option<EndStatus> {
        self.end_status
    }

    /// The MCAP header's library field.
    pub fn library(&self) -> &str {
        &self.library
    }

    /// Problems met while reading (truncation, damage, unfinished file). Empty for a complete,
    /// cleanly finished recording.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Number of messages read.
    pub fn message_count(&self) -> usize {
        self.messages.len()
    }

    /// Message count per topic.
    pub fn topic_counts(&self) -> BTreeMap<&str, usize> {
        let mut counts = BTreeMap::new();
        for m in &self.messages {
            *counts.entry(m.topic.as_str()).or_insert(0) += 1;
        }
        counts
    }

    /// All messages in file order.
    pub fn all_messages(&self) -> &[RawMessage] {
        &self.messages
    }

    /// The raw messages of one topic, in file order.
    pub fn messages<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a RawMessage> + 'a {
        self.messages.iter().filter(move |m| m.topic == topic)
    }

    /// Every message of type `M`, decoded, in file order.
    pub fn read_all<M: RecordMessage>(&self) -> Result<Vec<M>, RecordError> {
        self.messages(M::TOPIC).map(decode::<M>).collect()
    }

    /// Messages of type `M` belonging to `case_id`, in file order.
    pub fn read_case<M: RecordMessage>(&self, case_id: u32) -> Result<Vec<M>, RecordError> {
        self.messages(M::TOPIC).filter(|raw| raw.case_id == Some(case_id)).map(decode::<M>).collect()
    }

    /// The `/case` messages, in file order.
    pub fn cases(&self) -> Result<Vec<CaseInfo>, RecordError> {
        self.read_all()
    }

    /// The `/case` message of `case_id`.
    pub fn case(&self, case_id: u32) -> Result<Option<CaseInfo>, RecordError> {
        Ok(self.read_case::<CaseInfo>(case_id)?.into_iter().next())
    }

    /// The `/state` blocks of a case.
    pub fn states(&self, case_id: u32) -> Result<Vec<StateBlock>, RecordError> {
        self.read_case(case_id)
    }

    /// A case's state history, blocks concatenated.
    pub fn state_history(&self, case_id: u32) -> Result<StateHistory, RecordError> {
        let mut history = StateHistory::default();
        for block in self.states(case_id)? {
            for (i, row) in block.rows.iter().enumerate() {
                history.t_s.push(block.t0_s + i as f64 * block.dt_s);
                history.rows.push(*row);
            }
        }
        Ok(history)
    }

    /// The Poincaré points of a case.
    pub fn poincare(&self, case_id: u32) -> Result<Option<PoincareSet>, RecordError> {
        Ok(self.read_case::<PoincareSet>(case_id)?.into_iter().last())
    }

    /// The SFD pressure fields of a case (both dampers, file order).
    pub fn sfd_pressure(&self, case_id: u32) -> Result<Vec<SfdPressure>, RecordError> {
        self.read_case(case_id)
    }

    /// The Floquet result of a case.
    pub fn floquet(&self, case_id: u32) -> Result<Option<FloquetResult>, RecordError> {
        Ok(self.read_case::<FloquetResult>(case_id)?.into_iter().last())
    }

    /// The Lyapunov result of a case.
    pub fn lyapunov(&self, case_id: u32) -> Result<Option<LyapunovResult>, RecordError> {
        Ok(self.read_case::<LyapunovResult>(case_id)?.into_iter().last())
    }

    /// The summary of a case.
    pub fn summary(&self, case_id: u32) -> Result<Option<CaseSummary>, RecordError> {
        Ok(self.read_case::<CaseSummary>(case_id)?.into_iter().last())
    }

    /// The `/sweep` messages.
    pub fn sweeps(&self) -> Result<Vec<SweepResult>, RecordError> {
        self.read_all()
    }

    /// All `/map` messages (v3), in file order.
    pub fn maps(&self) -> Result<Vec<super::MapResult>, RecordError> {
        self.read_all()
    }

    /// All `/modes` messages (v4), in file order.
    pub fn modes(&self) -> Result<Vec<super::ModesResult>, RecordError> {
        self.read_all()
    }
}

/// Decode one raw message as `M`, checking its schema name.
pub fn decode<M: RecordMessage>(raw: &RawMessage) -> Result<M, RecordError> {
    if raw.schema_name != M::SCHEMA_NAME {
        return Err(RecordError::WrongSchema {
            topic: raw.topic.clone(),
            found: raw.schema_name.clone(),
            expected: M::SCHEMA_NAME,
        });
    }
    serde_json::from_slice(&raw.data).map_err(|source| RecordError::Decode {
        topic: raw.topic.clone(),
        sequence: raw.sequence,
        log_time_ns: raw.log_time_ns,
        source,
    })
}

/// The top-level `case_id` of a JSON message without decoding the rest. Fast path for the
/// layout gearsfd writes (`{"case_id":N,` first); any other layout is scanned by serde, which
/// skips the other fields without converting their numbers.
fn peek_case_id(data: &[u8]) -> Option<u32> {
    const PREFIX: &[u8] = br#"{"case_id":"#;
    if let Some(rest) = data.strip_prefix(PREFIX) {
        let digits = rest.iter().take_while(|b| b.is_ascii_digit()).count();
        if digits > 0 && rest.get(digits).is_some_and(|&b| b == b',' || b == b'}') {
            // digits are ASCII, so the slice is valid UTF-8
            if let Some(id) = std::str::from_utf8(&rest[..digits]).ok().and_then(|t| t.parse().ok()) {
                return Some(id);
            }
        }
    }
    #[derive(serde::Deserialize)]
    struct CaseIdOnly {
        case_id: Option<u32>,
    }
    serde_json::from_slice::<CaseIdOnly>(data).ok().and_then(|m| m.case_id)
}

/// Decode one chunk completely and check it before any of its records is used: size bound,
/// bounded decompression, length and CRC, then the records one by one. (The mcap crate's chunk
/// reader trusts the compressed stream's size hints; a damaged stream can make it attempt an
/// allocation of exabytes, so chunks are decoded here.)
pub(super) fn decode_chunk(
    header: mcap::records::ChunkHeader,
    data: &[u8],
    table: &mut ChannelTable,
    zstd: &mut zstd::bulk::Decompressor<'static>,
) -> Result<Vec<RawMessage>, String> {
    // The codec bounds the ratio: zstd ≤ 32768:1 (a 128 KiB RLE block in 4 bytes, zstd format
    // spec); no compression = 1:1.
    let max_ratio: u64 = match header.compression.as_str() {
        "zstd" => 32_768,
        "" => 1,
        other => return Err(format!("unsupported chunk compression {other:?}")),
    };
    let bound = header.compressed_size.saturating_mul(max_ratio).saturating_add(1 << 20);
    if header.uncompressed_size > bound.min(MAX_CHUNK_UNCOMPRESSED_BYTES) {
        return Err(format!(
            "uncompressed size {} bytes is impossible for {} compressed bytes of {:?}",
            header.uncompressed_size, header.compressed_size, header.compression
        ));
    }
    let size = usize::try_from(header.uncompressed_size).map_err(|e| e.to_string())?;
    let plain: std::borrow::Cow<'_, [u8]> = if header.compression.is_empty() {
        std::borrow::Cow::Borrowed(data)
    } else {
        std::borrow::Cow::Owned(zstd.decompress(data, size).map_err(|e| format!("zstd: {e}"))?)
    };
    if plain.len() != size {
        return Err(format!("decompressed to {} bytes, header says {size}", plain.len()));
    }
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(&plain);
        if crc != header.uncompressed_crc {
            return Err(format!("CRC {crc:08x} does not match the header's {:08x}", header.uncompressed_crc));
        }
    }

    let mut out = Vec::new();
    let mut rest: &[u8] = &plain;
    while !rest.is_empty() {
        // MCAP record: opcode (1 byte), body length (u64 LE), body.
        let Some((&opcode, after_opcode)) = rest.split_first() else { break };
        let (len_bytes, after_len) = after_opcode
            .split_first_chunk::<8>()
            .ok_or_else(|| "chunk ends inside a record header".to_owned())?;
        let len = usize::try_from(u64::from_le_bytes(*len_bytes)).map_err(|e| e.to_string())?;
        if len > after_len.len() {
            return Err(format!("record of {len} bytes overruns the chunk"));
        }
        let (body, next) = after_len.split_at(len);
        let record = mcap::parse_record(opcode, body).map_err(|e| e.to_string())?;
        if !table.take(&record)
            && let Record::Message { header, data } = record
        {
            out.push(table.message(&header, &data)?);
        }
        rest = next;
    }
    Ok(out)
}

pub(super) fn parse_metadata(
    map: &BTreeMap<String, String>,
    path: &Path,
) -> Result<RecordingMetadata, RecordError> {
    let get = |key: &'static str| {
        map.get(key).cloned().ok_or_else(|| RecordError::MetadataKey { path: path.to_path_buf(), key })
    };
    Ok(RecordingMetadata {
        schema_version: get("schema_version")?,
        software_version: get("software_version")?,
        command_line: get("command_line")?,
        config_toml: get("config_toml")?,
        preset: map.get("preset").cloned(),
        plan_json: map.get("plan").cloned(),
        plan_digest: map.get("plan_digest").cloned(),
        shard_json: map.get("shard").cloned(),
    })
}

#[cfg(test)]
mod tests {
    use super::peek_case_id;

    #[test]
    fn case_id_is_found_in_any_layout() {
        assert_eq!(peek_case_id(br#"{"case_id":42,"t0_s":0.1}"#), Some(42));
        assert_eq!(peek_case_id(br#"{"case_id":7}"#), Some(7));
        assert_eq!(peek_case_id(br#"{"t0_s":0.1, "case_id": 9, "rows":[[1e-3]]}"#), Some(9));
        assert_eq!(peek_case_id(br#"{"case_id":4294967296,"x":1}"#), None);
        assert_eq!(peek_case_id(br#"{"label":"with_sfd"}"#), None);
        assert_eq!(peek_case_id(b"not json"), None);
    }
}
