//! The recordings of the tests: a synthetic multi-case study (schema 2) written with
//! `gearsfd::record::Writer`, with values chosen so that the tests can predict every mapped
//! number (not physics: a sine history, two Poincaré points at ±(speed in krpm) µm, a 3 × 2
//! pressure grid, fixed stability results, one failed point); a real small study computed by the
//! library ([`real_study`]); the committed reference run (schema 2) and its schema-1 predecessor.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

#[cfg(test)]
pub mod tools;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use std::sync::OnceLock;

use gearsfd::record::{
    BifurcationEvent, BifurcationKind, BistableRange, BistableReason, CaseFailure, CaseInfo, CaseSummary,
    CavitationModel, ClassRange, DamperId, EventSource, FailureKind, FloquetResult, Jump, LyapunovResult,
    PoincareSet, RunInfo, STATE_DIM, SfdPressure, SpeedRange, StabilityChange, StateBlock, StateNames,
    StateRow, SweepMax, SweepResult, Writer, WriterOptions,
};
use gearsfd::vocab::{DamperKind, Direction, MotionClass};
use serde_json::json;

/// One case of the synthetic study.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub id: u32,
    pub label: &'static str,
    pub direction: Direction,
    pub speed_rpm: f64,
}

/// Cases: labels × directions × speeds, ids in that order.
pub fn plan(labels: &[&'static str], directions: &[Direction], speeds: &[f64]) -> Vec<Case> {
    let mut cases = Vec::new();
    for label in labels {
        for direction in directions {
            let ordered: Vec<f64> = match direction {
                Direction::Backward => speeds.iter().rev().copied().collect(),
                _ => speeds.to_vec(),
            };
            for speed_rpm in ordered {
                cases.push(Case { id: cases.len() as u32, label, direction: *direction, speed_rpm });
            }
        }
    }
    cases
}

pub const T0_S: f64 = 0.1;
pub const DT_S: f64 = 1e-4;
pub const ROWS: usize = 64;

/// How much each case records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// State samples.
    pub rows: usize,
    /// Pressure grid: Θ nodes.
    pub n_theta: usize,
    /// Pressure grid: z nodes.
    pub n_z: usize,
    /// Pressure fields per damper.
    pub instants: usize,
}

/// The tests' size: 64 samples, 3 × 2 grid at 2 instants.
pub const SMALL: Size = Size { rows: ROWS, n_theta: 3, n_z: 2, instants: 2 };

/// The producer's defaults (64 periods × 32 samples, 72 × 13 grid at 8 instants).
pub const DEFAULT_RUN: Size = Size { rows: 2048, n_theta: 72, n_z: 13, instants: 8 };

/// State row at time t: state k = (k + 1) µm · sin(2π·100 Hz·t) (velocities likewise, in m/s).
pub fn state_row(t_s: f64, speed_rpm: f64) -> StateRow {
    let mut row = [0.0; STATE_DIM];
    for (k, v) in row.iter_mut().enumerate() {
        *v = (k as f64 + 1.0) * 1e-6 * (2.0 * std::f64::consts::PI * 100.0 * t_s).sin() * speed_rpm / 1000.0;
    }
    row
}

/// Messages are built from their JSON, so that they also parse where a newer schema adds
/// optional fields; `RunInfo` and `SweepResult` below are the two literals a schema change can
/// break.
fn from_json<T: serde::de::DeserializeOwned>(v: serde_json::Value) -> T {
    serde_json::from_value(v).unwrap()
}

/// The damper of a label, as the producer names it (`with_sfd_2`: a second SFD chain pair, as
/// a map's second value has).
pub fn damper_of(label: &str) -> &'static str {
    match label {
        l if l.starts_with("with_sfd") => "sfd",
        "linear_damper" => "linear",
        _ => "none",
    }
}

/// Chain of a case: one per label and direction, in plan order; its point index is its place in
/// the chain.
fn chain_and_point(c: &Case) -> (u32, u32) {
    let chain = c.id / 3;
    (chain, c.id % 3)
}

