//! Per-case grouping of a streamed recording in bounded memory.
//!
//! What the grouping assumes (schemas/README.md): every per-case message carries its `case_id` and comes
//! after that case's `/case` message; a case is finished by its `/summary` (or, from schema version 2, by a
//! `/failure`). Messages of different cases may be interleaved in the file (a study writes its points in
//! completion order, each point's messages one contiguous group): each case is collected separately from
//! its `/case` to its `/summary`. So memory holds the small per-case results of every case (summary,
//! Floquet, Lyapunov, Poincaré points, a few statistics, the sweep-level point summary) plus, only for the
//! cases a command asked for ([`Keep`]), their state rows or pressure fields, and only while they are
//! open: when a case finishes, the command's callback reduces it (e.g. to a spectrum) and its rows are
//! dropped. The state history is never held for more cases than are open at once (one, for the gearsfd
//! writer, which writes each case as one group).
//!
//! Messages are decoded into the library's structs, whose schema-version-2 fields are optional: version-1
//! files (without them) and version-2 files go through the same code. Only the version-1 `/sweep`, whose
//! shape differs, is kept as JSON.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use gearsfd::record::reader::decode;
use gearsfd::record::{
    CaseFailure, CaseInfo, CaseSummary, FloquetMethod, FloquetResult, FloquetRole, LyapunovResult, MapResult,
    ModesResult, PoincareSet, RawMessage, RecordMessage, RecordingMetadata, STATE_DIM, STATE_NAMES,
    SfdPressure, StateBlock, StateRow, StreamReport, SweepResult,
};
use gearsfd::results::point::{PointMessages, PointSummary, StateRange};
use serde_json::Value;

use crate::progress::Progress;
use crate::recording::{AnalyzeError, Status, interrupted, partial_note};
use crate::select::Selector;

/// Topic of a failed point (schema version 2).
pub const FAILURE_TOPIC: &str = CaseFailure::TOPIC;

/// The lateral displacements whose peak-to-peak values the producer reports.
pub const LATERAL: [&str; 6] = ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"];

/// The relative mesh displacements (dynamic transmission error) of stage 1 and 2.
pub const MESH: [&str; 2] = ["xr1_m", "xr2_m"];

/// Index of a state name in a row.
pub fn state_index(name: &str) -> Option<usize> {
    STATE_NAMES.iter().position(|n| *n == name)
}

/// Which cases keep their state rows (and pressure fields) until they finish.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Keep {
    /// None: statistics only.
    #[default]
    None,
    /// Every case (each dropped after the callback, so still one open case at a time).
    All,
    /// These case ids.
    Cases(BTreeSet<u32>),
    /// The cases a selector matches.
    Matching(Selector),
}

impl Keep {
    fn wants(&self, case: &CaseData) -> bool {
        match self {
            Self::None => false,
            Self::All => true,
            Self::Cases(ids) => ids.contains(&case.id()),
            Self::Matching(s) => s.matches(case),
        }
    }
}

/// What a scan keeps.
#[derive(Debug, Clone, Default)]
pub struct ScanOptions {
    /// Cases whose state rows are kept until they finish.
    pub rows: Keep,
    /// Cases whose pressure fields are kept.
    pub pressure: Keep,
    /// Build every finished case's sweep-level [`PointSummary`] with the library's
    /// `gearsfd::results::point::PointMessages::point` (no rows kept: see [`CaseData::point`]).
    pub points: bool,
    /// No progress output.
    pub quiet: bool,
}

/// Running statistics of a case's state history (constant memory).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HistoryStats {
    /// Samples.
    pub samples: usize,
    /// Time of the first sample in s.
    pub t0_s: f64,
    /// Sampling interval in s (of the first block).
    pub dt_s: f64,
    /// All blocks had the same interval and followed each other without a gap.
    pub uniform: bool,
    /// Smallest value per state, [`STATE_NAMES`] order.
    pub min: [f64; STATE_DIM],
    /// Largest value per state.
    pub max: [f64; STATE_DIM],
    #[serde(skip)]
    next_t_s: f64,
}

