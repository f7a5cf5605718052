//! Message types of a gearsfd recording. Each struct mirrors one JSON Schema in `schemas/`
//! field for field (`tests/record_schema.rs` checks both directions); the schemas are the
//! contract, these structs are their Rust spelling.
//!
//! Every struct is read with `deny_unknown_fields`, so a file written by a newer, incompatible
//! producer fails loudly instead of silently losing data. Optional fields are omitted from the
//! JSON when absent (never written as `null`): a `null` in an encoded message can therefore only
//! come from a non-finite float, which the writer turns into [`RecordError::NonFinite`].
//!
//! [`RecordError::NonFinite`]: super::RecordError::NonFinite

use std::collections::BTreeMap;

use crate::vocab::{DamperKind, Direction, ExponentMethod, MotionClass};
use serde::de::{self, DeserializeOwned, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use serde::{Deserialize, Serialize};

/// Number of state coordinates (seed Eq. 23).
pub const STATE_DIM: usize = 16;

/// The 16 physical state names, in the order of the state vector (seed Eq. 23 order, SI units in
/// the names). Every `/state` row and Poincaré point is ordered like this.
pub const STATE_NAMES: [&str; STATE_DIM] = [
    "x1_m", "vx1_m_s", "y1_m", "vy1_m_s", "x2_m", "vx2_m_s", "y2_m", "vy2_m_s", "x4_m", "vx4_m_s", "y4_m",
    "vy4_m_s", "xr1_m", "vxr1_m_s", "xr2_m", "vxr2_m_s",
];

/// One physical state vector, ordered as [`STATE_NAMES`] (m and m/s).
pub type StateRow = [f64; STATE_DIM];

/// A message type of the recording: its topic, its schema (embedded from `schemas/` at compile
/// time) and what the writer needs for the log_time convention.
pub trait RecordMessage: Serialize + DeserializeOwned + std::fmt::Debug {
    /// MCAP topic of the channel carrying this message type.
    const TOPIC: &'static str;
    /// MCAP schema name (the schema's `title`), e.g. `gearsfd.StateBlock`.
    const SCHEMA_NAME: &'static str;
    /// The JSON Schema text, as in `schemas/`.
    const SCHEMA_JSON: &'static str;
    /// The case this message belongs to; `None` for sweep-level messages.
    fn case_id(&self) -> Option<u32>;
    /// Simulated time in s the message refers to, used for log_time; `None` for results that
    /// describe the whole case (they are placed after the case's last timed message).
    fn time_s(&self) -> Option<f64>;
    /// Cross-field invariants the schema cannot express (lengths that must agree). Returns a
    /// description of the first violation.
    fn invariant_violation(&self) -> Option<String> {
        None
    }
}

/// The fixed `state_names` field: serialises as the 16 [`STATE_NAMES`] and refuses any other
/// list on reading (parse, don't validate).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StateNames;

impl Serialize for StateNames {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut seq = serializer.serialize_seq(Some(STATE_DIM))?;
        for name in STATE_NAMES {
            seq.serialize_element(name)?;
        }
        seq.end()
    }
}

impl<'de> Deserialize<'de> for StateNames {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct NamesVisitor;
        impl<'de> Visitor<'de> for NamesVisitor {
            type Value = StateNames;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "the 16 gearsfd state names {STATE_NAMES:?}")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<StateNames, A::Error> {
                let mut i = 0;
                while let Some(name) = seq.next_element::<String>()? {
                    if STATE_NAMES.get(i) != Some(&name.as_str()) {
                        return Err(de::Error::custom(format!(
                            "state_names[{i}] is {name:?}, expected the fixed order {STATE_NAMES:?}"
                        )));
                    }
                    i += 1;
                }
                if i != STATE_DIM {
                    return Err(de::Error::invalid_length(i, &self));
                }
                Ok(StateNames)
            }
        }
        deserializer.deserialize_seq(NamesVisitor)
    }
}

