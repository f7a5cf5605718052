//! A real study recording, made through the library as `gearsfd study` makes it (5 speeds × 2 dampers ×
//! 2 directions, Lyapunov 50 + 50 periods, all 16 exponents and the film pressure at one speed), read back:
//! the stored `/sweep` equals the one recomputed with the library's rules, the recomputed motion class
//! agrees with the producer's at every point, `ppv_recorded_um` is reproduced bit for bit, both
//! validators call it complete, and its figures show the recorded data where they are.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use gearsfd::case::Interrupt;
use gearsfd::config::{RunConfig, presets};
use gearsfd::results::plan::{Plan, PlanKind, PointOptions};
use gearsfd::sweep::study::{StudyRequest, run_study};
use gearsfd::vocab::{DamperKind, Direction};
use gearsfd_analyze::cases::{LATERAL, Scan};
use gearsfd_analyze::classify::classify_all;
use gearsfd_analyze::figures::PALETTE;
use gearsfd_analyze::figures::build::{PlotOptions, plot};
use gearsfd_analyze::sweep::sweep_checks;
use gearsfd_analyze::{ScanOptions, scan};
use support::{analyze, check_files, near, python, python_script, stderr, stdout};

/// The speed with all 16 exponents and pressure fields.
const FULL_RPM: f64 = 17600.0;

/// The study, made once per test binary: 17200…18000 rpm in steps of 200 (quasi-periodic, unresolved and
/// chaotic points without the film, a bistable range with it).
fn study() -> &'static Path {
    static STUDY: OnceLock<PathBuf> = OnceLock::new();
    STUDY.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("analyze").join("real-study");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("study.mcap");
        let mut t = presets::toml("default").unwrap();
        (t.sweep.speed_min_rpm, t.sweep.speed_max_rpm, t.sweep.speed_step_rpm) = (17200.0, 18000.0, 200.0);
        t.study.lyapunov_settle_periods = 50;
        t.study.lyapunov_periods = 50;
        t.study.lyapunov_max_periods = 50;
        let cfg = RunConfig::from_toml(t).unwrap();
        let plan = Plan::new(
            PlanKind::Study,
            &cfg,
            &[DamperKind::Sfd, DamperKind::None],
            &[Direction::Forward, Direction::Backward],
            PointOptions {
                full_spectrum_at_rpm: vec![FULL_RPM],
                pressure_at_rpm: vec![FULL_RPM],
                history_periods: 2000,
                ..PointOptions::default()
            },
        )
        .unwrap();
        let never = Interrupt::never();
        let r = run_study(StudyRequest {
            cfg: &cfg,
            preset: Some("default".into()),
            command_line: "gearsfd study --rpm 17200:18000:200 --full-spectrum-at 17600 --pressure-at 17600"
                .into(),
            plan,
            out: out.clone(),
            force: true,
            resume: None,
            threads: 2,
            on_point: &|| {},
            interrupt: &never,
            shard: None,
            shard_args: vec![],
        })
        .unwrap();
        assert_eq!((r.computed, r.failed, r.interrupted), (20, 0, false));
        out
    })
}

fn scanned() -> Scan {
    scan(study(), &ScanOptions { points: true, quiet: true, ..Default::default() }, &mut |_| Ok(())).unwrap()
}

