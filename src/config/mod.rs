//! The run configuration: the only TOML-aware code of the crate.
//!
//! A configuration is TOML in SI units with the unit in every key. [`RunConfig::from_toml_str`] parses and
//! validates in one pass: unknown keys, wrong types and wrong array lengths are refused while reading
//! ([`ConfigToml::from_toml_str`]), and every value is checked against the documented range of its key
//! (the table of `keys.rs`, which `gearsfd params` prints as a comment above each key). Every error is one
//! [`ConfigError`] line naming the key, the value and what is allowed. The default set (docs/parameters.md)
//! is embedded; `RunConfig::default().to_toml()` is what `gearsfd params` prints, and parsing it back gives
//! the same run.

mod de;
mod keys;

pub use de::MAX_CONFIG_BYTES;
pub use keys::{MAX_HARMONICS, MAX_PERIODS, MAX_RECORDED_SAMPLES, MAX_SWEEP_SPEEDS, fmt_value};

use crate::model::{Equations, GearParams, Harmonics};
use crate::sfd::{Cavitation, EndCondition, EvaluatorMode, SfdError, SfdParams};
use crate::vocab::{DamperKind, Direction};
use serde::{Deserialize, Serialize};

/// The configuration format version this build writes. Version 1 files (one `output.periods` for the
/// analysis window and the recorded history, no `[study]` section) are still read.
pub const SCHEMA_VERSION: u32 = 2;

/// Configuration versions this build reads.
pub const READABLE_SCHEMA_VERSIONS: [u32; 2] = [1, 2];

/// A configuration error. The text always names the key (or, for text that is not TOML, the line and
/// column), the value and the allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The text is not TOML at all (no key can be named): line, column and what the parser expected.
    #[error("configuration is not valid TOML: {0}")]
    Syntax(String),
    /// The text is longer than any configuration.
    #[error("configuration of {bytes} bytes: at most {max} bytes (`gearsfd params` prints about 6 kB)")]
    TooLarge {
        /// Bytes given (read).
        bytes: u64,
        /// The limit, [`MAX_CONFIG_BYTES`].
        max: u64,
    },
    /// A key that is unknown or missing, or a value of the wrong type, length or range.
    #[error("{key} = {value}: {allowed}")]
    Invalid {
        /// Dotted key, e.g. `gears.mass_kg[1]`.
        key: String,
        /// The offending value as written (`(missing)`, `(unknown key)` for key errors).
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

impl ConfigError {
    /// The key the error names (`None` for text that is not TOML or too large).
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Invalid { key, .. } => Some(key),
            Self::Syntax(_) | Self::TooLarge { .. } => None,
        }
    }
}

fn invalid(key: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> ConfigError {
    ConfigError::Invalid { key: key.into(), value: value.to_string(), allowed: allowed.into() }
}

/// Either the word `"auto"` or an explicit value (read by a visitor whose error says which values the key
/// takes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Auto<T> {
    /// An explicit value.
    Value(T),
    /// Chosen by the program (documented at the key).
    Word(AutoWord),
}

/// The literal `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutoWord {
    /// `"auto"`.
    Auto,
}

impl<T: Copy> Auto<T> {
    /// The explicit value, if any.
    pub fn value(&self) -> Option<T> {
        match self {
            Auto::Value(v) => Some(*v),
            Auto::Word(_) => None,
        }
    }
}

/// When a study point computes its Lyapunov exponents by the QR method (`[study] lyapunov`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LyapunovMode {
    /// QR spectrum except where the attractor is a certified stable periodic orbit, whose exponents are
    /// ln|μ_i|/(nT) of its Floquet multipliers (`case::stability` module docs).
    Auto,
    /// QR spectrum at every point (`true` in configurations written before `auto` existed).
    Always,
    /// No exponents (`false`; `--no-lyapunov`).
    Never,
}

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Classical RK4 with an integer number of steps per system period.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
}

/// Initial state of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialState {
    /// The static equilibrium under the mean load.
    Static,
    /// The seed's y0 = 0.1 in every dimensionless component (seed §3.1, step 1).
    Seed,
}

/// `[gears]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearsToml {
    /// z1, z2, z3, z4: each an integer in [5, 1000]; exactly 4.
    #[serde(deserialize_with = "de::fixed")]
    pub teeth: [u32; 4],
    /// Module of stage 1 and 2 (m), each in [1e-4, 0.1].
    #[serde(deserialize_with = "de::fixed")]
    pub module_m: [f64; 2],
    /// Pressure angle of stage 1 and 2 (degrees), each in (0, 45).
    #[serde(deserialize_with = "de::fixed")]
    pub pressure_angle_deg: [f64; 2],
    /// m1, m2, m3, m4 (kg), each in [1e-3, 1e4].
    #[serde(deserialize_with = "de::fixed")]
    pub mass_kg: [f64; 4],
    /// I1, I2, I3, I4 (kg m²), each in [1e-7, 1e3].
    #[serde(deserialize_with = "de::fixed")]
    pub inertia_kg_m2: [f64; 4],
}

/// `[mesh]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshToml {
    /// Mean mesh stiffness k_o of each stage (N/m), each in [1e5, 1e11].
    #[serde(deserialize_with = "de::fixed")]
    pub mean_stiffness_n_m: [f64; 2],
    /// TVMS harmonic amplitudes per stage, j = 1, 2, … (N/m): at most 32 per stage, each in [0, 1e11],
    /// summing to less than the stage's mean stiffness.
    #[serde(deserialize_with = "de::fixed")]
    pub stiffness_harmonics_n_m: [Vec<f64>; 2],
    /// TVMS harmonic phases (rad), one per amplitude, each in [−10, 10].
    #[serde(deserialize_with = "de::fixed")]
    pub stiffness_phases_rad: [Vec<f64>; 2],
    /// STE harmonic amplitudes per stage (m): at most 32 per stage, each in [0, 1e-3].
    #[serde(deserialize_with = "de::fixed")]
    pub ste_harmonics_m: [Vec<f64>; 2],
    /// STE harmonic phases (rad), one per amplitude, each in [−10, 10].
    #[serde(deserialize_with = "de::fixed")]
    pub ste_phases_rad: [Vec<f64>; 2],
    /// Half backlash b of each stage (m), each in [1e-7, 1e-3].
    #[serde(deserialize_with = "de::fixed")]
    pub half_backlash_m: [f64; 2],
    /// Mesh damping of each stage (N s/m), each in [0, 1e6].
    #[serde(deserialize_with = "de::fixed")]
    pub damping_n_s_m: [f64; 2],
    /// Keep mesh damping while the teeth are separated (seed Eq. (12)).
    pub damping_in_backlash: bool,
    /// `"corrected"` or `"as_printed"` (seed Eq. (8) sign, docs/model.md).
    pub equations: Equations,
}