pub fn case_info(c: &Case) -> CaseInfo {
    let f1 = c.speed_rpm / 60.0 * 25.0;
    let (chain, point) = chain_and_point(c);
    from_json(json!({
        "damper": damper_of(c.label),
        "chain_index": chain,
        "point_index": point,
        "start": if point == 0 { "static" } else { "handover" },
        "window_periods": 100,
        "poincare_points": 2,
        "case_id": c.id,
        "label": c.label,
        "sweep_direction": c.direction,
        "speed_rpm": c.speed_rpm,
        "mesh_frequency_stage1_hz": f1,
        "mesh_frequency_stage2_hz": f1 / 2.0,
        "system_period_s": 2.0 / f1,
        "length_scale_b1_m": 5e-5,
        "time_scale_s": 4.4e-5,
        "integrator": "rk4",
        "steps_per_period": 80,
        "state_samples_per_period": 32,
        "state_recorded_periods": 2
    }))
}

/// Pressure grid: n_theta Θ nodes × n_z z nodes, p[i·n_z + j] = (10·i + j + 1) kPa · (damper id).
pub fn pressure(c: &Case, damper: u8, t_s: f64, size: Size) -> SfdPressure {
    let n_z = size.n_z;
    let pressure_pa: Vec<f64> = (0..size.n_theta)
        .flat_map(|i| (0..n_z).map(move |j| (10.0 * i as f64 + j as f64 + 1.0) * 1e3 * damper as f64))
        .collect();
    SfdPressure {
        case_id: c.id,
        damper_id: if damper == 1 { DamperId::First } else { DamperId::Second },
        t_s,
        cavitation_model: CavitationModel::Gumbel,
        theta_rad: (0..size.n_theta).map(|i| 2.0 * i as f64).collect(),
        z_m: (0..n_z).map(|j| -0.01 + 0.02 * j as f64 / (n_z.max(2) - 1) as f64).collect(),
        peak_pa: pressure_pa.iter().copied().fold(0.0, f64::max),
        pressure_pa,
        eps: 0.25 * damper as f64,
        attitude_rad: 0.0,
        force_n: [3.0 * damper as f64, 4.0 * damper as f64],
        cavitated_fraction: 0.5,
    }
}

/// λ1 of a case: −speed/100 1/s.
pub fn lambda1(c: &Case) -> f64 {
    -c.speed_rpm / 100.0
}

/// PPV of x1: speed/100 µm (+1 for the backward direction, so the directions differ).
pub fn ppv_x1(c: &Case) -> f64 {
    c.speed_rpm / 100.0 + if c.direction == Direction::Backward { 1.0 } else { 0.0 }
}

/// Largest transmitted force at support k (0, 1, 2): (k + 1) · speed/10 N.
pub fn support_max_n(c: &Case, k: usize) -> f64 {
    (k as f64 + 1.0) * c.speed_rpm / 10.0
}

/// Cases with an attractor orbit (the others have a non-periodic steady state only): all but
/// 6000 rpm backward.
pub fn has_attractor(c: &Case) -> bool {
    !(c.speed_rpm == 6000.0 && c.direction == Direction::Backward)
}

fn summary(c: &Case) -> CaseSummary {
    let stats = json!({
        "mean_n": 1000.0, "max_n": 2000.0, "dynamic_factor": 2.0, "separated_fraction": 0.0,
        "back_contact_fraction": 0.0, "dte_ppv_um": 3.0, "impact_regime": "none"
    });
    let support = |k: usize| {
        json!({"mean_n": [10.0 * k as f64, -20.0], "ppv_n": [5.0, 6.0], "rms_dynamic_n": 7.0 + k as f64,
               "max_n": support_max_n(c, k)})
    };
    let mut v = json!({
        "case_id": c.id,
        "ppv_um": BTreeMap::from([("x1_m", ppv_x1(c)), ("y1_m", 2.0)]),
        "ppv_recorded_um": BTreeMap::from([("x1_m", ppv_x1(c) - 0.5), ("y1_m", 1.5)]),
        "motion_class": if has_attractor(c) { "periodic" } else { "quasi_periodic" },
        "lambda_max_1_s": lambda1(c),
        "mesh_force_stage1": stats,
        "mesh_force_stage2": stats,
        "steps": 1000,
        "window_periods": 100,
        "transient": {"periods": 40, "duration_s": 0.04, "ended_by": "poincare_settled", "settled": true,
                      "settle_period_n": 1, "extended_periods": 0},
        "motion_reason": if has_attractor(c) { "stable_orbit" } else { "closed_curve" },
        "clusters": if has_attractor(c) { 1 } else { 2 },
        "support_force": [support(0), support(1), support(2)],
        "end_state": vec![0.1; STATE_DIM]
    });
    if has_attractor(c) {
        v["period_n"] = json!(1);
    }
    if c.label == "with_sfd" {
        v["squeeze_reynolds_number"] = json!(10.0);
        v["film"] = json!([
            {"max_eccentricity_ratio": 0.3, "max_force_n": 800.0, "dissipated_power_w": 20.0},
            {"max_eccentricity_ratio": 0.35, "max_force_n": 700.0, "dissipated_power_w": 21.0}
        ]);
    }
    from_json(v)
}