impl Default for HistoryStats {
    fn default() -> Self {
        Self {
            samples: 0,
            t0_s: 0.0,
            dt_s: 0.0,
            uniform: true,
            min: [f64::INFINITY; STATE_DIM],
            max: [f64::NEG_INFINITY; STATE_DIM],
            next_t_s: 0.0,
        }
    }
}

impl HistoryStats {
    fn add(&mut self, block: &StateBlock) {
        if self.samples == 0 {
            self.t0_s = block.t0_s;
            self.dt_s = block.dt_s;
        } else {
            let tol = 1e-6 * self.dt_s.abs().max(f64::MIN_POSITIVE);
            if (block.dt_s - self.dt_s).abs() > 1e-9 * self.dt_s.abs()
                || (block.t0_s - self.next_t_s).abs() > tol
            {
                self.uniform = false;
            }
        }
        for row in &block.rows {
            for k in 0..STATE_DIM {
                self.min[k] = self.min[k].min(row[k]);
                self.max[k] = self.max[k].max(row[k]);
            }
        }
        self.samples += block.rows.len();
        self.next_t_s = block.t0_s + block.rows.len() as f64 * block.dt_s;
    }

    /// Peak-to-peak value of the recorded samples of state `k`, in µm (the producer's `ppv_um` unit).
    pub fn ppv_um(&self, k: usize) -> Option<f64> {
        (self.samples > 0).then(|| (self.max[k] - self.min[k]) * 1e6)
    }

    /// Duration covered by the samples, `samples × dt` in s (each sample stands for one interval).
    pub fn span_s(&self) -> f64 {
        self.samples as f64 * self.dt_s
    }
}

/// Everything collected for one case.
#[derive(Debug, Clone, Default)]
pub struct CaseData {
    /// The `/case` message.
    pub info: Option<CaseInfo>,
    /// The `/summary` message.
    pub summary: Option<CaseSummary>,
    /// The `/stability/floquet` messages in file order (schema 2: one per role).
    pub floquet: Vec<FloquetResult>,
    /// The `/stability/lyapunov` message.
    pub lyapunov: Option<LyapunovResult>,
    /// The `/poincare` set.
    pub poincare: Option<PoincareSet>,
    /// The `/failure` message (schema 2), if the point failed.
    pub failure: Option<CaseFailure>,
    /// Statistics of the state history.
    pub history: HistoryStats,
    /// State rows, if kept ([`ScanOptions::rows`]), in file order.
    pub rows: Vec<StateRow>,
    /// Pressure fields, if kept.
    pub pressure: Vec<SfdPressure>,
    /// Pressure fields recorded (kept or not).
    pub pressure_count: usize,
    /// Finished by its `/summary` or `/failure`.
    pub finished: bool,
    /// The sweep-level summary of the point (library rules), if [`ScanOptions::points`] and finished.
    pub point: Option<PointSummary>,
    /// Results derived by the command's callback (e.g. a reduced spectrum), as JSON.
    pub derived: Value,
}

impl CaseData {
    /// The case id.
    pub fn id(&self) -> u32 {
        self.info.as_ref().map_or(u32::MAX, |c| c.case_id)
    }

    /// Speed in rpm.
    pub fn speed_rpm(&self) -> f64 {
        self.info.as_ref().map_or(f64::NAN, |c| c.speed_rpm)
    }

    /// The damper variant: `/case.damper` (schema 2), else from the label (`with_sfd` → `sfd`, `without_sfd`
    /// → `none`, `linear_damper` → `linear`).
    pub fn damper(&self) -> String {
        if let Some(d) = self.info.as_ref().and_then(|c| c.damper) {
            return d.name().to_owned();
        }
        match self.info.as_ref().map(|c| c.label.as_str()) {
            Some("with_sfd") => "sfd".into(),
            Some("without_sfd") => "none".into(),
            Some("linear_damper") => "linear".into(),
            Some(other) => other.to_owned(),
            None => "unknown".into(),
        }
    }