/// `[supports]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportsToml {
    /// Squirrel-cage stiffness at gear 1 and the intermediate shaft (N/m), each in [1e4, 1e11].
    #[serde(deserialize_with = "de::fixed")]
    pub cage_stiffness_n_m: [f64; 2],
    /// Squirrel-cage damping (N s/m), each in [0, 1e6].
    #[serde(deserialize_with = "de::fixed")]
    pub cage_damping_n_s_m: [f64; 2],
    /// Gear-4 bearing stiffness (N/m), in [1e4, 1e11].
    pub gear4_stiffness_n_m: f64,
    /// Gear-4 bearing damping (N s/m), in [0, 1e6].
    pub gear4_damping_n_s_m: f64,
    /// Damper model: `"sfd"` (default), `"linear"` or `"none"`.
    pub damper: DamperKind,
    /// Linear damper coefficient at each location (N s/m), used when `damper = "linear"`; each in [0, 1e7].
    #[serde(deserialize_with = "de::fixed")]
    pub linear_damping_n_s_m: [f64; 2],
}

/// `[sfd]`: the squeeze-film damper at gear 1 and at the intermediate shaft (same design at both).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SfdToml {
    /// Journal radius R (m), in [1e-3, 1].
    pub radius_m: f64,
    /// Land length L (m), in [1e-4, 1].
    pub length_m: f64,
    /// Radial clearance c (m), in [1e-6, 1e-2] and below `radius_m`; with the film, the static load must
    /// leave it open (static e/c < 0.9).
    pub clearance_m: f64,
    /// Oil viscosity μ (Pa s), in [1e-4, 10].
    pub viscosity_pa_s: f64,
    /// Oil density ρ (kg/m³) in [100, 2e4], for the squeeze-film Reynolds number ρωc²/μ only (inertia is
    /// neglected).
    pub density_kg_m3: f64,
    /// `"open"` (p = 0 at z = ±L/2) or `"zero_flux"`.
    pub ends: EndCondition,
    /// `"gumbel"` (π film), `"full_film"` (2π) or `"reynolds"` (LCP; needs `mode = "exact"`).
    pub cavitation: Cavitation,
    /// Cavitation pressure (Pa gauge) in [−1e5, 0]; ≠ 0 with `"gumbel"` needs `mode = "exact"`.
    pub cavitation_pressure_pa: f64,
    /// Supply pressure at a central groove (Pa gauge; 0 = no groove) in [0, 1e7]; ≠ 0 needs
    /// `mode = "exact"` and an even `n_z`.
    pub supply_pressure_pa: f64,
    /// FEM cells around the circumference, in [8, 4096]; with `n_z`, the mesh must fit in 1 GiB and build
    /// its fast table in an estimated 20 s ([`crate::sfd::MESH_LIMIT`]).
    pub n_theta: usize,
    /// FEM cells along the land, in [2, 1024] (see `n_theta`).
    pub n_z: usize,
    /// Largest eccentricity ratio the model accepts, in (0, 1); beyond it a run stops with an error.
    pub eps_max: f64,
    /// `"fast"` (tables built from the FEM at start-up: Gümbel or full film with zero cavitation and supply
    /// pressure) or `"exact"` (one FEM solve per call).
    pub mode: EvaluatorMode,
}

impl SfdToml {
    fn params(&self) -> SfdParams {
        SfdParams {
            radius_m: self.radius_m,
            length_m: self.length_m,
            clearance_m: self.clearance_m,
            viscosity_pa_s: self.viscosity_pa_s,
            ends: self.ends,
            cavitation: self.cavitation,
            cavitation_pressure_pa: self.cavitation_pressure_pa,
            supply_pressure_pa: self.supply_pressure_pa,
            n_theta: self.n_theta,
            n_z: self.n_z,
            eps_max: self.eps_max,
            mode: self.mode,
        }
    }
}

/// `[load]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadToml {
    /// Input torque T1 (N m), in (0, 1e5].
    pub input_torque_n_m: f64,
    /// Output torque T2 (N m) in (0, 1e7]; must balance T1: T2 = T1 z2 z4/(z1 z3).
    pub output_torque_n_m: f64,
}

/// `[integrator]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorToml {
    /// `"rk4"` or `"dopri5"`.
    pub method: Method,
    /// RK4 steps per system period, an integer in [1, 1e6], or `"auto"`: at least `steps_per_mode_period`
    /// steps per period of the highest linearised natural frequency and
    /// 16 steps per period of the highest mesh harmonic (`case::MIN_STEPS_PER_MESH_HARMONIC`).
    pub steps_per_period: Auto<u32>,
    /// Minimum RK4 steps per period of the highest natural frequency, for `"auto"`; in [4, 1000].
    pub steps_per_mode_period: u32,
    /// Dopri5 absolute tolerance on the dimensionless state (seed: 1e-8), in [1e-14, 1e-2].
    pub abstol: f64,
    /// Dopri5 relative tolerance (seed: 1e-8), in [1e-14, 1e-2].
    pub reltol: f64,
    /// Transient to discard (s) in [0, 100], or `"auto"` = 5 time constants of the slowest linearised mode,
    /// at most 2 s (an undamped mode gets 2 s, ended early by the settle test); at least 2 system periods.
    pub transient_s: Auto<f64>,
    /// The transient also ends when two successive stroboscopic points agree to this relative tolerance, in
    /// [1e-15, 0.1].
    pub settle_tolerance: f64,
    /// `"static"` (equilibrium) or `"seed"` (0.1 in every component).
    pub initial_state: InitialState,
    /// Step budget of one case, transient and window together (an integer in [1, 1e10]).
    pub max_steps: u64,
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputToml {
    /// Version 1 only: system periods analysed and recorded after the transient (version 2 splits it
    /// into `window_periods` and `recorded_periods`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periods: Option<u32>,
    /// System periods after the transient over which peak-to-peak values and statistics are taken, in
    /// [1, 1e5].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_periods: Option<u32>,
    /// System periods of state history recorded (the last ones before the end of the case), in [0, 1e5];
    /// with `samples_per_period` at most [`MAX_RECORDED_SAMPLES`] samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorded_periods: Option<u32>,
    /// Samples per system period of the recorded history, in [1, 4096].
    pub samples_per_period: u32,
}

/// Output settings after validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputSettings {
    /// Statistics window (system periods).
    pub window_periods: u32,
    /// Recorded history (system periods).
    pub recorded_periods: u32,
    /// Samples per system period of the recorded history.
    pub samples_per_period: u32,
}

