//! Shared by the gearsfd-analyze tests: synthetic recordings (schema version 2, every message valid against
//! `schemas/`) written with `gearsfd::record::Writer`, a real small study through the library, the Python
//! interpreter (skip policy), and running the binary.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use gearsfd::config::{RunConfig, presets};
use gearsfd::record::{
    AnyMessage, Bifurcation, CaseFailure, CaseInfo, CaseStart, CaseSummary, FailureKind, FilmStats,
    FloquetMethod, FloquetResult, FloquetRole, ImpactRegime, LyapunovHistory, LyapunovResult, MeshForceStats,
    PoincareSet, RunInfo, STATE_DIM, StateBlock, StateNames, StateRow, SupportForceStats, SweepResult,
    TransientEndedBy, TransientInfo, Writer, WriterOptions,
};
use gearsfd::results::plan::{Plan, PlanKind, PointOptions};
use gearsfd::vocab::{DamperKind, Direction, MotionClass};

/// Samples per period and recorded periods of the synthetic cases (the producer's defaults).
pub const SPP: usize = 32;
pub const PERIODS: usize = 64;
/// Length and time scale of the synthetic cases.
pub const B1_M: f64 = 5e-5;
pub const TIME_SCALE_S: f64 = 1.5e-4;

/// A message of a synthetic case: the library's own message enum.
pub type Msg = AnyMessage;

/// Writing a [`Msg`] (the library's writer thread does this for the producer).
pub trait WriteMsg {
    fn write(&self, w: &mut Writer);
}

impl WriteMsg for AnyMessage {
    fn write(&self, w: &mut Writer) {
        match self {
            Msg::Case(m) => w.write(m).map(drop),
            Msg::State(m) => w.write(m).map(drop),
            Msg::Poincare(m) => w.write(m).map(drop),
            Msg::Pressure(m) => w.write(m).map(drop),
            Msg::Floquet(m) => w.write(m).map(drop),
            Msg::Lyapunov(m) => w.write(m).map(drop),
            Msg::Summary(m) => w.write(m).map(drop),
            Msg::Failure(m) => w.write(m).map(drop),
            Msg::Sweep(m) => w.write(m).map(drop),
            Msg::Map(m) => w.write(m).map(drop),
            Msg::Modes(m) => w.write(m).map(drop),
            Msg::Raw { topic, log_time_ns, case_id, data } => {
                w.write_raw(topic, *log_time_ns, *case_id, data)
            }
        }
        .unwrap();
    }
}

/// The configuration of the synthetic recordings: the default preset on the synthetic study's grid
/// (2000…8000 rpm in steps of 1000).
pub fn config() -> RunConfig {
    let mut t = presets::toml("default").unwrap();
    t.sweep.speed_min_rpm = 2000.0;
    t.sweep.speed_max_rpm = 8000.0;
    t.sweep.speed_step_rpm = 1000.0;
    RunConfig::from_toml(t).unwrap()
}

/// The plan of the synthetic study: one damper (sfd), forward then backward (case ids 0–6 forward at
/// increasing speed, 7–13 backward at decreasing speed).
pub fn plan() -> Plan {
    Plan::new(
        PlanKind::Study,
        &config(),
        &[DamperKind::Sfd],
        &[Direction::Forward, Direction::Backward],
        PointOptions::default(),
    )
    .unwrap()
}

/// Metadata of synthetic recordings without a plan (cases of any speed and id): preset `default`.
pub fn run_info() -> RunInfo {
    RunInfo {
        command_line: "gearsfd run --synthetic".into(),
        config_toml: config().to_toml(),
        preset: Some("default".into()),
        plan_json: None,
        case_slots: 100_000,
        plan_digest: None,
        shard_json: None,
    }
}

/// Metadata of the synthetic study: preset `default`, the plan of [`plan`].
pub fn study_run_info() -> RunInfo {
    let plan = plan();
    RunInfo {
        command_line: "gearsfd study --synthetic".into(),
        config_toml: config().to_toml(),
        preset: Some("default".into()),
        plan_json: Some(plan.to_json()),
        case_slots: plan.cases.len() as u64,
        plan_digest: None,
        shard_json: None,
    }
}

