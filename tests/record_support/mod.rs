//! Synthetic messages shared by the record tests, the record bench and the `write_sample`
//! example. The numbers are made up (a smooth orbit, a short-bearing-like pressure bump); they
//! exercise every field and some awkward floats, not the physics.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::f64::consts::PI;

use gearsfd::record::{
    Bifurcation, BifurcationEvent, BifurcationKind, BistableRange, BistableReason, CaseFailure, CaseInfo,
    CaseStart, CaseSummary, CavitationModel, ClassRange, DamperId, EventSource, FailureKind, FilmStats,
    FloquetMethod, FloquetResult, FloquetRole, ImpactRegime, Jump, LyapunovHistory, LyapunovResult,
    MeshForceStats, PoincareSet, RecordError, RunInfo, STATE_DIM, SfdPressure, SpeedRange, StabilityChange,
    StateBlock, StateNames, StateRow, SupportForceStats, SweepMax, SweepResult, TransientEndedBy,
    TransientInfo, Writer,
};
use gearsfd::vocab::{DamperKind, Direction, ExponentMethod, MotionClass};

/// Floats that must survive a round trip bit for bit.
pub const AWKWARD: [f64; 8] =
    [0.1 + 0.2, 1e-300, -0.0, 5e-324, f64::MAX, -f64::MIN_POSITIVE, 1.0 / 3.0, 123_456_789.123_456_79];

pub fn run_info() -> RunInfo {
    RunInfo {
        command_line: "gearsfd sweep --config demo.toml".to_owned(),
        config_toml: "[sweep]\nspeed_rpm = [1000.0, 8000.0]\n\n[sfd]\nenabled = true\n".to_owned(),
        preset: Some("default".to_owned()),
        plan_json: Some("{\"kind\":\"sweep\"}".to_owned()),
        case_slots: 64,
        ..RunInfo::default()
    }
}

pub fn case(case_id: u32, speed_rpm: f64) -> CaseInfo {
    CaseInfo {
        case_id,
        label: "with_sfd".to_owned(),
        sweep_direction: Some(Direction::Forward),
        speed_rpm,
        mesh_frequency_stage1_hz: speed_rpm / 60.0 * 25.0,
        mesh_frequency_stage2_hz: speed_rpm / 60.0 * 25.0 * 31.0 / 47.0,
        system_period_s: 47.0 / (speed_rpm / 60.0 * 25.0),
        length_scale_b1_m: 0.1 + 0.2,
        time_scale_s: 1e-300,
        integrator: "rk4".to_owned(),
        steps_per_period: 640,
        state_samples_per_period: 32,
        state_recorded_periods: 64,
        damper: Some(DamperKind::Sfd),
        chain_index: Some(0),
        chain: Some(gearsfd::record::CaseChain { key: "sfd.clearance_m".into(), value: 1.2e-4 }),
        point_index: Some(case_id),
        start: Some(CaseStart::Handover),
        window_periods: Some(200),
        poincare_points: Some(200),
    }
}

pub fn state_row(t_s: f64) -> StateRow {
    let mut row = [0.0; STATE_DIM];
    for (k, v) in row.iter_mut().enumerate() {
        let w = 2.0 * PI * 400.0 * (1.0 + k as f64 / 7.0);
        *v = if k % 2 == 0 { 1e-5 * (w * t_s).sin() } else { 1e-5 * w * (w * t_s).cos() };
    }
    row
}

pub fn state_block(case_id: u32, t0_s: f64, dt_s: f64, n_rows: usize) -> StateBlock {
    StateBlock {
        case_id,
        t0_s,
        dt_s,
        state_names: StateNames,
        rows: (0..n_rows).map(|i| state_row(t0_s + i as f64 * dt_s)).collect(),
    }
}

pub fn state_block_awkward(case_id: u32) -> StateBlock {
    let mut block = state_block(case_id, 0.25, 1e-4, 3);
    for (k, v) in block.rows[1].iter_mut().enumerate() {
        *v = AWKWARD[k % AWKWARD.len()];
    }
    block.rows[2][0] = -0.0;
    block
}

pub fn poincare(case_id: u32) -> PoincareSet {
    let t_s: Vec<f64> = (0..8).map(|i| 0.1 + i as f64 * 0.0125).collect();
    PoincareSet {
        case_id,
        strobe_period_s: 0.0125,
        state_names: StateNames,
        points: t_s.iter().map(|&t| state_row(t)).collect(),
        t_s,
    }
}

