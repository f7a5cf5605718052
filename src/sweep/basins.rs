//! Basins of attraction along a parameter: a *global continuation* (Datseris, Rossi & Wagemakers, Chaos 33
//! (2023) 073151) over any periodically forced [`Jacobian`] system, on its stroboscopic map (period `T` of
//! the forcing at the parameter value, phase 0).
//!
//! At each parameter value ([`basins_at`]):
//! 1. **Seeds.** The representative states of the previous value's attractors are iterated first: they
//!    find where those attractors went, but they are not samples and never count in the fractions.
//! 2. **Samples.** `N` initial conditions, each a pure function of (seed, chain, parameter index, sample
//!    index, draw): SplitMix64 (Steele, Lea & Flood, OOPSLA 2014) seeded by a hash of those five numbers
//!    ([`sample_stream`]), uniform in the [`SamplingBox`] (per-coordinate centre and half-width). A sample
//!    the family rejects ([`BasinFamily::accept`]) is drawn again with the next draw counter; the redraws are
//!    counted ([`BasinPoint::redrawn`]).
//! 3. **Identification** of one initial condition (after `AttractorsViaRecurrences`, Datseris &
//!    Wagemakers, Chaos 32 (2022) 023104; the setting names follow its keywords) — after every map
//!    iteration, in this order:
//!    - *diverged*: a non-finite state, or a state outside the escape box of the [`SamplingBox`];
//!      *failed*: the system could not be evaluated (e.g. a damper journal at its clearance). Both are
//!      counted separately from *unresolved* and from every attractor;
//!    - *known attractor*: the state lies in the neighbourhood of one of the attractors already found at
//!      this value — within `near_tolerance[c]` of one of its stroboscopic points in every projected
//!      coordinate `c`, or in one of the grid cells (below) its discovery kept returning to — for
//!      `consecutive_near` consecutive iterations (the role of Attractors.jl's
//!      `consecutive_attractor_steps`);
//!    - *recurrence*: the projected state's cell of a sparse grid (a hash set of integer cell indices,
//!      cell size `cell_size[c]` per projected coordinate, cells counted from the box centre) was visited
//!      before by this trajectory, for `consecutive_recurrences` consecutive iterations
//!      (`consecutive_recurrences`). The trajectory then settles for `settle_iterations` more iterations and
//!      records `section_points` stroboscopic points (with the peak-to-peak values of the observed
//!      coordinates over them): a candidate for a new attractor. Entering a known attractor's
//!      neighbourhood during these phases still identifies it as that attractor (the recurrence was a slow
//!      transient);
//!    - *unresolved*: `max_iterations` iterations before a recurrence or a known attractor — recorded as
//!      such, never forced into a class.
//!
//!    The sparse grid belongs to the trajectory (Attractors.jl labels the cells of a shared grid instead):
//!    no sample's outcome depends on another's path, which is what lets the samples run in parallel.
//! 4. **Batches.** Initial conditions run in batches of `batch` (seeds first, then samples in index order)
//!    against the attractors known when the batch starts; the candidates of a batch are merged in index
//!    order — a candidate with at least half of its recorded points in the neighbourhood of an attractor
//!    added earlier in the same batch is that attractor — and the new ones are classified. The batch size,
//!    not the thread count, fixes what is known when, so results do not depend on the thread count.
//! 5. **Classification** of a new attractor with the library's rules: [`point_stability`] on its
//!    recorded section (shooting where the section points repeat or return, λ1 where configured, the class
//!    by [`crate::results::class::decide`]). Its stored section set is the converged orbit's `n` points for
//!    a stable period-n orbit, the last `n` points when the points repeat without a converged orbit, and
//!    all recorded points otherwise; the representative state is the orbit's point at phase 0, else the
//!    last recorded point.
//! 6. **Fractions** are of the `N` drawn samples (unresolved, diverged and failed included and reported),
//!    with the standard error `sqrt(f(1 − f)/N)` of a binomial proportion. Attractors are numbered after
//!    all samples, in order of the lowest sample index that reached them; attractors reached only by seeds
//!    follow in seed order (their fraction is 0).
//!
//! Along the parameter ([`continue_basins`]) the attractors of each value are matched to the previous
//! value's ([`match_attractors`]): greedily by the Hausdorff distance of their section sets (in the full
//! state), closest pair first, pairs farther than `match_threshold` never matched (the matching of
//! attractors by the distance of their state-space sets in Attractors.jl's global continuation; an infinite
//! threshold matches as long as partners are left). A matched attractor keeps its id; an unmatched one gets
//! the next unused id and a [`EventKind::Birth`]; a previous attractor left unmatched ends with a
//! [`EventKind::Death`].

use super::schedule::map_indexed;
use crate::analysis::reference::SplitMix64;
use crate::analysis::{AnalysisError, Integrator, Stability};
use crate::case::stability::{PointStability, StabilityOptions, SystemSettings, point_stability};
use crate::case::{Completion, Interrupt};
use crate::integrate::{
    DenseOutput, IntegrateError, Jacobian, Limits, Observer, Rk4, State, StepInfo, integrate,
};
use crate::results::rules::hausdorff;
use crate::vocab::MotionClass;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::ops::ControlFlow;

/// Errors of the basin computation. Each variant carries the numbers needed to diagnose it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BasinError {
    /// An invalid setting.
    #[error("invalid basin setting {field} = {value}: {allowed}")]
    InvalidSetting {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// Two vectors that must have the same length do not.
    #[error("{what} has {found} entries, expected {expected}")]
    DimensionMismatch {
        /// What.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Found length.
        found: usize,
    },
    /// The family rejected `max_redraws` draws of one sample in a row.
    #[error(
        "sample {sample} at parameter index {param_index}: {max_redraws} draws rejected in a row \
         (max_redraws = {max_redraws}); the sampling box and the acceptance rule leave almost no room"
    )]
    TooManyRedraws {
        /// Parameter index.
        param_index: u32,
        /// Sample index.
        sample: u32,
        /// The limit.
        max_redraws: u32,
    },
    /// The system at a parameter value could not be built.
    #[error("the system at parameter {param} could not be built: {message}")]
    System {
        /// The parameter value.
        param: f64,
        /// Why.
        message: String,
    },
    /// An integration failed for a reason that is neither divergence nor a failed evaluation (a step
    /// limit, an invalid step).
    #[error("integration at parameter {param} failed: {source}")]
    Integrate {
        /// The parameter value.
        param: f64,
        /// The integrator's error.
        source: IntegrateError,
    },
    /// The classification of a new attractor failed.
    #[error("classification of an attractor at parameter {param} failed: {source}")]
    Analysis {
        /// The parameter value.
        param: f64,
        /// The analysis error.
        source: AnalysisError,
    },
}

