//! A recording cut at any byte offset reads back every message of its complete chunks, with a
//! warning, never a panic or an error.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches may panic

mod record_support;

use gearsfd::record::{Reader, Writer, WriterOptions};
use record_support as s;

fn recording() -> (Vec<u8>, u64) {
    let mut w = Writer::new(
        std::io::Cursor::new(Vec::new()),
        "mem",
        &s::run_info(),
        WriterOptions { chunk_size_bytes: 16 * 1024, ..WriterOptions::default() },
    )
    .unwrap();
    let n = s::write_recording(&mut w, 3, 12, 32).unwrap();
    let (bytes, summary) = w.finish_into_inner().unwrap();
    assert!(summary.chunk_count >= 8, "want several chunks, got {}", summary.chunk_count);
    (bytes.into_inner(), n)
}

/// (end offset, message count) of every chunk, from the complete file's index.
fn chunk_ends(bytes: &[u8]) -> Vec<(u64, usize)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .map(|idx| {
            let n = summary.stream_chunk(bytes, idx).unwrap().filter(|m| m.is_ok()).count();
            (idx.chunk_start_offset + idx.chunk_length, n)
        })
        .collect()
}

fn header_end(bytes: &[u8]) -> usize {
    // magic (8), opcode (1), length (8), header body
    let len = u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    17 + len
}

#[test]
fn cut_recordings_read_back_to_the_last_complete_chunk() {
    let (bytes, n_full) = recording();
    let full = Reader::from_bytes(&bytes, "full.mcap").unwrap();
    assert_eq!(full.message_count() as u64, n_full);
    assert!(full.warnings().is_empty(), "{:?}", full.warnings());

    let chunks = chunk_ends(&bytes);
    let footer_start = bytes.len() - 8 - (1 + 8 + 20);
    let first = header_end(&bytes) + 1;
    let last = footer_start - 1;
    let offsets: Vec<usize> = (0..10).map(|i| first + (last - first) * i / 9).collect();

    let mut previous = 0;
    let mut partial_seen = false;
    for &cut in &offsets {
        let r = Reader::from_bytes(&bytes[..cut], "cut.mcap")
            .unwrap_or_else(|e| panic!("cut at {cut}: error {e}"));
        let n = r.message_count();
        let expected: usize = chunks.iter().filter(|(end, _)| *end as usize <= cut).map(|(_, k)| k).sum();
        assert_eq!(n, expected, "cut at {cut}: messages of the complete chunks");
        assert!(n >= previous, "cut at {cut}: recovered {n} < {previous} at a shorter cut");
        assert!(!r.warnings().is_empty(), "cut at {cut}: a truncated file must warn");
        assert!(r.warnings()[0].contains("truncated"), "{:?}", r.warnings());
        if (n as u64) < n_full {
            assert!(r.end_status().is_none(), "cut at {cut}: the end record follows the last chunk");
        }
        // What was recovered is exactly the start of the full recording.
        assert_eq!(r.all_messages(), &full.all_messages()[..n]);
        if n > 0 {
            assert_eq!(r.metadata(), full.metadata());
            r.cases().unwrap();
        }
        partial_seen |= n > 0 && (n as u64) < n_full;
        previous = n;
    }
    assert!(partial_seen, "some cut must recover part of the messages");
    assert_eq!(previous as u64, n_full, "a cut in the summary section keeps every message");
}

#[test]
fn every_cut_in_the_first_chunks_is_handled() {
    // Byte by byte over the head of the file: header, metadata, first chunk.
    let (bytes, _) = recording();
    let chunks = chunk_ends(&bytes);
    let stop = chunks[1].0 as usize + 64;
    let mut previous = 0;
    for cut in 0..stop {
        match Reader::from_bytes(&bytes[..cut], "cut.mcap") {
            Ok(r) => {
                assert!(!r.warnings().is_empty());
                assert!(r.message_count() >= previous);
                previous = r.message_count();
            }
            Err(e) => {
                assert!(cut < 8, "cut at {cut}: only a cut inside the magic may fail, got {e}");
                assert!(e.to_string().contains("not an MCAP file"));
            }
        }
    }
    assert!(previous > 0);
}

#[test]
fn flipped_bytes_inside_a_chunk_stop_at_that_chunk() {
    let (bytes, n_full) = recording();
    let chunks = chunk_ends(&bytes);
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let third = &summary.chunk_indexes[2];
    // Every byte of the third chunk record except its opcode, length and the two message-time
    // fields (which no reader can check): header sizes, CRC, compression name, zstd data.
    let first = third.chunk_start_offset as usize + 1 + 8 + 16;
    let end = (third.chunk_start_offset + third.chunk_length) as usize;
    let before = chunks[0].1 + chunks[1].1;
    let step = ((end - first) / 60).max(1);
    for at in (first..end).step_by(step).chain([first, first + 8, first + 12, end - 1]) {
        for flip in [0xffu8, 0x01, 0x80] {
            let mut damaged = bytes.clone();
            damaged[at] ^= flip;
            let r = Reader::from_bytes(&damaged, "damaged.mcap")
                .unwrap_or_else(|e| panic!("flip {flip:#x} at {at}: error {e}"));
            assert_eq!(r.message_count(), before, "flip {flip:#x} at {at}: {:?}", r.warnings());
            assert!((r.message_count() as u64) < n_full);
            assert!(r.warnings()[0].contains("damaged"), "{:?}", r.warnings());
        }
    }
}