pub fn pressure(case_id: u32, damper: DamperId, t_s: f64) -> SfdPressure {
    let n_theta = 24;
    let n_z = 5;
    let theta_rad: Vec<f64> = (0..n_theta).map(|i| 2.0 * PI * i as f64 / n_theta as f64).collect();
    let z_m: Vec<f64> = (0..n_z).map(|j| -0.01 + 0.02 * j as f64 / (n_z - 1) as f64).collect();
    let mut pressure_pa = Vec::with_capacity(n_theta * n_z);
    for th in &theta_rad {
        for z in &z_m {
            pressure_pa.push((2e5 * th.sin() * (1.0 - (z / 0.01).powi(2))).max(0.0));
        }
    }
    SfdPressure {
        case_id,
        damper_id: damper,
        t_s,
        cavitation_model: CavitationModel::Gumbel,
        theta_rad,
        z_m,
        peak_pa: pressure_pa.iter().copied().fold(0.0, f64::max),
        pressure_pa,
        eps: 0.35,
        attitude_rad: -0.0,
        force_n: [-12.5, 1e-300],
        cavitated_fraction: 0.5,
    }
}

pub fn floquet(case_id: u32) -> FloquetResult {
    FloquetResult {
        case_id,
        method: FloquetMethod::Shooting,
        period_n: 1,
        multipliers_re: vec![0.9, 0.9, -0.5, 0.1 + 0.2],
        multipliers_im: vec![0.1, -0.1, 0.0, -0.0],
        max_modulus: (0.81f64 + 0.01).sqrt(),
        bifurcation: Bifurcation::None,
        seed_wording: "stable".to_owned(),
        orbit_residual: 1e-12,
        newton_iterations: 4,
        precision: 3e-9,
        role: Some(FloquetRole::Family),
        periodic_orbit: Some(true),
        continued: Some(true),
        orbit_state: Some(
            AWKWARD.iter().chain(AWKWARD.iter()).copied().collect::<Vec<_>>().try_into().unwrap_or([0.0; 16]),
        ),
        at_speed_rpm: Some(1234.5),
    }
}

pub fn lyapunov(case_id: u32) -> LyapunovResult {
    let k = 4;
    let exponents_1_s = vec![-0.0, -12.5, -40.0, -1e-300];
    LyapunovResult {
        case_id,
        method: Some(ExponentMethod::Qr),
        period_n: None,
        exponents_per_period: exponents_1_s.iter().map(|l| l * 0.0125).collect(),
        sum_1_s: exponents_1_s.iter().sum(),
        exponents_1_s,
        mean_trace_1_s: -52.5,
        settle_periods: Some(20),
        accumulated_periods: Some(200),
        convergence_1_s: Some(0.1 + 0.2),
        history: Some(LyapunovHistory {
            time_s: vec![0.125, 0.25, 0.5],
            exponents_1_s: (0..3).map(|i| vec![-(i as f64) * 0.5; k]).collect(),
        }),
        spread_1_s: Some(vec![0.1 + 0.2, 0.5, 1e-300, 0.0]),
        pair_spread_1_s: Some(0.25),
        extensions: Some(2),
        from_orbit: Some(false),
    }
}

/// Floquet-derived exponents of a certified period-2 orbit (schema version 5): no QR fields.
pub fn lyapunov_floquet(case_id: u32) -> LyapunovResult {
    let exponents_1_s = vec![-3.25, -3.25, -41.0];
    LyapunovResult {
        case_id,
        method: Some(ExponentMethod::Floquet),
        period_n: Some(2),
        exponents_per_period: exponents_1_s.iter().map(|l| l * 0.0125).collect(),
        sum_1_s: exponents_1_s.iter().sum(),
        exponents_1_s,
        mean_trace_1_s: -1210.5,
        settle_periods: None,
        accumulated_periods: None,
        convergence_1_s: None,
        history: None,
        spread_1_s: None,
        pair_spread_1_s: None,
        extensions: None,
        from_orbit: None,
    }
}

