//! The command line: bad input gives clear errors naming the file and the problem; recovered inputs exit 3
//! and say so; usage errors exit 2; a closed stdout pipe exits 0; every subcommand runs on the reference.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::io::Read;
use std::process::{Command, Stdio};

use gearsfd::record::{Writer, WriterOptions};
use support::{analyze, analyze_raw, reference, stderr, stdout, study_cases, tmp, write_study};

fn fails_with(args: &[&str], code: i32, needles: &[&str]) {
    let o = analyze(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}:\n{err}");
    }
}

#[test]
fn bad_inputs_give_errors_naming_the_file_and_the_problem() {
    let dir = tmp("cli-bad");
    let missing = dir.join("nope.mcap");
    let m = missing.to_str().unwrap();
    for cmd in ["summary", "classify", "export"] {
        let mut args = vec![cmd, m];
        if cmd == "export" {
            args.extend(["--format", "csv"]);
        }
        fails_with(&args, 1, &[m, "no such file"]);
    }
    let d = dir.to_str().unwrap();
    fails_with(&["summary", d], 1, &[d, "is a directory, not a recording"]);
    let text = dir.join("notes.txt");
    std::fs::write(&text, "just some text, not a recording\n").unwrap();
    let t = text.to_str().unwrap();
    fails_with(&["spectrum", t, "--case", "0"], 1, &[t, "not an MCAP file"]);
    let foreign = dir.join("foreign.mcap");
    {
        let mut w =
            mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&foreign).unwrap())).unwrap();
        w.finish().unwrap();
    }
    let f = foreign.to_str().unwrap();
    fails_with(&["summary", f], 1, &[f, "not a gearsfd recording"]);
    let r = reference();
    let r = r.to_str().unwrap();
    fails_with(&["spectrum", r, "--case", "7"], 1, &[r, "no case 7 (case ids: 0)"]);
    fails_with(&["spectrum", r, "--rpm", "9000"], 1, &[r, "no case at 9000 rpm (speeds in rpm: 8000)"]);
    fails_with(
        &["spectrum", r, "--rpm", "8000", "--damper", "linear"],
        1,
        &[r, "no case matches 8000 rpm, damper linear"],
    );
    fails_with(
        &["spectrum", r, "--case", "0", "--coord", "x9_m"],
        1,
        &["--coord \"x9_m\": not a state name"],
    );
    fails_with(&["lyapunov-data", r, "--case", "0"], 1, &[r, "257 samples", "--history-at"]);
}

#[test]
fn truncated_and_killed_recordings_are_read_as_far_as_they_are_complete() {
    let dir = tmp("cli-truncated");
    let good = dir.join("study.mcap");
    write_study(&good, &study_cases());
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let c = cut.to_str().unwrap();
    let o = analyze(&["summary", c]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("status          truncated: ") && out.contains("complete chunks recovered"),
        "{out}"
    );
    assert!(stderr(&o).contains("note: the input is truncated"), "{}", stderr(&o));
    let cases = out.lines().filter(|l| l.contains(" sfd ")).count();
    assert!((4..14).contains(&cases), "a 60 % cut keeps some cases: {cases}\n{out}");

    // killed: the writer was never finished (no summary section, no end record)
    let killed = dir.join("killed.mcap");
    let mut w = Writer::create(
        &killed,
        &support::run_info(),
        WriterOptions { chunk_size_bytes: 16 * 1024, replace: true, ..Default::default() },
    )
    .unwrap();
    for s in study_cases().iter().take(3) {
        s.write(&mut w);
    }
    // the live file of an open recording is FILE.partial
    let partial = std::fs::read(gearsfd::record::partial_path(&killed)).unwrap();
    drop(w);
    std::fs::write(&killed, &partial).unwrap();
    let k = killed.to_str().unwrap();
    for args in [
        vec!["summary", k],
        vec!["classify", k],
        vec!["export", k, "--format", "json"],
        vec!["spectrum", k, "--case", "1"],
    ] {
        let o = analyze(&args);
        assert_eq!(o.status.code(), Some(3), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("truncated"), "{args:?}: {}", stderr(&o));
    }
    let o = analyze(&["export", k, "--format", "json"]);
    let rows: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 3, "the three finished cases");
}