/// `/case`: one simulated case. Written before every other message of the case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseInfo {
    /// Case identifier, unique within the recording.
    pub case_id: u32,
    /// Support variant, e.g. `"with_sfd"` / `"without_sfd"`.
    pub label: String,
    /// Sweep direction the case belongs to (`"none"` for a single run).
    #[serde(with = "crate::vocab::direction_or_none")]
    pub sweep_direction: Option<Direction>,
    /// Input shaft speed in rpm.
    pub speed_rpm: f64,
    /// Stage-1 mesh frequency in Hz.
    pub mesh_frequency_stage1_hz: f64,
    /// Stage-2 mesh frequency in Hz.
    pub mesh_frequency_stage2_hz: f64,
    /// System period T in s (docs/model.md, correction 5).
    pub system_period_s: f64,
    /// Length scale b1 (half backlash of stage 1) in m.
    pub length_scale_b1_m: f64,
    /// Time scale 1/ωn in s.
    pub time_scale_s: f64,
    /// Integrator name, e.g. `"rk4"`, `"dopri5"`.
    pub integrator: String,
    /// Integrator steps per system period (0 for adaptive integrators).
    pub steps_per_period: u32,
    /// Samples per system period in this case's `/state` history.
    pub state_samples_per_period: u32,
    /// System periods recorded in `/state`.
    pub state_recorded_periods: u32,
    /// v2: damper model at both locations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damper: Option<DamperKind>,
    /// v2: index of the continuation chain in the plan (absent for a single run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain_index: Option<u32>,
    /// v3: the configuration value of a map chain (absent outside maps, and for chains planned once).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<CaseChain>,
    /// v2: index of the point along its chain (0 = first speed of the chain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point_index: Option<u32>,
    /// v2: where the case started.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<CaseStart>,
    /// v2: statistics window in system periods.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_periods: Option<u32>,
    /// v2: stroboscopic points of the case.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poincare_points: Option<u32>,
}

/// The configuration value of a map chain (`/case.chain`, `/sweep.chain`, v3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseChain {
    /// The varied key with its index path, e.g. `supports.cage_stiffness_n_m[*]`.
    pub key: String,
    /// Its value in the unit of the key.
    pub value: f64,
}

/// Where a case started (`/case.start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaseStart {
    /// The static equilibrium, with the full automatic transient.
    Static,
    /// The seed's 0.1 in every dimensionless component.
    Seed,
    /// The previous point's end state (continuation).
    Handover,
}

/// `/state`: a block of equally spaced samples; row i is at `t0_s + i·dt_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateBlock {
    /// Case identifier.
    pub case_id: u32,
    /// Time of the first row in s.
    pub t0_s: f64,
    /// Sampling interval in s.
    pub dt_s: f64,
    /// Always [`STATE_NAMES`].
    pub state_names: StateNames,
    /// Physical state rows (m, m/s), ordered as [`STATE_NAMES`].
    pub rows: Vec<StateRow>,
}

/// `/poincare`: stroboscopic points of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoincareSet {
    /// Case identifier.
    pub case_id: u32,
    /// Strobe interval in s (the system period).
    pub strobe_period_s: f64,
    /// Always [`STATE_NAMES`].
    pub state_names: StateNames,
    /// Time of each point in s.
    pub t_s: Vec<f64>,
    /// One full physical state per strobe time.
    pub points: Vec<StateRow>,
}

/// Squeeze-film damper identifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DamperId {
    /// Damper 1: gear-1 journal.
    First,
    /// Damper 2: intermediate shaft journal.
    Second,
}

impl Serialize for DamperId {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(match self {
            DamperId::First => 1,
            DamperId::Second => 2,
        })
    }
}

impl<'de> Deserialize<'de> for DamperId {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        match u8::deserialize(deserializer)? {
            1 => Ok(DamperId::First),
            2 => Ok(DamperId::Second),
            other => Err(de::Error::custom(format!("damper_id is {other}, expected 1 or 2"))),
        }
    }
}

/// Cavitation model of an SFD solve (docs/sfd.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CavitationModel {
    /// 2π film, no clamp.
    FullFilm,
    /// π film: p < p_cav set to p_cav after solving.
    Gumbel,
    /// Reynolds (LCP) conditions.
    Reynolds,
}

/// `/sfd/pressure`: one damper's film pressure field at one instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SfdPressure {
    /// Case identifier.
    pub case_id: u32,
    /// Which damper.
    pub damper_id: DamperId,
    /// Time of the instant in s.
    pub t_s: f64,
    /// Cavitation model of the solve.
    pub cavitation_model: CavitationModel,
    /// Circumferential grid in rad (n_theta nodes, 2π not repeated).
    pub theta_rad: Vec<f64>,
    /// Axial grid in m (n_z nodes).
    pub z_m: Vec<f64>,
    /// Gauge pressure in Pa, row-major n_theta × n_z.
    pub pressure_pa: Vec<f64>,
    /// Eccentricity ratio e/c.
    pub eps: f64,
    /// Attitude angle of the journal displacement in rad.
    pub attitude_rad: f64,
    /// Film force on the journal [fx, fy] in N.
    pub force_n: [f64; 2],
    /// Peak gauge pressure in Pa.
    pub peak_pa: f64,
    /// Fraction of film nodes at or below the cavitation pressure.
    pub cavitated_fraction: f64,
}

