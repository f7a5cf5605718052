//! The binary on bad input and selectors: each error names the file and the problem (exact
//! text), with the contract's exit codes (1 failure, 2 usage, 3 recovered input).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use support::tools::{replay, text};

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn missing_file() {
    let p = tmp("missing.mcap");
    let out = replay(&[s(&p), "--save", s(&tmp("missing.rrd"))]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(text(&out.stderr), format!("gearsfd-replay: {}: no such file\n", p.display()));
    assert!(!tmp("missing.rrd").exists());
}

#[test]
fn a_missing_file_whose_partial_exists_is_named() {
    // `replay lone.mcap` while only `lone.mcap.partial` exists names the unfinished recording
    let p = tmp("lone.mcap");
    let partial = gearsfd::record::partial_path(&p);
    std::fs::copy(support::reference(), &partial).unwrap();
    let out = replay(&[s(&p), "--save", s(&tmp("lone.rrd"))]);
    std::fs::remove_file(&partial).unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text(&out.stderr),
        format!(
            "gearsfd-replay: {}: no such file, but {} exists: the recording is unfinished (its producer is still \
             writing it, or was killed or failed); give that file to read what it holds\n",
            p.display(),
            partial.display()
        )
    );
    assert!(!tmp("lone.rrd").exists());
}

#[test]
fn directory() {
    let p = tmp("a-directory.mcap");
    std::fs::create_dir_all(&p).unwrap();
    let out = replay(&[s(&p), "--save", s(&tmp("dir.rrd"))]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text(&out.stderr),
        format!("gearsfd-replay: {}: is a directory, not an MCAP recording\n", p.display())
    );
}

#[test]
fn not_mcap() {
    let p = tmp("notes.mcap");
    std::fs::write(&p, "speed_rpm,x1_m\n8000,1e-6\n").unwrap();
    let out = replay(&[s(&p), "--save", s(&tmp("notes.rrd"))]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text(&out.stderr),
        format!(
            "gearsfd-replay: {}: not an MCAP file (missing MCAP magic bytes at the start)\n",
            p.display()
        )
    );
}

#[test]
fn foreign_producer() {
    let p = tmp("foreign.mcap");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
        let mut w = mcap::WriteOptions::new().library("foreign-tool").create(file).unwrap();
        let schema = w.add_schema("Point", "jsonschema", b"{}").unwrap();
        let channel = w.add_channel(schema, "/points", "json", &BTreeMap::new()).unwrap();
        let header =
            mcap::records::MessageHeader { channel_id: channel, sequence: 1, log_time: 1, publish_time: 1 };
        w.write_to_known_channel(&header, br#"{"x": 1}"#).unwrap();
        w.finish().unwrap();
    }
    let out = replay(&[s(&p), "--save", s(&tmp("foreign.rrd"))]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text(&out.stderr),
        format!(
            "gearsfd-replay: {}: not a gearsfd recording (no `gearsfd` metadata record; header library \"foreign-tool\")\n",
            p.display()
        )
    );
}

