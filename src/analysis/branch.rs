//! Bifurcation branches: pseudo-arclength continuation of period-`n` orbits of a periodically forced system
//! in a scalar parameter `p`, with the bifurcations along the branch located and branch switching at period
//! doublings.
//!
//! **Problem.** A [`ParameterFamily`] gives the system `y' = f(t, y; p)` and its forcing period `T(p)` at each
//! parameter value. A period-`n` orbit is a zero of the periodicity residual
//! `F(y0, p) = φ_{nT(p)}(y0; p) − y0` (the flow from `t = 0`, the forcing phase 0). The forcing fixes the
//! phase of the orbit, so — unlike an autonomous limit cycle — **no phase condition is needed and the period
//! is not an unknown**; a family whose forcing period depends on `p` (the Duffing frequency Ω, the gear
//! speed) is handled by integrating over `nT(p)` at every evaluation, so `∂F/∂p` contains the change of the
//! period.
//!
//! **Method.** Keller's pseudo-arclength continuation (H. B. Keller, "Numerical solution of bifurcation and
//! nonlinear eigenvalue problems", in *Applications of Bifurcation Theory*, Academic Press 1977, pp. 359–384;
//! E. L. Allgower & K. Georg, *Numerical Continuation Methods*, Springer 1990, ch. 2; E. J. Doedel, *Lecture
//! notes on numerical analysis of nonlinear equations*, AUTO documentation, §3). Unknowns `x = (y0, p)`;
//! Newton on `F(y0, p) = 0` plus the arclength constraint `⟨x − x_k, τ⟩_w = Δs` with the Jacobian
//! `[M − I | F_p; w·τ]`: `∂F/∂y0 = M − I` from the monodromy matrix `M` (variational equations, seed
//! Eqs. (35)–(36)), `F_p` by a central difference with step [`BranchSettings::dp`] (the flow is only
//! piecewise smooth on non-smooth models, so a difference of flows is what a derivative can be there).
//! Predictor: the unit tangent at the first point (the null vector of `[M − I | F_p]`, from an SVD), the
//! secant of the last two points after that. Step control: halved when Newton fails or an iterate moves farther
//! than `Δs` from the predictor (so a step's secant turns by at most 45° from the last one); multiplied by `growth` after an easy
//! step (at most `easy_iterations` Newton iterations); bounded by `ds_min` and `ds_max`. Stops at the ends of
//! the range (the last point is corrected onto the end with `p` fixed), after `max_steps` accepted steps,
//! when the branch closes on itself, or when the step falls below `ds_min` (all normal ends: [`BranchStop`]).
//!
//! **Arclength norm.** `‖(Δy, Δp)‖_w² = (HI − LO)²/(d·Y²) · Σ Δy_i² + Δp²` with `d` the state dimension and
//! `Y` = [`BranchSettings::state_scale`]: the parameter is weighted by `1/(HI − LO)` against the state's RMS
//! change in units of `Y`, and the whole norm is multiplied by `HI − LO` so that arclengths, step sizes and
//! location tolerances are in the parameter's units (on a branch flat in `y`, `Δs = |Δp|`; always
//! `Δs ≥ |Δp|`).
//!
//! **Discretisation.** Classical RK4 with a fixed number of steps per forcing period
//! ([`BranchSettings::steps_per_period`], step `T(p)/N`): the discrete flow is then a smooth function of
//! `(y0, p)`. An adaptive step count would change in jumps along the branch and make the map jump.
//!
//! **Bifurcations** (Yu. A. Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd ed., Springer 2004,
//! §10.2; W. Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*, SIAM 2000, ch. 4 and
//! 10) from sign changes, between consecutive branch points, of three test functions of the multipliers
//! `μ_i` of `M`, each written `sign(∏ z) · min |z|` over its factors `z` (the sign of the classical product,
//! the scale of its factor nearest zero: continuous, zero exactly where the product is, and free of the
//! overflow a product of 120 factors would have):
//! - `ψ_+1`, factors `μ_i − 1` (the sign of `det(M − I)`): a real `μ` through `+1` — a **fold** if the
//!   tangent's `ṗ` changes sign in the same interval (the branch turns), otherwise a **branch point**
//!   (e.g. a pitchfork of the Poincaré map of a symmetric system);
//! - `ψ_−1`, factors `μ_i + 1` (`det(M + I)`): a real `μ` through `−1`, **period doubling**;
//! - `ψ_NS`, factors `μ_i μ_j − 1`, `i < j` (the bialternate product `det(M ⊙ M − I)`): a complex pair
//!   through `|μ| = 1`, **Neimark–Sacker**; a real pair with `μ_i μ_j = 1` (a neutral saddle) also zeroes
//!   it and is not reported.
//!
//! The tangent at each point solves the bordered system `[M − I | F_p; w·τ] t = (0, 1)` (`τ` the step
//! direction), so `ṗ` is the exact derivative `dp/ds` of the discrete branch. Each sign change is located by
//! the Illinois variant of regula falsi (Dowell & Jarratt, BIT 11 (1971) 168) on the arclength `σ` along
//! the step, every trial point corrected onto the branch with the constraint `⟨x − x_k, τ⟩_w = σ`, until
//! the bracket is at most [`BranchSettings::locate_tol`] long in arclength (hence in the parameter). At a
//! fold the continuation simply goes on, along the unstable part.
//!
//! **Branch switching at period doubling.** At a located period doubling of a period-`n` orbit with
//! eigenvector `v` of `M` for `μ = −1`, the orbit is a pitchfork point of the `2n`-map, whose new branch
//! leaves it along `v` (Kuznetsov §10.3.1; Seydel, *Practical Bifurcation and Stability Analysis*, 3rd ed.,
//! §7.6). The period-`2n` orbit is shot from `y* + a·Y·v` with `p` free and the hyperplane constraint
//! `⟨y − y*, v⟩ = a·Y` (`a` = [`BranchSettings::switch_amplitude`]): the new branch lies at `p* + O(a²)`,
//! the old one (also `2n`-periodic) at `O(a)` or never on that hyperplane, so Newton finds the new one.
//! It is then continued away from the old orbit, to a depth of [`BranchSettings::max_doublings`].
//!
//! **Records.** [`BranchPoint`], [`Bifurcation`] and the resumable [`ContinuationState`] are plain serde
//! values; a located point keeps `y0`, `p`, `n`, the critical multipliers and eigenvector, so a later
//! two-parameter continuation can start from it. Continuing from a saved state reproduces the
//! uninterrupted branch bit for bit (the state holds everything the next step depends on).

use nalgebra::{Complex, DMatrix, DVector};

use super::floquet::{Monodromy, MultiplierOptions, Multipliers, Stability, monodromy};
use super::shooting::{ShootingSettings, shoot_period};
use super::{AnalysisError, Integrator, check_finite, norm, positive};
use crate::integrate::{Jacobian, Limits, Rk4, State, integrate};