/// Where initial conditions are drawn and where a trajectory counts as diverged, per state coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SamplingBox {
    /// Centre of the box.
    pub centre: Vec<f64>,
    /// Half-width of the box (0: the coordinate is not sampled and stays at the centre).
    pub half_width: Vec<f64>,
    /// Half-width of the escape box around the same centre: a stroboscopic state outside it has diverged
    /// (`f64::INFINITY`: no bound on that coordinate).
    pub escape: Vec<f64>,
}

impl SamplingBox {
    /// A box with centre, half-widths (finite, ≥ 0) and escape half-widths (> 0, ≥ the half-width;
    /// infinite allowed), all of one length.
    pub fn new(centre: Vec<f64>, half_width: Vec<f64>, escape: Vec<f64>) -> Result<Self, BasinError> {
        let n = centre.len();
        for (what, v) in [("half_width", &half_width), ("escape", &escape)] {
            if v.len() != n {
                return Err(BasinError::DimensionMismatch { what, expected: n, found: v.len() });
            }
        }
        if let Some(&c) = centre.iter().find(|c| !c.is_finite()) {
            return Err(BasinError::InvalidSetting { field: "centre", value: c, allowed: "finite" });
        }
        for (&h, &e) in half_width.iter().zip(&escape) {
            if !(h.is_finite() && h >= 0.0) {
                return Err(BasinError::InvalidSetting {
                    field: "half_width",
                    value: h,
                    allowed: "finite, ≥ 0",
                });
            }
            if e.is_nan() || e <= 0.0 || e < h {
                return Err(BasinError::InvalidSetting {
                    field: "escape",
                    value: e,
                    allowed: "> 0 and ≥ the coordinate's half_width (infinite for no bound)",
                });
            }
        }
        Ok(Self { centre, half_width, escape })
    }

    /// Number of coordinates.
    pub fn dim(&self) -> usize {
        self.centre.len()
    }

    /// A point uniform in the box from `rng` (one uniform per coordinate, in coordinate order).
    pub fn draw(&self, rng: &mut SplitMix64) -> Vec<f64> {
        self.centre.iter().zip(&self.half_width).map(|(c, h)| c + h * (2.0 * rng.uniform() - 1.0)).collect()
    }

    /// Whether `y` lies outside the escape box.
    pub fn escaped(&self, y: &[f64]) -> bool {
        y.iter().zip(&self.centre).zip(&self.escape).any(|((v, c), e)| (v - c).abs() > *e)
    }
}

/// A periodically forced system whose parameter can be set: what [`continue_basins`] needs of it. The
/// family is shared by the worker threads; each builds its own systems.
pub trait BasinFamily: Sync {
    /// The system at one parameter value.
    type System: Jacobian;
    /// The system at `param`.
    fn system(&self, param: f64) -> Result<Self::System, BasinError>;
    /// The forcing period `T` at `param` (the stroboscopic map's period), in the system's time unit.
    fn period(&self, param: f64) -> f64;
    /// RK4 steps per period at `param` (≥ 1).
    fn steps_per_period(&self, param: f64) -> u32;
    /// The sampling box at `param`.
    fn sampling_box(&self, param: f64) -> SamplingBox;
    /// Whether an initial condition drawn at `param` is admissible (default: all are); a rejected one is
    /// drawn again.
    fn accept(&self, _param: f64, _y: &[f64]) -> bool {
        true
    }
    /// Coordinates whose peak-to-peak values are recorded for each attractor.
    fn observed(&self) -> Vec<usize>;
}

/// Settings of the basin computation (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BasinSettings {
    /// Samples `N` per parameter value (≥ 1).
    pub samples: u32,
    /// Seed of the sample streams.
    pub seed: u64,
    /// Index of the chain (e.g. the damper variant) in the sample streams.
    pub chain: u64,
    /// State coordinates of the recurrence grid and of the neighbourhood test.
    pub projection: Vec<usize>,
    /// Cell size per projected coordinate (> 0).
    pub cell_size: Vec<f64>,
    /// Neighbourhood half-width per projected coordinate (> 0); [`BasinSettings::new`] sets the cell size.
    pub near_tolerance: Vec<f64>,
    /// Consecutive iterations in a known attractor's neighbourhood that identify it (default 2; the role
    /// of Attractors.jl's `consecutive_attractor_steps`).
    pub consecutive_near: u32,
    /// Consecutive recurrences to visited cells that declare a candidate attractor (default 100; the role
    /// of Attractors.jl's `consecutive_recurrences`).
    pub consecutive_recurrences: u32,
    /// Iterations after the recurrence before a candidate's points are recorded (default 100).
    pub settle_iterations: u32,
    /// Stroboscopic points recorded for a candidate (default 100; the class rule's geometric tests need
    /// `min_points` of them).
    pub section_points: u32,
    /// Iterations before a sample without recurrence or known attractor is unresolved (default 1000).
    pub max_iterations: u32,
    /// Draws of one sample before [`BasinError::TooManyRedraws`] (default 1000).
    pub max_redraws: u32,
    /// Largest Hausdorff distance of two section sets matched across parameter values (default ∞).
    pub match_threshold: f64,
    /// Initial conditions per batch (default 16; module docs, item 4).
    pub batch: u32,
    /// Worker threads (default 1; results do not depend on it).
    pub threads: usize,
    /// Step limit per integration call.
    pub limits: Limits,
    /// The analysis of a new attractor (shooting, λ1, the class rule).
    pub stability: StabilityOptions,
}