impl SfdPressure {
    /// Pressure at grid node (i_theta, j_z), if inside the grid.
    pub fn pressure_at_pa(&self, i_theta: usize, j_z: usize) -> Option<f64> {
        if i_theta >= self.theta_rad.len() || j_z >= self.z_m.len() {
            return None;
        }
        self.pressure_pa.get(i_theta * self.z_m.len() + j_z).copied()
    }
}

/// Floquet classification (seed §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bifurcation {
    /// All |μ| < 1: stable.
    None,
    /// A real μ > 1 (fold).
    SaddleNode,
    /// A real μ < −1.
    PeriodDoubling,
    /// A complex pair outside the unit circle (the seed's "Hopf").
    NeimarkSacker,
    /// v2: the largest |μ| equals 1 within the tolerance (a bifurcation point or a non-hyperbolic orbit).
    Marginal,
}

/// The role of a Floquet result (`/stability/floquet.role`, v2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FloquetRole {
    /// The periodic orbit of the observed motion (shooting from the end state).
    Attractor,
    /// The orbit continued by shooting from the previous speed's family orbit (stable or not).
    Family,
    /// The seed's monodromy from the end state (an orbit only when the motion is periodic).
    SteadyState,
    /// Where the previous point's family ended when it did not continue to this point (the last orbit
    /// Newton converged on, bisecting toward this point; its speed in `at_speed_rpm`).
    FamilyEnd,
}

/// A bifurcation located between two speeds of a sweep (never [`Bifurcation::None`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BifurcationKind {
    /// Fold.
    SaddleNode,
    /// Flip.
    PeriodDoubling,
    /// Secondary Hopf.
    NeimarkSacker,
}

/// Source of the monodromy matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FloquetMethod {
    /// Φ(nT) along the settled trajectory (the seed's method).
    SteadyState,
    /// At the Newton-converged periodic orbit.
    Shooting,
}

/// `/stability/floquet`: Floquet multipliers of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloquetResult {
    /// Case identifier.
    pub case_id: u32,
    /// Source of the monodromy matrix.
    pub method: FloquetMethod,
    /// Orbit period in system periods.
    pub period_n: u32,
    /// Real parts of the multipliers, by decreasing modulus.
    pub multipliers_re: Vec<f64>,
    /// Imaginary parts, same order.
    pub multipliers_im: Vec<f64>,
    /// Largest |μ|.
    pub max_modulus: f64,
    /// Classification.
    pub bifurcation: Bifurcation,
    /// The seed paper's wording of the classification.
    pub seed_wording: String,
    /// Shooting (or return) residual of the dimensionless state.
    pub orbit_residual: f64,
    /// Newton iterations (0 for the steady-state method).
    pub newton_iterations: u32,
    /// Relative check |∏μ − exp(∫tr J)| / exp(∫tr J).
    pub precision: f64,
    /// v2: which orbit these multipliers belong to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<FloquetRole>,
    /// v2: whether the monodromy is that of a periodic orbit (false for the steady-state monodromy of
    /// non-periodic motion: such multipliers are never used for events).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic_orbit: Option<bool>,
    /// v2: family only: continued from the previous point's family orbit (false: a new family).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continued: Option<bool>,
    /// v2: point on the orbit at phase 0, dimensionless (seed Eq. 23 order and scaling), for attractor and
    /// family orbits; resume continues the family from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orbit_state: Option<[f64; STATE_DIM]>,
    /// v2: `family_end` only: the speed of that orbit in rpm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_speed_rpm: Option<f64>,
}

/// Running exponents of a Lyapunov computation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LyapunovHistory {
    /// Accumulated time of each row in s.
    pub time_s: Vec<f64>,
    /// Running exponents in 1/s at each time.
    pub exponents_1_s: Vec<Vec<f64>>,
}

/// `/stability/lyapunov`: Lyapunov spectrum of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LyapunovResult {
    /// Case identifier.
    pub case_id: u32,
    /// v5: how the exponents were obtained (absent before version 5: the QR spectrum).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<ExponentMethod>,
    /// v5: period multiple n of the certified orbit (`method = floquet` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_n: Option<u32>,
    /// Exponents in 1/s, decreasing.
    pub exponents_1_s: Vec<f64>,
    /// Exponents per system period (λ·T).
    pub exponents_per_period: Vec<f64>,
    /// Sum of the exponents in 1/s.
    pub sum_1_s: f64,
    /// Time average of tr J in 1/s.
    pub mean_trace_1_s: f64,
    /// Periods of tangent-frame settling before accumulation (QR only; absent for `floquet`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_periods: Option<u32>,
    /// Periods of accumulation (QR only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accumulated_periods: Option<u32>,
    /// Convergence estimate of the leading exponent in 1/s (QR only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convergence_1_s: Option<f64>,
    /// Convergence history (QR only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history: Option<LyapunovHistory>,
    /// v2: spread of each exponent in 1/s (max − min of its running estimate over the last half of the
    /// history: a full range; QR only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread_1_s: Option<Vec<f64>>,
    /// v2: spread in 1/s of the running mean of the first two exponents (the estimate of a complex leading
    /// pair), over the last half of the history (absent with one exponent; QR only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair_spread_1_s: Option<f64>,
    /// v2: doublings of the accumulation by the adaptive extension (QR only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extensions: Option<u32>,
    /// v2: started on the attractor's converged periodic orbit (else from the end state; QR only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_orbit: Option<bool>,
}

