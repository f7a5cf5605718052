//! Every message type written to a file and read back equal, floats bit for bit.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches may panic

mod record_support;

use gearsfd::record::{
    CaseInfo, DamperId, EndStatus, Reader, RecordMessage, SCHEMA_VERSION, Writer, WriterOptions,
};
use record_support as s;

fn tmp(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name)
}

/// `{:?}` of f64 is the shortest round-trip form and prints -0.0, so equal Debug strings of
/// finite data mean bit-identical floats (PartialEq alone would take -0.0 == 0.0).
fn assert_bit_equal<T: std::fmt::Debug + PartialEq>(written: &T, read: &T) {
    assert_eq!(written, read);
    assert_eq!(format!("{written:?}"), format!("{read:?}"));
}

#[test]
fn every_message_type_round_trips_bit_exactly() {
    let path = tmp("roundtrip.mcap");
    let mut w =
        Writer::create(&path, &s::run_info(), WriterOptions { replace: true, ..WriterOptions::default() })
            .unwrap();
    let case = s::case(7, 4321.5);
    let blocks = [s::state_block(7, 0.1, 1e-4, 32), s::state_block_awkward(7)];
    let pressures = [s::pressure(7, DamperId::First, 0.3), s::pressure(7, DamperId::Second, 0.3)];
    let case2 = CaseInfo { case_id: 8, ..s::case(8, 100.0) };
    w.write(&case).unwrap();
    for b in &blocks {
        w.write(b).unwrap();
    }
    for p in &pressures {
        w.write(p).unwrap();
    }
    w.write(&s::poincare(7)).unwrap();
    w.write(&s::floquet(7)).unwrap();
    w.write(&s::lyapunov(7)).unwrap();
    w.write(&s::summary(7)).unwrap();
    w.write(&case2).unwrap();
    w.write(&s::summary_minimal(8)).unwrap();
    w.write(&s::sweep(vec![7, 8])).unwrap();
    let summary = w.finish().unwrap();
    assert_eq!(summary.message_count, 12);
    assert_eq!(summary.messages_per_topic["/state"], 2);

    let r = Reader::open(&path).unwrap();
    assert!(r.warnings().is_empty(), "{:?}", r.warnings());
    assert_eq!(r.end_status(), Some(EndStatus::Complete));
    let meta = r.metadata().unwrap();
    assert_eq!(meta.schema_version, SCHEMA_VERSION);
    assert_eq!(meta.software_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(meta.command_line, s::run_info().command_line);
    assert_eq!(r.config_toml(), Some(s::run_info().config_toml.as_str()));
    assert!(r.library().starts_with("gearsfd "));

    let cases = r.cases().unwrap();
    assert_eq!(cases.len(), 2);
    assert_bit_equal(&case, &cases[0]);
    assert_bit_equal(&case2, &cases[1]);
    assert_bit_equal(&blocks.to_vec(), &r.states(7).unwrap());
    assert!(r.states(8).unwrap().is_empty());
    assert_bit_equal(&pressures.to_vec(), &r.sfd_pressure(7).unwrap());
    assert_bit_equal(&Some(s::poincare(7)), &r.poincare(7).unwrap());
    assert_bit_equal(&Some(s::floquet(7)), &r.floquet(7).unwrap());
    assert_bit_equal(&Some(s::lyapunov(7)), &r.lyapunov(7).unwrap());
    assert_bit_equal(&Some(s::summary(7)), &r.summary(7).unwrap());
    assert_bit_equal(&Some(s::summary_minimal(8)), &r.summary(8).unwrap());
    assert_bit_equal(&vec![s::sweep(vec![7, 8])], &r.sweeps().unwrap());

    // The awkward values really are in the file as written.
    let awkward = &r.states(7).unwrap()[1];
    assert_eq!(awkward.rows[1][0].to_bits(), (0.1f64 + 0.2).to_bits());
    assert_eq!(awkward.rows[1][1].to_bits(), 1e-300f64.to_bits());
    assert_eq!(awkward.rows[1][2].to_bits(), (-0.0f64).to_bits());
    assert_eq!(awkward.rows[2][0].to_bits(), (-0.0f64).to_bits());

    // State history concatenates the blocks with their own time bases.
    let h = r.state_history(7).unwrap();
    assert_eq!(h.rows.len(), 35);
    assert_eq!(h.t_s[0], 0.1);
    assert_eq!(h.t_s[32], 0.25);
    assert_eq!(h.rows[33], blocks[1].rows[1]);

    // Generic access by topic.
    assert_eq!(r.messages("/stability/floquet").count(), 1);
    assert_eq!(r.topic_counts()["/sfd/pressure"], 2);
}

#[test]
fn log_time_follows_the_documented_convention() {
    let mut w =
        Writer::new(std::io::Cursor::new(Vec::new()), "mem", &s::run_info(), WriterOptions::default())
            .unwrap();
    // the slot of a case is its id (its plan index), whatever the writing order
    let t0 = w.write(&s::case(3, 1000.0)).unwrap();
    assert_eq!(t0, 3_000_000_000_000, "case 3: slot 3, t = 0");
    let t1 = w.write(&s::state_block(3, 0.125, 1e-3, 4)).unwrap();
    assert_eq!(t1, t0 + 125_000_000, "t0_s = 0.125 s");
    let t2 = w.write(&s::state_block(3, 0.05, 1e-3, 4)).unwrap();
    assert_eq!(t2, t1 + 1, "an earlier time is clamped to keep log_time increasing within the case");
    let t3 = w.write(&s::case(1, 2000.0)).unwrap();
    assert_eq!(t3, 1_000_000_000_000, "case 1, written later, takes slot 1: across cases log_time may fall");
    let t4 = w.write(&s::summary(3)).unwrap();
    assert_eq!(t4, t2 + 1, "case-level results take the next nanosecond after the case's last message");
    let t5 = w.write(&s::pressure(1, DamperId::Second, 0.5)).unwrap();
    assert_eq!(t5, 1_000_500_000_000);
    let t6 = w.write(&s::sweep(vec![3, 1])).unwrap();
    assert_eq!(t6, 64 * 1_000_000_000_000, "sweep-level messages take the slot after the 64 planned cases");
    let t7 = w.write(&s::sweep(vec![3, 1])).unwrap();
    assert_eq!(t7, t6 + 1);
    let (bytes, _) = w.finish_into_inner().unwrap();
    let r = Reader::from_bytes(bytes.get_ref(), "mem").unwrap();
    let times: Vec<u64> = r.all_messages().iter().map(|m| m.log_time_ns).collect();
    assert_eq!(times, vec![t0, t1, t2, t3, t4, t5, t6, t7]);
    let seq: Vec<u32> = r.all_messages().iter().map(|m| m.sequence).collect();
    assert_eq!(seq, (1..=8).collect::<Vec<_>>());
}

#[test]
fn per_case_message_before_its_case_is_refused() {
    let mut w =
        Writer::new(std::io::Cursor::new(Vec::new()), "mem", &s::run_info(), WriterOptions::default())
            .unwrap();
    let err = w.write(&s::summary(5)).unwrap_err();
    assert_eq!(err.to_string(), "/summary message for case 5 before its /case message");
}

#[test]
fn chunks_are_zstd_compressed_and_much_smaller_than_the_json() {
    let mut w = Writer::new(
        std::io::Cursor::new(Vec::new()),
        "mem",
        &s::run_info(),
        WriterOptions { chunk_size_bytes: 64 * 1024, ..WriterOptions::default() },
    )
    .unwrap();
    let n = s::write_recording(&mut w, 2, 40, 64).unwrap();
    let (bytes, summary) = w.finish_into_inner().unwrap();
    assert_eq!(summary.message_count, n);
    assert!(summary.chunk_count > 2, "64 KiB chunks: expected several, got {}", summary.chunk_count);
    let bytes = bytes.into_inner();
    let mut uncompressed = 0u64;
    let mut compressed = 0u64;
    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::Chunk { header, .. } = record.unwrap() {
            assert_eq!(header.compression, "zstd");
            uncompressed += header.uncompressed_size;
            compressed += header.compressed_size;
        }
    }
    assert!(compressed * 2 < uncompressed, "zstd must really compress: {compressed} of {uncompressed} bytes");
    let r = Reader::from_bytes(&bytes, "mem").unwrap();
    assert_eq!(r.message_count() as u64, n);
    assert!(r.warnings().is_empty());
}