/// One synthetic case: a forced response at the mesh frequency whose Poincaré x1 values are `branch_um`
/// (one value per point of a period-n orbit, cycled).
#[derive(Debug, Clone)]
pub struct Synthetic {
    pub id: u32,
    pub speed_rpm: f64,
    pub direction: Direction,
    pub label: &'static str,
    /// x1 at the strobe times in µm, cycled (length = period n).
    pub branch_um: Vec<f64>,
    pub lambda_1_s: f64,
    /// Chain and index along it (a study point), if any.
    pub chain: Option<(u32, u32)>,
    /// The point failed: `/case` and `/failure` only.
    pub failed: bool,
}

impl Default for Synthetic {
    fn default() -> Self {
        Self {
            id: 0,
            speed_rpm: 4000.0,
            direction: Direction::Forward,
            label: "with_sfd",
            branch_um: vec![10.0],
            lambda_1_s: -20.0,
            chain: None,
            failed: false,
        }
    }
}

fn dimensionless(x: &StateRow) -> [f64; STATE_DIM] {
    let mut y = [0.0; STATE_DIM];
    for i in 0..STATE_DIM {
        y[i] = x[i] / if i % 2 == 0 { B1_M } else { B1_M / TIME_SCALE_S };
    }
    y
}

impl Synthetic {
    pub fn damper(&self) -> DamperKind {
        match self.label {
            "without_sfd" => DamperKind::None,
            "linear_damper" => DamperKind::Linear,
            _ => DamperKind::Sfd,
        }
    }

    pub fn info(&self) -> CaseInfo {
        let fm1 = self.speed_rpm / 60.0 * 25.0;
        CaseInfo {
            case_id: self.id,
            label: self.label.into(),
            sweep_direction: Some(self.direction),
            speed_rpm: self.speed_rpm,
            mesh_frequency_stage1_hz: fm1,
            mesh_frequency_stage2_hz: fm1 / 2.0,
            system_period_s: 2.0 / fm1,
            length_scale_b1_m: B1_M,
            time_scale_s: TIME_SCALE_S,
            integrator: "rk4".into(),
            steps_per_period: 640,
            state_samples_per_period: SPP as u32,
            state_recorded_periods: PERIODS as u32,
            damper: Some(self.damper()),
            chain_index: self.chain.map(|c| c.0),
            chain: None,
            point_index: self.chain.map(|c| c.1),
            start: Some(match self.chain {
                Some((_, i)) if i > 0 => CaseStart::Handover,
                _ => CaseStart::Static,
            }),
            window_periods: Some(PERIODS as u32),
            poincare_points: Some(PERIODS as u32),
        }
    }

    pub fn period_s(&self) -> f64 {
        self.info().system_period_s
    }

    /// State at sample i (dt = T/SPP): x1 follows the branch at strobe times plus a harmonic between.
    pub fn row(&self, i: usize) -> StateRow {
        let n = self.branch_um.len().max(1);
        let period = i / SPP;
        let phase = (i % SPP) as f64 / SPP as f64;
        let base = self.branch_um[period % n] * 1e-6;
        let next = self.branch_um[(period + 1) % n] * 1e-6;
        let mut row = [0.0; STATE_DIM];
        // x1: linear between strobe values plus a mesh-frequency ripple that vanishes at the strobes
        row[0] = base + (next - base) * phase + 2e-7 * (TAU * 2.0 * phase).sin();
        row[1] = 1e-3 * (TAU * phase).cos();
        for k in 2..STATE_DIM {
            row[k] = 1e-6 * (k as f64) * (TAU * phase * (1 + k % 3) as f64).sin();
        }
        row
    }

    pub fn write(&self, w: &mut Writer) {
        for m in self.messages() {
            m.write(w);
        }
        // each finished point closes its chunk (as the producer's study writer does)
        w.flush().unwrap();
    }