impl LyapunovResult {
    /// How the exponents were obtained (files before version 5 hold QR spectra only).
    pub fn method(&self) -> ExponentMethod {
        self.method.unwrap_or(ExponentMethod::Qr)
    }

    /// The spread of λ1 in 1/s, as the class rule reads it: 0 for Floquet-derived exponents (not a running
    /// estimate), `spread_1_s[0]` for a QR spectrum, ∞ when a QR spectrum has none (version 1).
    pub fn leading_spread_1_s(&self) -> f64 {
        match self.method() {
            ExponentMethod::Floquet => 0.0,
            ExponentMethod::Qr => {
                self.spread_1_s.as_ref().and_then(|s| s.first().copied()).unwrap_or(f64::INFINITY)
            }
        }
    }
}

/// Dynamic mesh force statistics of one stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshForceStats {
    /// Mean mesh force in N.
    pub mean_n: f64,
    /// Maximum mesh force in N.
    pub max_n: f64,
    /// Max / static mesh force.
    pub dynamic_factor: f64,
    /// Fraction of time with separated teeth.
    pub separated_fraction: f64,
    /// Fraction of time in back-side contact.
    pub back_contact_fraction: f64,
    /// v2: peak-to-peak dynamic transmission error x_r in µm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dte_ppv_um: Option<f64>,
    /// v2: tooth-impact regime.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_regime: Option<ImpactRegime>,
}

/// Tooth-impact regime of a stage (Kahraman & Singh 1990).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImpactRegime {
    /// Drive-side contact throughout.
    None,
    /// Separation without back-side contact.
    SingleSided,
    /// Separation and back-side contact.
    DoubleSided,
}

/// How a case's transient ended (`/summary.transient`, v2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransientInfo {
    /// Discarded system periods.
    pub periods: u64,
    /// Discarded duration in s.
    pub duration_s: f64,
    /// `poincare_settled`, `time_constants` or `cap`.
    pub ended_by: TransientEndedBy,
    /// Whether the stroboscopic points repeated.
    pub settled: bool,
    /// Period multiple of the repetition, when settled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_period_n: Option<u32>,
    /// Periods added beyond the cap by the extension.
    pub extended_periods: u64,
}

/// Why a transient ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TransientEndedBy {
    /// Successive stroboscopic points repeated.
    PoincareSettled,
    /// The full automatic transient elapsed.
    TimeConstants,
    /// The continuation cap (possibly extended) elapsed.
    Cap,
    /// v5: the motion reached the continued stable orbit.
    ContinuedOrbit,
}

/// Force transmitted to the housing by one support (`/summary.support_force`, v2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportForceStats {
    /// Mean force [fx, fy] in N (the static load).
    pub mean_n: [f64; 2],
    /// Peak-to-peak of the x and y components in N.
    pub ppv_n: [f64; 2],
    /// RMS of the dynamic part |F − F̄| in N.
    pub rms_dynamic_n: f64,
    /// Largest |F| in N.
    pub max_n: f64,
}

/// Film results at one damper (`/summary.film`, v2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmStats {
    /// Largest eccentricity ratio (SFD only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_eccentricity_ratio: Option<f64>,
    /// Largest film force magnitude in N.
    pub max_force_n: f64,
    /// Mean power dissipated by the film in W (≥ 0 for a passive film).
    pub dissipated_power_w: f64,
}