    /// The sweep direction in words (`forward`, `backward`, `none`).
    pub fn direction(&self) -> &'static str {
        match self.info.as_ref().map(|c| c.sweep_direction) {
            Some(Some(d)) => d.name(),
            _ => "none",
        }
    }

    /// Whether the case is a point of a study chain (schema 2 `/case.chain`).
    pub fn in_chain(&self) -> bool {
        self.info.as_ref().is_some_and(|c| c.chain.is_some())
    }

    /// The Floquet result of `role` (schema 2).
    pub fn floquet_role(&self, role: FloquetRole) -> Option<&FloquetResult> {
        self.floquet.iter().find(|f| f.role == Some(role))
    }

    /// The Floquet result to report: the attractor's orbit (schema 2 role `attractor`), else the
    /// steady-state monodromy (role `steady_state`; see its `periodic_orbit`); for version 1 (no roles) the
    /// shooting result, else the first.
    pub fn main_floquet(&self) -> Option<&FloquetResult> {
        self.floquet_role(FloquetRole::Attractor)
            .or_else(|| self.floquet_role(FloquetRole::SteadyState))
            .or_else(|| self.floquet.iter().find(|f| f.role.is_none() && f.method == FloquetMethod::Shooting))
            .or_else(|| self.floquet.iter().find(|f| f.role.is_none()))
    }

    /// PPV of the recorded samples of `name` in µm (recomputed), if the case has a history.
    pub fn ppv_recorded_um(&self, name: &str) -> Option<f64> {
        state_index(name).and_then(|k| self.history.ppv_um(k))
    }

    /// The producer's `ppv_recorded_um` (schema 2), if stored.
    pub fn stored_ppv_recorded_um(&self, name: &str) -> Option<f64> {
        self.summary.as_ref()?.ppv_recorded_um.as_ref()?.get(name).copied()
    }

    /// DTE of a stage (0, 1) in µm: the producer's dense `dte_ppv_um` (schema 2), else the PPV of the recorded
    /// relative mesh displacement.
    pub fn dte_ppv_um(&self, stage: usize) -> Option<f64> {
        let stored = self.summary.as_ref().and_then(|s| {
            let m = if stage == 0 { &s.mesh_force_stage1 } else { &s.mesh_force_stage2 };
            m.dte_ppv_um
        });
        stored.or_else(|| self.ppv_recorded_um(MESH[stage.min(1)]))
    }

    /// Leading Lyapunov exponent in 1/s: from `/stability/lyapunov`, else `/summary.lambda_max_1_s`.
    pub fn lambda_max_1_s(&self) -> Option<f64> {
        self.lyapunov
            .as_ref()
            .and_then(|l| l.exponents_1_s.first().copied())
            .or_else(|| self.summary.as_ref().and_then(|s| s.lambda_max_1_s))
    }

    /// Smallest recorded Lyapunov exponent in 1/s (if more than one was computed).
    pub fn lambda_min_1_s(&self) -> Option<f64> {
        self.lyapunov
            .as_ref()
            .filter(|l| l.exponents_1_s.len() > 1)
            .and_then(|l| l.exponents_1_s.last().copied())
    }

    /// State `k` of the kept rows.
    pub fn column(&self, k: usize) -> Vec<f64> {
        self.rows.iter().map(|r| r[k]).collect()
    }

    /// The case's sweep-level summary by the library's rules (`PointMessages::point`). Of the
    /// `/state` rows only their per-component range enters (the attractor size), so the running minima and
    /// maxima of the history stand for them (`PointMessages::folded_history`, as `gearsfd merge` does).
    /// Dividing by the positive scales of `/case` is monotone in IEEE arithmetic, so the dimensionless range,
    /// and the summary, are bit for bit those of all rows (the real-study tests compare the resulting `/sweep`
    /// with the producer's).
    fn point_summary(&self) -> Option<PointSummary> {
        let info = self.info.as_ref()?;
        let m = PointMessages {
            case: Some(info),
            states: Vec::new(),
            folded_history: (self.history.samples > 0)
                .then_some(StateRange { lo: self.history.min, hi: self.history.max }),
            poincare: self.poincare.as_ref(),
            floquet: self.floquet.iter().collect(),
            summary: self.summary.as_ref(),
            failed: self.failure.is_some(),
        };
        m.point().map(|p| p.summary)
    }
}

