//! Write the synthetic study of the tests at the producer's default sampling, for benchmarks:
//! `cargo run -p gearsfd-replay --example synthetic_study -- OUT.mcap [SPEEDS]` writes
//! 4 × SPEEDS cases (with and without SFD, forward and backward; default 10 speeds,
//! 1000–10000 rpm), each with 2048 state samples and 8 pressure fields of 72 × 13 per damper.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a benchmark helper

#[path = "../tests/support/mod.rs"]
mod support;

use gearsfd::vocab::Direction;

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(out) = args.next() else {
        eprintln!("usage: synthetic_study OUT.mcap [SPEEDS]");
        std::process::exit(2);
    };
    let n: usize = args.next().map_or(10, |s| s.parse().expect("SPEEDS is a number"));
    let speeds: Vec<f64> = (1..=n).map(|i| 1000.0 * i as f64).collect();
    let cases =
        support::plan(&["with_sfd", "without_sfd"], &[Direction::Forward, Direction::Backward], &speeds);
    support::write_study_sized(std::path::Path::new(&out), &cases, support::DEFAULT_RUN);
    println!("{out}: {} cases", cases.len());
}