/// A periodically forced system with a scalar parameter `p`.
pub trait ParameterFamily {
    /// The system at one parameter value.
    type System: Jacobian;
    /// The system at `p`.
    fn system(&self, p: f64) -> Self::System;
    /// Its forcing period `T(p)` (`> 0`).
    fn period(&self, p: f64) -> f64;
}

/// Which way a branch starts along the parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Heading {
    /// Towards `hi`.
    Increasing,
    /// Towards `lo`.
    Decreasing,
}

/// Settings of the continuation. Lengths (`ds*`, `dp`, `locate_tol`) are in the parameter's units.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchSettings {
    /// Lower end `LO` of the parameter range.
    pub lo: f64,
    /// Upper end `HI` of the parameter range.
    pub hi: f64,
    /// Direction of the first step.
    pub heading: Heading,
    /// RK4 steps per forcing period, fixed along the branch (see the module docs).
    pub steps_per_period: u32,
    /// First step length (default `(HI − LO)/100`).
    pub ds: f64,
    /// Smallest step length; below it the branch stops (default `1e-7 (HI − LO)`).
    pub ds_min: f64,
    /// Largest step length (default `(HI − LO)/20`).
    pub ds_max: f64,
    /// Step growth after an easy step (default 1.5).
    pub growth: f64,
    /// A step with at most this many Newton iterations is easy (default 3).
    pub easy_iterations: u32,
    /// Newton iterations per corrector (default 8).
    pub max_iterations: u32,
    /// Converged when `‖F‖ ≤ abs_tol + rel_tol · extent` (defaults 1e-10, 1e-9; extent as in shooting).
    pub abs_tol: f64,
    /// See `abs_tol`.
    pub rel_tol: f64,
    /// Accepted steps before the branch stops (default 2000).
    pub max_steps: u32,
    /// State scale `Y` of the arclength norm (default 1).
    pub state_scale: f64,
    /// Central-difference step of `F_p = (F(y, p + dp) − F(y, p − dp)) / (2 dp)` (default `1e-6 (HI − LO)`:
    /// truncation `O(dp²)` and rounding `O(ε/dp)` both below 1e-9 relative).
    pub dp: f64,
    /// Bracket length (arclength, hence parameter) to which bifurcations are located (default
    /// `1e-7 (HI − LO)`).
    pub locate_tol: f64,
    /// Regula-falsi iterations per bifurcation (default 60).
    pub max_locate_iterations: u32,
    /// Offset `a` (in units of `state_scale`) along the period-doubling eigenvector to start the
    /// period-`2n` branch (default 1e-2).
    pub switch_amplitude: f64,
    /// Depth of period-doubling branch switching in [`follow_branches`] (default 0: none).
    pub max_doublings: u32,
    /// Step limit per integration call.
    pub limits: Limits,
    /// Classification of the multipliers (`stable` means classified [`Stability::Stable`]).
    pub multipliers: MultiplierOptions,
}

impl BranchSettings {
    /// Defaults for the range `[lo, hi]` with `steps_per_period` RK4 steps per forcing period.
    pub fn new(lo: f64, hi: f64, steps_per_period: u32) -> Self {
        let r = hi - lo;
        Self {
            lo,
            hi,
            heading: Heading::Increasing,
            steps_per_period,
            ds: 0.01 * r,
            ds_min: 1e-7 * r,
            ds_max: 0.05 * r,
            growth: 1.5,
            easy_iterations: 3,
            max_iterations: 8,
            abs_tol: 1e-10,
            rel_tol: 1e-9,
            max_steps: 2000,
            state_scale: 1.0,
            dp: 1e-6 * r,
            locate_tol: 1e-7 * r,
            max_locate_iterations: 60,
            switch_amplitude: 1e-2,
            max_doublings: 0,
            limits: Limits::default(),
            multipliers: MultiplierOptions::default(),
        }
    }

    /// Check every field; errors name the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |field: &'static str, value: f64, allowed: &'static str| {
            Err(AnalysisError::InvalidSetting { field, value, allowed })
        };
        if !(self.lo.is_finite() && self.hi.is_finite()) {
            return bad("lo", self.lo, "finite, with a finite hi");
        }
        if self.hi <= self.lo {
            return bad("hi", self.hi, "> lo");
        }
        if self.steps_per_period == 0 {
            return bad("steps_per_period", 0.0, "≥ 1");
        }
        for (field, v) in [
            ("ds", self.ds),
            ("ds_min", self.ds_min),
            ("ds_max", self.ds_max),
            ("abs_tol", self.abs_tol),
            ("state_scale", self.state_scale),
            ("dp", self.dp),
            ("locate_tol", self.locate_tol),
            ("switch_amplitude", self.switch_amplitude),
        ] {
            positive(field, v)?;
        }
        if !(self.rel_tol.is_finite() && self.rel_tol >= 0.0) {
            return bad("rel_tol", self.rel_tol, "finite and ≥ 0");
        }
        if self.ds_min > self.ds_max {
            return bad("ds_min", self.ds_min, "≤ ds_max");
        }
        if !(self.ds_min..=self.ds_max).contains(&self.ds) {
            return bad("ds", self.ds, "within [ds_min, ds_max]");
        }
        if !(self.growth.is_finite() && self.growth >= 1.0) {
            return bad("growth", self.growth, "finite and ≥ 1");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "≥ 1");
        }
        Ok(())
    }

    /// `w_y`, the weight of `Σ Δy_i²` in the squared arclength norm (module docs).
    fn state_weight(&self, dim: usize) -> f64 {
        let r = (self.hi - self.lo) / self.state_scale;
        r * r / dim as f64
    }
}

/// The three test functions at one branch point (module docs: `sign(∏ z) · min |z|`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TestFunctions {
    /// `ψ_+1` over the factors `μ_i − 1`: changes sign at a fold or a branch point.
    pub plus_one: f64,
    /// `ψ_−1` over the factors `μ_i + 1`: changes sign at a period doubling.
    pub minus_one: f64,
    /// `ψ_NS` over the factors `μ_i μ_j − 1`, `i < j`: changes sign at a Neimark–Sacker point (or a
    /// neutral saddle).
    pub neimark_sacker: f64,
}

impl TestFunctions {
    /// The test functions of the multipliers `values`.
    pub fn of(values: &[Complex<f64>]) -> Self {
        let one = Complex::new(1.0, 0.0);
        let plus_one = signed_min(values.iter().map(|m| m - one));
        let minus_one = signed_min(values.iter().map(|m| m + one));
        let pairs = (0..values.len())
            .flat_map(|i| (i + 1..values.len()).map(move |j| (i, j)))
            .map(|(i, j)| values[i] * values[j] - one);
        let neimark_sacker = signed_min(pairs);
        Self { plus_one, minus_one, neimark_sacker }
    }
}

