//! A synthetic multi-case study recording written with `gearsfd::record::Writer`, with values
//! chosen so that the tests can predict every mapped number. Not physics: a sine history, two
//! Poincaré points at ±(speed in krpm) µm, a 3 × 2 pressure grid, fixed stability results.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

#[cfg(test)]
pub mod tools;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gearsfd::record::{
    BifurcationEvent, BifurcationKind, BistableRange, BistableReason, CaseInfo, CaseSummary, CavitationModel,
    Damper, DamperId, Direction, EventSource, FloquetResult, LyapunovResult, PoincareSet, RunInfo, STATE_DIM,
    SfdPressure, StabilityChange, StateBlock, StateNames, StateRow, SweepDirection, SweepResult, Writer,
    WriterOptions,
};
use serde_json::json;

/// One case of the synthetic study.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub id: u32,
    pub label: &'static str,
    pub direction: SweepDirection,
    pub speed_rpm: f64,
}

/// Cases: labels × directions × speeds, ids in that order.
pub fn plan(labels: &[&'static str], directions: &[SweepDirection], speeds: &[f64]) -> Vec<Case> {
    let mut cases = Vec::new();
    for label in labels {
        for direction in directions {
            let ordered: Vec<f64> = match direction {
                SweepDirection::Backward => speeds.iter().rev().copied().collect(),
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

/// Messages are built from their JSON (fields of schema 1 only), so that they also parse where
/// a newer schema adds optional fields; `RunInfo` and `SweepResult` below are the two literals a
/// schema change can break.
fn from_json<T: serde::de::DeserializeOwned>(v: serde_json::Value) -> T {
    serde_json::from_value(v).unwrap()
}

pub fn case_info(c: &Case) -> CaseInfo {
    let f1 = c.speed_rpm / 60.0 * 25.0;
    from_json(json!({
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
    c.speed_rpm / 100.0 + if c.direction == SweepDirection::Backward { 1.0 } else { 0.0 }
}

fn summary(c: &Case) -> CaseSummary {
    let stats = json!({
        "mean_n": 1000.0, "max_n": 2000.0, "dynamic_factor": 2.0, "separated_fraction": 0.0,
        "back_contact_fraction": 0.0
    });
    from_json(json!({
        "case_id": c.id,
        "ppv_um": BTreeMap::from([("x1_m", ppv_x1(c)), ("y1_m", 2.0)]),
        "motion_class": "periodic",
        "period_n": 1,
        "lambda_max_1_s": lambda1(c),
        "mesh_force_stage1": stats,
        "mesh_force_stage2": stats,
        "squeeze_reynolds_number": 10.0,
        "steps": 1000
    }))
}

/// Write the study at the tests' size; cases labelled `with_sfd` get pressure fields.
pub fn write_study(path: &Path, cases: &[Case]) {
    write_study_sized(path, cases, SMALL);
}

/// Write the study with `size` samples and fields per case.
pub fn write_study_sized(path: &Path, cases: &[Case], size: Size) {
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
        let floquet: FloquetResult = from_json(json!({
            "case_id": c.id,
            "method": "shooting",
            "period_n": 1,
            "multipliers_re": [0.5, 0.5, -0.25],
            "multipliers_im": [0.1, -0.1, 0.0],
            "max_modulus": 0.5f64.hypot(0.1),
            "bifurcation": "none",
            "seed_wording": "stable",
            "orbit_residual": 1e-12,
            "newton_iterations": 3,
            "precision": 1e-9
        }));
        w.write(&floquet).unwrap();
        let lyapunov: LyapunovResult = from_json(json!({
            "case_id": c.id,
            "exponents_1_s": [lambda1(c), -500.0],
            "exponents_per_period": [lambda1(c) * 0.001, -0.5],
            "sum_1_s": lambda1(c) - 500.0,
            "mean_trace_1_s": lambda1(c) - 500.0,
            "settle_periods": 10,
            "accumulated_periods": 10,
            "convergence_1_s": 1.0,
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
        let damper = if label == "with_sfd" { Damper::Sfd } else { Damper::None };
        // case ids per speed of the grid, increasing
        let ids = |d: SweepDirection| {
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
        w.write(&SweepResult {
            damper,
            label: label.to_owned(),
            speeds_rpm: speeds,
            forward_case_ids: ids(SweepDirection::Forward),
            backward_case_ids: ids(SweepDirection::Backward),
            failed_case_ids: vec![],
            class_ranges: vec![],
            chaotic_ranges: vec![],
            bistable_ranges: vec![BistableRange {
                lo_rpm: 3000.0,
                hi_rpm: 5000.0,
                reason: BistableReason::Orbit,
            }],
            jumps: vec![],
            bifurcation_events: vec![BifurcationEvent {
                direction: Direction::Forward,
                speed_lo_rpm: 4000.0,
                speed_hi_rpm: 6000.0,
                bifurcation: BifurcationKind::PeriodDoubling,
                change: StabilityChange::Loss,
                source: EventSource::StabilityChange,
                critical_multiplier: [-1.05, 0.0],
                refined_speed_rpm: None,
                refined_multiplier: None,
            }],
            maxima: vec![],
        })
        .unwrap();
    }
    w.finish().unwrap();
}

/// The default synthetic study: `with_sfd` and `without_sfd`, forward and backward, 3 speeds.
pub fn default_study(dir: &Path, name: &str) -> (PathBuf, Vec<Case>) {
    let cases = plan(
        &["with_sfd", "without_sfd"],
        &[SweepDirection::Forward, SweepDirection::Backward],
        &[2000.0, 4000.0, 6000.0],
    );
    let path = dir.join(name);
    write_study(&path, &cases);
    (path, cases)
}

/// The committed reference recording.
pub fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../recordings/reference/run-8000rpm.mcap")
}