#[test]
fn dropped_writer_leaves_a_readable_file_marked_unfinished() {
    let path = tmp("dropped.mcap");
    // a reused target directory may hold a file from an earlier run
    std::fs::remove_file(&path).ok();
    std::fs::remove_file(gearsfd::record::partial_path(&path)).ok();
    {
        let mut w = Writer::create(
            &path,
            &s::run_info(),
            WriterOptions { replace: true, ..WriterOptions::default() },
        )
        .unwrap();
        w.write(&s::case(1, 1000.0)).unwrap();
        w.write(&s::state_block(1, 0.0, 1e-3, 8)).unwrap();
        // no finish()
    }
    assert!(!path.exists(), "an unfinished recording is never renamed into place");
    let r = Reader::open(gearsfd::record::partial_path(&path)).unwrap();
    assert_eq!(r.message_count(), 2);
    assert_eq!(r.end_status(), None);
    assert_eq!(r.warnings().len(), 1);
    assert!(r.warnings()[0].contains("did not finish the file"), "{:?}", r.warnings());
}

#[test]
fn interrupted_run_is_marked_in_the_file() {
    let mut w =
        Writer::new(std::io::Cursor::new(Vec::new()), "mem", &s::run_info(), WriterOptions::default())
            .unwrap();
    w.write(&s::case(1, 1000.0)).unwrap();
    let flag = w.interrupt_handle();
    flag.store(true, std::sync::atomic::Ordering::SeqCst);
    assert!(w.is_interrupted());
    let (bytes, _) = w.finish_into_inner().unwrap();
    let r = Reader::from_bytes(bytes.get_ref(), "mem").unwrap();
    assert_eq!(r.end_status(), Some(EndStatus::Interrupted));
    assert!(r.warnings().is_empty());
}

#[test]
fn topics_and_schema_names_are_the_documented_ones() {
    let topics: Vec<&str> = gearsfd::record::TOPICS.iter().map(|t| t.0).collect();
    assert_eq!(
        topics,
        [
            "/case",
            "/state",
            "/poincare",
            "/sfd/pressure",
            "/stability/floquet",
            "/stability/lyapunov",
            "/summary",
            "/failure",
            "/sweep",
            "/map",
            "/modes"
        ]
    );
    assert_eq!(gearsfd::record::StateBlock::SCHEMA_NAME, "gearsfd.StateBlock");
    assert_eq!(gearsfd::record::MapResult::SCHEMA_NAME, "gearsfd.MapResult");
    assert_eq!(gearsfd::record::ModesResult::SCHEMA_NAME, "gearsfd.ModesResult");
}
