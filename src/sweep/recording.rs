//! Recording a case into MCAP (DESIGN §6) while it runs.
//!
//! The simulation thread only copies samples into message structs and hands them over a bounded channel; a
//! writer thread encodes (JSON), compresses (zstd) and writes them, and computes the recorded oil-film pressure
//! fields with the exact FEM. On two cores this keeps the recording off the simulation's critical path.

use super::case::{CaseSink, CaseSummary, Setup};
use crate::analysis::{ClassifySettings, MotionClass as Motion, classify_motion};
use crate::config::{DamperKind, RunConfig};
use crate::model::DIM;
use crate::record::{
    CaseInfo, CaseSummary as SummaryMsg, CavitationModel, DamperId, FloquetResult, LyapunovResult,
    MeshForceStats, MotionClass, PoincareSet, RecordError, RunInfo, SfdPressure, StateBlock, StateNames,
    StateRow, SweepDirection, WriteSummary, Writer, WriterOptions,
};
use crate::sfd::{Cavitation, EvaluatorMode, SfdForceModel, SfdParams};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{SyncSender, sync_channel};
use std::thread::JoinHandle;

/// Rows per `/state` message.
pub const BLOCK_ROWS: usize = 256;
/// Pressure-field instants recorded in the last period of each case (DESIGN §9).
pub const PRESSURE_INSTANTS: u32 = 8;

/// Errors of the recording thread.
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    /// Writing the file failed.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The film model for the pressure fields failed.
    #[error("pressure field: {0}")]
    Film(String),
    /// The writer thread could not be started or ended abnormally.
    #[error("recording thread: {0}")]
    Thread(String),
}

/// A message for the writer thread.
#[derive(Debug)]
pub enum Outgoing {
    #[allow(missing_docs)]
    Case(CaseInfo),
    #[allow(missing_docs)]
    State(StateBlock),
    #[allow(missing_docs)]
    Poincare(PoincareSet),
    /// A journal state whose film pressure field the writer thread computes (exact FEM) and records.
    Pressure {
        #[allow(missing_docs)]
        case_id: u32,
        #[allow(missing_docs)]
        damper: DamperId,
        #[allow(missing_docs)]
        t_s: f64,
        /// (x, y, ẋ, ẏ) in m and m/s.
        journal: [f64; 4],
    },
    #[allow(missing_docs)]
    Floquet(FloquetResult),
    #[allow(missing_docs)]
    Lyapunov(LyapunovResult),
    #[allow(missing_docs)]
    Summary(SummaryMsg),
}

/// The writer thread and its channel.
#[derive(Debug)]
pub struct Recorder {
    tx: Option<SyncSender<Outgoing>>,
    handle: Option<JoinHandle<Result<WriteSummary, RecorderError>>>,
    path: PathBuf,
}

fn cavitation_model(c: Cavitation) -> CavitationModel {
    match c {
        Cavitation::FullFilm => CavitationModel::FullFilm,
        Cavitation::Gumbel => CavitationModel::Gumbel,
        Cavitation::Reynolds => CavitationModel::Reynolds,
    }
}

fn write_all(
    mut w: Writer,
    rx: std::sync::mpsc::Receiver<Outgoing>,
    sfd: Option<SfdParams>,
) -> Result<WriteSummary, RecorderError> {
    let mut film = match sfd {
        Some(p) => Some((
            SfdForceModel::new(&SfdParams { mode: EvaluatorMode::Exact, ..p.clone() })
                .map_err(|e| RecorderError::Film(e.to_string()))?,
            p,
        )),
        None => None,
    };
    for m in rx {
        match m {
            Outgoing::Case(x) => w.write(&x)?,
            Outgoing::State(x) => w.write(&x)?,
            Outgoing::Poincare(x) => w.write(&x)?,
            Outgoing::Floquet(x) => w.write(&x)?,
            Outgoing::Lyapunov(x) => w.write(&x)?,
            Outgoing::Summary(x) => w.write(&x)?,
            Outgoing::Pressure { case_id, damper, t_s, journal: [x, y, vx, vy] } => {
                let Some((model, p)) = film.as_mut() else { continue };
                let f = model
                    .pressure_field(x, y, vx, vy)
                    .map_err(|e| RecorderError::Film(format!("at t = {t_s} s: {e}")))?;
                w.write(&SfdPressure {
                    case_id,
                    damper_id: damper,
                    t_s,
                    cavitation_model: cavitation_model(p.cavitation),
                    theta_rad: f.theta_rad,
                    z_m: f.z_m,
                    pressure_pa: f.p_pa,
                    eps: x.hypot(y) / p.clearance_m,
                    attitude_rad: y.atan2(x),
                    force_n: f.force_n,
                    peak_pa: f.peak_pressure_pa,
                    cavitated_fraction: f.cavitated_fraction,
                })?
            }
        };
    }
    Ok(w.finish()?)
}