impl BasinSettings {
    /// `samples` samples, a grid of `cell_size` over `projection`, neighbourhoods of the cell size, the
    /// defaults of the field docs and the analysis `stability`.
    pub fn new(
        samples: u32,
        projection: Vec<usize>,
        cell_size: Vec<f64>,
        stability: StabilityOptions,
    ) -> Self {
        Self {
            samples,
            seed: 0,
            chain: 0,
            near_tolerance: cell_size.clone(),
            projection,
            cell_size,
            consecutive_near: 2,
            consecutive_recurrences: 100,
            settle_iterations: 100,
            section_points: 100,
            max_iterations: 1000,
            max_redraws: 1000,
            match_threshold: f64::INFINITY,
            batch: 16,
            threads: 1,
            limits: Limits::default(),
            stability,
        }
    }

    /// Check the settings against a system of dimension `dim`.
    pub fn validate(&self, dim: usize) -> Result<(), BasinError> {
        let count = |field, value: u32| {
            if value == 0 {
                Err(BasinError::InvalidSetting { field, value: 0.0, allowed: "an integer ≥ 1" })
            } else {
                Ok(())
            }
        };
        count("samples", self.samples)?;
        count("consecutive_near", self.consecutive_near)?;
        count("consecutive_recurrences", self.consecutive_recurrences)?;
        count("section_points", self.section_points)?;
        count("max_iterations", self.max_iterations)?;
        count("max_redraws", self.max_redraws)?;
        count("batch", self.batch)?;
        if self.projection.is_empty() {
            return Err(BasinError::DimensionMismatch { what: "projection", expected: 1, found: 0 });
        }
        if let Some(&c) = self.projection.iter().find(|&&c| c >= dim) {
            return Err(BasinError::InvalidSetting {
                field: "projection",
                value: c as f64,
                allowed: "state coordinates below the system's dimension",
            });
        }
        for (what, v) in [("cell_size", &self.cell_size), ("near_tolerance", &self.near_tolerance)] {
            if v.len() != self.projection.len() {
                return Err(BasinError::DimensionMismatch {
                    what,
                    expected: self.projection.len(),
                    found: v.len(),
                });
            }
            if let Some(&x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                return Err(BasinError::InvalidSetting { field: what, value: x, allowed: "finite and > 0" });
            }
        }
        if self.match_threshold.is_nan() || self.match_threshold < 0.0 {
            return Err(BasinError::InvalidSetting {
                field: "match_threshold",
                value: self.match_threshold,
                allowed: "≥ 0 (infinite for no bound)",
            });
        }
        Ok(())
    }
}

/// The random stream of one draw: SplitMix64 (Steele, Lea & Flood, OOPSLA 2014) seeded by a hash of
/// (seed, chain, parameter index, sample index, draw) in which each number is folded in by one SplitMix64
/// step, `h ← SplitMix64(h XOR v).next()`, starting from `h = SplitMix64(seed).next()`. A sample is thus
/// a pure function of these five numbers, whatever thread draws it and in whatever order.
pub fn sample_stream(seed: u64, chain: u64, param_index: u64, sample: u64, draw: u64) -> SplitMix64 {
    let mut h = SplitMix64(seed).next_u64();
    for v in [chain, param_index, sample, draw] {
        h = SplitMix64(h ^ v).next_u64();
    }
    SplitMix64(h)
}

/// A count of samples and its share of the `N` samples, with the binomial standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fraction {
    /// Samples.
    pub count: u32,
    /// `f = count / N`.
    pub fraction: f64,
    /// `sqrt(f (1 − f) / N)`.
    pub standard_error: f64,
}

impl Fraction {
    /// `count` of `n` samples.
    pub fn of(count: u32, n: u32) -> Self {
        let n = f64::from(n.max(1));
        let f = f64::from(count) / n;
        Self { count, fraction: f, standard_error: (f * (1.0 - f) / n).sqrt() }
    }
}

/// What became of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleOutcome {
    /// It reached the attractor with this id.
    Attractor(u32),
    /// `max_iterations` without a recurrence or a known attractor.
    Unresolved,
    /// Non-finite, or outside the escape box.
    Diverged,
    /// The system could not be evaluated along it.
    Failed,
}

/// One attractor at one parameter value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BasinAttractor {
    /// Id: at [`basins_at`] the order of discovery (module docs, item 6); along a continuation the id
    /// that persists across parameter values.
    pub id: u32,
    /// Motion class (the library's rule).
    #[serde(with = "crate::vocab::verdict")]
    pub class: MotionClass,
    /// Period multiple n of periodic motion.
    pub period_n: Option<u32>,
    /// Why the class (the rule's reason name).
    pub reason: String,
    /// λ1 (1/(the system's time unit)), when exponents were computed.
    pub lambda1: Option<f64>,
    /// Spread of λ1.
    pub lambda1_spread: Option<f64>,
    /// Stability of the converged orbit, when shooting converged.
    pub orbit_stability: Option<Stability>,
    /// Largest multiplier modulus of the converged orbit.
    pub max_multiplier: Option<f64>,
    /// Peak-to-peak value of each observed coordinate over the recorded points' periods.
    pub ppv: Vec<f64>,
    /// The observed coordinates (the order of `ppv`).
    pub observed: Vec<usize>,
    /// Share of the samples that reached it.
    pub basin: Fraction,
    /// Lowest sample index that reached it (None: found by a seed only).
    pub first_sample: Option<u32>,
    /// Index of the first seed that reached it, if any.
    pub first_seed: Option<u32>,
    /// Representative state at phase 0.
    pub representative: Vec<f64>,
    /// Its stroboscopic set (module docs, item 5).
    pub section: Vec<Vec<f64>>,
    /// Hausdorff distance to the previous parameter value's attractor with the same id (None: first value
    /// or born here).
    pub matched_distance: Option<f64>,
}