/// `sign(∏ z) · min |z|` for factors `z` whose product is real (conjugate factors in pairs); the sign is the
/// real part's sign of the product of the unit factors `z/|z|`. Zero if a factor is; 1 (the empty product)
/// without factors.
fn signed_min(factors: impl Iterator<Item = Complex<f64>>) -> f64 {
    let mut unit = Complex::new(1.0, 0.0);
    let mut min = f64::INFINITY;
    for z in factors {
        let r = z.norm();
        if r == 0.0 {
            return 0.0;
        }
        unit *= z / r;
        min = min.min(r);
    }
    if min == f64::INFINITY {
        return 1.0;
    }
    if unit.re < 0.0 { -min } else { min }
}

/// One point of a branch.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BranchPoint {
    /// Arclength from the branch's first point (parameter units; sum of the secant lengths).
    pub s: f64,
    /// Parameter value.
    pub p: f64,
    /// The orbit's state at `t = 0` (forcing phase 0).
    pub y0: Vec<f64>,
    /// Period multiple: the orbit has period `n T(p)`.
    pub n: u32,
    /// The multipliers of `M` over `n T(p)`, `(re, im)`, sorted by modulus, descending.
    pub multipliers: Vec<[f64; 2]>,
    /// Largest `|μ|`.
    pub max_modulus: f64,
    /// All `|μ| < 1` (classified [`Stability::Stable`]).
    pub stable: bool,
    /// The classification of the multipliers (seed §3.2).
    pub stability: Stability,
    /// Unit tangent `(ẏ, ṗ)` in the arclength norm, oriented along the branch.
    pub tangent: Vec<f64>,
    /// Test functions.
    pub tests: TestFunctions,
    /// `‖F(y0, p)‖`.
    pub residual: f64,
    /// Newton iterations of its corrector.
    pub iterations: u32,
}

impl BranchPoint {
    /// `dp/ds` (the last component of the tangent).
    pub fn dp_ds(&self) -> f64 {
        self.tangent.last().copied().unwrap_or(f64::NAN)
    }
}

/// The type of a bifurcation along a branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BifurcationType {
    /// A real multiplier through `+1` where the branch turns (saddle-node, limit point).
    Fold,
    /// A real multiplier through `+1` where the branch does not turn (e.g. a pitchfork).
    BranchPoint,
    /// A real multiplier through `−1`.
    PeriodDoubling,
    /// A complex pair through the unit circle.
    NeimarkSacker,
}

/// A located bifurcation: enough to start a two-parameter curve from it (orbit, parameter, period
/// multiple, critical multiplier and eigenvector).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bifurcation {
    /// Type.
    pub kind: BifurcationType,
    /// Parameter value.
    pub p: f64,
    /// Arclength on its branch.
    pub s: f64,
    /// The orbit's state at `t = 0`.
    pub y0: Vec<f64>,
    /// Period multiple of the orbit (of the branch it lies on).
    pub n: u32,
    /// The critical multiplier(s), `(re, im)`: one for a fold, branch point or period doubling; the pair
    /// for Neimark–Sacker.
    pub critical: Vec<[f64; 2]>,
    /// Real part of the unit eigenvector of `M` for the first critical multiplier.
    pub eigenvector_re: Vec<f64>,
    /// Its imaginary part (zeros for a real multiplier).
    pub eigenvector_im: Vec<f64>,
    /// All multipliers at the located point.
    pub multipliers: Vec<[f64; 2]>,
    /// The branch's unit tangent at the located point.
    pub tangent: Vec<f64>,
    /// Length (arclength = bound in the parameter) of the final bracket.
    pub tolerance: f64,
    /// The bracket reached `locate_tol` within `max_locate_iterations`.
    pub located: bool,
    /// Index of the branch point before it (the one after it is `after + 1`).
    pub after: usize,
}

/// Why a branch ended (all normal ends).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BranchStop {
    /// The parameter reached an end of the range (the last point lies on it).
    RangeEnd,
    /// `max_steps` steps were accepted.
    StepBudget,
    /// The branch came back to its first point.
    ClosedLoop,
    /// The step length fell below `ds_min` without a converged corrector.
    StepUnderflow,
}

/// Everything the next step depends on, after each accepted step: a plain value (save it, and continuing
/// from it gives the same branch bit for bit).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContinuationState {
    /// Period multiple.
    pub n: u32,
    /// The last accepted point.
    pub current: BranchPoint,
    /// The one before it, `(y0, p)` (none at the start).
    pub previous: Option<(Vec<f64>, f64)>,
    /// Unit direction `(ẏ, ṗ)` of the next predictor: the initial tangent, then the last secant.
    pub direction: Vec<f64>,
    /// Next step length.
    pub ds: f64,
    /// Accepted steps so far.
    pub steps: u32,
    /// The first point `(y0, p)` and the first direction (closed-loop test).
    pub origin: (Vec<f64>, f64),
    /// The first direction.
    pub origin_direction: Vec<f64>,
    /// Index of `current` on its branch.
    pub index: usize,
    /// Set once the branch has ended.
    pub stopped: Option<BranchStop>,
}

/// The outcome of one [`advance`].
#[derive(Debug, Clone, PartialEq)]
pub enum Advance {
    /// A new point (the state now holds it), with the bifurcations located between it and the previous one.
    Accepted {
        /// The new point.
        point: BranchPoint,
        /// Bifurcations located in the step, in order of arclength.
        bifurcations: Vec<Bifurcation>,
    },
    /// The branch has ended; nothing was added.
    Stopped(BranchStop),
}

/// Where a branch came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BranchOrigin {
    /// Index of the parent branch in the list [`follow_branches`] returns.
    pub branch: usize,
    /// Index of the period doubling in the parent's `bifurcations`.
    pub bifurcation: usize,
}

/// A whole branch.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Branch {
    /// Period multiple.
    pub n: u32,
    /// Points in order of arclength.
    pub points: Vec<BranchPoint>,
    /// Located bifurcations in order of arclength.
    pub bifurcations: Vec<Bifurcation>,
    /// Why it ended.
    pub stop: BranchStop,
    /// The period doubling it was switched on at (none for a branch started from an orbit).
    pub origin: Option<BranchOrigin>,
}