/// `[study]` (config version 2; absent in version 1 files, which get these defaults): the forward and
/// backward speed sweeps of `gearsfd study` and `gearsfd sweep`. Command-line flags override each key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StudyToml {
    /// Damper variants run side by side (distinct `"sfd"`, `"none"`, `"linear"`; at least one).
    pub dampers: Vec<DamperKind>,
    /// Sweep directions (distinct `"forward"`, `"backward"`; at least one).
    pub directions: Vec<Direction>,
    /// Statistics window per speed (system periods), in [2, 1e5].
    pub window_periods: u32,
    /// State history recorded per speed (system periods), in [0, 1e5].
    pub recorded_periods: u32,
    /// Stroboscopic points per speed, all recorded; the motion classification uses exactly this set. In
    /// [2, 1e5].
    pub poincare_points: u32,
    /// Transient cap under continuation (s) in (0, 100], or `"auto"` = the automatic transient of
    /// `integrator.transient_s` (5 time constants of the slowest linearised mode, at most 2 s).
    pub transient_cap_s: Auto<f64>,
    /// A continuation transient that reaches its cap unsettled is extended up to this multiple of the cap
    /// and recorded `settled = false` if it still has not settled. In [1, 100].
    pub transient_extension: u32,
    /// A continued point's transient ends once its stroboscopic state is within this fraction of the
    /// state's norm of the continued stable orbit's state (`ended_by = continued_orbit`), in [0, 1e-3];
    /// 0 = never (the full transient). The embedded presets write 1e-7; a configuration written before
    /// this key existed reads 0, so it keeps its numbers.
    #[serde(default)]
    pub transient_orbit_tolerance: f64,
    /// Lyapunov exponents: `"auto"` (QR spectrum except at certified stable orbits, whose exponents come
    /// from their multipliers), `"always"` (QR everywhere; `true`) or `"never"` (`false`).
    pub lyapunov: LyapunovMode,
    /// Number of Lyapunov exponents (1 … 16).
    pub lyapunov_exponents: u32,
    /// Settling periods of the tangent frame before accumulation, in [0, 1e6].
    pub lyapunov_settle_periods: u32,
    /// Accumulated periods of the first estimate, in [1, 1e6].
    pub lyapunov_periods: u32,
    /// Whenever the first estimate gives λ1 > 0, the accumulation doubles until two successive estimates
    /// agree within `lyapunov_agreement` (relative) or this many accumulated periods are reached; in
    /// [lyapunov_periods, 1e6].
    pub lyapunov_max_periods: u32,
    /// Relative agreement of two successive λ1 estimates that ends the extension, in (0, 1].
    pub lyapunov_agreement: f64,
    /// With `lyapunov = "auto"`, a converged stable orbit certifies its Floquet-derived exponents only if
    /// its largest multiplier modulus is at most this, in (0, 1): closer to the unit circle, the window's
    /// points settle slowly and a bifurcation may be near, so the QR spectrum runs.
    pub lyapunov_certify_max_modulus: f64,
    /// A point is chaotic only if λ1 exceeds max(2 × spread, this floor) (1/s, in [0, 1e6]) …
    pub chaos_floor_1_s: f64,
    /// … and the Poincaré set has a correlation dimension above this (in [0, 16]; and diverging neighbours).
    pub chaos_min_correlation_dimension: f64,
    /// Largest period multiple n tried by shooting (1 … 16).
    pub max_period: u32,
    /// Two period-n attractors differ when the Hausdorff distance between their n-point sets exceeds
    /// this fraction of the attractor size (dimensionless state), in (0, 1].
    pub bistable_tolerance: f64,
    /// Two non-periodic attractors differ when the PPV of some lateral coordinate differs by more than
    /// this fraction, in (0, 10].
    pub bistable_ppv_tolerance: f64,
    /// Bisect along the continued periodic orbit to locate each bifurcation event.
    pub refine: bool,
    /// Speed resolution of the refinement (rpm), in [1e-6, 1e4].
    pub refine_tolerance_rpm: f64,
}

impl Default for StudyToml {
    fn default() -> Self {
        Self {
            dampers: vec![DamperKind::Sfd, DamperKind::None],
            directions: vec![Direction::Forward, Direction::Backward],
            window_periods: 200,
            recorded_periods: 64,
            poincare_points: 200,
            transient_cap_s: Auto::Word(AutoWord::Auto),
            transient_extension: 2,
            transient_orbit_tolerance: 1e-7,
            lyapunov: LyapunovMode::Auto,
            lyapunov_exponents: 2,
            lyapunov_settle_periods: 300,
            lyapunov_periods: 300,
            lyapunov_max_periods: 4000,
            lyapunov_agreement: 0.1,
            lyapunov_certify_max_modulus: 0.99,
            chaos_floor_1_s: 5.0,
            chaos_min_correlation_dimension: 1.2,
            max_period: 8,
            bistable_tolerance: 1e-3,
            bistable_ppv_tolerance: 0.05,
            refine: false,
            refine_tolerance_rpm: 1.0,
        }
    }
}

/// `[sweep]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepToml {
    /// Lowest input speed (rpm), in (0, 1e6].
    pub speed_min_rpm: f64,
    /// Highest input speed (rpm), in [speed_min_rpm, 1e6].
    pub speed_max_rpm: f64,
    /// Speed step (rpm), in (0, 1e6]; at most [`MAX_SWEEP_SPEEDS`] speeds.
    pub speed_step_rpm: f64,
}

/// The configuration file as written (all keys required, so a printed file is complete).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigToml {
    /// Format version: [`SCHEMA_VERSION`] is written, [`READABLE_SCHEMA_VERSIONS`] are read.
    pub schema_version: u32,
    #[allow(missing_docs)]
    pub gears: GearsToml,
    #[allow(missing_docs)]
    pub mesh: MeshToml,
    #[allow(missing_docs)]
    pub supports: SupportsToml,
    #[allow(missing_docs)]
    pub sfd: SfdToml,
    #[allow(missing_docs)]
    pub load: LoadToml,
    #[allow(missing_docs)]
    pub integrator: IntegratorToml,
    #[allow(missing_docs)]
    pub output: OutputToml,
    #[allow(missing_docs)]
    pub sweep: SweepToml,
    /// Absent in version 1 files.
    #[serde(default)]
    pub study: StudyToml,
}

