//! One-way layers (house style §2, README, "Layout"), checked by scanning the sources for the paths they
//! name: `crate::MODULE` inside the library, `gearsfd::MODULE` in the producer's CLI (`src/bin`) and the
//! readers (`tools/*/src`). A rule that a change breaks fails here with the file and the path.
//!
//! | code | may name |
//! |---|---|
//! | `vocab` | nothing |
//! | `integrate`, `sfd` | nothing |
//! | `analysis` | `integrate`, `vocab` |
//! | `model` | `integrate`, `sfd` |
//! | `record` | `vocab` |
//! | `config` | `model`, `sfd`, `vocab` |
//! | `results` | `vocab`, `record`, `analysis`, `config` |
//! | `case` | the layers above and `results` |
//! | `produce` | the layers above and `case` |
//! | `sweep` | everything below it |
//! | `src/bin` (the CLI) | any layer, but of `record` only its message types, a recording's paths and the Ctrl-C flag: never its reader, writer, stream, writer thread or equality |
//! | `tools/analyze/src` | `record`, `results`, `analysis`, `config`, `vocab` |
//! | `tools/replay/src` | `record`, `results`, `vocab` |
#![allow(clippy::unwrap_used, clippy::expect_used)]
use std::path::{Path, PathBuf};

/// Modules of the library and the other modules each may name.
const ALLOWED: &[(&str, &[&str])] = &[
    ("vocab", &[]),
    ("integrate", &[]),
    ("sfd", &[]),
    ("analysis", &["integrate", "vocab"]),
    ("model", &["integrate", "sfd"]),
    ("record", &["vocab"]),
    ("config", &["model", "sfd", "vocab"]),
    ("results", &["vocab", "record", "analysis", "config"]),
    ("case", &["vocab", "integrate", "sfd", "model", "analysis", "config", "results"]),
    ("produce", &["vocab", "integrate", "sfd", "model", "analysis", "config", "results", "case", "record"]),
    (
        "sweep",
        &["vocab", "integrate", "sfd", "model", "analysis", "record", "config", "results", "case", "produce"],
    ),
];
const MODULES: &[&str] = &[
    "vocab",
    "integrate",
    "sfd",
    "analysis",
    "model",
    "record",
    "config",
    "results",
    "case",
    "produce",
    "sweep",
];

/// What the readers may name of the library.
const READERS: &[(&str, &[&str])] = &[
    ("tools/analyze/src", &["record", "results", "analysis", "config", "vocab"]),
    ("tools/replay/src", &["record", "results", "vocab"]),
];

/// What the CLI may not name of `record`: the machinery behind a recording (its path and messages are
/// fine).
const CLI_RECORD_FORBIDDEN: &[&str] = &[
    "reader",
    "writer",
    "stream",
    "thread",
    "equal",
    "Reader",
    "Writer",
    "WriterOptions",
    "WriterThread",
    "AnyMessage",
    "RunInfo",
    "RecordingStream",
    "RawMessage",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    sources(dir, &mut files);
    files.sort();
    files
}

fn files_of(module: &str) -> Vec<PathBuf> {
    let src = root().join("src");
    let mut files = files_under(&src.join(module));
    let single = src.join(format!("{module}.rs"));
    if single.exists() {
        files.push(single);
    }
    files
}

/// The modules a text names under `prefix` (`crate::` or `gearsfd::`), with what follows each.
fn named<'a>(text: &'a str, prefix: &str) -> Vec<(&'a str, &'a str)> {
    let mut out = Vec::new();
    for (at, _) in text.match_indices(prefix) {
        // not a longer identifier ending in the prefix (`my_crate::`)
        if text[..at].chars().next_back().is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let rest = &text[at + prefix.len()..];
        let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
        out.push((&rest[..end], &rest[end..]));
    }
    out
}

