//! Every plot command writes decodable PNGs and well-formed SVGs; the bifurcation diagram of a synthetic
//! study has points where its branches are and none where they are not; the report is one
//! self-contained HTML file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use gearsfd::vocab::{DamperKind, Direction, MotionClass};
use gearsfd_analyze::figures::Written;
use gearsfd_analyze::figures::build::{PlotOptions, plot};
use support::{analyze, check_files, near, reference, stdout, study_cases, tmp, write_study};

#[test]
fn bifurcation_diagram_has_points_on_the_branches_only() {
    let dir = tmp("figures-study");
    let file = dir.join("study.mcap");
    write_study(&file, &study_cases());
    let out = dir.join("fig");
    let r =
        plot(&file, &out, &PlotOptions { coord: 0, speeds: Vec::new(), quiet: true, keep_sections: false })
            .unwrap();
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
    let r = plot(
        &file,
        &dir.join("fig"),
        &PlotOptions { coord: 0, speeds: vec![6000.0], quiet: true, keep_sections: false },
    )
    .unwrap();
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

/// A hand-made `/map` of one damper: 3 clearances × 4 speeds, λ1 = −20 + 10·s + 5·r (1/s) in the forward
/// layer (s = speed column, r = value row), max|μ| = 0.5 + 0.1·s, chaotic where λ1 > 5; one bistable cell.
fn synthetic_map() -> gearsfd::record::MapResult {
    use gearsfd::record::{MapCell, MapLayer, MapResult, MapScale};
    let (values, speeds) = (vec![80e-6, 120e-6, 160e-6], vec![2000.0, 3000.0, 4000.0, 5000.0]);
    let layer = |direction: Direction, shift: f64| MapLayer {
        direction,
        case_ids: (0..3).map(|r| (0..4).map(|s| (r * 4 + s) as u32).collect()).collect(),
        cells: (0..3)
            .map(|r| {
                (0..4)
                    .map(|s| {
                        let l = -20.0 + 10.0 * s as f64 + 5.0 * r as f64 + shift;
                        MapCell {
                            failed: false,
                            motion_class: if l > 5.0 { MotionClass::Chaotic } else { MotionClass::Periodic },
                            period_n: if l > 5.0 { None } else { Some(1) },
                            lambda_1_s: Some(l),
                            max_multiplier: Some(0.5 + 0.1 * s as f64),
                            multiplier_role: None,
                            ppv_x1_um: Some(1.0),
                            ppv_y1_um: Some(1.0),
                            support_force_max_n: None,
                        }
                    })
                    .collect()
            })
            .collect(),
    };
    let mut bistable = vec![vec![false; 4]; 3];
    bistable[1][2] = true;
    MapResult {
        damper: DamperKind::Sfd,
        label: "with_sfd".into(),
        key: "sfd.clearance_m".into(),
        scale: MapScale::Linear,
        values,
        depends_on_key: true,
        speeds_rpm: speeds,
        directions: vec![layer(Direction::Forward, 0.0), layer(Direction::Backward, -3.0)],
        bistable,
    }
}

#[test]
fn map_heat_maps_colour_every_cell_and_hatch_the_bistable_ones() {
    use gearsfd::record::{Writer, WriterOptions};
    use gearsfd_analyze::figures::maps::CLASSES;
    use gearsfd_analyze::figures::{HATCH, diverging, viridis};
    let dir = tmp("figures-map");
    let file = dir.join("map.mcap");
    let map = synthetic_map();
    let mut w =
        Writer::create(&file, &support::run_info(), WriterOptions { replace: true, ..Default::default() })
            .unwrap();
    w.write(&map).unwrap();
    w.finish().unwrap();
    let r = plot(
        &file,
        &dir.join("fig"),
        &PlotOptions { coord: 0, speeds: Vec::new(), quiet: true, keep_sections: false },
    )
    .unwrap();
    check_files(&r.figures);
    let names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "map-lambda1-forward",
            "map-multiplier-forward",
            "map-class-forward",
            "map-lambda1-backward",
            "map-multiplier-backward",
            "map-class-backward"
        ]
    );
    let fig = |name: &str| {
        let f = r.figures.iter().find(|f| f.name == name).unwrap();
        (image::open(&f.png).unwrap().to_rgb8(), f.layout[0].clone())
    };
    // cell centres: speeds on x, clearance in µm on y
    let centre = |s: usize, v: usize| (2000.0 + 1000.0 * s as f64, 80.0 + 40.0 * v as f64);
    let (img, l) = fig("map-lambda1-forward");
    // the scale is ±max|λ1| = ±20 (forward: −20 … 20)
    for (s, v) in [(0, 0), (2, 0), (3, 2), (1, 1)] {
        let lambda = -20.0 + 10.0 * s as f64 + 5.0 * v as f64;
        let (x, y) = centre(s, v);
        let want = diverging(lambda, 20.0);
        assert!(near(&img, l.pixel(x, y), 3, &[want]) >= 40, "λ1 = {lambda} at ({x}, {y}) is not {want:?}");
    }
    assert_eq!(diverging(0.0, 20.0), (255, 255, 255), "λ1 = 0 is white");
    // hatching on the bistable cell (row 1, column 2) only
    let box_hatch = |s: usize, v: usize| {
        let (x, y) = centre(s, v);
        near(&img, l.pixel(x, y), 14, &[HATCH])
    };
    assert!(box_hatch(2, 1) >= 20, "the bistable cell is not hatched: {}", box_hatch(2, 1));
    for (s, v) in [(1, 1), (3, 1), (2, 0), (2, 2)] {
        assert_eq!(box_hatch(s, v), 0, "cell ({s}, {v}) is hatched");
    }
    let (img, l) = fig("map-multiplier-forward");
    for s in 0..4 {
        let (x, y) = centre(s, 0);
        let want = viridis(s as f64 / 3.0);
        assert!(near(&img, l.pixel(x, y), 3, &[want]) >= 40, "max|μ| at column {s} is not {want:?}");
    }
    let (img, l) = fig("map-class-forward");
    let (chaotic, period1) = (CLASSES[4].1, CLASSES[0].1);
    // forward λ1 > 5 at (3, *) and (2, 2): chaotic; (0, *) period 1
    for (s, v, want) in [(3, 0, chaotic), (2, 2, chaotic), (0, 0, period1), (1, 2, period1), (2, 0, period1)]
    {
        let (x, y) = centre(s, v);
        assert!(near(&img, l.pixel(x, y), 3, &[want]) >= 40, "class at ({s}, {v}) is not {want:?}");
    }
    // the backward layer is 3 1/s lower: its scale is ±max(23, 17) = ±23
    let (img, l) = fig("map-lambda1-backward");
    let (x, y) = centre(0, 0);
    assert!(near(&img, l.pixel(x, y), 3, &[diverging(-23.0, 23.0)]) >= 40);
}
