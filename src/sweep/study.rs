//! A recorded sweep or study from plan to file: the recording lifecycle, resume from an interrupted or
//! killed recording, the chains on worker threads, and the `/sweep` message of each damper variant.

use super::continuation::ChainStart;
use super::events::{Dir, EventKind, EventOptions, PointSummary, SweepEvents, refine, sweep_events};
use super::gear::{EXTRA, GearChain, GearShooter, PointMessages, point_summary};
use super::plan::Plan;
use super::schedule::run_chains;
use crate::case::stability::{Class, FamilySeed};
use crate::case::{CaseError, Interrupt, LATERAL, Setup};
use crate::config::{DamperKind, RunConfig, SweepDirectionToml};
use crate::produce::{ProduceError, Recording, RecordingReport, convert};
use crate::record::thread::ThreadError;
use crate::record::{
    AnyMessage, BifurcationEvent, BifurcationKind, BistableRange, BistableReason, CaseFailure, CaseInfo,
    CaseSummary, ClassRange, Direction, EventSource, FloquetResult, Jump, LyapunovResult, PoincareSet,
    RawMessage, Reader, RecordError, RecordMessage, RunInfo, SfdPressure, SpeedRange, StabilityChange,
    StateBlock, SweepMax, SweepResult, partial_path,
};
use std::path::{Path, PathBuf};

/// Errors of a recorded study (failed points are outcomes, not errors).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The recording could not be created or read.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A point could not be recorded.
    #[error(transparent)]
    Produce(#[from] ProduceError),
    /// The setup (SFD tables, modes) failed.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// The writer failed.
    #[error(transparent)]
    Thread(#[from] ThreadError),
    /// The file to resume does not belong to this plan.
    #[error(
        "--resume {}: {what} differs from this run's ({hint}; first difference: {first}); resume with the same configuration and flags, or start a new recording",
        path.display()
    )]
    ResumeMismatch {
        /// The file.
        path: PathBuf,
        /// What differs.
        what: &'static str,
        /// How to fix it.
        hint: &'static str,
        /// The first differing line, file vs this run.
        first: String,
    },
    /// Neither the file nor its `.partial` exists.
    #[error("--resume {}: neither the file nor {} exists", path.display(), partial_path(path).display())]
    ResumeMissing {
        /// The file.
        path: PathBuf,
    },
    /// A file operation of the resume failed.
    #[error("--resume {}: {source}", path.display())]
    ResumeIo {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// A recorded study to run.
pub struct StudyRequest<'a> {
    /// Configuration.
    pub cfg: &'a RunConfig,
    /// Preset name, if the configuration came from one.
    pub preset: Option<String>,
    /// The command line (recorded).
    pub command_line: String,
    /// The plan.
    pub plan: Plan,
    /// Output file.
    pub out: PathBuf,
    /// Replace an existing output.
    pub force: bool,
    /// Resume this recording (FILE or FILE.partial).
    pub resume: Option<PathBuf>,
    /// Worker threads.
    pub threads: usize,
    /// Called after each finished point.
    pub on_point: &'a (dyn Fn() + Sync),
    /// Interrupt flag.
    pub interrupt: &'a Interrupt,
}

impl std::fmt::Debug for StudyRequest<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StudyRequest")
            .field("out", &self.out)
            .field("threads", &self.threads)
            .finish_non_exhaustive()
    }
}

/// What a recorded study produced.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyResult {
    /// The recording.
    pub recording: RecordingReport,
    /// Sweep-level results per damper variant (empty when interrupted).
    pub sweeps: Vec<SweepResult>,
    /// Points copied from the resumed file.
    pub reused: usize,
    /// Points computed.
    pub computed: usize,
    /// Failed points.
    pub failed: usize,
    /// Interrupted by the user.
    pub interrupted: bool,
    /// Worker threads that ran chains.
    pub threads_used: usize,
    /// Time spent building the dampers (s).
    pub setup_s: f64,
}

/// Decode one stored message into its typed form.
fn typed(raw: &RawMessage) -> Result<Option<AnyMessage>, RecordError> {
    use crate::record::reader::decode;
    Ok(Some(match raw.topic.as_str() {
        t if t == CaseInfo::TOPIC => AnyMessage::Case(decode(raw)?),
        t if t == StateBlock::TOPIC => AnyMessage::State(decode(raw)?),
        t if t == PoincareSet::TOPIC => AnyMessage::Poincare(decode(raw)?),
        t if t == SfdPressure::TOPIC => AnyMessage::Pressure(decode(raw)?),
        t if t == FloquetResult::TOPIC => AnyMessage::Floquet(decode(raw)?),
        t if t == LyapunovResult::TOPIC => AnyMessage::Lyapunov(decode(raw)?),
        t if t == CaseSummary::TOPIC => AnyMessage::Summary(decode(raw)?),
        t if t == CaseFailure::TOPIC => AnyMessage::Failure(decode(raw)?),
        _ => return Ok(None),
    }))
}

