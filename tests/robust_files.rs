//! Outputs never replace what is not a regular file of ours, a recording being written is locked, and a
//! resume is a transaction (issue "Robustness, third round", items 1–3): device nodes, FIFOs, sockets and
//! directories are refused as recordings and written in place as text; a second writer, `--force` and
//! `--resume` name the process that holds a `.partial`; a failed resume leaves its source as it was and a
//! left-over of an earlier one is named. Every special file lives in a scratch directory (`mkfifo`,
//! `mknod` as root, a Unix socket); nothing under `/dev` is touched.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::record::{EndStatus, Reader, partial_path, resume_partial_path};
use std::os::unix::fs::FileTypeExt;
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
    let d = std::env::temp_dir().join(format!("gearsfd-files-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn mkfifo(p: &Path) {
    assert!(Command::new("mkfifo").arg(p).status().unwrap().success(), "mkfifo {}", p.display());
}

const SFD: [&str; 9] = ["sfd", "--x-m", "1e-5", "--y-m", "0", "--vx-m-s", "0.01", "--vy-m-s", "0"];

#[test]
fn a_recording_never_replaces_a_device_fifo_socket_or_directory_forced_or_not() {
    let d = dir("special");
    // a copy of /dev/null (character device 1,3) made here: the tests run as root, as CI does
    let node = d.join("null");
    let made = Command::new("mknod").args([node.to_str().unwrap(), "c", "1", "3"]).status().unwrap();
    assert!(made.success(), "mknod needs root (the tests and CI run as root)");
    let fifo = d.join("pipe");
    mkfifo(&fifo);
    let sock = d.join("sock");
    let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    let sub = d.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    for (path, what) in [
        (&node, "a character device"),
        (&fifo, "a FIFO (named pipe)"),
        (&sock, "a socket"),
        (&sub, "a directory"),
    ] {
        for force in [false, true] {
            let p = path.to_str().unwrap();
            let mut args = vec!["run", "--rpm", "6000", "--periods", "2", "--no-sfd", "--out", p];
            if force {
                args.push("--force");
            }
            let t = std::time::Instant::now();
            let o = gearsfd(&args);
            assert_eq!(o.status.code(), Some(1), "{}", err(&o));
            assert_eq!(
                err(&o).trim(),
                format!(
                    "gearsfd: error: {p}: is {what}, not a regular file; gearsfd writes its outputs only to new \
                     or regular files and never replaces anything else, --force or not (choose another \
                     output path)"
                )
            );
            assert!(o.stdout.is_empty(), "refused before any work: {}", String::from_utf8_lossy(&o.stdout));
            assert!(t.elapsed() < Duration::from_secs(20));
        }
    }
    assert!(std::fs::symlink_metadata(&node).unwrap().file_type().is_char_device());
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    assert!(std::fs::symlink_metadata(&sock).unwrap().file_type().is_socket());
    assert!(std::fs::symlink_metadata(&sub).unwrap().is_dir());
    assert!(!partial_path(&node).exists() && !partial_path(&sub).exists(), "no .partial was started");
    // a .partial that is not a regular file is refused too, even with --force (it would be deleted)
    let out = d.join("r.mcap");
    mkfifo(&partial_path(&out));
    let o = gearsfd(&[
        "run",
        "--rpm",
        "6000",
        "--periods",
        "2",
        "--no-sfd",
        "--out",
        out.to_str().unwrap(),
        "--force",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("r.mcap.partial: is a FIFO (named pipe), not a regular file"), "{}", err(&o));
    assert!(std::fs::symlink_metadata(partial_path(&out)).unwrap().file_type().is_fifo());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_text_output_is_written_into_a_fifo_or_device_and_refused_for_a_socket() {
    let d = dir("text");
    let fifo = d.join("csv-pipe");
    mkfifo(&fifo);
    let reader = {
        let f = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(f).unwrap())
    };
    let mut args = SFD.to_vec();
    args.extend(["--csv", fifo.to_str().unwrap()]);
    let o = gearsfd(&args);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let text = reader.join().unwrap();
    assert_eq!(text.lines().next(), Some("theta_rad,z_m,p_pa"));
    assert!(text.lines().count() > 100, "{} lines", text.lines().count());
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO stays a FIFO");
    assert!(!partial_path(&fifo).exists());
    // a character device (a copy of /dev/null) is written in place, not replaced
    let node = d.join("null");
    assert!(Command::new("mknod").args([node.to_str().unwrap(), "c", "1", "3"]).status().unwrap().success());
    let mut args = SFD.to_vec();
    args.extend(["--csv", node.to_str().unwrap()]);
    let o = gearsfd(&args);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(std::fs::symlink_metadata(&node).unwrap().file_type().is_char_device());
    // a socket is not a text sink
    let sock = d.join("sock");
    let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    let mut args = SFD.to_vec();
    args.extend(["--csv", sock.to_str().unwrap()]);
    let o = gearsfd(&args);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("sock: is a socket, not a regular file"), "{}", err(&o));
    // a symbolic link is replaced only with --force (for a recording), its target kept
    let target = d.join("target.mcap");
    std::fs::write(&target, b"not ours to lose").unwrap();
    let link = d.join("link.mcap");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let l = link.to_str().unwrap();
    let o = gearsfd(&["run", "--rpm", "6000", "--periods", "2", "--no-sfd", "--out", l]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(err(&o).trim(), format!("gearsfd: error: {l}: the file exists; pass --force to replace it"));
    let o = gearsfd(&["run", "--rpm", "6000", "--periods", "2", "--no-sfd", "--out", l, "--force"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(std::fs::symlink_metadata(&link).unwrap().is_file(), "the link is replaced by the recording");
    assert_eq!(std::fs::read(&target).unwrap(), b"not ours to lose");
    std::fs::remove_dir_all(&d).ok();
}

const STUDY: [&str; 8] =
    ["study", "--preset", "default", "--rpm", "2000:20000:1000", "--threads", "1", "--quiet"];

#[test]
fn a_live_partial_is_refused_to_a_second_writer_to_force_and_to_resume_naming_its_process() {
    let d = dir("lock");
    let out = d.join("s.mcap");
    let o = out.to_str().unwrap();
    let mut child =
        bin().args(STUDY).args(["--out", o]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let pid = child.id();
    common::wait_for(&partial_path(&out), |r| r.cases().is_ok_and(|c| !c.is_empty()));
    let held = format!(
        "gearsfd: error: {o}.partial: process {pid} is writing this recording (it holds the file's lock); wait \
         for it to finish, or stop it (Ctrl-C or kill -TERM {pid} leaves an interrupted file that --resume \
         continues)"
    );
    let second = gearsfd(&["run", "--rpm", "6000", "--periods", "2", "--no-sfd", "--out", o]);
    let forced = gearsfd(&["run", "--rpm", "6000", "--periods", "2", "--no-sfd", "--out", o, "--force"]);
    let mut resume_args = STUDY.to_vec();
    resume_args.extend(["--resume", o]);
    let resumed = gearsfd(&resume_args);
    let still_running = child.try_wait().unwrap().is_none();
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(still_running, "the study ran while the others were refused");
    for (what, o) in [("second writer", &second), ("--force", &forced), ("--resume", &resumed)] {
        assert_eq!(o.status.code(), Some(1), "{what}: {}", err(o));
        let e = err(o);
        assert!(e.trim().ends_with(&held[held.find(": process").unwrap()..]), "{what}: {e}");
    }
    assert_eq!(err(&second).trim(), held);
    assert_eq!(err(&forced).trim(), held);
    // the killed writer's file is intact and now unlocked: a resume continues it
    let r = Reader::open(partial_path(&out)).unwrap();
    assert!(r.metadata().is_some());
    std::fs::remove_dir_all(&d).ok();
}

/// A two-point study of the `rich` set without dampers (about a second), recorded at `out`.
fn small_study(out: &Path, extra: &[&str]) -> Output {
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/small-study.toml");
    bin()
        .args(["study", "--config", cfg.to_str().unwrap(), "--rpm", "7800:8000:200", "--dampers", "none"])
        .args(["--directions", "forward", "--threads", "1", "--quiet"])
        .args(extra)
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn resume_refuses_a_file_and_partial_that_disagree_and_names_left_overs_of_earlier_resumes() {
    let d = dir("leftover");
    let out = d.join("s.mcap");
    let o = out.to_str().unwrap();
    let first = small_study(&out, &["--out"]);
    assert_eq!(first.status.code(), Some(0), "{}", err(&first));
    let original = std::fs::read(&out).unwrap();
    // both FILE and FILE.partial: the user says which one to continue
    std::fs::copy(&out, partial_path(&out)).unwrap();
    let both = small_study(&out, &["--resume"]);
    assert_eq!(both.status.code(), Some(1), "{}", err(&both));
    assert_eq!(
        err(&both).trim(),
        format!(
            "gearsfd: error: --resume {o}: both {o} (interrupted) and {o}.partial (unfinished: killed, or started \
             afresh later) exist and disagree; delete the one not to continue (or rename it elsewhere) and \
             resume again"
        )
    );
    std::fs::remove_file(partial_path(&out)).unwrap();
    // a resume killed before it finished leaves FILE.resume.partial; an older version's failed resume left
    // FILE.resume-source: each is named, never continued or deleted silently
    let mut aside = out.as_os_str().to_owned();
    aside.push(".resume-source");
    for left in [resume_partial_path(&out), PathBuf::from(aside)] {
        std::fs::copy(&out, &left).unwrap();
        let l = left.to_str().unwrap();
        let o2 = small_study(&out, &["--resume"]);
        assert_eq!(o2.status.code(), Some(1), "{}", err(&o2));
        assert_eq!(
            err(&o2).trim(),
            format!(
                "gearsfd: error: --resume {o}: {l} is left by an earlier resume that was killed or failed; it is \
                 a recording of this study (it may hold more points than {o}): to continue from it, rename it \
                 to {o} (replacing the older file) and resume again, or delete it to resume from the older file"
            )
        );
        assert!(left.exists());
        std::fs::remove_file(&left).unwrap();
    }
    assert_eq!(std::fs::read(&out).unwrap(), original, "the source is untouched by every refusal");
    // a resume given the .partial's name continues FILE (and finishes FILE, not FILE.partial)
    std::fs::rename(&out, partial_path(&out)).unwrap();
    let p = partial_path(&out);
    let resumed = small_study(&p, &["--json", "--out", o, "--resume"]);
    assert_eq!(resumed.status.code(), Some(0), "{}", err(&resumed));
    let v: serde_json::Value = serde_json::from_slice(&resumed.stdout).unwrap();
    assert_eq!(v["reused"], 2);
    assert!(out.exists() && !partial_path(&out).exists() && !resume_partial_path(&out).exists());
    assert_eq!(Reader::open(&out).unwrap().end_status(), Some(EndStatus::Complete));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_resume_that_fails_on_a_full_disk_leaves_its_source_and_the_next_resume_succeeds() {
    let scratch = dir("resume-full");
    let made = scratch.join("s.mcap");
    let first = small_study(&made, &["--out"]);
    assert_eq!(first.status.code(), Some(0), "{}", err(&first));
    let original = std::fs::read(&made).unwrap();
    let size_kib = original.len() as u64 / 1024 + 1;
    // room for the source and 64 KiB more: the resumed file (a copy of its points) cannot be finished
    let fs = common::Tmpfs::mount(&dir("resume-full-fs"), size_kib * 2 + 256);
    let out = fs.0.join("s.mcap");
    std::fs::write(&out, &original).unwrap();
    let filler = fs.0.join("filler");
    std::fs::write(&filler, vec![0u8; (size_kib as usize + 192) * 1024]).unwrap();
    let failed = small_study(&out, &["--resume"]);
    assert_eq!(failed.status.code(), Some(1), "{}", err(&failed));
    assert!(err(&failed).contains("No space left on device"), "{}", err(&failed));
    assert_eq!(std::fs::read(&out).unwrap(), original, "the source is as it was");
    assert!(!resume_partial_path(&out).exists(), "the failed resume's output is rolled back");
    assert!(!partial_path(&out).exists());
    let names: Vec<String> = std::fs::read_dir(&fs.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "only the source and the filler remain: {names:?}");
    // with room again, the same resume completes
    std::fs::remove_file(&filler).unwrap();
    let again = small_study(&out, &["--json", "--resume"]);
    assert_eq!(again.status.code(), Some(0), "{}", err(&again));
    let v: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(v["reused"], 2);
    assert_eq!(Reader::open(&out).unwrap().topic_counts()["/summary"], 2);
    drop(fs);
    std::fs::remove_dir_all(&scratch).ok();
}

#[test]
fn an_os_error_is_printed_once_with_its_path() {
    let fs = common::Tmpfs::mount(&dir("readonly"), 64);
    assert!(
        Command::new("mount").args(["-o", "remount,ro", fs.0.to_str().unwrap()]).status().unwrap().success()
    );
    let out = fs.0.join("r.mcap");
    let o = gearsfd(&["run", "--rpm", "6000", "--periods", "2", "--no-sfd", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        err(&o).trim(),
        format!("gearsfd: error: {}.partial: Read-only file system (os error 30)", out.display())
    );
}
