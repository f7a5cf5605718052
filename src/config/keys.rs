//! Every key of the configuration with its unit and allowed range: one table that the checks of
//! [`super::RunConfig::from_toml`] read and that `gearsfd params` prints as a comment above each key, so
//! the documented range and the enforced one cannot drift apart.
//!
//! The ranges are physical plausibility bounds for a spur-gear transmission of desk to truck size (module
//! 0.1–100 mm, masses 1 g – 10 t) and numerical bounds that keep one run within memory and a few hours
//! on one core. Values outside them are refused while parsing, with the key, the value and the range.

/// What a key accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Allowed {
    /// A finite real number between `lo` and `hi` (each end included unless marked open), in `unit`.
    Real { lo: f64, lo_open: bool, hi: f64, hi_open: bool, unit: &'static str },
    /// An integer in `lo..=hi`.
    Int { lo: u64, hi: u64 },
    /// Described in words only (a word, a boolean, a list of words).
    Words(&'static str),
}

const fn closed(lo: f64, hi: f64, unit: &'static str) -> Allowed {
    Allowed::Real { lo, lo_open: false, hi, hi_open: false, unit }
}

const fn above(lo: f64, hi: f64, unit: &'static str) -> Allowed {
    Allowed::Real { lo, lo_open: true, hi, hi_open: false, unit }
}

const fn open_(lo: f64, hi: f64, unit: &'static str) -> Allowed {
    Allowed::Real { lo, lo_open: true, hi, hi_open: true, unit }
}

const fn int(lo: u64, hi: u64) -> Allowed {
    Allowed::Int { lo, hi }
}

/// One documented key.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KeyDoc {
    /// Dotted key, `section.key`.
    pub key: &'static str,
    /// What it is (the unit is part of the range).
    pub what: &'static str,
    /// The allowed values.
    pub allowed: Allowed,
    /// Further rules (cross-field conditions), printed after the range.
    pub note: &'static str,
}

const fn doc(key: &'static str, what: &'static str, allowed: Allowed, note: &'static str) -> KeyDoc {
    KeyDoc { key, what, allowed, note }
}

/// Largest integer rendered without an exponent in messages and comments.
const PLAIN_INT_MAX: f64 = 1e5;

/// A number as a person writes it: plain for moderate magnitudes, with an exponent otherwise (never 301
/// digits for 1e300).
pub fn fmt_value(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..PLAIN_INT_MAX).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// An integer as a person writes it (1e10 rather than 10000000000).
pub fn fmt_int(v: u64) -> String {
    if (v as f64) < PLAIN_INT_MAX { v.to_string() } else { fmt_value(v as f64) }
}

impl Allowed {
    /// Whether `v` is allowed (always false for NaN and ±∞).
    pub fn contains(&self, v: f64) -> bool {
        match *self {
            Self::Real { lo, lo_open, hi, hi_open, .. } => {
                v.is_finite()
                    && (if lo_open { v > lo } else { v >= lo })
                    && (if hi_open { v < hi } else { v <= hi })
            }
            Self::Int { lo, hi } => v >= lo as f64 && v <= hi as f64 && v.fract() == 0.0,
            Self::Words(_) => true,
        }
    }

    /// The range as it follows "must be": `in [0.001, 10000] kg`, `an integer in [1, 100000]`.
    pub fn describe(&self) -> String {
        match *self {
            Self::Real { lo, lo_open, hi, hi_open, unit } => {
                let open = if lo_open { "(" } else { "[" };
                let close = if hi_open { ")" } else { "]" };
                let unit = if unit.is_empty() { String::new() } else { format!(" {unit}") };
                format!("in {open}{}, {}{close}{unit}", fmt_value(lo), fmt_value(hi))
            }
            // written out in digits: TOML reads 1e6 as a float, so the bounds are given as a user must write them
            Self::Int { lo, hi } => format!("an integer in [{lo}, {hi}]"),
            Self::Words(w) => w.to_string(),
        }
    }
}

