//! `gearsfd::record::RecordingStream` (bounded memory, from disk) yields exactly the messages of the
//! in-memory `Reader` on whole, cut and damaged files.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use gearsfd::record::{RawMessage, Reader, RecordingStream, ScanStop, SweepDirection, Writer, WriterOptions};
use support::{Synthetic, run_info, tmp};

fn stream_messages(path: &std::path::Path) -> Option<(Vec<RawMessage>, gearsfd::record::StreamReport)> {
    let mut s = RecordingStream::open(path).ok()?;
    let mut out = Vec::new();
    while let Some(m) = s.next_message().unwrap() {
        out.push(m);
    }
    Some((out, s.finish(true).unwrap()))
}

fn sample(name: &str) -> Vec<u8> {
    let dir = tmp(name);
    let p = dir.join("s.mcap");
    let mut w =
        Writer::create(&p, &run_info(), WriterOptions { chunk_size_bytes: 8 * 1024, ..Default::default() })
            .unwrap();
    for id in 0..3 {
        Synthetic {
            id,
            speed_rpm: 4000.0 + 500.0 * f64::from(id),
            direction: SweepDirection::Forward,
            label: "with_sfd",
            branch_um: vec![3.0, 9.0],
            lambda_1_s: -5.0,
        }
        .write(&mut w);
    }
    w.finish().unwrap();
    std::fs::read(&p).unwrap()
}

/// SplitMix64 (Steele, Lea & Flood, OOPSLA 2014), for reproducible damage.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn same_as_reader(bytes: &[u8], path: &std::path::Path) {
    std::fs::write(path, bytes).unwrap();
    let reader = Reader::from_bytes(bytes, path);
    let streamed = stream_messages(path);
    match (reader, streamed) {
        (Ok(r), Some((msgs, report))) => {
            assert_eq!(r.all_messages(), msgs.as_slice(), "messages differ for {} bytes", bytes.len());
            assert_eq!(r.end_status(), report.end_status);
            assert_eq!(r.metadata(), report.metadata.as_ref());
            assert_eq!(
                r.warnings().is_empty(),
                report.warnings.is_empty(),
                "{:?} vs {:?}",
                r.warnings(),
                report.warnings
            );
        }
        (Err(_), None) => {}
        (r, s) => panic!(
            "Reader {:?} but stream {:?} for {} bytes",
            r.map(|r| r.message_count()),
            s.map(|s| s.0.len()),
            bytes.len()
        ),
    }
}

#[test]
fn stream_reads_the_same_messages_as_reader_at_every_cut() {
    let bytes = sample("stream-sample-cuts");
    let path = tmp("stream-cuts").join("cut.mcap");
    let mut cuts: Vec<usize> = (0..bytes.len()).step_by(211).collect();
    cuts.extend(bytes.len().saturating_sub(80)..bytes.len());
    for cut in cuts {
        same_as_reader(&bytes[..cut], &path);
    }
    let (msgs, report) = stream_messages(&{
        std::fs::write(&path, &bytes).unwrap();
        path.clone()
    })
    .unwrap();
    assert_eq!(msgs.len() as u64, report.messages);
    assert!(
        matches!(report.stop, ScanStop::DataEnd { stored_crc, computed_crc, .. } if stored_crc == computed_crc)
    );
    assert!(
        matches!(report.tail, gearsfd::record::TailCheck::Intact { statistics_message_count: Some(n) } if n == report.messages),
        "{:?}",
        report.tail
    );
    assert!(report.complete_chunks >= 3, "{} chunks", report.complete_chunks);
}

#[test]
fn stream_reads_the_same_messages_as_reader_after_random_damage() {
    let bytes = sample("stream-sample-damage");
    let path = tmp("stream-damage").join("damaged.mcap");
    let mut state = 0x5eed_u64;
    for _ in 0..300 {
        let mut b = bytes.clone();
        let flips = 1 + (splitmix(&mut state) % 3) as usize;
        for _ in 0..flips {
            let at = (splitmix(&mut state) % b.len() as u64) as usize;
            b[at] ^= 1 << (splitmix(&mut state) % 8);
        }
        same_as_reader(&b, &path);
    }
}
