//! The MCAP → item mapping, independent of any viewer: entity paths, timelines and values, on
//! the committed reference run and on a synthetic multi-case study.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod support;

use std::collections::BTreeMap;
use std::path::Path;

use gearsfd::record::Reader;
use gearsfd_replay::items::{Data, Index, Item, rows_per_path};
use gearsfd_replay::mapping::{case_views, map_recording};
use gearsfd_replay::select::{Selection, select};

fn find<'a>(items: &'a [Item], path: &str) -> Vec<&'a Item> {
    items.iter().filter(|i| i.path == path).collect()
}

fn scalars<'a>(items: &'a [Item], path: &str) -> (&'a Index, &'a [f64]) {
    let found = find(items, path);
    for i in &found {
        if let Data::Scalars(v) = &i.data {
            return (&i.index, v);
        }
    }
    panic!("no scalars at {path}: {found:?}");
}

fn points<'a>(items: &'a [Item], path: &str) -> &'a [[f32; 2]] {
    match find(items, path).as_slice() {
        [Item { data: Data::Points2D { positions, .. }, index: Index::Static, .. }] => positions,
        other => panic!("no static points at {path}: {other:?}"),
    }
}

fn study(name: &str) -> (Reader, Vec<support::Case>) {
    let (path, cases) = support::default_study(Path::new(env!("CARGO_TARGET_TMPDIR")), name);
    (Reader::open(path).unwrap(), cases)
}

fn all_ids(reader: &Reader) -> Vec<u32> {
    case_views(reader).unwrap().iter().map(|v| v.info.case_id).collect()
}

/// The committed list of entity paths and row counts of the reference recording; the same file
/// drives the Python check of the .rrd (tests/rrd_python.rs, .ci/run).
fn expected_reference_rows() -> BTreeMap<String, usize> {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference-entities.tsv"))
            .unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| {
            let (p, n) = l.split_once('\t').unwrap();
            (p.to_owned(), n.parse().unwrap())
        })
        .collect()
}