/// Upper bound of every period count (statistics window, history, stroboscopic points).
pub const MAX_PERIODS: u64 = 100_000;

/// Largest recorded history, `output.recorded_periods × output.samples_per_period`: the longest window at
/// the default 32 samples per period (samples of 16 states, ≈ 410 MB as f64).
pub const MAX_RECORDED_SAMPLES: u64 = 3_200_000;

/// Largest number of speeds of a sweep grid.
pub const MAX_SWEEP_SPEEDS: f64 = 10_000.0;

/// Largest number of TVMS or STE harmonics per stage.
pub const MAX_HARMONICS: usize = 32;

/// The documented keys, in the order `gearsfd params` prints them.
pub(crate) const KEYS: &[KeyDoc] = &[
    doc("schema_version", "configuration format version", int(1, 2), "this build writes 2 and reads 1 and 2"),
    // [gears]
    doc("gears.teeth", "tooth numbers z1, z2 (stage 1), z3, z4 (stage 2)", int(5, 1000), ""),
    doc("gears.module_m", "module of stage 1 and stage 2", closed(1e-4, 0.1, "m"), ""),
    doc(
        "gears.pressure_angle_deg",
        "pressure angle of stage 1 and stage 2",
        Allowed::Real { lo: 0.0, lo_open: true, hi: 45.0, hi_open: true, unit: "degrees" },
        "",
    ),
    doc("gears.mass_kg", "masses m1 … m4 of gears 1–4", closed(1e-3, 1e4, "kg"), ""),
    doc("gears.inertia_kg_m2", "polar moments of inertia I1 … I4", closed(1e-7, 1e3, "kg m²"), ""),
    // [mesh]
    doc("mesh.mean_stiffness_n_m", "mean mesh stiffness k_o of stage 1 and 2", closed(1e5, 1e11, "N/m"), ""),
    doc(
        "mesh.stiffness_harmonics_n_m",
        "TVMS harmonic amplitudes of stage 1 and 2, j = 1, 2, …",
        closed(0.0, 1e11, "N/m"),
        "at most 32 per stage; each stage's sum < its mean_stiffness_n_m",
    ),
    doc(
        "mesh.stiffness_phases_rad",
        "TVMS harmonic phases",
        closed(-10.0, 10.0, "rad"),
        "one per amplitude; write them modulo 2π",
    ),
    doc(
        "mesh.ste_harmonics_m",
        "static transmission error harmonic amplitudes of stage 1 and 2",
        closed(0.0, 1e-3, "m"),
        "at most 32 per stage",
    ),
    doc("mesh.ste_phases_rad", "STE harmonic phases", closed(-10.0, 10.0, "rad"), "one per amplitude"),
    doc("mesh.half_backlash_m", "half backlash b of stage 1 and 2", closed(1e-7, 1e-3, "m"), ""),
    doc("mesh.damping_n_s_m", "mesh damping of stage 1 and 2", closed(0.0, 1e6, "N s/m"), ""),
    doc(
        "mesh.damping_in_backlash",
        "keep the mesh damping while the teeth are separated (seed Eq. (12))",
        Allowed::Words("true or false"),
        "",
    ),
    doc(
        "mesh.equations",
        "torsional coupling signs of seed Eq. (8)",
        Allowed::Words("\"corrected\" or \"as_printed\""),
        "",
    ),
    // [supports]
    doc(
        "supports.cage_stiffness_n_m",
        "squirrel-cage stiffness at gear 1 and the intermediate shaft",
        closed(1e4, 1e11, "N/m"),
        "",
    ),
    doc("supports.cage_damping_n_s_m", "squirrel-cage damping", closed(0.0, 1e6, "N s/m"), ""),
    doc("supports.gear4_stiffness_n_m", "gear-4 bearing stiffness", closed(1e4, 1e11, "N/m"), ""),
    doc("supports.gear4_damping_n_s_m", "gear-4 bearing damping", closed(0.0, 1e6, "N s/m"), ""),
    doc(
        "supports.damper",
        "damper model at gear 1 and the intermediate shaft",
        Allowed::Words("\"sfd\", \"linear\" or \"none\""),
        "",
    ),
    doc(
        "supports.linear_damping_n_s_m",
        "linear damper coefficient at each location (damper = \"linear\")",
        closed(0.0, 1e7, "N s/m"),
        "",
    ),
    // [sfd]
    doc("sfd.radius_m", "journal radius R", closed(1e-3, 1.0, "m"), ""),
    doc("sfd.length_m", "land length L", closed(1e-4, 1.0, "m"), ""),
    doc(
        "sfd.clearance_m",
        "radial clearance c",
        closed(1e-6, 1e-2, "m"),
        "< radius_m; with damper = \"sfd\" the static load must leave the film open (static e/c < 0.9)",
    ),
    doc("sfd.viscosity_pa_s", "oil viscosity μ", closed(1e-4, 10.0, "Pa s"), ""),
    doc(
        "sfd.density_kg_m3",
        "oil density ρ, for the squeeze-film Reynolds number ρωc²/μ only",
        closed(100.0, 2e4, "kg/m³"),
        "",
    ),
    doc("sfd.ends", "axial boundary condition", Allowed::Words("\"open\" or \"zero_flux\""), ""),
    doc(
        "sfd.cavitation",
        "cavitation model",
        Allowed::Words("\"gumbel\" (π film), \"full_film\" (2π) or \"reynolds\" (LCP)"),
        "\"reynolds\" needs mode = \"exact\"",
    ),
    doc(
        "sfd.cavitation_pressure_pa",
        "cavitation pressure (gauge)",
        closed(-1e5, 0.0, "Pa"),
        "≠ 0 with \"gumbel\" needs mode = \"exact\"",
    ),
    doc(
        "sfd.supply_pressure_pa",
        "supply pressure at a central groove (gauge; 0 = no groove)",
        closed(0.0, 1e7, "Pa"),
        "≠ 0 needs mode = \"exact\" and an even n_z",
    ),
    doc(
        "sfd.n_theta",
        "FEM cells around the circumference",
        int(8, 4096),
        "the mesh must fit in 1 GiB and build its fast table in an estimated 20 s (default 72 × 12: 0.07 s)",
    ),
    doc("sfd.n_z", "FEM cells along the land", int(2, 1024), "see n_theta"),
    doc(
        "sfd.eps_max",
        "largest eccentricity ratio e/c the model accepts (a run stops with an error beyond it)",
        Allowed::Real { lo: 0.0, lo_open: true, hi: 1.0, hi_open: true, unit: "" },
        "",
    ),
    doc(
        "sfd.mode",
        "film force evaluator",
        Allowed::Words(
            "\"fast\" (tables built from the FEM at start-up) or \"exact\" (one FEM solve per call)",
        ),
        "",
    ),
    // [load]
    doc("load.input_torque_n_m", "input torque T1", above(0.0, 1e5, "N m"), ""),
    doc(
        "load.output_torque_n_m",
        "output torque T2",
        above(0.0, 1e7, "N m"),
        "must balance T1: T2 = T1 (Rb2/Rb1)(Rb4/Rb3)",
    ),
    // [integrator]
    doc("integrator.method", "integration method", Allowed::Words("\"rk4\" or \"dopri5\""), ""),
    doc(
        "integrator.steps_per_period",
        "RK4 steps per system period",
        int(1, 1_000_000),
        "or \"auto\": at least steps_per_mode_period per period of the highest natural frequency and 16 per \
         period of the highest mesh harmonic",
    ),
    doc(
        "integrator.steps_per_mode_period",
        "for \"auto\": RK4 steps per period of the highest linearised natural frequency",
        int(4, 1000),
        "",
    ),
    // Measured on the three presets at 2000, 8000 and 14000 rpm, with and without the film (18 periodic
    // points, `run --stability` against 1e-9): 1e-7 keeps PPV and dynamic factor within 0.1 % but turns 2 of
    // the 18 orbits "unresolved" (14000 rpm with film); 1e-5 moves a PPV by 4 %, 1e-2 by up to 2.6x. So the
    // bound is the seed's value, 1e-8.
    doc("integrator.abstol", "dopri5 absolute tolerance (dimensionless state)", closed(1e-14, 1e-8, ""), ""),
    doc("integrator.reltol", "dopri5 relative tolerance", closed(1e-14, 1e-8, ""), ""),
    doc(
        "integrator.transient_s",
        "transient discarded before the analysis",
        closed(0.0, 100.0, "s"),
        "or \"auto\": 5 time constants of the slowest linearised mode, at most 2 s (an undamped or nearly \
         undamped mode gets 2 s, ended earlier by the settle test); never fewer than 2 system periods",
    ),
    doc(
        "integrator.settle_tolerance",
        "the transient also ends when successive stroboscopic points agree to this (relative)",
        // measured as the dopri5 bound (18 periodic points against 1e-9): 1e-6 keeps PPV and dynamic factor
        // within 0.01 % and λ1 within 0.6 % (its own sampling spread); 1e-4 moves a PPV by 1.45 %, 0.1
        // doubles one
        closed(1e-15, 1e-6, ""),
        "",
    ),
    doc(
        "integrator.initial_state",
        "initial state",
        Allowed::Words("\"static\" (equilibrium) or \"seed\" (0.1 in every component)"),
        "",
    ),
    doc(
        "integrator.max_steps",
        "step budget of one case (transient and window together)",
        int(1, 10_000_000_000),
        "",
    ),
    // [output]
    doc("output.periods", "version 1 only: system periods analysed and recorded", int(1, MAX_PERIODS), ""),
    doc(
        "output.window_periods",
        "system periods after the transient over which statistics and peak-to-peak values are taken",
        int(1, MAX_PERIODS),
        "",
    ),
    doc(
        "output.recorded_periods",
        "system periods of state history recorded (the last ones of the case)",
        int(0, MAX_PERIODS),
        "recorded_periods × samples_per_period ≤ 3.2e6",
    ),
    doc("output.samples_per_period", "recorded samples per system period", int(1, 4096), ""),
    // [sweep]
    doc("sweep.speed_min_rpm", "lowest input speed", above(0.0, 1e6, "rpm"), ""),
    doc("sweep.speed_max_rpm", "highest input speed", above(0.0, 1e6, "rpm"), "≥ speed_min_rpm"),
    doc("sweep.speed_step_rpm", "speed step", above(0.0, 1e6, "rpm"), "at most 10000 speeds"),
    // [study]
    doc(
        "study.dampers",
        "damper variants run side by side",
        Allowed::Words("a list of distinct \"sfd\", \"none\", \"linear\" (1 to 3)"),
        "",
    ),
    doc(
        "study.directions",
        "sweep directions",
        Allowed::Words("a list of distinct \"forward\", \"backward\" (1 or 2)"),
        "",
    ),
    doc("study.window_periods", "statistics window per speed (system periods)", int(2, MAX_PERIODS), ""),
    doc(
        "study.recorded_periods",
        "state history recorded per speed (system periods)",
        int(0, MAX_PERIODS),
        "",
    ),
    doc(
        "study.poincare_points",
        "stroboscopic points per speed (the motion classification uses this set)",
        int(2, MAX_PERIODS),
        "",
    ),
    doc(
        "study.transient_cap_s",
        "transient cap under continuation",
        above(0.0, 100.0, "s"),
        "or \"auto\" = the automatic transient of integrator.transient_s",
    ),
    doc(
        "study.transient_extension",
        "an unsettled continuation transient is extended up to this multiple of the cap (1 = none)",
        int(1, 100),
        "",
    ),
    doc(
        "study.transient_orbit_tolerance",
        "a continued transient ends within this fraction of the state's norm of the continued stable orbit",
        closed(0.0, 1e-3, ""),
        "0 = the full transient (a configuration without this key)",
    ),
    doc(
        "study.lyapunov",
        "Lyapunov exponents: QR spectrum except at certified stable orbits (auto), at every point, or none",
        Allowed::Words("\"auto\", \"always\" or \"never\" (true = \"always\", false = \"never\")"),
        "",
    ),
    doc("study.lyapunov_exponents", "number of Lyapunov exponents", int(1, 16), ""),
    doc(
        "study.lyapunov_settle_periods",
        "settling periods of the tangent frame before accumulation",
        int(0, 1_000_000),
        "",
    ),
    doc("study.lyapunov_periods", "accumulated periods of the first estimate", int(1, 1_000_000), ""),
    doc(
        "study.lyapunov_max_periods",
        "longest accumulation when λ1 > 0 (doubling until two estimates agree)",
        int(1, 1_000_000),
        "≥ lyapunov_periods",
    ),
    doc(
        "study.lyapunov_agreement",
        "relative agreement of two successive λ1 estimates that ends the extension",
        above(0.0, 1.0, ""),
        "",
    ),
    doc(
        "study.lyapunov_certify_max_modulus",
        "lyapunov = \"auto\": a stable orbit's multipliers give its exponents only if |μ|max ≤ this",
        open_(0.0, 1.0, ""),
        "",
    ),
    doc(
        "study.chaos_floor_1_s",
        "λ1 must exceed max(2 × spread, this) for chaos",
        closed(0.0, 1e6, "1/s"),
        "",
    ),
    doc(
        "study.chaos_min_correlation_dimension",
        "a chaotic Poincaré set has a correlation dimension above this",
        closed(0.0, 16.0, ""),
        "",
    ),
    doc("study.max_period", "largest period multiple n tried by shooting", int(1, 16), ""),
    doc(
        "study.bistable_tolerance",
        "two period-n attractors differ above this Hausdorff distance (fraction of the attractor size)",
        above(0.0, 1.0, ""),
        "",
    ),
    doc(
        "study.bistable_ppv_tolerance",
        "two non-periodic attractors differ above this relative PPV difference",
        above(0.0, 10.0, ""),
        "",
    ),
    doc("study.refine", "bisect to locate each bifurcation event", Allowed::Words("true or false"), ""),
    doc("study.refine_tolerance_rpm", "speed resolution of the refinement", closed(1e-6, 1e4, "rpm"), ""),
];