/// Errors of the branch layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BranchError {
    /// An analysis error (invalid setting, integration failure at the start).
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// The starting orbit did not converge.
    #[error("no period-{n} orbit at p = {p}: Newton stopped with ‖F‖ = {residual:e}")]
    NoStartOrbit {
        /// Parameter.
        p: f64,
        /// Period multiple.
        n: u32,
        /// Final residual.
        residual: f64,
    },
    /// `[M − I | F_p]` has no usable null vector at the start (not finite).
    #[error("no tangent to the branch at p = {p}")]
    NoTangent {
        /// Parameter.
        p: f64,
    },
    /// The start point lies outside the range.
    #[error("start parameter p = {p} outside the range [{lo}, {hi}]")]
    StartOutsideRange {
        /// Parameter.
        p: f64,
        /// Range.
        lo: f64,
        /// Range.
        hi: f64,
    },
}

// ---------------------------------------------------------------------------------------------------------
// Evaluation of the residual and its derivatives.

/// `F`, `M` and `F_p` at one `(y0, p)`.
struct Evaluation {
    f: Vec<f64>,
    mono: Monodromy,
    fp: Vec<f64>,
}

fn integrator(settings: &BranchSettings) -> Integrator {
    Integrator::Rk4 { steps_per_period: settings.steps_per_period }
}

/// `φ_{nT(p)}(y0; p)` without the variational equations.
fn flow_end<F: ParameterFamily + ?Sized>(
    family: &F,
    y0: &[f64],
    p: f64,
    n: u32,
    settings: &BranchSettings,
) -> Result<Vec<f64>, AnalysisError> {
    let period = positive("period", family.period(p))?;
    let mut sys = family.system(p);
    let mut rk = Rk4::with_steps_per_period(y0.len(), period, settings.steps_per_period)
        .map_err(AnalysisError::Integrate)?;
    let mut state = State::new(0.0, y0.to_vec());
    for j in 1..=n {
        integrate(&mut sys, &mut rk, &mut state, f64::from(j) * period, &settings.limits, &mut ())?;
    }
    check_finite("flow end state", &state.y)?;
    Ok(state.y)
}

fn evaluate<F: ParameterFamily + ?Sized>(
    family: &F,
    y0: &[f64],
    p: f64,
    n: u32,
    settings: &BranchSettings,
) -> Result<Evaluation, AnalysisError> {
    check_finite("branch state", y0)?;
    check_finite("branch parameter", &[p])?;
    let period = positive("period", family.period(p))?;
    let mut sys = family.system(p);
    let mono = monodromy(&mut sys, 0.0, y0, period, n, &integrator(settings), &settings.limits)?;
    let f: Vec<f64> = mono.y_end.iter().zip(y0).map(|(a, b)| a - b).collect();
    let up = flow_end(family, y0, p + settings.dp, n, settings)?;
    let down = flow_end(family, y0, p - settings.dp, n, settings)?;
    let fp = up.iter().zip(&down).map(|(a, b)| (a - b) / (2.0 * settings.dp)).collect();
    Ok(Evaluation { f, mono, fp })
}

/// The `(d+1)×(d+1)` bordered matrix `[M − I | F_p; row]`.
fn bordered(ev: &Evaluation, row: &[f64]) -> DMatrix<f64> {
    let d = ev.f.len();
    let mut a = DMatrix::<f64>::zeros(d + 1, d + 1);
    for i in 0..d {
        for j in 0..d {
            a[(i, j)] = ev.mono.phi[(i, j)] - if i == j { 1.0 } else { 0.0 };
        }
        a[(i, d)] = ev.fp[i];
    }
    for (j, r) in row.iter().enumerate() {
        a[(d, j)] = *r;
    }
    a
}

/// The weighted inner product `⟨u, v⟩_w` of `(y, p)` vectors (module docs).
fn dot_w(u: &[f64], v: &[f64], wy: f64) -> f64 {
    let d = u.len() - 1;
    wy * u[..d].iter().zip(&v[..d]).map(|(a, b)| a * b).sum::<f64>() + u[d] * v[d]
}

fn norm_w(u: &[f64], wy: f64) -> f64 {
    dot_w(u, u, wy).sqrt()
}

/// The row `w·τ` of the arclength constraint.
fn weighted_row(tau: &[f64], wy: f64) -> Vec<f64> {
    let d = tau.len() - 1;
    tau.iter().enumerate().map(|(i, t)| if i < d { wy * t } else { *t }).collect()
}

fn join(y: &[f64], p: f64) -> Vec<f64> {
    let mut x = y.to_vec();
    x.push(p);
    x
}

/// A linear constraint `row · x = rhs` closing the system `F = 0`.
struct Constraint {
    row: Vec<f64>,
    rhs: f64,
}

/// A converged corrector.
struct Corrected {
    x: Vec<f64>,
    ev: Evaluation,
    iterations: u32,
    residual: f64,
}

/// Newton on `(F, row·x − rhs) = 0` from `x`; `None` when it does not converge (iteration limit, singular
/// matrix, failed integration, or an iterate farther than `max_dist` from `x` in the arclength norm).
fn correct<F: ParameterFamily + ?Sized>(
    family: &F,
    n: u32,
    mut x: Vec<f64>,
    constraint: &Constraint,
    max_dist: f64,
    settings: &BranchSettings,
) -> Option<Corrected> {
    let d = x.len() - 1;
    let wy = settings.state_weight(d);
    let x0 = x.clone();
    let c_tol = 1e-10 * (settings.hi - settings.lo);
    let mut iterations = 0;
    loop {
        let ev = evaluate(family, &x[..d], x[d], n, settings).ok()?;
        let residual = norm(&ev.f);
        let c = constraint.row.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>() - constraint.rhs;
        let tol = settings.abs_tol + settings.rel_tol * ev.mono.extent;
        if residual <= tol && c.abs() <= c_tol {
            return Some(Corrected { x, ev, iterations, residual });
        }
        if iterations == settings.max_iterations {
            return None;
        }
        iterations += 1;
        let a = bordered(&ev, &constraint.row);
        let mut rhs = DVector::<f64>::zeros(d + 1);
        for i in 0..d {
            rhs[i] = -ev.f[i];
        }
        rhs[d] = -c;
        let dx = a.lu().solve(&rhs)?;
        if dx.iter().any(|v| !v.is_finite()) {
            return None;
        }
        for (xi, di) in x.iter_mut().zip(dx.iter()) {
            *xi += di;
        }
        let moved: Vec<f64> = x.iter().zip(&x0).map(|(a, b)| a - b).collect();
        if norm_w(&moved, wy) > max_dist {
            return None;
        }
    }
}

/// The unit tangent at a converged point: the solution of `[M − I | F_p; w·τ] t = (0, 1)`, normalised in the
/// arclength norm (so `⟨t, τ⟩_w > 0`).
fn bordered_tangent(ev: &Evaluation, tau: &[f64], wy: f64) -> Option<Vec<f64>> {
    let d = ev.f.len();
    let a = bordered(ev, &weighted_row(tau, wy));
    let mut rhs = DVector::<f64>::zeros(d + 1);
    rhs[d] = 1.0;
    let t = a.lu().solve(&rhs)?;
    let t: Vec<f64> = t.iter().copied().collect();
    let r = norm_w(&t, wy);
    (r.is_finite() && r > 0.0).then(|| t.iter().map(|v| v / r).collect())
}

