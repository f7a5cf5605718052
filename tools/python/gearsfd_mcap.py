"""Recovering reader of gearsfd recordings, shared by validate_recording.py and read_example.py.

It reads an MCAP file the way gearsfd's Rust reader does (`gearsfd::record::Reader` and
`RecordingStream`): from the start, record by record (MCAP spec: magic, then records of opcode,
u64 length and body), with the record bodies parsed by the official `mcap` package's record
classes. Chunks are accepted whole (bounded zstd decompression to the stated size, CRC checked,
every inner record parsed) or not at all. The scan of the data section stops at the data end
record, at the first damaged record, or where the file ends, and says which:

  * "data_end": the data section is whole (its stored CRC is compared with the bytes read);
  * "truncated": the file ends inside a record or before the data end record (a killed producer),
    or a record's length is still the writer's placeholder 2^64 - 1 (a producer killed while it was
    writing that chunk: the length is filled in only when the chunk is closed);
  * "damaged": a record does not parse, declares an impossible length (any other length above
    MAX_RECORD, such as a flipped bit), or a chunk fails its checks.

So a killed or truncated file yields every message of its complete chunks instead of an exception.
With check_tail=True, what follows the data end record is checked too: the summary section must
parse, the footer's summary_start, summary_offset_start and CRC must agree with it, the closing
magic must follow the footer, and the file must end there.
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from dataclasses import dataclass, field
from typing import Callable, Optional

import zstandard
from mcap import records as R
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode

MAGIC = b"\x89MCAP0\r\n"
PREFIX = 9  # opcode (1) + length (8)
MAX_CHUNK_UNCOMPRESSED = 1 << 30
MAX_RECORD = MAX_CHUNK_UNCOMPRESSED + 4096
# The length a writer puts in a chunk's prefix while the chunk is open, overwritten when the chunk is
# closed (MCAP spec https://mcap.dev/spec, "Chunk"; the Rust `mcap` crate writes the chunk opcode and
# length !0 first, then seeks back). Exactly this value is a cut, not damage: see placeholder_what.
LENGTH_PLACEHOLDER = 0xFFFF_FFFF_FFFF_FFFF
ZSTD_MAX_RATIO = 32768
END_OF_FILE = "the file ends before the data end record"

PARSERS = {
    Opcode.HEADER: R.Header.read,
    Opcode.FOOTER: R.Footer.read,
    Opcode.SCHEMA: R.Schema.read,
    Opcode.CHANNEL: R.Channel.read,
    Opcode.CHUNK: R.Chunk.read,
    Opcode.MESSAGE_INDEX: R.MessageIndex.read,
    Opcode.CHUNK_INDEX: R.ChunkIndex.read,
    Opcode.ATTACHMENT: R.Attachment.read,
    Opcode.ATTACHMENT_INDEX: R.AttachmentIndex.read,
    Opcode.STATISTICS: R.Statistics.read,
    Opcode.METADATA: R.Metadata.read,
    Opcode.METADATA_INDEX: R.MetadataIndex.read,
    Opcode.SUMMARY_OFFSET: R.SummaryOffset.read,
    Opcode.DATA_END: R.DataEnd.read,
}


class NotMcap(Exception):
    """The file does not start with the MCAP magic."""


class ForeignProducer(Exception):
    """An MCAP file without the `gearsfd` metadata record."""


@dataclass
class RawMessage:
    topic: str
    schema_name: str
    schema_encoding: str
    schema_data: bytes
    message_encoding: str
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


@dataclass
class ScanResult:
    library: str = ""
    saw_header: bool = False
    metadata: Optional[dict] = None
    end: Optional[dict] = None
    complete_chunks: int = 0
    messages: int = 0
    stop: str = ""  # "data_end" | "truncated" | "damaged"
    stop_offset: int = 0
    stop_what: str = ""
    data_crc_stored: int = 0
    data_crc_computed: int = 0
    # "not_checked" | "intact" | "truncated" | "damaged" | "trailing"
    tail: str = "not_checked"
    tail_offset: int = 0
    tail_what: str = ""
    statistics_message_count: Optional[int] = None
    warnings: list = field(default_factory=list)


def parse(opcode: int, body: bytes):
    """Parse a record body with the official record classes; None for unknown opcodes."""
    reader = PARSERS.get(opcode)
    if reader is None:
        return None
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.MESSAGE:
        return R.Message.read(stream, len(body))
    record = reader(stream)
    if opcode == Opcode.ATTACHMENT and record.crc != 0:
        # as the Rust parser: the attachment CRC covers the record up to the CRC field
        if zlib.crc32(body[:-4]) != record.crc:
            raise ValueError("attachment CRC mismatch")
    return record


def placeholder_what(opcode: int, offset: int) -> str:
    """What a record at `offset` whose length is LENGTH_PLACEHOLDER means: the producer stopped while
    writing it (the record framing of the MCAP spec, https://mcap.dev/spec: opcode u8, length u64
    little-endian, body). The scan then stops as "truncated", in the data section and in the summary
    section alike (the same rule as gearsfd's Rust reader). Only exactly 2^64 - 1 counts: any other
    length above MAX_RECORD (a flipped bit mid-file) stays damage."""
    if opcode == Opcode.CHUNK:
        return (f"the record at offset {offset} is a chunk still being written when the producer stopped "
                "(length placeholder)")
    return (f"the record at offset {offset} (opcode {opcode:#04x}) is a record still being written when the "
            "producer stopped (length placeholder)")


def _parse_any(opcode: int, body: bytes):
    if opcode == Opcode.MESSAGE:
        stream = ReadDataStream(io.BytesIO(body))
        return R.Message.read(stream, len(body))
    return parse(opcode, body)


class _Table:
    def __init__(self):
        self.schemas: dict[int, R.Schema] = {}
        self.channels: dict[int, R.Channel] = {}

    def take(self, record) -> bool:
        if isinstance(record, R.Schema):
            self.schemas[record.id] = record
            return True
        if isinstance(record, R.Channel):
            self.channels[record.id] = record
            return True
        return False

    def message(self, m: R.Message) -> RawMessage:
        channel = self.channels.get(m.channel_id)
        if channel is None:
            raise ValueError(f"message #{m.sequence} on unknown channel {m.channel_id}")
        schema = self.schemas.get(channel.schema_id)
        return RawMessage(
            topic=channel.topic,
            schema_name=schema.name if schema else "",
            schema_encoding=schema.encoding if schema else "",
            schema_data=schema.data if schema else b"",
            message_encoding=channel.message_encoding,
            sequence=m.sequence,
            log_time=m.log_time,
            publish_time=m.publish_time,
            data=m.data,
        )


def _decode_chunk(chunk: R.Chunk, table: _Table) -> list[RawMessage]:
    if chunk.compression == "zstd":
        ratio = ZSTD_MAX_RATIO
    elif chunk.compression == "":
        ratio = 1
    else:
        raise ValueError(f"unsupported chunk compression {chunk.compression!r}")
    bound = min(len(chunk.data) * ratio + (1 << 20), MAX_CHUNK_UNCOMPRESSED)
    if chunk.uncompressed_size > bound:
        raise ValueError(f"uncompressed size {chunk.uncompressed_size} is impossible")
    if chunk.compression == "":
        plain = chunk.data
    else:
        plain = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    if len(plain) != chunk.uncompressed_size:
        raise ValueError(f"decompressed to {len(plain)} bytes, header says {chunk.uncompressed_size}")
    if chunk.uncompressed_crc != 0 and zlib.crc32(plain) != chunk.uncompressed_crc:
        raise ValueError("chunk CRC mismatch")
    out = []
    pos = 0
    while pos < len(plain):
        if len(plain) - pos < PREFIX:
            raise ValueError("chunk ends inside a record header")
        opcode, length = struct.unpack_from("<BQ", plain, pos)
        pos += PREFIX
        if length > len(plain) - pos:
            raise ValueError(f"record of {length} bytes overruns the chunk")
        record = _parse_any(opcode, plain[pos:pos + length])
        pos += length
        if record is None or table.take(record):
            continue
        if isinstance(record, R.Message):
            out.append(table.message(record))
    return out


class _File:
    def __init__(self, path: str):
        self.f = open(path, "rb")
        self.len = os.fstat(self.f.fileno()).st_size
        self.offset = 0

    def read(self, n: int) -> bytes:
        b = self.f.read(n)
        self.offset += len(b)
        return b


def scan(path: str, on_message: Callable[[RawMessage], None], check_tail: bool = False,
         on_metadata: Optional[Callable[[dict], None]] = None) -> ScanResult:
    """Read the recording at `path`, calling on_message for every recovered message in file order
    (and on_metadata with the `gearsfd` metadata record when it is read, before any message).

    Raises OSError if the file cannot be opened, NotMcap, and ForeignProducer (no `gearsfd`
    metadata record before the first message, unless the file is cut or damaged before it and its
    header names gearsfd)."""
    if os.path.isdir(path):
        raise IsADirectoryError(path)
    f = _File(path)
    try:
        return _scan(f, path, on_message, check_tail, on_metadata)
    finally:
        f.f.close()


def partial_path(path: str) -> str:
    """The file a gearsfd producer writes while a recording is open: FILE.partial (renamed to FILE
    when it finishes; a killed or failed producer leaves it)."""
    return path + ".partial"


def partial_note(path: str) -> Optional[str]:
    """A note for a .partial file (the recording lifecycle), or None."""
    name = os.path.basename(path)
    if not name.endswith(".partial"):
        return None
    # a resumed study writes FILE.resume.partial beside its source
    suffix = ".resume.partial" if name.endswith(".resume.partial") else ".partial"
    return (f"{path}: a .partial file is an unfinished recording (its producer is still writing it, or was "
            f"killed or failed before renaming it to {name[:-len(suffix)]}); what it holds is read")


def _scan(f: _File, path: str, on_message, check_tail: bool, on_metadata=None) -> ScanResult:
    magic = f.read(8)
    if magic != MAGIC:
        raise NotMcap(path)
    res = ScanResult()
    crc = zlib.crc32(magic)
    table = _Table()
    seen_message = False

    def stop(kind: str, offset: int, what: str):
        res.stop, res.stop_offset, res.stop_what = kind, offset, what

    def check_producer():
        if res.metadata is None:
            damaged = res.stop in ("truncated", "damaged")
            ours = not res.saw_header or res.library.startswith("gearsfd")
            if not (damaged and ours):
                raise ForeignProducer(res.library)

    while not res.stop:
        start = f.offset
        prefix = f.read(PREFIX)
        if len(prefix) < PREFIX:
            stop("truncated", start, END_OF_FILE if not prefix else f"the file ends inside the prefix of the record at offset {start}")
            break
        opcode, length = struct.unpack("<BQ", prefix)
        left = max(0, f.len - start - PREFIX)
        if opcode == Opcode.DATA_END:
            res.data_crc_computed = crc
            if length > left:
                stop("truncated", start, f"the data end record at offset {start} is cut")
                break
            body = f.read(length)
            try:
                record = parse(opcode, body)
                res.data_crc_stored = record.data_section_crc
                stop("data_end", start, "")
            except Exception as e:  # noqa: BLE001 - any parse failure is damage
                stop("damaged", start, f"data end record: {e}")
            break
        crc = zlib.crc32(prefix, crc)
        if length == LENGTH_PLACEHOLDER:
            # checked before MAX_RECORD: the placeholder is a cut, every other impossible length damage
            stop("truncated", start, placeholder_what(opcode, start))
            break
        if length > MAX_RECORD:
            stop("damaged", start, f"record at offset {start} declares {length} bytes")
            break
        if length > left:
            stop("truncated", start, f"the record at offset {start} declares {length} bytes, the file has {left} more")
            break
        body = f.read(length)
        crc = zlib.crc32(body, crc)
        try:
            record = _parse_any(opcode, body)
        except Exception as e:  # noqa: BLE001
            stop("damaged", start, f"damaged record after chunk {res.complete_chunks}: {type(e).__name__}: {e}")
            break
        if record is None or table.take(record):
            continue
        if isinstance(record, R.Header):
            res.saw_header = True
            res.library = record.library
        elif isinstance(record, R.Metadata):
            if record.name == "gearsfd":
                res.metadata = dict(record.metadata)
                if on_metadata is not None:
                    on_metadata(res.metadata)
            elif record.name == "gearsfd.end":
                res.end = dict(record.metadata)
        elif isinstance(record, R.Message):
            try:
                m = table.message(record)
            except ValueError as e:
                stop("damaged", start, str(e))
                break
            if not seen_message:
                seen_message = True
                check_producer()
            res.messages += 1
            on_message(m)
        elif isinstance(record, R.Chunk):
            try:
                msgs = _decode_chunk(record, table)
            except Exception as e:  # noqa: BLE001
                stop("damaged", start, f"chunk {res.complete_chunks} is damaged: {type(e).__name__}: {e}")
                break
            res.complete_chunks += 1
            if msgs and not seen_message:
                seen_message = True
                check_producer()
            for m in msgs:
                res.messages += 1
                on_message(m)
    if not seen_message:
        check_producer()
    if res.stop == "data_end" and check_tail:
        _check_tail(f, res)
    return res


def _check_tail(f: _File, res: ScanResult) -> None:
    summary_start = f.offset
    offset = summary_start
    summary_crc = 0
    first_summary_offset = None
    while True:
        prefix = f.read(PREFIX)
        if len(prefix) < PREFIX:
            res.tail, res.tail_offset, res.tail_what = "truncated", offset + len(prefix), "the file ends before the footer record"
            return
        opcode, length = struct.unpack("<BQ", prefix)
        left = max(0, f.len - offset - PREFIX)
        if length == LENGTH_PLACEHOLDER:
            res.tail, res.tail_offset, res.tail_what = "truncated", offset, placeholder_what(opcode, offset)
            return
        if length > left:
            res.tail, res.tail_offset = "truncated", offset
            res.tail_what = f"the summary record at offset {offset} declares {length} bytes, the file has {left} more"
            return
        if length > MAX_RECORD:
            res.tail, res.tail_offset, res.tail_what = "damaged", offset, f"record of {length} bytes"
            return
        summary_crc = zlib.crc32(prefix, summary_crc)
        body = f.read(length)
        try:
            record = _parse_any(opcode, body)
        except Exception as e:  # noqa: BLE001
            res.tail, res.tail_offset, res.tail_what = "damaged", offset, f"summary record: {e}"
            return
        if isinstance(record, R.Footer):
            summary_crc = zlib.crc32(body[:16], summary_crc)
            expected_start = 0 if offset == summary_start else summary_start
            if record.summary_start != expected_start:
                res.tail, res.tail_offset = "damaged", offset
                res.tail_what = f"footer summary_start is {record.summary_start}, the summary section starts at {expected_start}"
                return
            expected_offsets = first_summary_offset or 0
            if record.summary_offset_start != expected_offsets:
                res.tail, res.tail_offset = "damaged", offset
                res.tail_what = f"footer summary_offset_start is {record.summary_offset_start}, expected {expected_offsets}"
                return
            if record.summary_crc != 0 and record.summary_start != 0 and record.summary_crc != summary_crc:
                res.tail, res.tail_offset = "damaged", offset
                res.tail_what = f"summary CRC {summary_crc:08x} does not match the footer's {record.summary_crc:08x}"
                return
            magic_at = offset + PREFIX + length
            magic = f.read(8)
            if len(magic) < 8:
                res.tail, res.tail_offset, res.tail_what = "truncated", magic_at + len(magic), "the file ends inside the closing magic"
                return
            if magic != MAGIC:
                res.tail, res.tail_offset, res.tail_what = "damaged", magic_at, "the closing magic is wrong"
                return
            end = magic_at + 8
            if f.len > end:
                res.tail, res.tail_offset, res.tail_what = "trailing", end, str(f.len - end)
            else:
                res.tail = "intact"
            return
        if isinstance(record, R.Statistics):
            res.statistics_message_count = record.message_count
        elif isinstance(record, R.SummaryOffset):
            if first_summary_offset is None:
                first_summary_offset = offset
        elif not isinstance(record, (R.Schema, R.Channel, R.ChunkIndex, R.AttachmentIndex, R.MetadataIndex)):
            res.tail, res.tail_offset = "damaged", offset
            res.tail_what = f"unexpected record (opcode {opcode:#04x}) in the summary section"
            return
        summary_crc = zlib.crc32(body, summary_crc)
        offset += PREFIX + length
