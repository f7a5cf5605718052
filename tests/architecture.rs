//! One-way layers (house style §2, README, "Layout"): scans `crate::…` paths in each module's sources.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use std::path::Path;

/// Modules of the library and the other modules each may name.
const ALLOWED: &[(&str, &[&str])] = &[
    ("integrate", &[]),
    ("sfd", &[]),
    ("analysis", &["integrate"]),
    ("model", &["integrate", "sfd"]),
    ("record", &[]),
    ("config", &["model", "sfd"]),
    ("case", &["integrate", "sfd", "model", "analysis", "config"]),
    ("produce", &["integrate", "sfd", "model", "analysis", "config", "case", "record"]),
    ("sweep", &["integrate", "sfd", "model", "analysis", "record", "config", "case", "produce"]),
];
const MODULES: &[&str] =
    &["integrate", "sfd", "analysis", "model", "record", "config", "case", "produce", "sweep"];

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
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

fn files_of(module: &str) -> Vec<std::path::PathBuf> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src.join(module), &mut files);
    let single = src.join(format!("{module}.rs"));
    if single.exists() {
        files.push(single);
    }
    files
}

#[test]
fn layers_only_depend_downwards() {
    let mut checked = 0;
    for (module, allowed) in ALLOWED {
        for file in files_of(module) {
            let text = std::fs::read_to_string(&file).unwrap();
            for other in MODULES.iter().filter(|m| *m != module) {
                let named = text.contains(&format!("crate::{other}"))
                    || text.contains(&format!("super::super::{other}"));
                assert!(
                    !named || allowed.contains(other),
                    "{} names crate::{other}, but `{module}` may only depend on {allowed:?}",
                    file.display()
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 10, "only {checked} files found: is the layout still src/<module>/?");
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