/// Messages and bytes per topic.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct TopicStats {
    /// Messages.
    pub messages: u64,
    /// Bytes of message data (JSON).
    pub bytes: u64,
}

/// The result of a scan.
#[derive(Debug)]
pub struct Scan {
    /// File read.
    pub path: PathBuf,
    /// The `gearsfd` metadata record.
    pub metadata: Option<RecordingMetadata>,
    /// Cases in the order of their `/case` messages.
    pub cases: Vec<CaseData>,
    /// `/sweep` messages (schema 2).
    pub sweeps: Vec<SweepResult>,
    /// `/sweep` messages of a version-1 file, as JSON (another shape).
    pub sweeps_v1: Vec<Value>,
    /// `/map` messages (schema 3; one per damper of a map).
    pub maps: Vec<MapResult>,
    /// The `/modes` messages (schema version 4), in file order.
    pub modes: Vec<ModesResult>,
    /// Messages and bytes per topic.
    pub topics: BTreeMap<String, TopicStats>,
    /// What the stream saw.
    pub report: StreamReport,
    /// Status of the input.
    pub status: Status,
    /// Problems met (messages of unknown cases, …) besides the stream's warnings.
    pub notes: Vec<String>,
}

impl Scan {
    /// Cases indexed by id.
    pub fn case(&self, id: u32) -> Option<&CaseData> {
        self.cases.iter().find(|c| c.id() == id)
    }

    /// Whether the file is a study (a plan in the metadata, several cases or any sweep direction).
    pub fn is_study(&self) -> bool {
        self.metadata.as_ref().is_some_and(|m| m.plan_json.is_some())
            || self.cases.len() > 1
            || !self.sweeps.is_empty()
            || !self.sweeps_v1.is_empty()
            || self.cases.iter().any(|c| c.direction() != "none")
    }

    /// The schema version of the file, if its metadata was read.
    pub fn schema_version(&self) -> Option<&str> {
        self.metadata.as_ref().map(|m| m.schema_version.as_str())
    }

    /// All warnings: the problems of the validated read (`verify`'s lines), then the scan's notes.
    pub fn warnings(&self) -> Vec<String> {
        self.notes.clone()
    }
}

fn decode_as<M: RecordMessage>(path: &Path, raw: &RawMessage) -> Result<M, AnalyzeError> {
    decode::<M>(raw).map_err(|e| AnalyzeError::data(path, e.to_string()))
}

fn json_of(path: &Path, raw: &RawMessage) -> Result<Value, AnalyzeError> {
    serde_json::from_slice(&raw.data).map_err(|e| {
        AnalyzeError::data(path, format!("{} message #{} is not JSON: {e}", raw.topic, raw.sequence))
    })
}