/// The basins at one parameter value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BasinPoint {
    /// Index of the parameter value.
    pub param_index: u32,
    /// The parameter value.
    pub param: f64,
    /// Samples `N`.
    pub samples: u32,
    /// The attractors, in order of the lowest sample index that reached them (then seed-only ones).
    pub attractors: Vec<BasinAttractor>,
    /// Samples left unresolved.
    pub unresolved: Fraction,
    /// Samples that diverged.
    pub diverged: Fraction,
    /// Samples along which the system could not be evaluated.
    pub failed: Fraction,
    /// Draws rejected by the family's acceptance rule and drawn again.
    pub redrawn: u64,
    /// Seeds iterated (the previous value's attractors).
    pub seeds: u32,
    /// Map iterations spent on the samples.
    pub sample_iterations: u64,
    /// Map iterations spent on the seeds.
    pub seed_iterations: u64,
    /// New attractors classified at this value (one per attractor found, duplicates merged first).
    pub classified: u32,
    /// The outcome of every sample, by sample index.
    pub outcomes: Vec<SampleOutcome>,
}

/// A change in the set of attractors between two parameter values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// An attractor exists at `param` that matches none at `previous_param`.
    Birth,
    /// An attractor at `previous_param` matches none at `param`.
    Death,
}

/// A birth or death of an attractor between two successive parameter values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BasinEvent {
    /// Birth or death.
    pub kind: EventKind,
    /// Attractor id.
    pub id: u32,
    /// Index of the parameter value where the change is seen.
    pub param_index: u32,
    /// That value.
    pub param: f64,
    /// The value before it.
    pub previous_param: f64,
}

/// A global continuation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BasinContinuation {
    /// One point per parameter value, in the order given.
    pub points: Vec<BasinPoint>,
    /// Births and deaths, in parameter order (births before deaths at one value, each by id).
    pub events: Vec<BasinEvent>,
}

// ---- Identification of one initial condition.

/// The cell of the sparse grid that holds `y`: `floor((y_c − centre_c) / cell_size_c)` over the projected
/// coordinates `c`.
fn cell_of(y: &[f64], s: &BasinSettings, centre: &[f64]) -> Vec<i64> {
    s.projection.iter().zip(&s.cell_size).map(|(&c, h)| ((y[c] - centre[c]) / h).floor() as i64).collect()
}

/// An attractor known at the current parameter value, for the neighbourhood test: its projected section
/// points with the per-coordinate tolerance, and the grid cells its candidate kept returning to (the cells
/// Attractors.jl labels as the attractor's; they let a trajectory on a non-periodic attractor be recognised
/// between its recorded points).
#[derive(Debug, Clone)]
struct Known {
    /// Projected section points.
    points: Vec<Vec<f64>>,
    /// Bounding box of the projected points, widened by the tolerance.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Cells of the section and of its candidate's recurrence streak, settling and recorded points.
    cells: HashSet<Vec<i64>>,
}

impl Known {
    /// The neighbourhood of `section` (full states), of its cells and of `cells`.
    fn of(section: &[Vec<f64>], cells: &HashSet<Vec<i64>>, s: &BasinSettings, centre: &[f64]) -> Self {
        let (projection, tol) = (&s.projection, &s.near_tolerance);
        let points: Vec<Vec<f64>> =
            section.iter().map(|p| projection.iter().map(|&c| p[c]).collect()).collect();
        let m = projection.len();
        let mut lo = vec![f64::INFINITY; m];
        let mut hi = vec![f64::NEG_INFINITY; m];
        for p in &points {
            for c in 0..m {
                lo[c] = lo[c].min(p[c] - tol[c]);
                hi[c] = hi[c].max(p[c] + tol[c]);
            }
        }
        let mut cells = cells.clone();
        cells.extend(section.iter().map(|y| cell_of(y, s, centre)));
        Self { points, lo, hi, cells }
    }

    /// Whether the state with projection `z` and grid cell `cell` lies in one of the cells, or within
    /// `tol` of one of the points in every projected coordinate.
    fn near(&self, z: &[f64], cell: &[i64], tol: &[f64]) -> bool {
        if self.cells.contains(cell) {
            return true;
        }
        if z.iter().zip(&self.lo).zip(&self.hi).any(|((v, lo), hi)| v < lo || v > hi) {
            return false;
        }
        self.points.iter().any(|p| p.iter().zip(z).zip(tol).all(|((a, b), t)| (a - b).abs() <= *t))
    }
}

/// A candidate for a new attractor: its recorded stroboscopic points, the PPV over their periods and the
/// cells it kept returning to.
#[derive(Debug, Clone)]
struct Candidate {
    points: Vec<Vec<f64>>,
    ppv: Vec<f64>,
    /// The cells of the recurrence streak, the settling and the recorded points.
    cells: HashSet<Vec<i64>>,
}

/// The outcome of one initial condition.
#[derive(Debug, Clone)]
enum Identified {
    Known(usize),
    New(Candidate),
    Unresolved,
    Diverged,
    Failed,
}

/// The observed coordinates' ranges from the step ends and three dense-output points per step (as the
/// continuation chain's window observer takes them).
struct Range<'a> {
    observed: &'a [usize],
    min: Vec<f64>,
    max: Vec<f64>,
    buf: Vec<f64>,
}

impl Observer for Range<'_> {
    fn on_step(&mut self, info: &StepInfo, state: &State, dense: &dyn DenseOutput) -> ControlFlow<()> {
        let h = info.t_new - info.t_old;
        for k in 1..=4 {
            if k == 4 {
                self.buf.copy_from_slice(&state.y);
            } else {
                dense.interpolate(info.t_old + h * f64::from(k) / 4.0, &mut self.buf);
            }
            for (j, &c) in self.observed.iter().enumerate() {
                self.min[j] = self.min[j].min(self.buf[c]);
                self.max[j] = self.max[j].max(self.buf[c]);
            }
        }
        ControlFlow::Continue(())
    }
}

/// One worker's system and stepper at one parameter value.
struct Mapper<S> {
    sys: S,
    rk: Rk4,
    period: f64,
    steps: u32,
}

/// Why one map iteration did not produce a state.
enum StepEnd {
    Diverged,
    Failed,
}

