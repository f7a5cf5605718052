//! Write a synthetic study recording for benchmarks: `cargo run --release -p gearsfd-analyze --example
//! synthetic_study -- OUT.mcap SPEEDS` writes SPEEDS speeds × 2 directions × 2 dampers, each case with the
//! producer's default history (64 periods × 32 samples + 1 rows of 16 states), a Poincaré set, Floquet,
//! Lyapunov and a summary. The numbers are made up (a smooth orbit whose period doubles with speed); they
//! exercise the reader, not the physics.

use std::collections::BTreeMap;
use std::f64::consts::TAU;

use gearsfd::record::{
    Bifurcation, CaseInfo, CaseSummary, FloquetMethod, FloquetResult, LyapunovHistory, LyapunovResult,
    MeshForceStats, MotionClass, PoincareSet, RunInfo, STATE_DIM, StateBlock, StateNames, SweepDirection,
    Writer, WriterOptions,
};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() == 3, "usage: synthetic_study OUT.mcap SPEEDS");
    let speeds: u32 = args[2].parse()?;
    let run = RunInfo {
        command_line: format!("synthetic_study {} {speeds}", args[1]),
        config_toml: gearsfd::config::RunConfig::default().to_toml(),
        case_slots: 4 * u64::from(speeds),
        ..RunInfo::default()
    };
    let mut w = Writer::create(&args[1], &run, WriterOptions::default())?;
    let (spp, periods) = (32usize, 64usize);
    let mut id = 0u32;
    for (label, damping) in [("with_sfd", 1.0), ("without_sfd", 0.3)] {
        for dir in [SweepDirection::Forward, SweepDirection::Backward] {
            for k in 0..speeds {
                let rpm = 2000.0 + 18000.0 * f64::from(k) / f64::from(speeds.max(2) - 1);
                let fm1 = rpm / 60.0 * 25.0;
                let t = 2.0 / fm1;
                let n_orbit = if rpm > 12000.0 { 2 } else { 1 };
                w.write(&CaseInfo {
                    case_id: id,
                    label: label.into(),
                    sweep_direction: dir,
                    speed_rpm: rpm,
                    mesh_frequency_stage1_hz: fm1,
                    mesh_frequency_stage2_hz: fm1 / 2.0,
                    system_period_s: t,
                    length_scale_b1_m: 5e-5,
                    time_scale_s: 1.5e-4,
                    integrator: "rk4".into(),
                    steps_per_period: 640,
                    state_samples_per_period: spp as u32,
                    state_recorded_periods: periods as u32,
                    damper: None,
                    chain_index: None,
                    point_index: None,
                    start: None,
                    window_periods: None,
                    poincare_points: None,
                })?;
                let row = |i: usize| {
                    let ph = TAU * i as f64 / spp as f64;
                    let sub = if n_orbit == 2 && (i / spp) % 2 == 1 { 0.5 } else { 0.0 };
                    let mut r = [0.0; STATE_DIM];
                    for (s, v) in r.iter_mut().enumerate() {
                        *v = 1e-5 / damping * ((1 + s % 3) as f64 * ph + s as f64).sin() + 1e-6 * sub;
                    }
                    r
                };
                let n = periods * spp + 1;
                let mut i = 0;
                while i < n {
                    let m = 256.min(n - i);
                    w.write(&StateBlock {
                        case_id: id,
                        t0_s: 1.0 + i as f64 * t / spp as f64,
                        dt_s: t / spp as f64,
                        state_names: StateNames,
                        rows: (i..i + m).map(row).collect(),
                    })?;
                    i += m;
                }
                w.write(&PoincareSet {
                    case_id: id,
                    strobe_period_s: t,
                    state_names: StateNames,
                    t_s: (0..periods).map(|p| 1.0 + p as f64 * t).collect(),
                    points: (0..periods).map(|p| row(p * spp)).collect(),
                })?;
                w.write(&FloquetResult {
                    case_id: id,
                    method: FloquetMethod::Shooting,
                    period_n: n_orbit,
                    multipliers_re: vec![0.6, 0.2],
                    multipliers_im: vec![0.1, 0.0],
                    max_modulus: 0.61,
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
                })?;
                w.write(&LyapunovResult {
                    case_id: id,
                    exponents_1_s: vec![-10.0, -80.0],
                    exponents_per_period: vec![-10.0 * t, -80.0 * t],
                    sum_1_s: -90.0,
                    mean_trace_1_s: -90.0,
                    settle_periods: 50,
                    accumulated_periods: 50,
                    convergence_1_s: 0.5,
                    history: LyapunovHistory { time_s: vec![0.1], exponents_1_s: vec![vec![-10.0, -80.0]] },
                    spread_1_s: None,
                    pair_spread_1_s: None,
                    extensions: None,
                    from_orbit: None,
                })?;
                let ppv: BTreeMap<String, f64> = ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"]
                    .iter()
                    .map(|n| ((*n).to_owned(), 20.0 / damping))
                    .collect();
                let stats = MeshForceStats {
                    mean_n: 1500.0,
                    max_n: 2500.0,
                    dynamic_factor: 1.6,
                    separated_fraction: 0.0,
                    back_contact_fraction: 0.0,
                    dte_ppv_um: None,
                    impact_regime: None,
                };
                w.write(&CaseSummary {
                    case_id: id,
                    ppv_um: ppv,
                    motion_class: MotionClass::Periodic,
                    period_n: Some(n_orbit),
                    lambda_max_1_s: Some(-10.0),
                    mesh_force_stage1: stats.clone(),
                    mesh_force_stage2: stats,
                    squeeze_reynolds_number: None,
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
                })?;
                w.flush()?;
                id += 1;
            }
        }
    }
    let s = w.finish()?;
    eprintln!("{}: {} cases, {} messages, {} chunks", args[1], id, s.message_count, s.chunk_count);
    Ok(())
}
