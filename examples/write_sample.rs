//! Write a small synthetic gearsfd recording (every topic, made-up numbers) so the Python
//! validator and the reading example can be checked without running a simulation:
//!
//! ```text
//! cargo run --example write_sample -- out.mcap
//! python3 tools/python/validate_recording.py out.mcap
//! ```

#[path = "../tests/record_support/mod.rs"]
mod record_support;

use anyhow::Context;
use gearsfd::record::{Writer, WriterOptions};

fn main() -> anyhow::Result<()> {
    let path = std::env::args_os().nth(1).context("usage: write_sample OUT.mcap")?;
    let mut writer = Writer::create(&path, &record_support::run_info(), WriterOptions::default())
        .with_context(|| format!("creating {}", path.to_string_lossy()))?;
    // 2 cases × 64 periods × 32 samples, in blocks of one period, as the producer's default.
    let n = record_support::write_recording(&mut writer, 2, 64, 32)?;
    let summary = writer.finish().context("finishing the recording")?;
    eprintln!("wrote {n} messages in {} chunks to {}", summary.chunk_count, path.to_string_lossy());
    Ok(())
}