/// The null vector of `[M − I | F_p]` (right singular vector of its smallest singular value, with a zero row
/// appended to make it square), normalised in the arclength norm.
fn null_tangent(ev: &Evaluation, wy: f64) -> Option<Vec<f64>> {
    let d = ev.f.len();
    let a = bordered(ev, &vec![0.0; d + 1]);
    let svd = a.svd(false, true);
    let v_t = svd.v_t?;
    let k = (0..=d).min_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]))?;
    let t: Vec<f64> = v_t.row(k).iter().copied().collect();
    let r = norm_w(&t, wy);
    (r.is_finite() && r > 0.0).then(|| t.iter().map(|v| v / r).collect())
}

/// The unit eigenvector of `m` for the eigenvalue `mu` (right singular vector of `m − μI` of its smallest
/// singular value), its largest component rotated onto the positive real axis; `(re, im)`.
fn eigenvector(m: &DMatrix<f64>, mu: Complex<f64>) -> (Vec<f64>, Vec<f64>) {
    let d = m.nrows();
    let a = DMatrix::<Complex<f64>>::from_fn(d, d, |i, j| {
        Complex::new(m[(i, j)], 0.0) - if i == j { mu } else { Complex::new(0.0, 0.0) }
    });
    let svd = a.svd(false, true);
    let (Some(v_t), Some(k)) =
        (svd.v_t, (0..d).min_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j])))
    else {
        return (vec![f64::NAN; d], vec![f64::NAN; d]);
    };
    // rows of Vᴴ are conjugated right singular vectors
    let v: Vec<Complex<f64>> = v_t.row(k).iter().map(|z| z.conj()).collect();
    let big =
        v.iter().copied().max_by(|a, b| a.norm().total_cmp(&b.norm())).unwrap_or(Complex::new(1.0, 0.0));
    let rot = if big.norm() > 0.0 { big.conj() / big.norm() } else { Complex::new(1.0, 0.0) };
    let len = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt().max(f64::MIN_POSITIVE);
    let v: Vec<Complex<f64>> = v.iter().map(|z| z * rot / len).collect();
    let im = if mu.im == 0.0 { vec![0.0; d] } else { v.iter().map(|z| z.im).collect() };
    (v.iter().map(|z| z.re).collect(), im)
}

fn pairs(values: &[Complex<f64>]) -> Vec<[f64; 2]> {
    values.iter().map(|z| [z.re, z.im]).collect()
}

/// The record of a converged point.
fn make_point(
    c: &Corrected,
    n: u32,
    s: f64,
    tangent: Vec<f64>,
    settings: &BranchSettings,
) -> Result<(BranchPoint, Multipliers), AnalysisError> {
    let d = c.x.len() - 1;
    let mu = Multipliers::of(&c.ev.mono, &settings.multipliers)?;
    let point = BranchPoint {
        s,
        p: c.x[d],
        y0: c.x[..d].to_vec(),
        n,
        multipliers: pairs(&mu.values),
        max_modulus: mu.max_modulus(),
        stable: mu.stability == Stability::Stable,
        stability: mu.stability,
        tangent,
        tests: TestFunctions::of(&mu.values),
        residual: c.residual,
        iterations: c.iterations,
    };
    Ok((point, mu))
}

// ---------------------------------------------------------------------------------------------------------
// The driver.

/// Shoot the period-`n` orbit at `p0` from `y_guess` (damped Newton shooting with `p` fixed,
/// [`shoot_period`], then the branch's own corrector) and set up the continuation from it, heading as
/// `settings.heading` says, with the tangent predictor.
pub fn start_branch<F: ParameterFamily + ?Sized>(
    family: &F,
    y_guess: &[f64],
    p0: f64,
    n: u32,
    settings: &BranchSettings,
) -> Result<ContinuationState, BranchError> {
    settings.validate()?;
    if n == 0 {
        return Err(AnalysisError::InvalidSetting { field: "n", value: 0.0, allowed: "≥ 1" }.into());
    }
    if !(settings.lo..=settings.hi).contains(&p0) {
        return Err(BranchError::StartOutsideRange { p: p0, lo: settings.lo, hi: settings.hi });
    }
    check_finite("initial guess", y_guess)?;
    let mut shooting = ShootingSettings::new(positive("period", family.period(p0))?);
    shooting.integrator = integrator(settings);
    shooting.limits = settings.limits;
    shooting.multipliers = settings.multipliers;
    let mut sys = family.system(p0);
    let (attempt, _) = shoot_period(&mut sys, 0.0, y_guess, n, &shooting)?;
    if !attempt.converged {
        return Err(BranchError::NoStartOrbit { p: p0, n, residual: attempt.residual });
    }
    let d = y_guess.len();
    let mut row = vec![0.0; d + 1];
    row[d] = 1.0;
    let constraint = Constraint { row, rhs: p0 };
    let Some(c) = correct(family, n, join(&attempt.y, p0), &constraint, f64::INFINITY, settings) else {
        return Err(BranchError::NoStartOrbit { p: p0, n, residual: attempt.residual });
    };
    start_from(c, n, settings, None)
}

/// Set up the continuation from a converged point; the tangent is the null vector of `[M − I | F_p]`,
/// oriented by `orient` (`⟨t, orient⟩_w > 0`) or else by the heading.
fn start_from(
    c: Corrected,
    n: u32,
    settings: &BranchSettings,
    orient: Option<&[f64]>,
) -> Result<ContinuationState, BranchError> {
    let d = c.x.len() - 1;
    let wy = settings.state_weight(d);
    let mut t = null_tangent(&c.ev, wy).ok_or(BranchError::NoTangent { p: c.x[d] })?;
    let flip = match orient {
        Some(o) => dot_w(&t, o, wy) < 0.0,
        None => match settings.heading {
            Heading::Increasing => t[d] < 0.0,
            Heading::Decreasing => t[d] > 0.0,
        },
    };
    if flip {
        t.iter_mut().for_each(|v| *v = -*v);
    }
    let (point, _) = make_point(&c, n, 0.0, t.clone(), settings)?;
    Ok(ContinuationState {
        n,
        origin: (point.y0.clone(), point.p),
        origin_direction: t.clone(),
        current: point,
        previous: None,
        direction: t,
        ds: settings.ds,
        steps: 0,
        index: 0,
        stopped: None,
    })
}