/// The complete points of `reader` for `plan`: per chain the longest prefix of finished points (each with
/// its `/case` and a `/summary` or `/failure`), the chain's start after it (hand-over state and family
/// replayed as the run did), their summaries, and their raw messages per case in file order.
#[allow(clippy::type_complexity)]
pub fn complete_points(
    reader: &Reader,
    plan: &Plan,
) -> Result<(Vec<ChainStart>, Vec<Vec<PointSummary>>, Vec<Vec<RawMessage>>), RecordError> {
    let n = plan.cases.len();
    let mut per_case: Vec<Vec<RawMessage>> = vec![Vec::new(); n];
    for m in reader.all_messages() {
        if let Some(id) = m.case_id
            && (id as usize) < n
        {
            per_case[id as usize].push(m.clone());
        }
    }
    let mut starts = Vec::new();
    let mut summaries = Vec::new();
    let mut copied = Vec::new();
    for chain in &plan.chains {
        let mut start = ChainStart::default();
        let mut points = Vec::new();
        for (index, &id) in chain.case_ids.iter().enumerate() {
            let raws = &per_case[id as usize];
            let group: Vec<AnyMessage> =
                raws.iter().filter_map(|r| typed(r).transpose()).collect::<Result<_, _>>()?;
            let m = PointMessages::of(&group);
            let finished = m.case.is_some() && (m.summary.is_some() || m.failed);
            let Some(p) = finished.then(|| point_summary(&m)).flatten() else { break };
            if let Some(s) = m.summary.and_then(|s| s.end_state) {
                start.state = Some(s.to_vec());
                start.family = p.family.as_ref().map(|f| FamilySeed { ..f.seed.clone() });
            }
            start.first = index + 1;
            points.push(p);
            copied.push(raws.clone());
        }
        starts.push(start);
        summaries.push(points);
    }
    Ok((starts, summaries, copied))
}

fn direction(d: Dir) -> Direction {
    match d {
        Dir::Forward => Direction::Forward,
        Dir::Backward => Direction::Backward,
    }
}

