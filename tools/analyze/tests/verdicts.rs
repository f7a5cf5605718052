//! `gearsfd-analyze verify` and `tools/python/validate_recording.py` give the same verdict on the same
//! damaged files (one shared verdict set), and each verdict is the expected one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use gearsfd::record::{Writer, WriterOptions, partial_path};
use gearsfd::vocab::Direction;
use support::{
    Synthetic, WriteMsg, analyze, python, python_script, reference, reference_v1, run_info, stdout, tmp,
};

fn cases(n: u32) -> Vec<Synthetic> {
    (0..n)
        .map(|id| Synthetic {
            id,
            speed_rpm: 3000.0 + 1000.0 * f64::from(id),
            direction: Direction::Forward,
            label: "with_sfd",
            branch_um: vec![10.0],
            lambda_1_s: -20.0,
            ..Default::default()
        })
        .collect()
}

fn small_chunks() -> WriterOptions {
    WriterOptions { chunk_size_bytes: 16 * 1024, replace: true, ..Default::default() }
}

/// The last line of stdout: `PATH: VERDICT`.
fn verdict_line(out: &str, path: &Path) -> String {
    let last = out.lines().last().unwrap_or_default();
    last.strip_prefix(&format!("{}: ", path.display())).unwrap_or(last).to_owned()
}

fn rust_verdict(path: &Path) -> (String, i32) {
    let o = analyze(&["verify", path.to_str().unwrap()]);
    (verdict_line(&stdout(&o), path), o.status.code().unwrap())
}

fn python_verdict(py: &str, path: &Path) -> (String, i32) {
    let o = Command::new(py).arg(python_script("validate_recording.py")).arg(path).output().unwrap();
    (verdict_line(&stdout(&o), path), o.status.code().unwrap())
}

fn flip(bytes: &[u8], at: usize) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at] ^= 0x01;
    b
}

