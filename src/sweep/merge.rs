//! `gearsfd merge`: the shards of one map (`gearsfd map --shard I/N`, e.g. the tasks of a Slurm job
//! array) into one recording. The shards must carry the same plan digest and software version; every
//! shard 0 … N−1 must be present and complete, or the merge names the missing ones and the `sbatch` line
//! that reruns them. Each point's messages are copied unchanged (with their log_time), and the `/sweep` and
//! `/map` messages are computed by [`plan_results`] — the function the unsharded run calls — from the same
//! recorded messages, so the merged recording equals the unsharded one (`record::equal`).
//!
//! Memory stays flat whatever the shards' size: each shard is streamed twice, record by record
//! ([`RecordingStream`]) — once to check it and keep each finished point's summary (what `/sweep` and
//! `/map` need, a few hundred bytes per point), once to copy its points — and only the messages of the cases
//! still open in the stream (one point, for the gearsfd writer, which writes a point as one group) are held.

use super::map::{ChainConfigs, MapError};
use super::study::{plan_results, typed};
use crate::case::{CaseError, Interrupt};
use crate::config::{ConfigError, RunConfig};
use crate::produce::{ProduceError, Recording, RecordingReport};
use crate::record::thread::ThreadError;
use crate::record::{
    AnyMessage, CaseFailure, CaseSummary, EndStatus, MapResult, RecordError, RecordMessage,
    RecordingMetadata, RecordingStream, RunInfo, SweepResult,
};
use crate::results::plan::{Plan, Shard, ShardInfo, plan_digest};
use crate::results::point::{GearPoint, PointMessages, StateRange};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why shards cannot be merged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    /// A file could not be read or written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The writer failed.
    #[error(transparent)]
    Thread(#[from] ThreadError),
    /// A point could not be recorded.
    #[error(transparent)]
    Produce(#[from] ProduceError),
    /// The refinement failed.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// A chain's configuration.
    #[error(transparent)]
    Map(#[from] MapError),
    /// No input.
    #[error("no shards given: gearsfd merge SHARD.mcap … -o OUT.mcap")]
    NoInputs,
    /// The output is one of the inputs.
    #[error("-o {}: that is one of the shards to merge; choose another output", path.display())]
    OutputIsInput {
        /// The output.
        path: PathBuf,
    },
    /// A file that is not a shard of a map.
    #[error("{}: not a shard of a map ({why}); shards are written by gearsfd map --shard I/N", path.display())]
    NotAShard {
        /// The file.
        path: PathBuf,
        /// What is missing.
        why: String,
    },
    /// A shard whose metadata do not fit together.
    #[error("{}: {why}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// Shards of different maps.
    #[error(
        "{} and {} are shards of different maps (plan digests {} vs {}: {what} differs); merge only the shards of one gearsfd map run",
        a.display(), b.display(), short(digest_a), short(digest_b)
    )]
    DigestMismatch {
        /// First file.
        a: PathBuf,
        /// Second file.
        b: PathBuf,
        /// Their digests.
        digest_a: String,
        #[allow(missing_docs)]
        digest_b: String,
        /// What differs.
        what: &'static str,
    },
    /// Shards written by another version.
    #[error(
        "{}: written by gearsfd {found}, this is {ours}: merge with the version that wrote the shards (the merged file must be the one that version writes)",
        path.display()
    )]
    Version {
        /// The file.
        path: PathBuf,
        /// Its version.
        found: String,
        /// Ours.
        ours: &'static str,
    },
    /// The same shard twice.
    #[error("shard {index}/{count} is given twice: {} and {}", a.display(), b.display())]
    Duplicate {
        /// The shard index.
        index: u32,
        /// Shard count.
        count: u32,
        /// The files.
        a: PathBuf,
        #[allow(missing_docs)]
        b: PathBuf,
    },
    /// Shards missing or incomplete.
    #[error(
        "{} of {count} shards missing: {}; rerun them with\n  {rerun}\nand merge again",
        missing.len(),
        missing.iter().map(|(i, why)| format!("shard {i} ({why})")).collect::<Vec<_>>().join(", ")
    )]
    Missing {
        /// Shard count.
        count: u32,
        /// Missing shard indices with the reason.
        missing: Vec<(u32, String)>,
        /// The `sbatch` line that reruns them.
        rerun: String,
    },
}

