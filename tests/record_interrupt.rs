//! Ctrl-C handling: the installed handler sets the flag, and a writer sharing the flag ends the
//! file with status `interrupted`. (Own test binary: a signal handler is per process.)
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod record_support;

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use gearsfd::record::{EndStatus, Reader, Writer, WriterOptions, install_ctrl_c};

#[test]
fn sigint_sets_the_flag_and_the_file_is_marked_interrupted() {
    let flag = install_ctrl_c().unwrap();
    assert!(!flag.load(Ordering::SeqCst));
    let err = install_ctrl_c().unwrap_err();
    assert!(err.to_string().starts_with("cannot install the Ctrl-C handler"), "{err}");

    let mut w = Writer::new(
        std::io::Cursor::new(Vec::new()),
        "mem",
        &record_support::run_info(),
        WriterOptions::default(),
    )
    .unwrap()
    .with_interrupt(flag.clone());
    w.write(&record_support::case(0, 1000.0)).unwrap();

    let status =
        std::process::Command::new("kill").args(["-INT", &std::process::id().to_string()]).status().unwrap();
    assert!(status.success());
    let start = Instant::now();
    while !w.is_interrupted() {
        assert!(start.elapsed() < Duration::from_secs(10), "SIGINT did not set the flag");
        std::thread::sleep(Duration::from_millis(5));
    }
    let (bytes, _) = w.finish_into_inner().unwrap();
    let r = Reader::from_bytes(bytes.get_ref(), "mem").unwrap();
    assert_eq!(r.end_status(), Some(EndStatus::Interrupted));
    assert_eq!(r.message_count(), 1);
}