#[test]
fn rust_and_python_verdicts_agree_on_damaged_recordings() {
    let py = python("mcap, jsonschema, zstandard");
    let dir = tmp("verdicts");
    let mut files: Vec<(PathBuf, String)> = Vec::new();
    let mut add = |name: &str, bytes: &[u8], expected: &str| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        files.push((p, expected.to_owned()));
    };

    // complete
    let complete = dir.join("complete.mcap");
    let mut w = Writer::create(&complete, &run_info(), small_chunks()).unwrap();
    for c in cases(4) {
        c.write(&mut w);
    }
    w.finish().unwrap();
    let good = std::fs::read(&complete).unwrap();

    // interrupted (Ctrl-C: the file is finished with status interrupted)
    let p = dir.join("interrupted-src.mcap");
    let flag = Arc::new(AtomicBool::new(true));
    let mut w = Writer::create(&p, &run_info(), small_chunks()).unwrap().with_interrupt(flag);
    for c in cases(2) {
        c.write(&mut w);
    }
    w.finish().unwrap();
    add("interrupted.mcap", &std::fs::read(&p).unwrap(), "interrupted");

    // killed: what a SIGKILL leaves after two finished cases (chunks flushed, no summary, no footer)
    let p = dir.join("killed-src.mcap");
    let mut w = Writer::create(&p, &run_info(), small_chunks()).unwrap();
    for c in cases(2) {
        c.write(&mut w);
    }
    // the live file of an open recording is FILE.partial
    let killed = std::fs::read(partial_path(&p)).unwrap();
    drop(w);
    add("killed.mcap", &killed, "truncated");
    // … under the name a killed producer leaves, and the finished name it never got
    add("left-by-kill.mcap.partial", &killed, "truncated");

    // a study point that failed (`/case` and `/failure`, no `/summary`): complete
    let p = dir.join("failed-point.mcap");
    let mut w = Writer::create(&p, &run_info(), small_chunks()).unwrap();
    for mut c in cases(3) {
        c.failed = c.id == 1;
        c.write(&mut w);
    }
    w.finish().unwrap();
    add("failed-point.mcap", &std::fs::read(&p).unwrap(), "complete");

    // a version-1-shaped message in a version-2 file (no `damper`, `start`, … in `/case`): invalid
    let p = dir.join("v1-message.mcap");
    let mut w = Writer::create(&p, &run_info(), small_chunks()).unwrap();
    let c = &cases(1)[0];
    for m in c.messages() {
        match m {
            support::Msg::Case(mut info) => {
                (info.damper, info.start, info.window_periods, info.poincare_points) =
                    (None, None, None, None);
                w.write(&info).unwrap();
            }
            other => other.write(&mut w),
        }
    }
    w.finish().unwrap();
    add("v1-message-in-v2-file.mcap", &std::fs::read(&p).unwrap(), "invalid");

    // the writer failed: dropped without finish (summary and footer, no end record)
    let p = dir.join("unfinished-src.mcap");
    {
        let mut w = Writer::create(&p, &run_info(), small_chunks()).unwrap();
        cases(1)[0].write(&mut w);
    }
    // an unfinished recording stays FILE.partial
    add("writer-failed.mcap", &std::fs::read(gearsfd::record::partial_path(&p)).unwrap(), "invalid");

    // a complete file with a case that has no /summary
    let p = dir.join("nosummary-src.mcap");
    let mut w = Writer::create(&p, &run_info(), small_chunks()).unwrap();
    w.write(&cases(1)[0].info()).unwrap();
    w.finish().unwrap();
    add("no-summary.mcap", &std::fs::read(&p).unwrap(), "invalid");

    // truncations at chosen places
    let len = good.len();
    add("cut-10pct.mcap", &good[..len / 10], "truncated");
    add("cut-50pct.mcap", &good[..len / 2], "truncated");
    add("cut-90pct.mcap", &good[..len * 9 / 10], "truncated");
    add("cut-in-footer.mcap", &good[..len - 20], "truncated");
    add("cut-in-magic.mcap", &good[..len - 3], "truncated");
    add("cut-in-header.mcap", &good[..12], "unreadable");
    // a kill while a chunk is written leaves its length at the writer's placeholder, 2^64 − 1: a cut in
    // both tools, while any other impossible length is damage
    let chunk_at = {
        let mut at = 8;
        loop {
            let len = u64::from_le_bytes(good[at + 1..at + 9].try_into().unwrap()) as usize;
            if good[at] == 0x06 {
                break at;
            }
            at += 9 + len;
        }
    };
    let mut placeholder = good[..chunk_at + 9 + 100].to_vec();
    placeholder[chunk_at + 1..chunk_at + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    add("chunk-length-placeholder.mcap", &placeholder, "truncated");
    let mut huge = good.clone();
    huge[chunk_at + 1..chunk_at + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
    add("chunk-length-bit-flip.mcap", &huge, "invalid");

    // flipped bytes: leading magic, header library ('g' of "gearsfd"), middle of the first chunk, summary
    add("flip-magic.mcap", &flip(&good, 0), "unreadable");
    let lib_at = 8 + 9 + 4 + 4; // magic, record prefix, empty profile string, library length
    assert_eq!(good[lib_at], b'g');
    add("flip-library.mcap", &flip(&good, lib_at), "invalid");
    // the header opcode becomes an unknown record: skipped, so the file has no header naming gearsfd
    add("flip-header-opcode.mcap", &flip(&good, 8), "invalid");
    add("flip-chunk.mcap", &flip(&good, len / 4), "invalid");
    // footer: a byte of summary_start, of the summary CRC (a flipped length byte elsewhere in the summary
    // makes a record run past the end of the file, which reads as a cut)
    add("flip-footer-start.mcap", &flip(&good, len - 8 - 20), "invalid");
    add("flip-footer-crc.mcap", &flip(&good, len - 8 - 1), "invalid");

    // appended data
    let mut twice = good.clone();
    twice.extend_from_slice(&good);
    add("appended-copy.mcap", &twice, "invalid");
    let mut extra = good.clone();
    extra.extend_from_slice(b"trailing bytes\n");
    add("appended-bytes.mcap", &extra, "invalid");

    // not a gearsfd recording
    add("not-mcap.mcap", b"hello, this is not an MCAP file at all\n", "unreadable");
    let foreign = dir.join("foreign.mcap");
    {
        let mut w =
            mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&foreign).unwrap())).unwrap();
        let ch = w.add_channel(0, "/other", "json", &Default::default()).unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader { channel_id: ch, sequence: 1, log_time: 1, publish_time: 1 },
            b"{}",
        )
        .unwrap();
        w.finish().unwrap();
    }
    files.push((foreign, "unreadable".into()));
    files.push((complete, "complete".into()));
    // the repository's reference recordings: schema version 2, and version 1 (old files stay readable)
    files.push((reference(), "complete".into()));
    files.push((reference_v1(), "complete".into()));
    files.push((dir.join("does-not-exist.mcap"), "unreadable".into()));
    // only the .partial exists: unreadable, and the problem names the .partial
    files.push((dir.join("left-by-kill.mcap"), "unreadable".into()));
    files.push((dir.clone(), "unreadable".into()));

    let mut report = Vec::new();
    for (path, expected) in &files {
        let (rv, rc) = rust_verdict(path);
        let (pv, pc) = python_verdict(&py, path);
        report.push(format!("{}: rust {rv:?} ({rc}), python {pv:?} ({pc})", path.display()));
        assert_eq!(rv, pv, "verdicts differ on {}:\n{}", path.display(), report.join("\n"));
        assert_eq!(rc, pc, "exit codes differ on {}", path.display());
        assert!(rv.starts_with(expected.as_str()), "{}: expected {expected}, got {rv}", path.display());
        let want_code = match expected.as_str() {
            "complete" => 0,
            "interrupted" | "truncated" => 3,
            _ => 1,
        };
        assert_eq!(rc, want_code, "{}: exit code", path.display());
    }
    // the problem of a missing FILE names its .partial, in both tools
    let left = dir.join("left-by-kill.mcap");
    let o = analyze(&["verify", left.to_str().unwrap()]);
    let partial = partial_path(&left);
    assert!(support::stderr(&o).contains(partial.to_str().unwrap()), "{}", support::stderr(&o));
    let o = Command::new(&py).arg(python_script("validate_recording.py")).arg(&left).output().unwrap();
    assert!(support::stderr(&o).contains(partial.to_str().unwrap()), "{}", support::stderr(&o));
    eprintln!("{}", report.join("\n"));
}

#[test]
fn truncated_verdict_counts_the_complete_chunks() {
    let dir = tmp("verdict-chunks");
    let p = dir.join("a.mcap");
    let mut w = Writer::create(&p, &run_info(), small_chunks()).unwrap();
    for c in cases(3) {
        c.write(&mut w);
    }
    w.finish().unwrap();
    let bytes = std::fs::read(&p).unwrap();
    let mut last = 0usize;
    for frac in [3usize, 5, 7, 9] {
        let cut = dir.join(format!("cut{frac}.mcap"));
        std::fs::write(&cut, &bytes[..bytes.len() * frac / 10]).unwrap();
        let (v, code) = rust_verdict(&cut);
        assert_eq!(code, 3, "{v}");
        let n: usize = v
            .strip_prefix("truncated: ")
            .and_then(|r| r.strip_suffix(" complete chunks recovered"))
            .and_then(|d| d.parse().ok())
            .unwrap_or_else(|| panic!("verdict {v:?}"));
        assert!(n >= last, "chunks recovered must not decrease with a later cut: {n} after {last}");
        last = n;
    }
    assert!(last >= 3, "a cut at 90 % keeps at least 3 chunks, got {last}");
}
