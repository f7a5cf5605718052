//! Every plot command writes decodable PNGs and well-formed SVGs; the bifurcation diagram of a synthetic
//! study has points where its branches are and none where they are not; the report is one
//! self-contained HTML file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use gearsfd_analyze::figures::Written;
use gearsfd_analyze::figures::build::{PlotOptions, plot};
use support::{analyze, check_files, near, reference, stdout, study_cases, tmp, write_study};

#[test]
fn bifurcation_diagram_has_points_on_the_branches_only() {
    let dir = tmp("figures-study");
    let file = dir.join("study.mcap");
    write_study(&file, &study_cases());
    let out = dir.join("fig");
    let r = plot(&file, &out, &PlotOptions { coord: 0, speeds: Vec::new(), quiet: true }).unwrap();
    check_files(&r.figures);
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    for want in [
        "bifurcation-sfd",
        "ppv-sfd",
        "stability",
        "dynamic-factor-dte",
        "campbell",
        "floquet",
        "waterfall",
        "dampers-side-by-side",
    ] {
        assert!(names.contains(&want), "missing {want}: {names:?}");
    }
    assert!(names.iter().filter(|n| n.starts_with("history-case")).count() == 3, "{names:?}");
    let bif = r.figures.iter().find(|f| f.name == "bifurcation-sfd").unwrap();
    assert_eq!(bif.layout.len(), 2, "one panel per direction");
    let img = image::open(&bif.png).unwrap().to_rgb8();
    let [fwd, bwd] = [&bif.layout[0], &bif.layout[1]];
    let (blue, red) = (gearsfd_analyze::figures::PALETTE[0], gearsfd_analyze::figures::PALETTE[1]);
    // forward: period 1 at 10 µm up to 4000 rpm, period 2 at 4 and 16 µm from 5000 rpm on; backward:
    // period 1 up to 5000 rpm, period 2 from 6000 rpm on (so 5000 rpm is bistable)
    for (l, color, last_period1) in [(fwd, blue, 4000.0), (bwd, red, 5000.0)] {
        for k in 2..=8 {
            let s = f64::from(k) * 1000.0;
            let (on, off): (&[f64], &[f64]) =
                if s <= last_period1 { (&[10.0], &[4.0, 16.0]) } else { (&[4.0, 16.0], &[10.0]) };
            for &y in on {
                assert!(near(&img, l.pixel(s, y), 3, &[color]) >= 9, "no point at ({s} rpm, {y} µm)");
            }
            for &y in off {
                assert_eq!(near(&img, l.pixel(s, y), 3, &[color]), 0, "a point at ({s} rpm, {y} µm)");
            }
        }
        // between the speeds nothing is drawn
        assert_eq!(near(&img, l.pixel(2500.0, 10.0), 3, &[color]), 0);
        // the bistable range (5000 rpm, ± half a step) is shaded, outside it is not
        let band = |x: f64| {
            let p = img.get_pixel(l.pixel(x, 13.0).0 as u32, l.pixel(x, 13.0).1 as u32).0;
            p != [255, 255, 255] && p[0] > p[2]
        };
        assert!(band(4800.0) && band(5200.0), "bistable range not shaded");
        assert!(!band(3500.0) && !band(6500.0), "shading outside the bistable range");
    }
}

#[test]
fn failed_points_are_marked() {
    let dir = tmp("figures-failed");
    let mut cases = study_cases();
    cases[2].failed = true; // forward, 4000 rpm
    let file = dir.join("study.mcap");
    write_study(&file, &cases);
    let r =
        plot(&file, &dir.join("fig"), &PlotOptions { coord: 0, speeds: vec![6000.0], quiet: true }).unwrap();
    check_files(&r.figures);
    let failed = gearsfd_analyze::figures::build::FAILED;
    for name in ["bifurcation-sfd", "ppv-sfd", "stability", "support-force"] {
        let f = r.figures.iter().find(|f| f.name == name).unwrap_or_else(|| panic!("no {name}"));
        let img = image::open(&f.png).unwrap().to_rgb8();
        let l = &f.layout[0];
        let bottom = l.y_range.0 + 0.02 * (l.y_range.1 - l.y_range.0);
        assert!(near(&img, l.pixel(4000.0, bottom), 5, &[failed]) >= 6, "{name}: no × at the failed point");
        assert_eq!(near(&img, l.pixel(3000.0, bottom), 4, &[failed]), 0, "{name}: a × where no point failed");
    }
    // no Poincaré points at the failed speed in the forward diagram
    let bif = r.figures.iter().find(|f| f.name == "bifurcation-sfd").unwrap();
    let img = image::open(&bif.png).unwrap().to_rgb8();
    assert_eq!(near(&img, bif.layout[0].pixel(4000.0, 10.0), 3, &[gearsfd_analyze::figures::PALETTE[0]]), 0);
}

#[test]
fn plot_and_report_on_the_reference_recording() {
    let dir = tmp("figures-reference");
    let o = analyze(&["plot", reference().to_str().unwrap(), "--out", dir.join("fig").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", support::stderr(&o));
    let listed = stdout(&o);
    let mut figs = Vec::new();
    for line in listed.lines() {
        let parts: Vec<&str> = line.split('\t').collect();
        assert_eq!(parts.len(), 3, "{line}");
        figs.push(Written {
            name: parts[0].into(),
            caption: String::new(),
            png: parts[1].into(),
            svg: parts[2].into(),
            layout: Vec::new(),
        });
    }
    assert!(figs.len() >= 10, "{listed}");
    assert!(figs.iter().any(|f| f.name == "pressure-case0-damper1"), "{listed}");
    check_files(&figs);

    let o =
        analyze(&["report", reference().to_str().unwrap(), "--out", dir.join("report").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", support::stderr(&o));
    let html = std::fs::read_to_string(dir.join("report/index.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.matches("<svg").count() >= 10, "figures inlined");
    for external in ["src=\"http", "href=\"http", "<script", "<link", "url(http", "<img"] {
        assert!(!html.contains(external), "the report refers outside itself: {external}");
    }
    assert!(html.contains("gearsfd 0.1.0") && html.contains("[gears]") && html.contains("periodic"));
}
