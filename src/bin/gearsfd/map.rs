//! `gearsfd map` (a stability map: studies over the values of one configuration key, optionally one shard
//! of it) and `gearsfd merge` (the shards of a map into one recording).
use crate::case_args::{ConfigArgs, command_line};
use crate::output::{print_json, print_text};
use crate::progress::Progress;
use crate::study::{at_most_once, counted, output_path, parse_grid, worker_threads};
use crate::{Outcome, Usage};
use gearsfd::case::Interrupt;
use gearsfd::config::presets;
use gearsfd::record::{MapResult, SweepResult, install_ctrl_c};
use gearsfd::results::plan::{PointOptions, Shard};
use gearsfd::sweep::map::map_plan;
use gearsfd::sweep::merge::{MergeError, MergeRequest, merge};
use gearsfd::sweep::study::{StudyRequest, run_study};
use gearsfd::vocab::{DamperKind, Direction, MotionClass};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `gearsfd map`.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// The varied key and its values: KEY=LO:HI:N (linear) or KEY=log:LO:HI:N, e.g.
    /// sfd.clearance_m=80e-6:250e-6:9 or 'supports.cage_stiffness_n_m[*]=log:1e6:1e7:5' ([*]: every entry).
    #[arg(long, value_name = "KEY=GRID")]
    pub vary: String,
    /// Speed grid LO:HI:STEP in rpm (overrides the [sweep] section).
    #[arg(long)]
    pub rpm: Option<String>,
    /// Damper variants (default: the [study] section, sfd,none).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub dampers: Option<Vec<DamperKind>>,
    /// Sweep directions.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub directions: Option<Vec<Direction>>,
    /// Output file (default recordings/map.mcap; a numeric suffix is added when the default name is taken).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing output file (or an unfinished FILE.partial).
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Continue an interrupted (FILE) or killed (FILE.partial) recording of the same map (and shard).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Run shard I of N (0 ≤ I < N): a deterministic, cost-balanced subset of the chains, per-point
    /// messages only; `gearsfd merge` computes the map from all N shards.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Worker threads (default: the available cores).
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<i64>,
    /// No Lyapunov exponents (`[study] lyapunov = "never"`: a quick map, no λ1 grid).
    #[arg(long)]
    pub no_lyapunov: bool,
    /// Run although `mesh.damping_in_backlash = false` makes the vector field discontinuous (shooting,
    /// Floquet multipliers and Lyapunov exponents may then be wrong).
    #[arg(long)]
    pub allow_discontinuous: bool,
    /// Print the results as JSON (with the /map grids).
    #[arg(long)]
    pub json: bool,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `gearsfd merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shards of one map (gearsfd map --shard I/N), all N of them.
    #[arg(required = true, num_args = 1..)]
    pub shards: Vec<PathBuf>,
    /// The merged recording.
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// Replace an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Print the results as JSON (with the /map grids).
    #[arg(long)]
    pub json: bool,
    /// No summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// The map's arguments without those of one run (`--shard`, `--out`, `--threads`, `--resume`,
/// `--force`, `--quiet`, `--json`): what reruns a shard.
fn rerun_args() -> Vec<String> {
    let with_value = ["--shard", "--out", "--threads", "--resume"];
    let flags = ["--force", "--quiet", "--json"];
    let mut out = Vec::new();
    let mut args = crate::case_args::arguments().skip_while(|a| a != "map").skip(1);
    while let Some(a) = args.next() {
        if with_value.contains(&a.as_str()) {
            args.next();
        } else if !(flags.contains(&a.as_str()) || with_value.iter().any(|f| a.starts_with(&format!("{f}="))))
        {
            out.push(a);
        }
    }
    out
}

#[derive(Serialize)]
struct Report<'a> {
    preset: Option<&'a str>,
    key: &'a str,
    values: &'a [f64],
    speeds_rpm: [f64; 3],
    speeds: usize,
    shard: Option<String>,
    chains: usize,
    points: usize,
    computed: usize,
    reused: usize,
    failed: usize,
    interrupted: bool,
    threads_used: usize,
    wall_s: f64,
    setup_s: f64,
    points_per_s_per_thread: f64,
    plan_digest: Option<&'a str>,
    recording: &'a gearsfd::produce::RecordingReport,
    sweeps: &'a [SweepResult],
    maps: &'a [MapResult],
}

pub fn main_map(a: MapArgs) -> anyhow::Result<Outcome> {
    let (mut t, preset) = a.config.load(presets::STUDY_DEFAULT)?;
    let (key, grid) = a.vary.split_once('=').ok_or_else(|| {
        Usage(format!("--vary {}: expected KEY=GRID, e.g. sfd.clearance_m=80e-6:250e-6:9", a.vary))
    })?;
    if let Some(text) = &a.rpm {
        let (lo, hi, step) = parse_grid(text)?;
        t.sweep.speed_min_rpm = lo;
        t.sweep.speed_max_rpm = hi;
        t.sweep.speed_step_rpm = step;
    }
    if a.no_lyapunov {
        t.study.lyapunov = gearsfd::config::LyapunovMode::Never;
    }
    let dampers: Vec<DamperKind> = match &a.dampers {
        Some(d) => d.clone(),
        None => t.study.dampers.clone(),
    };
    at_most_once("--dampers", "damper", &dampers)?;
    t.study.dampers = dampers.clone();
    if let Some(d) = &a.directions {
        at_most_once("--directions", "direction", d)?;
        t.study.directions = d.clone();
    }
    if !dampers.contains(&DamperKind::Sfd) {
        t.supports.damper = dampers.first().copied().unwrap_or(DamperKind::None);
    }
    let directions = t.study.directions.clone();
    crate::case_args::refuse_discontinuous(t.mesh.damping_in_backlash, a.allow_discontinuous, "map")?;
    // every value validated here, before anything is created or computed
    let (cfg, plan) = map_plan(&t, key.trim(), grid.trim(), &dampers, &directions, PointOptions::default())
        .map_err(|e| Usage(e.to_string()))?;
    let shard = a.shard.as_deref().map(Shard::parse).transpose().map_err(|e| Usage(e.to_string()))?;
    let out = output_path(
        a.resume.as_deref(),
        a.out.as_deref(),
        a.config.config.as_deref(),
        std::path::Path::new("recordings/map.mcap"),
    )?;
    let threads = worker_threads(a.threads)?;
    if a.resume.is_none() && a.shard.is_none() && !a.quiet {
        crate::case_args::announce_plan(&cfg, &plan, threads, "map");
    }
    let todo: usize = match shard {
        Some(s) => plan.shard(s).iter().map(|&c| plan.chains[c as usize].case_ids.len()).sum(),
        None => plan.cases.len(),
    };
    let interrupt = Interrupt::from_flag(install_ctrl_c()?);
    let progress = Progress::new(todo, 0, "points", a.quiet);
    let tick = || progress.tick();
    let start = std::time::Instant::now();
    let r = run_study(StudyRequest {
        cfg: &cfg,
        preset: preset.clone(),
        command_line: command_line(),
        plan: plan.clone(),
        out,
        force: a.force,
        resume: a.resume.clone(),
        shard,
        shard_args: rerun_args(),
        threads,
        on_point: &tick,
        interrupt: &interrupt,
    })?;
    progress.finish();
    let wall_s = start.elapsed().as_secs_f64();
    let axis = plan.map.as_ref().map_or((key, &[][..]), |m| (m.key.as_str(), m.values.as_slice()));
    let w = &cfg.sweep;
    let report = Report {
        preset: preset.as_deref(),
        key: axis.0,
        values: axis.1,
        speeds_rpm: [w.speed_min_rpm, w.speed_max_rpm, w.speed_step_rpm],
        speeds: plan.speeds_rpm.len(),
        shard: shard.map(|s| s.to_string()),
        chains: r.chains,
        points: r.reused + r.computed,
        computed: r.computed,
        reused: r.reused,
        failed: r.failed,
        interrupted: r.interrupted,
        threads_used: r.threads_used,
        wall_s,
        setup_s: r.setup_s,
        points_per_s_per_thread: r.computed as f64 / wall_s.max(1e-9) / r.threads_used.max(1) as f64,
        plan_digest: r.plan_digest.as_deref(),
        recording: &r.recording,
        sweeps: &r.sweeps,
        maps: &r.maps,
    };
    if !a.quiet {
        eprintln!(
            "gearsfd: {} ({} computed, {} reused, {} failed) of {} in {wall_s:.1} s on {} ({:.2} points/s per thread)",
            counted(report.points, "point"),
            r.computed,
            r.reused,
            r.failed,
            counted(r.chains, "chain"),
            counted(r.threads_used, "worker thread"),
            report.points_per_s_per_thread
        );
    }
    if a.json {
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

fn class_letter(c: MotionClass, n: Option<u32>) -> String {
    match (c, n) {
        (MotionClass::Periodic, Some(n)) if n < 10 => n.to_string(),
        (MotionClass::Periodic, _) => "P".into(),
        (MotionClass::QuasiPeriodic, _) => "Q".into(),
        (MotionClass::Chaotic, _) => "C".into(),
        (MotionClass::Unresolved, _) => "?".into(),
    }
}

/// One text row per value and direction: the motion class at each speed (period n, Q quasi-periodic,
/// C chaotic, ? unresolved, x failed), with `*` after bistable cells.
fn render_map(out: &mut String, m: &MapResult) {
    let _ = writeln!(
        out,
        "\n{} ({}), {} over {} values{}: motion class per speed {:.0}…{:.0} rpm (n = period-n, Q quasi-periodic, C chaotic, ? unresolved, x failed; * bistable)",
        m.label,
        m.damper.name(),
        m.key,
        m.values.len(),
        if m.depends_on_key { "" } else { " (does not depend on the key: one sweep, repeated)" },
        m.speeds_rpm.first().copied().unwrap_or(0.0),
        m.speeds_rpm.last().copied().unwrap_or(0.0),
    );
    for (row, value) in m.values.iter().enumerate() {
        for layer in &m.directions {
            let dir = if layer.direction == Direction::Forward { "fwd" } else { "bwd" };
            let cells: String = layer.cells[row]
                .iter()
                .enumerate()
                .map(|(s, c)| {
                    let mut t =
                        if c.failed { "x".to_string() } else { class_letter(c.motion_class, c.period_n) };
                    if m.bistable.get(row).and_then(|r| r.get(s)).copied().unwrap_or(false) {
                        t.push('*');
                    } else {
                        t.push(' ');
                    }
                    t
                })
                .collect();
            let _ = writeln!(out, "  {value:>12.5e} {dir} {cells}");
        }
    }
}

fn render(r: &Report<'_>) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "gearsfd map — preset {}, {} = {}, {} {:.0}…{:.0} rpm step {:.0}{}: {} ({} failed) in {:.1} s on {}",
        r.preset.unwrap_or("(configuration file)"),
        r.key,
        counted(r.values.len(), "value"),
        counted(r.speeds, "speed"),
        r.speeds_rpm[0],
        r.speeds_rpm[1],
        r.speeds_rpm[2],
        r.shard
            .as_ref()
            .map_or_else(String::new, |s| format!(", shard {s} ({})", counted(r.chains, "chain"))),
        counted(r.points, "point"),
        r.failed,
        r.wall_s,
        counted(r.threads_used, "thread")
    );
    let status = if r.interrupted { "interrupted" } else { "complete" };
    let _ = writeln!(out, "recording: {} ({} bytes, {status})", r.recording.path, r.recording.bytes);
    if r.interrupted {
        let _ = writeln!(out, "interrupted: no map; continue with --resume {}", r.recording.path);
    } else if r.shard.is_some() {
        let _ = writeln!(
            out,
            "a shard holds per-point messages only: gearsfd merge computes the map from all shards"
        );
    }
    for m in r.maps {
        render_map(&mut out, m);
    }
    out
}

#[derive(Serialize)]
struct MergeReport<'a> {
    shards: u32,
    points: usize,
    failed: usize,
    interrupted: bool,
    wall_s: f64,
    plan_digest: &'a str,
    recording: &'a gearsfd::produce::RecordingReport,
    sweeps: &'a [SweepResult],
    maps: &'a [MapResult],
}

pub fn main_merge(a: MergeArgs) -> anyhow::Result<Outcome> {
    let interrupt = Interrupt::from_flag(install_ctrl_c()?);
    let start = std::time::Instant::now();
    let r = match merge(MergeRequest {
        inputs: a.shards.clone(),
        out: a.out.clone(),
        force: a.force,
        command_line: command_line(),
        interrupt: &interrupt,
    }) {
        Ok(r) => r,
        Err(e @ (MergeError::OutputIsInput { .. } | MergeError::NoInputs | MergeError::Duplicate { .. })) => {
            return Err(Usage(e.to_string()).into());
        }
        Err(e) => return Err(e.into()),
    };
    let wall_s = start.elapsed().as_secs_f64();
    if !a.quiet {
        eprintln!(
            "gearsfd: merged {} shards ({} points, {} failed) into {} in {wall_s:.2} s",
            r.shards, r.points, r.failed, r.recording.path
        );
    }
    let report = MergeReport {
        shards: r.shards,
        points: r.points,
        failed: r.failed,
        interrupted: r.interrupted,
        wall_s,
        plan_digest: &r.plan_digest,
        recording: &r.recording,
        sweeps: &r.sweeps,
        maps: &r.maps,
    };
    if a.json {
        print_json(&report)?;
    } else {
        let mut out = format!(
            "gearsfd merge: {} shards, {} points ({} failed) → {} ({} bytes)\n",
            r.shards, r.points, r.failed, r.recording.path, r.recording.bytes
        );
        for m in &r.maps {
            render_map(&mut out, m);
        }
        print_text(&out)?;
    }
    Ok(if r.interrupted {
        Outcome::Interrupted
    } else if r.failed > 0 {
        Outcome::FailedPoints
    } else {
        Outcome::Complete
    })
}
