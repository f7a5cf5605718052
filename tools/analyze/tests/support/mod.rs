//! Shared by the gearsfd-analyze tests: synthetic recordings written with `gearsfd::record::Writer`, the
//! Python interpreter (skip policy), and running the binary.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use gearsfd::record::{
    Bifurcation, CaseInfo, CaseSummary, FloquetMethod, FloquetResult, LyapunovHistory, LyapunovResult,
    MeshForceStats, MotionClass, PoincareSet, RunInfo, STATE_DIM, StateBlock, StateNames, StateRow,
    SweepDirection, Writer, WriterOptions,
};

/// Samples per period and recorded periods of the synthetic cases (the producer's defaults).
pub const SPP: usize = 32;
pub const PERIODS: usize = 64;

pub fn run_info() -> RunInfo {
    RunInfo {
        command_line: "gearsfd study --synthetic".into(),
        config_toml: gearsfd::config::RunConfig::default().to_toml(),
        case_slots: 100_000,
        ..RunInfo::default()
    }
}

/// One synthetic case: a forced response at the mesh frequency whose Poincaré x1 values are `branch_um`
/// (one value per point of a period-n orbit, cycled).
#[derive(Debug, Clone)]
pub struct Synthetic {
    pub id: u32,
    pub speed_rpm: f64,
    pub direction: SweepDirection,
    pub label: &'static str,
    /// x1 at the strobe times in µm, cycled (length = period n).
    pub branch_um: Vec<f64>,
    pub lambda_1_s: f64,
}

impl Synthetic {
    pub fn info(&self) -> CaseInfo {
        let fm1 = self.speed_rpm / 60.0 * 25.0;
        CaseInfo {
            case_id: self.id,
            label: self.label.into(),
            sweep_direction: self.direction,
            speed_rpm: self.speed_rpm,
            mesh_frequency_stage1_hz: fm1,
            mesh_frequency_stage2_hz: fm1 / 2.0,
            system_period_s: 2.0 / fm1,
            length_scale_b1_m: 5e-5,
            time_scale_s: 1.5e-4,
            integrator: "rk4".into(),
            steps_per_period: 640,
            state_samples_per_period: SPP as u32,
            state_recorded_periods: PERIODS as u32,
            damper: None,
            chain_index: None,
            point_index: None,
            start: None,
            window_periods: None,
            poincare_points: None,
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

    /// The case's messages in the producer's order (`/case` first, `/summary` last).
    pub fn messages(&self) -> Vec<Msg> {
        let mut out = Vec::new();
        let info = self.info();
        out.push(Msg::Case(info.clone()));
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
            role: None,
            periodic_orbit: None,
            continued: None,
            orbit_state: None,
            at_speed_rpm: None,
        }));
        out.push(Msg::Lyapunov(LyapunovResult {
            case_id: self.id,
            exponents_1_s: vec![self.lambda_1_s, -50.0],
            exponents_per_period: vec![self.lambda_1_s * info.system_period_s, -50.0 * info.system_period_s],
            sum_1_s: self.lambda_1_s - 50.0,
            mean_trace_1_s: self.lambda_1_s - 50.0,
            settle_periods: 50,
            accumulated_periods: 50,
            convergence_1_s: 0.5,
            history: LyapunovHistory { time_s: vec![0.1], exponents_1_s: vec![vec![self.lambda_1_s, -50.0]] },
            spread_1_s: None,
            pair_spread_1_s: None,
            extensions: None,
            from_orbit: None,
        }));
        let mut ppv = BTreeMap::new();
        for (k, name) in gearsfd::record::STATE_NAMES.iter().enumerate() {
            if ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"].contains(name) {
                let (lo, hi) = (0..n)
                    .map(|i| self.row(i)[k])
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
                ppv.insert((*name).to_owned(), (hi - lo) * 1e6 * 1.002);
            }
        }
        let stats = MeshForceStats {
            mean_n: 1500.0,
            max_n: 1500.0 * (1.2 + self.speed_rpm / 1e5),
            dynamic_factor: 1.2 + self.speed_rpm / 1e5,
            separated_fraction: if self.speed_rpm > 6000.0 { 0.1 } else { 0.0 },
            back_contact_fraction: 0.0,
            dte_ppv_um: None,
            impact_regime: None,
        };
        out.push(Msg::Summary(CaseSummary {
            case_id: self.id,
            ppv_um: ppv,
            motion_class: MotionClass::Periodic,
            period_n: Some(n_period),
            lambda_max_1_s: Some(self.lambda_1_s),
            mesh_force_stage1: stats.clone(),
            mesh_force_stage2: stats,
            squeeze_reynolds_number: Some(1.0),
            steps: 1000,
            ppv_recorded_um: None,
            window_periods: None,
            transient: None,
            motion_reason: None,
            clusters: None,
            divergence_rate: None,
            correlation_dimension: None,
            support_force: None,
            film: None,
            end_state: None,
        }));
        out
    }
}