#[test]
fn truncated_recording_replays_the_complete_chunks_and_exits_3() {
    let (full, _) = support::default_study(&tmp(""), "truncate-source.mcap");
    let bytes = std::fs::read(&full).unwrap();
    let cut = tmp("truncated.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let reader = gearsfd::record::Reader::open(&cut).unwrap();
    let n = reader.message_count();
    let cases = reader.cases().unwrap().len();
    // the replay reads through the validated stream: its warnings are `verify`'s problems
    let verified = gearsfd_analyze::verify::verify(&cut, true).unwrap();
    assert_eq!(verified.verdict.exit_code(), 3);
    assert!(n > 0 && cases < 12, "{n} messages, {cases} cases");
    let rrd = tmp("truncated.rrd");
    let out = replay(&[s(&cut), "--save", s(&rrd), "--quiet"]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    let stderr = text(&out.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 2, "{stderr}");
    assert_eq!(verified.problems.len(), 1, "{:?}", verified.problems);
    assert_eq!(lines[0], format!("gearsfd-replay: warning: {}", verified.problems[0]));
    assert!(lines[0].contains("the file is cut"), "{stderr}");
    assert_eq!(
        lines[1],
        format!(
            "gearsfd-replay: {}: recovered input: only the complete chunks were read ({n} messages); replayed what is complete",
            cut.display()
        )
    );
    let stdout = text(&out.stdout);
    assert!(
        stdout.starts_with(&format!("{}: replayed {cases} of {cases} cases (", cut.display())),
        "{stdout}"
    );
    assert!(std::fs::metadata(&rrd).unwrap().len() > 1000);
}

#[test]
fn a_sink_is_required() {
    let out = replay(&[s(&support::reference())]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("error: the following required arguments were not provided:\n  <--save <OUT.rrd>|--connect [<URL>]|--spawn>"), "{stderr}");
    let out = replay(&[s(&support::reference()), "--save", "a.rrd", "--spawn"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("error: the argument '--save <OUT.rrd>' cannot be used with '--spawn'"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn selectors_that_match_nothing_are_usage_errors() {
    let reference = support::reference();
    let out = replay(&[s(&reference), "--save", s(&tmp("nomatch.rrd")), "--rpm", "4000"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        text(&out.stderr),
        format!(
            "gearsfd-replay: {}: no case matches --rpm 4000; the file has 1 cases (case 0: 8000 rpm, damper sfd, direction none)\n",
            reference.display()
        )
    );
    let out = replay(&[s(&reference), "--save", s(&tmp("conflict.rrd")), "--case", "0", "--rpm", "8000"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn large_files_need_a_selector_or_all() {
    let speeds: Vec<f64> = (0..51).map(|i| 1000.0 + 100.0 * i as f64).collect();
    let cases = support::plan(&["without_sfd"], &[gearsfd::vocab::Direction::Forward], &speeds);
    let p = tmp("fifty-one.mcap");
    support::write_study(&p, &cases);
    let rrd = tmp("fifty-one.rrd");
    let out = replay(&[s(&p), "--save", s(&rrd)]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        text(&out.stderr),
        format!(
            "gearsfd-replay: {}: the file has 51 cases and an estimated .rrd of 1 MB (limits without --all: 50 cases, 500 MB); \
             select with --case ID, or --rpm N --damper D --direction R, or pass --all to replay everything\n",
            p.display()
        )
    );
    let out = replay(&[s(&p), "--save", s(&rrd), "--rpm", "1500"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).starts_with(&format!("{}: replayed 1 of 51 cases (", p.display())));
    // Progress on a non-terminal stderr: one line per finished tenth.
    let out = replay(&[s(&p), "--save", s(&rrd), "--all"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stderr = text(&out.stderr);
    let progress: Vec<&str> =
        stderr.lines().filter(|l| l.starts_with("gearsfd-replay: ") && l.ends_with(" cases)")).collect();
    assert_eq!(progress.len(), 10, "{stderr}");
    assert_eq!(progress[9], "gearsfd-replay: 100% (51 of 51 cases)");
    assert!(text(&out.stdout).starts_with(&format!("{}: replayed 51 of 51 cases (", p.display())));
}

#[test]
fn quiet_and_a_closed_stdout_exit_0_silently() {
    let rrd = tmp("closed-stdout.rrd");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearsfd-replay"))
        .args([s(&support::reference()), "--save", s(&rrd), "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(text(&out.stderr), "");
    assert!(std::fs::metadata(&rrd).unwrap().len() > 100_000);
}

#[test]
fn connect_without_a_viewer_fails_at_once() {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let started = std::time::Instant::now();
    let out = replay(&[s(&support::reference()), "--connect", &url]);
    assert_eq!(out.status.code(), Some(1));
    assert!(started.elapsed().as_secs() < 10, "{:?}", started.elapsed());
    assert_eq!(
        text(&out.stderr),
        format!(
            "gearsfd-replay: no Rerun viewer at {url}: Connection refused (os error 111) (start one with `rerun`, or use --spawn or --save)\n"
        )
    );
}

/// A topic of a newer schema (version 3's `/map`) is ignored with a one-line notice on stderr,
/// never an error: the replay completes (exit 0) with the entities of the same file without it.
#[test]
fn unknown_topics_get_a_notice_and_the_replay_completes() {
    let (src, _) = support::default_study(&tmp(""), "future-src.mcap");
    let p = tmp("future.mcap");
    support::write_future(&src, &p);
    let rrd = tmp("future.rrd");
    let out = replay(&[s(&p), "--save", s(&rrd), "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(
        text(&out.stderr),
        format!(
            "gearsfd-replay: notice: {}: ignored 1 topic this replay does not know: /map (2 messages)\n",
            p.display()
        )
    );
    let line = text(&out.stdout);
    // The study's 532 entities (tests/mapping.rs counts them), all 12 cases.
    assert!(line.starts_with(&format!("{}: replayed 12 of 12 cases (532 entities, ", p.display())), "{line}");
    assert!(std::fs::metadata(&rrd).unwrap().len() > 100_000);
    // The same file without the topic: no notice.
    let out = replay(&[s(&src), "--save", s(&tmp("future-src.rrd")), "--quiet"]);
    assert_eq!((out.status.code(), text(&out.stderr)), (Some(0), String::new()));
}
