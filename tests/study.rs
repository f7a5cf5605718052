//! `gearsfd study` and `gearsfd sweep` end to end on small plans: thread count and resume give equal
//! recordings, a failing point is recorded and its chain continues, Lyapunov exponents agree with the
//! Floquet multipliers of converged stable orbits, and the as-printed equations at 16400 rpm without SFD
//! are quasi-periodic.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::record::equal::compare;
use gearsfd::record::{
    Bifurcation, CaseFailure, CaseInfo, FailureKind, FloquetResult, FloquetRole, LyapunovResult, Reader,
    SweepResult, partial_path,
};
use gearsfd::vocab::{ExponentMethod, MotionClass};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

fn gearsfd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd")).args(args).output().unwrap()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearsfd-study-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The default configuration with the small test settings: 100 window periods and stroboscopic points,
/// 32 recorded periods, Lyapunov 50 + 50 periods (extended to at most 200).
fn small_config(dir: &Path, edit: &[(&str, &str)]) -> PathBuf {
    config_with(dir, edit, true)
}

/// As [`small_config`]; `short_lyapunov = false` keeps the study's Lyapunov defaults (300 + 300 periods).
fn config_with(dir: &Path, edit: &[(&str, &str)], short_lyapunov: bool) -> PathBuf {
    let mut text = String::from_utf8(gearsfd(&["params"]).stdout).unwrap();
    let mut study = false;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with('[') {
                study = l == "[study]";
            }
            let key = l.split(" = ").next().unwrap_or("");
            let replaced = match (study, key) {
                (true, "window_periods") => Some("window_periods = 100"),
                (true, "poincare_points") => Some("poincare_points = 100"),
                (true, "recorded_periods") => Some("recorded_periods = 32"),
                (true, "lyapunov_settle_periods") if short_lyapunov => Some("lyapunov_settle_periods = 50"),
                (true, "lyapunov_periods") if short_lyapunov => Some("lyapunov_periods = 50"),
                (true, "lyapunov_max_periods") if short_lyapunov => Some("lyapunov_max_periods = 200"),
                _ => None,
            };
            replaced.map_or_else(|| l.to_string(), str::to_string)
        })
        .collect();
    text = lines.join("\n") + "\n";
    for (from, to) in edit {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let p = dir.join("small.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn study(cfg: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args =
        vec!["study", "--config", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet", "--json"];
    args.extend_from_slice(extra);
    gearsfd(&args)
}

const GRID: &str = "6000:8000:500";

#[test]
fn one_and_two_threads_give_equal_recordings() {
    let d = dir("threads");
    let cfg = small_config(&d, &[]);
    let (a, b) = (d.join("one.mcap"), d.join("two.mcap"));
    let one = study(&cfg, &a, &["--rpm", GRID, "--threads", "1"]);
    assert!(one.status.success(), "{}", String::from_utf8_lossy(&one.stderr));
    let two = study(&cfg, &b, &["--rpm", GRID, "--threads", "2"]);
    assert!(two.status.success(), "{}", String::from_utf8_lossy(&two.stderr));
    let report: serde_json::Value = serde_json::from_slice(&two.stdout).unwrap();
    assert_eq!(report["threads_used"], 2, "two chains ran on two worker threads");
    assert_eq!(report["points"], 20, "5 speeds × 2 dampers × 2 directions");
    let one_r: serde_json::Value = serde_json::from_slice(&one.stdout).unwrap();
    assert_eq!(one_r["threads_used"], 1);
    let (ra, rb) = (Reader::open(&a).unwrap(), Reader::open(&b).unwrap());
    compare(&ra, &rb).unwrap();
    assert_eq!(ra.topic_counts()["/sweep"], 2, "one /sweep per damper");
    // the same comparison notices a difference
    let c = d.join("other.mcap");
    let other = study(&cfg, &c, &["--rpm", "6000:8000:1000", "--threads", "2"]);
    assert!(other.status.success());
    assert!(compare(&ra, &Reader::open(&c).unwrap()).is_err());

    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn lyapunov_exponents_agree_with_the_multipliers_of_converged_stable_orbits() {
    // the study's Lyapunov settings (300 settling + 300 accumulated periods): fewer periods leave an
    // O(1/t) bias of several per cent on this strongly non-normal tangent map
    let d = dir("lyapunov");
    // the QR spectrum at every point (the study's default, "auto", takes these points' exponents from
    // their multipliers: tests/lyapunov_methods.rs)
    let cfg = config_with(&d, &[("lyapunov = \"auto\"", "lyapunov = \"always\"")], false);
    let a = d.join("l.mcap");
    let out = study(&cfg, &a, &["--rpm", "4000:16000:3000", "--directions", "forward"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ra = Reader::open(&a).unwrap();
    // Lyapunov exponents vs Floquet multipliers at every point whose attractor converged stable:
    // λ1 = ln|μ|max/(nT) within max(spread, 2 %) — for a complex leading pair, (λ1 + λ2)/2 with the pair's
    // spread — and at ≥ 90 % of those points the spread is ≤ 5 % of the value.
    let cases: Vec<CaseInfo> = ra.cases().unwrap();
    let (mut checked, mut tight) = (0, 0);
    for case in &cases {
        let fl: Vec<FloquetResult> = ra.read_case(case.case_id).unwrap();
        let Some(att) =
            fl.iter().find(|f| f.role == Some(FloquetRole::Attractor) && f.bifurcation == Bifurcation::None)
        else {
            continue;
        };
        let l: LyapunovResult = ra.read_case::<LyapunovResult>(case.case_id).unwrap().pop().unwrap();
        assert!(l.from_orbit.unwrap(), "started on the converged orbit");
        let expected = att.max_modulus.ln() / (f64::from(att.period_n) * case.system_period_s);
        let complex = att.multipliers_im[0].abs() > 1e-8 * att.max_modulus;
        let (value, spread) = if complex {
            (0.5 * (l.exponents_1_s[0] + l.exponents_1_s[1]), l.pair_spread_1_s.unwrap())
        } else {
            (l.exponents_1_s[0], l.spread_1_s.as_ref().unwrap()[0])
        };
        let tol = spread.max(0.02 * expected.abs());
        assert!(
            (value - expected).abs() <= tol,
            "{} rpm {}: Lyapunov {value} vs Floquet {expected} 1/s (tolerance {tol}, complex pair {complex})",
            case.speed_rpm,
            case.label
        );
        checked += 1;
        if spread <= 0.05 * value.abs() {
            tight += 1;
        }
    }
    println!("{checked} stable points checked, {tight} with spread ≤ 5 %");
    assert!(checked >= 8, "{checked}");
    assert!(tight * 10 >= checked * 9, "spread ≤ 5 % at {tight} of {checked} points");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn auto_and_always_give_the_same_classes_events_and_ranges() {
    let d = dir("auto-always");
    let auto_cfg = small_config(&d, &[]);
    let a = d.join("auto.mcap");
    let out = study(&auto_cfg, &a, &["--rpm", "6000:9000:500"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let always_dir = d.join("always");
    std::fs::create_dir_all(&always_dir).unwrap();
    let always_cfg = small_config(&always_dir, &[("lyapunov = \"auto\"", "lyapunov = \"always\"")]);
    let b = d.join("always.mcap");
    let out = study(&always_cfg, &b, &["--rpm", "6000:9000:500"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (ra, rb) = (Reader::open(&a).unwrap(), Reader::open(&b).unwrap());
    let (sa, sb): (Vec<SweepResult>, Vec<SweepResult>) = (ra.read_all().unwrap(), rb.read_all().unwrap());
    assert_eq!(sa.len(), 2);
    // classes, periods, events, jumps, bistable and chaotic ranges, maxima: all of /sweep
    assert_eq!(sa, sb, "the sweep-level results do not depend on the exponents' method");
    let cases = ra.cases().unwrap();
    let (mut floquet, mut qr) = (0, 0);
    for c in &cases {
        let (x, y) = (ra.summary(c.case_id).unwrap().unwrap(), rb.summary(c.case_id).unwrap().unwrap());
        assert_eq!(
            (x.motion_class, x.period_n, &x.motion_reason),
            (y.motion_class, y.period_n, &y.motion_reason),
            "case {} at {} rpm",
            c.case_id,
            c.speed_rpm
        );
        let la: LyapunovResult = ra.read_case::<LyapunovResult>(c.case_id).unwrap().pop().unwrap();
        let lb: LyapunovResult = rb.read_case::<LyapunovResult>(c.case_id).unwrap().pop().unwrap();
        assert_eq!(lb.method, Some(ExponentMethod::Qr), "always: QR at every point");
        match la.method() {
            ExponentMethod::Floquet => {
                floquet += 1;
                // λ1 of the certified orbit vs the QR spectrum (50 + 50 periods): within max(2 × spread,
                // 2 %), a complex leading pair by its mean (whose members converge only as O(1/t))
                let fl: Vec<FloquetResult> = ra.read_case(c.case_id).unwrap();
                let att = fl.iter().find(|f| f.role == Some(FloquetRole::Attractor)).unwrap();
                let complex = att.multipliers_im[0].abs() > 1e-8 * att.max_modulus;
                let f = la.exponents_1_s[0];
                let from_mu = att.max_modulus.ln() / (f64::from(att.period_n) * c.system_period_s);
                assert!((f - from_mu).abs() <= 1e-12 * f.abs(), "λ1 {f} vs ln|μ|max/(nT) {from_mu}");
                let (q, spread) = if complex {
                    (0.5 * (lb.exponents_1_s[0] + lb.exponents_1_s[1]), lb.pair_spread_1_s.unwrap())
                } else {
                    (lb.exponents_1_s[0], lb.spread_1_s.as_ref().unwrap()[0])
                };
                let tol = (2.0 * spread).max(0.02 * f.abs());
                assert!(
                    (f - q).abs() <= tol,
                    "case {}: λ1 Floquet {f} vs QR {q} (tolerance {tol})",
                    c.case_id
                );
            }
            ExponentMethod::Qr => {
                qr += 1;
                assert_eq!(
                    la, lb,
                    "case {}: a point that is not certified runs the same QR spectrum",
                    c.case_id
                );
            }
        }
    }
    println!("{floquet} Floquet-derived, {qr} QR of {} points", cases.len());
    assert!(floquet * 2 >= cases.len(), "most points of this grid are certified stable orbits: {floquet}");
    std::fs::remove_dir_all(&d).ok();
}

fn complete_points(path: &Path) -> usize {
    let Ok(bytes) = std::fs::read(path) else { return 0 };
    let Ok(r) = Reader::from_bytes(&bytes, path) else { return 0 };
    r.topic_counts().get("/summary").copied().unwrap_or(0)
        + r.topic_counts().get("/failure").copied().unwrap_or(0)
}

#[test]
fn a_study_killed_after_k_points_resumes_to_the_uninterrupted_recording() {
    let d = dir("resume");
    let cfg = small_config(&d, &[]);
    let grid = "6000:10000:1000";
    let full = d.join("full.mcap");
    let out = study(&cfg, &full, &["--rpm", grid]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let killed = d.join("killed.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearsfd"))
        .args([
            "study",
            "--config",
            cfg.to_str().unwrap(),
            "--rpm",
            grid,
            "--out",
            killed.to_str().unwrap(),
            "--quiet",
        ])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let partial = partial_path(&killed);
    let mut waited = 0;
    while complete_points(&partial) < 4 {
        std::thread::sleep(Duration::from_millis(20));
        waited += 1;
        assert!(waited < 3000, "no points written in 60 s");
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(!killed.exists() && partial.exists(), "a killed study leaves FILE.partial only");
    let k = {
        let r = Reader::open(&partial).unwrap();
        let cfg_text = r.metadata().unwrap().config_toml.clone();
        let plan: gearsfd::results::plan::Plan =
            serde_json::from_str(r.metadata().unwrap().plan_json.as_ref().unwrap()).unwrap();
        let _ = cfg_text;
        gearsfd::sweep::study::complete_points(&r, &plan).unwrap().2.len()
    };
    assert!((4..20).contains(&k), "{k} complete points");
    // a second writer is refused while FILE.partial exists
    let again = study(&cfg, &killed, &["--rpm", grid]);
    assert_eq!(again.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&again.stderr)
            .contains("killed.mcap.partial: an unfinished recording (.partial) exists"),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let resumed = study(&cfg, &killed, &["--rpm", grid, "--resume", killed.to_str().unwrap()]);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    let report: serde_json::Value = serde_json::from_slice(&resumed.stdout).unwrap();
    assert_eq!(report["reused"], k as u64);
    assert_eq!(report["computed"], 20 - k as u64);
    assert!(killed.exists() && !partial.exists());
    assert!(
        std::fs::read_dir(&d).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains("resume-source")),
        "the source is deleted"
    );
    compare(&Reader::open(&full).unwrap(), &Reader::open(&killed).unwrap()).unwrap();
    // resuming with another configuration or plan is refused, naming the first difference
    let other = study(&cfg, &killed, &["--rpm", "6000:9000:1000", "--resume", killed.to_str().unwrap()]);
    assert_eq!(other.status.code(), Some(1));
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(
        err.contains("the configuration differs from this run's")
            && err.contains("\"speed_max_rpm = 10000.0\" vs \"speed_max_rpm = 9000.0\""),
        "{err}"
    );
    let other =
        study(&cfg, &killed, &["--rpm", grid, "--pressure-at", "8000", "--resume", killed.to_str().unwrap()]);
    assert_eq!(other.status.code(), Some(1));
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(err.contains("the plan differs from this run's"), "{err}");
    assert!(killed.exists(), "a refused resume leaves the file in place");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_failing_point_is_recorded_and_its_chain_continues() {
    // With the default set the steady film eccentricity peaks at ε ≈ 0.42 near 8400 rpm (≤ 0.411 elsewhere);
    // a chain started at 2000 rpm (where the start from the static state overshoots least) with
    // eps_max = 0.419 fails there and nowhere else.
    let d = dir("failure");
    let cfg = small_config(&d, &[("eps_max = 0.95", "eps_max = 0.419")]);
    let out_path = d.join("f.mcap");
    let out = study(
        &cfg,
        &out_path,
        &["--rpm", "2000:10000:400", "--dampers", "sfd", "--directions", "forward", "--no-lyapunov"],
    );
    assert_eq!(
        out.status.code(),
        Some(3),
        "finished with failed points: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = Reader::open(&out_path).unwrap();
    let failures: Vec<CaseFailure> = r.read_all().unwrap();
    assert!(!failures.is_empty());
    for f in &failures {
        assert_eq!(f.kind, FailureKind::FilmEccentricityLimit, "{}", f.message);
        assert!(f.message.contains("eps_max = 0.419"), "{}", f.message);
        assert!(r.summary(f.case_id).unwrap().is_none(), "a failed point has no /summary");
    }
    let cases = r.cases().unwrap();
    let speed = |id: u32| cases.iter().find(|c| c.case_id == id).unwrap().speed_rpm;
    assert_eq!(failures.iter().map(|f| speed(f.case_id)).collect::<Vec<_>>(), [8400.0]);
    let after = cases.iter().find(|c| c.speed_rpm == 8800.0).unwrap();
    assert!(r.summary(after.case_id).unwrap().is_some(), "the chain continued after the failure");
    assert_eq!(after.start, Some(gearsfd::record::CaseStart::Handover), "from the last good state");
    let sweep: Vec<SweepResult> = r.read_all().unwrap();
    assert_eq!(sweep[0].failed_case_ids, failures.iter().map(|f| f.case_id).collect::<Vec<_>>());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn the_printed_equations_at_16400_rpm_without_sfd_are_quasi_periodic_not_chaotic() {
    let d = dir("as-printed");
    let out_path = d.join("p.mcap");
    let out = gearsfd(&[
        "sweep",
        "--preset",
        "as_printed",
        "--damper",
        "none",
        "--rpm",
        "16400:16400:200",
        "--directions",
        "forward",
        "--out",
        out_path.to_str().unwrap(),
        "--quiet",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = Reader::open(&out_path).unwrap();
    let s = r.summary(0).unwrap().unwrap();
    let l: LyapunovResult = r.read_case::<LyapunovResult>(0).unwrap().pop().unwrap();
    println!(
        "{:?} {:?} λ {:?} spread {:?} periods {:?}",
        s.motion_class, s.motion_reason, l.exponents_1_s, l.spread_1_s, l.accumulated_periods
    );
    assert_eq!(s.motion_class, MotionClass::QuasiPeriodic, "{:?}", s.motion_reason);
    assert!(l.exponents_1_s[0].abs() < 10.0, "λ1 = {} 1/s", l.exponents_1_s[0]);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn the_marginal_floquet_case_round_trips_as_marginal() {
    use gearsfd::analysis::Stability;
    let b = gearsfd::produce::convert::bifurcation(Stability::Marginal);
    assert_eq!(b, Bifurcation::Marginal);
    let text = serde_json::to_string(&b).unwrap();
    assert_eq!(text, "\"marginal\"");
    assert_eq!(serde_json::from_str::<Bifurcation>(&text).unwrap(), Bifurcation::Marginal);
    assert_eq!(Stability::Marginal.label(), "marginal (|μ| = 1)");
}
