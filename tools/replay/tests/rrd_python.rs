//! The .rrd files written by `gearsfd-replay --save` checked by Rerun's own reader (Python
//! rerun-sdk 0.36.3, the interpreter named by `GEARSFD_PYTHON`): `rerun rrd verify`, then every
//! expected entity path with its row count (`tools/replay/check_rrd.py` over `RrdReader`).
//! Fails without rerun-sdk (`tools/test.sh` installs it).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod support;

use std::path::Path;
use std::process::Command;

use gearsfd::record::Reader;
use gearsfd_replay::items::rows_per_path;
use gearsfd_replay::mapping::{case_views, map_recording};
use support::tools::{self, python, replay, text};

fn manifest(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn verify_and_check(rrd: &Path, expected_tsv: &Path) -> String {
    let out = Command::new(python()).args(["-m", "rerun_cli", "rrd", "verify"]).arg(rrd).output().unwrap();
    let all = format!("{}{}", text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "rrd verify failed: {all}");
    assert!(all.contains("1 file verified without error."), "{all}");
    let out =
        Command::new(python()).arg(manifest("check_rrd.py")).arg(rrd).arg(expected_tsv).output().unwrap();
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", text(&out.stderr));
    stdout
}

#[test]
fn reference_rrd_verifies_with_every_entity_and_row_count() {
    tools::require(tools::rerun_sdk());
    let rrd = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reference.rrd");
    let out = replay(&[support::reference().to_str().unwrap(), "--save", rrd.to_str().unwrap(), "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = verify_and_check(&rrd, &manifest("tests/reference-entities.tsv"));
    assert!(stdout.ends_with("rrd check: 96 passed, 0 failed\n"), "{stdout}");
}

/// `--connect` streams to a running Rerun server: `rerun --test-receive` (127.0.0.1 only) takes
/// the messages and exits 0 once the client has gone.
#[test]
fn connect_streams_to_a_running_viewer() {
    tools::require(tools::rerun_sdk());
    let out = Command::new(python())
        .args([
            "-c",
            "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))",
        ])
        .output()
        .unwrap();
    let cli = text(&out.stdout).trim().to_owned();
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let mut receiver = Command::new(&cli)
        .args(["--bind", "127.0.0.1", "--port", &port.to_string(), "--test-receive"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        if started.elapsed().as_secs() > 30 {
            let _ = receiver.kill();
            panic!("rerun --test-receive did not listen on 127.0.0.1:{port}");
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let out = replay(&[support::reference().to_str().unwrap(), "--connect", &url]);
    if out.status.code() != Some(0) {
        let _ = receiver.kill();
        panic!("{}", text(&out.stderr));
    }
    assert!(
        text(&out.stdout).contains(&format!("replayed 1 of 1 cases (96 entities, 5927 rows) to {url}")),
        "{}",
        text(&out.stdout)
    );
    let done = receiver.wait_with_output().unwrap();
    let log = format!("{}{}", text(&done.stdout), text(&done.stderr));
    assert!(done.status.success(), "{log}");
    let received: usize = log
        .split("successfully receiving ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{log}"));
    assert!(received > 100, "{received} messages: {log}");
}

/// Replay `mcap` whole to an .rrd and check it against the mapping's own list of entities and
/// rows; returns the number of entities.
fn replay_and_check(mcap: &Path, name: &str) -> usize {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let reader = Reader::open(mcap).unwrap();
    let ids: Vec<u32> = case_views(&reader).unwrap().iter().map(|v| v.info.case_id).collect();
    let rows = rows_per_path(&map_recording(&reader, &ids).unwrap());
    let tsv = dir.join(format!("{name}-entities.tsv"));
    std::fs::write(&tsv, rows.iter().map(|(p, n)| format!("{p}\t{n}\n")).collect::<String>()).unwrap();

    let rrd = dir.join(format!("{name}.rrd"));
    let out = replay(&[mcap.to_str().unwrap(), "--save", rrd.to_str().unwrap(), "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let n_rows: usize = rows.values().sum();
    assert!(
        text(&out.stdout).contains(&format!(
            "replayed {} of {} cases ({} entities, {n_rows} rows)",
            ids.len(),
            ids.len(),
            rows.len()
        )),
        "{}",
        text(&out.stdout)
    );
    let stdout = verify_and_check(&rrd, &tsv);
    assert!(stdout.ends_with(&format!("rrd check: {} passed, 0 failed\n", rows.len())), "{stdout}");
    rows.len()
}

#[test]
fn study_rrd_verifies_with_every_entity_and_row_count() {
    tools::require(tools::rerun_sdk());
    let (mcap, cases) = support::default_study(Path::new(env!("CARGO_TARGET_TMPDIR")), "rrd-study.mcap");
    assert_eq!(cases.len(), 12);
    // 380 case entities (one failed point), 148 sweep-level, 4 recording-level (tests/mapping.rs
    // counts them).
    assert_eq!(replay_and_check(&mcap, "rrd-study"), 380 + 148 + 4);
}

/// A real small study (20 points computed by the library), in completion order in the file.
#[test]
fn real_study_rrd_verifies_with_every_entity_and_row_count() {
    tools::require(tools::rerun_sdk());
    let path = support::real_study();
    let n = replay_and_check(&path, "rrd-real-study");
    // Per case: 16 state series, 3 orbits, 3 sections, the unit circle, 2 Lyapunov histories
    // (the study's spectrum has 2 exponents) for a QR spectrum — none for Floquet-derived exponents,
    // which have no history —, the summary, and one entity per Floquet role the case recorded; no
    // pressure fields (the study samples none without --pressure-at). The recording level: config and
    // the two /sweep documents.
    let reader = Reader::open(&path).unwrap();
    let mut per_case = 0;
    for v in case_views(&reader).unwrap() {
        let floquet: Vec<gearsfd::record::FloquetResult> = reader.read_case(v.info.case_id).unwrap();
        let mut roles = Vec::new();
        for f in &floquet {
            if !roles.contains(&f.role) {
                roles.push(f.role);
            }
        }
        let lyapunov = reader.lyapunov(v.info.case_id).unwrap().unwrap();
        assert_eq!(lyapunov.exponents_1_s.len(), 2);
        assert!(reader.sfd_pressure(v.info.case_id).unwrap().is_empty());
        let histories = match lyapunov.method() {
            gearsfd::vocab::ExponentMethod::Qr => 2,
            gearsfd::vocab::ExponentMethod::Floquet => 0,
        };
        per_case += 16 + 3 + 3 + 1 + histories + 1 + roles.len();
    }
    let reader_rows = rows_per_path(&map_recording(&reader, &[]).unwrap());
    let sweep_level = reader_rows.keys().filter(|p| p.starts_with("sweep/")).count();
    assert_eq!(reader_rows.len(), sweep_level + 3);
    assert_eq!(n, per_case + sweep_level + 3, "{n} entities");
    // 2 dampers × 2 directions, each with at least the diagram, its class bars, λ1 and its
    // band, max|μ|, 6 PPV, 6 recorded PPV and 18 support forces.
    assert!(sweep_level >= 4 * (2 + 3 + 1 + 6 + 6 + 18), "{sweep_level}");
}

/// The schema-1 reference run still replays to a valid .rrd.
#[test]
fn schema_1_reference_rrd_verifies() {
    tools::require(tools::rerun_sdk());
    assert_eq!(replay_and_check(&support::reference_v1(), "rrd-reference-v1"), 64);
}
