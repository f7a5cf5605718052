//! The cost of one study point, phase by phase, at 2000, 8000 and 20000 rpm with and without the SFD: the
//! transient under continuation (from the point's own steady state, as a chain hands it over), the window
//! (200 periods, 64 recorded at 32 samples per period, 200 stroboscopic points), shooting that converges
//! (from the orbit) and that does not (a period-3 attempt), the Lyapunov exponents k = 2 over 300 settling
//! and 300 accumulated periods, one doubling of the extension (300 more periods), and recording the
//! point's group of messages (JSON + zstd into memory).
//! Run: `cargo bench --bench study`. The whole default study is timed by `gearsfd study` itself (it prints
//! its wall time and the writer thread's busy time on stderr).
#![allow(clippy::unwrap_used, clippy::expect_used)]
use divan::{Bencher, black_box};
use gearsfd::analysis::{LyapunovRun, LyapunovSettings, ShootingSettings, shoot_period};
use gearsfd::case::stability::{StabilityOptions, analyse_case, gear_settings};
use gearsfd::case::{
    CaseResult, CaseSpec, Completion, Interrupt, NoSink, Setup, Start, TransientSpec, WindowSpec, run_case,
};
use gearsfd::config::RunConfig;
use gearsfd::produce::{CasePlace, Grouping, RecordedCase, run_recorded_case};
use gearsfd::record::{RunInfo, Writer, WriterOptions};
use gearsfd::vocab::DamperKind;

fn main() {
    divan::main();
}

const SPEEDS: [f64; 3] = [2000.0, 8000.0, 20000.0];
const ARGS: [(f64, bool); 6] =
    [(2000.0, true), (8000.0, true), (20000.0, true), (2000.0, false), (8000.0, false), (20000.0, false)];

struct Point {
    cfg: RunConfig,
    setup: Setup,
    damper: DamperKind,
    steady: CaseResult,
}

fn point(speed: f64, sfd: bool) -> Point {
    let cfg = RunConfig::default();
    let damper = if sfd { DamperKind::Sfd } else { DamperKind::None };
    let setup = Setup::for_dampers(&cfg, &[DamperKind::Sfd]).unwrap();
    let mut spec = CaseSpec::single(&cfg, &setup, speed);
    spec.damper = damper;
    spec.window = WindowSpec::study(&cfg);
    let Completion::Done(steady) = run_case(&cfg, &setup, &spec, &mut NoSink, &Interrupt::never()).unwrap()
    else {
        unreachable!()
    };
    Point { cfg, setup, damper, steady }
}

fn handover(p: &Point, speed: f64) -> CaseSpec {
    CaseSpec {
        speed_rpm: speed,
        damper: p.damper,
        start: Start::Handover(p.steady.end_state),
        transient: TransientSpec::continuation(&p.cfg, &p.setup, speed),
        window: WindowSpec::study(&p.cfg),
        continued_orbit: None,
    }
}

#[divan::bench(args = ARGS.map(|a| a), sample_count = 5, sample_size = 1)]
fn transient_and_window(b: Bencher, args: (f64, bool)) {
    let p = point(args.0, args.1);
    let spec = handover(&p, args.0);
    b.bench_local(|| black_box(run_case(&p.cfg, &p.setup, &spec, &mut NoSink, &Interrupt::never()).unwrap()));
}

#[divan::bench(args = ARGS.map(|a| a), sample_count = 5, sample_size = 1)]
fn window_only(b: Bencher, args: (f64, bool)) {
    let p = point(args.0, args.1);
    let mut spec = handover(&p, args.0);
    // no transient: the cap is the minimum, and the start is on the attractor
    spec.transient.cap_periods = 0;
    spec.transient.min_periods = 0;
    b.bench_local(|| black_box(run_case(&p.cfg, &p.setup, &spec, &mut NoSink, &Interrupt::never()).unwrap()));
}

fn shooting(p: &Point, speed: f64) -> ShootingSettings {
    let st = gear_settings(&p.cfg, &p.setup, speed);
    let mut ss = ShootingSettings::new(st.period);
    ss.integrator = st.integrator;
    ss.max_backtracks = 6;
    ss
}