impl Default for ConfigToml {
    /// docs/parameters.md.
    fn default() -> Self {
        let g = GearParams::default();
        Self {
            schema_version: SCHEMA_VERSION,
            gears: GearsToml {
                teeth: g.teeth,
                module_m: g.module_m,
                pressure_angle_deg: [20.0, 20.0],
                mass_kg: g.mass_kg,
                inertia_kg_m2: g.inertia_kg_m2,
            },
            mesh: MeshToml {
                mean_stiffness_n_m: g.mean_stiffness_n_m,
                stiffness_harmonics_n_m: g.stiffness_harmonics.clone().map(|h| h.amplitudes),
                stiffness_phases_rad: g.stiffness_harmonics.clone().map(|h| h.phases_rad),
                ste_harmonics_m: g.ste_harmonics.clone().map(|h| h.amplitudes),
                ste_phases_rad: g.ste_harmonics.clone().map(|h| h.phases_rad),
                half_backlash_m: g.half_backlash_m,
                damping_n_s_m: g.mesh_damping_n_s_m,
                damping_in_backlash: true,
                equations: Equations::Corrected,
            },
            supports: SupportsToml {
                cage_stiffness_n_m: g.cage_stiffness_n_m,
                cage_damping_n_s_m: g.cage_damping_n_s_m,
                gear4_stiffness_n_m: g.gear4_stiffness_n_m,
                gear4_damping_n_s_m: g.gear4_damping_n_s_m,
                damper: DamperKind::Sfd,
                // the centred π-film damping of the default SFD in the short-bearing estimate πμRL³/(2c³)
                linear_damping_n_s_m: [2980.0, 2980.0],
            },
            sfd: {
                let d = SfdParams::default();
                SfdToml {
                    radius_m: d.radius_m,
                    length_m: d.length_m,
                    clearance_m: d.clearance_m,
                    viscosity_pa_s: d.viscosity_pa_s,
                    density_kg_m3: 860.0,
                    ends: d.ends,
                    cavitation: d.cavitation,
                    cavitation_pressure_pa: d.cavitation_pressure_pa,
                    supply_pressure_pa: d.supply_pressure_pa,
                    n_theta: d.n_theta,
                    n_z: d.n_z,
                    eps_max: d.eps_max,
                    mode: d.mode,
                }
            },
            load: LoadToml { input_torque_n_m: g.input_torque_n_m, output_torque_n_m: g.output_torque_n_m },
            integrator: IntegratorToml {
                method: Method::Rk4,
                steps_per_period: Auto::Word(AutoWord::Auto),
                steps_per_mode_period: 20,
                abstol: 1e-8,
                reltol: 1e-8,
                transient_s: Auto::Word(AutoWord::Auto),
                settle_tolerance: 1e-9,
                initial_state: InitialState::Static,
                max_steps: 100_000_000,
            },
            output: OutputToml {
                periods: None,
                window_periods: Some(64),
                recorded_periods: Some(64),
                samples_per_period: 32,
            },
            sweep: SweepToml { speed_min_rpm: 2000.0, speed_max_rpm: 20000.0, speed_step_rpm: 200.0 },
            study: StudyToml::default(),
        }
    }
}

/// Integrator settings after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorSettings {
    /// Method.
    pub method: Method,
    /// Explicit RK4 steps per system period (None = automatic).
    pub steps_per_period: Option<u32>,
    /// For the automatic choice.
    pub steps_per_mode_period: u32,
    /// Dopri5 tolerances.
    pub abstol: f64,
    #[allow(missing_docs)]
    pub reltol: f64,
    /// Explicit transient (s), None = automatic.
    pub transient_s: Option<f64>,
    /// Poincaré agreement tolerance ending the transient early.
    pub settle_tolerance: f64,
    /// Initial state.
    pub initial_state: InitialState,
    /// Step limit.
    pub max_steps: u64,
}

/// A validated run configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The text form, as parsed (printing it reproduces the run).
    pub toml: ConfigToml,
    /// The transmission in SI.
    pub gears: GearParams,
    /// Damper model.
    pub damper: DamperKind,
    /// Linear damper coefficients (N s/m).
    pub linear_damping_n_s_m: [f64; 2],
    /// The squeeze-film damper design.
    pub sfd: SfdParams,
    /// Oil density (kg/m³).
    pub oil_density_kg_m3: f64,
    /// Integrator.
    pub integrator: IntegratorSettings,
    /// Output.
    pub output: OutputSettings,
    /// Sweep range.
    pub sweep: SweepToml,
    /// Study settings.
    pub study: StudyToml,
}

impl Default for RunConfig {
    fn default() -> Self {
        // The embedded default is valid by construction; `tests/config.rs` checks it.
        match Self::from_toml(ConfigToml::default()) {
            Ok(c) => c,
            Err(e) => unreachable!("embedded default configuration is invalid: {e}"),
        }
    }
}

/// Collects range errors in key order; the first is reported.
struct Check {
    errors: Vec<ConfigError>,
}

impl Check {
    fn push(&mut self, e: ConfigError) {
        self.errors.push(e);
    }

    /// The documented range of `key` (the table in `keys.rs`). A key checked without one is an error, so
    /// a check and its documentation cannot part (the default configuration would not validate).
    fn allowed(&mut self, key: &str) -> Option<keys::Allowed> {
        let base = key.split('[').next().unwrap_or(key);
        let a = keys::key_doc(base).map(|d| d.allowed);
        if a.is_none() {
            self.push(invalid(key, "(any)", "has no documented range: a bug of this build"));
        }
        a
    }

    /// `key` = `v` must lie in the documented range.
    fn real(&mut self, key: &str, v: f64) {
        if let Some(a) = self.allowed(key)
            && !a.contains(v)
        {
            self.push(invalid(key, fmt_value(v), format!("must be {}", a.describe())));
        }
    }

    /// Every element, named `key[i]`.
    fn reals(&mut self, key: &str, v: &[f64]) {
        for (i, x) in v.iter().enumerate() {
            self.real(&format!("{key}[{i}]"), *x);
        }
    }

    fn int(&mut self, key: &str, v: u64) {
        if let Some(a) = self.allowed(key)
            && !a.contains(v as f64)
        {
            self.push(invalid(key, v, format!("must be {}", a.describe())));
        }
    }

    fn ints(&mut self, key: &str, v: &[u32]) {
        for (i, x) in v.iter().enumerate() {
            self.int(&format!("{key}[{i}]"), u64::from(*x));
        }
    }

    /// A list of distinct words with at least one entry.
    fn distinct<T: PartialEq + Serialize>(&mut self, key: &str, v: &[T]) {
        let words = || {
            let w: Vec<String> = v.iter().map(|x| serde_json::to_string(x).unwrap_or_default()).collect();
            format!("[{}]", w.join(", "))
        };
        let repeated = v.iter().enumerate().any(|(i, x)| v[..i].contains(x));
        if let Some(a) = self.allowed(key)
            && (v.is_empty() || repeated)
        {
            self.push(invalid(key, words(), format!("must be {}", a.describe())));
        }
    }
}

