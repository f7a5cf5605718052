//! `tools/python/validate_recording.py` on damaged recordings (issue "Robustness, third round", items 6
//! and 9): a chunk whose length is still the writer's placeholder reads as a cut, any other impossible
//! length as damage; a message nested 100 000 levels deep or holding a NaN literal is named as invalid
//! JSON, never a Python traceback.
//!
//! Needs the interpreter named by `GEARSFD_PYTHON` (default `python3`) with `mcap`, `jsonschema` and
//! `zstandard` (`tools/python/requirements.txt`); without them the tests fail (`tools/test.sh` installs
//! them).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod record_support;

use std::path::{Path, PathBuf};
use std::process::Command;

use gearsfd::record::{Writer, WriterOptions};

/// MCAP record framing (MCAP spec, https://mcap.dev/spec, "Records"): opcode u8, length u64
/// little-endian, body; the file opens and closes with this magic.
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
const PREFIX: usize = 9;
const OP_FOOTER: u8 = 0x02;
const OP_CHUNK: u8 = 0x06;
const OP_DATA_END: u8 = 0x0F;
/// The length the MCAP writer puts in a chunk's prefix until it closes the chunk.
const PLACEHOLDER: u64 = u64::MAX;

/// Validator exit codes (`validate_recording.py`, docstring): invalid 1, truncated 3.
const INVALID: i32 = 1;
const TRUNCATED: i32 = 3;

