//! One verdict for one file (issue "Robustness, third round", items 6–8 and its property test): every
//! reader — `gearsfd-analyze verify`, the scan behind `summary`/`plot`/`export`, `gearsfd-replay`'s input
//! and `tools/python/validate_recording.py` — gives a damaged recording the same verdict class, never
//! panics, and never calls a damaged file complete; a reader that meets damage reads the intact chunks
//! after it and names the skipped offset.
//!
//! The property test draws its damages from SplitMix64 (Steele, Lea & Flood, OOPSLA 2014) with a fixed
//! seed: truncations, 1–3 bit flips, zeroed records, zeroed chunk bodies, messages that break their
//! schema (a number made a string, JSON cut short, binary bytes) and repeated `/case` messages, of an
//! 8-case synthetic study.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use gearsfd::vocab::Direction;
use gearsfd_analyze::cases::{ScanOptions, scan};
use gearsfd_analyze::verify::verify;

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("damage").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The 8-case synthetic study (2 labels × 2 directions × 2 speeds), 16 KiB chunks.
fn source(d: &Path) -> (PathBuf, Vec<u8>) {
    let cases = support::plan(
        &["with_sfd", "without_sfd"],
        &[Direction::Forward, Direction::Backward],
        &[2000.0, 4000.0],
    );
    assert_eq!(cases.len(), 8);
    let p = d.join("source.mcap");
    support::write_study_sized(&p, &cases, support::SMALL);
    let bytes = std::fs::read(&p).unwrap();
    (p, bytes)
}

/// A top-level record of the file: offset, opcode, total length (prefix included).
#[derive(Debug, Clone, Copy)]
struct Rec {
    at: usize,
    opcode: u8,
    len: usize,
}

/// Frame the records after the leading magic up to the footer (MCAP spec: opcode u8, u64 length, body).
fn frame(bytes: &[u8]) -> Vec<Rec> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() - 8 {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        out.push(Rec { at, opcode: bytes[at], len: 9 + len });
        at += 9 + len;
    }
    out
}

/// Verdict class as an exit code: 0 complete, 3 recovered (interrupted, truncated), 1 invalid or unreadable.
fn verify_class(p: &Path) -> u8 {
    verify(p, true).unwrap().verdict.exit_code()
}

fn scan_class(p: &Path) -> u8 {
    let opts = ScanOptions { points: true, quiet: true, ..Default::default() };
    match scan(p, &opts, &mut |_| Ok(())) {
        Ok(s) => s.status.exit_code(),
        Err(gearsfd_analyze::AnalyzeError::Input { .. } | gearsfd_analyze::AnalyzeError::Data { .. }) => 1,
        Err(e) => panic!("{}: {e}", p.display()),
    }
}

/// `gearsfd-replay`'s input, and its mapping of every case as the replay streams them (which must not
/// panic), and of the sweep level.
fn replay_class(p: &Path) -> u8 {
    match gearsfd_replay::input::open(p) {
        Ok(input) => {
            if let Ok(views) = gearsfd_replay::mapping::case_views_sized(&input.reader, &input.state_bytes) {
                let wanted = views.iter().map(|v| v.info.case_id).collect();
                let _ = input.cases(&wanted, |id, r| {
                    if let Some(v) = views.iter().find(|v| v.info.case_id == id) {
                        let _ = gearsfd_replay::mapping::map_case(r, v);
                    }
                    Ok(true)
                });
                let _ = gearsfd_replay::mapping::map_sweep_level(&input.reader, &views);
            }
            input.verdict.exit_code()
        }
        Err(_) => 1,
    }
}

