//! Recording throughput for state blocks: write (JSON encode + non-finite check + zstd + MCAP)
//! and read (linear scan + decompress + JSON decode), in MB/s of raw state data
//! (one sample = 16 f64 = 128 bytes) and samples/s; plus file size per recorded sample.
//!
//! The workload is the producer's default sampling (docs/outputs.md): 64 system periods × 32
//! samples per period per case, one block per period, here for 8 cases.
//!
//! `cargo bench --bench record`
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches may panic

#[path = "../tests/record_support/mod.rs"]
mod record_support;

use std::io::Cursor;

use divan::Bencher;
use divan::counter::{BytesCount, ItemsCount};
use gearsfd::record::{Reader, StateBlock, Writer, WriterOptions};

const CASES: u32 = 8;
const PERIODS: usize = 64;
const SAMPLES_PER_PERIOD: usize = 32;
const SAMPLES: usize = CASES as usize * PERIODS * SAMPLES_PER_PERIOD;
const SAMPLE_BYTES: usize = 16 * 8;

fn blocks() -> Vec<StateBlock> {
    let mut out = Vec::new();
    for case_id in 0..CASES {
        let dt_s = 1e-2 / SAMPLES_PER_PERIOD as f64 / (1.0 + case_id as f64);
        for p in 0..PERIODS {
            let t0_s = 0.1 + (p * SAMPLES_PER_PERIOD) as f64 * dt_s;
            out.push(record_support::state_block(case_id, t0_s, dt_s, SAMPLES_PER_PERIOD));
        }
    }
    out
}

fn write_all(blocks: &[StateBlock]) -> Vec<u8> {
    write_with(blocks, WriterOptions::default())
}

fn write_with(blocks: &[StateBlock], options: WriterOptions) -> Vec<u8> {
    let run = record_support::run_info();
    let sink = Cursor::new(Vec::with_capacity(8 << 20));
    let mut w = Writer::new(sink, "bench.mcap", &run, options).unwrap();
    let mut announced = None;
    for b in blocks {
        if announced != Some(b.case_id) {
            w.write(&record_support::case(b.case_id, 1000.0)).unwrap();
            announced = Some(b.case_id);
        }
        w.write(b).unwrap();
    }
    w.finish_into_inner().unwrap().0.into_inner()
}

fn main() {
    for level in ZSTD_LEVELS {
        let options = WriterOptions { zstd_level: level, ..WriterOptions::default() };
        let bytes = write_with(&blocks(), options);
        eprintln!(
            "record bench, zstd level {level} (0 = zstd default 3): {SAMPLES} samples ({} raw bytes) -> {} bytes of MCAP = {:.1} bytes/sample ({:.2}x smaller than raw f64)",
            SAMPLES * SAMPLE_BYTES,
            bytes.len(),
            bytes.len() as f64 / SAMPLES as f64,
            (SAMPLES * SAMPLE_BYTES) as f64 / bytes.len() as f64
        );
    }
    divan::main();
}

/// zstd levels compared by `write_state_blocks_level` (0 = zstd's default 3; the writer's
/// default is 1).
const ZSTD_LEVELS: [u32; 3] = [0, 1, 9];

#[divan::bench(sample_count = 10, consts = ZSTD_LEVELS)]
fn write_state_blocks_level<const LEVEL: u32>(bencher: Bencher) {
    let blocks = blocks();
    let options = WriterOptions { zstd_level: LEVEL, ..WriterOptions::default() };
    bencher
        .counter(BytesCount::new(SAMPLES * SAMPLE_BYTES))
        .counter(ItemsCount::new(SAMPLES))
        .bench(|| write_with(divan::black_box(&blocks), options));
}

#[divan::bench(sample_count = 20)]
fn write_state_blocks(bencher: Bencher) {
    let blocks = blocks();
    bencher
        .counter(BytesCount::new(SAMPLES * SAMPLE_BYTES))
        .counter(ItemsCount::new(SAMPLES))
        .bench(|| write_all(divan::black_box(&blocks)));
}

#[divan::bench(sample_count = 20)]
fn read_state_blocks(bencher: Bencher) {
    let bytes = write_all(&blocks());
    bencher.counter(BytesCount::new(SAMPLES * SAMPLE_BYTES)).counter(ItemsCount::new(SAMPLES)).bench(|| {
        let r = Reader::from_bytes(divan::black_box(&bytes), "bench.mcap").unwrap();
        let mut n = 0;
        for case_id in 0..CASES {
            n += r.states(case_id).unwrap().iter().map(|b| b.rows.len()).sum::<usize>();
        }
        assert_eq!(n, SAMPLES);
        n
    });
}

/// Baseline: plain serde_json encoding of the same blocks (no MCAP, no compression, no check),
/// to see which share of the write cost is JSON itself.
#[divan::bench(sample_count = 20)]
fn json_encode_only(bencher: Bencher) {
    let blocks = blocks();
    bencher.counter(BytesCount::new(SAMPLES * SAMPLE_BYTES)).counter(ItemsCount::new(SAMPLES)).bench(|| {
        let mut buf = Vec::with_capacity(1 << 16);
        let mut total = 0;
        for b in divan::black_box(&blocks) {
            buf.clear();
            serde_json::to_writer(&mut buf, b).unwrap();
            total += buf.len();
        }
        total
    });
}