/// `/summary`: scalar results of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSummary {
    /// Case identifier.
    pub case_id: u32,
    /// Peak-to-peak value in µm per lateral displacement, keyed by state name.
    pub ppv_um: BTreeMap<String, f64>,
    /// Motion class.
    pub motion_class: MotionClass,
    /// Period multiple, present only for periodic motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_n: Option<u32>,
    /// Leading Lyapunov exponent in 1/s, if computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_max_1_s: Option<f64>,
    /// Stage-1 mesh force statistics.
    pub mesh_force_stage1: MeshForceStats,
    /// Stage-2 mesh force statistics.
    pub mesh_force_stage2: MeshForceStats,
    /// Squeeze-film Reynolds number ρωc²/μ, absent without SFD.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub squeeze_reynolds_number: Option<f64>,
    /// Integrator steps of the case.
    pub steps: u64,
    /// v2: peak-to-peak in µm of each lateral displacement over the recorded `/state` samples (what a
    /// reader recomputes from the file); `ppv_um` is dense over the window.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ppv_recorded_um: Option<BTreeMap<String, f64>>,
    /// v2: statistics window in system periods.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_periods: Option<u32>,
    /// v2: how the transient ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transient: Option<TransientInfo>,
    /// v2: why the motion is classified as it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion_reason: Option<String>,
    /// v2: distinct clusters of the stroboscopic points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clusters: Option<u32>,
    /// v2: nearest-neighbour divergence rate of the stroboscopic points (per point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub divergence_rate: Option<f64>,
    /// v2: correlation dimension of the stroboscopic points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation_dimension: Option<f64>,
    /// v2: force transmitted to the housing at damper 1, damper 2 and the gear-4 bearing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support_force: Option<[SupportForceStats; 3]>,
    /// v2: film results at damper 1 and damper 2 (absent without film).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub film: Option<[FilmStats; 2]>,
    /// v2: dimensionless state at the end of the case (phase 0; seed Eq. 23 order and scaling): where the
    /// next speed of a chain starts, and where resume starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_state: Option<[f64; STATE_DIM]>,
}

/// Why a sweep point failed (`/failure.kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// A damper journal reached the eccentricity limit (the film closed).
    FilmEccentricityLimit,
    /// The state became NaN or infinite.
    NonFiniteState,
    /// The step budget was exhausted.
    StepLimit,
    /// The adaptive step size underflowed.
    StepSizeUnderflow,
    /// An inner solver failed.
    Solver,
    /// Anything else.
    Other,
}

/// `/failure` (v2): a sweep point that failed. Its case has a `/case` message and this one, no
/// `/summary`; the chain continued from the last good state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFailure {
    /// Case identifier.
    pub case_id: u32,
    /// Kind of failure.
    pub kind: FailureKind,
    /// The error, naming the quantity, its value and the allowed range.
    pub message: String,
}

/// A jump of the response seen in a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Jump {
    /// Sweep direction.
    pub direction: Direction,
    /// Speed in rpm of the last case before the jump (in sweep order).
    pub from_rpm: f64,
    /// Speed in rpm of the first case after the jump.
    pub to_rpm: f64,
    /// State name of the coordinate whose PPV jumps most (relative change).
    pub coordinate: String,
    /// PPV before the jump in µm.
    pub from_ppv_um: f64,
    /// PPV after the jump in µm.
    pub to_ppv_um: f64,
}

/// Whether a bifurcation event loses or regains stability along the sweep direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StabilityChange {
    /// Stable before, unstable after.
    Loss,
    /// Unstable before, stable after (multipliers re-entering the unit circle).
    Gain,
}

/// How an event was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventSource {
    /// The continued family orbit changed stability between adjacent speeds.
    StabilityChange,
    /// The family stopped converging at a jump with its leading multiplier real and near 1 (a fold).
    FamilyLost,
}

/// A bifurcation located between two consecutive speeds along the continued orbit family.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BifurcationEvent {
    /// Sweep direction.
    pub direction: Direction,
    /// Lower end of the speed interval in rpm.
    pub speed_lo_rpm: f64,
    /// Upper end of the speed interval in rpm.
    pub speed_hi_rpm: f64,
    /// Bifurcation type, from the critical multiplier on the unstable side.
    pub bifurcation: BifurcationKind,
    /// Loss or gain of stability in the sweep direction.
    pub change: StabilityChange,
    /// How it was found.
    pub source: EventSource,
    /// Critical multiplier [re, im] on the unstable side (for a fold from a lost family: the last one).
    pub critical_multiplier: [f64; 2],
    /// Refined speed in rpm (bisection along the family; `--refine`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refined_speed_rpm: Option<f64>,
    /// Critical multiplier [re, im] at the refined speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refined_multiplier: Option<[f64; 2]>,
}

/// A speed range [lo, hi] in rpm of one sweep direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedRange {
    /// Sweep direction.
    pub direction: Direction,
    /// First speed of the range in rpm.
    pub lo_rpm: f64,
    /// Last speed of the range in rpm.
    pub hi_rpm: f64,
}

