//! Replays of recordings written before the results layer existed (tests/data/README.md) equal, by
//! `rerun rrd compare --unordered` (rerun-sdk 0.36.3, the interpreter named by `GEARSFD_PYTHON`), the .rrd
//! files the commit that wrote them produced (`tests/data/golden/NAME.rrd.gz`).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use support::tools::{self, python, text};

fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("baseline-{name}"))
}

/// The golden .rrd of `stem`, decompressed into the scratch directory.
fn golden(stem: &str) -> PathBuf {
    let gz = std::fs::read(repository().join(format!("tests/data/golden/{stem}.rrd.gz"))).unwrap();
    let out = scratch(&format!("{stem}-golden.rrd"));
    let mut child = Command::new("gzip")
        .arg("-dc")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("gzip (Debian's gzip package) decompresses the golden files");
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || std::io::Write::write_all(&mut stdin, &gz));
    let o = child.wait_with_output().unwrap();
    feeder.join().unwrap().unwrap();
    assert!(o.status.success());
    std::fs::write(&out, o.stdout).unwrap();
    out
}

/// The `rerun` executable of rerun-sdk (its exit code tells the verdict; `python -m rerun_cli` exits 0
/// even when the comparison fails).
fn rerun_cli() -> PathBuf {
    let o = Command::new(python())
        .args([
            "-c",
            "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))",
        ])
        .output()
        .unwrap();
    PathBuf::from(text(&o.stdout).trim())
}

/// `rerun rrd compare --unordered A B`: equal, and what it printed.
fn compare(a: &Path, b: &Path) -> (bool, String) {
    let o = Command::new(rerun_cli()).args(["rrd", "compare", "--unordered"]).arg(a).arg(b).output().unwrap();
    let said = format!("{}{}", text(&o.stdout), text(&o.stderr));
    (o.status.success() && !said.contains("Error"), said)
}

#[test]
fn replays_of_the_baseline_recordings_are_unchanged() {
    tools::require(tools::rerun_sdk());
    let files = [
        ("small-study", "tests/data/small-study.mcap"),
        ("small-map", "tests/data/small-map.mcap"),
        ("run-8000rpm", "recordings/reference/run-8000rpm.mcap"),
    ];
    for (stem, file) in files {
        let rrd = scratch(&format!("{stem}.rrd"));
        // from the repository root with the path as the baseline named it (the config document shows it)
        let o = Command::new(env!("CARGO_BIN_EXE_gearsfd-replay"))
            .current_dir(repository())
            .args([file, "--save", rrd.to_str().unwrap(), "--quiet"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{file}: {}", text(&o.stderr));
        let (equal, why) = compare(&rrd, &golden(stem));
        assert!(equal, "{file}: the replay differs from the baseline's:\n{why}");
    }
}

#[test]
fn the_comparison_tells_two_replays_apart() {
    // the check above must be able to fail: two different recordings' replays differ
    tools::require(tools::rerun_sdk());
    let (equal, why) = compare(&golden("small-study"), &golden("small-map"));
    assert!(!equal, "rrd compare called a study's replay equal to a map's: {why}");
}
