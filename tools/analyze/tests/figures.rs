//! Every plot command writes decodable PNGs and well-formed SVGs; the bifurcation diagram of a synthetic
//! study has points where its branches are and none where they are not; the report is one
//! self-contained HTML file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use gearsfd_analyze::figures::Written;
use gearsfd_analyze::figures::build::{PlotOptions, plot};
use support::{analyze, reference, stdout, study_cases, tmp, write_study};

fn check_files(figs: &[Written]) {
    for f in figs {
        let img = image::open(&f.png).unwrap_or_else(|e| panic!("{}: {e}", f.png.display())).to_rgb8();
        assert!(img.width() >= 480 && img.height() >= 400, "{}: {}×{}", f.name, img.width(), img.height());
        let inked = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(inked > 1000, "{}: only {inked} non-white pixels", f.name);
        let text = std::fs::read_to_string(&f.svg).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", f.svg.display()));
        assert_eq!(doc.root_element().tag_name().name(), "svg", "{}", f.name);
        assert!(
            doc.descendants().filter(|n| n.tag_name().name() == "text").count() >= 4,
            "{}: no axis text",
            f.name
        );
    }
}

/// Pixels within a box of half-width `r` around `(x, y)` whose colour is within 60 of `color`.
fn near(img: &image::RgbImage, (x, y): (i32, i32), r: i32, colors: &[(u8, u8, u8)]) -> usize {
    let mut n = 0;
    for dy in -r..=r {
        for dx in -r..=r {
            let (px, py) = (x + dx, y + dy);
            if px < 0 || py < 0 || px >= img.width() as i32 || py >= img.height() as i32 {
                continue;
            }
            let p = img.get_pixel(px as u32, py as u32).0;
            if colors.iter().any(|c| {
                (i32::from(p[0]) - i32::from(c.0)).abs()
                    + (i32::from(p[1]) - i32::from(c.1)).abs()
                    + (i32::from(p[2]) - i32::from(c.2)).abs()
                    < 60
            }) {
                n += 1;
            }
        }
    }
    n
}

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
    let img = image::open(&bif.png).unwrap().to_rgb8();
    let l = &bif.layout[0];
    let dots = [gearsfd_analyze::figures::PALETTE[0], gearsfd_analyze::figures::PALETTE[1]];
    // period 1 at 10 µm below 5000 rpm (both directions), period 2 at 4 and 16 µm from 6000 rpm on; at
    // 5000 rpm forward is period 2 and backward period 1 (bistable)
    for s in [2000.0, 3000.0, 4000.0] {
        assert!(near(&img, l.pixel(s, 10.0), 3, &dots) >= 9, "no point at ({s} rpm, 10 µm)");
        for empty in [4.0, 16.0] {
            assert_eq!(near(&img, l.pixel(s, empty), 3, &dots), 0, "a point at ({s} rpm, {empty} µm)");
        }
    }
    for s in [6000.0, 7000.0, 8000.0] {
        for y in [4.0, 16.0] {
            assert!(near(&img, l.pixel(s, y), 3, &dots) >= 9, "no point at ({s} rpm, {y} µm)");
        }
        assert_eq!(near(&img, l.pixel(s, 10.0), 3, &dots), 0, "a point at ({s} rpm, 10 µm)");
    }
    for y in [4.0, 10.0, 16.0] {
        assert!(near(&img, l.pixel(5000.0, y), 3, &dots) >= 9, "no point at (5000 rpm, {y} µm)");
    }
    // between the speeds nothing is drawn
    assert_eq!(near(&img, l.pixel(2500.0, 10.0), 3, &dots), 0);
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