/// A range of one motion class along a sweep direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassRange {
    /// Sweep direction.
    pub direction: Direction,
    /// Motion class (`unclassified` also for failed points' neighbours never).
    pub class: MotionClass,
    /// Period multiple n for periodic ranges.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_n: Option<u32>,
    /// First speed in rpm.
    pub lo_rpm: f64,
    /// Last speed in rpm.
    pub hi_rpm: f64,
}

/// Why forward and backward attractors differ at a speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BistableReason {
    /// The motion classes differ.
    Class,
    /// Both periodic with different periods n.
    Period,
    /// Both period-n, Hausdorff distance between the n-point sets above tolerance.
    Orbit,
    /// Both non-periodic, some lateral PPV differs by more than the tolerance.
    Amplitude,
}

/// A bistable speed range: forward and backward attractors differ at every grid speed in [lo, hi].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BistableRange {
    /// First differing speed in rpm.
    pub lo_rpm: f64,
    /// Last differing speed in rpm.
    pub hi_rpm: f64,
    /// Why they differ at the first speed.
    pub reason: BistableReason,
}

/// The largest value of a per-case quantity over a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepMax {
    /// Quantity: a state name for a PPV (`x1_m`), or `support_1`, `support_2`, `gear4_bearing` for the
    /// transmitted force (largest |F|).
    pub quantity: String,
    /// Sweep direction.
    pub direction: Direction,
    /// Speed in rpm.
    pub speed_rpm: f64,
    /// Value (µm for a PPV, N for a force).
    pub value: f64,
}

/// `/sweep` (v2): sweep-level results of one damper variant, computed from its cases (forward and backward).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepResult {
    /// Damper variant.
    pub damper: DamperKind,
    /// Support label (matches the `/case` label).
    pub label: String,
    /// Speeds in rpm, increasing.
    pub speeds_rpm: Vec<f64>,
    /// Case id per speed of the forward sweep (same order as `speeds_rpm`; empty without it).
    pub forward_case_ids: Vec<u32>,
    /// Case id per speed of the backward sweep (same order as `speeds_rpm`).
    pub backward_case_ids: Vec<u32>,
    /// Cases that failed.
    pub failed_case_ids: Vec<u32>,
    /// Ranges of constant motion class (and period) per direction.
    pub class_ranges: Vec<ClassRange>,
    /// Chaotic ranges per direction.
    pub chaotic_ranges: Vec<SpeedRange>,
    /// Bistable ranges.
    pub bistable_ranges: Vec<BistableRange>,
    /// Jumps of the response.
    pub jumps: Vec<Jump>,
    /// Bifurcations along the continued orbit family.
    pub bifurcation_events: Vec<BifurcationEvent>,
    /// Largest PPV per lateral coordinate and largest transmitted force per support, per direction.
    pub maxima: Vec<SweepMax>,
    /// v3: the configuration value of a map's chains (absent outside maps, and for chains planned once).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<CaseChain>,
}

/// Spacing of a map's values (`/map.scale`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapScale {
    /// Equally spaced values.
    Linear,
    /// Equally spaced logarithms.
    Log,
}

/// Where a map cell's max|μ| comes from (`/map` `multiplier_role`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MultiplierRole {
    /// The Newton-converged orbit of the observed motion.
    Attractor,
    /// The seed's monodromy along the settled trajectory.
    SteadyState,
}

/// One point of a map (`/map` cells).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapCell {
    /// The point failed (only `motion_class` = unclassified then).
    pub failed: bool,
    /// Motion class.
    pub motion_class: MotionClass,
    /// Period n of periodic motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_n: Option<u32>,
    /// Leading Lyapunov exponent in 1/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_1_s: Option<f64>,
    /// Largest Floquet multiplier modulus.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_multiplier: Option<f64>,
    /// The Floquet result `max_multiplier` comes from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multiplier_role: Option<MultiplierRole>,
    /// PPV of x1 in µm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ppv_x1_um: Option<f64>,
    /// PPV of y1 in µm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ppv_y1_um: Option<f64>,
    /// Largest transmitted |F| in N at damper 1, damper 2, the gear-4 bearing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support_force_max_n: Option<[f64; 3]>,
}

/// The grids of one direction of a map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapLayer {
    /// Sweep direction.
    pub direction: Direction,
    /// Case id per cell, `[value][speed]`.
    pub case_ids: Vec<Vec<u32>>,
    /// Results per cell, `[value][speed]`.
    pub cells: Vec<Vec<MapCell>>,
}