fn floquet(c: &Case, role: &str, max_modulus: f64, periodic_orbit: bool) -> FloquetResult {
    let mut v = json!({
        "case_id": c.id,
        "method": if role == "steady_state" { "steady_state" } else { "shooting" },
        "period_n": 1,
        "multipliers_re": [0.5, 0.5, -0.25],
        "multipliers_im": [0.1, -0.1, 0.0],
        "max_modulus": max_modulus,
        "bifurcation": "none",
        "seed_wording": "stable",
        "orbit_residual": 1e-12,
        "newton_iterations": 3,
        "precision": 1e-9,
        "role": role,
        "periodic_orbit": periodic_orbit
    });
    if role == "family_end" {
        v["at_speed_rpm"] = json!(c.speed_rpm - 500.0);
    }
    from_json(v)
}

/// The failed points of [`default_study`]: case 8 (without SFD, forward, 6000 rpm).
pub const FAILED: [u32; 1] = [8];

/// Write the study at the tests' size, no failed points; cases labelled `with_sfd` get
/// pressure fields.
pub fn write_study(path: &Path, cases: &[Case]) {
    write_study_full(path, cases, SMALL, &[]);
}

/// Write the study with `size` samples and fields per case, no failed points.
pub fn write_study_sized(path: &Path, cases: &[Case], size: Size) {
    write_study_full(path, cases, size, &[]);
}

