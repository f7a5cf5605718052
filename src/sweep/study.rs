//! A recorded sweep, study or map from plan to file: the recording lifecycle, resume from an interrupted
//! or killed recording, the chains (of one shard) on worker threads, and the plan-level results
//! ([`plan_results`]: the `/sweep` message of each damper variant — of each (value, damper) in a map — and
//! a map's `/map` messages), which `gearsfd merge` computes with the same function.

use super::continuation::ChainStart;
use super::gear::{GearChain, GearShooter};
use super::map::{ChainConfigs, MapError};
use super::refine::refine;
use super::schedule::{ChainEnv, run_chains};
use crate::case::{CaseError, Interrupt, Setup};
use crate::config::RunConfig;
use crate::produce::{ProduceError, Recording, RecordingReport};
use crate::record::thread::ThreadError;
use crate::record::{
    AnyMessage, CaseFailure, CaseInfo, CaseSummary, FloquetResult, LyapunovResult, MapResult, PoincareSet,
    RawMessage, Reader, RecordError, RecordMessage, RunInfo, SfdPressure, StateBlock, SweepResult,
    partial_path, recording_path, resume_partial_path,
};
use crate::results::messages::{map_messages, twins_message};
use crate::results::plan::{Plan, PlanKind, Shard, ShardInfo, plan_digest};
use crate::results::point::{GearPoint, PointMessages, PointSummary};
use crate::results::rules::{event_options, sweep_events};
use crate::vocab::Direction;
use std::path::{Path, PathBuf};

/// Errors of a recorded study (failed points are outcomes, not errors).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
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
    /// A map chain's configuration.
    #[error(transparent)]
    Map(#[from] MapError),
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
    /// A file left by a resume that was killed (or, before this version, one that failed) is in the way.
    #[error(
        "--resume {}: {} is left by an earlier resume that was killed or failed; it is a recording of \
         this study (it may hold more points than {}): to continue from it, rename it to {} (replacing \
         the older file) and resume again, or delete it to resume from the older file",
        path.display(), left.display(), path.display(), path.display()
    )]
    ResumeLeftOver {
        /// The recording to resume.
        path: PathBuf,
        /// The left-over file.
        left: PathBuf,
    },
    /// Both the recording and its `.partial` exist: which one to continue is the user's choice.
    #[error(
        "--resume {}: both {} (interrupted) and {} (unfinished: killed, or started afresh later) exist and \
         disagree; delete the one not to continue (or rename it elsewhere) and resume again",
        file.display(), file.display(), partial.display()
    )]
    ResumeBoth {
        /// The interrupted recording.
        file: PathBuf,
        /// Its `.partial`.
        partial: PathBuf,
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
    /// Run only this shard of the plan's chains (no plan-level results).
    pub shard: Option<Shard>,
    /// The map arguments that rerun a shard (recorded with the shard, for `gearsfd merge`'s rerun line).
    pub shard_args: Vec<String>,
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
    /// Sweep-level results per damper variant (empty when interrupted or for a shard).
    pub sweeps: Vec<SweepResult>,
    /// A map's `/map` messages (empty when interrupted, for a shard, or outside maps).
    pub maps: Vec<MapResult>,
    /// Chains run (the shard's, or all).
    pub chains: usize,
    /// Points of those chains.
    pub planned_points: usize,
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
    /// A map's plan digest.
    pub plan_digest: Option<String>,
}