impl<S: Jacobian> Mapper<S> {
    /// Advance `state` by one period; `observer` sees every step.
    fn iterate<O: Observer>(
        &mut self,
        state: &mut State,
        k: u64,
        bx: &SamplingBox,
        limits: &Limits,
        observer: &mut O,
        param: f64,
    ) -> Result<Result<(), StepEnd>, BasinError> {
        let t_end = (k + 1) as f64 * self.period;
        match integrate(&mut self.sys, &mut self.rk, state, t_end, limits, observer) {
            Ok(_) if bx.escaped(&state.y) => Ok(Err(StepEnd::Diverged)),
            Ok(_) => Ok(Ok(())),
            Err(IntegrateError::NonFiniteState { .. }) => Ok(Err(StepEnd::Diverged)),
            Err(IntegrateError::Eval(_)) => Ok(Err(StepEnd::Failed)),
            Err(source) => Err(BasinError::Integrate { param, source }),
        }
    }
}

/// The consecutive-visit counter of the neighbourhood test.
#[derive(Default)]
struct NearCounter {
    last: Option<usize>,
    count: u32,
}

impl NearCounter {
    /// Update with the state `y` and its grid cell; `Some(a)` once attractor `a` has been near
    /// `consecutive_near` times in a row.
    fn update(
        &mut self,
        y: &[f64],
        cell: &[i64],
        known: &[Known],
        s: &BasinSettings,
        z: &mut Vec<f64>,
    ) -> Option<usize> {
        z.clear();
        z.extend(s.projection.iter().map(|&c| y[c]));
        match known.iter().position(|a| a.near(z, cell, &s.near_tolerance)) {
            Some(a) => {
                if self.last == Some(a) {
                    self.count += 1;
                } else {
                    self.last = Some(a);
                    self.count = 1;
                }
                (self.count >= s.consecutive_near).then_some(a)
            }
            None => {
                self.last = None;
                self.count = 0;
                None
            }
        }
    }
}

/// Follow one initial condition on the stroboscopic map until it is identified (module docs, item 3).
/// `None`: interrupted. The second value is the number of map iterations.
fn identify<S: Jacobian>(
    m: &mut Mapper<S>,
    y0: Vec<f64>,
    known: &[Known],
    bx: &SamplingBox,
    observed: &[usize],
    s: &BasinSettings,
    param: f64,
    interrupt: &Interrupt,
) -> Result<Option<(Identified, u64)>, BasinError> {
    if bx.escaped(&y0) {
        return Ok(Some((Identified::Diverged, 0)));
    }
    // τ = 0 (phase 0); the driver restarts the stepper's grid there
    let mut state = State::new(0.0, y0);
    let mut visited: HashSet<Vec<i64>> = HashSet::new();
    let mut near = NearCounter::default();
    let mut z = Vec::with_capacity(s.projection.len());
    let mut recurrences = 0u32;
    // the cells since the last first visit: all revisits, the recurrent set
    let mut streak: Vec<Vec<i64>> = Vec::new();
    let mut k = 0u64;
    let end = |e: StepEnd| match e {
        StepEnd::Diverged => Identified::Diverged,
        StepEnd::Failed => Identified::Failed,
    };
    // Recurrence phase.
    loop {
        if interrupt.is_set() {
            return Ok(None);
        }
        if k >= u64::from(s.max_iterations) {
            return Ok(Some((Identified::Unresolved, k)));
        }
        if let Err(e) = m.iterate(&mut state, k, bx, &s.limits, &mut (), param)? {
            return Ok(Some((end(e), k + 1)));
        }
        k += 1;
        let cell = cell_of(&state.y, s, &bx.centre);
        if let Some(a) = near.update(&state.y, &cell, known, s, &mut z) {
            return Ok(Some((Identified::Known(a), k)));
        }
        if visited.contains(&cell) {
            recurrences += 1;
            streak.push(cell);
            if recurrences >= s.consecutive_recurrences {
                break;
            }
        } else {
            visited.insert(cell);
            recurrences = 0;
            streak.clear();
        }
    }
    // Settling, then the recorded points.
    for _ in 0..s.settle_iterations {
        if interrupt.is_set() {
            return Ok(None);
        }
        if let Err(e) = m.iterate(&mut state, k, bx, &s.limits, &mut (), param)? {
            return Ok(Some((end(e), k + 1)));
        }
        k += 1;
        let cell = cell_of(&state.y, s, &bx.centre);
        if let Some(a) = near.update(&state.y, &cell, known, s, &mut z) {
            return Ok(Some((Identified::Known(a), k)));
        }
        streak.push(cell);
    }
    let mut range = Range {
        observed,
        min: vec![f64::INFINITY; observed.len()],
        max: vec![f64::NEG_INFINITY; observed.len()],
        buf: vec![0.0; state.y.len()],
    };
    let mut points = Vec::with_capacity(s.section_points as usize);
    for _ in 0..s.section_points {
        if interrupt.is_set() {
            return Ok(None);
        }
        if let Err(e) = m.iterate(&mut state, k, bx, &s.limits, &mut range, param)? {
            return Ok(Some((end(e), k + 1)));
        }
        k += 1;
        let cell = cell_of(&state.y, s, &bx.centre);
        if let Some(a) = near.update(&state.y, &cell, known, s, &mut z) {
            return Ok(Some((Identified::Known(a), k)));
        }
        streak.push(cell);
        points.push(state.y.clone());
    }
    let ppv = range.min.iter().zip(&range.max).map(|(a, b)| b - a).collect();
    Ok(Some((Identified::New(Candidate { points, ppv, cells: streak.into_iter().collect() }), k)))
}

// ---- One parameter value.

/// The `N` initial conditions at one parameter value (module docs, item 2) and the number of draws the
/// family rejected: sample `i` is the first accepted draw `d = 0, 1, …` of [`sample_stream`]`(seed, chain,
/// param_index, i, d)`, so it does not depend on `N` or on any other sample.
pub fn draw_samples<F: BasinFamily>(
    family: &F,
    param_index: u32,
    param: f64,
    s: &BasinSettings,
) -> Result<(Vec<Vec<f64>>, u64), BasinError> {
    let bx = family.sampling_box(param);
    let mut redrawn = 0u64;
    let mut out = Vec::with_capacity(s.samples as usize);
    for i in 0..s.samples {
        let mut draw = 0u32;
        let y = loop {
            let mut rng =
                sample_stream(s.seed, s.chain, u64::from(param_index), u64::from(i), u64::from(draw));
            let y = bx.draw(&mut rng);
            if family.accept(param, &y) {
                break y;
            }
            draw += 1;
            if draw >= s.max_redraws {
                return Err(BasinError::TooManyRedraws {
                    param_index,
                    sample: i,
                    max_redraws: s.max_redraws,
                });
            }
        };
        redrawn += u64::from(draw);
        out.push(y);
    }
    Ok((out, redrawn))
}