/// Write the study; the cases in `failed` have their `/case` and a `/failure` only.
pub fn write_study_full(path: &Path, cases: &[Case], size: Size, failed: &[u32]) {
    let run = RunInfo {
        command_line: "gearsfd study --synthetic".to_owned(),
        config_toml: "[study]\nspeeds = \"synthetic\"\n".to_owned(),
        case_slots: 10_000,
        ..RunInfo::default()
    };
    // Small chunks (16 KiB), so a cut file loses only its last cases.
    let options = WriterOptions { chunk_size_bytes: 16 * 1024, replace: true, ..WriterOptions::default() };
    let mut w = Writer::create(path, &run, options).unwrap();
    for c in cases {
        w.write(&case_info(c)).unwrap();
        if failed.contains(&c.id) {
            w.write(&CaseFailure {
                case_id: c.id,
                kind: FailureKind::FilmEccentricityLimit,
                message: format!("damper 1: eps = 0.96 exceeds sfd.eps_max = 0.95 at {} rpm", c.speed_rpm),
            })
            .unwrap();
            continue;
        }
        w.write(&StateBlock {
            case_id: c.id,
            t0_s: T0_S,
            dt_s: DT_S,
            state_names: StateNames,
            rows: (0..size.rows).map(|i| state_row(T0_S + i as f64 * DT_S, c.speed_rpm)).collect(),
        })
        .unwrap();
        let krpm_m = c.speed_rpm / 1000.0 * 1e-6;
        let mut p1 = [0.0; STATE_DIM];
        p1[0] = krpm_m;
        let mut p2 = [0.0; STATE_DIM];
        p2[0] = -krpm_m;
        w.write(&PoincareSet {
            case_id: c.id,
            strobe_period_s: 0.001,
            state_names: StateNames,
            t_s: vec![0.105, 0.106],
            points: vec![p1, p2],
        })
        .unwrap();
        if c.label == "with_sfd" {
            for k in 0..size.instants {
                let t = (1061 + k) as f64 / 1e4;
                for d in [1, 2] {
                    w.write(&pressure(c, d, t, size)).unwrap();
                }
            }
        }
        // Attractor (where periodic), family, steady state; a family that ended before 4000 rpm
        // forward.
        let mu = 0.5f64.hypot(0.1);
        if has_attractor(c) {
            w.write(&floquet(c, "attractor", mu, true)).unwrap();
        }
        w.write(&floquet(c, "family", c.speed_rpm / 5000.0, true)).unwrap();
        if c.speed_rpm == 4000.0 && c.direction == Direction::Forward {
            w.write(&floquet(c, "family_end", 1.0, true)).unwrap();
        }
        w.write(&floquet(c, "steady_state", mu + 0.01, has_attractor(c))).unwrap();
        let lyapunov: LyapunovResult = from_json(json!({
            "case_id": c.id,
            "method": "qr",
            "exponents_1_s": [lambda1(c), -500.0],
            "exponents_per_period": [lambda1(c) * 0.001, -0.5],
            "sum_1_s": lambda1(c) - 500.0,
            "mean_trace_1_s": lambda1(c) - 500.0,
            "settle_periods": 10,
            "accumulated_periods": 10,
            "convergence_1_s": 1.0,
            "spread_1_s": [1.0, 2.0],
            "pair_spread_1_s": 0.5,
            "extensions": 0,
            "from_orbit": true,
            "history": {
                "time_s": [0.2, 0.3, 0.4],
                "exponents_1_s": [[1.0, -400.0], [0.5, -450.0], [lambda1(c), -500.0]]
            }
        }));
        w.write(&lyapunov).unwrap();
        w.write(&summary(c)).unwrap();
    }
    let labels: Vec<&str> = {
        let mut l: Vec<&str> = cases.iter().map(|c| c.label).collect();
        l.dedup();
        l
    };
    for label in labels {
        let of: Vec<&Case> = cases.iter().filter(|c| c.label == label).collect();
        let damper = match damper_of(label) {
            "sfd" => DamperKind::Sfd,
            "linear" => DamperKind::Linear,
            _ => DamperKind::None,
        };
        // case ids per speed of the grid, increasing
        let ids = |d: Direction| {
            let mut v: Vec<&&Case> = of.iter().filter(|c| c.direction == d).collect();
            v.sort_by(|a, b| a.speed_rpm.total_cmp(&b.speed_rpm));
            v.iter().map(|c| c.id).collect::<Vec<_>>()
        };
        let speeds: Vec<f64> = {
            let mut v: Vec<f64> = of.iter().map(|c| c.speed_rpm).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        };
        let fwd = Direction::Forward;
        let bwd = Direction::Backward;
        w.write(&SweepResult {
            damper,
            label: label.to_owned(),
            speeds_rpm: speeds,
            forward_case_ids: ids(Direction::Forward),
            backward_case_ids: ids(Direction::Backward),
            failed_case_ids: of.iter().map(|c| c.id).filter(|id| failed.contains(id)).collect(),
            class_ranges: vec![
                ClassRange {
                    direction: fwd,
                    class: MotionClass::Periodic,
                    period_n: Some(1),
                    lo_rpm: 2000.0,
                    hi_rpm: 6000.0,
                },
                ClassRange {
                    direction: bwd,
                    class: MotionClass::Periodic,
                    period_n: Some(1),
                    lo_rpm: 2000.0,
                    hi_rpm: 4000.0,
                },
                ClassRange {
                    direction: bwd,
                    class: MotionClass::QuasiPeriodic,
                    period_n: None,
                    lo_rpm: 6000.0,
                    hi_rpm: 6000.0,
                },
            ],
            chaotic_ranges: if label == "with_sfd" {
                vec![]
            } else {
                vec![SpeedRange { direction: bwd, lo_rpm: 6000.0, hi_rpm: 6000.0 }]
            },
            bistable_ranges: vec![BistableRange {
                lo_rpm: 3000.0,
                hi_rpm: 5000.0,
                reason: BistableReason::Orbit,
            }],
            jumps: vec![Jump {
                direction: bwd,
                from_rpm: 6000.0,
                to_rpm: 4000.0,
                coordinate: "x1_m".to_owned(),
                from_ppv_um: 61.0,
                to_ppv_um: 41.0,
            }],
            bifurcation_events: vec![
                BifurcationEvent {
                    direction: fwd,
                    speed_lo_rpm: 4000.0,
                    speed_hi_rpm: 6000.0,
                    bifurcation: BifurcationKind::PeriodDoubling,
                    change: StabilityChange::Loss,
                    source: EventSource::StabilityChange,
                    critical_multiplier: [-1.05, 0.0],
                    refined_speed_rpm: None,
                    refined_multiplier: None,
                },
                BifurcationEvent {
                    direction: bwd,
                    speed_lo_rpm: 2000.0,
                    speed_hi_rpm: 4000.0,
                    bifurcation: BifurcationKind::NeimarkSacker,
                    change: StabilityChange::Gain,
                    source: EventSource::StabilityChange,
                    critical_multiplier: [0.6, 0.9],
                    refined_speed_rpm: Some(3210.4),
                    refined_multiplier: Some([0.6, 0.8]),
                },
            ],
            maxima: vec![SweepMax {
                quantity: "x1_m".to_owned(),
                direction: bwd,
                speed_rpm: 6000.0,
                value: 61.0,
            }],
            chain: None,
        })
        .unwrap();
    }
    w.finish().unwrap();
}

