//! `gearsfd study` and `gearsfd sweep`: forward and backward speed sweeps by continuation, recorded, with
//! the seed's conclusions printed as measured numbers.
use crate::case_args::{ConfigArgs, command_line};
use crate::output::{print_json, print_text};
use crate::progress::Progress;
use crate::{Outcome, Usage};
use gearsfd::case::Interrupt;
use gearsfd::config::{MAX_SWEEP_SPEEDS, RunConfig, fmt_value, presets};
use gearsfd::record::recording_path;
use gearsfd::record::{BifurcationKind, SweepResult, install_ctrl_c};
use gearsfd::results::plan::{Plan, PlanKind, PointOptions};
use gearsfd::sweep::study::{StudyRequest, run_study};
use gearsfd::vocab::{DamperKind, Direction, MotionClass};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Options shared by `study` and `sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Speed grid LO:HI:STEP in rpm (overrides the [sweep] section).
    #[arg(long)]
    pub rpm: Option<String>,
    /// Sweep directions.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub directions: Option<Vec<Direction>>,
    /// Output file (default recordings/study.mcap or recordings/sweep.mcap; a numeric suffix is added
    /// when the default name is taken).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing output file (or an unfinished FILE.partial).
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Continue an interrupted (FILE) or killed (FILE.partial) recording of the same configuration and plan.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Worker threads (default: the available cores).
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<i64>,
    /// No Lyapunov exponents (`[study] lyapunov = "never"`: a quick diagram).
    #[arg(long)]
    pub no_lyapunov: bool,
    /// Run although `mesh.damping_in_backlash = false` makes the vector field discontinuous (shooting,
    /// Floquet multipliers and Lyapunov exponents may then be wrong).
    #[arg(long)]
    pub allow_discontinuous: bool,
    /// Speeds (rpm, comma-separated) with all 16 Lyapunov exponents (λmin as well as λ1).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub full_spectrum_at: Vec<f64>,
    /// Speeds (rpm) with film pressure fields recorded.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub pressure_at: Vec<f64>,
    /// Speeds (rpm) whose recorded history is long (`--history-periods`), e.g. for the data-driven λ1.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub history_at: Vec<f64>,
    /// Periods of the long histories of `--history-at`.
    #[arg(long, default_value_t = 2000, allow_negative_numbers = true)]
    pub history_periods: i64,
    /// Speeds (rpm) re-run with twice the RK4 steps; the change of PPV, class and λ1 is reported.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub check_convergence: Vec<f64>,
    /// Locate each bifurcation event by bisection along the continued orbit family.
    #[arg(long)]
    pub refine: bool,
    /// Print the results as JSON.
    #[arg(long)]
    pub json: bool,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `gearsfd study`.
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Damper variants side by side (default: the [study] section, sfd,none).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub dampers: Option<Vec<DamperKind>>,
}

/// Arguments of `gearsfd sweep`.
#[derive(Debug, clap::Args)]
pub struct OneSweepArgs {
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Damper variant.
    #[arg(long, value_enum, default_value = "sfd")]
    pub damper: DamperKind,
}

/// The longest history `--history-periods` may ask for.
const MAX_HISTORY_PERIODS: u32 = 100_000;

pub fn parse_grid(text: &str) -> Result<(f64, f64, f64), Usage> {
    let bad = || {
        Usage(format!(
            "--rpm {text}: expected LO:HI:STEP in rpm, e.g. 2000:20000:200, with 0 < LO ≤ HI ≤ 1e6 and STEP > 0"
        ))
    };
    let v: Vec<f64> =
        text.split(':').map(|s| s.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| bad())?;
    match v[..] {
        [lo, hi, step]
            if lo.is_finite()
                && hi.is_finite()
                && step.is_finite()
                && lo > 0.0
                && hi >= lo
                && hi <= 1e6
                && step > 0.0 =>
        {
            let speeds = ((hi - lo) / step).floor() + 1.0;
            if speeds > MAX_SWEEP_SPEEDS {
                return Err(Usage(format!(
                    "--rpm {text}: {} speeds; at most {MAX_SWEEP_SPEEDS}: use a larger STEP",
                    fmt_value(speeds)
                )));
            }
            Ok((lo, hi, step))
        }
        _ => Err(bad()),
    }
}

#[derive(Serialize)]
struct Report<'a> {
    /// The subcommand that ran (`study` or `sweep`), for the printed header.
    #[serde(skip)]
    command: &'static str,
    preset: Option<&'a str>,
    speeds_rpm: [f64; 3],
    speeds: usize,
    points: usize,
    computed: usize,
    reused: usize,
    failed: usize,
    interrupted: bool,
    threads_used: usize,
    wall_s: f64,
    setup_s: f64,
    recording: &'a gearsfd::produce::RecordingReport,
    dampers: &'a [SweepResult],
    convergence: &'a [Convergence],
}

/// The change of a point's results with twice the RK4 steps.
#[derive(Debug, Serialize)]
pub struct Convergence {
    damper: DamperKind,
    speed_rpm: f64,
    steps_per_period: [u32; 2],
    max_ppv_change: f64,
    class: [String; 2],
    lambda_1_s: [Option<f64>; 2],
}

/// The recording to write: the `--resume` file, else `--out` (or `default` with a numeric suffix when
/// taken); never the configuration file.
pub fn output_path(
    resume: Option<&std::path::Path>,
    out: Option<&std::path::Path>,
    config: Option<&std::path::Path>,
    default: &std::path::Path,
) -> Result<PathBuf, Usage> {
    let out = match (resume, out) {
        // a resumed recording is finished where it is; an --out elsewhere would be ignored
        (Some(r), Some(o)) if recording_path(r) != recording_path(o) => {
            return Err(Usage(format!(
                "--resume {} --out {}: a resumed recording is completed in place; drop --out (or give the same file)",
                r.display(),
                o.display()
            )));
        }
        (Some(r), _) => r.to_path_buf(),
        (None, out) => gearsfd::produce::Recording::choose_path(out, default),
    };
    if let Some(config) = config
        && (out.canonicalize().ok() == config.canonicalize().ok() && out.exists() || out == config)
    {
        let (flag, advice) = match resume {
            Some(_) => ("--resume", "resume the recording, not the configuration file"),
            None => ("--out", "choose another output"),
        };
        return Err(Usage(format!("{flag} {}: that is the configuration file; {advice}", out.display())));
    }
    Ok(out)
}

/// `--threads`, default the available parallelism; 1…1024.
pub fn worker_threads(threads: Option<i64>) -> Result<usize, Usage> {
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get() as i64));
    if !(1..=1024).contains(&threads) {
        return Err(Usage(format!("--threads = {threads}: must be in 1…1024")));
    }
    Ok(threads as usize)
}

fn run(mode: PlanKind, s: &SweepArgs, dampers: Vec<DamperKind>) -> anyhow::Result<Outcome> {
    let default_preset = if mode == PlanKind::Study { presets::STUDY_DEFAULT } else { "default" };
    let (mut t, preset) = s.config.load(default_preset)?;
    if let Some(text) = &s.rpm {
        let (lo, hi, step) = parse_grid(text)?;
        t.sweep.speed_min_rpm = lo;
        t.sweep.speed_max_rpm = hi;
        t.sweep.speed_step_rpm = step;
    }
    if s.no_lyapunov {
        t.study.lyapunov = gearsfd::config::LyapunovMode::Never;
    }
    if s.refine {
        t.study.refine = true;
    }
    if mode == PlanKind::Study {
        t.study.dampers = dampers.clone();
    }
    if let Some(d) = &s.directions {
        at_most_once("--directions", "direction", d)?;
        t.study.directions = d.clone();
    }
    // the configuration that will run: the film's static check only when a chain uses the film
    if !dampers.contains(&DamperKind::Sfd) {
        t.supports.damper = dampers.first().copied().unwrap_or(DamperKind::None);
    }
    crate::case_args::refuse_discontinuous(
        t.mesh.damping_in_backlash,
        s.allow_discontinuous,
        if mode == PlanKind::Study { "study" } else { "sweep" },
    )?;
    let cfg = s.config.validate(t)?;
    // every damper variant that will run gets its own cross-field check (the film's static load)
    for d in &dampers {
        cfg.check_damper(*d).map_err(anyhow::Error::new).map_err(|e| match &s.config.config {
            Some(p) => e.context(format!("in {}", p.display())),
            None => e,
        })?;
    }
    if !(1..=i64::from(MAX_HISTORY_PERIODS)).contains(&s.history_periods) {
        return Err(Usage(format!(
            "--history-periods = {}: must be in 1…{MAX_HISTORY_PERIODS}",
            s.history_periods
        ))
        .into());
    }
    let points = PointOptions {
        history_at_rpm: s.history_at.clone(),
        history_periods: s.history_periods as u32,
        full_spectrum_at_rpm: s.full_spectrum_at.clone(),
        pressure_at_rpm: s.pressure_at.clone(),
        check_convergence_at_rpm: s.check_convergence.clone(),
    };
    let plan = Plan::new(mode, &cfg, &dampers, &cfg.study.directions.clone(), points)
        .map_err(|e| Usage(e.to_string()))?;
    let default = PathBuf::from(if mode == PlanKind::Study {
        "recordings/study.mcap"
    } else {
        "recordings/sweep.mcap"
    });
    let out = output_path(s.resume.as_deref(), s.out.as_deref(), s.config.config.as_deref(), &default)?;
    let threads = worker_threads(s.threads)?;
    if s.resume.is_none() && !s.quiet {
        crate::case_args::announce_plan(
            &cfg,
            &plan,
            threads,
            if mode == PlanKind::Study { "study" } else { "sweep" },
        );
    }
    let interrupt = Interrupt::from_flag(install_ctrl_c()?);
    let progress = Progress::new(plan.cases.len(), 0, "points", s.quiet);
    let tick = || progress.tick();
    let start = std::time::Instant::now();
    let req = StudyRequest {
        cfg: &cfg,
        preset: preset.clone(),
        command_line: command_line(),
        plan: plan.clone(),
        out,
        force: s.force,
        resume: s.resume.clone(),
        shard: None,
        shard_args: Vec::new(),
        threads,
        on_point: &tick,
        interrupt: &interrupt,
    };
    let r = run_study(req)?;
    progress.finish();
    let wall_s = start.elapsed().as_secs_f64();
    let convergence = if r.interrupted { Vec::new() } else { check_convergence(&cfg, &plan, &dampers)? };
    let w = &cfg.sweep;
    let report = Report {
        preset: preset.as_deref(),
        speeds_rpm: [w.speed_min_rpm, w.speed_max_rpm, w.speed_step_rpm],
        command: if mode == PlanKind::Sweep { "sweep" } else { "study" },
        speeds: plan.speeds_rpm.len(),
        points: r.reused + r.computed,
        computed: r.computed,
        reused: r.reused,
        failed: r.failed,
        interrupted: r.interrupted,
        threads_used: r.threads_used,
        wall_s,
        setup_s: r.setup_s,
        recording: &r.recording,
        dampers: &r.sweeps,
        convergence: &convergence,
    };
    if !s.quiet {
        eprintln!(
            "gearsfd: {} ({} computed, {} reused, {} failed) in {wall_s:.1} s on {}; writer busy {:.2} s",
            counted(report.points, "point"),
            r.computed,
            r.reused,
            r.failed,
            counted(r.threads_used, "worker thread"),
            r.recording.writer_busy_s
        );
    }
    if s.json {
        print_json(&report)?;
    } else {
        print_text(&render(&report))?;
    }
    Ok(if r.interrupted {
        Outcome::Interrupted
    } else if r.failed > 0 {
        Outcome::FailedPoints
    } else {
        Outcome::Complete
    })
}

/// Re-run the listed speeds from the configured start with the default and with twice the RK4 steps.
fn check_convergence(
    cfg: &RunConfig,
    plan: &Plan,
    dampers: &[DamperKind],
) -> anyhow::Result<Vec<Convergence>> {
    use gearsfd::case::stability::{StabilityOptions, analyse_case};
    use gearsfd::case::{CaseSpec, Completion, NoSink, Setup, run_case};
    let mut out = Vec::new();
    if plan.points.check_convergence_at_rpm.is_empty() {
        return Ok(out);
    }
    let setup = Setup::for_dampers(cfg, dampers)?;
    for &damper in dampers {
        for &speed in &plan.points.check_convergence_at_rpm {
            let n = setup.rk4_steps_per_period(cfg, speed);
            let mut results = Vec::new();
            for steps in [n, 2 * n] {
                let mut c = cfg.clone();
                c.integrator.steps_per_period = Some(steps);
                let mut spec = CaseSpec::single(&c, &setup, speed);
                spec.damper = damper;
                spec.window = gearsfd::case::WindowSpec::study(&c);
                let never = Interrupt::never();
                let Completion::Done(r) = run_case(&c, &setup, &spec, &mut NoSink, &never)? else {
                    anyhow::bail!("interrupted")
                };
                let opts = StabilityOptions::study(&c, 1.0 / c.gears.omega_n_rad_s());
                let Completion::Done(p) = analyse_case(&c, &setup, damper, &r, None, &opts, &never)? else {
                    anyhow::bail!("interrupted")
                };
                let lambda = p.lyapunov.as_ref().map(|l| l.leading().0 * c.gears.omega_n_rad_s());
                results.push((r.summary.ppv_um.clone(), p.motion.class.verdict_name().to_string(), lambda));
            }
            let max_ppv_change = results[0]
                .0
                .iter()
                .map(|(k, a)| (results[1].0[k] - a).abs() / a.abs().max(f64::MIN_POSITIVE))
                .fold(0.0, f64::max);
            out.push(Convergence {
                damper,
                speed_rpm: speed,
                steps_per_period: [n, 2 * n],
                max_ppv_change,
                class: [results[0].1.clone(), results[1].1.clone()],
                lambda_1_s: [results[0].2, results[1].2],
            });
        }
    }
    Ok(out)
}

fn class_name(c: MotionClass, n: Option<u32>) -> String {
    match (c, n) {
        (MotionClass::Periodic, Some(n)) => format!("period-{n}"),
        (MotionClass::Periodic, None) => "periodic".into(),
        (MotionClass::QuasiPeriodic, _) => "quasi-periodic".into(),
        (MotionClass::Chaotic, _) => "chaotic".into(),
        (MotionClass::Unresolved, _) => "unresolved".into(),
    }
}

fn cells(s: &SweepResult) -> Vec<(String, Vec<String>)> {
    let mut rows = Vec::new();
    for d in [Direction::Forward, Direction::Backward] {
        let lines: Vec<String> = s
            .class_ranges
            .iter()
            .filter(|r| r.direction == d)
            .map(|r| format!("{} {:.0}–{:.0}", class_name(r.class, r.period_n), r.lo_rpm, r.hi_rpm))
            .collect();
        rows.push((format!("motion ({})", d.short()), lines));
    }
    let or_none = |v: Vec<String>| if v.is_empty() { vec!["none".to_string()] } else { v };
    rows.push((
        "chaotic ranges".into(),
        or_none(
            s.chaotic_ranges
                .iter()
                .map(|r| format!("{} {:.0}–{:.0}", r.direction.short(), r.lo_rpm, r.hi_rpm))
                .collect(),
        ),
    ));
    rows.push((
        "bistable ranges".into(),
        or_none(
            s.bistable_ranges
                .iter()
                .map(|r| format!("{:.0}–{:.0} ({:?})", r.lo_rpm, r.hi_rpm, r.reason).to_lowercase())
                .collect(),
        ),
    ));
    for (kind, name) in [
        (BifurcationKind::SaddleNode, "saddle-node"),
        (BifurcationKind::PeriodDoubling, "period doubling"),
        (BifurcationKind::NeimarkSacker, "Neimark–Sacker"),
    ] {
        let v: Vec<String> = s
            .bifurcation_events
            .iter()
            .filter(|e| e.bifurcation == kind)
            .map(|e| {
                let at = e.refined_speed_rpm.map_or_else(
                    || format!("{:.0}–{:.0}", e.speed_lo_rpm, e.speed_hi_rpm),
                    |r| format!("{r:.1}"),
                );
                format!("{} {at} {:?}", e.direction.short(), e.change).to_lowercase()
            })
            .collect();
        rows.push((format!("{name} events"), or_none(v)));
    }
    rows.push((
        "jumps".into(),
        or_none(
            s.jumps
                .iter()
                .map(|j| {
                    format!("{} {:.0}→{:.0} {}", j.direction.short(), j.from_rpm, j.to_rpm, j.coordinate)
                })
                .collect(),
        ),
    ));
    for q in ["x1_m", "y1_m", "x2_m", "y2_m", "support_1", "support_2"] {
        let v: Vec<String> = s
            .maxima
            .iter()
            .filter(|m| m.quantity == q)
            .map(|m| {
                let unit = if q.starts_with("support") { "N" } else { "µm" };
                format!("{} {:.3} {unit} at {:.0}", m.direction.short(), m.value, m.speed_rpm)
            })
            .collect();
        let label = if q.starts_with("support") { format!("max |F| {q}") } else { format!("max PPV {q}") };
        rows.push((label, or_none(v)));
    }
    rows.push(("failed points".into(), vec![s.failed_case_ids.len().to_string()]));
    rows
}

/// A list flag whose entries must be distinct (`--dampers none,none` is a usage error naming the flag).
pub fn at_most_once<T: Ord + Copy>(flag: &str, what: &str, list: &[T]) -> Result<(), Usage> {
    let mut unique = list.to_vec();
    unique.sort();
    unique.dedup();
    if unique.len() == list.len() { Ok(()) } else { Err(Usage(format!("{flag}: each {what} at most once"))) }
}

/// `1 speed`, `2 speeds`.
pub fn counted(n: usize, noun: &str) -> String {
    if n == 1 { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

fn render(r: &Report<'_>) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "gearsfd {} — preset {}, {} {:.0}…{:.0} rpm step {:.0}: {} ({} failed) in {:.1} s on {}",
        r.command,
        r.preset.unwrap_or("(configuration file)"),
        counted(r.speeds, "speed"),
        r.speeds_rpm[0],
        r.speeds_rpm[1],
        r.speeds_rpm[2],
        counted(r.points, "point"),
        r.failed,
        r.wall_s,
        counted(r.threads_used, "thread")
    );
    let status = if r.interrupted { "interrupted" } else { "complete" };
    let _ = writeln!(out, "recording: {} ({} bytes, {status})\n", r.recording.path, r.recording.bytes);
    if r.interrupted {
        let _ =
            writeln!(out, "interrupted: no sweep-level results; continue with --resume {}", r.recording.path);
        return out;
    }
    let columns: Vec<Vec<(String, Vec<String>)>> = r.dampers.iter().map(cells).collect();
    let width = 34;
    let _ = write!(out, "{:<24}", "");
    for s in r.dampers {
        let _ = write!(out, "{:<width$}", s.label);
    }
    let _ = writeln!(out);
    if let Some(first) = columns.first() {
        for (row, (label, _)) in first.iter().enumerate() {
            let height = columns.iter().map(|c| c[row].1.len()).max().unwrap_or(1).max(1);
            for line in 0..height {
                let _ = write!(out, "{:<24}", if line == 0 { label.as_str() } else { "" });
                for c in &columns {
                    let _ = write!(out, "{:<width$}", c[row].1.get(line).map_or("", String::as_str));
                }
                let _ = writeln!(out);
            }
        }
    }
    for c in r.convergence {
        let _ = writeln!(
            out,
            "\nconvergence {:?} {:.0} rpm: {} → {} steps per period: PPV changes ≤ {:.2e}, class {} → {}, λ1 {:?} → {:?} 1/s",
            c.damper,
            c.speed_rpm,
            c.steps_per_period[0],
            c.steps_per_period[1],
            c.max_ppv_change,
            c.class[0],
            c.class[1],
            c.lambda_1_s[0],
            c.lambda_1_s[1]
        );
    }
    out
}

pub fn main_study(a: StudyArgs) -> anyhow::Result<Outcome> {
    let (t, _) = a.sweep.config.load(presets::STUDY_DEFAULT)?;
    let dampers: Vec<DamperKind> = match &a.dampers {
        Some(d) => d.clone(),
        None => t.study.dampers.clone(),
    };
    at_most_once("--dampers", "damper", &dampers)?;
    run(PlanKind::Study, &a.sweep, dampers)
}

pub fn main_sweep(a: OneSweepArgs) -> anyhow::Result<Outcome> {
    run(PlanKind::Sweep, &a.sweep, vec![a.damper])
}