/// The squeeze-film data at `sfd.*` keys: the SFD's own structural checks, then what the configured
/// evaluator can do.
fn check_sfd(c: &mut Check, t: &SfdToml, sfd: &SfdParams) {
    match sfd.validate() {
        Ok(()) => {}
        Err(SfdError::InvalidParameter { field, value, allowed }) => {
            c.push(invalid(format!("sfd.{field}"), fmt_value(value), format!("must be {allowed}")));
        }
        Err(SfdError::MeshTooLarge { n_theta, n_z, cost, limit }) => {
            // Name the dimension that is far from the default aspect (72 × 12) — both are in the text.
            let (key, value, other) = if n_z * 6 > n_theta {
                ("sfd.n_z", n_z, format!("n_theta = {n_theta}"))
            } else {
                ("sfd.n_theta", n_theta, format!("n_z = {n_z}"))
            };
            c.push(invalid(
                key,
                format!("{value} (with {other})"),
                format!(
                    "the {n_theta} × {n_z} FEM mesh needs ≈ {} MiB and ≈ {:.1} s to build the fast table \
                     (≈ {:.2} ms per film solve) on one core; the limit is {} MiB and {:.0} s: use fewer cells \
                     (the default is 72 × 12)",
                    cost.memory_bytes >> 20,
                    cost.table_build_s,
                    cost.solve_s * 1e3,
                    limit.memory_bytes >> 20,
                    limit.table_build_s,
                ),
            ));
        }
        Err(e) => c.push(invalid("sfd", "(section)", e.to_string())),
    }
    if t.mode == EvaluatorMode::Fast {
        let exact = || {
            format!(
                "set sfd.mode = \"exact\" to solve the film by FEM at every force call (≈ {:.2} ms per call, 8 \
                 calls per RK4 step: ≈ {:.1} s per system period at 8000 rpm with the default step)",
                sfd.mesh_cost().solve_s * 1e3,
                sfd.mesh_cost().solve_s * 8.0 * 80.0,
            )
        };
        if t.cavitation == Cavitation::Reynolds {
            c.push(invalid(
                "sfd.cavitation",
                "\"reynolds\"",
                format!("the fast tables cover \"gumbel\" and \"full_film\" only: {}", exact()),
            ));
        } else if t.supply_pressure_pa != 0.0 {
            c.push(invalid(
                "sfd.supply_pressure_pa",
                fmt_value(t.supply_pressure_pa),
                format!("the fast tables need supply_pressure_pa = 0 (no groove): {}", exact()),
            ));
        } else if t.cavitation == Cavitation::Gumbel && t.cavitation_pressure_pa != 0.0 {
            c.push(invalid(
                "sfd.cavitation_pressure_pa",
                fmt_value(t.cavitation_pressure_pa),
                format!("the fast tables need cavitation_pressure_pa = 0 with \"gumbel\": {}", exact()),
            ));
        }
    }
}

impl ConfigToml {
    /// Read configuration text as written: TOML syntax, the type of every value, the length of every
    /// fixed-length array and the set of keys (unknown and missing keys are errors naming them). The
    /// ranges are checked by [`RunConfig::from_toml`], after any edits (e.g. command-line flags).
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        de::parse(text)
    }
}