    fn recorded_ppv_um(&self, k: usize) -> f64 {
        let (lo, hi) = (0..PERIODS * SPP + 1)
            .map(|i| self.row(i)[k])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        (hi - lo) * 1e6
    }

    /// The case's messages in the producer's order (`/case` first, `/summary` or `/failure` last).
    pub fn messages(&self) -> Vec<Msg> {
        let mut out = Vec::new();
        let info = self.info();
        out.push(Msg::Case(info.clone()));
        if self.failed {
            out.push(Msg::Failure(CaseFailure {
                case_id: self.id,
                kind: FailureKind::FilmEccentricityLimit,
                message: format!(
                    "damper 1 eccentricity ratio 1.02 at t = 0.1 s exceeds the limit 0.98 (at {} rpm)",
                    self.speed_rpm
                ),
            }));
            return out;
        }
        let dt = info.system_period_s / SPP as f64;
        let t0 = 1.0;
        let n = PERIODS * SPP + 1;
        let mut i = 0;
        while i < n {
            let m = 256.min(n - i);
            out.push(Msg::State(StateBlock {
                case_id: self.id,
                t0_s: t0 + i as f64 * dt,
                dt_s: dt,
                state_names: StateNames,
                rows: (i..i + m).map(|k| self.row(k)).collect(),
            }));
            i += m;
        }
        let t_s: Vec<f64> = (0..PERIODS).map(|p| t0 + p as f64 * info.system_period_s).collect();
        out.push(Msg::Poincare(PoincareSet {
            case_id: self.id,
            strobe_period_s: info.system_period_s,
            state_names: StateNames,
            points: (0..PERIODS).map(|p| self.row(p * SPP)).collect(),
            t_s,
        }));
        let n_period = self.branch_um.len() as u32;
        let end_state = dimensionless(&self.row(PERIODS * SPP));
        out.push(Msg::Floquet(FloquetResult {
            case_id: self.id,
            method: FloquetMethod::Shooting,
            period_n: n_period,
            multipliers_re: vec![0.5, -0.2],
            multipliers_im: vec![0.1, 0.0],
            max_modulus: 0.51,
            bifurcation: Bifurcation::None,
            seed_wording: "stable".into(),
            orbit_residual: 1e-12,
            newton_iterations: 3,
            precision: 1e-9,
            role: Some(FloquetRole::Attractor),
            periodic_orbit: Some(true),
            continued: None,
            orbit_state: Some(end_state),
            at_speed_rpm: None,
        }));
        out.push(Msg::Floquet(FloquetResult {
            case_id: self.id,
            method: FloquetMethod::SteadyState,
            period_n: n_period,
            multipliers_re: vec![0.52, -0.2],
            multipliers_im: vec![0.1, 0.0],
            max_modulus: 0.53,
            bifurcation: Bifurcation::None,
            seed_wording: "stable".into(),
            orbit_residual: 1e-9,
            newton_iterations: 0,
            precision: 1e-8,
            role: Some(FloquetRole::SteadyState),
            periodic_orbit: Some(true),
            continued: None,
            orbit_state: None,
            at_speed_rpm: None,
        }));
        out.push(Msg::Lyapunov(LyapunovResult {
            case_id: self.id,
            method: Some(gearsfd::vocab::ExponentMethod::Qr),
            period_n: None,
            exponents_1_s: vec![self.lambda_1_s, -50.0],
            exponents_per_period: vec![self.lambda_1_s * info.system_period_s, -50.0 * info.system_period_s],
            sum_1_s: self.lambda_1_s - 50.0,
            mean_trace_1_s: self.lambda_1_s - 50.0,
            settle_periods: Some(50),
            accumulated_periods: Some(50),
            convergence_1_s: Some(0.5),
            history: Some(LyapunovHistory {
                time_s: vec![0.1],
                exponents_1_s: vec![vec![self.lambda_1_s, -50.0]],
            }),
            spread_1_s: Some(vec![0.5, 0.5]),
            pair_spread_1_s: Some(0.4),
            extensions: Some(0),
            from_orbit: Some(true),
        }));
        let mut ppv = BTreeMap::new();
        let mut recorded = BTreeMap::new();
        for (k, name) in gearsfd::record::STATE_NAMES.iter().enumerate() {
            if ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"].contains(name) {
                let r = self.recorded_ppv_um(k);
                recorded.insert((*name).to_owned(), r);
                ppv.insert((*name).to_owned(), r * 1.002);
            }
        }
        let separated = self.speed_rpm > 6000.0;
        let stats = |k: usize| MeshForceStats {
            mean_n: 1500.0,
            max_n: 1500.0 * (1.2 + self.speed_rpm / 1e5),
            dynamic_factor: 1.2 + self.speed_rpm / 1e5,
            separated_fraction: if separated { 0.1 } else { 0.0 },
            back_contact_fraction: 0.0,
            dte_ppv_um: Some(self.recorded_ppv_um(k) * 1.001),
            impact_regime: Some(if separated { ImpactRegime::SingleSided } else { ImpactRegime::None }),
        };
        let support = |k: f64| SupportForceStats {
            mean_n: [0.0, -1000.0 * k],
            ppv_n: [200.0, 300.0],
            rms_dynamic_n: 80.0,
            max_n: 1000.0 * k + self.speed_rpm / 10.0,
        };
        let film = (self.damper() == DamperKind::Sfd).then(|| {
            let f =
                FilmStats { max_eccentricity_ratio: Some(0.3), max_force_n: 120.0, dissipated_power_w: 1.5 };
            [f.clone(), f]
        });
        out.push(Msg::Summary(CaseSummary {
            case_id: self.id,
            ppv_um: ppv,
            motion_class: MotionClass::Periodic,
            period_n: Some(n_period),
            lambda_max_1_s: Some(self.lambda_1_s),
            mesh_force_stage1: stats(12),
            mesh_force_stage2: stats(14),
            squeeze_reynolds_number: (self.damper() == DamperKind::Sfd).then_some(1.0),
            steps: 1000,
            ppv_recorded_um: Some(recorded),
            window_periods: Some(PERIODS as u32),
            transient: Some(TransientInfo {
                periods: 100,
                duration_s: 100.0 * info.system_period_s,
                ended_by: TransientEndedBy::PoincareSettled,
                settled: true,
                settle_period_n: Some(n_period),
                extended_periods: 0,
            }),
            motion_reason: Some("stable_orbit".into()),
            clusters: Some(n_period),
            divergence_rate: None,
            correlation_dimension: None,
            support_force: Some([support(1.0), support(1.5), support(0.5)]),
            film,
            end_state: Some(end_state),
        }));
        out
    }
}