fn short(d: &str) -> &str {
    &d[..d.len().min(12)]
}

/// A merge to run.
#[derive(Debug)]
pub struct MergeRequest<'a> {
    /// The shard files.
    pub inputs: Vec<PathBuf>,
    /// Output file.
    pub out: PathBuf,
    /// Replace an existing output.
    pub force: bool,
    /// The command line (recorded).
    pub command_line: String,
    /// Interrupt flag.
    pub interrupt: &'a Interrupt,
}

/// What a merge produced.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeResult {
    /// The recording.
    pub recording: RecordingReport,
    /// Shard count.
    pub shards: u32,
    /// Points copied.
    pub points: usize,
    /// Failed points among them.
    pub failed: usize,
    /// The plan digest.
    pub plan_digest: String,
    /// `/sweep` messages.
    pub sweeps: Vec<SweepResult>,
    /// `/map` messages.
    pub maps: Vec<MapResult>,
    /// Interrupted while writing.
    pub interrupted: bool,
}

/// Quote `arg` for a POSIX shell when it holds anything but plain characters.
pub fn shell_quote(arg: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_-./:=,+@%".contains(c);
    if !arg.is_empty() && arg.chars().all(plain) {
        arg.to_string()
    } else {
        format!("'{}'", arg.replace('\'', r"'\''"))
    }
}

/// The `sbatch` line that reruns shards `missing` of `count` into `dir` with the map arguments `args`
/// (`tools/slurm/map.sbatch DIR ARGS…`; `GEARSFD_SHARDS` gives the shard count, which a partial array
/// does not).
pub fn rerun_line(missing: &[u32], count: u32, dir: &Path, args: &[String]) -> String {
    let indices: Vec<String> = missing.iter().map(u32::to_string).collect();
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    let mut line = format!(
        "sbatch --array={} --export=ALL,GEARSFD_SHARDS={count} tools/slurm/map.sbatch {}",
        indices.join(","),
        shell_quote(&dir.display().to_string())
    );
    for a in args {
        line.push(' ');
        line.push_str(&shell_quote(a));
    }
    line
}

fn same_file(a: &Path, b: &Path) -> bool {
    if a == b {
        return true;
    }
    let canon = |p: &Path| {
        p.canonicalize().ok().or_else(|| {
            let parent = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            Some(parent.canonicalize().ok()?.join(p.file_name()?))
        })
    };
    matches!((canon(a), canon(b)), (Some(x), Some(y)) if x == y)
}

struct Input {
    path: PathBuf,
    meta: RecordingMetadata,
    info: ShardInfo,
    digest: String,
}

/// The first pass over a shard: every finished point's summary, with the shard's end status. A point's
/// small messages are kept until its `/summary` or `/failure` arrives; its `/state` blocks are folded into
/// their range at once and its pressure fields skipped, so memory does not grow with a point's history.
fn shard_points(
    path: &Path,
    cases: usize,
) -> Result<(BTreeMap<u32, GearPoint>, Option<EndStatus>), MergeError> {
    let mut stream = RecordingStream::open(path)?;
    let mut open: BTreeMap<u32, (Vec<AnyMessage>, StateRange)> = BTreeMap::new();
    let mut points = BTreeMap::new();
    while let Some(raw) = stream.next_message()? {
        let Some(id) = raw.case_id.filter(|&id| (id as usize) < cases) else { continue };
        let entry = open.entry(id).or_default();
        match typed(&raw)? {
            Some(AnyMessage::State(block)) => block.rows.iter().for_each(|x| entry.1.add(x)),
            Some(AnyMessage::Pressure(_)) | None => {}
            Some(m) => {
                let finishing = matches!(m, AnyMessage::Summary(_) | AnyMessage::Failure(_));
                entry.0.push(m);
                if finishing && let Some((group, history)) = open.remove(&id) {
                    let mut m = PointMessages::of(&group);
                    m.folded_history = Some(history);
                    let finished = m.case.is_some() && (m.summary.is_some() || m.failed);
                    if let Some(p) = finished.then(|| m.point()).flatten() {
                        points.insert(id, p);
                    }
                }
            }
        }
    }
    Ok((points, stream.finish(false)?.end_status))
}