/// A message of a synthetic case.
#[derive(Debug, Clone)]
pub enum Msg {
    Case(CaseInfo),
    State(StateBlock),
    Poincare(PoincareSet),
    Floquet(FloquetResult),
    Lyapunov(LyapunovResult),
    Summary(CaseSummary),
}

impl Msg {
    pub fn write(&self, w: &mut Writer) {
        match self {
            Msg::Case(m) => w.write(m),
            Msg::State(m) => w.write(m),
            Msg::Poincare(m) => w.write(m),
            Msg::Floquet(m) => w.write(m),
            Msg::Lyapunov(m) => w.write(m),
            Msg::Summary(m) => w.write(m),
        }
        .unwrap();
    }
}

/// The synthetic study: speeds 2000…8000 rpm step 1000, forward and backward, one damper; period 1 at
/// x1 = 10 µm below 5000 rpm, period 2 at x1 = 4 and 16 µm from 5000 rpm on (the backward sweep stays on
/// period 1 down to 4000 rpm: bistable at 4000 rpm... here at 5000 rpm).
pub fn study_cases() -> Vec<Synthetic> {
    let mut cases = Vec::new();
    let mut id = 0;
    for direction in [SweepDirection::Forward, SweepDirection::Backward] {
        let speeds: Vec<f64> = (2..=8).map(|k| k as f64 * 1000.0).collect();
        let ordered: Vec<f64> =
            if direction == SweepDirection::Forward { speeds } else { speeds.into_iter().rev().collect() };
        for s in ordered {
            let period2 = match direction {
                SweepDirection::Backward => s >= 6000.0,
                _ => s >= 5000.0,
            };
            cases.push(Synthetic {
                id,
                speed_rpm: s,
                direction,
                label: "with_sfd",
                branch_um: if period2 { vec![4.0, 16.0] } else { vec![10.0] },
                lambda_1_s: -20.0,
            });
            id += 1;
        }
    }
    cases
}

/// Write `cases` into `path` (complete file, small chunks).
pub fn write_study(path: &Path, cases: &[Synthetic]) {
    let mut w = Writer::create(
        path,
        &run_info(),
        WriterOptions { chunk_size_bytes: 64 * 1024, ..Default::default() },
    )
    .unwrap();
    for c in cases {
        c.write(&mut w);
    }
    w.finish().unwrap();
}

/// A temporary directory for one test.
pub fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("analyze").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The reference recording of the repository.
pub fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../recordings/reference/run-8000rpm.mcap")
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
/// test fails, unless `GEARSFD_SKIP_PYTHON=1` (then `None`: the caller returns). CI never sets it.
pub fn python(modules: &str) -> Option<String> {
    python_with(&format!("import {modules}"), modules)
}

/// As [`python`], with the check given as a Python statement.
pub fn python_with(check: &str, modules: &str) -> Option<String> {
    let py = std::env::var("GEARSFD_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let ok = Command::new(&py).args(["-c", check]).output().is_ok_and(|o| o.status.success());
    if ok {
        return Some(py);
    }
    if std::env::var("GEARSFD_SKIP_PYTHON").is_ok_and(|v| v == "1") {
        eprintln!("skipped on request (GEARSFD_SKIP_PYTHON=1): no Python {py:?} with {modules}");
        return None;
    }
    panic!(
        "this test needs Python with {modules} (`GEARSFD_PYTHON`={py:?}); install tools/python/requirements.txt \
         or set GEARSFD_SKIP_PYTHON=1 to skip"
    );
}

/// Path of a script under tools/python.
pub fn python_script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../python").join(name)
}
