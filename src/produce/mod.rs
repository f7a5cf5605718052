//! Results → recording: the typed message conversions ([`convert`]), the sink that turns a case's
//! streamed samples into `/state` blocks, and [`run_recorded_case`] — the one function that runs a
//! recorded case, called by `gearsfd run` and by every sweep point.

pub mod convert;
mod recording;

pub use recording::{Recording, RecordingReport, RecordingStatus, StartError};

use crate::case::stability::{PointStability, StabilityOptions, analyse_case, classify_section};
use crate::case::{
    CaseError, CaseResult, CaseSink, CaseSpec, Completion, Interrupt, Setup, SinkError, run_case,
};
use crate::config::RunConfig;
use crate::model::DIM;
use crate::record::thread::WriterStopped;
use crate::record::{
    AnyMessage, CavitationModel, DamperId, PoincareSet, SfdPressure, StateBlock, StateNames, StateRow,
};
use crate::results::class::Motion;
use crate::results::point::{FamilySeed, StateRange};
use crate::sfd::{Cavitation, EvaluatorMode, SfdError, SfdForceModel, SfdParams};
use crate::vocab::DamperKind;
pub use convert::CasePlace;

/// Rows per `/state` message.
pub const BLOCK_ROWS: usize = 256;
/// Pressure-field instants recorded in the last period of a case.
pub const PRESSURE_INSTANTS: u32 = 8;

/// How a recorded case's messages are grouped into chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grouping {
    /// `gearsfd run`: the `/case` message, the window's data and each analysis are separate groups, so a
    /// killed run keeps every part that finished.
    PerAnalysis,
    /// Sweeps: one group per finished point (nothing of an unfinished point reaches the file).
    PerPoint,
}

/// Errors of a recorded case (failures of the case itself are outcomes: [`CaseOutcome::Failed`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ProduceError {
    /// The recording stopped (its own error is reported when the file is finished).
    #[error(transparent)]
    Recording(#[from] WriterStopped),
    /// The exact film model for the pressure fields could not be built or solved.
    #[error("pressure field at t = {t_s} s: {source}")]
    Pressure {
        /// Time of the instant.
        t_s: f64,
        /// The film's error.
        source: SfdError,
    },
    /// The setup does not know the case's damper (a programming error in the plan).
    #[error(transparent)]
    Setup(CaseError),
}

/// A recorded case to run.
#[derive(Debug, Clone)]
pub struct RecordedCase<'a> {
    /// Configuration.
    pub cfg: &'a RunConfig,
    /// Prepared dampers and modes.
    pub setup: &'a Setup,
    /// Where it sits in the plan.
    pub place: CasePlace,
    /// What to run.
    pub spec: CaseSpec,
    /// Stability analysis of the finished case (None = none).
    pub stability: Option<&'a StabilityOptions>,
    /// Family orbit to continue.
    pub family_seed: Option<&'a FamilySeed>,
    /// Record film pressure fields at [`PRESSURE_INSTANTS`] instants of the last period (exact FEM).
    pub pressure_fields: bool,
}

/// What a recorded case produced.
#[derive(Debug, Clone)]
pub enum CaseOutcome {
    /// The case ran; its stability if asked for.
    Done {
        /// The case.
        result: Box<CaseResult>,
        /// Its stability.
        stability: Option<Box<PointStability>>,
        /// Its motion class (of the stability analysis, or of the stroboscopic points alone).
        motion: Motion,
        /// Its stroboscopic points as recorded (physical).
        section: Vec<StateRow>,
        /// The range of its recorded history (physical; empty without one).
        history: Box<StateRange>,
    },
    /// The case failed (recorded as `/failure`).
    Failed(CaseError),
}

/// Collects a case's samples into `/state` blocks, its stroboscopic points into a `/poincare` set, and the
/// journal states of the pressure-field instants.
struct GroupSink<'e, 'f> {
    case_id: u32,
    dt_s: f64,
    blocks: Vec<AnyMessage>,
    block: Vec<StateRow>,
    block_t0: f64,
    index: u64,
    pressure_at: Vec<u64>,
    pressure_states: Vec<(f64, StateRow)>,
    poincare_t: Vec<f64>,
    poincare: Vec<StateRow>,
    /// Range of the recorded rows.
    range: StateRange,
    /// `PerAnalysis`: hand each block over as it fills (bounded memory for long runs).
    stream: Option<&'e mut (dyn FnMut(Vec<AnyMessage>) -> Result<(), WriterStopped> + 'f)>,
}