/// Stream the recording at `path`, grouping per case; `on_finished` is called once per case when it
/// finishes (or at the end of the file for cases left open) and may reduce it (its rows are dropped after
/// the call unless it keeps them by moving them into `derived`).
pub fn scan(
    path: &Path,
    opts: &ScanOptions,
    on_finished: &mut dyn FnMut(&mut CaseData) -> Result<(), AnalyzeError>,
) -> Result<Scan, AnalyzeError> {
    let mut stream = crate::validated::Validated::open(path)?;
    let metadata = stream.metadata().cloned();
    let v1 = crate::schemas::is_v1(metadata.as_ref().map(|m| m.schema_version.as_str()));
    let mut progress = Progress::new(&format!("reading {}", path.display()), stream.file_len(), opts.quiet);
    let mut cases: Vec<CaseData> = Vec::new();
    let mut index: BTreeMap<u32, usize> = BTreeMap::new();
    let mut sweeps = Vec::new();
    let mut sweeps_v1 = Vec::new();
    let mut maps = Vec::new();
    let mut modes = Vec::new();
    let mut topics: BTreeMap<String, TopicStats> = BTreeMap::new();
    let mut notes: Vec<String> = partial_note(path).into_iter().collect();
    let mut unknown_case_messages = 0u64;
    let mut n = 0u64;
    while let Some(raw) = stream.next_message()? {
        n += 1;
        if n.is_multiple_of(64) {
            if interrupted() {
                return Err(AnalyzeError::Interrupted);
            }
            progress.set(stream.bytes_read());
        }
        let t = topics.entry(raw.topic.clone()).or_default();
        t.messages += 1;
        t.bytes += raw.data.len() as u64;
        if raw.topic == CaseInfo::TOPIC {
            let info: CaseInfo = decode_as(path, &raw)?;
            let id = info.case_id;
            if index.contains_key(&id) {
                notes.push(format!(
                    "{}: case {id} announced twice; the second /case is ignored",
                    path.display()
                ));
                continue;
            }
            index.insert(id, cases.len());
            cases.push(CaseData { info: Some(info), ..Default::default() });
            continue;
        }
        if raw.topic == SweepResult::TOPIC {
            if v1 {
                sweeps_v1.push(json_of(path, &raw)?);
            } else {
                sweeps.push(decode_as::<SweepResult>(path, &raw)?);
            }
            continue;
        }
        if raw.topic == MapResult::TOPIC {
            maps.push(decode_as::<MapResult>(path, &raw)?);
            continue;
        }
        if raw.topic == ModesResult::TOPIC {
            modes.push(decode_as::<ModesResult>(path, &raw)?);
            continue;
        }
        let Some(id) = raw.case_id else { continue };
        let Some(&i) = index.get(&id) else {
            unknown_case_messages += 1;
            continue;
        };
        let case = &mut cases[i];
        let was_finished = case.finished;
        match raw.topic.as_str() {
            StateBlock::TOPIC => {
                let block: StateBlock = decode_as(path, &raw)?;
                case.history.add(&block);
                if opts.rows.wants(case) {
                    case.rows.extend_from_slice(&block.rows);
                }
            }
            PoincareSet::TOPIC => case.poincare = Some(decode_as(path, &raw)?),
            SfdPressure::TOPIC => {
                case.pressure_count += 1;
                if opts.pressure.wants(case) {
                    case.pressure.push(decode_as(path, &raw)?);
                }
            }
            FloquetResult::TOPIC => case.floquet.push(decode_as(path, &raw)?),
            LyapunovResult::TOPIC => case.lyapunov = Some(decode_as(path, &raw)?),
            CaseSummary::TOPIC => {
                case.summary = Some(decode_as(path, &raw)?);
                case.finished = true;
            }
            FAILURE_TOPIC => {
                case.failure = Some(decode_as(path, &raw)?);
                case.finished = true;
            }
            _ => {}
        }
        if cases[i].finished && !was_finished {
            finish_case(&mut cases[i], opts, on_finished)?;
        }
    }
    for case in cases.iter_mut().filter(|c| !c.finished) {
        finish_case(case, opts, on_finished)?;
    }
    progress.finish();
    if unknown_case_messages > 0 {
        notes.push(format!(
            "{}: {unknown_case_messages} messages refer to a case without a /case message; ignored",
            path.display()
        ));
    }
    let checked = stream.finish()?;
    let status = checked.verdict;
    // what the validated read found first (the verdict's reasons), then the scan's own notes
    let mut problems = checked.problems;
    problems.append(&mut notes);
    let notes = problems;
    let report = checked.stream;
    Ok(Scan {
        path: path.to_path_buf(),
        metadata,
        cases,
        sweeps,
        sweeps_v1,
        maps,
        modes,
        topics,
        report,
        status,
        notes,
    })
}

/// A case has ended (or the file has): its point summary, the command's callback, then its rows go.
fn finish_case(
    case: &mut CaseData,
    opts: &ScanOptions,
    on_finished: &mut dyn FnMut(&mut CaseData) -> Result<(), AnalyzeError>,
) -> Result<(), AnalyzeError> {
    if opts.points && case.finished {
        case.point = case.point_summary();
    }
    on_finished(case)?;
    case.rows = Vec::new();
    case.pressure = Vec::new();
    Ok(())
}
