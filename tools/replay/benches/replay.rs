//! Replay time and .rrd size: the committed single run, and a synthetic 40-case study at the
//! producer's default sampling (2048 state samples, 8 pressure fields of 72 × 13 per damper).
//! Run: `cargo bench -p gearsfd-replay`; the .rrd sizes are printed once before the timings.
#![allow(clippy::unwrap_used, clippy::expect_used)] // benchmarks may panic

#[path = "../tests/support/mod.rs"]
mod support;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use gearsfd::record::Reader;
use gearsfd::vocab::Direction;
use gearsfd_replay::mapping::{case_views, map_recording};
use gearsfd_replay::sink;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join("gearsfd-replay-bench");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The 40-case study: with and without SFD, forward and backward, 10 speeds 1000–10000 rpm.
fn study() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let speeds: Vec<f64> = (1..=10).map(|i| 1000.0 * i as f64).collect();
        let cases =
            support::plan(&["with_sfd", "without_sfd"], &[Direction::Forward, Direction::Backward], &speeds);
        let path = dir().join("study-40.mcap");
        support::write_study_sized(&path, &cases, support::DEFAULT_RUN);
        path
    })
}

fn replay_to_rrd(mcap: &Path, rrd: &Path) -> u64 {
    let reader = Reader::open(mcap).unwrap();
    let ids: Vec<u32> = case_views(&reader).unwrap().iter().map(|v| v.info.case_id).collect();
    let rec = rerun::RecordingStreamBuilder::new("gearsfd-bench").save(rrd).unwrap();
    for item in map_recording(&reader, &ids).unwrap() {
        sink::send(&rec, &item).unwrap();
    }
    rec.flush_blocking().unwrap();
    drop(rec);
    std::fs::metadata(rrd).unwrap().len()
}

fn main() {
    for (name, mcap) in [("reference run", support::reference()), ("40-case study", study().to_path_buf())] {
        let size = replay_to_rrd(&mcap, &dir().join("size.rrd"));
        eprintln!(
            "{name}: {} → .rrd {:.2} MB (MCAP {:.2} MB)",
            mcap.display(),
            size as f64 / 1e6,
            std::fs::metadata(&mcap).unwrap().len() as f64 / 1e6
        );
    }
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn map_reference_run() -> usize {
    let reader = Reader::open(support::reference()).unwrap();
    map_recording(&reader, &[0]).unwrap().len()
}

#[divan::bench(sample_count = 10)]
fn replay_reference_run_to_rrd() -> u64 {
    replay_to_rrd(&support::reference(), &dir().join("reference.rrd"))
}

#[divan::bench(sample_count = 3)]
fn replay_40_case_study_to_rrd() -> u64 {
    replay_to_rrd(study(), &dir().join("study-40.rrd"))
}