/// An attractor found at the current value, before numbering.
#[derive(Debug, Clone)]
struct Found {
    candidate: Candidate,
    /// Filled in by the classification.
    record: Option<BasinAttractor>,
    known: Known,
    first_sample: Option<u32>,
    first_seed: Option<u32>,
    samples: u32,
}

/// The stored section and representative of a classified candidate (module docs, item 5).
fn section_of<S: Jacobian>(
    m: &mut Mapper<S>,
    c: &Candidate,
    p: &PointStability,
    bx: &SamplingBox,
    s: &BasinSettings,
    param: f64,
) -> Result<(Vec<Vec<f64>>, Vec<f64>), BasinError> {
    let last = c.points.last().cloned().unwrap_or_default();
    let stable_orbit = p.attractor.as_ref().filter(|o| {
        p.motion.class == MotionClass::Periodic
            && o.multipliers.stability == Stability::Stable
            && p.motion.period_n == Some(o.n)
    });
    if let Some(o) = stable_orbit {
        let mut state = State::new(0.0, o.y0.clone());
        let mut section = vec![o.y0.clone()];
        for k in 1..o.n {
            if m.iterate(&mut state, u64::from(k - 1), bx, &s.limits, &mut (), param)?.is_err() {
                break;
            }
            section.push(state.y.clone());
        }
        return Ok((section, o.y0.clone()));
    }
    match p.motion.period_n {
        Some(n) if p.motion.class == MotionClass::Periodic => {
            let k = c.points.len();
            Ok((c.points[k.saturating_sub(n as usize)..].to_vec(), last))
        }
        _ => Ok((c.points.clone(), last)),
    }
}

/// Classify a candidate with the library's rules (module docs, item 5).
fn classify<S: Jacobian>(
    m: &mut Mapper<S>,
    c: &Candidate,
    bx: &SamplingBox,
    observed: &[usize],
    s: &BasinSettings,
    param: f64,
    interrupt: &Interrupt,
) -> Result<Option<BasinAttractor>, BasinError> {
    let settings = SystemSettings {
        period: m.period,
        integrator: Integrator::Rk4 { steps_per_period: m.steps },
        limits: s.limits,
    };
    let end = c.points.last().cloned().unwrap_or_default();
    let p = match point_stability(&mut m.sys, &settings, &end, &c.points, None, &s.stability, interrupt)
        .map_err(|source| BasinError::Analysis { param, source })?
    {
        Completion::Done(p) => p,
        Completion::Interrupted => return Ok(None),
    };
    let (section, representative) = section_of(m, c, &p, bx, s, param)?;
    let lambda = p.lyapunov.as_ref().map(|l| l.leading());
    Ok(Some(BasinAttractor {
        id: 0,
        class: p.motion.class,
        period_n: p.motion.period_n,
        reason: p.motion.reason.name().to_string(),
        lambda1: lambda.map(|l| l.0),
        lambda1_spread: lambda.map(|l| l.1),
        orbit_stability: p.attractor.as_ref().map(|o| o.multipliers.stability),
        max_multiplier: p.attractor.as_ref().map(|o| o.multipliers.max_modulus()),
        ppv: c.ppv.clone(),
        observed: observed.to_vec(),
        basin: Fraction::of(0, 1),
        first_sample: None,
        first_seed: None,
        representative,
        section,
        matched_distance: None,
    }))
}

/// Where an initial condition of a batch comes from.
#[derive(Debug, Clone, Copy)]
enum Source {
    Seed(u32),
    Sample(u32),
}