impl RunConfig {
    /// Parse and validate a TOML configuration.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Self::from_toml(ConfigToml::from_toml_str(text)?)
    }

    /// The configuration as TOML text (complete: every key present, each documented by a comment with its
    /// unit and allowed range).
    pub fn to_toml(&self) -> String {
        to_toml_string(&self.toml)
    }

    /// With `damper` at the two damper locations, the static load through each squirrel cage must leave
    /// the film open (static eccentricity ratio < 0.9); other dampers need nothing.
    pub fn check_damper(&self, damper: DamperKind) -> Result<(), ConfigError> {
        if damper != DamperKind::Sfd {
            return Ok(());
        }
        let g = &self.gears;
        for (k, load) in g.static_support_loads_n().iter().enumerate() {
            let f = load[0].hypot(load[1]);
            let eps = f / g.cage_stiffness_n_m[k] / self.sfd.clearance_m;
            if eps >= self.sfd.eps_max && self.sfd.eps_max < 0.9 {
                return Err(invalid(
                    "sfd.eps_max",
                    fmt_value(self.sfd.eps_max),
                    format!(
                        "the static load puts journal {} at eccentricity ratio {eps:.3} (load {f:.1} N / cage stiffness \
                         {} N/m / clearance {} m): eps_max must exceed it, or enlarge sfd.clearance_m",
                        k + 1,
                        fmt_value(g.cage_stiffness_n_m[k]),
                        fmt_value(self.sfd.clearance_m)
                    ),
                ));
            }
            if eps >= 0.9 {
                return Err(invalid(
                    "sfd.clearance_m",
                    fmt_value(self.sfd.clearance_m),
                    format!(
                        "the static load would close the film at damper {}: static eccentricity ratio {eps:.3} \
                         (load {f:.1} N / cage stiffness {} N/m) must be < 0.9, i.e. clearance_m > {:.4e} m \
                         (or stiffer cages, supports.cage_stiffness_n_m)",
                        k + 1,
                        fmt_value(g.cage_stiffness_n_m[k]),
                        f / g.cage_stiffness_n_m[k] / 0.9
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Validate the text form: every key against its documented range, then the cross-field rules.
    /// Reports the first error found, in key order.
    pub fn from_toml(t: ConfigToml) -> Result<Self, ConfigError> {
        let mut c = Check { errors: Vec::new() };
        if !READABLE_SCHEMA_VERSIONS.contains(&t.schema_version) {
            c.push(invalid(
                "schema_version",
                t.schema_version,
                format!("this build reads versions {READABLE_SCHEMA_VERSIONS:?}"),
            ));
        }
        let g = &t.gears;
        c.ints("gears.teeth", &g.teeth);
        c.reals("gears.module_m", &g.module_m);
        c.reals("gears.pressure_angle_deg", &g.pressure_angle_deg);
        c.reals("gears.mass_kg", &g.mass_kg);
        c.reals("gears.inertia_kg_m2", &g.inertia_kg_m2);
        let m = &t.mesh;
        c.reals("mesh.mean_stiffness_n_m", &m.mean_stiffness_n_m);
        for s in 0..2 {
            let pairs = [
                (
                    "stiffness_harmonics_n_m",
                    &m.stiffness_harmonics_n_m[s],
                    "stiffness_phases_rad",
                    &m.stiffness_phases_rad[s],
                ),
                ("ste_harmonics_m", &m.ste_harmonics_m[s], "ste_phases_rad", &m.ste_phases_rad[s]),
            ];
            for (ka, a, kp, p) in pairs {
                if a.len() > MAX_HARMONICS {
                    c.push(invalid(
                        format!("mesh.{ka}[{s}]"),
                        format!("{} harmonics", a.len()),
                        format!("at most {MAX_HARMONICS} harmonics per stage"),
                    ));
                }
                c.reals(&format!("mesh.{ka}[{s}]"), a);
                c.reals(&format!("mesh.{kp}[{s}]"), p);
                if a.len() != p.len() {
                    c.push(invalid(
                        format!("mesh.{kp}[{s}]"),
                        format!("{} phases", p.len()),
                        format!("must have one phase per amplitude of mesh.{ka}[{s}] ({})", a.len()),
                    ));
                }
            }
            let sum: f64 = m.stiffness_harmonics_n_m[s].iter().sum();
            if sum >= m.mean_stiffness_n_m[s] {
                c.push(invalid(
                    format!("mesh.stiffness_harmonics_n_m[{s}]"),
                    format!("{:?} (sum {})", m.stiffness_harmonics_n_m[s], fmt_value(sum)),
                    format!(
                        "the amplitudes must sum to less than mesh.mean_stiffness_n_m[{s}] = {}, or the stiffness \
                         turns negative",
                        fmt_value(m.mean_stiffness_n_m[s])
                    ),
                ));
            }
        }
        c.reals("mesh.half_backlash_m", &m.half_backlash_m);
        c.reals("mesh.damping_n_s_m", &m.damping_n_s_m);
        let s = &t.supports;
        c.reals("supports.cage_stiffness_n_m", &s.cage_stiffness_n_m);
        c.reals("supports.cage_damping_n_s_m", &s.cage_damping_n_s_m);
        c.real("supports.gear4_stiffness_n_m", s.gear4_stiffness_n_m);
        c.real("supports.gear4_damping_n_s_m", s.gear4_damping_n_s_m);
        c.reals("supports.linear_damping_n_s_m", &s.linear_damping_n_s_m);
        let f = &t.sfd;
        c.real("sfd.radius_m", f.radius_m);
        c.real("sfd.length_m", f.length_m);
        c.real("sfd.clearance_m", f.clearance_m);
        c.real("sfd.viscosity_pa_s", f.viscosity_pa_s);
        c.real("sfd.density_kg_m3", f.density_kg_m3);
        c.real("sfd.cavitation_pressure_pa", f.cavitation_pressure_pa);
        c.real("sfd.supply_pressure_pa", f.supply_pressure_pa);
        c.int("sfd.n_theta", f.n_theta as u64);
        c.int("sfd.n_z", f.n_z as u64);
        c.real("sfd.eps_max", f.eps_max);
        let sfd = f.params();
        if c.errors.is_empty() {
            // the SFD's own checks and costs assume the ranges above
            check_sfd(&mut c, f, &sfd);
        }
        c.real("load.input_torque_n_m", t.load.input_torque_n_m);
        c.real("load.output_torque_n_m", t.load.output_torque_n_m);
        let i = &t.integrator;
        if let Some(n) = i.steps_per_period.value() {
            c.int("integrator.steps_per_period", u64::from(n));
        }
        c.int("integrator.steps_per_mode_period", u64::from(i.steps_per_mode_period));
        c.real("integrator.abstol", i.abstol);
        c.real("integrator.reltol", i.reltol);
        if let Some(x) = i.transient_s.value() {
            c.real("integrator.transient_s", x);
        }
        c.real("integrator.settle_tolerance", i.settle_tolerance);
        c.int("integrator.max_steps", i.max_steps);
        let o = &t.output;
        let output = match (t.schema_version, o.periods, o.window_periods, o.recorded_periods) {
            (1, Some(p), None, None) => {
                c.int("output.periods", u64::from(p));
                Some((p, p))
            }
            (1, None, _, _) => {
                c.push(invalid("output.periods", "(missing)", "a version 1 file needs output.periods"));
                None
            }
            (1, Some(_), _, _) => {
                c.push(invalid(
                    "output.window_periods",
                    "(present)",
                    "a version 1 file has output.periods only; write schema_version = 2 to use window_periods \
                     and recorded_periods",
                ));
                None
            }
            (_, Some(p), _, _) => {
                c.push(invalid(
                    "output.periods",
                    p,
                    "version 2 splits it: use output.window_periods (statistics) and output.recorded_periods \
                     (history)",
                ));
                None
            }
            (_, None, Some(w), Some(r)) => {
                c.int("output.window_periods", u64::from(w));
                c.int("output.recorded_periods", u64::from(r));
                Some((w, r))
            }
            (_, None, w, _) => {
                let key = if w.is_none() { "output.window_periods" } else { "output.recorded_periods" };
                c.push(invalid(key, "(missing)", "required in a version 2 file"));
                None
            }
        };
        c.int("output.samples_per_period", u64::from(o.samples_per_period));
        if let Some((_, r)) = output {
            let samples = u64::from(r) * u64::from(o.samples_per_period);
            if samples > MAX_RECORDED_SAMPLES {
                let key = if o.periods.is_some() { "output.periods" } else { "output.recorded_periods" };
                c.push(invalid(
                    key,
                    r,
                    format!(
                        "{r} periods × output.samples_per_period = {} is {} samples; at most {} are recorded: \
                         record fewer periods or fewer samples per period",
                        o.samples_per_period,
                        keys::fmt_int(samples),
                        keys::fmt_int(MAX_RECORDED_SAMPLES)
                    ),
                ));
            }
        }
        let w = &t.sweep;
        c.real("sweep.speed_min_rpm", w.speed_min_rpm);
        c.real("sweep.speed_max_rpm", w.speed_max_rpm);
        c.real("sweep.speed_step_rpm", w.speed_step_rpm);
        if w.speed_max_rpm < w.speed_min_rpm {
            c.push(invalid(
                "sweep.speed_max_rpm",
                fmt_value(w.speed_max_rpm),
                format!("must be ≥ sweep.speed_min_rpm = {}", fmt_value(w.speed_min_rpm)),
            ));
        } else {
            let speeds = ((w.speed_max_rpm - w.speed_min_rpm) / w.speed_step_rpm).floor() + 1.0;
            if speeds.is_nan() || speeds > keys::MAX_SWEEP_SPEEDS {
                c.push(invalid(
                    "sweep.speed_step_rpm",
                    fmt_value(w.speed_step_rpm),
                    format!(
                        "gives {} speeds from {} to {} rpm; at most {} speeds: use a larger step",
                        fmt_value(speeds),
                        fmt_value(w.speed_min_rpm),
                        fmt_value(w.speed_max_rpm),
                        keys::MAX_SWEEP_SPEEDS
                    ),
                ));
            }
        }
        let st = &t.study;
        c.distinct("study.dampers", &st.dampers);
        c.distinct("study.directions", &st.directions);
        c.int("study.window_periods", u64::from(st.window_periods));
        c.int("study.recorded_periods", u64::from(st.recorded_periods));
        c.int("study.poincare_points", u64::from(st.poincare_points));
        if let Some(x) = st.transient_cap_s.value() {
            c.real("study.transient_cap_s", x);
        }
        c.int("study.transient_extension", u64::from(st.transient_extension));
        c.real("study.transient_orbit_tolerance", st.transient_orbit_tolerance);
        c.int("study.lyapunov_exponents", u64::from(st.lyapunov_exponents));
        c.int("study.lyapunov_settle_periods", u64::from(st.lyapunov_settle_periods));
        c.int("study.lyapunov_periods", u64::from(st.lyapunov_periods));
        c.int("study.lyapunov_max_periods", u64::from(st.lyapunov_max_periods));
        if st.lyapunov_max_periods < st.lyapunov_periods {
            c.push(invalid(
                "study.lyapunov_max_periods",
                st.lyapunov_max_periods,
                format!("must be ≥ study.lyapunov_periods = {}", st.lyapunov_periods),
            ));
        }
        c.real("study.lyapunov_agreement", st.lyapunov_agreement);
        c.real("study.lyapunov_certify_max_modulus", st.lyapunov_certify_max_modulus);
        c.real("study.chaos_floor_1_s", st.chaos_floor_1_s);
        c.real("study.chaos_min_correlation_dimension", st.chaos_min_correlation_dimension);
        c.int("study.max_period", u64::from(st.max_period));
        c.real("study.bistable_tolerance", st.bistable_tolerance);
        c.real("study.bistable_ppv_tolerance", st.bistable_ppv_tolerance);
        c.real("study.refine_tolerance_rpm", st.refine_tolerance_rpm);
        if let Some(e) = c.errors.into_iter().next() {
            return Err(e);
        }

        let gears = GearParams {
            teeth: g.teeth,
            module_m: g.module_m,
            pressure_angle_rad: g.pressure_angle_deg.map(f64::to_radians),
            mass_kg: g.mass_kg,
            inertia_kg_m2: g.inertia_kg_m2,
            mean_stiffness_n_m: m.mean_stiffness_n_m,
            stiffness_harmonics: [0, 1].map(|s| Harmonics {
                amplitudes: m.stiffness_harmonics_n_m[s].clone(),
                phases_rad: m.stiffness_phases_rad[s].clone(),
            }),
            ste_harmonics: [0, 1].map(|s| Harmonics {
                amplitudes: m.ste_harmonics_m[s].clone(),
                phases_rad: m.ste_phases_rad[s].clone(),
            }),
            half_backlash_m: m.half_backlash_m,
            mesh_damping_n_s_m: m.damping_n_s_m,
            damping_in_backlash: m.damping_in_backlash,
            cage_stiffness_n_m: s.cage_stiffness_n_m,
            cage_damping_n_s_m: s.cage_damping_n_s_m,
            gear4_stiffness_n_m: s.gear4_stiffness_n_m,
            gear4_damping_n_s_m: s.gear4_damping_n_s_m,
            input_torque_n_m: t.load.input_torque_n_m,
            output_torque_n_m: t.load.output_torque_n_m,
            equations: m.equations,
        };
        // Cross-field: the output torque must balance the input torque, or the drivetrain accelerates.
        let t2 = gears.balanced_output_torque_n_m();
        if (gears.output_torque_n_m - t2).abs() > 1e-9 * t2 {
            return Err(invalid(
                "load.output_torque_n_m",
                fmt_value(gears.output_torque_n_m),
                format!(
                    "must equal T1 (Rb2/Rb1)(Rb4/Rb3) = {} N m for load.input_torque_n_m = {} N m and gears.teeth = \
                     {:?}",
                    fmt_value(t2),
                    fmt_value(gears.input_torque_n_m),
                    gears.teeth
                ),
            ));
        }
        let integrator = IntegratorSettings {
            method: i.method,
            steps_per_period: i.steps_per_period.value(),
            steps_per_mode_period: i.steps_per_mode_period,
            abstol: i.abstol,
            reltol: i.reltol,
            transient_s: i.transient_s.value(),
            settle_tolerance: i.settle_tolerance,
            initial_state: i.initial_state,
            max_steps: i.max_steps,
        };
        let cfg = Self {
            damper: s.damper,
            linear_damping_n_s_m: s.linear_damping_n_s_m,
            sfd,
            oil_density_kg_m3: t.sfd.density_kg_m3,
            output: {
                let (window_periods, recorded_periods) = output.unwrap_or((1, 1));
                OutputSettings { window_periods, recorded_periods, samples_per_period: o.samples_per_period }
            },
            sweep: t.sweep.clone(),
            study: t.study.clone(),
            integrator,
            gears,
            toml: current_version(t),
        };
        // Cross-field: with the film, the static load through the squirrel cage must leave the film open.
        cfg.check_damper(cfg.damper)?;
        Ok(cfg)
    }
}

/// A version-1 file resolved to the current version (the recorded configuration is always current).
fn current_version(mut t: ConfigToml) -> ConfigToml {
    if let Some(p) = t.output.periods.take() {
        t.output.window_periods = Some(p);
        t.output.recorded_periods = Some(p);
    }
    t.schema_version = SCHEMA_VERSION;
    t
}

fn to_toml_string(t: &ConfigToml) -> String {
    let body = match toml::to_string(t) {
        Ok(s) => s,
        Err(e) => unreachable!("a ConfigToml always serialises: {e}"),
    };
    format!(
        "# gearsfd run configuration (SI units; the unit is in every key). Each key's comment gives its\n\
         # allowed range; a value outside it is refused with the key, the value and the range.\n\
         # Presets: `default` is the documented proposal of docs/parameters.md (the seed paper's tables are\n\
         # missing); `as_printed` and `rich` change the keys listed there.\n{}",
        keys::annotate(&body)
    )
}

/// The sections whose numeric keys `gearsfd map --vary` may vary: the physical model. `[integrator]`,
/// `[output]`, `[sweep]` and `[study]` describe how a map is computed, not what is mapped.
pub const VARIABLE_SECTIONS: [&str; 5] = ["gears", "mesh", "supports", "sfd", "load"];

/// A real-valued configuration key with an index path, e.g. `sfd.clearance_m`,
/// `mesh.ste_harmonics_m[0][0]`, `supports.cage_stiffness_n_m[*]` (`[*]`: every entry at that level).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyPath {
    /// Section, e.g. `sfd`.
    pub section: String,
    /// Key inside the section, e.g. `clearance_m`.
    pub name: String,
    /// Indices into nested arrays; `None` = `[*]`.
    pub indices: Vec<Option<usize>>,
}

impl std::fmt::Display for KeyPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.section, self.name)?;
        for i in &self.indices {
            match i {
                Some(i) => write!(f, "[{i}]")?,
                None => write!(f, "[*]")?,
            }
        }
        Ok(())
    }
}

impl KeyPath {
    /// Parse `section.name[i][*]…`.
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let bad = |why: &str| invalid("--vary", text, why.to_string());
        let (head, mut rest) = match text.find('[') {
            Some(k) => (&text[..k], &text[k..]),
            None => (text, ""),
        };
        let Some((section, name)) = head.split_once('.') else {
            return Err(bad(
                "expected SECTION.KEY with optional indices, e.g. sfd.clearance_m or supports.cage_stiffness_n_m[*]",
            ));
        };
        if !VARIABLE_SECTIONS.contains(&section) {
            return Err(bad(&format!(
                "only keys of the sections {} can be varied (the physical model)",
                VARIABLE_SECTIONS.join(", ")
            )));
        }
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        {
            return Err(bad("the key name must be lower-case letters, digits and underscores"));
        }
        let mut indices = Vec::new();
        while !rest.is_empty() {
            let Some(close) = rest.find(']').filter(|_| rest.starts_with('[')) else {
                return Err(bad("indices are written [N] or [*]"));
            };
            let inner = &rest[1..close];
            indices.push(if inner == "*" {
                None
            } else {
                Some(inner.parse::<usize>().map_err(|_| bad("indices are written [N] or [*]"))?)
            });
            rest = &rest[close + 1..];
        }
        Ok(Self { section: section.to_string(), name: name.to_string(), indices })
    }
}