/// The synthetic study: speeds 2000…8000 rpm step 1000, forward and backward, one damper (the chains of
/// [`plan`]); period 1 at x1 = 10 µm below 5000 rpm, period 2 at x1 = 4 and 16 µm from 5000 rpm on forward
/// and from 6000 rpm on backward, so the attractors differ (bistable) at 5000 rpm.
pub fn study_cases() -> Vec<Synthetic> {
    let mut cases = Vec::new();
    let mut id = 0;
    for (chain, direction) in [Direction::Forward, Direction::Backward].into_iter().enumerate() {
        let speeds: Vec<f64> = (2..=8).map(|k| k as f64 * 1000.0).collect();
        let ordered: Vec<f64> =
            if direction == Direction::Forward { speeds } else { speeds.into_iter().rev().collect() };
        for (index, s) in ordered.into_iter().enumerate() {
            let period2 = match direction {
                Direction::Backward => s >= 6000.0,
                _ => s >= 5000.0,
            };
            cases.push(Synthetic {
                id,
                speed_rpm: s,
                direction,
                label: "with_sfd",
                branch_um: if period2 { vec![4.0, 16.0] } else { vec![10.0] },
                lambda_1_s: -20.0,
                chain: Some((chain as u32, index as u32)),
                failed: false,
            });
            id += 1;
        }
    }
    cases
}