impl Recorder {
    /// Create the file (errors surface here) and start the writer thread. `sfd` enables pressure fields.
    pub fn create(
        path: &Path,
        run: &RunInfo,
        interrupt: Arc<AtomicBool>,
        sfd: Option<SfdParams>,
    ) -> Result<Self, RecorderError> {
        let w = Writer::create(path, run, WriterOptions::default())?.with_interrupt(interrupt);
        // bounded: at most 64 messages (≈ 64 state blocks) in flight
        let (tx, rx) = sync_channel(64);
        let handle = std::thread::Builder::new()
            .name("gearsfd-record".into())
            .spawn(move || write_all(w, rx, sfd))
            .map_err(|e| RecorderError::Thread(e.to_string()))?;
        Ok(Self { tx: Some(tx), handle: Some(handle), path: path.to_path_buf() })
    }

    /// Hand a message to the writer thread.
    pub fn send(&self, m: Outgoing) -> Result<(), String> {
        match &self.tx {
            Some(tx) => tx
                .send(m)
                .map_err(|_| format!("the recording {} failed; see the final error", self.path.display())),
            None => Err("recorder already finished".into()),
        }
    }

    /// Close the channel, wait for the writer and finish the file.
    pub fn finish(mut self) -> Result<WriteSummary, RecorderError> {
        self.tx = None;
        match self.handle.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(RecorderError::Thread("panicked".into())),
            None => Err(RecorderError::Thread("already finished".into())),
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// Streams one case's samples into state blocks, stroboscopic points into a `/poincare` set, and asks for the
/// pressure fields at [`PRESSURE_INSTANTS`] instants of the last period.
#[derive(Debug)]
pub struct RecordingSink<'a> {
    rec: &'a Recorder,
    interrupt: Arc<AtomicBool>,
    case_id: u32,
    dt_s: f64,
    block: Vec<StateRow>,
    block_t0: f64,
    index: u64,
    pressure_at: Vec<u64>,
    with_film: bool,
    strobe_period_s: f64,
    poincare_t: Vec<f64>,
    poincare: Vec<StateRow>,
}

impl<'a> RecordingSink<'a> {
    /// A sink for case `case_id` recorded with `cfg.output` (periods × samples per period).
    pub fn new(
        rec: &'a Recorder,
        interrupt: Arc<AtomicBool>,
        cfg: &RunConfig,
        case_id: u32,
        period_s: f64,
        with_film: bool,
    ) -> Self {
        let spp = cfg.output.samples_per_period;
        let last = u64::from(cfg.output.periods - 1) * u64::from(spp);
        let n = PRESSURE_INSTANTS.min(spp);
        let mut pressure_at: Vec<u64> =
            (0..n).map(|k| last + (f64::from(k) * f64::from(spp) / f64::from(n)).round() as u64).collect();
        pressure_at.dedup();
        Self {
            rec,
            interrupt,
            case_id,
            dt_s: period_s / f64::from(spp),
            block: Vec::with_capacity(BLOCK_ROWS),
            block_t0: 0.0,
            index: 0,
            pressure_at,
            with_film,
            strobe_period_s: period_s,
            poincare_t: Vec::new(),
            poincare: Vec::new(),
        }
    }

    fn flush(&mut self) -> Result<(), String> {
        if self.block.is_empty() {
            return Ok(());
        }
        let rows = std::mem::replace(&mut self.block, Vec::with_capacity(BLOCK_ROWS));
        self.rec.send(Outgoing::State(StateBlock {
            case_id: self.case_id,
            t0_s: self.block_t0,
            dt_s: self.dt_s,
            state_names: StateNames,
            rows,
        }))
    }

