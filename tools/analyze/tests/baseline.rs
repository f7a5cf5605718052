//! The readers' verdicts on recordings written before the results layer existed (tests/data/README.md):
//! `summary --json`, `verify` and `export --format json` print, byte for byte, what the commit that wrote
//! them printed — for a small study, a small map, the reference run and the schema-1 fixture.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use std::path::PathBuf;
use std::process::Command;

fn repository() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const FILES: [&str; 4] = [
    "tests/data/small-study.mcap",
    "tests/data/small-map.mcap",
    "recordings/reference/run-8000rpm.mcap",
    "tools/analyze/tests/data/run-8000rpm-schema1.mcap",
];

/// `gearsfd-analyze ARGS FILE` run from the repository root (the paths as the golden files name them).
fn output_of(args: &[&str], file: &str) -> (Option<i32>, Vec<u8>) {
    let o = Command::new(env!("CARGO_BIN_EXE_gearsfd-analyze"))
        .current_dir(repository())
        .args(args)
        .arg(file)
        .output()
        .unwrap();
    (o.status.code(), o.stdout)
}

fn check(args: &[&str], suffix: &str) {
    let mut differing = Vec::new();
    for file in FILES {
        let stem = file.rsplit('/').next().unwrap().trim_end_matches(".mcap");
        let golden = repository().join(format!("tests/data/golden/{stem}.{suffix}"));
        let expected = std::fs::read(&golden).unwrap();
        let (code, got) = output_of(args, file);
        assert_eq!(code, Some(0), "{args:?} {file}");
        if got != expected {
            let at =
                got.iter().zip(&expected).position(|(a, b)| a != b).unwrap_or(got.len().min(expected.len()));
            let show = |v: &[u8]| {
                String::from_utf8_lossy(&v[at.saturating_sub(80)..(at + 80).min(v.len())]).into_owned()
            };
            differing.push(format!(
                "{file}: {} bytes vs {} expected, first difference at byte {at}:\n  now:      {:?}\n  expected: {:?}",
                got.len(),
                expected.len(),
                show(&got),
                show(&expected)
            ));
        }
    }
    assert!(differing.is_empty(), "gearsfd-analyze {args:?} changed:\n{}", differing.join("\n"));
}

#[test]
fn summary_json_is_unchanged() {
    check(&["summary", "--json"], "summary.json");
}

#[test]
fn verify_is_unchanged() {
    check(&["verify"], "verify.txt");
}

#[test]
fn export_json_is_unchanged() {
    check(&["export", "--format", "json"], "export.json");
}