#[test]
fn the_stored_sweep_equals_the_one_recomputed_with_the_library() {
    let s = scanned();
    let checks = sweep_checks(&s);
    assert_eq!(checks.len(), 2, "one /sweep per damper");
    for c in &checks {
        assert_eq!(c.plan_source, "metadata");
        assert!(c.stored.is_some(), "{}: no stored /sweep", c.damper);
        assert_eq!(c.agrees, Some(true), "{}: {:#?}", c.damper, c.differences);
        assert_eq!(c.missing_points, 0);
    }
    // the comparison is not vacuous: the study has ranges, jumps or events
    let r: Vec<usize> = checks
        .iter()
        .map(|c| {
            let x = &c.recomputed;
            x.class_ranges.len() + x.bistable_ranges.len() + x.jumps.len() + x.bifurcation_events.len()
        })
        .collect();
    assert!(r.iter().sum::<usize>() > 6, "{r:?}");
    assert!(checks.iter().any(|c| !c.recomputed.bistable_ranges.is_empty()), "no bistable range");
    let o = analyze(&["summary", study().to_str().unwrap(), "--strict"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert_eq!(text.matches("stored /sweep: identical to the recomputed one").count(), 2, "{text}");
    assert!(text.contains("preset default") && text.contains("plan            study: 5 speeds"), "{text}");
    // lyapunov = "auto": the summary counts the points of each method, from the file's messages
    let methods: Vec<gearsfd::vocab::ExponentMethod> =
        scanned().cases.iter().filter_map(|c| c.lyapunov.as_ref().map(|l| l.method())).collect();
    let floquet = methods.iter().filter(|m| **m == gearsfd::vocab::ExponentMethod::Floquet).count();
    assert!(
        floquet > 0 && floquet < methods.len(),
        "both methods in this study: {floquet} of {}",
        methods.len()
    );
    let line = format!(
        "  Lyapunov exponents: {} QR spectra, {floquet} from the Floquet multipliers of certified stable orbits\n",
        methods.len() - floquet
    );
    assert!(text.contains(&line), "{line} in {text}");
}

#[test]
fn the_point_summaries_equal_those_of_all_messages() {
    // the scan stands for the /state rows by their minima and maxima; the library's point summary of every
    // message of each case (as the producer computed it) gives the same summary, bit for bit
    use gearsfd::record::{AnyMessage, Reader};
    use gearsfd::results::point::PointMessages;
    let s = scanned();
    let reader = Reader::open(study()).unwrap();
    for c in &s.cases {
        let id = c.id();
        let mut group = vec![AnyMessage::Case(reader.case(id).unwrap().unwrap())];
        group.extend(reader.states(id).unwrap().into_iter().map(AnyMessage::State));
        group.push(AnyMessage::Poincare(reader.poincare(id).unwrap().unwrap()));
        group.extend(reader.read_case(id).unwrap().into_iter().map(AnyMessage::Floquet));
        group.push(AnyMessage::Summary(reader.summary(id).unwrap().unwrap()));
        let full = PointMessages::of(&group).point().unwrap().summary;
        assert_eq!(c.point.as_ref(), Some(&full), "case {id}");
    }
}

#[test]
fn the_recomputed_class_agrees_with_the_producer_at_every_point() {
    let s = scanned();
    let rows = classify_all(&s);
    assert_eq!(rows.len(), 20);
    let bad: Vec<_> = rows.iter().filter(|r| !r.agrees).collect();
    assert!(bad.is_empty(), "disagreements: {bad:#?}");
    assert!(rows.iter().all(|r| r.basis == "evidence"));
    let mut classes: Vec<&str> = rows.iter().filter_map(|r| r.class.as_deref()).collect();
    classes.sort_unstable();
    classes.dedup();
    assert!(classes.len() >= 3, "a study with several classes: {classes:?}");
    let o = analyze(&["classify", study().to_str().unwrap(), "--strict"]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("recomputed classes agree with the recorded ones (20 cases)"));
}

#[test]
fn the_recorded_ppv_is_reproduced_bit_for_bit_at_every_point() {
    let s = scanned();
    for c in &s.cases {
        for name in LATERAL {
            let (ours, stored) = (c.ppv_recorded_um(name).unwrap(), c.stored_ppv_recorded_um(name).unwrap());
            assert_eq!(ours.to_bits(), stored.to_bits(), "case {} {name}: {ours} vs {stored}", c.id());
        }
    }
}

#[test]
fn both_validators_and_the_python_example_read_it() {
    let o = analyze(&["verify", study().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).trim_end().ends_with(": complete"));
    let py = python("mcap, jsonschema, zstandard");
    let o = Command::new(&py).arg(python_script("validate_recording.py")).arg(study()).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).trim_end().ends_with(": complete"));
    let o = Command::new(&py).arg(python_script("read_example.py")).arg(study()).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains(&format!("schema version {}, preset default", gearsfd::record::SCHEMA_VERSION))
            && out.contains("20 cases in 4 chains"),
        "{out}"
    );
}