/// Set every number at `path` of the value tree to `value`: the leaves must be real numbers (TOML
/// floats), reached through one index per array level.
fn set_at(
    v: &mut toml::Value,
    indices: &[Option<usize>],
    at: &str,
    value: f64,
) -> Result<usize, ConfigError> {
    match (v, indices.split_first()) {
        (toml::Value::Float(x), None) => {
            *x = value;
            Ok(1)
        }
        (toml::Value::Integer(_), None) => {
            Err(invalid(at, value, "is an integer key; only real-valued keys can be varied"))
        }
        (toml::Value::Array(a), None) => {
            Err(invalid(at, value, format!("is an array of {} entries: add an index [N] or [*]", a.len())))
        }
        (toml::Value::Array(a), Some((i, rest))) => {
            let n = a.len();
            match i {
                Some(i) => match a.get_mut(*i) {
                    Some(e) => set_at(e, rest, &format!("{at}[{i}]"), value),
                    None => Err(invalid(
                        format!("{at}[{i}]"),
                        value,
                        format!("index out of range: {at} has {n} entries"),
                    )),
                },
                None if n == 0 => Err(invalid(format!("{at}[*]"), value, format!("{at} is empty"))),
                None => {
                    let mut k = 0;
                    for (j, e) in a.iter_mut().enumerate() {
                        k += set_at(e, rest, &format!("{at}[{j}]"), value)?;
                    }
                    Ok(k)
                }
            }
        }
        (_, Some(_)) => Err(invalid(at, value, "is not an array: remove the index")),
        (_, None) => Err(invalid(at, value, "is not a number; only real-valued keys can be varied")),
    }
}