/// The `/sweep` message the producer writes for `cases` (the library's sweep-level rules on the library's
/// point summaries, as `gearsfd study` does).
pub fn sweep_of(cases: &[Synthetic]) -> SweepResult {
    use gearsfd::results::messages::sweep_message;
    use gearsfd::results::point::PointMessages;
    use gearsfd::results::rules::{event_options, sweep_events};
    let chain = |d: Direction| {
        let groups: Vec<Vec<Msg>> = cases.iter().filter(|c| c.direction == d).map(|c| c.messages()).collect();
        groups.iter().filter_map(|g| PointMessages::of(g).point()).map(|p| p.summary).collect::<Vec<_>>()
    };
    let (f, b) = (chain(Direction::Forward), chain(Direction::Backward));
    let ev = sweep_events(Some(&f), Some(&b), &event_options(&config()));
    sweep_message(&plan(), DamperKind::Sfd, Some(&f), Some(&b), &ev)
}

/// Write `cases` into `path` (complete file, small chunks) with `run`, followed by `sweep` if given.
pub fn write_recording(path: &Path, run: &RunInfo, cases: &[Synthetic], sweep: Option<&SweepResult>) {
    let mut w = Writer::create(
        path,
        run,
        WriterOptions { chunk_size_bytes: 64 * 1024, replace: true, ..Default::default() },
    )
    .unwrap();
    for c in cases {
        c.write(&mut w);
    }
    if let Some(s) = sweep {
        w.write(s).unwrap();
        // a study's last sweep-level message (schema version 4): the configuration's linearised modes
        w.write(&gearsfd::produce::convert::modes(&config(), None).unwrap()).unwrap();
    }
    w.finish().unwrap();
}

/// Write the study `cases` with the `/sweep` message the producer computes for them.
pub fn write_study(path: &Path, cases: &[Synthetic]) {
    write_recording(path, &study_run_info(), cases, Some(&sweep_of(cases)));
}

/// A temporary directory for one test.
pub fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("analyze").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The reference recording of the repository (schema version 2).
pub fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../recordings/reference/run-8000rpm.mcap")
}

/// A schema-version-1 recording: the repository's reference recording as it was before schema version 2
/// (`gearsfd run --rpm 8000 --periods 8 --stability`), kept to test that old files stay readable.
pub fn reference_v1() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/run-8000rpm-schema1.mcap")
}

/// Run `gearsfd-analyze` with `args`.
pub fn analyze(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd-analyze")).args(args).arg("--quiet").output().unwrap()
}

/// Run without the trailing `--quiet` (for commands that do not take it, or usage tests).
pub fn analyze_raw(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd-analyze")).args(args).output().unwrap()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The Python interpreter with `modules` importable (`GEARSFD_PYTHON`, default `python3`). Missing: the
/// test fails (`tools/test.sh` installs tools/python/requirements.txt into a venv and points at it).
pub fn python(modules: &str) -> String {
    python_with(&format!("import {modules}"), modules)
}

/// As [`python`], with the check given as a Python statement.
pub fn python_with(check: &str, modules: &str) -> String {
    let py = std::env::var("GEARSFD_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let ok = Command::new(&py).args(["-c", check]).output().is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "this test needs Python with {modules} (`GEARSFD_PYTHON`={py:?}); install tools/python/requirements.txt \
         (tools/test.sh does)"
    );
    py
}

/// Path of a script under tools/python.
pub fn python_script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../python").join(name)
}

/// Every figure: a decodable PNG of a sensible size with ink, and a well-formed SVG with axis text.
pub fn check_files(figs: &[gearsfd_analyze::figures::Written]) {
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

/// Pixels within a box of half-width `r` around `(x, y)` whose colour is within 60 of one of `colors`.
pub fn near(img: &image::RgbImage, (x, y): (i32, i32), r: i32, colors: &[(u8, u8, u8)]) -> usize {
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