#[test]
fn the_figures_show_the_recorded_data_where_it_is() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("analyze").join("real-study-figures");
    let _ = std::fs::remove_dir_all(&dir);
    let r = plot(
        study(),
        &dir,
        &PlotOptions { coord: 0, speeds: vec![FULL_RPM], quiet: true, keep_sections: false },
    )
    .unwrap();
    check_files(&r.figures);
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    for want in [
        "bifurcation-sfd",
        "bifurcation-none",
        "ppv-sfd",
        "ppv-none",
        "stability",
        "dynamic-factor-dte",
        "support-force",
        "campbell",
        "floquet",
        "waterfall",
        "dampers-side-by-side",
    ] {
        assert!(names.contains(&want), "missing {want}: {names:?}");
    }
    assert!(names.iter().any(|n| n.starts_with("pressure-case")), "{names:?}");
    let s = scanned();
    let fig = |name: &str| r.figures.iter().find(|f| f.name == name).unwrap();

    // bifurcation diagrams: ink of the direction's colour at the extremes of every case's strobe values,
    // none half-way between speeds
    for damper in ["sfd", "none"] {
        let f = fig(&format!("bifurcation-{damper}"));
        let img = image::open(&f.png).unwrap().to_rgb8();
        assert_eq!(f.layout.len(), 2);
        for (panel, dir) in ["forward", "backward"].into_iter().enumerate() {
            let l = &f.layout[panel];
            let color = PALETTE[panel];
            for c in s.cases.iter().filter(|c| c.damper() == damper && c.direction() == dir) {
                let x1: Vec<f64> = c.poincare.as_ref().unwrap().points.iter().map(|p| p[0] * 1e6).collect();
                let (lo, hi) =
                    x1.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
                for y in [lo, hi] {
                    assert!(
                        near(&img, l.pixel(c.speed_rpm(), y), 2, &[color]) >= 4,
                        "bifurcation-{damper} {dir}: no point at ({} rpm, {y} µm)",
                        c.speed_rpm()
                    );
                }
                assert_eq!(
                    near(&img, l.pixel(c.speed_rpm() + 100.0, 0.5 * (lo + hi)), 3, &[color]),
                    0,
                    "bifurcation-{damper} {dir}: ink between the speeds"
                );
            }
        }
    }

    // transmitted support force: a point at every case's largest |F| at damper 1, in its damper's panel
    let f = fig("support-force");
    let img = image::open(&f.png).unwrap().to_rgb8();
    for (panel, damper) in ["sfd", "none"].into_iter().enumerate() {
        for c in s.cases.iter().filter(|c| c.damper() == damper && c.direction() == "forward") {
            let max = c.summary.as_ref().unwrap().support_force.as_ref().unwrap()[0].max_n;
            assert!(
                near(&img, f.layout[panel].pixel(c.speed_rpm(), max), 2, &[PALETTE[0]]) >= 4,
                "support-force {damper}: no point at ({} rpm, {max} N)",
                c.speed_rpm()
            );
        }
    }

    // stability: λmin drawn where all 16 exponents were recorded, and only there
    let f = fig("stability");
    let img = image::open(&f.png).unwrap().to_rgb8();
    let l = &f.layout[0];
    let full: Vec<_> =
        s.cases.iter().filter(|c| c.lyapunov.as_ref().unwrap().exponents_1_s.len() == 16).collect();
    assert_eq!(full.len(), 4, "16 exponents at {FULL_RPM} rpm in each of the 4 chains");
    for c in &full {
        assert!((c.speed_rpm() - FULL_RPM).abs() < 1e-9);
        let lmin = c.lambda_min_1_s().unwrap();
        let colors: Vec<_> = (4..8).map(|k| PALETTE[k % PALETTE.len()]).collect();
        assert!(near(&img, l.pixel(c.speed_rpm(), lmin), 3, &colors) >= 6, "no λmin at {lmin} 1/s");
    }

    // PPV: the stored bistable ranges are shaded
    let checks = sweep_checks(&s);
    for damper in ["sfd", "none"] {
        let Some(c) = checks.iter().find(|c| c.damper == damper) else { continue };
        let f = fig(&format!("ppv-{damper}"));
        let img = image::open(&f.png).unwrap().to_rgb8();
        let l = &f.layout[0];
        let y = l.y_range.0 + 0.9 * (l.y_range.1 - l.y_range.0);
        for b in &c.stored.as_ref().unwrap().bistable_ranges {
            let (px, py) = l.pixel(0.5 * (b.lo_rpm + b.hi_rpm), y);
            let p = img.get_pixel(px as u32, py as u32).0;
            assert!(p != [255, 255, 255] && p[0] > p[2], "ppv-{damper}: bistable {b:?} not shaded: {p:?}");
        }
    }
}