/// [`shard_points`] of every input, in input order, on up to as many threads as there are cores.
#[allow(clippy::type_complexity)]
fn shard_scans(
    inputs: &[Input],
    cases: usize,
) -> Result<Vec<(BTreeMap<u32, GearPoint>, Option<EndStatus>)>, MergeError> {
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get).max(1);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<Result<_, MergeError>>>> =
        inputs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads.min(inputs.len()) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(inp) = inputs.get(i) else { break };
                    let r = shard_points(&inp.path, cases);
                    if let Ok(mut slot) = results[i].lock() {
                        *slot = Some(r);
                    }
                }
            });
        }
    });
    results
        .into_iter()
        .map(|m| {
            m.into_inner().ok().flatten().unwrap_or_else(|| {
                Err(MergeError::Corrupt {
                    path: PathBuf::new(),
                    why: "a shard reader thread panicked".into(),
                })
            })
        })
        .collect()
}

/// Largest group of copied messages handed to the writer at once (JSON bytes): the copy holds at most the
/// writer's queue of such groups, whatever the size of a point.
const COPY_GROUP_BYTES: usize = 1 << 20;

/// The second pass: copy every message of the shard's cases unchanged (with its log_time) in groups of at
/// most [`COPY_GROUP_BYTES`]; `keep_going` is asked before each group. Returns the points copied (cases
/// whose `/summary` or `/failure` was copied) and whether the writer stopped.
fn copy_shard(
    path: &Path,
    cases: usize,
    rec: &Recording,
    keep_going: impl Fn() -> bool,
) -> Result<(usize, bool), MergeError> {
    let mut stream = RecordingStream::open(path)?;
    let (mut group, mut bytes, mut points) = (Vec::new(), 0usize, 0usize);
    let flush = |group: &mut Vec<AnyMessage>, bytes: &mut usize| -> bool {
        *bytes = 0;
        group.is_empty() || rec.emit(std::mem::take(group)).is_ok()
    };
    while let Some(r) = stream.next_message()? {
        if r.case_id.is_none_or(|id| id as usize >= cases) {
            continue;
        }
        if r.topic == CaseSummary::TOPIC || r.topic == CaseFailure::TOPIC {
            points += 1;
        }
        bytes += r.data.len();
        group.push(AnyMessage::Raw {
            topic: r.topic,
            log_time_ns: r.log_time_ns,
            case_id: r.case_id,
            data: r.data,
        });
        if bytes >= COPY_GROUP_BYTES {
            if !keep_going() {
                return Ok((points, false));
            }
            if !flush(&mut group, &mut bytes) {
                return Ok((points, true));
            }
        }
    }
    Ok((points, !flush(&mut group, &mut bytes)))
}