/// The configuration `t` with the real-valued key `key` (a [`KeyPath`]) set to `value`. Varying
/// `load.input_torque_n_m` also sets `load.output_torque_n_m` to the balanced T2 = T1 (Rb2/Rb1)(Rb4/Rb3)
/// (docs/model.md, static equilibrium), so every value of a torque map is a valid configuration. The
/// result is not validated: [`RunConfig::from_toml`] does that (ranges, static film closure).
pub fn vary(t: &ConfigToml, key: &str, value: f64) -> Result<ConfigToml, ConfigError> {
    let path = KeyPath::parse(key)?;
    if !value.is_finite() {
        return Err(invalid(key, value, "must be finite"));
    }
    let mut tree = toml::Value::try_from(t).map_err(|e| ConfigError::Syntax(e.to_string()))?;
    let leaf = tree
        .get_mut(path.section.as_str())
        .and_then(|s| s.get_mut(path.name.as_str()))
        .ok_or_else(|| invalid(key, value, format!("[{}] has no key {:?}", path.section, path.name)))?;
    set_at(leaf, &path.indices, &format!("{}.{}", path.section, path.name), value)?;
    let mut out: ConfigToml =
        tree.try_into().map_err(|e: toml::de::Error| ConfigError::Syntax(e.to_string()))?;
    if path.section == "load" && path.name == "input_torque_n_m" {
        let g = GearParams {
            teeth: out.gears.teeth,
            module_m: out.gears.module_m,
            pressure_angle_rad: out.gears.pressure_angle_deg.map(f64::to_radians),
            input_torque_n_m: out.load.input_torque_n_m,
            ..GearParams::default()
        };
        out.load.output_torque_n_m = g.balanced_output_torque_n_m();
    }
    Ok(out)
}

/// The part of `t` that a case with damper `d` uses: `supports.damper = d`, and the sections `d` does not
/// read reset to the defaults (`[sfd]` without the film, `supports.linear_damping_n_s_m` without the
/// linear damper). Two configurations whose views are equal give the same cases with `d`: a map plans
/// such chains once.
pub fn used_by(t: &ConfigToml, d: DamperKind) -> ConfigToml {
    let mut u = t.clone();
    u.supports.damper = d;
    let default = ConfigToml::default();
    if d != DamperKind::Sfd {
        u.sfd = default.sfd;
    }
    if d != DamperKind::Linear {
        u.supports.linear_damping_n_s_m = default.supports.linear_damping_n_s_m;
    }
    u
}

/// Validate an input speed given on the command line.
pub fn check_speed_rpm(key: &str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() && v > 0.0 && v <= 1.0e6 {
        Ok(v)
    } else {
        Err(invalid(key, fmt_value(v), "must be finite, > 0 and ≤ 1e6 rpm"))
    }
}

/// Embedded parameter sets, selectable with `--preset NAME` (`gearsfd params --preset NAME` prints one).
pub mod presets {
    use super::{ConfigError, ConfigToml, RunConfig, invalid};
    use crate::model::Equations;

    /// The preset names, in documentation order.
    pub const NAMES: [&str; 3] = ["default", "as_printed", "rich"];

    /// The preset `gearsfd study` uses when none is given: the one that shows the seed's phenomena.
    pub const STUDY_DEFAULT: &str = "rich";

    /// The text form of preset `name`.
    pub fn toml(name: &str) -> Result<ConfigToml, ConfigError> {
        let mut t = ConfigToml::default();
        match name {
            // The documented default set (a proposal: the seed's Tables 1 and 2 are missing).
            "default" => {}
            // The default set with the seed's printed Eq. (8) signs (the torsional mesh coefficients as
            // differences), to reproduce the seed's equations as published.
            "as_printed" => t.mesh.equations = Equations::AsPrinted,
            // Found by the search of tools/presets/search.py (candidate 39 of 40, values rounded): STE
            // 12.8 µm, TVMS 34.2 % of the mean stiffness, mesh damping ratio 0.0349, half backlash 86 µm
            // (stage 2: 1.2 ×), input torque 84.3 N m, SFD clearance 131.6 µm. Without the SFD its study has
            // chaotic and bistable ranges and period-doubling and Neimark–Sacker events; with the SFD the
            // chaotic ranges vanish (see the README's study section).
            "rich" => {
                t.mesh.ste_harmonics_m = [vec![12.8e-6], vec![12.8e-6]];
                t.mesh.stiffness_harmonics_n_m = [vec![1.368e8], vec![1.71e8]];
                // ζ = 0.0349 on the torsional equivalent masses (the default set's 1200 and 2570 N s/m are
                // ζ = 0.05)
                t.mesh.damping_n_s_m = [837.6, 1793.86];
                t.mesh.half_backlash_m = [86.0e-6, 103.2e-6];
                t.load.input_torque_n_m = 84.3;
                t.load.output_torque_n_m = 337.2;
                t.sfd.clearance_m = 131.6e-6;
                // the equivalent linear damper: the centred π-film damping πμRL³/(2c³) at this clearance
                t.supports.linear_damping_n_s_m = [4411.0, 4411.0];
            }
            other => {
                return Err(invalid("--preset", other, format!("must be one of {}", NAMES.join(", "))));
            }
        }
        Ok(t)
    }

    /// Preset `name`, validated.
    pub fn get(name: &str) -> Result<RunConfig, ConfigError> {
        RunConfig::from_toml(toml(name)?)
    }
}