/// The default synthetic study: `with_sfd` and `without_sfd`, forward and backward, 3 speeds;
/// the cases in [`FAILED`] failed.
pub fn default_study(dir: &Path, name: &str) -> (PathBuf, Vec<Case>) {
    let cases = plan(
        &["with_sfd", "without_sfd"],
        &[Direction::Forward, Direction::Backward],
        &[2000.0, 4000.0, 6000.0],
    );
    let path = dir.join(name);
    write_study_full(&path, &cases, SMALL, &FAILED);
    (path, cases)
}

/// The committed reference recording (schema 2): `gearsfd run --rpm 8000 --periods 8
/// --stability`.
pub fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../recordings/reference/run-8000rpm.mcap")
}

/// The reference recording as the schema-1 producer wrote it: the repository's version-1 fixture,
/// shared with gearsfd-analyze (`tools/analyze/tests/data/README.md`; old runs stay readable).
pub fn reference_v1() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../analyze/tests/data/run-8000rpm-schema1.mcap")
}

/// Speeds of [`real_study`]: 6000 … 8000 rpm in steps of 500.
pub const REAL_STUDY_RPM: (f64, f64, f64) = (6000.0, 8000.0, 500.0);

/// A real small study computed by the library, once per test process: preset `rich` (the
/// study's default), 6000 … 8000 rpm step 500, SFD and no damper, forward and backward (20
/// points), with the short test settings of the core's study tests (100 window periods and
/// stroboscopic points, 32 recorded periods, Lyapunov 50 + 50 periods, extended to at most 200).
/// Without the SFD its backward sweep jumps at 7500 rpm and the two directions differ at
/// 8000 rpm.
pub fn real_study() -> PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        use gearsfd::config::{RunConfig, presets};
        use gearsfd::results::plan::{Plan, PlanKind, PointOptions};
        use gearsfd::sweep::study::{StudyRequest, run_study};
        let mut t = presets::toml("rich").unwrap();
        (t.sweep.speed_min_rpm, t.sweep.speed_max_rpm, t.sweep.speed_step_rpm) = REAL_STUDY_RPM;
        let dampers = [DamperKind::Sfd, DamperKind::None];
        let directions = [Direction::Forward, Direction::Backward];
        t.study.dampers = dampers.to_vec();
        t.study.directions = directions.to_vec();
        t.study.window_periods = 100;
        t.study.poincare_points = 100;
        t.study.recorded_periods = 32;
        t.study.lyapunov_settle_periods = 50;
        t.study.lyapunov_periods = 50;
        t.study.lyapunov_max_periods = 200;
        let cfg = RunConfig::from_toml(t).unwrap();
        let points = PointOptions { history_periods: 2000, ..PointOptions::default() };
        let plan = Plan::new(PlanKind::Study, &cfg, &dampers, &directions, points).unwrap();
        // The tests' scratch folder of the target dir (the examples and benches that share this
        // module have none: the system's temporary folder).
        let dir = option_env!("CARGO_TARGET_TMPDIR").map_or_else(std::env::temp_dir, PathBuf::from);
        // one name for every run: the next run replaces it instead of leaving another file behind
        let out = dir.join("real-study.mcap");
        let started = std::time::Instant::now();
        let interrupt = gearsfd::case::Interrupt::never();
        let result = run_study(StudyRequest {
            cfg: &cfg,
            preset: Some("rich".to_owned()),
            command_line: "gearsfd study --rpm 6000:8000:500 (tools/replay tests, short settings)".to_owned(),
            plan,
            out: out.clone(),
            force: true,
            resume: None,
            threads: 2,
            on_point: &|| {},
            interrupt: &interrupt,
            shard: None,
            shard_args: vec![],
        })
        .unwrap();
        assert_eq!((result.computed, result.failed), (20, 0));
        eprintln!("real study: 20 points in {:.1} s", started.elapsed().as_secs_f64());
        out
    })
    .clone()
}