/// The Python validator on every file, in one run (started now, read by [`python_classes`]).
fn python_start(files: &[PathBuf]) -> std::process::Child {
    let py = std::env::var("GEARSFD_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python/validate_recording.py");
    Command::new(&py)
        .arg(&script)
        .args(files)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// The Python validator's verdict class of each file.
fn python_classes(child: std::process::Child, files: &[PathBuf]) -> BTreeMap<PathBuf, u8> {
    let py = std::env::var("GEARSFD_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let o = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("Traceback"),
        "the Python validator failed ({py}: it needs mcap, jsonschema and zstandard):\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut out = BTreeMap::new();
    for f in files {
        let prefix = format!("{}: ", f.display());
        let line = text
            .lines()
            .find(|l| l.starts_with(&prefix))
            .unwrap_or_else(|| panic!("no verdict for {}", f.display()));
        let v = &line[prefix.len()..];
        let class = if v == "complete" {
            0
        } else if v == "interrupted" || v.starts_with("truncated") {
            3
        } else {
            1
        };
        out.insert(f.clone(), class);
    }
    out
}

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const KINDS: [&str; 6] =
    ["cut", "bit flips", "zeroed record", "zeroed chunk body", "schema violation", "repeated /case"];

/// Copy `src` to `dst` with message `target` (in file order) broken by `how` (0: a number made a string,
/// 1: its JSON cut short, 2: binary bytes), or with a copy of the `target`-th `/case` appended.
fn rewritten(src: &Path, dst: &Path, target: usize, how: usize, repeat_case: bool) {
    let mut k = 0;
    let mut cases_seen = 0;
    let repeated: std::cell::RefCell<Option<mcap::Message<'static>>> = std::cell::RefCell::new(None);
    support::rewrite(
        src,
        dst,
        |m| {
            if repeat_case {
                if m.channel.topic == "/case" {
                    if cases_seen == target % 8 {
                        let ch = &m.channel;
                        let schema = ch.schema.as_ref().map(|s| {
                            Arc::new(mcap::Schema {
                                id: s.id,
                                name: s.name.clone(),
                                encoding: s.encoding.clone(),
                                data: Cow::Owned(s.data.to_vec()),
                            })
                        });
                        let channel = Arc::new(mcap::Channel {
                            id: ch.id,
                            topic: ch.topic.clone(),
                            schema,
                            message_encoding: ch.message_encoding.clone(),
                            metadata: ch.metadata.clone(),
                        });
                        *repeated.borrow_mut() = Some(mcap::Message {
                            channel,
                            sequence: 0,
                            log_time: 0,
                            publish_time: 0,
                            data: Cow::Owned(m.data.to_vec()),
                        });
                    }
                    cases_seen += 1;
                }
                return;
            }
            if k == target {
                m.data = Cow::Owned(match how {
                    0 => {
                        let mut doc: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                        let obj = doc.as_object_mut().unwrap();
                        let key = obj.iter().find(|(_, v)| v.is_number()).map(|(k, _)| k.clone());
                        match key {
                            Some(key) => obj.insert(key, serde_json::json!("not a number")),
                            None => obj.insert("case_id".into(), serde_json::json!("not a number")),
                        };
                        serde_json::to_vec(&doc).unwrap()
                    }
                    1 => m.data[..m.data.len() - 1].to_vec(),
                    _ => b"\x00\x01\x02binary bytes\xff".to_vec(),
                });
            }
            k += 1;
        },
        |w, last| match repeated.borrow_mut().take() {
            Some(mut m) => {
                (m.sequence, m.log_time, m.publish_time) = (last.0 + 1, last.1 + 1, last.1 + 1);
                w.write(&m).unwrap();
                1
            }
            None => 0,
        },
    );
}

#[test]
fn every_reader_gives_a_damaged_recording_the_verdict_class_of_verify() {
    let d = dir("property");
    let (src, good) = source(&d);
    let records = frame(&good);
    let chunks: Vec<Rec> = records.iter().copied().filter(|r| r.opcode == 0x06).collect();
    assert!(chunks.len() >= 4, "{} chunks", chunks.len());
    let messages = gearsfd::record::Reader::open(&src).unwrap().message_count();
    let mut rng = Rng(0x5EED_0016);
    let mut files: Vec<(PathBuf, usize)> = Vec::new();
    for i in 0..324 {
        let kind = i % KINDS.len();
        let p = d.join(format!("damage-{i:03}.mcap"));
        let mut b = good.clone();
        match kind {
            0 => b.truncate(rng.below(good.len())),
            1 => {
                for _ in 0..=rng.below(3) {
                    let at = rng.below(b.len());
                    b[at] ^= 1 << rng.below(8);
                }
            }
            2 => {
                let r = records[rng.below(records.len())];
                b[r.at..r.at + r.len].fill(0);
            }
            3 => {
                let c = chunks[rng.below(chunks.len())];
                b[c.at + 9..c.at + c.len].fill(0);
            }
            4 => {
                rewritten(&src, &p, rng.below(messages), rng.below(3), false);
                b = std::fs::read(&p).unwrap();
            }
            _ => {
                rewritten(&src, &p, rng.below(8), 0, true);
                b = std::fs::read(&p).unwrap();
            }
        }
        assert_ne!(b, good, "damage {i} ({}) changed nothing", KINDS[kind]);
        std::fs::write(&p, &b).unwrap();
        files.push((p, kind));
    }
    let paths: Vec<PathBuf> = files.iter().map(|(p, _)| p.clone()).collect();
    // the Python validator, the slow reader, in two processes beside the Rust readers
    let t = std::time::Instant::now();
    let (first, second) = paths.split_at(paths.len() / 2);
    let children = [(python_start(first), first), (python_start(second), second)];
    let rust: Vec<[u8; 3]> =
        files.iter().map(|(p, _)| [verify_class(p), scan_class(p), replay_class(p)]).collect();
    let rust_s = t.elapsed().as_secs_f64();
    let mut python = BTreeMap::new();
    for (child, part) in children {
        python.extend(python_classes(child, part));
    }
    let mut counts: BTreeMap<(&str, u8), usize> = BTreeMap::new();
    for ((p, kind), [v, scanned, replayed]) in files.iter().zip(rust) {
        let classes =
            [("scan (summary, plot, export)", scanned), ("replay", replayed), ("python", python[p])];
        for (reader, c) in classes {
            assert_eq!(c, v, "{}: {reader} says class {c}, verify {v} ({})", p.display(), KINDS[*kind]);
        }
        assert_ne!(v, 0, "{}: a damaged file ({}) reported complete", p.display(), KINDS[*kind]);
        *counts.entry((KINDS[*kind], v)).or_insert(0) += 1;
    }
    eprintln!("Rust readers {rust_s:.1} s, with the Python validator {:.1} s", t.elapsed().as_secs_f64());
    eprintln!(
        "{} damages, by kind and verdict class (1 invalid/unreadable, 3 truncated): {counts:?}",
        files.len()
    );
    // every kind of damage is represented, and cuts are truncations
    for kind in KINDS {
        assert!(counts.keys().any(|(k, _)| *k == kind), "no damage of kind {kind}");
    }
    assert!(counts.get(&("cut", 3)).copied().unwrap_or(0) >= 40, "{counts:?}");
}

/// Item 7 on its inputs: a zeroed chunk body is not `complete` for `summary`; the reader reads the
/// intact chunks after it and names the offset it skipped; a `/summary` of binary bytes and a repeated
/// `/case` are named, not dropped or replayed as another case; all readers end `invalid` (exit 1).
#[test]
fn damage_is_skipped_named_and_reported_invalid_by_every_reader() {
    let d = dir("items");
    let (src, good) = source(&d);
    let records = frame(&good);
    let chunks: Vec<Rec> = records.iter().copied().filter(|r| r.opcode == 0x06).collect();
    let whole = scan(&src, &ScanOptions { quiet: true, ..Default::default() }, &mut |_| Ok(())).unwrap();
    let all_messages: u64 = whole.topics.values().map(|t| t.messages).sum();

    // a zeroed body of the second chunk
    let c = chunks[1];
    let mut b = good.clone();
    b[c.at + 9..c.at + c.len].fill(0);
    let zeroed = d.join("zeroed-chunk.mcap");
    std::fs::write(&zeroed, &b).unwrap();
    let s = scan(&zeroed, &ScanOptions { quiet: true, ..Default::default() }, &mut |_| Ok(())).unwrap();
    assert_eq!(s.status.exit_code(), 1, "{:?}", s.status);
    let read: u64 = s.topics.values().map(|t| t.messages).sum();
    // the messages of chunk 1: those of the file cut after it, less those of the file cut before it
    let lost = (gearsfd::record::Reader::from_bytes(&good[..chunks[2].at], &src).unwrap().message_count()
        - gearsfd::record::Reader::from_bytes(&good[..chunks[1].at], &src).unwrap().message_count())
        as u64;
    assert!(lost > 0);
    // every message of the intact chunks is read; those of a case whose /case was in the lost chunk are
    // named and held back
    let v = verify(&zeroed, true).unwrap();
    assert_eq!(v.messages, all_messages - lost, "the chunks after the damage are read");
    assert!(read < v.messages && read > 0, "{read} of {}", v.messages);
    assert!(
        v.problems.iter().any(|l| l.contains("which no /case message before it announces")),
        "{:?}",
        v.problems
    );
    let w = s.warnings();
    let next = chunks[2].at;
    assert!(
        w.iter().any(|l| l.starts_with(&format!("damaged record at offset {}: chunk 1 is damaged: its fields take", c.at))
            && l.ends_with(&format!(
                "skipped {} bytes to the intact chunk at offset {next} (found through the summary's chunk index)",
                next - c.at
            ))),
        "{w:?}"
    );
    assert_eq!(v.verdict.label(), "invalid");
    assert_eq!(replay_class(&zeroed), 1);

    // the same damage in a file cut before its summary: found by scanning
    let cut = d.join("zeroed-and-cut.mcap");
    std::fs::write(&cut, &b[..chunks[chunks.len() - 1].at + chunks[chunks.len() - 1].len]).unwrap();
    let v = verify(&cut, true).unwrap();
    assert_eq!(v.verdict.label(), "invalid");
    assert!(
        v.problems.iter().any(|l| l.ends_with(&format!(
            "skipped {} bytes to the intact chunk at offset {next} (found by scanning for the next chunk with a matching CRC)",
            next - c.at
        ))),
        "{:?}",
        v.problems
    );

    // a /summary of binary bytes and a repeated /case
    let bin = d.join("binary-summary.mcap");
    let first_summary = gearsfd::record::Reader::open(&src)
        .unwrap()
        .all_messages()
        .iter()
        .position(|m| m.topic == "/summary")
        .unwrap();
    rewritten(&src, &bin, first_summary, 2, false);
    let v = verify(&bin, true).unwrap();
    assert_eq!(v.verdict.label(), "invalid");
    let named: Vec<&String> = v.problems.iter().filter(|l| l.starts_with("/summary message #")).collect();
    assert_eq!(named.len(), 1, "{:?}", v.problems);
    assert!(named[0].contains(": not valid JSON: "), "{}", named[0]);
    // its consequence is one line that points back at it, not a second cause
    assert!(
        v.problems.iter().any(|l| l.starts_with("1 cases (")
            && l.ends_with("have no valid /summary or /failure (see the rejected messages above)")),
        "{:?}",
        v.problems
    );
    let s = scan(&bin, &ScanOptions { quiet: true, ..Default::default() }, &mut |_| Ok(())).unwrap();
    assert_eq!(s.status.exit_code(), 1);
    assert!(s.warnings().iter().any(|l| l == named[0]), "summary names the same message: {:?}", s.warnings());

    let rep = d.join("repeated-case.mcap");
    rewritten(&src, &rep, 3, 0, true);
    let v = verify(&rep, true).unwrap();
    assert_eq!(v.verdict.label(), "invalid");
    assert_eq!(
        v.problems
            .iter()
            .filter(|l| l.ends_with("case 3 announced twice (a second /case for one case id)"))
            .count(),
        1,
        "{:?}",
        v.problems
    );
    let input = gearsfd_replay::input::open(&rep).unwrap();
    assert_eq!(input.verdict.exit_code(), 1);
    assert_eq!(input.reader.cases().unwrap().len(), 8, "the repeated /case is not replayed as a ninth case");
}

/// Item 8: `verify` names causes, each on its own line: a `/summary` that names a case no `/case`
/// announced, and a topic that is not gearsfd's.
#[test]
fn verify_names_an_unknown_case_id_and_a_foreign_topic() {
    let d = dir("causes");
    let (src, _) = source(&d);
    let stray = d.join("stray-summary.mcap");
    let edited = std::cell::Cell::new(None);
    support::rewrite(
        &src,
        &stray,
        |m| {
            if m.channel.topic == "/summary" && edited.get().is_none() {
                let mut doc: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                doc["case_id"] = serde_json::json!(99);
                m.data = Cow::Owned(serde_json::to_vec(&doc).unwrap());
                edited.set(Some(m.sequence));
            }
        },
        |_, _| 0,
    );
    let v = verify(&stray, true).unwrap();
    assert_eq!(v.verdict.label(), "invalid");
    let named: Vec<&String> = v
        .problems
        .iter()
        .filter(|l| l.ends_with("names case 99, which no /case message before it announces"))
        .collect();
    assert_eq!(named.len(), 1, "{:?}", v.problems);
    assert!(named[0].starts_with(&format!("/summary message #{} ", edited.get().unwrap())), "{}", named[0]);

    let foreign = d.join("foreign-topic.mcap");
    support::rewrite(
        &src,
        &foreign,
        |_| {},
        |w, last| {
            let channel = Arc::new(mcap::Channel {
                id: 200,
                topic: "/telemetry".to_owned(),
                schema: None,
                message_encoding: "json".to_owned(),
                metadata: BTreeMap::new(),
            });
            w.write(&mcap::Message {
                channel,
                sequence: last.0 + 1,
                log_time: last.1 + 1,
                publish_time: last.1 + 1,
                data: Cow::Borrowed(b"{}"),
            })
            .unwrap();
            1
        },
    );
    let v = verify(&foreign, true).unwrap();
    assert_eq!(v.verdict.label(), "invalid");
    assert_eq!(
        v.problems
            .iter()
            .filter(|l| l.contains("unknown topic /telemetry (not a gearsfd topic of this schema version)"))
            .count(),
        1,
        "{:?}",
        v.problems
    );
}

/// `verify` refuses a metadata record whose configuration is not TOML or whose plan is not JSON.
#[test]
fn verify_names_metadata_that_is_not_toml_or_not_json() {
    use gearsfd::record::{RunInfo, Writer, WriterOptions};
    let d = dir("metadata");
    for (name, run, line) in [
        (
            "not-toml.mcap",
            RunInfo { config_toml: "[study\nspeeds = 3".into(), case_slots: 1, ..RunInfo::default() },
            "the `gearsfd` metadata record's config_toml is not TOML: ",
        ),
        (
            "not-json.mcap",
            RunInfo {
                config_toml: "[study]\n".into(),
                plan_json: Some("{\"kind\": ".into()),
                case_slots: 1,
                ..RunInfo::default()
            },
            "the `gearsfd` metadata record's plan is not JSON: ",
        ),
    ] {
        let p = d.join(name);
        let mut w =
            Writer::create(&p, &run, WriterOptions { replace: true, ..WriterOptions::default() }).unwrap();
        let c = support::plan(&["with_sfd"], &[Direction::Forward], &[2000.0]);
        w.write(&support::case_info(&c[0])).unwrap();
        w.finish().unwrap();
        let v = verify(&p, true).unwrap();
        assert_eq!(v.verdict.label(), "invalid", "{name}");
        assert!(v.problems.iter().any(|l| l.starts_with(line)), "{name}: {:?}", v.problems);
    }
}