#[test]
fn reference_run_maps_to_the_committed_entity_list() {
    let reader = Reader::open(support::reference()).unwrap();
    let items = map_recording(&reader, &all_ids(&reader)).unwrap();
    let rows = rows_per_path(&items);
    if std::env::var("GEARSFD_BLESS").as_deref() == Ok("1") {
        let mut tsv = String::from(
            "# entity path\trows of the reference recording replayed (tests/mapping.rs; GEARSFD_BLESS=1 rewrites)\n",
        );
        tsv.extend(rows.iter().map(|(p, n)| format!("{p}\t{n}\n")));
        std::fs::write(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference-entities.tsv"), tsv)
            .unwrap();
    }
    let expected = expected_reference_rows();
    assert_eq!(rows, expected);
    assert_eq!(rows.len(), 65);
    // 256 + 1 state samples (2 blocks) + the static series style.
    assert_eq!(rows["cases/0/displacement_um/x1"], 258);
    assert_eq!(rows["cases/0/lyapunov_1_s/lambda16"], 101);
    // 8 sampled instants per damper.
    assert_eq!(rows["cases/0/sfd/damper1/pressure_kpa"], 8);
    assert_eq!(rows["cases/0/sfd/damper2/pressure_kpa"], 8);
}

#[test]
fn reference_run_values_and_timelines() {
    let reader = Reader::open(support::reference()).unwrap();
    let items = map_recording(&reader, &[0]).unwrap();
    let history = reader.state_history(0).unwrap();

    let (index, x1) = scalars(&items, "cases/0/displacement_um/x1");
    assert_eq!(x1.len(), 257);
    assert_eq!(x1[0], history.rows[0][0] * 1e6);
    assert_eq!(x1[256], history.rows[256][0] * 1e6);
    let Index::SimTime(t) = index else { panic!("{index:?}") };
    assert_eq!(t[0], 0.0456);
    assert_eq!(t[256], 0.05040000000000001);
    let (_, vxr2) = scalars(&items, "cases/0/mesh_velocity_mm_s/vxr2");
    assert_eq!(vxr2[7], history.rows[7][15] * 1e3);

    // Orbits: one strip of all samples in µm.
    match &find(&items, "cases/0/orbit_um/gear2")[0].data {
        Data::LineStrips2D { strips, .. } => {
            assert_eq!(strips.len(), 1);
            assert_eq!(strips[0].len(), 257);
            assert_eq!(strips[0][3], [(history.rows[3][4] * 1e6) as f32, (history.rows[3][6] * 1e6) as f32]);
        }
        other => panic!("{other:?}"),
    }

    // Floquet: 16 multipliers of the shooting result, inside the unit circle (max |μ| 0.8071).
    let f = reader.floquet(0).unwrap().unwrap();
    let mu = points(&items, "cases/0/floquet/shooting");
    assert_eq!(mu.len(), 16);
    assert_eq!(mu[0], [f.multipliers_re[0] as f32, f.multipliers_im[0] as f32]);
    let max = mu.iter().map(|p| p[0].hypot(p[1])).fold(0.0f32, f32::max);
    assert!((max - 0.807_118).abs() < 1e-5, "{max}");
    assert_eq!(points(&items, "cases/0/floquet/steady_state").len(), 16);

    // Pressure: 72 Θ columns × 13 z rows in kPa, peak 221.3 kPa at the first instant.
    let images: Vec<_> = find(&items, "cases/0/sfd/damper1/pressure_kpa");
    let Data::DepthImage { width, height, values, range } = &images[0].data else { panic!() };
    assert_eq!((*width, *height), (72, 13));
    let peak = values.iter().copied().fold(0.0f32, f32::max);
    assert!((peak - 221.335_38).abs() < 1e-3, "{peak}");
    let first = &reader.sfd_pressure(0).unwrap()[0];
    assert_eq!(*range, [0.0, first.peak_pa / 1e3], "each field on its own range");
    assert_eq!(images[0].index, Index::SimTime(vec![0.049800000000000004]));

    // The single run is one point on the sweep axis: 8000 rpm, λ1 from the spectrum.
    let (index, l1) = scalars(&items, "sweep/sfd/none/lambda1_1_s");
    assert_eq!(index, &Index::SpeedRpm(vec![8000]));
    assert_eq!(l1, &[-368.17902895144255]);
    let (_, ppv) = scalars(&items, "sweep/sfd/none/ppv_um/y4");
    assert_eq!(ppv, &[32.743516663187606]);
    assert_eq!(points(&items, "sweep/sfd/none/bifurcation_x1_um_vs_krpm").len(), 8);

    let Data::TextDocument(md) = &find(&items, "recording/config")[0].data else { panic!() };
    assert!(md.contains("* command line: `gearsfd run --rpm 8000 --periods 8 --stability --out recordings/reference/run-8000rpm.mcap`"), "{md}");
    assert!(md.contains("* end status: complete\n"), "{md}");
    assert!(md.contains("```toml\n# gearsfd run configuration"), "{md}");
    let Data::TextDocument(md) = &find(&items, "cases/0/summary")[0].data else { panic!() };
    assert!(md.starts_with("# Case 0: 8000 rpm, damper sfd, direction none\n"), "{md}");
    assert!(md.contains("* `motion_class`: periodic\n"), "{md}");
}

#[test]
fn study_sweep_level_groups_by_damper_and_direction() {
    let (reader, cases) = study("mapping-study.mcap");
    assert_eq!(cases.len(), 12);
    let items = map_recording(&reader, &[]).unwrap();
    let rows = rows_per_path(&items);
    let sweep_paths: Vec<&str> =
        rows.keys().filter(|p| p.starts_with("sweep/")).map(String::as_str).collect();
    assert_eq!(sweep_paths.len(), 2 * 7 + 2 * 5, "{sweep_paths:?}");

    // Bifurcation diagram: Poincaré x1 (±speed in krpm µm) against speed in krpm.
    let b = points(&items, "sweep/sfd/backward/bifurcation_x1_um_vs_krpm");
    assert_eq!(b, &[[2.0, 2.0], [2.0, -2.0], [4.0, 4.0], [4.0, -4.0], [6.0, 6.0], [6.0, -6.0]]);

    // Series on speed_rpm, sorted by speed whatever the sweep direction.
    let (index, ppv) = scalars(&items, "sweep/sfd/backward/ppv_um/x1");
    assert_eq!(index, &Index::SpeedRpm(vec![2000, 4000, 6000]));
    assert_eq!(ppv, &[21.0, 41.0, 61.0]);
    let (_, ppv) = scalars(&items, "sweep/sfd/forward/ppv_um/x1");
    assert_eq!(ppv, &[20.0, 40.0, 60.0]);
    let (_, l1) = scalars(&items, "sweep/none/forward/lambda1_1_s");
    assert_eq!(l1, &[-20.0, -40.0, -60.0]);
    let (_, mu) = scalars(&items, "sweep/none/backward/max_modulus/shooting");
    assert_eq!(mu, &[0.5f64.hypot(0.1); 3]);
    let (_, f) = scalars(&items, "sweep/sfd/forward/film_force_peak_n/damper2");
    assert_eq!(f, &[10.0; 3]);
    assert!(!rows.contains_key("sweep/none/forward/film_force_peak_n/damper1"));
    // Each series carries its name.
    let style: Vec<_> = find(&items, "sweep/sfd/forward/ppv_um/y1")
        .into_iter()
        .filter(|i| i.index == Index::Static)
        .collect();
    assert!(
        matches!(&style[0].data, Data::SeriesStyle { name, markers: true, .. } if name == "y1"),
        "{style:?}"
    );

    let Data::TextDocument(md) = &find(&items, "sweep_results/with_sfd")[0].data else { panic!() };
    assert!(md.contains("## bifurcation_events (1)\n"), "{md}");
    assert!(md.contains("| period_doubling | forward | 6000.0 | 4000.0 |"), "{md}");
    assert!(md.contains("* `bistable_ranges_rpm`: [3000.0,5000.0]\n"), "{md}");
}

#[test]
fn study_case_items_values() {
    let (reader, _) = study("mapping-case.mcap");
    let items = map_recording(&reader, &[0, 4, 7]).unwrap();
    let rows = rows_per_path(&items);
    let per_case = |id: u32| rows.keys().filter(|p| p.starts_with(&format!("cases/{id}/"))).count();
    assert_eq!(per_case(0), 37);
    assert_eq!(per_case(4), 37);
    assert_eq!(per_case(7), 27);
    assert_eq!(per_case(1), 0, "case 1 was not selected");

    // Case 4: with_sfd, backward, 4000 rpm. y1 is state 2: 3 µm · sin(2π·100·t) · 4.
    let (index, y1) = scalars(&items, "cases/4/displacement_um/y1");
    let Index::SimTime(t) = index else { panic!() };
    assert_eq!(t.len(), support::ROWS);
    for i in [0, 5, 63] {
        let ti = support::T0_S + i as f64 * support::DT_S;
        assert_eq!(t[i], ti);
        assert!(
            (y1[i] - 3.0 * (2.0 * std::f64::consts::PI * 100.0 * ti).sin() * 4.0).abs() < 1e-9,
            "{i}: {}",
            y1[i]
        );
    }

    // Pressure image: row j = z node, column i = Θ node; (10 i + j + 1) kPa × damper id.
    let images = find(&items, "cases/0/sfd/damper2/pressure_kpa");
    assert_eq!(images.len(), 2);
    assert_eq!(images[1].index, Index::SimTime(vec![0.1062]));
    assert_eq!(
        images[0].data,
        Data::DepthImage {
            width: 3,
            height: 2,
            values: vec![2.0, 22.0, 42.0, 4.0, 24.0, 44.0],
            range: [2.0, 44.0]
        }
    );
    let (index, eps) = scalars(&items, "cases/0/sfd/damper2/eps");
    assert_eq!(index, &Index::SimTime(vec![0.1061, 0.1062]));
    assert_eq!(eps, &[0.5, 0.5]);
    let (_, f) = scalars(&items, "cases/0/sfd/damper1/film_force_n");
    assert_eq!(f, &[5.0, 5.0]);

    // Lyapunov convergence history on sim_time.
    let (index, l1) = scalars(&items, "cases/0/lyapunov_1_s/lambda1");
    assert_eq!(index, &Index::SimTime(vec![0.2, 0.3, 0.4]));
    assert_eq!(l1, &[1.0, 0.5, -20.0]);

    // Floquet multipliers and the unit circle.
    assert_eq!(points(&items, "cases/0/floquet/shooting"), &[[0.5, 0.1], [0.5, -0.1], [-0.25, 0.0]]);
    match &find(&items, "cases/0/floquet/unit_circle")[0].data {
        Data::LineStrips2D { strips, .. } => {
            assert_eq!(strips[0].len(), 129);
            assert_eq!(strips[0][0], [1.0, 0.0]);
            assert!(strips[0][32][0].abs() < 1e-7 && strips[0][32][1] == 1.0, "{:?}", strips[0][32]);
        }
        other => panic!("{other:?}"),
    }
    // Poincaré section of gear 1 in µm.
    assert_eq!(points(&items, "cases/4/poincare_um/gear1"), &[[4.0, 0.0], [-4.0, 0.0]]);

    let Data::TextDocument(md) = &find(&items, "cases/4/summary")[0].data else { panic!() };
    assert!(md.starts_with("# Case 4: 4000 rpm, damper sfd, direction backward\n"), "{md}");
    assert!(md.contains("* `lambda_max_1_s`: -40.0\n"), "{md}");
}

#[test]
fn selectors_choose_cases() {
    let (reader, _) = study("mapping-select.mcap");
    let views = case_views(&reader).unwrap();
    let sel = |s: Selection| select(&views, &s);
    assert_eq!(sel(Selection { case: Some(4), ..Default::default() }).unwrap(), vec![4]);
    assert_eq!(sel(Selection { rpm: Some(4000.0), ..Default::default() }).unwrap(), vec![1, 4, 7, 10]);
    assert_eq!(
        sel(Selection {
            rpm: Some(4000.4),
            damper: Some("sfd".into()),
            direction: Some("backward".into()),
            ..Default::default()
        })
        .unwrap(),
        vec![4]
    );
    assert_eq!(
        sel(Selection { damper: Some("none".into()), ..Default::default() }).unwrap(),
        vec![6, 7, 8, 9, 10, 11]
    );
    assert_eq!(sel(Selection::default()).unwrap().len(), 12);
    let err =
        sel(Selection { rpm: Some(5000.0), damper: Some("sfd".into()), ..Default::default() }).unwrap_err();
    assert_eq!(
        err.to_string(),
        "no case matches --rpm 5000 --damper sfd; the file has 12 cases (case 0: 2000 rpm, damper sfd, direction forward; \
         case 1: 4000 rpm, damper sfd, direction forward; case 2: 6000 rpm, damper sfd, direction forward; \
         case 3: 6000 rpm, damper sfd, direction backward; case 4: 4000 rpm, damper sfd, direction backward; \
         case 5: 2000 rpm, damper sfd, direction backward; case 6: 2000 rpm, damper none, direction forward; \
         case 7: 4000 rpm, damper none, direction forward; … 4 more)"
    );
}

#[test]
fn more_than_fifty_cases_need_a_selector_or_all() {
    let speeds: Vec<f64> = (0..51).map(|i| 1000.0 + 100.0 * i as f64).collect();
    let cases = support::plan(&["without_sfd"], &[gearsfd::record::SweepDirection::Forward], &speeds);
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mapping-51.mcap");
    support::write_study(&path, &cases);
    let reader = Reader::open(&path).unwrap();
    let views = case_views(&reader).unwrap();
    let err = select(&views, &Selection::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "the file has 51 cases and an estimated .rrd of 1 MB (limits without --all: 50 cases, 500 MB); \
         select with --case ID, or --rpm N --damper D --direction R, or pass --all to replay everything"
    );
    assert_eq!(select(&views, &Selection { all: true, ..Default::default() }).unwrap().len(), 51);
    // The size limit alone: one case of 600 MB of JSON.
    let mut big = views[0].clone();
    big.json_bytes = 600_000_000;
    assert_eq!(
        select(std::slice::from_ref(&big), &Selection::default()).unwrap_err().to_string(),
        "the file has 1 cases and an estimated .rrd of 600 MB (limits without --all: 50 cases, 500 MB); \
         select with --case ID, or --rpm N --damper D --direction R, or pass --all to replay everything"
    );
    assert_eq!(
        select(std::slice::from_ref(&big), &Selection { case: Some(0), ..Default::default() }).unwrap(),
        vec![0]
    );
    assert_eq!(select(&views, &Selection { rpm: Some(1500.0), ..Default::default() }).unwrap(), vec![5]);
}

/// Entity path patterns of the README's table (first column), with a flag for schema-2 rows.
fn documented_patterns() -> Vec<(String, bool)> {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    readme
        .lines()
        .filter(|l| {
            l.starts_with("| `")
                && (l.contains(" TextDocument")
                    || l.contains(" Scalars")
                    || l.contains("2D")
                    || l.contains("DepthImage"))
        })
        .map(|l| (l[3..].split('`').next().unwrap().to_owned(), l.contains("| schema 2:")))
        .collect()
}

/// A path segment against a pattern segment with at most one `{placeholder}`.
fn segment_matches(pattern: &str, segment: &str) -> bool {
    match (pattern.find('{'), pattern.find('}')) {
        (Some(a), Some(b)) => {
            let (prefix, suffix) = (&pattern[..a], &pattern[b + 1..]);
            segment.len() > prefix.len() + suffix.len()
                && segment.starts_with(prefix)
                && segment.ends_with(suffix)
        }
        _ => pattern == segment,
    }
}

fn path_matches(pattern: &str, path: &str) -> bool {
    let (p, s): (Vec<&str>, Vec<&str>) = (pattern.split('/').collect(), path.split('/').collect());
    p.len() == s.len() && p.iter().zip(&s).all(|(p, s)| segment_matches(p, s))
}

#[test]
fn every_entity_path_is_documented_in_the_readme() {
    let patterns = documented_patterns();
    assert_eq!(patterns.len(), 22, "{patterns:?}");
    let reference = Reader::open(support::reference()).unwrap();
    let (study, _) = study("mapping-readme.mcap");
    let mut paths: Vec<String> =
        rows_per_path(&map_recording(&reference, &[0]).unwrap()).into_keys().collect();
    paths.extend(rows_per_path(&map_recording(&study, &all_ids(&study)).unwrap()).into_keys());
    for path in &paths {
        assert!(patterns.iter().any(|(p, _)| path_matches(p, path)), "{path} is not documented in README.md");
    }
    for (pattern, schema2) in &patterns {
        if !schema2 {
            assert!(paths.iter().any(|p| path_matches(pattern, p)), "documented {pattern} is never produced");
        }
    }
}