/// Messages on the topic that schema version 3 adds, `/map`, in [`write_future`].
pub const FUTURE_MAP_MESSAGES: usize = 2;

/// Copy the recording `src` to `dst` record by record: metadata, then every message after `edit`
/// has seen it, then what `append` writes (given the largest sequence and log time so far; it returns how
/// many messages it wrote), then the end record, whose `message_count` counts them. Nothing else changes.
pub fn rewrite(
    src: &Path,
    dst: &Path,
    mut edit: impl FnMut(&mut mcap::Message<'_>),
    append: impl FnOnce(&mut mcap::Writer<std::io::BufWriter<std::fs::File>>, (u32, u64)) -> u64,
) {
    let bytes = std::fs::read(src).unwrap();
    let mut library = String::new();
    let mut metadata = Vec::new();
    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        match record.unwrap() {
            mcap::records::Record::Header(h) => library = h.library,
            mcap::records::Record::Metadata(m) => metadata.push(m),
            _ => {}
        }
    }
    let (start, end): (Vec<_>, Vec<_>) = metadata.into_iter().partition(|m| m.name != "gearsfd.end");
    let file = std::io::BufWriter::new(std::fs::File::create(dst).unwrap());
    let mut w = mcap::WriteOptions::new().library(library).create(file).unwrap();
    for m in &start {
        w.write_metadata(m).unwrap();
    }
    let mut last = (0u32, 0u64);
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let mut message = message.unwrap();
        last = (last.0.max(message.sequence), last.1.max(message.log_time));
        edit(&mut message);
        w.write(&message).unwrap();
    }
    let added = append(&mut w, last);
    for m in &end {
        let mut m = m.clone();
        if let Some(c) = m.metadata.get_mut("message_count") {
            *c = (c.parse::<u64>().unwrap() + added).to_string();
        }
        w.write_metadata(&m).unwrap();
    }
    w.finish().unwrap();
}

/// Copy the recording `src` to `dst` with a topic this replay does not know: after the last
/// message, [`FUTURE_MAP_MESSAGES`] messages of schema version 3's `/map` (a sweep-level message,
/// no `case_id`) on a channel of their own. Everything else (metadata, end record, messages,
/// log_time) is copied unchanged.
pub fn write_future(src: &Path, dst: &Path) {
    use std::borrow::Cow;
    use std::sync::Arc;
    rewrite(
        src,
        dst,
        |_| {},
        |w, last| {
            let schema = Arc::new(mcap::Schema {
                id: 100,
                name: "gearsfd.MapResult".to_owned(),
                encoding: "jsonschema".to_owned(),
                data: Cow::Borrowed(br#"{"type": "object"}"#),
            });
            let channel = Arc::new(mcap::Channel {
                id: 100,
                topic: "/map".to_owned(),
                schema: Some(schema),
                message_encoding: "json".to_owned(),
                metadata: BTreeMap::new(),
            });
            for k in 0..FUTURE_MAP_MESSAGES {
                let map = json!({
                    "damper": if k == 0 { "sfd" } else { "none" }, "label": if k == 0 { "with_sfd" } else { "without_sfd" },
                    "key": "supports.cage_stiffness_n_m[*]", "scale": "log", "values": [1.0e7, 2.0e7],
                    "depends_on_key": true, "speeds_rpm": [2000.0, 4000.0, 6000.0], "directions": [], "bistable": []
                });
                let n = k as u32 + 1;
                w.write(&mcap::Message {
                    channel: Arc::clone(&channel),
                    sequence: last.0 + n,
                    log_time: last.1 + u64::from(n),
                    publish_time: last.1 + u64::from(n),
                    data: Cow::Owned(serde_json::to_vec(&map).unwrap()),
                })
                .unwrap();
            }
            FUTURE_MAP_MESSAGES as u64
        },
    );
}