/// The basins at one parameter value (module docs, items 1–6): `seeds` are states to iterate first (the
/// previous value's representatives; not counted). Attractor ids are the local order (0, 1, …).
pub fn basins_at<F: BasinFamily>(
    family: &F,
    param_index: u32,
    param: f64,
    seeds: &[Vec<f64>],
    s: &BasinSettings,
    interrupt: &Interrupt,
) -> Result<Completion<BasinPoint>, BasinError> {
    let bx = family.sampling_box(param);
    s.validate(bx.dim())?;
    let period = family.period(param);
    if !(period.is_finite() && period > 0.0) {
        return Err(BasinError::InvalidSetting { field: "period", value: period, allowed: "finite and > 0" });
    }
    let steps = family.steps_per_period(param);
    if steps == 0 {
        return Err(BasinError::InvalidSetting {
            field: "steps_per_period",
            value: 0.0,
            allowed: "an integer ≥ 1",
        });
    }
    let observed = family.observed();
    if let Some(&c) = observed.iter().find(|&&c| c >= bx.dim()) {
        return Err(BasinError::InvalidSetting {
            field: "observed",
            value: c as f64,
            allowed: "state coordinates below the system's dimension",
        });
    }
    for seed in seeds {
        if seed.len() != bx.dim() {
            return Err(BasinError::DimensionMismatch {
                what: "seed state",
                expected: bx.dim(),
                found: seed.len(),
            });
        }
    }

    // Initial conditions: seeds, then the samples.
    let (samples, redrawn) = draw_samples(family, param_index, param, s)?;
    let mut starts: Vec<(Source, Vec<f64>)> =
        seeds.iter().enumerate().map(|(i, y)| (Source::Seed(i as u32), y.clone())).collect();
    starts.extend(samples.into_iter().enumerate().map(|(i, y)| (Source::Sample(i as u32), y)));

    let new_mapper = || -> Result<Mapper<F::System>, BasinError> {
        let sys = family.system(param)?;
        let rk = Rk4::with_steps_per_period(bx.dim(), period, steps)
            .map_err(|source| BasinError::Integrate { param, source })?;
        Ok(Mapper { sys, rk, period, steps })
    };
    let mut found: Vec<Found> = Vec::new();
    let mut outcomes = vec![SampleOutcome::Unresolved; s.samples as usize];
    // local attractor index per sample (None: not an attractor)
    let mut labels: Vec<Option<usize>> = vec![None; s.samples as usize];
    let (mut sample_iterations, mut seed_iterations, mut classified) = (0u64, 0u64, 0u32);

    for batch in starts.chunks(s.batch as usize) {
        let known: Vec<Known> = found.iter().map(|f| f.known.clone()).collect();
        let results = map_indexed(batch.len(), s.threads, new_mapper, |m, j| match m {
            Ok(m) => identify(m, batch[j].1.clone(), &known, &bx, &observed, s, param, interrupt),
            Err(e) => Err(e.clone()),
        });
        let first_new = found.len();
        for (j, r) in results.into_iter().enumerate() {
            let Some((outcome, iterations)) = r? else { return Ok(Completion::Interrupted) };
            let source = batch[j].0;
            match source {
                Source::Seed(_) => seed_iterations += iterations,
                Source::Sample(_) => sample_iterations += iterations,
            }
            let a = match outcome {
                Identified::Known(a) => Some(a),
                Identified::New(c) => {
                    // a duplicate of an attractor found earlier in this batch: at least half of its
                    // recorded points in that attractor's neighbourhood
                    let dup = (first_new..found.len()).find(|&b| {
                        let inside = c
                            .points
                            .iter()
                            .filter(|y| {
                                let z: Vec<f64> = s.projection.iter().map(|&c| y[c]).collect();
                                found[b].known.near(&z, &cell_of(y, s, &bx.centre), &s.near_tolerance)
                            })
                            .count();
                        2 * inside >= c.points.len()
                    });
                    Some(dup.unwrap_or_else(|| {
                        let known = Known::of(&c.points, &c.cells, s, &bx.centre);
                        found.push(Found {
                            candidate: c,
                            record: None,
                            known,
                            first_sample: None,
                            first_seed: None,
                            samples: 0,
                        });
                        found.len() - 1
                    }))
                }
                Identified::Unresolved | Identified::Diverged | Identified::Failed => {
                    if let Source::Sample(i) = source {
                        outcomes[i as usize] = match outcome {
                            Identified::Diverged => SampleOutcome::Diverged,
                            Identified::Failed => SampleOutcome::Failed,
                            _ => SampleOutcome::Unresolved,
                        };
                    }
                    None
                }
            };
            if let Some(a) = a {
                let f = &mut found[a];
                match source {
                    Source::Seed(i) => {
                        f.first_seed.get_or_insert(i);
                    }
                    Source::Sample(i) => {
                        f.first_sample.get_or_insert(i);
                        f.samples += 1;
                        labels[i as usize] = Some(a);
                    }
                }
            }
        }
        // Classify this batch's new attractors.
        let fresh = found.len() - first_new;
        if fresh > 0 {
            let records = map_indexed(fresh, s.threads, new_mapper, |m, j| match m {
                Ok(m) => classify(m, &found[first_new + j].candidate, &bx, &observed, s, param, interrupt),
                Err(e) => Err(e.clone()),
            });
            for (j, r) in records.into_iter().enumerate() {
                let Some(rec) = r? else { return Ok(Completion::Interrupted) };
                let f = &mut found[first_new + j];
                f.known = Known::of(&rec.section, &f.candidate.cells, s, &bx.centre);
                f.record = Some(rec);
                classified += 1;
            }
        }
    }

    // Number the attractors: lowest sample index first, then seed-only ones in seed order.
    let mut order: Vec<usize> = (0..found.len()).collect();
    order.sort_by_key(|&a| {
        (found[a].first_sample.unwrap_or(u32::MAX), found[a].first_seed.unwrap_or(u32::MAX), a)
    });
    let mut local = vec![0u32; found.len()];
    for (id, &a) in order.iter().enumerate() {
        local[a] = id as u32;
    }
    for (i, l) in labels.iter().enumerate() {
        if let Some(a) = l {
            outcomes[i] = SampleOutcome::Attractor(local[*a]);
        }
    }
    let attractors = order
        .iter()
        .filter_map(|&a| {
            let f = &found[a];
            f.record.clone().map(|r| BasinAttractor {
                id: local[a],
                basin: Fraction::of(f.samples, s.samples),
                first_sample: f.first_sample,
                first_seed: f.first_seed,
                ..r
            })
        })
        .collect();
    let count = |o: SampleOutcome| outcomes.iter().filter(|x| **x == o).count() as u32;
    Ok(Completion::Done(BasinPoint {
        param_index,
        param,
        samples: s.samples,
        attractors,
        unresolved: Fraction::of(count(SampleOutcome::Unresolved), s.samples),
        diverged: Fraction::of(count(SampleOutcome::Diverged), s.samples),
        failed: Fraction::of(count(SampleOutcome::Failed), s.samples),
        redrawn,
        seeds: seeds.len() as u32,
        sample_iterations,
        seed_iterations,
        classified,
        outcomes,
    }))
}

// ---- Along the parameter.

