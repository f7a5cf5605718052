//! Write a synthetic study recording for benchmarks of large files: `cargo run --release -p gearsfd-analyze
//! --example synthetic_study -- OUT.mcap SPEEDS` writes SPEEDS speeds × 2 directions × 2 dampers (the chains
//! of a `Plan`, recorded in the metadata), each case with the producer's default history (64 periods × 32
//! samples + 1 rows of 16 states), a Poincaré set, Floquet, Lyapunov and a summary, every message valid
//! against the schema-version-2 schemas. The numbers are made up (a smooth orbit whose period doubles with
//! speed); they exercise the reader, not the physics. No `/sweep` is written (`summary` recomputes it).

use std::collections::BTreeMap;
use std::f64::consts::TAU;

use gearsfd::config::{RunConfig, presets};
use gearsfd::record::{
    Bifurcation, CaseInfo, CaseStart, CaseSummary, FloquetMethod, FloquetResult, FloquetRole, ImpactRegime,
    LyapunovHistory, LyapunovResult, MeshForceStats, PoincareSet, RunInfo, STATE_DIM, StateBlock, StateNames,
    SupportForceStats, TransientEndedBy, TransientInfo, Writer, WriterOptions,
};
use gearsfd::results::plan::{Plan, PlanKind, PointOptions};
use gearsfd::vocab::{DamperKind, Direction, MotionClass};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() == 3, "usage: synthetic_study OUT.mcap SPEEDS");
    let speeds: u32 = args[2].parse()?;
    anyhow::ensure!(speeds >= 2, "SPEEDS must be at least 2");
    let mut t = presets::toml("default")?;
    t.sweep.speed_step_rpm = 18000.0 / f64::from(speeds - 1);
    let cfg = RunConfig::from_toml(t)?;
    let plan = Plan::new(
        PlanKind::Study,
        &cfg,
        &[DamperKind::Sfd, DamperKind::None],
        &[Direction::Forward, Direction::Backward],
        PointOptions::default(),
    )?;
    let run = RunInfo {
        command_line: format!("synthetic_study {} {speeds}", args[1]),
        config_toml: cfg.to_toml(),
        preset: Some("default".into()),
        plan_json: Some(plan.to_json()),
        case_slots: plan.cases.len() as u64,
        plan_digest: None,
        shard_json: None,
    };
    let mut w = Writer::create(&args[1], &run, WriterOptions { replace: true, ..WriterOptions::default() })?;
    let (spp, periods) = (32usize, 64usize);
    for chain in &plan.chains {
        let (label, damping, damper) = match chain.damper {
            DamperKind::Sfd => ("with_sfd", 1.0, DamperKind::Sfd),
            _ => ("without_sfd", 0.3, DamperKind::None),
        };
        let dir = chain.direction;
        for (index, &id) in chain.case_ids.iter().enumerate() {
            {
                let rpm = plan.cases[id as usize].speed_rpm;
                let fm1 = rpm / 60.0 * 25.0;
                let t = 2.0 / fm1;
                let n_orbit = if rpm > 12000.0 { 2 } else { 1 };
                w.write(&CaseInfo {
                    case_id: id,
                    label: label.into(),
                    sweep_direction: Some(dir),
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
                    damper: Some(damper),
                    chain_index: Some(chain.index),
                    chain: None,
                    point_index: Some(index as u32),
                    start: Some(if index == 0 { CaseStart::Static } else { CaseStart::Handover }),
                    window_periods: Some(periods as u32),
                    poincare_points: Some(periods as u32),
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
                    role: Some(FloquetRole::Attractor),
                    periodic_orbit: Some(true),
                    continued: None,
                    orbit_state: Some([0.1; STATE_DIM]),
                    at_speed_rpm: None,
                })?;
                w.write(&LyapunovResult {
                    case_id: id,
                    method: Some(gearsfd::vocab::ExponentMethod::Qr),
                    period_n: None,
                    exponents_1_s: vec![-10.0, -80.0],
                    exponents_per_period: vec![-10.0 * t, -80.0 * t],
                    sum_1_s: -90.0,
                    mean_trace_1_s: -90.0,
                    settle_periods: Some(50),
                    accumulated_periods: Some(50),
                    convergence_1_s: Some(0.5),
                    history: Some(LyapunovHistory {
                        time_s: vec![0.1],
                        exponents_1_s: vec![vec![-10.0, -80.0]],
                    }),
                    spread_1_s: Some(vec![0.5, 0.5]),
                    pair_spread_1_s: Some(0.4),
                    extensions: Some(0),
                    from_orbit: Some(true),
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
                    dte_ppv_um: Some(3.0),
                    impact_regime: Some(ImpactRegime::None),
                };
                let force = SupportForceStats {
                    mean_n: [0.0, -1000.0],
                    ppv_n: [200.0, 300.0],
                    rms_dynamic_n: 80.0,
                    max_n: 1200.0,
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
                    window_periods: Some(periods as u32),
                    transient: Some(TransientInfo {
                        periods: 100,
                        duration_s: 100.0 * t,
                        ended_by: TransientEndedBy::PoincareSettled,
                        settled: true,
                        settle_period_n: Some(n_orbit),
                        extended_periods: 0,
                    }),
                    motion_reason: Some("stable_orbit".into()),
                    clusters: Some(n_orbit),
                    divergence_rate: None,
                    correlation_dimension: None,
                    support_force: Some([force.clone(), force.clone(), force.clone()]),
                    film: None,
                    end_state: Some([0.1; STATE_DIM]),
                })?;
                w.flush()?;
            }
        }
    }
    let s = w.finish()?;
    eprintln!(
        "{}: {} cases, {} messages, {} chunks",
        args[1],
        plan.cases.len(),
        s.message_count,
        s.chunk_count
    );
    Ok(())
}