pub fn summary(case_id: u32) -> CaseSummary {
    let stats = MeshForceStats {
        mean_n: 1500.0,
        max_n: 2900.5,
        dynamic_factor: 1.93,
        separated_fraction: 0.0,
        back_contact_fraction: -0.0,
        dte_ppv_um: Some(9.5),
        impact_regime: Some(ImpactRegime::SingleSided),
    };
    let ppv = BTreeMap::from([
        ("x1_m".to_owned(), 12.5),
        ("y1_m".to_owned(), 0.1 + 0.2),
        ("x2_m".to_owned(), 8.0),
        ("y2_m".to_owned(), 7.0),
        ("x4_m".to_owned(), 3.0),
        ("y4_m".to_owned(), 1e-300),
    ]);
    let force = SupportForceStats {
        mean_n: [-970.5, -2666.7],
        ppv_n: [569.0, 1e-300],
        rms_dynamic_n: 480.8,
        max_n: 3774.1,
    };
    CaseSummary {
        case_id,
        ppv_um: BTreeMap::from([
            ("x1_m".to_owned(), 12.5),
            ("y1_m".to_owned(), 0.1 + 0.2),
            ("x2_m".to_owned(), 8.0),
            ("y2_m".to_owned(), 7.0),
            ("x4_m".to_owned(), 3.0),
            ("y4_m".to_owned(), 1e-300),
        ]),
        motion_class: MotionClass::Periodic,
        period_n: Some(1),
        lambda_max_1_s: Some(-0.0),
        mesh_force_stage1: stats.clone(),
        mesh_force_stage2: MeshForceStats { mean_n: 4400.0, ..stats },
        squeeze_reynolds_number: Some(12.0),
        steps: 123_456,
        ppv_recorded_um: Some(ppv.iter().map(|(k, v)| (k.clone(), v * 0.999)).collect()),
        window_periods: Some(200),
        transient: Some(TransientInfo {
            periods: 75,
            duration_s: 0.1 + 0.2,
            ended_by: TransientEndedBy::PoincareSettled,
            settled: true,
            settle_period_n: Some(2),
            extended_periods: 0,
        }),
        motion_reason: Some("stable_orbit".to_owned()),
        clusters: Some(1),
        divergence_rate: Some(-0.0),
        correlation_dimension: Some(1.0 / 3.0),
        support_force: Some([force.clone(), force.clone(), force]),
        film: Some([
            FilmStats { max_eccentricity_ratio: Some(0.41), max_force_n: 120.5, dissipated_power_w: 3.25 },
            FilmStats { max_eccentricity_ratio: Some(0.39), max_force_n: 1e-300, dissipated_power_w: 0.0 },
        ]),
        end_state: Some(
            AWKWARD.iter().chain(AWKWARD.iter()).copied().collect::<Vec<_>>().try_into().unwrap_or([0.0; 16]),
        ),
    }
}

pub fn failure(case_id: u32) -> CaseFailure {
    CaseFailure {
        case_id,
        kind: FailureKind::FilmEccentricityLimit,
        message: "damper 1 at t = 1.2e-2 s: SFD-002 eccentricity ratio 0.95 reached the limit eps_max = 0.95"
            .to_owned(),
    }
}

pub fn summary_minimal(case_id: u32) -> CaseSummary {
    CaseSummary {
        motion_class: MotionClass::Chaotic,
        period_n: None,
        lambda_max_1_s: None,
        squeeze_reynolds_number: None,
        ppv_recorded_um: None,
        divergence_rate: None,
        correlation_dimension: None,
        film: None,
        ..summary(case_id)
    }
}

pub fn sweep(case_ids: Vec<u32>) -> SweepResult {
    let n = case_ids.len().min(3);
    SweepResult {
        damper: DamperKind::Sfd,
        label: "with_sfd".to_owned(),
        speeds_rpm: vec![1000.0, 2000.0, 3000.0][..n].to_vec(),
        forward_case_ids: case_ids[..n].to_vec(),
        backward_case_ids: vec![],
        failed_case_ids: vec![],
        class_ranges: vec![ClassRange {
            direction: Direction::Forward,
            class: MotionClass::Periodic,
            period_n: Some(1),
            lo_rpm: 1000.0,
            hi_rpm: 3000.0,
        }],
        chaotic_ranges: vec![SpeedRange { direction: Direction::Backward, lo_rpm: 2000.0, hi_rpm: 2000.0 }],
        bistable_ranges: vec![BistableRange {
            lo_rpm: 1500.0,
            hi_rpm: 2500.0,
            reason: BistableReason::Orbit,
        }],
        jumps: vec![Jump {
            direction: Direction::Forward,
            from_rpm: 1000.0,
            to_rpm: 2000.0,
            coordinate: "x1_m".to_owned(),
            from_ppv_um: 5.0,
            to_ppv_um: 25.0,
        }],
        bifurcation_events: vec![BifurcationEvent {
            direction: Direction::Backward,
            speed_lo_rpm: 2000.0,
            speed_hi_rpm: 3000.0,
            bifurcation: BifurcationKind::PeriodDoubling,
            change: StabilityChange::Loss,
            source: EventSource::StabilityChange,
            critical_multiplier: [-1.02, 0.0],
            refined_speed_rpm: Some(2512.5),
            refined_multiplier: Some([-1.0 - 1e-3, 1e-300]),
        }],
        maxima: vec![SweepMax {
            quantity: "x1_m".to_owned(),
            direction: Direction::Forward,
            speed_rpm: 2000.0,
            value: 25.0,
        }],
        chain: Some(gearsfd::record::CaseChain {
            key: "supports.cage_stiffness_n_m[*]".into(),
            value: 2.5e6,
        }),
    }
}