/// The `/sweep` message of one damper variant from its forward and backward points.
pub fn sweep_message(
    plan: &Plan,
    damper: DamperKind,
    fwd: Option<&[PointSummary]>,
    bwd: Option<&[PointSummary]>,
    ev: &SweepEvents,
) -> SweepResult {
    let ids = |d: SweepDirectionToml| {
        plan.chains
            .iter()
            .find(|c| c.damper == damper && c.direction == d)
            .map(|c| {
                // case id per speed of the grid, increasing
                let mut v: Vec<(f64, u32)> =
                    c.case_ids.iter().map(|&id| (plan.cases[id as usize].speed_rpm, id)).collect();
                v.sort_by(|a, b| a.0.total_cmp(&b.0));
                v.into_iter().map(|x| x.1).collect()
            })
            .unwrap_or_default()
    };
    let failed: Vec<u32> = fwd.into_iter().chain(bwd).flatten().filter(|p| p.failed).map(|p| p.id).collect();
    let class = |c: Class| convert::motion_class(c);
    let names: Vec<String> = LATERAL.iter().chain(EXTRA.iter()).map(|s| (*s).to_string()).collect();
    SweepResult {
        damper: convert::damper(damper),
        label: convert::label(damper).to_string(),
        speeds_rpm: plan.speeds_rpm.clone(),
        forward_case_ids: ids(SweepDirectionToml::Forward),
        backward_case_ids: ids(SweepDirectionToml::Backward),
        failed_case_ids: failed,
        class_ranges: ev
            .class_ranges
            .iter()
            .map(|r| ClassRange {
                direction: direction(r.range.dir),
                class: class(r.class),
                period_n: r.period_n,
                lo_rpm: r.range.lo,
                hi_rpm: r.range.hi,
            })
            .collect(),
        chaotic_ranges: ev
            .chaotic_ranges
            .iter()
            .map(|r| SpeedRange { direction: direction(r.dir), lo_rpm: r.lo, hi_rpm: r.hi })
            .collect(),
        bistable_ranges: ev
            .bistable_ranges
            .iter()
            .map(|b| BistableRange {
                lo_rpm: b.lo,
                hi_rpm: b.hi,
                reason: match b.reason {
                    super::events::Differ::Class => BistableReason::Class,
                    super::events::Differ::Period => BistableReason::Period,
                    super::events::Differ::Orbit => BistableReason::Orbit,
                    super::events::Differ::Amplitude => BistableReason::Amplitude,
                },
            })
            .collect(),
        jumps: ev
            .jumps
            .iter()
            .map(|j| Jump {
                direction: direction(j.dir),
                from_rpm: j.from,
                to_rpm: j.to,
                coordinate: LATERAL.get(j.coordinate).copied().unwrap_or("?").to_string(),
                from_ppv_um: j.from_ppv,
                to_ppv_um: j.to_ppv,
            })
            .collect(),
        bifurcation_events: ev
            .events
            .iter()
            .map(|e| BifurcationEvent {
                direction: direction(e.dir),
                speed_lo_rpm: e.lo,
                speed_hi_rpm: e.hi,
                bifurcation: match e.kind {
                    EventKind::SaddleNode => BifurcationKind::SaddleNode,
                    EventKind::PeriodDoubling => BifurcationKind::PeriodDoubling,
                    EventKind::NeimarkSacker => BifurcationKind::NeimarkSacker,
                },
                change: if e.loss { StabilityChange::Loss } else { StabilityChange::Gain },
                source: if e.family_lost { EventSource::FamilyLost } else { EventSource::StabilityChange },
                critical_multiplier: [e.critical.0, e.critical.1],
                refined_speed_rpm: e.refined.map(|r| r.0),
                refined_multiplier: e.refined.map(|r| [r.1.0, r.1.1]),
            })
            .collect(),
        maxima: ev
            .maxima
            .iter()
            .map(|m| SweepMax {
                quantity: names.get(m.quantity).cloned().unwrap_or_default(),
                direction: direction(m.dir),
                speed_rpm: m.param,
                value: m.value,
            })
            .collect(),
    }
}

/// The event options of `cfg`'s `[study]` section.
pub fn event_options(cfg: &RunConfig) -> EventOptions {
    EventOptions {
        bistable_tolerance: cfg.study.bistable_tolerance,
        bistable_ppv_tolerance: cfg.study.bistable_ppv_tolerance,
        ..EventOptions::default()
    }
}

/// The `/sweep` messages of all damper variants of `plan` from the chains' points (plan order), refined
/// along the families with the model when `refine` is given.
pub fn sweep_messages(
    cfg: &RunConfig,
    plan: &Plan,
    chains: &[Vec<PointSummary>],
    refine_with: Option<&Setup>,
) -> Result<Vec<SweepResult>, CaseError> {
    let o = event_options(cfg);
    let mut out = Vec::new();
    for &damper in &plan.dampers {
        let pts = |d: SweepDirectionToml| {
            plan.chains
                .iter()
                .position(|c| c.damper == damper && c.direction == d)
                .map(|i| chains[i].as_slice())
        };
        let (f, b) = (pts(SweepDirectionToml::Forward), pts(SweepDirectionToml::Backward));
        let mut ev = sweep_events(f, b, &o);
        if let Some(setup) = refine_with {
            let opts = GearChain::options(cfg, plan, plan.speeds_rpm[0]);
            let mut shooter = GearShooter { cfg, setup, damper, opts: &opts };
            refine(&mut ev, f, b, &mut shooter, cfg.study.refine_tolerance_rpm)?;
        }
        out.push(sweep_message(plan, damper, f, b, &ev));
    }
    Ok(out)
}

fn aside(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".resume-source");
    PathBuf::from(name)
}