#[divan::bench(args = ARGS.map(|a| a), sample_count = 5, sample_size = 1)]
fn shooting_converged(b: Bencher, args: (f64, bool)) {
    let p = point(args.0, args.1);
    let ss = shooting(&p, args.0);
    let mut m = p.setup.model(&p.cfg, args.0, p.damper).unwrap();
    b.bench_local(|| black_box(shoot_period(&mut m, 0.0, &p.steady.end_state, 1, &ss).unwrap()));
}

#[divan::bench(args = ARGS.map(|a| a), sample_count = 5, sample_size = 1)]
fn shooting_not_converged_period_3(b: Bencher, args: (f64, bool)) {
    let p = point(args.0, args.1);
    let ss = shooting(&p, args.0);
    let mut m = p.setup.model(&p.cfg, args.0, p.damper).unwrap();
    // perturbed far from the orbit: Newton for a period-3 orbit runs its iterations and fails or converges
    let mut y = p.steady.end_state;
    y[12] += 0.5;
    b.bench_local(|| black_box(shoot_period(&mut m, 0.0, &y, 3, &ss).unwrap()));
}

fn lyapunov(p: &Point, speed: f64, periods: u32) -> f64 {
    let st = gear_settings(&p.cfg, &p.setup, speed);
    let mut m = p.setup.model(&p.cfg, speed, p.damper).unwrap();
    let mut ls = LyapunovSettings::new(st.period, periods);
    ls.exponents = Some(2);
    ls.integrator = st.integrator;
    ls.settle_intervals = 300;
    let mut run = LyapunovRun::new(&mut m, 0.0, &p.steady.end_state, &ls).unwrap();
    run.advance(300 + periods, &|| false).unwrap();
    run.spectrum().max()
}

#[divan::bench(args = ARGS.map(|a| a), sample_count = 3, sample_size = 1)]
fn lyapunov_2_exponents_300_300(b: Bencher, args: (f64, bool)) {
    let p = point(args.0, args.1);
    b.bench_local(|| black_box(lyapunov(&p, args.0, 300)));
}

#[divan::bench(args = ARGS.map(|a| a), sample_count = 3, sample_size = 1)]
fn lyapunov_one_extension_600(b: Bencher, args: (f64, bool)) {
    let p = point(args.0, args.1);
    b.bench_local(|| black_box(lyapunov(&p, args.0, 600)));
}

#[divan::bench(args = ARGS.map(|a| a), sample_count = 3, sample_size = 1)]
fn whole_point_with_stability(b: Bencher, args: (f64, bool)) {
    let p = point(args.0, args.1);
    let spec = handover(&p, args.0);
    let opts = StabilityOptions::study(&p.cfg, 1.0 / p.cfg.gears.omega_n_rad_s());
    b.bench_local(|| {
        let Completion::Done(r) =
            run_case(&p.cfg, &p.setup, &spec, &mut NoSink, &Interrupt::never()).unwrap()
        else {
            unreachable!()
        };
        black_box(analyse_case(&p.cfg, &p.setup, p.damper, &r, None, &opts, &Interrupt::never()).unwrap())
    });
}

#[divan::bench(args = SPEEDS, sample_count = 5, sample_size = 1)]
fn recording_one_point(b: Bencher, speed: f64) {
    let p = point(speed, true);
    let spec = handover(&p, speed);
    // the point's group, computed once; the benchmark writes it (JSON, zstd) into memory
    let req = RecordedCase {
        cfg: &p.cfg,
        setup: &p.setup,
        place: CasePlace {
            case_id: 0,
            chain: Some(0),
            point_index: Some(1),
            direction: None,
            handover: true,
        },
        spec,
        stability: None,
        family_seed: None,
        pressure_fields: false,
    };
    let mut group = Vec::new();
    run_recorded_case(
        &req,
        Grouping::PerPoint,
        &mut |g| {
            group.extend(g);
            Ok(())
        },
        &Interrupt::never(),
    )
    .unwrap();
    let run = RunInfo { case_slots: 1, ..RunInfo::default() };
    b.bench_local(|| {
        let mut w = Writer::new(
            std::io::Cursor::new(Vec::new()),
            "bench",
            &run,
            WriterOptions::default().groups_only(),
        )
        .unwrap();
        for m in &group {
            m.write_to(&mut w).unwrap();
        }
        w.flush().unwrap();
        black_box(w.finish_into_inner().unwrap())
    });
}