impl<'e, 'f> GroupSink<'e, 'f> {
    fn new(
        case_id: u32,
        spec: &CaseSpec,
        period_s: f64,
        pressure: bool,
        stream: Option<&'e mut (dyn FnMut(Vec<AnyMessage>) -> Result<(), WriterStopped> + 'f)>,
    ) -> Self {
        let w = &spec.window;
        let spp = w.samples_per_period.max(1);
        let pressure_at = if pressure && w.recorded_periods > 0 {
            let last = u64::from(w.recorded_periods - 1) * u64::from(spp);
            let n = PRESSURE_INSTANTS.min(spp);
            let mut v: Vec<u64> = (0..n)
                .map(|k| last + (f64::from(k) * f64::from(spp) / f64::from(n)).round() as u64)
                .collect();
            v.dedup();
            v
        } else {
            Vec::new()
        };
        Self {
            case_id,
            dt_s: period_s / f64::from(spp),
            blocks: Vec::new(),
            block: Vec::with_capacity(BLOCK_ROWS),
            block_t0: 0.0,
            index: 0,
            pressure_at,
            pressure_states: Vec::new(),
            poincare_t: Vec::new(),
            poincare: Vec::new(),
            range: StateRange::default(),
            stream,
        }
    }

    fn close_block(&mut self) {
        if self.block.is_empty() {
            return;
        }
        let rows = std::mem::replace(&mut self.block, Vec::with_capacity(BLOCK_ROWS));
        self.blocks.push(AnyMessage::State(StateBlock {
            case_id: self.case_id,
            t0_s: self.block_t0,
            dt_s: self.dt_s,
            state_names: StateNames,
            rows,
        }));
    }
}

impl CaseSink for GroupSink<'_, '_> {
    fn state_sample(&mut self, t_s: f64, x: &[f64; DIM]) -> Result<(), SinkError> {
        if self.block.is_empty() {
            self.block_t0 = t_s;
        }
        self.block.push(*x);
        self.range.add(x);
        if self.pressure_at.binary_search(&self.index).is_ok() {
            self.pressure_states.push((t_s, *x));
        }
        self.index += 1;
        if self.block.len() == BLOCK_ROWS {
            self.close_block();
            if let Some(send) = self.stream.as_mut() {
                send(std::mem::take(&mut self.blocks)).map_err(|_| SinkError::RecorderStopped)?;
            }
        }
        Ok(())
    }

    fn poincare_point(&mut self, t_s: f64, x: &[f64; DIM]) -> Result<(), SinkError> {
        self.poincare_t.push(t_s);
        self.poincare.push(*x);
        Ok(())
    }
}

fn cavitation_model(c: Cavitation) -> CavitationModel {
    match c {
        Cavitation::FullFilm => CavitationModel::FullFilm,
        Cavitation::Gumbel => CavitationModel::Gumbel,
        Cavitation::Reynolds => CavitationModel::Reynolds,
    }
}

/// The film pressure fields at the recorded instants (exact FEM, aligned with the attitude angle).
fn pressure_fields(
    case_id: u32,
    sfd: &SfdParams,
    states: &[(f64, StateRow)],
) -> Result<Vec<AnyMessage>, ProduceError> {
    if states.is_empty() {
        return Ok(Vec::new());
    }
    let mut model = SfdForceModel::new(&SfdParams { mode: EvaluatorMode::Exact, ..sfd.clone() })
        .map_err(|source| ProduceError::Pressure { t_s: states[0].0, source })?;
    let mut out = Vec::with_capacity(2 * states.len());
    for (t_s, x) in states {
        for (damper_id, b) in [(DamperId::First, 0), (DamperId::Second, 4)] {
            let (px, py, vx, vy) = (x[b], x[b + 2], x[b + 1], x[b + 3]);
            let f = model
                .pressure_field(px, py, vx, vy)
                .map_err(|source| ProduceError::Pressure { t_s: *t_s, source })?;
            out.push(AnyMessage::Pressure(SfdPressure {
                case_id,
                damper_id,
                t_s: *t_s,
                cavitation_model: cavitation_model(sfd.cavitation),
                theta_rad: f.theta_rad,
                z_m: f.z_m,
                pressure_pa: f.p_pa,
                eps: px.hypot(py) / sfd.clearance_m,
                attitude_rad: py.atan2(px),
                force_n: f.force_n,
                peak_pa: f.peak_pressure_pa,
                cavitated_fraction: f.cavitated_fraction,
            }));
        }
    }
    Ok(out)
}