/// Run a recorded study (or sweep): create the file (or resume one), fsync its header, build the setup,
/// copy reused points, run the chains, write the `/sweep` messages, finish.
pub fn run_study(req: StudyRequest<'_>) -> Result<StudyResult, StudyError> {
    let cfg = req.cfg;
    let plan = &req.plan;
    let run = RunInfo {
        command_line: req.command_line.clone(),
        config_toml: cfg.to_toml(),
        preset: req.preset.clone(),
        plan_json: Some(plan.to_json()),
        case_slots: plan.cases.len() as u64,
    };
    // Resume: read the source, check it is this plan, move it aside.
    let mut source: Option<(PathBuf, Reader)> = None;
    if let Some(path) = &req.resume {
        let from = if path.exists() {
            path.clone()
        } else if partial_path(path).exists() {
            partial_path(path)
        } else {
            return Err(StudyError::ResumeMissing { path: path.clone() });
        };
        let reader = Reader::open(&from)?;
        let meta = reader.metadata().ok_or(StudyError::ResumeMismatch {
            path: path.clone(),
            what: "its metadata (cut before it)",
            hint: "nothing to resume",
            first: String::new(),
        })?;
        let first_difference = |a: &str, b: &str| {
            a.lines()
                .zip(b.lines())
                .find(|(x, y)| x != y)
                .map_or_else(|| "(one is longer)".to_string(), |(x, y)| format!("{x:?} vs {y:?}"))
        };
        if meta.config_toml != run.config_toml {
            return Err(StudyError::ResumeMismatch {
                path: path.clone(),
                what: "the configuration",
                hint: "same --config or --preset and --rpm",
                first: first_difference(&meta.config_toml, &run.config_toml),
            });
        }
        let (pa, pb) =
            (meta.plan_json.clone().unwrap_or_default(), run.plan_json.clone().unwrap_or_default());
        if pa != pb {
            let at = pa.bytes().zip(pb.bytes()).position(|(x, y)| x != y).unwrap_or(0);
            return Err(StudyError::ResumeMismatch {
                path: path.clone(),
                what: "the plan",
                hint: "same speeds, dampers, directions and per-speed flags",
                first: format!(
                    "{:?} vs {:?}",
                    &pa[at..(at + 60).min(pa.len())],
                    &pb[at..(at + 60).min(pb.len())]
                ),
            });
        }
        let moved = aside(&from);
        std::fs::rename(&from, &moved)
            .map_err(|source| StudyError::ResumeIo { path: from.clone(), source })?;
        source = Some((moved, reader));
    }
    let rec = Recording::start(&req.out, &run, req.force, req.interrupt)?;
    let start = std::time::Instant::now();
    let setup = Setup::for_dampers(cfg, &plan.dampers)?;
    let setup_s = start.elapsed().as_secs_f64();
    let (starts, reused, copied) = match &source {
        Some((_, reader)) => complete_points(reader, plan)?,
        None => {
            (vec![ChainStart::default(); plan.chains.len()], vec![Vec::new(); plan.chains.len()], Vec::new())
        }
    };
    let n_reused = copied.len();
    for raws in copied {
        let group = raws
            .into_iter()
            .map(|r| AnyMessage::Raw {
                topic: r.topic,
                log_time_ns: r.log_time_ns,
                case_id: r.case_id,
                data: r.data,
            })
            .collect();
        rec.emit(group).map_err(ProduceError::from)?;
    }
    let emit = |g: Vec<AnyMessage>| rec.emit(g);
    let outcome =
        run_chains(cfg, &setup, plan, starts, reused, &emit, req.on_point, req.threads, req.interrupt);
    let outcome = match outcome {
        Ok(o) => o,
        // A stopped writer's own error (e.g. a full disk) is the one to report.
        Err(ProduceError::Recording(_)) => {
            return Err(match rec.finish() {
                Err(e) => StudyError::Thread(e),
                Ok(_) => StudyError::Produce(ProduceError::Recording(crate::record::thread::WriterStopped)),
            });
        }
        Err(e) => {
            drop(rec.finish());
            return Err(e.into());
        }
    };
    let total: usize = outcome.chains.iter().map(Vec::len).sum();
    let failed = outcome.chains.iter().flatten().filter(|p| p.failed).count();
    let sweeps = if outcome.interrupted {
        Vec::new()
    } else {
        let sweeps = sweep_messages(cfg, plan, &outcome.chains, cfg.study.refine.then_some(&setup))?;
        for s in &sweeps {
            rec.emit(vec![AnyMessage::Sweep(s.clone())]).map_err(ProduceError::from)?;
        }
        sweeps
    };
    let recording = rec.finish()?;
    if let Some((moved, _)) = source {
        std::fs::remove_file(&moved)
            .map_err(|source| StudyError::ResumeIo { path: moved.clone(), source })?;
    }
    Ok(StudyResult {
        recording,
        sweeps,
        reused: n_reused,
        computed: total - n_reused,
        failed,
        interrupted: outcome.interrupted,
        threads_used: outcome.threads_used,
        setup_s,
    })
}