/// `/map` (v3): the stability map of one damper variant over (value × speed), both directions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapResult {
    /// Damper variant.
    pub damper: DamperKind,
    /// Support label (as `/case`).
    pub label: String,
    /// The varied key with its index path.
    pub key: String,
    /// Spacing of the values.
    pub scale: MapScale,
    /// The values (rows), increasing.
    pub values: Vec<f64>,
    /// Whether this damper's cases depend on the key (false: one chain pair, repeated in every row).
    pub depends_on_key: bool,
    /// Speeds in rpm (columns), increasing.
    pub speeds_rpm: Vec<f64>,
    /// One layer per direction (forward first).
    pub directions: Vec<MapLayer>,
    /// Bistable flag per cell, `[value][speed]` (empty unless both directions ran).
    pub bistable: Vec<Vec<bool>>,
}

/// One mode of `/modes` (v4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeInfo {
    /// Natural frequency |s|/2π in Hz of an eigenvalue pair s of the linearised system.
    pub frequency_hz: f64,
    /// Damping ratio −Re(s)/|s|.
    pub damping_ratio: f64,
}

/// `/modes` (v4): the linearised model's modes of one configuration of the recording (mean mesh
/// stiffness, no film force), for a Campbell diagram without the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModesResult {
    /// The map chain value these modes belong to (absent outside maps and for chains planned once).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<CaseChain>,
    /// Stage-1 and stage-2 mesh frequency per rpm of the input shaft (Hz/rpm).
    pub mesh_frequency_per_rpm_hz: [f64; 2],
    /// The modes by increasing frequency.
    pub modes: Vec<ModeInfo>,
}

macro_rules! record_message {
    ($ty:ty, $topic:literal, $name:literal, $file:literal,
     case = |$m:ident| $case:expr, time = |$t:ident| $time:expr) => {
        impl RecordMessage for $ty {
            const TOPIC: &'static str = $topic;
            const SCHEMA_NAME: &'static str = $name;
            const SCHEMA_JSON: &'static str = include_str!(concat!("../../schemas/", $file));
            fn case_id(&self) -> Option<u32> {
                let $m = self;
                $case
            }
            fn time_s(&self) -> Option<f64> {
                let $t = self;
                $time
            }
            fn invariant_violation(&self) -> Option<String> {
                invariant_violation_of(self)
            }
        }
    };
}

record_message!(
    CaseInfo,
    "/case",
    "gearsfd.Case",
    "case.json",
    case = |m| Some(m.case_id),
    time = |_m| Some(0.0)
);
record_message!(
    StateBlock,
    "/state",
    "gearsfd.StateBlock",
    "state_block.json",
    case = |m| Some(m.case_id),
    time = |m| Some(m.t0_s)
);
record_message!(
    PoincareSet,
    "/poincare",
    "gearsfd.PoincareSet",
    "poincare.json",
    case = |m| Some(m.case_id),
    time = |m| m.t_s.last().copied()
);
record_message!(
    SfdPressure,
    "/sfd/pressure",
    "gearsfd.SfdPressure",
    "sfd_pressure.json",
    case = |m| Some(m.case_id),
    time = |m| Some(m.t_s)
);
record_message!(
    FloquetResult,
    "/stability/floquet",
    "gearsfd.FloquetResult",
    "floquet.json",
    case = |m| Some(m.case_id),
    time = |_m| None
);
record_message!(
    LyapunovResult,
    "/stability/lyapunov",
    "gearsfd.LyapunovResult",
    "lyapunov.json",
    case = |m| Some(m.case_id),
    time = |_m| None
);
record_message!(
    CaseSummary,
    "/summary",
    "gearsfd.CaseSummary",
    "summary.json",
    case = |m| Some(m.case_id),
    time = |_m| None
);
record_message!(
    CaseFailure,
    "/failure",
    "gearsfd.CaseFailure",
    "failure.json",
    case = |m| Some(m.case_id),
    time = |_m| None
);
record_message!(
    SweepResult,
    "/sweep",
    "gearsfd.SweepResult",
    "sweep.json",
    case = |_m| None,
    time = |_m| None
);
record_message!(MapResult, "/map", "gearsfd.MapResult", "map.json", case = |_m| None, time = |_m| None);
record_message!(
    ModesResult,
    "/modes",
    "gearsfd.ModesResult",
    "modes.json",
    case = |_m| None,
    time = |_m| None
);

/// Cross-field checks per message type (lengths the schemas cannot tie together).
trait Invariants {
    fn violation(&self) -> Option<String> {
        None
    }
}

fn invariant_violation_of<T: Invariants>(m: &T) -> Option<String> {
    m.violation()
}