/// One accepted continuation step from `state` (or the end of the branch), with the bifurcations between
/// the old and the new point located.
pub fn advance<F: ParameterFamily + ?Sized>(
    family: &F,
    state: &mut ContinuationState,
    settings: &BranchSettings,
) -> Result<Advance, AnalysisError> {
    settings.validate()?;
    if let Some(stop) = state.stopped {
        return Ok(Advance::Stopped(stop));
    }
    if state.steps >= settings.max_steps {
        state.stopped = Some(BranchStop::StepBudget);
        return Ok(Advance::Stopped(BranchStop::StepBudget));
    }
    let n = state.n;
    let d = state.current.y0.len();
    let wy = settings.state_weight(d);
    let xk = join(&state.current.y0, state.current.p);
    let tau = state.direction.clone();
    let row = weighted_row(&tau, wy);
    let base = row.iter().zip(&xk).map(|(a, b)| a * b).sum::<f64>();
    let mut ds = state.ds;
    let corrected = loop {
        let pred: Vec<f64> = xk.iter().zip(&tau).map(|(a, t)| a + ds * t).collect();
        let constraint = Constraint { row: row.clone(), rhs: base + ds };
        if let Some(c) = correct(family, n, pred, &constraint, ds, settings) {
            break c;
        }
        ds *= 0.5;
        if ds < settings.ds_min {
            state.stopped = Some(BranchStop::StepUnderflow);
            return Ok(Advance::Stopped(BranchStop::StepUnderflow));
        }
    };
    // the range end: correct onto it with p fixed
    let mut corrected = corrected;
    let mut end = None;
    let p_new = corrected.x[d];
    if p_new > settings.hi || p_new < settings.lo {
        let edge = if p_new > settings.hi { settings.hi } else { settings.lo };
        let pk = state.current.p;
        let frac = (edge - pk) / (p_new - pk);
        let guess: Vec<f64> = xk.iter().zip(&corrected.x).map(|(a, b)| a + frac * (b - a)).collect();
        let mut erow = vec![0.0; d + 1];
        erow[d] = 1.0;
        let landed = correct(family, n, guess, &Constraint { row: erow, rhs: edge }, ds, settings);
        match landed {
            Some(c)
                if dot_w(&c.x.iter().zip(&xk).map(|(a, b)| a - b).collect::<Vec<_>>(), &tau, wy) > 0.0 =>
            {
                corrected = c;
                end = Some(BranchStop::RangeEnd);
            }
            _ => {
                state.stopped = Some(BranchStop::RangeEnd);
                return Ok(Advance::Stopped(BranchStop::RangeEnd));
            }
        }
    }
    let chord: Vec<f64> = corrected.x.iter().zip(&xk).map(|(a, b)| a - b).collect();
    let len = norm_w(&chord, wy);
    let sigma1 = dot_w(&chord, &tau, wy);
    let tangent = bordered_tangent(&corrected.ev, &tau, wy).unwrap_or_else(|| tau.clone());
    let iterations = corrected.iterations;
    let (point, _) = make_point(&corrected, n, state.current.s + len, tangent, settings)?;
    let step = Step { n, xk: &xk, tau: &tau, sigma1, base, wy, after: state.index };
    let bifurcations = locate_all(family, &step, &state.current, &point, settings)?;
    // the next state
    let secant: Vec<f64> = chord.iter().map(|v| v / len).collect();
    let mut next_ds = if iterations <= settings.easy_iterations { ds * settings.growth } else { ds };
    next_ds = next_ds.clamp(settings.ds_min, settings.ds_max);
    let closed = state.steps >= 2 && {
        let x0 = join(&state.origin.0, state.origin.1);
        let rel: Vec<f64> = x0.iter().zip(&xk).map(|(a, b)| a - b).collect();
        let t = (dot_w(&rel, &chord, wy) / (len * len)).clamp(0.0, 1.0);
        let gap: Vec<f64> = rel.iter().zip(&chord).map(|(r, c)| r - t * c).collect();
        point.s > 4.0 * len
            && norm_w(&gap, wy) <= 0.25 * len
            && dot_w(&chord, &state.origin_direction, wy) > 0.0
    };
    state.previous = Some((state.current.y0.clone(), state.current.p));
    state.current = point.clone();
    state.direction = secant;
    state.ds = next_ds;
    state.steps += 1;
    state.index += 1;
    state.stopped = if closed { Some(BranchStop::ClosedLoop) } else { end };
    Ok(Advance::Accepted { point, bifurcations })
}

/// One step's geometry: the points on it are `x(σ)` with `⟨x − x_k, τ⟩_w = σ`, `σ ∈ [0, sigma1]`.
struct Step<'a> {
    n: u32,
    xk: &'a [f64],
    tau: &'a [f64],
    sigma1: f64,
    base: f64,
    wy: f64,
    after: usize,
}

/// A point inside a step, with its multipliers.
struct Trial {
    sigma: f64,
    c: Corrected,
    mu: Multipliers,
}

fn trial<F: ParameterFamily + ?Sized>(
    family: &F,
    step: &Step<'_>,
    x1: &[f64],
    sigma: f64,
    settings: &BranchSettings,
) -> Option<Trial> {
    let f = sigma / step.sigma1;
    let guess: Vec<f64> = step.xk.iter().zip(x1).map(|(a, b)| a + f * (b - a)).collect();
    let constraint = Constraint { row: weighted_row(step.tau, step.wy), rhs: step.base + sigma };
    let c = correct(family, step.n, guess, &constraint, step.sigma1.max(settings.ds_min), settings)?;
    let mu = Multipliers::of(&c.ev.mono, &settings.multipliers).ok()?;
    Some(Trial { sigma, c, mu })
}

/// Which test function changed sign.
#[derive(Clone, Copy, PartialEq)]
enum Test {
    PlusOne,
    MinusOne,
    NeimarkSacker,
}

fn test_value(t: Test, tests: &TestFunctions) -> f64 {
    match t {
        Test::PlusOne => tests.plus_one,
        Test::MinusOne => tests.minus_one,
        Test::NeimarkSacker => tests.neimark_sacker,
    }
}

/// Locate every test function that changed sign between `a` and `b`.
fn locate_all<F: ParameterFamily + ?Sized>(
    family: &F,
    step: &Step<'_>,
    a: &BranchPoint,
    b: &BranchPoint,
    settings: &BranchSettings,
) -> Result<Vec<Bifurcation>, AnalysisError> {
    let mut out = Vec::new();
    if step.sigma1.is_nan() || step.sigma1 <= 0.0 {
        return Ok(out);
    }
    for t in [Test::PlusOne, Test::MinusOne, Test::NeimarkSacker] {
        let (fa, fb) = (test_value(t, &a.tests), test_value(t, &b.tests));
        if (fa * fb < 0.0 || (fb == 0.0 && fa != 0.0))
            && let Some(bif) = locate(family, step, t, a, b, settings)?
        {
            out.push(bif);
        }
    }
    out.sort_by(|x, y| x.s.total_cmp(&y.s));
    Ok(out)
}

