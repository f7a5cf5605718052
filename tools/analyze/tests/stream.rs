//! `gearsfd::record::RecordingStream` (bounded memory, from disk) yields exactly the messages of the
//! in-memory `Reader` on whole and cut files; on a damaged file it yields the `Reader`'s messages (which
//! stop at the first damage) followed by those of the intact chunks after the damage, and says where it
//! skipped.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use gearsfd::record::{RawMessage, Reader, RecordingStream, ScanStop, Writer, WriterOptions};
use gearsfd::vocab::Direction;
use support::{Synthetic, WriteMsg, run_info, tmp};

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
            direction: Direction::Forward,
            label: "with_sfd",
            branch_um: vec![3.0, 9.0],
            lambda_1_s: -5.0,
            ..Default::default()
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
            let resynced = report.skipped.iter().any(|s| s.resumed_at.is_some());
            if resynced {
                // the stream went on after the damage: the Reader's messages are its prefix
                assert!(msgs.len() >= r.message_count());
                assert_eq!(
                    r.all_messages(),
                    &msgs[..r.message_count()],
                    "prefix differs for {} bytes",
                    bytes.len()
                );
                assert!(!r.warnings().is_empty() && !report.warnings.is_empty());
                return;
            }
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

/// Cases whose messages are interleaved in the file are grouped exactly as when written one after the
/// other (the grouping relies on `case_id` only).
#[test]
fn interleaved_cases_are_grouped_like_contiguous_ones() {
    use gearsfd_analyze::cases::{Keep, LATERAL};
    use gearsfd_analyze::spectrum::case_spectrum;
    use gearsfd_analyze::{ScanOptions, scan};
    let dir = tmp("stream-interleaved");
    let cases: Vec<Synthetic> =
        support::study_cases().into_iter().filter(|c| c.speed_rpm >= 5000.0).take(3).collect();
    let contiguous = dir.join("contiguous.mcap");
    support::write_recording(&contiguous, &run_info(), &cases, None);
    let interleaved = dir.join("interleaved.mcap");
    let mut w = Writer::create(
        &interleaved,
        &run_info(),
        WriterOptions { chunk_size_bytes: 8 * 1024, ..Default::default() },
    )
    .unwrap();
    let mut queues: Vec<std::collections::VecDeque<support::Msg>> =
        cases.iter().map(|c| c.messages().into()).collect();
    // round robin, one message of each case in turn
    while queues.iter().any(|q| !q.is_empty()) {
        for q in &mut queues {
            if let Some(m) = q.pop_front() {
                m.write(&mut w);
            }
        }
    }
    w.finish().unwrap();
    let summarize = |path: &std::path::Path| {
        let mut spectra = Vec::new();
        let s = scan(path, &ScanOptions { rows: Keep::All, quiet: true, ..Default::default() }, &mut |c| {
            spectra.push((c.id(), case_spectrum(c, 0, 5).unwrap().spectrum.amplitude));
            Ok(())
        })
        .unwrap();
        spectra.sort_by_key(|x| x.0);
        let rows: Vec<(u32, usize, Vec<Option<f64>>)> = s
            .cases
            .iter()
            .map(|c| (c.id(), c.history.samples, LATERAL.iter().map(|n| c.ppv_recorded_um(n)).collect()))
            .collect();
        (rows, spectra)
    };
    let (a, sa) = summarize(&contiguous);
    let (b, sb) = summarize(&interleaved);
    let mut b_sorted = b.clone();
    b_sorted.sort_by_key(|x| x.0);
    let mut a_sorted = a.clone();
    a_sorted.sort_by_key(|x| x.0);
    assert_eq!(a_sorted, b_sorted);
    assert_eq!(sa, sb);
    assert_eq!(a.len(), 3);
}
