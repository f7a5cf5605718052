//! The MCAP → item mapping, independent of any viewer: entity paths, timelines and values, on
//! the committed reference run (schema 2) and its schema-1 predecessor, a synthetic study whose
//! every number is predictable, and a real small study computed by the library.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod support;

use std::collections::BTreeMap;
use std::path::Path;

use gearsfd::record::{CaseSummary, FloquetResult, FloquetRole, LyapunovResult, Reader, SweepResult};
use gearsfd::vocab::{Direction, ExponentMethod};
use gearsfd_replay::items::{Data, Index, Item, SeriesKind, rows_per_path};
use gearsfd_replay::mapping::{
    CaseView, case_views, map_case, map_recording, unknown_topics, unknown_topics_notice,
};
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

fn style(items: &[Item], path: &str) -> (String, SeriesKind) {
    for i in find(items, path) {
        if let Data::SeriesStyle { name, kind, .. } = &i.data {
            return (name.clone(), *kind);
        }
    }
    panic!("no series style at {path}");
}

fn strips(items: &[Item], path: &str) -> (Vec<Vec<[f32; 2]>>, Vec<String>) {
    match find(items, path).as_slice() {
        [Item { data: Data::LineStrips2D { strips, labels, .. }, index: Index::Static, .. }] => {
            (strips.clone(), labels.clone())
        }
        other => panic!("no static strips at {path}: {other:?}"),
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
    // Case: 16 state series, 3 orbits, 3 Poincaré sections, the unit circle and 3 Floquet
    // results (attractor, family, steady state), 16 Lyapunov histories, 2 dampers × (pressure +
    // 4 film series), the summary = 53. Sweep level (one point, sfd/none): the bifurcation
    // diagram, λ1 and its ±2·spread, max|μ| of the attractor and the family, 6 + 6 PPV, 3 × 6
    // support forces, 2 × 3 film series = 42. The config document = 1.
    assert_eq!(rows.len(), 53 + 42 + 1);
    assert_eq!(rows.keys().filter(|p| p.starts_with("cases/0/")).count(), 53);
    assert_eq!(rows.keys().filter(|p| p.starts_with("sweep/sfd/none/")).count(), 42);
    // 8 recorded periods × 32 samples + the closing sample (2 blocks: 256 + 1 rows), plus the
    // static series style.
    assert_eq!(rows["cases/0/displacement_um/x1"], 258);
    // 100 history rows of the accumulation + the style.
    assert_eq!(rows["cases/0/lyapunov_1_s/lambda16"], 101);
    // 8 sampled instants per damper.
    assert_eq!(rows["cases/0/sfd/damper1/pressure_kpa"], 8);
    assert_eq!(rows["cases/0/sfd/damper2/pressure_kpa"], 8);
    for role in ["attractor", "family", "steady_state"] {
        assert_eq!(rows[&format!("cases/0/floquet/{role}")], 1, "{role}");
    }
    // One speed: one value + the style.
    assert_eq!(rows["sweep/sfd/none/lambda1_1_s/plus_two_spread"], 2);
    assert_eq!(rows["sweep/sfd/none/transmitted_force_n/gear4_bearing/max"], 2);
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
    // The recorded history: the last 8 periods (T = 0.6 ms) before t = 0.12 s, at T/32.
    let Index::SimTime(t) = index else { panic!("{index:?}") };
    assert_eq!(t[0], 0.11520000000000001);
    assert_eq!(t[256], 0.12000000000000001);
    assert!((t[1] - t[0] - 0.0006 / 32.0).abs() < 1e-15);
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
    // Poincaré: 200 stroboscopic points of a period-1 orbit, all at x1 ≈ −18.43 µm.
    let section = points(&items, "cases/0/poincare_um/gear1");
    assert_eq!(section.len(), 200);
    assert!(section.iter().all(|p| (p[0] + 18.429_37).abs() < 1e-4), "{:?}", section[0]);

    // Floquet: 16 multipliers per role, inside the unit circle (max |μ| 0.8071); the three roles
    // of a stable period-1 orbit hold the same multipliers.
    let floquet: Vec<FloquetResult> = reader.read_case(0).unwrap();
    assert_eq!(
        floquet.iter().map(|f| f.role).collect::<Vec<_>>(),
        [Some(FloquetRole::Attractor), Some(FloquetRole::Family), Some(FloquetRole::SteadyState)]
    );
    let mu = points(&items, "cases/0/floquet/attractor");
    assert_eq!(mu.len(), 16);
    assert_eq!(mu[0], [floquet[0].multipliers_re[0] as f32, floquet[0].multipliers_im[0] as f32]);
    let max = mu.iter().map(|p| p[0].hypot(p[1])).fold(0.0f32, f32::max);
    assert!((max - 0.807_118).abs() < 1e-5, "{max}");
    assert_eq!(points(&items, "cases/0/floquet/steady_state"), mu);

    // Pressure: 72 Θ columns × 13 z rows in kPa, peak 221.3 kPa at the first instant.
    let images: Vec<_> = find(&items, "cases/0/sfd/damper1/pressure_kpa");
    let Data::DepthImage { width, height, values, range } = &images[0].data else { panic!() };
    assert_eq!((*width, *height), (72, 13));
    let peak = values.iter().copied().fold(0.0f32, f32::max);
    assert!((peak - 221.335_38).abs() < 1e-3, "{peak}");
    let first = &reader.sfd_pressure(0).unwrap()[0];
    assert_eq!(*range, [0.0, first.peak_pa / 1e3], "each field on its own range");
    assert_eq!(images[0].index, Index::SimTime(vec![0.1194]));

    // The single run is one point on the sweep axis: 8000 rpm, λ1 from the spectrum with
    // ±2 × its spread (9.558 1/s).
    let (index, l1) = scalars(&items, "sweep/sfd/none/lambda1_1_s");
    assert_eq!(index, &Index::SpeedRpm(vec![8000]));
    assert_eq!(l1, &[-366.3280597847133]);
    let (_, band) = scalars(&items, "sweep/sfd/none/lambda1_1_s/plus_two_spread");
    assert_eq!(band, &[2.0 * 9.558358775863763]);
    let (_, mu) = scalars(&items, "sweep/sfd/none/max_modulus/attractor");
    assert_eq!(mu, &[0.8071180284082676]);
    let (_, ppv) = scalars(&items, "sweep/sfd/none/ppv_um/y4");
    assert_eq!(ppv, &[32.743516303440856]);
    let (_, ppv) = scalars(&items, "sweep/sfd/none/ppv_recorded_um/y4");
    assert_eq!(ppv, &[32.70847081183691]);
    // Transmitted force: the gear-4 bearing carries the largest load (15.45 kN peak).
    let (_, f) = scalars(&items, "sweep/sfd/none/transmitted_force_n/gear4_bearing/max");
    assert_eq!(f, &[15450.370332388253]);
    let (_, f) = scalars(&items, "sweep/sfd/none/transmitted_force_n/support_1/mean_y");
    assert_eq!(f, &[-2666.109818070938]);
    // Film: the summary's window maximum (881 N), above the largest of the 8 sampled fields
    // (721 N at t = 0.119775 s).
    let (_, f) = scalars(&items, "sweep/sfd/none/film_force_peak_n/damper1");
    assert_eq!(f, &[881.0766455057081]);
    let sampled = reader
        .sfd_pressure(0)
        .unwrap()
        .iter()
        .filter(|p| p.damper_id == gearsfd::record::DamperId::First)
        .map(|p| p.force_n[0].hypot(p.force_n[1]))
        .fold(0.0, f64::max);
    assert!((sampled - 721.309).abs() < 1e-3 && sampled < f[0], "{sampled}");
    let (_, e) = scalars(&items, "sweep/sfd/none/film_eccentricity_max/damper2");
    assert_eq!(e, &[0.40927016631508767]);
    assert_eq!(points(&items, "sweep/sfd/none/bifurcation_x1_um_vs_krpm").len(), 200);

    let Data::TextDocument(md) = &find(&items, "recording/config")[0].data else { panic!() };
    assert!(md.contains("* command line: `gearsfd run --rpm 8000 --periods 8 --stability --out recordings/reference/run-8000rpm.mcap`"), "{md}");
    assert!(md.contains("* end status: complete\n* software version: 0.1.0\n* schema version: 2\n* preset: default\n* plan: run\n"), "{md}");
    assert!(md.contains("```toml\n# gearsfd run configuration"), "{md}");
    let Data::TextDocument(md) = &find(&items, "cases/0/summary")[0].data else { panic!() };
    assert!(md.starts_with("# Case 0: 8000 rpm, damper sfd, direction none\n\nstart static · window 8 periods · 200 stroboscopic points\n\n## Motion\n\n* class: P1 (`stable_orbit`)\n* λ1: -366.33 1/s, spread 9.5584 1/s, pair spread 10.152 1/s\n* transient: 75 periods (0.045 s), ended by `poincare_settled`, settled\n"), "{md}");
    assert!(md.contains("| y4 | 32.744 | 32.708 |\n"), "{md}");
    assert!(md.contains("| gear-4 bearing | 1938.3, 5325.5 | 5961, 16378 | 6128.2 | 15450 |\n"), "{md}");
    assert!(md.contains("| damper 1 | 0.41115 | 881.08 | 20.841 |\n"), "{md}");
    assert!(md.contains("| attractor | shooting | true | 1 | 0.80712 | none | 1.5609e-14 |\n"), "{md}");
    assert!(md.contains("| 1 | -366.328060 | 9.5584 |\n"), "{md}");
    assert!(md.contains("## Floquet (family)\n\n"), "{md}");
    assert!(md.contains("* `motion_class`: periodic\n"), "{md}");
}

/// The schema-1 reference run (the same command as the current one, before schema 2): the damper
/// comes from the label, the Floquet results are named by their method, and the sweep level reads
/// what schema 1 has.
#[test]
fn schema_1_reference_run_still_maps() {
    let reader = Reader::open(support::reference_v1()).unwrap();
    assert_eq!(reader.metadata().unwrap().schema_version, "1");
    let views = case_views(&reader).unwrap();
    assert_eq!((views[0].damper.as_str(), views[0].direction.as_str()), ("sfd", "none"));
    assert_eq!(views[0].info.damper, None);
    let items = map_recording(&reader, &[0]).unwrap();
    let rows = rows_per_path(&items);
    // Case: 16 + 3 + 3 + unit circle + shooting + steady_state + 16 + 10 + summary = 52; sweep:
    // diagram, λ1, max|μ| (the shooting orbit as the attractor), 6 PPV, 2 sampled film forces = 11;
    // config = 1.
    assert_eq!(rows.len(), 52 + 11 + 1, "{:?}", rows.keys().collect::<Vec<_>>());
    assert_eq!(rows["cases/0/displacement_um/x1"], 258);
    assert_eq!(points(&items, "cases/0/floquet/shooting").len(), 16);
    assert_eq!(points(&items, "cases/0/floquet/steady_state").len(), 16);
    let (index, x1) = scalars(&items, "cases/0/displacement_um/x1");
    let Index::SimTime(t) = index else { panic!("{index:?}") };
    assert_eq!((t[0], x1.len()), (0.0456, 257));
    let (_, l1) = scalars(&items, "sweep/sfd/none/lambda1_1_s");
    assert_eq!(l1, &[-368.17902895144255]);
    assert!(!rows.contains_key("sweep/sfd/none/lambda1_1_s/plus_two_spread"), "no spread in schema 1");
    let (_, mu) = scalars(&items, "sweep/sfd/none/max_modulus/attractor");
    assert!((mu[0] - 0.807_118).abs() < 1e-5, "{mu:?}");
    let (_, ppv) = scalars(&items, "sweep/sfd/none/ppv_um/y4");
    assert_eq!(ppv, &[32.743516663187606]);
    // Film force from the 8 sampled fields (schema 1 has no `/summary.film`).
    let sampled = reader
        .sfd_pressure(0)
        .unwrap()
        .iter()
        .filter(|p| p.damper_id == gearsfd::record::DamperId::Second)
        .map(|p| p.force_n[0].hypot(p.force_n[1]))
        .fold(0.0, f64::max);
    let (_, f) = scalars(&items, "sweep/sfd/none/film_force_peak_n/damper2");
    assert_eq!(f, &[sampled]);
    assert_eq!(points(&items, "sweep/sfd/none/bifurcation_x1_um_vs_krpm").len(), 8);
    let Data::TextDocument(md) = &find(&items, "cases/0/summary")[0].data else { panic!() };
    assert!(
        md.starts_with(
            "# Case 0: 8000 rpm, damper sfd, direction none\n\n## Motion\n\n* class: P1\n* λ1: -368.18 1/s\n"
        ),
        "{md}"
    );
    assert!(md.contains("| attractor | shooting | – | 1 |"), "{md}");
}

/// Entities of a case of the synthetic study: 16 state series, 3 orbits, 3 sections, the unit
/// circle and its Floquet results (attractor where periodic, family, steady state, a family end
/// at 4000 rpm forward), 2 Lyapunov histories, the summary; with SFD 2 × (pressure + 4 film
/// series). A failed point has its summary only.
fn synthetic_case_entities(c: &support::Case) -> usize {
    if support::FAILED.contains(&c.id) {
        return 1;
    }
    let fwd = c.direction == Direction::Forward;
    let floquet = 1 + usize::from(support::has_attractor(c)) + 2 + usize::from(fwd && c.speed_rpm == 4000.0);
    let film = if c.label == "with_sfd" { 10 } else { 0 };
    16 + 6 + floquet + 2 + film + 1
}

#[test]
fn study_entities_per_case_and_group() {
    let (reader, cases) = study("mapping-entities.mcap");
    let items = map_recording(&reader, &all_ids(&reader)).unwrap();
    let rows = rows_per_path(&items);
    for c in &cases {
        let n = rows.keys().filter(|p| p.starts_with(&format!("cases/{}/", c.id))).count();
        assert_eq!(n, synthetic_case_entities(c), "case {}", c.id);
    }
    let group = |g: &str| rows.keys().filter(|p| p.starts_with(&format!("sweep/{g}/"))).count();
    // Series: λ1 and ±2·spread (3), max|μ| (attractor, family, events, and the family end forward
    // or the non-periodic steady state backward: 4), 2 + 2 PPV, 3 × 6 support forces; with SFD
    // 3 × 2 film series: 29 + 6. Diagram: the points and its marks — forward: class ranges,
    // bistable ranges, events (+ the failed point without SFD); backward: class ranges, bistable
    // ranges, jumps, events (+ the chaotic range without SFD).
    assert_eq!(group("sfd/forward"), 35 + 1 + 3);
    assert_eq!(group("sfd/backward"), 35 + 1 + 4);
    assert_eq!(group("none/forward"), 29 + 1 + 4);
    assert_eq!(group("none/backward"), 29 + 1 + 5);
    // config, failures, two sweep documents.
    let recording: Vec<&String> =
        rows.keys().filter(|p| p.starts_with("recording/") || p.starts_with("sweep_results/")).collect();
    assert_eq!(
        recording,
        ["recording/config", "recording/failures", "sweep_results/with_sfd", "sweep_results/without_sfd"]
    );
    assert_eq!(rows.len(), 380 + 148 + 4);
}

#[test]
fn study_sweep_level_groups_by_damper_and_direction() {
    let (reader, cases) = study("mapping-study.mcap");
    assert_eq!(cases.len(), 12);
    let items = map_recording(&reader, &[]).unwrap();
    let rows = rows_per_path(&items);
    assert!(rows.keys().all(|p| !p.starts_with("cases/")), "no case selected");

    // Bifurcation diagram: Poincaré x1 (±speed in krpm µm) against speed in krpm; the failed
    // point (6000 rpm, none, forward) has none.
    let b = points(&items, "sweep/sfd/backward/bifurcation_x1_um_vs_krpm");
    assert_eq!(b, &[[2.0, 2.0], [2.0, -2.0], [4.0, 4.0], [4.0, -4.0], [6.0, 6.0], [6.0, -6.0]]);
    assert_eq!(points(&items, "sweep/none/forward/bifurcation_x1_um_vs_krpm").len(), 4);

    // Series on speed_rpm, sorted by speed whatever the sweep direction.
    let (index, ppv) = scalars(&items, "sweep/sfd/backward/ppv_um/x1");
    assert_eq!(index, &Index::SpeedRpm(vec![2000, 4000, 6000]));
    assert_eq!(ppv, &[21.0, 41.0, 61.0]);
    let (_, ppv) = scalars(&items, "sweep/sfd/forward/ppv_um/x1");
    assert_eq!(ppv, &[20.0, 40.0, 60.0]);
    let (_, ppv) = scalars(&items, "sweep/sfd/forward/ppv_recorded_um/x1");
    assert_eq!(ppv, &[19.5, 39.5, 59.5]);
    let (index, l1) = scalars(&items, "sweep/none/forward/lambda1_1_s");
    assert_eq!(index, &Index::SpeedRpm(vec![2000, 4000]), "6000 rpm failed");
    assert_eq!(l1, &[-20.0, -40.0]);
    let (_, band) = scalars(&items, "sweep/none/forward/lambda1_1_s/minus_two_spread");
    assert_eq!(band, &[-2.0, -2.0]);

    // max|μ|: the attractor's where periodic; at 6000 rpm backward the steady state, marked
    // non-periodic (markers only); the family; a family end at its own speed; the events at
    // their (refined) speed with the critical multiplier's modulus.
    let mu = 0.5f64.hypot(0.1);
    let (index, m) = scalars(&items, "sweep/sfd/backward/max_modulus/attractor");
    assert_eq!((index, m), (&Index::SpeedRpm(vec![2000, 4000]), &[mu, mu][..]));
    let (index, m) = scalars(&items, "sweep/sfd/backward/max_modulus/non_periodic");
    assert_eq!((index, m), (&Index::SpeedRpm(vec![6000]), &[mu + 0.01][..]));
    assert_eq!(
        style(&items, "sweep/sfd/backward/max_modulus/non_periodic"),
        ("non_periodic".to_owned(), SeriesKind::Markers)
    );
    let (_, m) = scalars(&items, "sweep/sfd/backward/max_modulus/family");
    assert_eq!(m, &[0.4, 0.8, 1.2]);
    let (index, m) = scalars(&items, "sweep/sfd/forward/max_modulus/family_end");
    assert_eq!((index, m), (&Index::SpeedRpm(vec![3500]), &[1.0][..]));
    let (index, m) = scalars(&items, "sweep/sfd/forward/max_modulus/events");
    assert_eq!((index, m), (&Index::SpeedRpm(vec![5000]), &[1.05][..]));
    let (index, m) = scalars(&items, "sweep/sfd/backward/max_modulus/events");
    assert_eq!(index, &Index::SpeedRpm(vec![3210]), "refined 3210.4 rpm, rounded");
    assert!((m[0] - 1.0).abs() < 1e-12, "{m:?}");

    // Forces: the summary's film (not the sampled fields), the support forces per support.
    let (_, f) = scalars(&items, "sweep/sfd/forward/film_force_peak_n/damper2");
    assert_eq!(f, &[700.0; 3]);
    assert!(!rows.contains_key("sweep/none/forward/film_force_peak_n/damper1"));
    let (_, f) = scalars(&items, "sweep/sfd/forward/transmitted_force_n/support_2/max");
    assert_eq!(f, &[400.0, 800.0, 1200.0]);
    let (_, f) = scalars(&items, "sweep/none/backward/transmitted_force_n/gear4_bearing/rms_dynamic");
    assert_eq!(f, &[9.0; 3]);
    assert_eq!(style(&items, "sweep/sfd/forward/ppv_um/y1"), ("y1".to_owned(), SeriesKind::LinesAndMarkers));

    // The /sweep results on the diagram: bars under it (y below the points, Rerun's y pointing
    // down), events across it, failed points as markers.
    let (bars, labels) = strips(&items, "sweep/sfd/backward/bifurcation_x1_um_vs_krpm/class_ranges");
    assert_eq!(labels, ["P1 2000–4000 rpm", "QP 6000 rpm"]);
    // Points span ±6 µm: the class row sits 10 % of that below; ranges reach half a grid step
    // (1 krpm) beyond their speeds.
    let y = (6.0 + 12.0 * 0.10) as f32;
    assert_eq!(bars[0], vec![[1.0, y], [5.0, y]]);
    let (_, labels) = strips(&items, "sweep/sfd/backward/bifurcation_x1_um_vs_krpm/jumps");
    assert_eq!(labels, ["jump x1 6000→4000 rpm: 61→41 µm"]);
    let (lines, labels) = strips(&items, "sweep/sfd/backward/bifurcation_x1_um_vs_krpm/events");
    assert_eq!(labels, ["NS gain 3210.4 rpm (refined)"]);
    assert_eq!(lines[0][0][0], 3.2104f32);
    let (_, labels) = strips(&items, "sweep/sfd/forward/bifurcation_x1_um_vs_krpm/events");
    assert_eq!(labels, ["PD loss 4000–6000 rpm"]);
    for dir in ["forward", "backward"] {
        let (_, labels) =
            strips(&items, &format!("sweep/none/{dir}/bifurcation_x1_um_vs_krpm/bistable_ranges"));
        assert_eq!(labels, ["bistable (orbit) 3000–5000 rpm"], "{dir}");
    }
    let (_, labels) = strips(&items, "sweep/none/backward/bifurcation_x1_um_vs_krpm/chaotic_ranges");
    assert_eq!(labels, ["chaotic 6000 rpm"]);
    assert!(!rows.contains_key("sweep/sfd/backward/bifurcation_x1_um_vs_krpm/chaotic_ranges"));
    match &find(&items, "sweep/none/forward/bifurcation_x1_um_vs_krpm/failed")[0].data {
        Data::Points2D { positions, labels, .. } => {
            // Points span ±4 µm: the failed row is the fifth, 10 % + 4 × 7 % of 8 µm below.
            assert_eq!(positions, &[[6.0, (4.0 + 8.0 * (0.10 + 0.07 * 4.0)) as f32]]);
            assert_eq!(labels, &["failed: film_eccentricity_limit"]);
        }
        other => panic!("{other:?}"),
    }

    let Data::TextDocument(md) = &find(&items, "sweep_results/with_sfd")[0].data else { panic!() };
    assert!(md.starts_with("# Sweep with_sfd (damper sfd)\n\n* speeds: 3 from 2000 to 6000 rpm\n* failed cases: none\n* `forward_case_ids`: [0,1,2]\n* `backward_case_ids`: [5,4,3]\n\n"), "{md}");
    assert!(md.contains("## Motion classes (3)\n\n| direction | class | n | from (rpm) | to (rpm) |\n|---|---|---|---|---|\n| forward | periodic | 1 | 2000 | 6000 |\n| backward | periodic | 1 | 2000 | 4000 |\n| backward | quasi_periodic | – | 6000 | 6000 |\n"), "{md}");
    assert!(md.contains("## Chaotic ranges: none\n"), "{md}");
    assert!(md.contains("## Bistable ranges (1)\n\n| from (rpm) | to (rpm) | reason |\n|---|---|---|\n| 3000 | 5000 | orbit |\n"), "{md}");
    assert!(md.contains("## Jumps (1)\n\n| direction | from (rpm) | to (rpm) | coordinate | PPV before (µm) | PPV after (µm) |\n|---|---|---|---|---|---|\n| backward | 6000 | 4000 | x1_m | 61 | 41 |\n"), "{md}");
    assert!(md.contains("## Bifurcation events (2)\n\n| direction | from (rpm) | to (rpm) | bifurcation | change | source | critical μ | refined speed (rpm) | refined μ |\n"), "{md}");
    assert!(md.contains("| forward | 4000 | 6000 | period_doubling | loss | stability_change | -1.05 + 0i (\\|μ\\| 1.05) | – | – |\n"), "{md}");
    assert!(md.contains("| backward | 2000 | 4000 | neimark_sacker | gain | stability_change | 0.6 + 0.9i (\\|μ\\| 1.0817) | 3210.4 | 0.6 + 0.8i (\\|μ\\| 1) |\n"), "{md}");
    assert!(md.contains("## Maxima (1)\n\n| quantity | direction | speed (rpm) | value (µm or N) |\n|---|---|---|---|\n| x1_m | backward | 6000 | 61 |\n"), "{md}");
    let Data::TextDocument(md) = &find(&items, "sweep_results/without_sfd")[0].data else { panic!() };
    assert!(md.contains("* failed cases: 8 (6000 rpm)\n"), "{md}");
    let Data::TextDocument(md) = &find(&items, "recording/failures")[0].data else { panic!() };
    assert_eq!(
        md,
        "# Failed points (1)\n\n| case | speed (rpm) | damper | direction | kind | message |\n|---|---|---|---|---|---|\n| 8 | 6000 | none | forward | film_eccentricity_limit | damper 1: eps = 0.96 exceeds sfd.eps_max = 0.95 at 6000 rpm |\n\n"
    );
    let Data::TextDocument(md) = &find(&items, "recording/config")[0].data else { panic!() };
    assert!(md.contains("* cases: 12 (1 failed)\n"), "{md}");
}

#[test]
fn study_case_items_values() {
    let (reader, _) = study("mapping-case.mcap");
    let items = map_recording(&reader, &[0, 4, 7, 8]).unwrap();
    let rows = rows_per_path(&items);
    assert_eq!(rows.keys().filter(|p| p.starts_with("cases/1/")).count(), 0, "case 1 was not selected");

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

    // Floquet multipliers per role and the unit circle.
    assert_eq!(points(&items, "cases/0/floquet/attractor"), &[[0.5, 0.1], [0.5, -0.1], [-0.25, 0.0]]);
    assert_eq!(points(&items, "cases/7/floquet/family_end").len(), 3);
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
    assert!(md.starts_with("# Case 4: 4000 rpm, damper sfd, direction backward\n\nchain 1 · point 1 · start handover · window 100 periods · 2 stroboscopic points\n\n## Motion\n\n* class: P1 (`stable_orbit`)\n* λ1: -40 1/s, spread 1 1/s, pair spread 0.5 1/s\n* transient: 40 periods (0.04 s), ended by `poincare_settled`, settled\n"), "{md}");
    assert!(md.contains("## Transmitted force (N)\n\n| support | mean x, y | ppv x, y | rms dynamic | max \\|F\\| |\n|---|---|---|---|---|\n| damper 1 (gear 1) | 0, -20 | 5, 6 | 7 | 400 |\n| damper 2 (intermediate shaft) | 10, -20 | 5, 6 | 8 | 800 |\n| gear-4 bearing | 20, -20 | 5, 6 | 9 | 1200 |\n"), "{md}");
    assert!(md.contains("| damper 2 | 0.35 | 700 | 21 |\n"), "{md}");
    assert!(md.contains("| attractor | shooting | true | 1 | 0.5099 | none | 1.0000e-12 |\n| family | shooting | true | 1 | 0.8 | none | 1.0000e-12 |\n| steady_state | steady_state | true | 1 | 0.5199 | none | 1.0000e-12 |\n"), "{md}");
    assert!(md.contains("| 1 | -40.000000 | 1 |\n| 2 | -500.000000 | 2 |\n"), "{md}");
    assert!(md.contains("* `lambda_max_1_s`: -40.0\n"), "{md}");
    let Data::TextDocument(md) = &find(&items, "cases/7/summary")[0].data else { panic!() };
    assert!(md.contains("| family_end (at 3500 rpm) | shooting | true |"), "{md}");
    // The failed point: its case and the failure, nothing else.
    assert_eq!(rows.keys().filter(|p| p.starts_with("cases/8/")).collect::<Vec<_>>(), ["cases/8/summary"]);
    let Data::TextDocument(md) = &find(&items, "cases/8/summary")[0].data else { panic!() };
    assert!(md.starts_with("# Case 8: 6000 rpm, damper none, direction forward\n\nchain 2 · point 2 · start handover · window 100 periods · 2 stroboscopic points\n\n**Failed** (film_eccentricity_limit): damper 1: eps = 0.96 exceeds sfd.eps_max = 0.95 at 6000 rpm\n\n## Case\n\n"), "{md}");
    assert!(md.ends_with("## Failure\n\n* `kind`: film_eccentricity_limit\n* `message`: damper 1: eps = 0.96 exceeds sfd.eps_max = 0.95 at 6000 rpm\n\n"), "{md}");
}

/// The sweep level of a real small study (20 points computed by the library): every series value
/// against the file's own messages, the `/sweep` marks against its `/sweep` lists.
#[test]
fn real_study_sweep_level_matches_its_messages() {
    let path = support::real_study();
    let reader = Reader::open(&path).unwrap();
    let views = case_views(&reader).unwrap();
    assert_eq!(views.len(), 20);
    let items = map_recording(&reader, &[]).unwrap();
    let rows = rows_per_path(&items);
    let speeds: Vec<i64> = vec![6000, 6500, 7000, 7500, 8000];
    let mut floquet_cases = 0;
    // The cases are in completion order in the file; the series are sorted by speed.
    for (damper, label) in [("sfd", "with_sfd"), ("none", "without_sfd")] {
        for direction in ["forward", "backward"] {
            let base = format!("sweep/{damper}/{direction}");
            let mut group: Vec<&CaseView> =
                views.iter().filter(|v| v.damper == damper && v.direction == direction).collect();
            assert!(group.iter().all(|v| v.info.label == label));
            group.sort_by(|a, b| a.info.speed_rpm.total_cmp(&b.info.speed_rpm));
            assert_eq!(group.iter().map(|v| v.speed_index()).collect::<Vec<_>>(), speeds);
            let summaries: Vec<CaseSummary> =
                group.iter().map(|v| reader.summary(v.info.case_id).unwrap().unwrap()).collect();
            let (index, ppv) = scalars(&items, &format!("{base}/ppv_um/x2"));
            assert_eq!(index, &Index::SpeedRpm(speeds.clone()));
            assert_eq!(ppv, summaries.iter().map(|s| s.ppv_um["x2_m"]).collect::<Vec<_>>());
            let (_, f) = scalars(&items, &format!("{base}/transmitted_force_n/support_1/max"));
            assert_eq!(
                f,
                summaries.iter().map(|s| s.support_force.as_ref().unwrap()[0].max_n).collect::<Vec<_>>()
            );
            let lyapunov: Vec<LyapunovResult> =
                group.iter().map(|v| reader.lyapunov(v.info.case_id).unwrap().unwrap()).collect();
            let (_, l1) = scalars(&items, &format!("{base}/lambda1_1_s"));
            assert_eq!(l1, lyapunov.iter().map(|l| l.exponents_1_s[0]).collect::<Vec<_>>());
            let (_, band) = scalars(&items, &format!("{base}/lambda1_1_s/plus_two_spread"));
            // Floquet-derived exponents (schema 5) have no spread: the rule's band is 0 there
            assert_eq!(band, lyapunov.iter().map(|l| 2.0 * l.leading_spread_1_s()).collect::<Vec<_>>());
            for (v, l) in group.iter().zip(&lyapunov) {
                let case_items = map_case(&reader, v).unwrap();
                let has_history = case_items.iter().any(|i| i.path.contains("/lyapunov_1_s/"));
                let history = "the running-exponent history";
                assert_eq!(
                    has_history,
                    l.method() == ExponentMethod::Qr,
                    "case {}: {history}",
                    v.info.case_id
                );
                if l.method() == ExponentMethod::Floquet {
                    floquet_cases += 1;
                }
            }
            // max|μ|: the attractor where there is one, else the steady state (non-periodic).
            let mut attractor = Vec::new();
            let mut steady = Vec::new();
            for v in &group {
                let fl: Vec<FloquetResult> = reader.read_case(v.info.case_id).unwrap();
                match fl.iter().find(|f| f.role == Some(FloquetRole::Attractor)) {
                    Some(a) => attractor.push((v.speed_index(), a.max_modulus)),
                    None => {
                        let s = fl.iter().find(|f| f.role == Some(FloquetRole::SteadyState)).unwrap();
                        steady.push((v.speed_index(), s.max_modulus, s.periodic_orbit));
                    }
                }
            }
            if !attractor.is_empty() {
                let (index, m) = scalars(&items, &format!("{base}/max_modulus/attractor"));
                assert_eq!(index, &Index::SpeedRpm(attractor.iter().map(|a| a.0).collect()));
                assert_eq!(m, attractor.iter().map(|a| a.1).collect::<Vec<_>>());
            }
            let non_periodic: Vec<_> = steady.iter().filter(|s| s.2 == Some(false)).collect();
            assert_eq!(
                rows.contains_key(&format!("{base}/max_modulus/non_periodic")),
                !non_periodic.is_empty()
            );
            // The diagram: every stroboscopic point of the group at its speed in krpm.
            let diagram = points(&items, &format!("{base}/bifurcation_x1_um_vs_krpm"));
            let n: usize =
                group.iter().map(|v| reader.poincare(v.info.case_id).unwrap().unwrap().points.len()).sum();
            assert_eq!((diagram.len(), n), (500, 500));
            assert_eq!(diagram[0][0], 6.0);
            assert_eq!(diagram[499][0], 8.0);
            if damper == "sfd" {
                let (_, f) = scalars(&items, &format!("{base}/film_force_peak_n/damper2"));
                assert_eq!(
                    f,
                    summaries.iter().map(|s| s.film.as_ref().unwrap()[1].max_force_n).collect::<Vec<_>>()
                );
            } else {
                assert!(!rows.contains_key(&format!("{base}/film_force_peak_n/damper1")));
            }
            // Class ranges: one bar per range of this direction.
            let sweep: SweepResult = reader.sweeps().unwrap().into_iter().find(|s| s.label == label).unwrap();
            let dir = if direction == "forward" { Direction::Forward } else { Direction::Backward };
            let (_, labels) = strips(&items, &format!("{base}/bifurcation_x1_um_vs_krpm/class_ranges"));
            assert_eq!(labels.len(), sweep.class_ranges.iter().filter(|r| r.direction == dir).count());
            let bistable = rows.contains_key(&format!("{base}/bifurcation_x1_um_vs_krpm/bistable_ranges"));
            assert_eq!(bistable, !sweep.bistable_ranges.is_empty());
            let jumps = sweep.jumps.iter().filter(|j| j.direction == dir).count();
            assert_eq!(rows.contains_key(&format!("{base}/bifurcation_x1_um_vs_krpm/jumps")), jumps > 0);
        }
    }
    // Without the SFD this study's directions differ at 8000 rpm and its backward sweep jumps
    // (the printed study of the same grid shows both; the test settings keep them).
    let sweeps = reader.sweeps().unwrap();
    let none = sweeps.iter().find(|s| s.damper == gearsfd::vocab::DamperKind::None).unwrap();
    assert!(!none.bistable_ranges.is_empty() && !none.jumps.is_empty(), "{none:?}");
    let b = &none.bistable_ranges[0];
    let (_, labels) = strips(&items, "sweep/none/backward/bifurcation_x1_um_vs_krpm/bistable_ranges");
    let reason = serde_json::to_value(b.reason).unwrap();
    let range = if b.lo_rpm == b.hi_rpm {
        format!("{} rpm", b.lo_rpm)
    } else {
        format!("{}–{} rpm", b.lo_rpm, b.hi_rpm)
    };
    assert_eq!(labels[0], format!("bistable ({}) {range}", reason.as_str().unwrap()));
    let Data::TextDocument(md) = &find(&items, "sweep_results/without_sfd")[0].data else { panic!() };
    assert!(
        md.starts_with(
            "# Sweep without_sfd (damper none)\n\n* speeds: 5 from 6000 to 8000 rpm\n* failed cases: none\n"
        ),
        "{md}"
    );
    assert!(md.contains(&format!("## Bistable ranges ({})\n", none.bistable_ranges.len())), "{md}");
    assert!(md.contains(&format!("## Jumps ({})\n", none.jumps.len())), "{md}");
    let Data::TextDocument(md) = &find(&items, "recording/config")[0].data else { panic!() };
    assert!(md.contains("* cases: 20\n"), "{md}");
    assert!(md.contains("* preset: rich\n* plan: study\n"), "{md}");
    // lyapunov = "auto": most of these points are certified stable orbits with Floquet-derived exponents
    assert!(floquet_cases >= 10, "{floquet_cases} of 20 points with Floquet-derived exponents");
}

/// A file with a topic of a newer schema (version 3's `/map`) maps as the same file without it:
/// the unknown topic is named in the notice and in the config document; nothing else changes.
#[test]
fn unknown_topics_are_ignored() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let (path, _) = support::default_study(dir, "mapping-future-src.mcap");
    let future = dir.join("mapping-future.mcap");
    support::write_future(&path, &future);
    let (plain, newer) = (Reader::open(&path).unwrap(), Reader::open(&future).unwrap());
    assert_eq!(newer.warnings(), &[] as &[String]);
    assert_eq!(newer.message_count(), plain.message_count() + support::FUTURE_MAP_MESSAGES);
    assert_eq!(unknown_topics(&plain), vec![]);
    assert_eq!(unknown_topics_notice(&plain), None);
    assert_eq!(unknown_topics(&newer), vec![("/map".to_owned(), 2)]);
    assert_eq!(
        unknown_topics_notice(&newer).unwrap(),
        format!("{}: ignored 1 topic this replay does not know: /map (2 messages)", future.display())
    );

    let a = map_recording(&plain, &all_ids(&plain)).unwrap();
    let b = map_recording(&newer, &all_ids(&newer)).unwrap();
    assert_eq!(a.len(), b.len());
    let line = "* ignored topics (not known to this replay): /map (2 messages)\n";
    for (x, y) in a.iter().zip(&b) {
        match (&x.data, &y.data) {
            (Data::TextDocument(old), Data::TextDocument(new)) if x.path == "recording/config" => {
                assert_eq!(y.path, x.path);
                // Another file name, and the one added line after the end status.
                let old = old.replace(&path.display().to_string(), &future.display().to_string());
                assert!(new.contains(&format!("* end status: complete\n{line}")), "{new}");
                assert_eq!(new.replacen(line, "", 1), old);
            }
            _ => assert_eq!(x, y),
        }
    }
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

    // Schema 2: the damper is `/case.damper` (`linear`), not derived from the label
    // (`linear_damper`).
    let cases = support::plan(&["linear_damper"], &[Direction::Forward], &[3000.0]);
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mapping-linear.mcap");
    support::write_study(&path, &cases);
    let views = case_views(&Reader::open(&path).unwrap()).unwrap();
    assert_eq!(views[0].damper, "linear");
    assert_eq!(
        select(&views, &Selection { damper: Some("linear".into()), ..Default::default() }).unwrap(),
        vec![0]
    );
    assert!(
        select(&views, &Selection { damper: Some("linear_damper".into()), ..Default::default() }).is_err()
    );
    // Schema 1: from the label (`with_sfd` → `sfd`).
    let views = case_views(&Reader::open(support::reference_v1()).unwrap()).unwrap();
    assert_eq!(
        select(
            &views,
            &Selection { damper: Some("sfd".into()), direction: Some("none".into()), ..Default::default() }
        )
        .unwrap(),
        vec![0]
    );
    assert!(select(&views, &Selection { damper: Some("with_sfd".into()), ..Default::default() }).is_err());
    // A real study: by speed, damper and direction, whatever the file order.
    let views = case_views(&Reader::open(support::real_study()).unwrap()).unwrap();
    let chosen = select(
        &views,
        &Selection {
            rpm: Some(7000.0),
            damper: Some("none".into()),
            direction: Some("backward".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(chosen.len(), 1);
    let v = views.iter().find(|v| v.info.case_id == chosen[0]).unwrap();
    assert_eq!(
        (v.info.speed_rpm, v.info.label.as_str(), v.info.sweep_direction),
        (7000.0, "without_sfd", Some(Direction::Backward))
    );
    assert_eq!(
        select(&views, &Selection { damper: Some("sfd".into()), ..Default::default() }).unwrap().len(),
        10
    );
}

#[test]
fn more_than_fifty_cases_need_a_selector_or_all() {
    let speeds: Vec<f64> = (0..51).map(|i| 1000.0 + 100.0 * i as f64).collect();
    let cases = support::plan(&["without_sfd"], &[gearsfd::vocab::Direction::Forward], &speeds);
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
    assert_eq!(patterns.len(), 28, "{patterns:?}");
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

/// Copy `src` to `dst` as a map of `sfd.clearance_m` would write it (schema 3): every `/case`
/// gets `chain` = {key, value(chain_index)}, every `/sweep` the chain of its first forward case.
fn as_map(src: &Path, dst: &Path, value: impl Fn(u64) -> f64) {
    let mut chain_of_case: BTreeMap<u64, u64> = BTreeMap::new();
    support::rewrite(
        src,
        dst,
        |message| {
            let topic = message.channel.topic.clone();
            if topic != "/case" && topic != "/sweep" {
                return;
            }
            let mut doc: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
            let chain = if topic == "/case" {
                let c = doc["chain_index"].as_u64().unwrap();
                chain_of_case.insert(doc["case_id"].as_u64().unwrap(), c);
                c
            } else {
                chain_of_case[&doc["forward_case_ids"][0].as_u64().unwrap()]
            };
            doc["chain"] = serde_json::json!({"key": "sfd.clearance_m", "value": value(chain)});
            message.data = std::borrow::Cow::Owned(serde_json::to_vec(&doc).unwrap());
        },
        |_, _| 0,
    );
}

#[test]
fn map_chains_get_a_sweep_group_each() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    // two sfd chain pairs (ids 0–5 and 6–11), as two clearances of a map
    let cases = support::plan(
        &["with_sfd", "with_sfd_2"],
        &[Direction::Forward, Direction::Backward],
        &[2000.0, 4000.0, 6000.0],
    );
    let (plain, map) = (dir.join("mapping-map-src.mcap"), dir.join("mapping-map.mcap"));
    support::write_study_full(&plain, &cases, support::SMALL, &[]);
    as_map(&plain, &map, |chain| if chain < 2 { 1e-4 } else { 2e-4 });
    let reader = Reader::open(&map).unwrap();
    assert_eq!(reader.warnings(), &[] as &[String]);
    let items = map_recording(&reader, &[]).unwrap();
    let rows = rows_per_path(&items);
    for (tag, first) in [("sfd_clearance_m_1e-4", 0u32), ("sfd_clearance_m_2e-4", 6)] {
        let diagram = points(&items, &format!("sweep/sfd/{tag}/forward/bifurcation_x1_um_vs_krpm"));
        // the 3 speeds of this chain only (the 2-point orbits of the synthetic cases): ±krpm µm
        assert_eq!(
            diagram,
            &[[2.0, 2.0], [2.0, -2.0], [4.0, 4.0], [4.0, -4.0], [6.0, 6.0], [6.0, -6.0]],
            "{tag}"
        );
        let (index, ppv) = scalars(&items, &format!("sweep/sfd/{tag}/forward/ppv_um/x1"));
        assert_eq!(index, &Index::SpeedRpm(vec![2000, 4000, 6000]), "{tag}");
        let want: Vec<f64> = cases[first as usize..first as usize + 3].iter().map(support::ppv_x1).collect();
        assert_eq!(ppv, want.as_slice(), "{tag}");
        assert!(rows.contains_key(&format!("sweep/sfd/{tag}/backward/ppv_um/x1")), "{tag}");
    }
    assert!(rows.keys().all(|p| !p.starts_with("sweep/sfd/forward")), "a map chain drawn without its value");
}