    /// Send the last state block and the stroboscopic points; return the points for the classification.
    pub fn finish(mut self) -> Result<Vec<StateRow>, String> {
        self.flush()?;
        let points = self.poincare.clone();
        self.rec.send(Outgoing::Poincare(PoincareSet {
            case_id: self.case_id,
            strobe_period_s: self.strobe_period_s,
            state_names: StateNames,
            t_s: std::mem::take(&mut self.poincare_t),
            points: std::mem::take(&mut self.poincare),
        }))?;
        Ok(points)
    }
}

impl CaseSink for RecordingSink<'_> {
    fn state_sample(&mut self, t_s: f64, x: &[f64; DIM]) -> Result<(), String> {
        if self.interrupt.load(std::sync::atomic::Ordering::SeqCst) {
            return Err("interrupted".into());
        }
        if self.block.is_empty() {
            self.block_t0 = t_s;
        }
        self.block.push(*x);
        if self.with_film && self.pressure_at.binary_search(&self.index).is_ok() {
            for (damper, b) in [(DamperId::First, 0), (DamperId::Second, 4)] {
                let journal = [x[b], x[b + 2], x[b + 1], x[b + 3]];
                self.rec.send(Outgoing::Pressure { case_id: self.case_id, damper, t_s, journal })?;
            }
        }
        self.index += 1;
        if self.block.len() == BLOCK_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    fn poincare_point(&mut self, t_s: f64, x: &[f64; DIM]) -> Result<(), String> {
        self.poincare_t.push(t_s);
        self.poincare.push(*x);
        Ok(())
    }
}

/// The `/case` message of a case.
pub fn case_info(
    cfg: &RunConfig,
    setup: &Setup,
    case_id: u32,
    speed_rpm: f64,
    with_damper: bool,
    direction: SweepDirection,
) -> CaseInfo {
    let g = &cfg.gears;
    let wm = g.mesh_frequencies_rad_s(speed_rpm);
    let (integrator, steps) = match cfg.integrator.method {
        crate::config::Method::Rk4 => ("rk4", setup.rk4_steps_per_period(cfg, speed_rpm)),
        crate::config::Method::Dopri5 => ("dopri5", 0),
    };
    let label = match (with_damper, cfg.damper) {
        (false, _) | (true, DamperKind::None) => "without_sfd",
        (true, DamperKind::Sfd) => "with_sfd",
        (true, DamperKind::Linear) => "linear_damper",
    };
    CaseInfo {
        case_id,
        label: label.into(),
        sweep_direction: direction,
        speed_rpm,
        mesh_frequency_stage1_hz: wm[0] / std::f64::consts::TAU,
        mesh_frequency_stage2_hz: wm[1] / std::f64::consts::TAU,
        system_period_s: g.system_period_s(speed_rpm),
        length_scale_b1_m: g.half_backlash_m[0],
        time_scale_s: 1.0 / g.omega_n_rad_s(),
        integrator: integrator.into(),
        steps_per_period: steps,
        state_samples_per_period: cfg.output.samples_per_period,
        state_recorded_periods: cfg.output.periods,
    }
}

/// The `/summary` message of a case; the motion class from the recorded stroboscopic points unless a
/// stability analysis supplies it.
pub fn summary_message(
    case_id: u32,
    s: &CaseSummary,
    points: &[StateRow],
    stability: Option<(&str, Option<usize>, f64)>,
) -> SummaryMsg {
    let names = ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"];
    let short = ["x1", "y1", "x2", "y2", "x4", "y4"];
    let ppv_um = names.iter().zip(short).map(|(n, k)| ((*n).to_string(), s.ppv_um[k])).collect();
    let (class, period_n, lambda) = match stability {
        Some((class, n, lambda)) => (class.to_string(), n, Some(lambda)),
        None => match classify_motion(points, None, &ClassifySettings::default()).map(|r| r.class) {
            Ok(Motion::Periodic { n }) => ("periodic".into(), Some(n), None),
            Ok(Motion::QuasiPeriodic) => ("quasi_periodic".into(), None, None),
            Ok(Motion::Chaotic) => ("chaotic".into(), None, None),
            _ => ("unclassified".into(), None, None),
        },
    };
    let motion_class = match class.as_str() {
        "periodic" => MotionClass::Periodic,
        "quasi_periodic" => MotionClass::QuasiPeriodic,
        "chaotic" => MotionClass::Chaotic,
        _ => MotionClass::Unclassified,
    };
    let stats = |k: usize| MeshForceStats {
        mean_n: s.stages[k].mesh_force_n.mean,
        max_n: s.stages[k].mesh_force_n.max,
        dynamic_factor: s.stages[k].dynamic_factor,
        separated_fraction: s.stages[k].separated_fraction,
        back_contact_fraction: s.stages[k].back_side_fraction,
    };
    SummaryMsg {
        case_id,
        ppv_um,
        motion_class,
        period_n: if motion_class == MotionClass::Periodic { period_n.map(|n| n as u32) } else { None },
        lambda_max_1_s: lambda,
        mesh_force_stage1: stats(0),
        mesh_force_stage2: stats(1),
        squeeze_reynolds_number: s.squeeze_reynolds_number,
        steps: s.steps.accepted,
    }
}