#[test]
fn a_live_file_already_holds_its_closed_chunks() {
    // What a killed producer leaves behind: the file as it is on disk while the writer is open.
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("live.mcap");
    let options = WriterOptions { chunk_size_bytes: 8 * 1024, replace: true, ..WriterOptions::default() };
    let live = gearsfd::record::partial_path(&path);
    let mut w = Writer::create(&path, &s::run_info(), options).unwrap();
    w.write(&s::case(0, 1000.0)).unwrap();
    for b in 0..40 {
        w.write(&s::state_block(0, 0.1 + b as f64 * 0.01, 1e-3 / 3.0, 10)).unwrap();
    }
    let on_disk = std::fs::read(&live).unwrap();
    let r = Reader::from_bytes(&on_disk, "live.mcap").unwrap();
    assert!(r.message_count() > 0, "closed chunks must be on disk");
    assert!(r.message_count() < 41, "the open chunk is not complete yet");
    assert!(r.warnings()[0].contains("truncated"));
    assert_eq!(r.metadata().unwrap().config_toml, s::run_info().config_toml);

    // After an explicit flush everything written so far is on disk.
    w.flush().unwrap();
    let r = Reader::from_bytes(&std::fs::read(&live).unwrap(), "live.mcap").unwrap();
    assert_eq!(r.message_count(), 41);
    assert_eq!(r.states(0).unwrap().len(), 40);
    w.finish().unwrap();
    assert!(!live.exists(), "finish renames FILE.partial to FILE");
    let r = Reader::open(&path).unwrap();
    assert!(r.warnings().is_empty());
    assert_eq!(r.message_count(), 41);
}

#[test]
fn random_damage_anywhere_never_panics() {
    // Deterministic pseudo-random byte flips over the whole file (header, metadata, chunks,
    // indexes, summary, footer): the reader may refuse the file or warn, never panic or abort.
    let (bytes, n_full) = recording();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for _ in 0..400 {
        let mut damaged = bytes.clone();
        for _ in 0..1 + next() % 3 {
            let at = (next() % bytes.len() as u64) as usize;
            damaged[at] ^= (next() % 255 + 1) as u8;
        }
        if let Ok(r) = Reader::from_bytes(&damaged, "fuzz.mcap") {
            assert!(r.message_count() as u64 <= n_full);
            let _ = r.cases();
        }
    }
}

/// Every accessor of a reader, for each case it names (a damaged file may refuse, never panic).
fn read_everything(r: &Reader) {
    let _ = (r.metadata(), r.config_toml(), r.end_status(), r.warnings(), r.topic_counts());
    let _ = r.sweeps();
    let ids: Vec<u32> = r.cases().map(|c| c.iter().map(|c| c.case_id).collect()).unwrap_or_default();
    for id in ids.into_iter().chain([0, 1, u32::MAX]) {
        let _ = (r.case(id), r.states(id), r.state_history(id), r.poincare(id), r.sfd_pressure(id));
        let _ = (r.floquet(id), r.lyapunov(id), r.summary(id));
    }
}

#[test]
fn random_cuts_flips_insertions_and_deletions_of_a_producer_recording_never_panic() {
    // The committed producer recording (a run with stability analyses, several chunks and every message
    // type of a run): cut at a random offset, then 0–4 random flips, inserted or deleted bytes; the reader
    // and every accessor must return (a value or an error), never panic.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/recordings/reference/run-8000rpm.mcap");
    let bytes = std::fs::read(path).unwrap();
    let full = Reader::from_bytes(&bytes, "full.mcap").unwrap();
    let n_full = full.message_count();
    read_everything(&full);
    let mut rng = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move |n: usize| {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng % n.max(1) as u64) as usize
    };
    let (mut opened, mut refused) = (0, 0);
    for trial in 0..300 {
        let mut damaged = bytes.clone();
        if trial % 2 == 0 {
            damaged.truncate(next(bytes.len() + 1));
        }
        for _ in 0..next(5) {
            if damaged.is_empty() {
                break;
            }
            let at = next(damaged.len());
            match next(3) {
                0 => damaged[at] ^= (1 + next(255)) as u8,
                1 => damaged.insert(at, next(256) as u8),
                _ => {
                    damaged.remove(at);
                }
            }
        }
        let outcome = std::panic::catch_unwind(|| match Reader::from_bytes(&damaged, "damaged.mcap") {
            Ok(r) => {
                assert!(r.message_count() <= n_full + 1, "trial {trial}: more messages than written");
                read_everything(&r);
                true
            }
            Err(e) => {
                assert!(!e.to_string().is_empty());
                false
            }
        });
        match outcome {
            Ok(true) => opened += 1,
            Ok(false) => refused += 1,
            Err(_) => {
                panic!("trial {trial}: the reader panicked on a damaged file of {} bytes", damaged.len())
            }
        }
    }
    println!("300 damaged copies: {opened} opened, {refused} refused");
    assert!(opened > 100, "most damaged copies still open with their complete chunks: {opened}");
}