/// Match the attractors of a parameter value (`current`, their section sets) to the previous value's
/// (`previous`): all pairs by increasing Hausdorff distance (ties by current, then previous index), each
/// pair taken when neither side is matched yet and the distance is at most `threshold`. Returns, per
/// current attractor, the index of its match in `previous` and the distance.
pub fn match_attractors(
    previous: &[Vec<Vec<f64>>],
    current: &[Vec<Vec<f64>>],
    threshold: f64,
) -> Vec<Option<(usize, f64)>> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(previous.len() * current.len());
    for (i, c) in current.iter().enumerate() {
        for (j, p) in previous.iter().enumerate() {
            pairs.push((hausdorff(c, p), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut out = vec![None; current.len()];
    let mut taken = vec![false; previous.len()];
    for (d, i, j) in pairs {
        if d <= threshold && out[i].is_none() && !taken[j] {
            out[i] = Some((j, d));
            taken[j] = true;
        }
    }
    out
}

/// The global continuation over `params` (in the order given; module docs): each value seeded by the
/// previous value's attractors, ids matched across values, births and deaths as events.
pub fn continue_basins<F: BasinFamily>(
    family: &F,
    params: &[f64],
    s: &BasinSettings,
    interrupt: &Interrupt,
) -> Result<Completion<BasinContinuation>, BasinError> {
    let mut points: Vec<BasinPoint> = Vec::with_capacity(params.len());
    let mut events = Vec::new();
    let mut next_id = 0u32;
    for (k, &param) in params.iter().enumerate() {
        let seeds: Vec<Vec<f64>> = points
            .last()
            .map(|p| p.attractors.iter().map(|a| a.representative.clone()).collect())
            .unwrap_or_default();
        let mut point = match basins_at(family, k as u32, param, &seeds, s, interrupt)? {
            Completion::Done(p) => p,
            Completion::Interrupted => return Ok(Completion::Interrupted),
        };
        let previous: &[BasinAttractor] = points.last().map_or(&[], |p| p.attractors.as_slice());
        let prev_sets: Vec<Vec<Vec<f64>>> = previous.iter().map(|a| a.section.clone()).collect();
        let cur_sets: Vec<Vec<Vec<f64>>> = point.attractors.iter().map(|a| a.section.clone()).collect();
        let matches = match_attractors(&prev_sets, &cur_sets, s.match_threshold);
        let mut ids = Vec::with_capacity(matches.len());
        let mut births = Vec::new();
        for (a, m) in point.attractors.iter_mut().zip(&matches) {
            let id = match m {
                Some((j, d)) => {
                    a.matched_distance = Some(*d);
                    previous[*j].id
                }
                None => {
                    let id = next_id;
                    next_id += 1;
                    if k > 0 {
                        births.push(id);
                    }
                    id
                }
            };
            ids.push((a.id, id));
            a.id = id;
        }
        for o in &mut point.outcomes {
            if let SampleOutcome::Attractor(local) = o
                && let Some((_, id)) = ids.iter().find(|(l, _)| l == local)
            {
                *o = SampleOutcome::Attractor(*id);
            }
        }
        let mut deaths: Vec<u32> = previous
            .iter()
            .enumerate()
            .filter(|(j, _)| !matches.iter().any(|m| m.is_some_and(|(jj, _)| jj == *j)))
            .map(|(_, a)| a.id)
            .collect();
        births.sort_unstable();
        deaths.sort_unstable();
        let previous_param = if k > 0 { params[k - 1] } else { param };
        for (kind, list) in [(EventKind::Birth, births), (EventKind::Death, deaths)] {
            for id in list {
                events.push(BasinEvent { kind, id, param_index: k as u32, param, previous_param });
            }
        }
        points.push(point);
    }
    Ok(Completion::Done(BasinContinuation { points, events }))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn fractions_carry_the_binomial_standard_error() {
        let f = Fraction::of(250, 1000);
        assert_eq!((f.count, f.fraction), (250, 0.25));
        assert!((f.standard_error - (0.25f64 * 0.75 / 1000.0).sqrt()).abs() < 1e-16);
        assert_eq!(Fraction::of(1000, 1000).standard_error, 0.0);
    }

    #[test]
    fn sample_streams_are_pure_and_differ_in_every_index() {
        let a = sample_stream(1, 2, 3, 4, 5).next_u64();
        assert_eq!(a, sample_stream(1, 2, 3, 4, 5).next_u64());
        for other in [
            sample_stream(0, 2, 3, 4, 5),
            sample_stream(1, 0, 3, 4, 5),
            sample_stream(1, 2, 0, 4, 5),
            sample_stream(1, 2, 3, 0, 5),
            sample_stream(1, 2, 3, 4, 0),
            // the same numbers in other fields
            sample_stream(1, 3, 2, 4, 5),
        ] {
            assert_ne!(other.clone().next_u64(), a);
        }
    }

    #[test]
    fn matching_takes_the_closest_pairs_first_and_respects_the_threshold() {
        let set = |x: f64| vec![vec![x, 0.0]];
        // previous at 0 and 1; current at 0.9, 0.1, 5: 0.1 ↔ 0 (0.1), 0.9 ↔ 1 (0.1), 5 unmatched
        let m = match_attractors(&[set(0.0), set(1.0)], &[set(0.9), set(0.1), set(5.0)], 1.0);
        assert_eq!(m.iter().map(|x| x.map(|(j, _)| j)).collect::<Vec<_>>(), vec![Some(1), Some(0), None]);
        assert!((m[0].unwrap().1 - 0.1).abs() < 1e-12);
        // one previous, two current: the closer one wins, the other is new
        let m = match_attractors(&[set(0.0)], &[set(0.3), set(0.2)], f64::INFINITY);
        assert_eq!(m.iter().map(|x| x.map(|(j, _)| j)).collect::<Vec<_>>(), vec![None, Some(0)]);
        // beyond the threshold nothing matches
        assert_eq!(match_attractors(&[set(0.0)], &[set(2.0)], 1.0), vec![None]);
    }

    #[test]
    fn the_neighbourhood_is_per_coordinate_or_a_recorded_cell() {
        let stab = StabilityOptions::single(10, None, 8);
        let mut s = BasinSettings::new(1, vec![0, 1], vec![1.0, 1.0], stab);
        s.near_tolerance = vec![0.1, 0.2];
        let centre = [0.0, 0.0, 0.0];
        let section = [vec![0.0, 0.0, 9.0], vec![1.0, 1.0, 9.0]];
        // a cell the discovery kept returning to: [3, 4) × [3, 4)
        let k = Known::of(&section, &HashSet::from([vec![3, 3]]), &s, &centre);
        let near = |z: [f64; 2]| k.near(&z, &cell_of(&[z[0], z[1], 0.0], &s, &centre), &s.near_tolerance);
        assert!(near([0.05, -0.15]), "within the tolerance, in another cell");
        assert!(near([1.09, 1.19]));
        assert!(!near([-0.15, -0.5]), "beyond the x tolerance, outside the points' cells");
        assert!(near([0.95, 0.05]), "in the cell of a point");
        assert!(near([3.01, 3.99]), "in the cell of a recorded point");
        assert!(!near([2.5, 2.5]), "between them is near none");
    }
}
