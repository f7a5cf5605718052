//! What the producer does with files, signals and output streams (the recording lifecycle): existing
//! outputs are not clobbered, a second writer is locked out, default names get a numeric suffix, Ctrl-C
//! during the stability analysis stops promptly with a file that says so, SIGKILL at any instant leaves
//! a readable prefix of the complete run, a closed stdout pipe and a full disk are handled.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::record::{EndStatus, RawMessage, Reader, partial_path};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

mod common;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearsfd"))
}

fn gearsfd(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearsfd-io-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn an_existing_output_is_refused_unless_forced_and_never_the_configuration() {
    let d = dir("exists");
    let out = d.join("r.mcap");
    let o = out.to_str().unwrap();
    assert!(gearsfd(&["run", "--rpm", "6000", "--periods", "2", "--no-sfd", "--out", o]).status.success());
    let before = std::fs::read(&out).unwrap();
    let again = gearsfd(&["run", "--rpm", "7000", "--periods", "2", "--no-sfd", "--out", o]);
    assert_eq!(again.status.code(), Some(1));
    assert_eq!(
        err(&again).trim(),
        format!("gearsfd: error: {o}: the file exists; pass --force to replace it")
    );
    assert_eq!(std::fs::read(&out).unwrap(), before, "the existing file is untouched");
    let forced = gearsfd(&["run", "--rpm", "7000", "--periods", "2", "--no-sfd", "--out", o, "--force"]);
    assert!(forced.status.success(), "{}", err(&forced));
    assert_eq!(Reader::open(&out).unwrap().cases().unwrap()[0].speed_rpm, 7000.0);
    // --out equal to --config
    let cfg = d.join("c.toml");
    std::fs::write(&cfg, gearsfd(&["params"]).stdout).unwrap();
    let text = std::fs::read(&cfg).unwrap();
    let same = gearsfd(&[
        "run",
        "--rpm",
        "6000",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        cfg.to_str().unwrap(),
        "--force",
    ]);
    assert_eq!(same.status.code(), Some(2));
    assert!(err(&same).contains("is the configuration file given with --config"), "{}", err(&same));
    assert_eq!(std::fs::read(&cfg).unwrap(), text, "the configuration is untouched");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_bare_out_takes_the_default_name_and_a_numeric_suffix_when_it_is_taken() {
    let d = dir("bare");
    let run = || {
        bin()
            .current_dir(&d)
            .args(["run", "--rpm", "5000", "--periods", "2", "--no-sfd", "--out"])
            .output()
            .unwrap()
    };
    let a = run();
    assert!(a.status.success(), "{}", err(&a));
    let b = run();
    assert!(b.status.success(), "{}", err(&b));
    let va: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    let vb: serde_json::Value = serde_json::from_slice(&b.stdout).unwrap();
    assert_eq!(va["recording"]["path"], "recordings/run-5000rpm.mcap");
    assert_eq!(vb["recording"]["path"], "recordings/run-5000rpm-2.mcap");
    assert!(
        d.join("recordings/run-5000rpm.mcap").exists() && d.join("recordings/run-5000rpm-2.mcap").exists()
    );
    std::fs::remove_dir_all(&d).ok();
}

/// A run long enough to be caught: a 2000-period window with the film.
fn long_run(out: &Path) -> std::process::Child {
    bin()
        .args(["run", "--rpm", "8000", "--periods", "2000", "--stability", "--out", out.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn a_second_writer_to_the_same_file_is_refused_while_the_first_runs() {
    let d = dir("lock");
    let out = d.join("r.mcap");
    let mut first = long_run(&out);
    common::wait_for(&partial_path(&out), |r| r.cases().is_ok_and(|c| c.len() == 1));
    let second = gearsfd(&["run", "--rpm", "6000", "--periods", "2", "--out", out.to_str().unwrap()]);
    assert_eq!(second.status.code(), Some(1));
    assert!(
        err(&second).contains(&format!("r.mcap.partial: process {} is writing this recording", first.id())),
        "{}",
        err(&second)
    );
    first.kill().unwrap();
    first.wait().unwrap();
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn ctrl_c_during_the_stability_analysis_stops_promptly_and_the_file_says_interrupted() {
    interrupted_by("INT");
}

#[test]
fn sigterm_and_sighup_end_a_run_as_ctrl_c_does() {
    // Slurm's scancel and time limits send SIGTERM; a closed terminal SIGHUP
    interrupted_by("TERM");
    interrupted_by("HUP");
}

#[test]
fn a_study_ended_by_sigterm_is_interrupted_and_resumes() {
    let d = dir("sigterm-study");
    let out = d.join("s.mcap");
    let args = ["study", "--preset", "default", "--rpm", "2000:20000:1000", "--threads", "1", "--quiet"];
    let child = bin()
        .args(args)
        .args(["--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    common::wait_for(&partial_path(&out), |r| r.topic_counts().get("/summary").copied().unwrap_or(0) >= 2);
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", err(&o));
    let r = Reader::open(&out).unwrap();
    assert_eq!(r.end_status(), Some(EndStatus::Interrupted));
    let done = r.topic_counts()["/summary"];
    assert!(done < 76, "{done} of 76 points before SIGTERM");
    let o = bin().args(args).args(["--resume", out.to_str().unwrap(), "--json"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["reused"], done);
    assert_eq!(Reader::open(&out).unwrap().end_status(), Some(EndStatus::Complete));
    std::fs::remove_dir_all(&d).ok();
}

fn interrupted_by(signal: &str) {
    let d = dir(&format!("sig{signal}"));
    let out = d.join("r.mcap");
    let child = long_run(&out);
    // the window is written (its /poincare set closes it); the stability analysis is running
    common::wait_for(&partial_path(&out), |r| r.topic_counts().get("/poincare").copied() == Some(1));
    let t = std::time::Instant::now();
    assert!(
        Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let o = child.wait_with_output().unwrap();
    let stopped_in = t.elapsed();
    assert_eq!(o.status.code(), Some(130), "{}", err(&o));
    assert!(stopped_in < Duration::from_secs(3), "stopped after {stopped_in:?}");
    assert!(err(&o).contains("gearsfd: interrupted;"), "{}", err(&o));
    let r = Reader::open(&out).unwrap();
    assert_eq!(r.end_status(), Some(EndStatus::Interrupted));
    assert!(r.warnings().is_empty(), "{:?}", r.warnings());
    assert_eq!(r.topic_counts().get("/summary").copied().unwrap_or(0), 0, "the case did not finish");
    assert_eq!(r.topic_counts()["/poincare"], 1, "what finished is kept");
    std::fs::remove_dir_all(&d).ok();
}

fn key(m: &RawMessage) -> (u64, String, Vec<u8>) {
    (m.log_time_ns, m.topic.clone(), m.data.clone())
}

#[test]
fn sigkill_at_any_instant_leaves_a_readable_prefix_of_the_complete_run() {
    let d = dir("sigkill");
    let args = ["run", "--rpm", "8000", "--periods", "64", "--stability"];
    let full = d.join("full.mcap");
    let o = gearsfd(&[&args[..], &["--out", full.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", err(&o));
    let complete = Reader::open(&full).unwrap();
    let all: std::collections::BTreeSet<_> = complete.all_messages().iter().map(key).collect();
    let mut rng = common::SplitMix64(7);
    let mut seen_analyses = 0;
    for k in 0..6 {
        let out = d.join(format!("k{k}.mcap"));
        let mut child = bin()
            .args([&args[..], &["--out", out.to_str().unwrap()]].concat())
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        // after the first 60 ms (the file exists from then on) at a random instant of the run
        std::thread::sleep(Duration::from_millis(60 + (rng.uniform() * 1200.0) as u64));
        child.kill().unwrap();
        child.wait().unwrap();
        let path = if out.exists() { out.clone() } else { partial_path(&out) };
        let r = Reader::open(&path).unwrap();
        assert!(r.metadata().is_some(), "the header and metadata are on disk before computing");
        for m in r.all_messages() {
            assert!(
                all.contains(&key(m)),
                "kill {k}: {} at {} is not in the complete run",
                m.topic,
                m.log_time_ns
            );
        }
        // every part that finished is there: the case message first, then whole groups
        let counts = r.topic_counts();
        if counts.contains_key("/stability/floquet") {
            seen_analyses += 1;
            assert_eq!(counts.get("/poincare").copied(), Some(1), "the window finished before any analysis");
        }
    }
    println!("{seen_analyses} of 6 kills came after an analysis had finished");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_closed_stdout_pipe_exits_0_and_a_full_device_is_an_error() {
    let mut child = bin().args(["params"]).stdout(Stdio::piped()).spawn().unwrap();
    drop(child.stdout.take()); // the reader goes away
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = bin().args(["params"]).stdout(full).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(err(&o).trim(), "gearsfd: error: writing stdout: No space left on device (os error 28)");
}

#[test]
fn a_full_disk_keeps_the_results_and_says_what_the_file_kept() {
    let fs = common::Tmpfs::mount(&dir("full"), 96);
    let out = fs.0.join("r.mcap");
    let o = gearsfd(&["run", "--rpm", "8000", "--periods", "64", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = err(&o);
    assert!(
        e.contains("No space left on device")
            && e.contains("complete groups of messages are kept in")
            && e.contains("r.mcap.partial"),
        "{e}"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["ppv_um"]["x1_m"].as_f64().unwrap() > 0.0, "the results are printed");
    assert!(!out.exists());
    let r = Reader::open(partial_path(&out)).unwrap();
    assert_eq!(r.cases().unwrap().len(), 1, "the case message survives");
    // the SFD helper's CSV on a full disk: an error, and no empty file left behind
    let csv = fs.0.join("big.csv");
    std::fs::write(fs.0.join("filler"), vec![0u8; 64 * 1024]).ok();
    let o = gearsfd(&[
        "sfd",
        "--x-m",
        "1e-5",
        "--y-m",
        "0",
        "--vx-m-s",
        "0.01",
        "--vy-m-s",
        "0",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(err(&o).contains("No space left on device"), "{}", err(&o));
    assert!(!csv.exists(), "no partial CSV is left");
}

#[test]
fn an_argument_that_is_not_utf8_is_recorded_lossily_instead_of_panicking() {
    // a file name in another encoding (Latin-1 "é" = 0xE9) is a valid path on Unix
    use std::os::unix::ffi::OsStrExt;
    let d = dir("non-utf8");
    let name = std::ffi::OsStr::from_bytes(b"r\xe9sultat.mcap");
    let out = d.join(name);
    let _ = std::fs::remove_file(&out);
    let o = bin().args(["run", "--rpm", "8000", "--periods", "2", "--out"]).arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let r = Reader::open(&out).unwrap();
    let line = &r.metadata().unwrap().command_line;
    assert!(line.ends_with("r\u{fffd}sultat.mcap"), "{line}");
    assert!(line.starts_with("gearsfd run --rpm 8000 --periods 2 --out "), "{line}");
}

#[test]
fn resume_takes_no_out_and_a_configuration_is_not_a_recording_to_resume() {
    let d = dir("resume-out");
    let (f, g) = (d.join("f.mcap"), d.join("g.mcap"));
    for cmd in [&["study"][..], &["map", "--vary", "sfd.clearance_m=100e-6:150e-6:2"][..]] {
        let o = bin()
            .args(cmd)
            .args(["--resume", f.to_str().unwrap(), "--out", g.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {}", err(&o));
        let want = format!(
            "--resume {} --out {}: a resumed recording is completed in place",
            f.display(),
            g.display()
        );
        assert!(err(&o).contains(&want), "{}", err(&o));
        assert!(!g.exists() && !partial_path(&g).exists());
    }
    let config = d.join("c.toml");
    std::fs::write(&config, gearsfd::config::presets::get("default").unwrap().to_toml()).unwrap();
    let c = config.to_str().unwrap();
    let o = gearsfd(&["study", "--config", c, "--resume", c, "--rpm", "8000:8200:200"]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains(&format!("--resume {c}: that is the configuration file; resume the recording")),
        "{}",
        err(&o)
    );
    assert!(std::fs::read_to_string(&config).unwrap().contains("[study]"), "the configuration is untouched");
}

#[test]
fn a_one_damper_study_says_study_and_counts_in_the_singular() {
    let d = dir("singular");
    let out = d.join("one.mcap");
    let _ = std::fs::remove_file(&out);
    let o = gearsfd(&[
        "study",
        "--preset",
        "default",
        "--rpm",
        "8000:8000:200",
        "--dampers",
        "none",
        "--directions",
        "forward",
        "--threads",
        "1",
        "--no-lyapunov",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let first = String::from_utf8_lossy(&o.stdout).lines().next().unwrap_or_default().to_owned();
    assert!(
        first.starts_with(
            "gearsfd study — preset default, 1 speed 8000…8000 rpm step 200: 1 point (0 failed) in "
        ),
        "{first}"
    );
    assert!(first.ends_with(" s on 1 thread"), "{first}");
    assert!(err(&o).contains("gearsfd: 1 point (1 computed, 0 reused, 0 failed) in "), "{}", err(&o));
    assert!(err(&o).contains(" on 1 worker thread; writer busy "), "{}", err(&o));
}

#[test]
fn a_damper_or_direction_given_twice_is_a_usage_error_naming_the_flag() {
    let d = dir("twice");
    let out = d.join("never.mcap");
    let o = out.to_str().unwrap();
    for (cmd, flag, list, what) in [
        ("study", "--dampers", "sfd,none,sfd", "--dampers: each damper at most once"),
        ("study", "--directions", "forward,forward", "--directions: each direction at most once"),
        ("map", "--dampers", "none,none", "--dampers: each damper at most once"),
        ("map", "--directions", "backward,forward,backward", "--directions: each direction at most once"),
    ] {
        let mut args = vec![cmd, flag, list, "--out", o, "--rpm", "8000:8200:200"];
        if cmd == "map" {
            args.extend(["--vary", "sfd.clearance_m=100e-6:150e-6:2"]);
        }
        let r = gearsfd(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", err(&r));
        assert!(err(&r).contains(what), "{args:?}: {}", err(&r));
        assert!(!out.exists() && !partial_path(&out).exists(), "nothing is written");
    }
}