/// Merge the shards of one map (module docs).
pub fn merge(req: MergeRequest<'_>) -> Result<MergeResult, MergeError> {
    let first = req.inputs.first().ok_or(MergeError::NoInputs)?;
    if let Some(p) = req.inputs.iter().find(|p| same_file(p, &req.out)) {
        return Err(MergeError::OutputIsInput { path: p.clone() });
    }
    let ours = env!("CARGO_PKG_VERSION");
    let mut inputs: Vec<Input> = Vec::new();
    for path in &req.inputs {
        // the metadata record comes first: opening the stream reads no further
        let stream = RecordingStream::open(path)?;
        let not = |why: &str| MergeError::NotAShard { path: path.clone(), why: why.to_string() };
        let meta = stream.metadata().cloned().ok_or_else(|| not("no gearsfd metadata"))?;
        let shard = meta.shard_json.as_deref().ok_or_else(|| not("no shard metadata"))?;
        let info: ShardInfo = serde_json::from_str(shard)
            .map_err(|e| MergeError::Corrupt { path: path.clone(), why: format!("shard metadata: {e}") })?;
        let digest = meta.plan_digest.clone().ok_or_else(|| not("no plan digest"))?;
        if meta.software_version != ours {
            return Err(MergeError::Version {
                path: path.clone(),
                found: meta.software_version.clone(),
                ours,
            });
        }
        let plan_json = meta.plan_json.as_deref().unwrap_or_default();
        if plan_digest(&meta.config_toml, plan_json, &meta.software_version) != digest {
            return Err(MergeError::Corrupt {
                path: path.clone(),
                why: "its plan digest does not match its configuration, plan and version".into(),
            });
        }
        inputs.push(Input { path: path.clone(), meta, info, digest });
    }
    // one map: same digest (configuration, plan, version) and shard count
    let base = &inputs[0];
    for other in &inputs[1..] {
        if other.digest != base.digest {
            let (a, b) = (&base.meta, &other.meta);
            let what = if a.config_toml != b.config_toml {
                "the configuration"
            } else if a.plan_json != b.plan_json {
                "the plan (key, grid, speeds, dampers, directions)"
            } else {
                "the software version"
            };
            return Err(MergeError::DigestMismatch {
                a: base.path.clone(),
                b: other.path.clone(),
                digest_a: base.digest.clone(),
                digest_b: other.digest.clone(),
                what,
            });
        }
        if other.info.count != base.info.count {
            return Err(MergeError::Corrupt {
                path: other.path.clone(),
                why: format!(
                    "shard {}/{} of a map whose other shards are of {} ({})",
                    other.info.index,
                    other.info.count,
                    base.info.count,
                    base.path.display()
                ),
            });
        }
    }
    let meta = &base.meta;
    let plan: Plan = serde_json::from_str(meta.plan_json.as_deref().unwrap_or_default())
        .map_err(|e| MergeError::Corrupt { path: base.path.clone(), why: format!("plan metadata: {e}") })?;
    let cfg = RunConfig::from_toml_str(&meta.config_toml)
        .map_err(|e: ConfigError| MergeError::Corrupt { path: base.path.clone(), why: e.to_string() })?;
    let count = base.info.count;
    // each shard once, complete, holding its chains
    // shard index → (position among the inputs, its points per chain)
    let mut by_index: BTreeMap<u32, (usize, Vec<Vec<GearPoint>>)> = BTreeMap::new();
    let mut missing: BTreeMap<u32, String> = BTreeMap::new();
    // the first passes, one thread per core: each shard is decoded independently
    let mut scans = shard_scans(&inputs, plan.cases.len())?.into_iter();
    for (k, inp) in inputs.iter().enumerate() {
        let i = inp.info.index;
        if let Some((j, _)) = by_index.get(&i) {
            return Err(MergeError::Duplicate {
                index: i,
                count,
                a: inputs[*j].path.clone(),
                b: inp.path.clone(),
            });
        }
        if missing.contains_key(&i) {
            return Err(MergeError::Duplicate {
                index: i,
                count,
                a: inputs.iter().find(|x| x.info.index == i).map_or_else(PathBuf::new, |x| x.path.clone()),
                b: inp.path.clone(),
            });
        }
        let expected = plan.shard(Shard { index: i, count });
        if inp.info.chains != expected {
            return Err(MergeError::Corrupt {
                path: inp.path.clone(),
                why: format!(
                    "shard {i}/{count} holds chains {:?}, the plan's shard {:?}",
                    inp.info.chains, expected
                ),
            });
        }
        // first pass: every finished point's summary; the messages go
        let (mut finished, end) = scans.next().unwrap_or_default();
        // per chain, the finished points in chain order up to the first one missing
        let mut points: Vec<Vec<GearPoint>> = vec![Vec::new(); plan.chains.len()];
        for &c in &expected {
            for id in &plan.chains[c as usize].case_ids {
                match finished.remove(id) {
                    Some(p) => points[c as usize].push(p),
                    None => break,
                }
            }
        }
        let done: usize = expected.iter().map(|&c| points[c as usize].len()).sum();
        let planned: usize = expected.iter().map(|&c| plan.chains[c as usize].case_ids.len()).sum();
        let status = match end {
            Some(EndStatus::Complete) => None,
            Some(EndStatus::Interrupted) => Some("interrupted"),
            None => Some("not finished (killed or truncated)"),
        };
        match status {
            Some(s) => {
                missing.insert(i, format!("{}: {s}, {done} of {planned} points", inp.path.display()));
            }
            None if done < planned => {
                missing.insert(i, format!("{}: {done} of {planned} points", inp.path.display()));
            }
            None => {
                by_index.insert(i, (k, points));
            }
        }
    }
    for i in 0..count {
        if !by_index.contains_key(&i) {
            missing.entry(i).or_insert_with(|| "not given".to_string());
        }
    }
    if !missing.is_empty() {
        let dir = first.parent().unwrap_or(Path::new(""));
        let indices: Vec<u32> = missing.keys().copied().collect();
        return Err(MergeError::Missing {
            count,
            rerun: rerun_line(&indices, count, dir, &base.info.args),
            missing: missing.into_iter().collect(),
        });
    }
    let configs = ChainConfigs::resolve(&cfg, &plan)?;
    let run = RunInfo {
        command_line: req.command_line.clone(),
        config_toml: meta.config_toml.clone(),
        preset: meta.preset.clone(),
        plan_json: meta.plan_json.clone(),
        case_slots: plan.cases.len() as u64,
        plan_digest: Some(base.digest.clone()),
        shard_json: None,
    };
    let rec = Recording::start(&req.out, &run, req.force, req.interrupt)?;
    let mut chains: Vec<Vec<GearPoint>> = vec![Vec::new(); plan.chains.len()];
    let mut points = 0;
    for (i, (k, mut pts)) in by_index {
        for c in plan.shard(Shard { index: i, count }) {
            chains[c as usize] = std::mem::take(&mut pts[c as usize]);
        }
        // second pass: the points' messages, copied unchanged
        let (copied, stopped) =
            copy_shard(&inputs[k].path, plan.cases.len(), &rec, || !req.interrupt.is_set())?;
        points += copied;
        if stopped {
            return Err(rec.finish().map_or_else(MergeError::Thread, |_| {
                MergeError::Produce(ProduceError::Recording(crate::record::thread::WriterStopped))
            }));
        }
        if req.interrupt.is_set() {
            break;
        }
    }
    let interrupted = req.interrupt.is_set();
    let failed = chains.iter().flatten().filter(|p| p.summary.failed).count();
    let (sweeps, maps) = if interrupted {
        (Vec::new(), Vec::new())
    } else {
        let setups = if cfg.study.refine {
            Some(configs.setups(&plan, &(0..plan.chains.len() as u32).collect::<Vec<_>>())?)
        } else {
            None
        };
        let (sweeps, maps) = plan_results(&configs, &plan, &chains, setups.as_deref())?;
        for s in &sweeps {
            rec.emit(vec![AnyMessage::Sweep(s.clone())]).map_err(ProduceError::from)?;
        }
        for m in &maps {
            rec.emit(vec![AnyMessage::Map(m.clone())]).map_err(ProduceError::from)?;
        }
        (sweeps, maps)
    };
    // the last sweep-level messages, as in an unsharded map (`run_study`)
    let modes = configs.modes(&plan)?.into_iter().map(AnyMessage::Modes).collect();
    rec.emit(modes).map_err(ProduceError::from)?;
    let recording = rec.finish()?;
    Ok(MergeResult {
        recording,
        shards: count,
        points,
        failed,
        plan_digest: base.digest.clone(),
        sweeps,
        maps,
        interrupted,
    })
}