#[test]
fn layers_only_depend_downwards() {
    let mut checked = 0;
    for (module, allowed) in ALLOWED {
        for file in files_of(module) {
            let text = std::fs::read_to_string(&file).unwrap();
            for other in MODULES.iter().filter(|m| *m != module) {
                let names = named(&text, "crate::").iter().any(|(m, _)| m == other)
                    || text.contains(&format!("super::super::{other}"));
                assert!(
                    !names || allowed.contains(other),
                    "{} names crate::{other}, but `{module}` may only depend on {allowed:?}",
                    file.display()
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 60, "only {checked} files found: is the layout still src/<module>/?");
}

#[test]
fn the_readers_need_no_producer_internals() {
    for (dir, allowed) in READERS {
        let files = files_under(&root().join(dir));
        assert!(files.len() >= 5, "{dir}: only {} files", files.len());
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            for (m, _) in named(&text, "gearsfd::") {
                assert!(
                    allowed.contains(&m),
                    "{} names gearsfd::{m}, but {dir} may only name {allowed:?}",
                    file.display()
                );
            }
        }
    }
}

#[test]
fn the_cli_reaches_recordings_through_the_library() {
    let files = files_under(&root().join("src/bin"));
    assert!(files.len() >= 8, "only {} CLI files", files.len());
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for (m, rest) in named(&text, "gearsfd::") {
            if m != "record" {
                continue;
            }
            // the names after `gearsfd::record::`: one path segment or a `{…}` list
            let rest = rest.strip_prefix("::").unwrap_or("");
            let list = match rest.strip_prefix('{') {
                Some(r) => &r[..r.find('}').unwrap_or(r.len())],
                None => {
                    &rest[..rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len())]
                }
            };
            for name in list.split(',').map(|n| n.trim().split("::").next().unwrap_or("").trim()) {
                assert!(
                    !CLI_RECORD_FORBIDDEN.contains(&name),
                    "{} names gearsfd::record::{name}: the CLI records and reads through produce, sweep and results",
                    file.display()
                );
            }
        }
    }
}

#[test]
fn the_scanner_sees_what_it_must_refuse() {
    // the rules above would pass vacuously if the scanner missed a path
    let text = "use gearsfd::record::{Reader, partial_path};\nlet x = crate::sweep::study::run();";
    let g = named(text, "gearsfd::");
    assert_eq!(g, [("record", "::{Reader, partial_path};\nlet x = crate::sweep::study::run();")]);
    assert_eq!(named(text, "crate::").iter().map(|(m, _)| *m).collect::<Vec<_>>(), ["sweep"]);
    assert!(named("my_crate::sweep", "crate::").is_empty());
}

#[test]
fn only_config_parses_toml() {
    for module in MODULES.iter().filter(|m| **m != "config") {
        for file in files_of(module) {
            let text = std::fs::read_to_string(&file).unwrap();
            assert!(!text.contains("toml::"), "{} uses the toml crate: only `config` may", file.display());
        }
    }
}

#[test]
fn public_error_enums_are_non_exhaustive_and_message_enums_are_not() {
    // an error may gain a variant without breaking callers; a message enum (a recorded word) must break
    // the readers' builds when it gains one, so that no reader ignores a new class
    let mut errors = 0;
    for file in files_under(&root().join("src")) {
        let text = std::fs::read_to_string(&file).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let Some(name) = line.strip_prefix("pub enum ").and_then(|r| r.split([' ', '<']).next()) else {
                continue;
            };
            let attrs: Vec<&str> = lines[..i]
                .iter()
                .rev()
                .take_while(|l| l.starts_with('#') || l.starts_with("///"))
                .copied()
                .collect();
            let non_exhaustive = attrs.iter().any(|a| a.contains("non_exhaustive"));
            if name.ends_with("Error") {
                errors += 1;
                assert!(
                    non_exhaustive,
                    "{}: pub enum {name} is an error: mark it #[non_exhaustive]",
                    file.display()
                );
            } else if file.starts_with(root().join("src/record")) || file.ends_with("vocab.rs") {
                assert!(!non_exhaustive, "{}: message enum {name} must stay exhaustive", file.display());
            }
        }
    }
    assert!(errors >= 10, "only {errors} public error enums found");
}