/// A `/map` of 2 values × 3 speeds, both directions, every optional cell field present in one cell.
pub fn map() -> gearsfd::record::MapResult {
    use gearsfd::record::{MapCell, MapLayer, MapResult, MapScale, MultiplierRole};
    let full = MapCell {
        failed: false,
        motion_class: MotionClass::Periodic,
        period_n: Some(2),
        lambda_1_s: Some(-12.5),
        max_multiplier: Some(0.93),
        multiplier_role: Some(MultiplierRole::Attractor),
        ppv_x1_um: Some(14.2),
        ppv_y1_um: Some(3.5),
        support_force_max_n: Some([120.0, 240.0, 1e3]),
    };
    let failed = MapCell {
        failed: true,
        motion_class: MotionClass::Unresolved,
        period_n: None,
        lambda_1_s: None,
        max_multiplier: None,
        multiplier_role: None,
        ppv_x1_um: None,
        ppv_y1_um: None,
        support_force_max_n: None,
    };
    let cells = vec![vec![full.clone(), full.clone(), failed], vec![full.clone(), full.clone(), full]];
    MapResult {
        damper: DamperKind::Sfd,
        label: "with_sfd".into(),
        key: "sfd.clearance_m".into(),
        scale: MapScale::Linear,
        values: vec![1e-4, 1.5e-4],
        depends_on_key: true,
        speeds_rpm: vec![1000.0, 2000.0, 3000.0],
        directions: vec![
            MapLayer {
                direction: Direction::Forward,
                case_ids: vec![vec![0, 1, 2], vec![6, 7, 8]],
                cells: cells.clone(),
            },
            MapLayer {
                direction: Direction::Backward,
                case_ids: vec![vec![5, 4, 3], vec![11, 10, 9]],
                cells,
            },
        ],
        bistable: vec![vec![false, true, false], vec![false, false, false]],
    }
}

/// Write a small but complete recording: `n_cases` cases, each with `blocks_per_case` state
/// blocks of `rows_per_block` rows, Poincaré points, 8 pressure fields per damper, stability
/// results, a summary; then one sweep message. Returns the number of messages written.
pub fn write_recording<W: std::io::Write + std::io::Seek>(
    writer: &mut Writer<W>,
    n_cases: u32,
    blocks_per_case: usize,
    rows_per_block: usize,
) -> Result<u64, RecordError> {
    let mut n = 0;
    for case_id in 0..n_cases {
        let info = case(case_id, 1000.0 + 500.0 * case_id as f64);
        let dt_s = info.system_period_s / 32.0;
        writer.write(&info)?;
        n += 1;
        for b in 0..blocks_per_case {
            let t0_s = 0.1 + (b * rows_per_block) as f64 * dt_s;
            writer.write(&state_block(case_id, t0_s, dt_s, rows_per_block))?;
            n += 1;
        }
        writer.write(&state_block_awkward(case_id))?;
        n += 1;
        for i in 0..8 {
            let t_s = 0.2 + i as f64 * info.system_period_s / 8.0;
            writer.write(&pressure(case_id, DamperId::First, t_s))?;
            writer.write(&pressure(case_id, DamperId::Second, t_s))?;
            n += 2;
        }
        writer.write(&poincare(case_id))?;
        writer.write(&floquet(case_id))?;
        writer.write(&lyapunov(case_id))?;
        writer.write(&summary(case_id))?;
        n += 4;
    }
    // one failed point
    writer.write(&case(n_cases, 9000.0))?;
    writer.write(&failure(n_cases))?;
    n += 2;
    writer.write(&sweep((0..n_cases).collect()))?;
    Ok(n + 1)
}