/// The documentation of `key` (a dotted key without element indices).
pub(crate) fn key_doc(key: &str) -> Option<&'static KeyDoc> {
    KEYS.iter().find(|d| d.key == key)
}

/// The comment printed above `key` by `gearsfd params` (`each` for an array of values).
pub(crate) fn comment(d: &KeyDoc, array: bool) -> String {
    let mut s = format!("# {}; {}", d.what, if array { "each " } else { "" });
    match d.allowed {
        Allowed::Words(w) => s.push_str(w),
        a => s.push_str(&a.describe()),
    }
    if !d.note.is_empty() {
        s.push_str("; ");
        s.push_str(d.note);
    }
    s
}

/// Insert the comment of each documented key above its line in TOML text written by the `toml` crate
/// (sections as `[name]` headers, one `key = value` line per key).
pub(crate) fn annotate(text: &str) -> String {
    let mut out = String::with_capacity(text.len() * 3);
    let mut section = String::new();
    for line in text.lines() {
        let trimmed = line.trim();
        if let Some(name) = trimmed.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            section = name.trim().to_string();
        } else if let Some((key, value)) = trimmed.split_once('=') {
            let key = key.trim();
            let dotted = if section.is_empty() { key.to_string() } else { format!("{section}.{key}") };
            if let Some(d) = key_doc(&dotted) {
                let array = value.trim_start().starts_with('[') && !matches!(d.allowed, Allowed::Words(_));
                out.push_str(&comment(d, array));
                out.push('\n');
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}