/// Run one recorded case: `/case`, the window's `/state` blocks, `/poincare` and `/sfd/pressure`, the
/// stability messages, `/summary` — or `/case` and `/failure` for a failed case — handed to `emit` in the
/// groups of `grouping`. Interrupted: nothing more is emitted (a `PerPoint` case emits nothing at all).
pub fn run_recorded_case(
    req: &RecordedCase<'_>,
    grouping: Grouping,
    emit: &mut dyn FnMut(Vec<AnyMessage>) -> Result<(), WriterStopped>,
    interrupt: &Interrupt,
) -> Result<Completion<CaseOutcome>, ProduceError> {
    let (cfg, setup, spec) = (req.cfg, req.setup, &req.spec);
    let case_id = req.place.case_id;
    let steps = setup.rk4_steps_per_period(cfg, spec.speed_rpm);
    let case_msg = AnyMessage::Case(convert::case_info(cfg, steps, &req.place, spec));
    let mut group = vec![case_msg];
    if grouping == Grouping::PerAnalysis {
        emit(std::mem::take(&mut group))?;
    }
    let period_s = cfg.gears.system_period_s(spec.speed_rpm);
    let with_pressure = req.pressure_fields && spec.damper == DamperKind::Sfd;
    let stream = (grouping == Grouping::PerAnalysis).then_some(&mut *emit);
    let mut sink = GroupSink::new(case_id, spec, period_s, with_pressure, stream);
    let run = run_case(cfg, setup, spec, &mut sink, interrupt);
    sink.close_block();
    let GroupSink { mut blocks, pressure_states, poincare_t, poincare, range, .. } = sink;
    let result = match run {
        Ok(Completion::Done(r)) => r,
        Ok(Completion::Interrupted) => return Ok(Completion::Interrupted),
        Err(CaseError::Sink { .. }) => return Err(ProduceError::Recording(WriterStopped)),
        Err(e @ CaseError::DamperNotPrepared { .. }) => return Err(ProduceError::Setup(e)),
        Err(e) => {
            group.push(AnyMessage::Failure(convert::failure(case_id, &e)));
            emit(group)?;
            return Ok(Completion::Done(CaseOutcome::Failed(e)));
        }
    };
    group.append(&mut blocks);
    group.push(AnyMessage::Poincare(PoincareSet {
        case_id,
        strobe_period_s: period_s,
        state_names: StateNames,
        t_s: poincare_t,
        points: poincare.clone(),
    }));
    group.extend(pressure_fields(case_id, &cfg.sfd, &pressure_states)?);
    if grouping == Grouping::PerAnalysis {
        emit(std::mem::take(&mut group))?;
    }

    let wn = cfg.gears.omega_n_rad_s();
    let period = period_s * wn;
    let (stability, motion) = match req.stability {
        Some(opts) => {
            match analyse_case(cfg, setup, spec.damper, &result, req.family_seed, opts, interrupt) {
                Ok(Completion::Done(p)) => {
                    let motion = p.motion.clone();
                    (Some(Box::new(p)), motion)
                }
                Ok(Completion::Interrupted) => return Ok(Completion::Interrupted),
                Err(e) => {
                    group.push(AnyMessage::Failure(convert::failure(case_id, &e)));
                    emit(group)?;
                    return Ok(Completion::Done(CaseOutcome::Failed(e)));
                }
            }
        }
        None => {
            let points: Vec<Vec<f64>> = result.poincare.iter().map(|p| p.to_vec()).collect();
            let opts = StabilityOptions::single(1, None, 8);
            let motion = match classify_section(&points, &opts) {
                Ok(m) => m,
                Err(source) => {
                    let e = CaseError::Analysis { speed_rpm: spec.speed_rpm, source };
                    group.push(AnyMessage::Failure(convert::failure(case_id, &e)));
                    emit(group)?;
                    return Ok(Completion::Done(CaseOutcome::Failed(e)));
                }
            };
            (None, motion)
        }
    };
    if let Some(p) = &stability {
        for m in convert::stability_messages(case_id, p, wn, period) {
            group.push(m);
            if grouping == Grouping::PerAnalysis {
                emit(std::mem::take(&mut group))?;
            }
        }
    }
    let lambda = stability.as_ref().and_then(|p| p.lyapunov.as_ref()).map(|l| l.leading().0 * wn);
    group.push(AnyMessage::Summary(convert::summary(case_id, &result, &motion, lambda)));
    emit(group)?;
    Ok(Completion::Done(CaseOutcome::Done {
        result: Box::new(result),
        stability,
        motion,
        section: poincare,
        history: Box::new(range),
    }))
}
