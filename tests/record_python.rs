//! Cross-check with the official Python readers (README, "Verification"): the sample recording passes
//! `tools/python/validate_recording.py` (mcap + jsonschema), and a truncated copy fails it.
//!
//! Needs the interpreter named by `GEARSFD_PYTHON` (default `python3`) with `mcap` and `jsonschema`
//! (`tools/python/requirements.txt`); without them the test fails (`tools/test.sh` installs them).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod record_support;

use std::process::Command;

use gearsfd::record::{Writer, WriterOptions};

fn python() -> String {
    let py = std::env::var("GEARSFD_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let ok =
        Command::new(&py).args(["-c", "import mcap, jsonschema"]).output().is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "this test needs Python {py:?} with mcap and jsonschema (tools/python/requirements.txt, set \
         GEARSFD_PYTHON; tools/test.sh does both)"
    );
    py
}

#[test]
fn python_validator_accepts_the_sample_and_rejects_a_truncated_copy() {
    let py = python();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("python-sample.mcap");
    let mut w = Writer::create(
        &path,
        &record_support::run_info(),
        WriterOptions { replace: true, ..WriterOptions::default() },
    )
    .unwrap();
    let n = record_support::write_recording(&mut w, 2, 16, 32).unwrap();
    w.finish().unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/python/validate_recording.py");
    let out = Command::new(&py).arg(&script).arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains(&format!("total\t{n}")), "{stdout}");
    assert!(stdout.contains("/state\t34"), "{stdout}");

    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.join("python-cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = Command::new(&py).arg(&script).arg(&cut).output().unwrap();
    assert!(!out.status.success(), "a truncated file must fail validation");
}

/// `tools/python/read_example.py` on a single run's recording (its plan is of kind `run`: one case, no
/// speed grid, no chains) prints the plan line, the case and its history, with the speed and sample count
/// of the run.
#[test]
fn python_reading_example_reads_a_single_run() {
    let py = python();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("python-example-run.mcap");
    let o = Command::new(env!("CARGO_BIN_EXE_gearsfd"))
        .args(["run", "--rpm", "8000", "--periods", "4", "--no-sfd", "--force", "--out"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/python/read_example.py");
    let out = Command::new(&py).arg(&script).arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("plan: run, 1 case\n"), "{stdout}");
    assert!(stdout.contains("  8000.0 rpm"), "{stdout}");
    // 4 recorded periods × 32 samples per period, plus the closing sample
    assert!(stdout.contains("case 0: 129 samples"), "{stdout}");
}