impl Invariants for CaseInfo {}
impl Invariants for StateBlock {
    fn violation(&self) -> Option<String> {
        self.rows.is_empty().then(|| "rows is empty".to_owned())
    }
}
impl Invariants for PoincareSet {
    fn violation(&self) -> Option<String> {
        (self.t_s.len() != self.points.len())
            .then(|| format!("t_s has {} entries but points has {}", self.t_s.len(), self.points.len()))
    }
}
impl Invariants for SfdPressure {
    fn violation(&self) -> Option<String> {
        let expected = self.theta_rad.len() * self.z_m.len();
        (self.pressure_pa.len() != expected || expected == 0).then(|| {
            format!(
                "pressure_pa has {} entries, expected n_theta·n_z = {}·{} = {expected} (> 0)",
                self.pressure_pa.len(),
                self.theta_rad.len(),
                self.z_m.len()
            )
        })
    }
}
impl Invariants for FloquetResult {
    fn violation(&self) -> Option<String> {
        (self.multipliers_re.len() != self.multipliers_im.len() || self.multipliers_re.is_empty()).then(
            || {
                format!(
                    "multipliers_re has {} entries and multipliers_im {} (must agree, > 0)",
                    self.multipliers_re.len(),
                    self.multipliers_im.len()
                )
            },
        )
    }
}
impl Invariants for LyapunovResult {
    fn violation(&self) -> Option<String> {
        let k = self.exponents_1_s.len();
        if k == 0 || k > STATE_DIM || self.exponents_per_period.len() != k {
            return Some(format!(
                "exponents_1_s has {k} entries and exponents_per_period {} (must agree, 1..=16)",
                self.exponents_per_period.len()
            ));
        }
        let qr_fields = [
            ("settle_periods", self.settle_periods.is_some()),
            ("accumulated_periods", self.accumulated_periods.is_some()),
            ("convergence_1_s", self.convergence_1_s.is_some()),
            ("history", self.history.is_some()),
        ];
        match self.method() {
            ExponentMethod::Floquet => {
                let more = [
                    ("spread_1_s", self.spread_1_s.is_some()),
                    ("pair_spread_1_s", self.pair_spread_1_s.is_some()),
                    ("extensions", self.extensions.is_some()),
                    ("from_orbit", self.from_orbit.is_some()),
                ];
                let present = qr_fields.iter().chain(&more).find(|(_, p)| *p);
                if let Some((name, _)) = present {
                    return Some(format!("{name} is present but method is \"floquet\" (QR fields only)"));
                }
                if self.period_n.is_none() {
                    return Some("period_n is absent but method is \"floquet\"".to_string());
                }
                return None;
            }
            ExponentMethod::Qr => {
                if let Some((name, _)) = qr_fields.iter().find(|(_, p)| !*p) {
                    return Some(format!("{name} is absent but method is \"qr\""));
                }
                if self.period_n.is_some() {
                    return Some("period_n is present but method is \"qr\" (floquet only)".to_string());
                }
            }
        }
        let h = self.history.as_ref()?;
        if h.time_s.len() != h.exponents_1_s.len() {
            return Some(format!(
                "history.time_s has {} entries but history.exponents_1_s {}",
                h.time_s.len(),
                h.exponents_1_s.len()
            ));
        }
        h.exponents_1_s.iter().position(|row| row.len() != k).map(|i| {
            format!("history.exponents_1_s[{i}] has {} entries, expected {k}", h.exponents_1_s[i].len())
        })
    }
}
impl Invariants for CaseSummary {}
impl Invariants for CaseFailure {}
impl Invariants for ModesResult {
    fn violation(&self) -> Option<String> {
        (self.modes.len() > STATE_DIM)
            .then(|| format!("modes has {} entries, at most {STATE_DIM}", self.modes.len()))
    }
}
impl Invariants for MapResult {
    fn violation(&self) -> Option<String> {
        let (nv, ns) = (self.values.len(), self.speeds_rpm.len());
        let shape = |name: &str, rows: Vec<usize>| {
            (rows.len() != nv || rows.iter().any(|&r| r != ns)).then(|| {
                format!("{name} must be {nv} rows (values) of {ns} entries (speeds), found rows of {rows:?}")
            })
        };
        for l in &self.directions {
            if let Some(v) = shape("case_ids", l.case_ids.iter().map(Vec::len).collect())
                .or_else(|| shape("cells", l.cells.iter().map(Vec::len).collect()))
            {
                return Some(v);
            }
        }
        if self.bistable.is_empty() {
            None
        } else {
            shape("bistable", self.bistable.iter().map(Vec::len).collect())
        }
    }
}
impl Invariants for SweepResult {
    fn violation(&self) -> Option<String> {
        let n = self.speeds_rpm.len();
        for (name, ids) in
            [("forward_case_ids", &self.forward_case_ids), ("backward_case_ids", &self.backward_case_ids)]
        {
            if !ids.is_empty() && ids.len() != n {
                return Some(format!("{name} has {} entries, speeds_rpm {n}", ids.len()));
            }
        }
        None
    }
}