fn python() -> String {
    let py = std::env::var("GEARSFD_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let ok = Command::new(&py)
        .args(["-c", "import mcap, jsonschema, zstandard"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "this test needs Python {py:?} with mcap, jsonschema and zstandard (tools/python/requirements.txt, \
         set GEARSFD_PYTHON; tools/test.sh does both)"
    );
    py
}

/// What the validator says of one file.
struct Verdict {
    code: i32,
    /// The last line of stdout without its `PATH: ` prefix.
    verdict: String,
    stdout: String,
    stderr: String,
}

fn validate(path: &Path) -> Verdict {
    let py = python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/python/validate_recording.py");
    let out = Command::new(&py).arg(&script).arg(path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("Traceback"), "the validator crashed on {}:\n{stderr}", path.display());
    let last = stdout.lines().last().unwrap_or_default();
    let verdict = last.strip_prefix(&format!("{}: ", path.display())).unwrap_or(last).to_owned();
    Verdict { code: out.status.code().unwrap(), verdict, stdout, stderr }
}

fn write_file(name: &str, bytes: &[u8]) -> PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// A complete recording of 2 cases in 16 KiB chunks: (bytes, chunks written).
fn recording() -> (Vec<u8>, usize) {
    let mut w = Writer::new(
        std::io::Cursor::new(Vec::new()),
        "mem",
        &record_support::run_info(),
        WriterOptions { chunk_size_bytes: 16 * 1024, ..WriterOptions::default() },
    )
    .unwrap();
    record_support::write_recording(&mut w, 2, 16, 32).unwrap();
    let (bytes, summary) = w.finish_into_inner().unwrap();
    assert!(summary.chunk_count >= 4, "want several chunks, got {}", summary.chunk_count);
    (bytes.into_inner(), summary.chunk_count as usize)
}

/// One record of a framed file.
#[derive(Debug, Clone, Copy)]
struct Rec {
    offset: usize,
    opcode: u8,
    len: u64,
}

/// Frame a complete file record by record, from after the leading magic to the footer (MCAP spec,
/// "File Structure": magic, records, magic).
fn frame(bytes: &[u8]) -> Vec<Rec> {
    assert_eq!(&bytes[..8], MAGIC);
    let mut recs = Vec::new();
    let mut offset = 8;
    while offset + PREFIX <= bytes.len() - MAGIC.len() {
        let opcode = bytes[offset];
        let len = u64::from_le_bytes(bytes[offset + 1..offset + PREFIX].try_into().unwrap());
        recs.push(Rec { offset, opcode, len });
        offset += PREFIX + usize::try_from(len).unwrap();
    }
    assert_eq!(offset, bytes.len() - MAGIC.len(), "the records end where the closing magic starts");
    assert_eq!(recs.last().unwrap().opcode, OP_FOOTER);
    recs
}

fn set_len(bytes: &mut [u8], rec: Rec, len: u64) {
    bytes[rec.offset + 1..rec.offset + PREFIX].copy_from_slice(&len.to_le_bytes());
}

/// Put the chunk header fields the MCAP writer leaves while a chunk is open (the Rust `mcap` crate's
/// placeholder header): message_start_time 0, message_end_time 0, uncompressed_size !0,
/// uncompressed_crc !0, compression kept, compressed_size !0 (MCAP spec, "Chunk").
fn set_placeholder_header(bytes: &mut [u8], chunk: Rec) {
    let mut at = chunk.offset + PREFIX;
    for (width, value) in [(8, 0u64), (8, 0), (8, u64::MAX), (4, u64::MAX)] {
        bytes[at..at + width].copy_from_slice(&value.to_le_bytes()[..width]);
        at += width;
    }
    let compression_len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    at += 4 + compression_len;
    bytes[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
}

/// A producer killed while it writes its last chunk leaves that chunk's length at the placeholder
/// 2^64 − 1 and the file ending inside it: truncated (exit 3), with every earlier chunk recovered, and
/// the problem says so, whether the file ends right after the chunk's prefix, inside its header or
/// inside its data.
#[test]
fn python_validator_reads_a_chunk_length_placeholder_as_truncated() {
    let (good, chunk_count) = recording();
    let recs = frame(&good);
    let chunks: Vec<Rec> = recs.iter().copied().filter(|r| r.opcode == OP_CHUNK).collect();
    assert_eq!(chunks.len(), chunk_count);
    let last = *chunks.last().unwrap();
    let body = usize::try_from(last.len).unwrap();
    let mut open = good.clone();
    set_len(&mut open, last, PLACEHOLDER);
    set_placeholder_header(&mut open, last);
    for (name, keep) in [("prefix", 0), ("header", 20), ("data", body / 2)] {
        let bytes = &open[..last.offset + PREFIX + keep];
        let path = write_file(&format!("python-damage-placeholder-{name}.mcap"), bytes);
        let v = validate(&path);
        assert_eq!(v.code, TRUNCATED, "{name}: {}\n{}", v.stdout, v.stderr);
        assert_eq!(v.verdict, format!("truncated: {} complete chunks recovered", chunk_count - 1), "{name}");
        let problem = format!(
            "problem: the file is cut: the record at offset {} is a chunk still being written when the \
             producer stopped (length placeholder)\n",
            last.offset
        );
        assert!(v.stderr.contains(&problem), "{name}: want {problem:?} in\n{}", v.stderr);
        assert!(!v.stderr.contains("damaged"), "{name}: {}", v.stderr);
    }
}

/// The same file with the last chunk's length left as written (a cut without a placeholder) is still
/// reported with the declared length: the placeholder wording is only for 2^64 − 1.
#[test]
fn python_validator_reports_a_plain_cut_with_its_declared_length() {
    let (good, chunk_count) = recording();
    let last = *frame(&good).iter().rfind(|r| r.opcode == OP_CHUNK).unwrap();
    let keep = usize::try_from(last.len).unwrap() / 2;
    let path = write_file("python-damage-plain-cut.mcap", &good[..last.offset + PREFIX + keep]);
    let v = validate(&path);
    assert_eq!(v.code, TRUNCATED, "{}\n{}", v.stdout, v.stderr);
    assert_eq!(v.verdict, format!("truncated: {} complete chunks recovered", chunk_count - 1));
    let problem = format!(
        "problem: the file is cut: the record at offset {} declares {} bytes, the file has {keep} more\n",
        last.offset, last.len
    );
    assert!(v.stderr.contains(&problem), "want {problem:?} in\n{}", v.stderr);
    assert!(!v.stderr.contains("placeholder"), "{}", v.stderr);
}

/// A flipped length bit on an earlier chunk of a whole file (1 << 40 bytes, or 2^64 − 2, one bit off the
/// placeholder) is damage: invalid (exit 1), never relabelled a cut.
#[test]
fn python_validator_reads_a_length_bit_flip_as_damage() {
    let (good, _) = recording();
    let first = *frame(&good).iter().find(|r| r.opcode == OP_CHUNK).unwrap();
    for len in [1u64 << 40, PLACEHOLDER - 1] {
        let mut bytes = good.clone();
        set_len(&mut bytes, first, len);
        let path = write_file(&format!("python-damage-flip-{len:x}.mcap"), &bytes);
        let v = validate(&path);
        assert_eq!(v.code, INVALID, "{len}: {}\n{}", v.stdout, v.stderr);
        assert_eq!(v.verdict, "invalid");
        let problem = format!(
            "problem: damaged record at offset {0}: record at offset {0} declares {len} bytes\n",
            first.offset
        );
        assert!(v.stderr.contains(&problem), "want {problem:?} in\n{}", v.stderr);
        assert!(!v.stderr.contains("placeholder"), "{}", v.stderr);
        // nothing was recovered: the first chunk holds the first messages
        assert!(v.stdout.contains("total\t0\n"), "{}", v.stdout);
    }
}

/// The placeholder in the summary section (after the data end record) reads as a cut there too:
/// truncated with every chunk recovered.
#[test]
fn python_validator_reads_a_length_placeholder_in_the_summary_section_as_truncated() {
    let (good, chunk_count) = recording();
    let recs = frame(&good);
    let end = recs.iter().position(|r| r.opcode == OP_DATA_END).unwrap();
    let first_summary = recs[end + 1];
    let mut bytes = good.clone();
    set_len(&mut bytes, first_summary, PLACEHOLDER);
    let path = write_file("python-damage-placeholder-summary.mcap", &bytes);
    let v = validate(&path);
    assert_eq!(v.code, TRUNCATED, "{}\n{}", v.stdout, v.stderr);
    assert_eq!(v.verdict, format!("truncated: {chunk_count} complete chunks recovered"));
    let problem = format!(
        "problem: the file is cut after the data: the record at offset {} (opcode {:#04x}) is a record \
         still being written when the producer stopped (length placeholder)\n",
        first_summary.offset, first_summary.opcode
    );
    assert!(v.stderr.contains(&problem), "want {problem:?} in\n{}", v.stderr);
}

/// A whole recording of case 0's `/case` and then `payloads` copied as raw `/summary` messages (one
/// nanosecond apart): the file's path and the log_time of each payload. `/case` is message #1, the
/// payloads #2, #3, …
fn raw_summaries(name: &str, payloads: &[&[u8]]) -> (PathBuf, Vec<u64>) {
    let mut w = Writer::new(
        std::io::Cursor::new(Vec::new()),
        "mem",
        &record_support::run_info(),
        WriterOptions::default(),
    )
    .unwrap();
    let t0 = w.write(&record_support::case(0, 1000.0)).unwrap();
    let mut times = Vec::new();
    for (k, data) in payloads.iter().enumerate() {
        let t = t0 + 1 + k as u64;
        w.write_raw("/summary", t, Some(0), data).unwrap();
        times.push(t);
    }
    let (bytes, _) = w.finish_into_inner().unwrap();
    (write_file(name, &bytes.into_inner()), times)
}

const TOO_DEEP: &str = "not valid JSON: arrays and objects nested deeper than 64 levels (the limit of this \
                        validator; the gearsfd messages need fewer than 10)";

/// A message nested 100 000 levels deep (an array, an object) is named as invalid JSON nested deeper
/// than the limit, without a RecursionError; 64 levels is within the limit (the schema then rejects
/// it), and brackets inside a string do not count.
#[test]
fn python_validator_names_a_deeply_nested_message() {
    let deep_array = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    let deep_object = format!("{}0{}", "{\"a\":".repeat(100_000), "}".repeat(100_000));
    let at_limit = format!("{}{}", "[".repeat(64), "]".repeat(64));
    let in_string = format!("{{\"case_id\": 0, \"note\": \"{}\"}}", "[{".repeat(50_000));
    let payloads = [&deep_array, &deep_object, &at_limit, &in_string].map(|s| s.as_bytes());
    let (path, t) = raw_summaries("python-damage-deep.mcap", &payloads);
    let v = validate(&path);
    assert_eq!(v.code, INVALID, "{}\n{}", v.stdout, v.stderr);
    assert_eq!(v.verdict, "invalid");
    assert!(v.stdout.contains("/summary\t4\n"), "{}", v.stdout);
    for (seq, time) in [(2, t[0]), (3, t[1])] {
        let problem = format!("problem: /summary message #{seq} (log_time {time}): {TOO_DEEP}\n");
        assert!(v.stderr.contains(&problem), "want {problem:?} in\n{}", v.stderr);
    }
    assert_eq!(v.stderr.matches("nested deeper than 64").count(), 2, "{}", v.stderr);
    // 64 levels parse; the schema wants an object
    let problem = format!(
        "problem: /summary message #4 (log_time {}): gearsfd.CaseSummary at (message): {at_limit} is not \
         of type 'object'\n",
        t[2]
    );
    assert!(v.stderr.contains(&problem), "want {problem:?} in\n{}", v.stderr);
    // 100 000 brackets inside a string are text: the message parses, and the schema names what is missing
    let problem = format!(
        "problem: /summary message #5 (log_time {}): gearsfd.CaseSummary at (message): 'ppv_um' is a \
         required property\n",
        t[3]
    );
    assert!(v.stderr.contains(&problem), "want {problem:?} in\n{}", v.stderr);
}

/// The literals NaN, Infinity and -Infinity (Python's json accepts them, JSON does not) are named; the
/// string "NaN" is not a literal.
#[test]
fn python_validator_names_non_finite_literals() {
    let payloads: [&[u8]; 4] =
        [b"{\"x\": NaN}", b"{\"x\": Infinity}", b"{\"x\": [1.0, -Infinity]}", b"{\"x\": \"NaN\"}"];
    let (path, t) = raw_summaries("python-damage-nan.mcap", &payloads);
    let v = validate(&path);
    assert_eq!(v.code, INVALID, "{}\n{}", v.stdout, v.stderr);
    assert_eq!(v.verdict, "invalid");
    for (seq, time, literal) in [(2, t[0], "NaN"), (3, t[1], "Infinity"), (4, t[2], "-Infinity")] {
        let problem = format!(
            "problem: /summary message #{seq} (log_time {time}): not valid JSON: non-finite literal \
             {literal} (JSON allows only finite numbers)\n"
        );
        assert!(v.stderr.contains(&problem), "want {problem:?} in\n{}", v.stderr);
    }
    assert_eq!(v.stderr.matches("non-finite literal").count(), 3, "{}", v.stderr);
    let problem = format!(
        "problem: /summary message #5 (log_time {}): gearsfd.CaseSummary at (message): 'case_id' is a \
         required property\n",
        t[3]
    );
    assert!(v.stderr.contains(&problem), "want {problem:?} in\n{}", v.stderr);
}
