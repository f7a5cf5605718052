//! Re-running the recorded commands of the baseline recordings (tests/data/README.md: a small study and a
//! small map written before the results layer existed) gives recordings equal to them by the library's
//! equality (`gearsfd::record::equal`), apart from what schema versions 4 and 5 add: the schema version
//! itself, the `/modes` messages, which must be there, `/stability/lyapunov.method` and the keys version 5
//! adds to the configuration (their defaults keep an old configuration's numbers).
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::config::RunConfig;
use gearsfd::record::Reader;
use gearsfd::record::equal::{Except, compare, compare_except};
use std::path::{Path, PathBuf};
use std::process::Command;

fn repository() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The file's recorded command line with `--out` pointing at `out`.
fn rerun_args(file: &Path, out: &Path) -> Vec<String> {
    let r = Reader::open(file).unwrap();
    let line = r.metadata().unwrap().command_line.clone();
    let mut args: Vec<String> = line.split_whitespace().skip(1).map(str::to_owned).collect();
    let at = args.iter().position(|a| a == "--out").expect("the recorded command names --out");
    args[at + 1] = out.to_str().unwrap().to_owned();
    args
}

fn rerun(stem: &str, modes: usize) {
    let file = repository().join(format!("tests/data/{stem}.mcap"));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("baseline-{stem}.mcap"));
    let _ = std::fs::remove_file(&out);
    let args = rerun_args(&file, &out);
    let o =
        Command::new(env!("CARGO_BIN_EXE_gearsfd")).current_dir(repository()).args(&args).output().unwrap();
    assert!(o.status.success(), "gearsfd {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    let (old, new) = (Reader::open(&file).unwrap(), Reader::open(&out).unwrap());
    assert_eq!(old.metadata().unwrap().schema_version, "3");
    assert_eq!(new.metadata().unwrap().schema_version, gearsfd::record::SCHEMA_VERSION);
    assert_eq!(new.modes().unwrap().len(), modes, "{stem}: one /modes per configuration");
    // plan_digest: since the third robustness round it hashes the configuration's settings, not the
    // recorded text with its range comments (which that round rewrote: integer bounds in digits)
    // config_toml: version 5 adds keys whose defaults, when a configuration lacks them, keep its numbers
    // (transient_orbit_tolerance = 0: full transients), and writes `lyapunov = true` as "always": the
    // configurations agree as this build reads them. /stability/lyapunov: version 5 adds `method` ("qr"
    // throughout: the configuration says "always"); the messages agree without it.
    let except = Except {
        topics: &["/modes", "/stability/lyapunov"],
        metadata: &["schema_version", "plan_digest", "config_toml"],
    };
    compare_except(&old, &new, &except).unwrap_or_else(|d| panic!("{stem}: the re-run differs: {d}"));
    let resolved = |r: &Reader| RunConfig::from_toml_str(&r.metadata().unwrap().config_toml).unwrap();
    assert_eq!(resolved(&old), resolved(&new), "{stem}: the configurations as this build reads them");
    assert!(old.metadata().unwrap().config_toml.contains("lyapunov = true"), "the old file's spelling");
    let lyapunov = |r: &Reader| -> Vec<serde_json::Value> {
        r.messages("/stability/lyapunov").map(|m| serde_json::from_slice(&m.data).unwrap()).collect()
    };
    let (mut lo, mut ln) = (lyapunov(&old), lyapunov(&new));
    // (the reader lists messages in file order, which the thread count decides; the equality orders them)
    lo.sort_by_key(|m| m["case_id"].as_u64());
    ln.sort_by_key(|m| m["case_id"].as_u64());
    assert!(!lo.is_empty());
    for m in &mut ln {
        assert_eq!(m["method"], "qr", "{stem}: lyapunov = \"always\"");
        m.as_object_mut().unwrap().remove("method");
    }
    assert_eq!(lo.len(), ln.len(), "{stem}: Lyapunov messages");
    for (a, b) in lo.iter().zip(&ln) {
        let differ: Vec<&String> = a
            .as_object()
            .unwrap()
            .iter()
            .filter(|(k, v)| b.get(k.as_str()) != Some(*v))
            .map(|(k, _)| k)
            .collect();
        assert!(
            differ.is_empty(),
            "{stem}: case {}: the Lyapunov message differs in {differ:?}",
            a["case_id"]
        );
        assert_eq!(a, b);
    }
    // the comparison is not vacuous: without the exceptions the files differ
    assert!(compare(&old, &new).is_err());
}

#[test]
fn the_small_study_is_reproduced() {
    rerun("small-study", 1);
}

#[test]
fn the_small_map_is_reproduced() {
    rerun("small-map", 2);
}