#[test]
fn study_summary_recomputes_the_sweep_table() {
    let dir = tmp("cli-study");
    let file = dir.join("study.mcap");
    write_study(&file, &study_cases());
    let o = analyze(&["summary", file.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["status"], "complete");
    assert_eq!(v["cases"].as_array().unwrap().len(), 14);
    assert_eq!(v["plan"]["speeds"], 7);
    assert_eq!(v["config"]["preset"], "default");
    assert_eq!(v["config"]["preset_recorded"], true);
    // the synthetic grid differs from the preset's
    let keys: Vec<&str> =
        v["config"]["differences"].as_array().unwrap().iter().map(|d| d["key"].as_str().unwrap()).collect();
    assert_eq!(keys, ["sweep.speed_max_rpm", "sweep.speed_step_rpm"]);
    let t = &v["sweeps"][0];
    assert_eq!(t["damper"], "sfd");
    assert_eq!(t["plan_source"], "metadata");
    assert_eq!(t["agrees"], true, "{t}");
    let r = &t["recomputed"];
    // forward period 2 from 5000 rpm, backward from 6000 rpm: the attractors differ at 5000 rpm
    assert_eq!(
        r["bistable_ranges"],
        serde_json::json!([{"lo_rpm": 5000.0, "hi_rpm": 5000.0, "reason": "period"}])
    );
    assert_eq!(
        r["class_ranges"],
        serde_json::json!([
            {"direction": "forward", "class": "periodic", "period_n": 1, "lo_rpm": 2000.0, "hi_rpm": 4000.0},
            {"direction": "forward", "class": "periodic", "period_n": 2, "lo_rpm": 5000.0, "hi_rpm": 8000.0},
            {"direction": "backward", "class": "periodic", "period_n": 1, "lo_rpm": 2000.0, "hi_rpm": 5000.0},
            {"direction": "backward", "class": "periodic", "period_n": 2, "lo_rpm": 6000.0, "hi_rpm": 8000.0},
        ])
    );
    // no family orbits recorded: no bifurcation events
    assert_eq!(r["bifurcation_events"], serde_json::json!([]));
    let text = stdout(&analyze(&["summary", file.to_str().unwrap()]));
    assert!(text.contains("stored /sweep: identical to the recomputed one"), "{text}");
    assert!(text.contains("bistable     5000 rpm (period)"), "{text}");
}

#[test]
fn a_changed_sweep_and_failed_points_are_reported() {
    let dir = tmp("cli-study-changed");
    // a failed point in the middle of the forward chain, and a stored /sweep that was edited
    let mut cases = study_cases();
    cases[2].failed = true;
    let mut sweep = support::sweep_of(&cases);
    assert_eq!(sweep.failed_case_ids, vec![2]);
    sweep.bistable_ranges[0].hi_rpm = 6000.0;
    let file = dir.join("study.mcap");
    support::write_recording(&file, &support::study_run_info(), &cases, Some(&sweep));
    let o = analyze(&["summary", file.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "a difference is a finding, not a failure: {}", stderr(&o));
    assert!(stderr(&o).contains("differs from the one recomputed"), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["failed_points"], 1);
    let failed = &v["cases"][2];
    assert_eq!(
        (failed["motion_class"].as_str(), failed["reason"].as_str()),
        (Some("failed"), Some("film_eccentricity_limit"))
    );
    let t = &v["sweeps"][0];
    assert_eq!(t["agrees"], false);
    let d = t["differences"].as_array().unwrap();
    assert_eq!(d.len(), 1, "{d:?}");
    assert_eq!(d[0]["field"], "bistable_ranges");
    assert_eq!(d[0]["only_stored"][0]["hi_rpm"], 6000.0);
    assert_eq!(d[0]["only_recomputed"][0]["hi_rpm"], 5000.0);
    assert_eq!(t["failed_points"][0]["case_id"], 2);
    // a failed point splits the forward class range
    let fwd: Vec<(f64, f64)> = t["recomputed"]["class_ranges"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["direction"] == "forward")
        .map(|r| (r["lo_rpm"].as_f64().unwrap(), r["hi_rpm"].as_f64().unwrap()))
        .collect();
    assert_eq!(fwd, [(2000.0, 3000.0), (5000.0, 8000.0)]);
    // --strict turns the difference into a failure
    let o = analyze(&["summary", file.to_str().unwrap(), "--strict"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("DIFFERS") && text.contains("failed       case 2 forward 4000 rpm"), "{text}");
}

#[test]
fn usage_errors_exit_2_and_every_subcommand_parses() {
    assert_eq!(analyze_raw(&[]).status.code(), Some(2));
    assert_eq!(analyze_raw(&["spectrum"]).status.code(), Some(2));
    assert_eq!(analyze_raw(&["export", "x.mcap", "--format", "xml"]).status.code(), Some(2));
    assert_eq!(analyze_raw(&["frobnicate"]).status.code(), Some(2));
    for cmd in ["summary", "verify", "spectrum", "classify", "lyapunov-data", "plot", "report", "export"] {
        let o = analyze_raw(&[cmd, "--help"]);
        assert_eq!(o.status.code(), Some(0), "{cmd} --help");
        assert!(stdout(&o).contains("Usage"), "{cmd}");
    }
    let r = reference();
    let r = r.to_str().unwrap();
    for args in [
        vec!["summary", r],
        vec!["verify", r],
        vec!["classify", r],
        vec!["spectrum", r, "--case", "0"],
        vec!["export", r, "--format", "csv"],
    ] {
        let o = analyze(&args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn a_closed_stdout_pipe_exits_0_silently() {
    let dir = tmp("cli-pipe");
    let file = dir.join("study.mcap");
    write_study(&file, &study_cases());
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearsfd-analyze"))
        .args(["export", file.to_str().unwrap(), "--history", "--case", "3", "--format", "csv", "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.as_mut().unwrap().read_exact(&mut first).unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn ctrl_c_exits_130() {
    let dir = tmp("cli-sigint");
    let file = dir.join("big.mcap");
    let cases: Vec<support::Synthetic> = (0..600)
        .map(|id| support::Synthetic {
            id,
            speed_rpm: 2000.0 + f64::from(id),
            direction: gearsfd::vocab::Direction::Forward,
            label: "with_sfd",
            branch_um: vec![10.0],
            lambda_1_s: -20.0,
            ..Default::default()
        })
        .collect();
    support::write_recording(&file, &support::run_info(), &cases, None);
    let child = Command::new(env!("CARGO_BIN_EXE_gearsfd-analyze"))
        .args(["summary", "--quiet", file.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
}
