//! `gearsfd-analyze`: reanalysis of gearsfd recordings (MCAP) without re-simulating.
//!
//! Everything here reads a recording through [`gearsfd::record::RecordingStream`], which holds one record at
//! a time: [`scan`] groups the messages per case as they stream past and keeps, per case, only what the
//! command asked for (see [`cases`] for what the grouping assumes). The numerics are reused from
//! `gearsfd::analysis` (FFT, windows, motion classification), the producer's rules are the library's own
//! results layer (`gearsfd::results`: the class decision, the point summaries, the sweep rules and the
//! plan-level messages), and numerics live here only when only a reader needs them (interpolated spectral
//! peaks, the data-driven Lyapunov exponent). Nothing here names the producer's `sweep`, `case`, `model`
//! or `integrate` (tests/architecture.rs).
//!
//! Layers, one way: [`recording`] (opening, status, errors naming the file) and [`schemas`] (the published
//! schemas of each version) → [`cases`] (per-case grouping, with the library's sweep-level point summaries)
//! → numerics ([`peaks`], [`datalyap`], [`kdtree`]) → products ([`summary`], [`verify`], [`spectrum`],
//! [`classify`], [`sweep`], [`figures`], [`report`], [`export`]). The binary (`src/main.rs`, one module per
//! subcommand in `src/cmd/`) only parses arguments, calls one function, prints and picks the exit code.

pub mod cases;
pub mod classify;
pub mod datalyap;
pub mod export;
pub mod figures;
pub mod kdtree;
pub mod peaks;
pub mod progress;
pub mod recording;
pub mod report;
pub mod schemas;
pub mod select;
pub mod spectrum;
pub mod summary;
pub mod sweep;
pub mod validated;
pub mod verify;

pub use cases::{CaseData, Keep, Scan, ScanOptions, scan};
pub use recording::{AnalyzeError, Status};