/// Illinois regula falsi on σ for one test function, then the record of the located point (or `None` for
/// a neutral saddle).
fn locate<F: ParameterFamily + ?Sized>(
    family: &F,
    step: &Step<'_>,
    test: Test,
    a: &BranchPoint,
    b: &BranchPoint,
    settings: &BranchSettings,
) -> Result<Option<Bifurcation>, AnalysisError> {
    let x1 = join(&b.y0, b.p);
    let (mut sa, mut fa) = (0.0, test_value(test, &a.tests));
    let (mut sb, mut fb) = (step.sigma1, test_value(test, &b.tests));
    // the bracket's ends: the true |ψ| there (fa, fb are scaled by the Illinois rule) and the trial, if the
    // end is not one of the branch points
    let (mut abs_a, mut abs_b) = (fa.abs(), fb.abs());
    let (mut ta, mut tb): (Option<Trial>, Option<Trial>) = (None, None);
    let mut side = 0i8;
    let mut iterations = 0;
    let mut located = false;
    loop {
        if sb - sa <= settings.locate_tol {
            located = true;
            break;
        }
        if iterations == settings.max_locate_iterations {
            break;
        }
        iterations += 1;
        let mut s = sb - fb * (sb - sa) / (fb - fa);
        // safeguard: bisect every fourth iteration and whenever the secant leaves the bracket's interior
        let inner = sa + 0.01 * (sb - sa)..=sb - 0.01 * (sb - sa);
        if !s.is_finite() || !inner.contains(&s) || iterations % 4 == 0 {
            s = 0.5 * (sa + sb);
        }
        let Some(tr) = trial(family, step, &x1, s, settings) else { break };
        let fs = test_value(test, &TestFunctions::of(&tr.mu.values));
        if fs == 0.0 {
            (sa, sb, abs_a) = (s, s, 0.0);
            ta = Some(tr);
            located = true;
            break;
        }
        if (fs < 0.0) == (fb < 0.0) {
            (sb, fb, abs_b, tb) = (s, fs, fs.abs(), Some(tr));
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            (sa, fa, abs_a, ta) = (s, fs, fs.abs(), Some(tr));
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    let tolerance = sb - sa;
    // the located point: the bracket end with the smaller |ψ| (a trial at the bracket's middle if both ends
    // are branch points, whose monodromy matrices are not kept)
    let chosen = match (ta, tb) {
        (Some(x), Some(y)) => Some(if abs_a <= abs_b { x } else { y }),
        (Some(x), None) if abs_a <= abs_b => Some(x),
        (None, Some(y)) if abs_b <= abs_a => Some(y),
        _ => trial(family, step, &x1, 0.5 * (sa + sb), settings),
    };
    let Some(tr) = chosen else { return Ok(None) };
    let d = tr.c.x.len() - 1;
    let tangent = bordered_tangent(&tr.c.ev, step.tau, step.wy).unwrap_or_else(|| step.tau.to_vec());
    let (y0, p, sigma) = (tr.c.x[..d].to_vec(), tr.c.x[d], tr.sigma);
    let (values, phi) = (tr.mu.values, tr.c.ev.mono.phi);
    let one = Complex::new(1.0, 0.0);
    let nearest = |target: Complex<f64>| {
        values.iter().copied().min_by(|x, y| (x - target).norm().total_cmp(&(y - target).norm()))
    };
    let (kind, critical) = match test {
        Test::PlusOne => {
            let turned = (a.dp_ds() < 0.0) != (b.dp_ds() < 0.0);
            let kind = if turned { BifurcationType::Fold } else { BifurcationType::BranchPoint };
            (kind, nearest(one).into_iter().collect::<Vec<_>>())
        }
        Test::MinusOne => (BifurcationType::PeriodDoubling, nearest(-one).into_iter().collect()),
        Test::NeimarkSacker => {
            let pair = (0..values.len()).flat_map(|i| (i + 1..values.len()).map(move |j| (i, j))).min_by(
                |&(i, j), &(k, l)| {
                    (values[i] * values[j] - one).norm().total_cmp(&(values[k] * values[l] - one).norm())
                },
            );
            let Some((i, j)) = pair else { return Ok(None) };
            let (u, v) = (values[i], values[j]);
            let real = |z: Complex<f64>| z.im.abs() <= settings.multipliers.real_tol * z.norm();
            if real(u) || real(v) {
                return Ok(None); // a neutral saddle
            }
            let first = if u.im >= 0.0 { u } else { v };
            (BifurcationType::NeimarkSacker, vec![first, first.conj()])
        }
    };
    let Some(&mu0) = critical.first() else { return Ok(None) };
    let (eigenvector_re, eigenvector_im) = eigenvector(&phi, mu0);
    let s = a.s + sigma_to_s(step, sigma, a, b);
    Ok(Some(Bifurcation {
        kind,
        p,
        s,
        y0,
        n: step.n,
        critical: pairs(&critical),
        eigenvector_re,
        eigenvector_im,
        multipliers: pairs(&values),
        tangent,
        tolerance,
        located,
        after: step.after,
    }))
}

/// Arclength of `x(σ)` from `x_k`, interpolated along the chord (`σ` is the projection on the step
/// direction; the chord's length is `b.s − a.s`).
fn sigma_to_s(step: &Step<'_>, sigma: f64, a: &BranchPoint, b: &BranchPoint) -> f64 {
    (b.s - a.s) * sigma / step.sigma1
}

/// Run `advance` until the branch ends, appending to `branch`.
pub fn run_branch<F: ParameterFamily + ?Sized>(
    family: &F,
    state: &mut ContinuationState,
    settings: &BranchSettings,
    branch: &mut Branch,
) -> Result<(), AnalysisError> {
    loop {
        match advance(family, state, settings)? {
            Advance::Accepted { point, bifurcations } => {
                branch.points.push(point);
                branch.bifurcations.extend(bifurcations);
            }
            Advance::Stopped(stop) => {
                branch.stop = stop;
                return Ok(());
            }
        }
    }
}

impl Branch {
    /// An empty branch holding the state's current point (the start of a branch, or where it resumes).
    pub fn from_state(state: &ContinuationState, origin: Option<BranchOrigin>) -> Self {
        Self {
            n: state.n,
            points: vec![state.current.clone()],
            bifurcations: Vec::new(),
            stop: BranchStop::StepBudget,
            origin,
        }
    }
}

/// Start the period-`2n` branch at a located period doubling (module docs); `None` if the bifurcation is
/// not a period doubling or the shooting does not converge to a period-`2n` orbit distinct from the
/// period-`n` one.
pub fn switch_at_period_doubling<F: ParameterFamily + ?Sized>(
    family: &F,
    pd: &Bifurcation,
    settings: &BranchSettings,
) -> Result<Option<ContinuationState>, BranchError> {
    settings.validate()?;
    if pd.kind != BifurcationType::PeriodDoubling {
        return Ok(None);
    }
    let d = pd.y0.len();
    let v = &pd.eigenvector_re;
    let vn = norm(v);
    if !(vn.is_finite() && vn > 0.0) || v.len() != d {
        return Ok(None);
    }
    let v: Vec<f64> = v.iter().map(|x| x / vn).collect();
    let a = settings.switch_amplitude * settings.state_scale;
    let guess: Vec<f64> = pd.y0.iter().zip(&v).map(|(y, e)| y + a * e).collect();
    let mut row = v.clone();
    row.push(0.0);
    let rhs = pd.y0.iter().zip(&v).map(|(y, e)| y * e).sum::<f64>() + a;
    let n2 = 2 * pd.n;
    let Some(c) = correct(family, n2, join(&guess, pd.p), &Constraint { row, rhs }, f64::INFINITY, settings)
    else {
        return Ok(None);
    };
    // not the period-n orbit
    let end = flow_end(family, &c.x[..d], c.x[d], pd.n, settings)?;
    let gap = norm(&end.iter().zip(&c.x[..d]).map(|(e, y)| e - y).collect::<Vec<_>>());
    if gap < 0.1 * a {
        return Ok(None);
    }
    let mut orient = v;
    orient.push(0.0);
    Ok(Some(start_from(c, n2, settings, Some(&orient))?))
}

/// Continue the branch from `state` and, to a depth of `max_doublings`, the period-`2n` branches switched
/// onto at its period doublings (breadth first). The first branch is the one of `state`.
pub fn follow_branches<F: ParameterFamily + ?Sized>(
    family: &F,
    state: ContinuationState,
    settings: &BranchSettings,
) -> Result<Vec<Branch>, BranchError> {
    let mut branches = Vec::new();
    let mut queue = vec![(state, None, 0u32)];
    let mut next = 0;
    while next < queue.len() {
        let (mut st, origin, depth) = queue[next].clone();
        next += 1;
        let mut branch = Branch::from_state(&st, origin);
        run_branch(family, &mut st, settings, &mut branch)?;
        let index = branches.len();
        if depth < settings.max_doublings {
            for (k, bif) in branch.bifurcations.iter().enumerate() {
                if bif.kind == BifurcationType::PeriodDoubling
                    && let Some(s2) = switch_at_period_doubling(family, bif, settings)?
                {
                    queue.push((s2, Some(BranchOrigin { branch: index, bifurcation: k }), depth + 1));
                }
            }
        }
        branches.push(branch);
    }
    Ok(branches)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn c(re: f64, im: f64) -> Complex<f64> {
        Complex::new(re, im)
    }

    /// The test functions have the sign of `det(M − I)`, `det(M + I)` and the bialternate product, and the
    /// size of the factor nearest zero.
    #[test]
    fn test_functions_have_the_sign_of_the_products_and_the_size_of_the_nearest_factor() {
        // one real multiplier beyond +1: det(M − I) = (2 − 1)(0.5 − 1) < 0
        let t = TestFunctions::of(&[c(2.0, 0.0), c(0.5, 0.0)]);
        assert_eq!((t.plus_one, t.minus_one, t.neimark_sacker), (-0.5, 1.5, 0.0));
        // beyond −1: det(M + I) = (−1.5 + 1)(0.2 + 1) < 0
        let t = TestFunctions::of(&[c(-1.5, 0.0), c(0.2, 0.0)]);
        assert!((t.minus_one + 0.5).abs() < 1e-15 && t.plus_one > 0.0);
        // a complex pair inside and outside the unit circle: μμ̄ − 1 changes sign, the others do not
        let (inside, outside) = (0.9 * c(0.6, 0.8), 1.1 * c(0.6, 0.8));
        let a = TestFunctions::of(&[inside, inside.conj(), c(0.1, 0.0)]);
        let b = TestFunctions::of(&[outside, outside.conj(), c(0.1, 0.0)]);
        assert!(a.neimark_sacker < 0.0 && b.neimark_sacker > 0.0, "{a:?} {b:?}");
        assert!((a.neimark_sacker + 0.19).abs() < 1e-12 && (b.neimark_sacker - 0.21).abs() < 1e-12);
        // det(M − I) = |μ − 1|²(0.1 − 1) < 0 on both sides, det(M + I) > 0
        assert!(a.plus_one < 0.0 && b.plus_one < 0.0 && a.minus_one > 0.0 && b.minus_one > 0.0);
        // a one-dimensional system has no pairs: the empty product
        assert_eq!(TestFunctions::of(&[c(0.3, 0.0)]).neimark_sacker, 1.0);
    }

    #[test]
    fn settings_errors_name_the_field() {
        let mut s = BranchSettings::new(1.0, 2.0, 100);
        assert!(s.validate().is_ok());
        s.ds = 10.0;
        let e = s.validate().unwrap_err();
        assert!(
            matches!(e, AnalysisError::InvalidSetting { field: "ds", value, .. } if value == 10.0),
            "{e}"
        );
        let e = BranchSettings::new(2.0, 1.0, 100).validate().unwrap_err();
        assert!(matches!(e, AnalysisError::InvalidSetting { field: "hi", .. }), "{e}");
        let e = BranchSettings::new(1.0, 2.0, 0).validate().unwrap_err();
        assert!(matches!(e, AnalysisError::InvalidSetting { field: "steps_per_period", .. }), "{e}");
    }

    /// The eigenvector of a known matrix, for a real and a complex eigenvalue.
    #[test]
    fn eigenvectors_of_a_known_matrix() {
        // [[0, 1], [−1, 0]] has ±i with eigenvectors (1, ±i)/√2 (rotated so the largest component is real)
        let m = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let (re, im) = eigenvector(&m, c(0.0, 1.0));
        let v = [c(re[0], im[0]), c(re[1], im[1])];
        let r = [m[(0, 0)] * v[0] + m[(0, 1)] * v[1], m[(1, 0)] * v[0] + m[(1, 1)] * v[1]];
        for k in 0..2 {
            assert!((r[k] - c(0.0, 1.0) * v[k]).norm() < 1e-12, "{r:?} vs i·{v:?}");
        }
        let m = DMatrix::from_row_slice(2, 2, &[-1.0, 3.0, 0.0, 0.5]);
        let (re, im) = eigenvector(&m, c(-1.0, 0.0));
        assert_eq!(im, [0.0, 0.0]);
        assert!((re[0] - 1.0).abs() < 1e-12 && re[1].abs() < 1e-12, "{re:?}");
    }
}