/// Decode one stored message into its typed form.
pub(super) fn typed(raw: &RawMessage) -> Result<Option<AnyMessage>, RecordError> {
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
/// replayed as the run did), the points, and their raw messages per case in file order.
#[allow(clippy::type_complexity)]
pub fn complete_points(
    reader: &Reader,
    plan: &Plan,
) -> Result<(Vec<ChainStart>, Vec<Vec<GearPoint>>, Vec<Vec<RawMessage>>), RecordError> {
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
            let Some(p) = finished.then(|| m.point()).flatten() else { break };
            if let Some(s) = m.summary.and_then(|s| s.end_state) {
                start.state = Some(s.to_vec());
                start.family = p.summary.family.as_ref().map(|f| f.seed.clone());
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

/// The plan-level results from the points of every chain (plan order, each in chain order): one `/sweep`
/// per twin group ([`Plan::twins`]: per damper variant in a study, per (value, damper) in a map), refined
/// along the families with the model when `refine_with` holds the setups (per configuration of
/// `configs`), and a map's `/map` messages ([`map_messages`]). `gearsfd map` and `gearsfd merge` both
/// call this, so a merged recording equals the unsharded one.
pub fn plan_results(
    configs: &ChainConfigs,
    plan: &Plan,
    chains: &[Vec<GearPoint>],
    refine_with: Option<&[Option<Setup>]>,
) -> Result<(Vec<SweepResult>, Vec<MapResult>), CaseError> {
    let o = event_options(&configs.configs[0]);
    let summaries: Vec<Vec<PointSummary>> =
        chains.iter().map(|c| c.iter().map(|p| p.summary.clone()).collect()).collect();
    let mut sweeps = Vec::new();
    for group in plan.twins() {
        let pts = |d: Direction| {
            group
                .iter()
                .find(|&&i| plan.chains[i as usize].direction == d)
                .and_then(|&i| summaries.get(i as usize))
                .map(Vec::as_slice)
        };
        let (f, b) = (pts(Direction::Forward), pts(Direction::Backward));
        let mut ev = sweep_events(f, b, &o);
        let k = configs.of_chain[group[0] as usize];
        if let Some(Some(setup)) = refine_with.and_then(|s| s.get(k)) {
            let cfg = &configs.configs[k];
            let damper = plan.chains[group[0] as usize].damper;
            let opts = GearChain::options(cfg, plan, plan.speeds_rpm[0]);
            let mut shooter = GearShooter { cfg, setup, damper, opts: &opts };
            refine(&mut ev, f, b, &mut shooter, cfg.study.refine_tolerance_rpm)?;
        }
        sweeps.push(twins_message(plan, &group, f, b, &ev));
    }
    Ok((sweeps, map_messages(plan, chains, &o)))
}

/// Where gearsfd before this version moved a resumed study's source while it ran (`FILE.resume-source`);
/// a failed resume left it there. Found and named, never continued silently.
fn old_aside(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".resume-source");
    PathBuf::from(name)
}

/// The file to resume `path` from: `path` (interrupted) or `path.partial` (killed), after refusing a
/// recording being written or resumed by a live process, a file left by a killed or failed resume, and a
/// `path` and `path.partial` that both exist (they disagree: the user says which to continue).
fn resume_source(path: &Path) -> Result<PathBuf, StudyError> {
    use crate::record::target::{Found, found, refuse_locked};
    let partial = partial_path(path);
    for left in [resume_partial_path(path), old_aside(path)] {
        match found(&left)? {
            Found::Nothing => {}
            Found::Special(what) => return Err(RecordError::NotRegular { path: left, what }.into()),
            Found::Regular | Found::Symlink => {
                refuse_locked(&left)?;
                return Err(StudyError::ResumeLeftOver { path: path.to_path_buf(), left });
            }
        }
    }
    let mut present = Vec::new();
    for p in [path, partial.as_path()] {
        match found(p)? {
            Found::Nothing => {}
            Found::Special(what) => {
                return Err(RecordError::NotRegular { path: p.to_path_buf(), what }.into());
            }
            Found::Regular | Found::Symlink => present.push(p.to_path_buf()),
        }
    }
    refuse_locked(&partial)?;
    match present.as_slice() {
        [] => Err(StudyError::ResumeMissing { path: path.to_path_buf() }),
        [one] => Ok(one.clone()),
        _ => Err(StudyError::ResumeBoth { file: path.to_path_buf(), partial }),
    }
}

/// Run a recorded study (or sweep): create the file (or resume one), fsync its header, build the setup,
/// copy reused points, run the chains, write the `/sweep` messages, finish.
pub fn run_study(req: StudyRequest<'_>) -> Result<StudyResult, StudyError> {
    let cfg = req.cfg;
    let plan = &req.plan;
    let config_toml = cfg.to_toml();
    let plan_json = plan.to_json();
    // the chains of this run: one shard's, or all
    let selected: Vec<u32> = match req.shard {
        Some(s) => plan.shard(s),
        None => (0..plan.chains.len() as u32).collect(),
    };
    let digest = (plan.kind == PlanKind::Map)
        .then(|| plan_digest(&config_toml, &plan_json, env!("CARGO_PKG_VERSION")));
    let run = RunInfo {
        command_line: req.command_line.clone(),
        config_toml,
        preset: req.preset.clone(),
        plan_json: Some(plan_json),
        case_slots: plan.cases.len() as u64,
        plan_digest: digest.clone(),
        shard_json: req.shard.map(|s| {
            ShardInfo {
                index: s.index,
                count: s.count,
                chains: selected.clone(),
                args: req.shard_args.clone(),
            }
            .to_json()
        }),
    };
    let configs = ChainConfigs::resolve(cfg, plan)?;
    // Resume: find the source, check it is this plan. It stays where it is until the new file is finished.
    let mut source: Option<(PathBuf, Reader)> = None;
    let mut target = req.out.clone();
    if let Some(given) = &req.resume {
        let path = recording_path(given);
        target = path.clone();
        let from = resume_source(&path)?;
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
        // setting by setting: the comments (documented ranges) may come from another build
        if crate::record::equal::config_settings(&meta.config_toml)
            != crate::record::equal::config_settings(&run.config_toml)
        {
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
        if meta.shard_json != run.shard_json {
            return Err(StudyError::ResumeMismatch {
                path: path.clone(),
                what: "the shard",
                hint: "same --shard and map arguments",
                first: format!(
                    "{:?} vs {:?}",
                    meta.shard_json.as_deref().unwrap_or("(none)"),
                    run.shard_json.as_deref().unwrap_or("(none)")
                ),
            });
        }
        source = Some((from, reader));
    }
    let rec = match &source {
        // the resumed file is written beside its source and replaces it only once it is finished
        Some(_) => Recording::start_beside(&target, &resume_partial_path(&target), &run, req.interrupt)?,
        None => Recording::start(&target, &run, req.force, req.interrupt)?,
    };
    let resuming = source.is_some();
    let computed = compute(&req, &configs, &selected, source.as_ref().map(|(_, r)| r), &rec);
    let (outcome, setup_s, n_reused, sweeps, maps) = match computed {
        Ok(c) => c,
        Err(e) => {
            // a stopped writer's own error (e.g. a full disk) is the one to report
            let writer_error = matches!(e, StudyError::Produce(ProduceError::Recording(_)));
            let closed = if resuming { rec.discard() } else { rec.finish().map(drop) };
            if resuming {
                // nothing of a failed resume stays: its source is untouched
                let _ = std::fs::remove_file(resume_partial_path(&target));
            }
            return Err(match closed {
                Err(t) if writer_error => StudyError::Thread(t),
                _ => e,
            });
        }
    };
    let recording = match rec.finish() {
        Ok(r) => r,
        Err(e) => {
            if resuming {
                let _ = std::fs::remove_file(resume_partial_path(&target));
            }
            return Err(e.into());
        }
    };
    // the finished file has replaced an interrupted source; a killed one's `.partial` goes now
    if let Some((from, _)) = &source
        && from != &target
    {
        std::fs::remove_file(from).map_err(|source| StudyError::ResumeIo { path: from.clone(), source })?;
    }
    let total: usize = outcome.chains.iter().map(Vec::len).sum();
    let failed = outcome.chains.iter().flatten().filter(|p| p.summary.failed).count();
    Ok(StudyResult {
        recording,
        sweeps,
        maps,
        chains: selected.len(),
        planned_points: selected.iter().map(|&i| plan.chains[i as usize].case_ids.len()).sum(),
        plan_digest: digest,
        reused: n_reused,
        computed: total - n_reused,
        failed,
        interrupted: outcome.interrupted,
        threads_used: outcome.threads_used,
        setup_s,
    })
}

/// What a study computed into its open recording: the chains' outcome, the setup time, the number of
/// reused points, and the `/sweep` and `/map` messages.
type Computed = (super::schedule::ScheduleOutcome, f64, usize, Vec<SweepResult>, Vec<MapResult>);

/// Build the setups, copy the reused points, run the chains and write the plan-level messages.
fn compute(
    req: &StudyRequest<'_>,
    configs: &ChainConfigs,
    selected: &[u32],
    source: Option<&Reader>,
    rec: &Recording,
) -> Result<Computed, StudyError> {
    let (cfg, plan) = (req.cfg, &req.plan);
    let start = std::time::Instant::now();
    let setups = configs.setups(plan, selected)?;
    let setup_s = start.elapsed().as_secs_f64();
    let envs: Vec<Option<ChainEnv<'_>>> = (0..plan.chains.len())
        .map(|i| {
            let k = configs.of_chain[i];
            setups[k]
                .as_ref()
                .filter(|_| selected.contains(&(i as u32)))
                .map(|setup| ChainEnv { cfg: &configs.configs[k], setup })
        })
        .collect();
    let (starts, reused, copied) = match source {
        Some(reader) => complete_points(reader, plan)?,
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
    let outcome = run_chains(&envs, plan, starts, reused, &emit, req.on_point, req.threads, req.interrupt)?;
    let (sweeps, maps) = if outcome.interrupted || req.shard.is_some() {
        (Vec::new(), Vec::new())
    } else {
        let refine_with = cfg.study.refine.then_some(setups.as_slice());
        let (sweeps, maps) = plan_results(configs, plan, &outcome.chains, refine_with)?;
        for s in &sweeps {
            rec.emit(vec![AnyMessage::Sweep(s.clone())]).map_err(ProduceError::from)?;
        }
        for m in &maps {
            rec.emit(vec![AnyMessage::Map(m.clone())]).map_err(ProduceError::from)?;
        }
        (sweeps, maps)
    };
    // the linearised modes of every configuration (the readers' Campbell figure): the last sweep-level
    // messages, so an interrupted study and a shard carry them too
    let modes = configs.modes(plan)?.into_iter().map(AnyMessage::Modes).collect();
    rec.emit(modes).map_err(ProduceError::from)?;
    Ok((outcome, setup_s, n_reused, sweeps, maps))
}
