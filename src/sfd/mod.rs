//! Squeeze-film damper (SFD) oil-film forces: finite-element Reynolds solver, cavitation models and a
//! fast, table-based force evaluator that is exact to FEM accuracy.
//!
//! Pure SI physics; knows nothing about gears, integrators or configuration files (docs/sfd.md).
//!
//! * [`mesh`](crate::sfd::mesh) — structured periodic P1 triangulation of the unwrapped film.
//! * [`banded`](crate::sfd::banded) — band Cholesky in preallocated storage.
//! * [`fem`](crate::sfd::fem) — Galerkin assembly of the Reynolds equation, Dirichlet handling, the Gümbel clamp and the
//!   Reynolds (LCP) active-set solver, exact derivatives.
//! * [`fast`](crate::sfd::fast) — table over (ε, velocity direction) built from the FEM, with exact Jacobians.
//! * [`closed_form`](crate::sfd::closed_form) — short- and long-bearing reference forces and the centred damping `C0`.
//!
//! Frames: journal centre `(x, y) = e (cos φ, sin φ)`, `ε = e/c`; the exact solve always uses a mesh whose
//! θ origin is the maximum-film line `Θ = φ + π` (docs/sfd.md: nodal clamping otherwise depends on the
//! attitude angle), where the film reads `h = c(1 + ε cos θ)`, `∂h/∂t = c(ε̇ cos θ + ε φ̇ sin θ)` and the
//! force components are `F_r = R∬ p cos θ`, `F_t = R∬ p sin θ`, `F = Rot(φ) (F_r, F_t)` (docs/sfd.md).
//!
//! Accuracy and limits (measured by the `sfd_*` tests):
//! * O(h²) mesh convergence; at the default 72 × 12 cells the force is ≈1 % from the Richardson limit
//!   (≈0.25 % at 144 × 24).
//! * The fast table reproduces the aligned exact FEM to ≈3e-5 (Gümbel) / 1e-6 (full film), open ends.
//! * The discrete Gümbel force is continuous but only piecewise smooth: its derivatives jump where FEM
//!   nodes switch between cavitated and uncavitated (inherent to the nodal clamp, up to tens of percent
//!   at ε = 0.9 on 72 θ cells). Exact and fast Jacobians are the derivatives at the current clamp set;
//!   full film is smooth. Reynolds (LCP) is always evaluated per call (`Exact`).

pub mod banded;
pub mod closed_form;
pub mod fast;
pub mod fem;
pub mod mesh;

use std::sync::Arc;

use serde::{Deserialize, Serialize};

pub use fem::{FilmSolver, LocalFilm, Solution};

/// Diagnostic errors of the SFD module (codes `SFD-0xx`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SfdError {
    /// A parameter is outside its allowed range.
    #[error("SFD-001 invalid SFD parameter `{field}` = {value}: must be {allowed}")]
    InvalidParameter { field: &'static str, value: f64, allowed: &'static str },
    /// The journal reached the eccentricity limit of the model.
    #[error(
        "SFD-002 eccentricity ratio {eps} reached the limit eps_max = {eps_max} at journal position x = {x_m} m, y = {y_m} m"
    )]
    EccentricityLimit { eps: f64, eps_max: f64, x_m: f64, y_m: f64 },
    /// An input state component is NaN or infinite.
    #[error("SFD-003 non-finite SFD input `{name}` = {value}")]
    NonFiniteInput { name: &'static str, value: f64 },
    /// The Reynolds LCP active-set method exceeded its iteration bound.
    #[error(
        "SFD-004 Reynolds LCP active-set method did not terminate within {iterations} iterations ({n_nodes} nodes)"
    )]
    LcpNoConvergence { iterations: usize, n_nodes: usize },
    /// The band Cholesky met a non-positive pivot (film thickness ≤ 0 or a singular system).
    #[error("SFD-005 band Cholesky: non-positive pivot {pivot} at row {row}")]
    NotPositiveDefinite { row: usize, pivot: f64 },
    /// The FEM mesh would not fit the memory or time limits of [`MESH_LIMIT`].
    #[error(
        "SFD-006 the {n_theta} × {n_z} FEM mesh needs ≈ {} MiB and ≈ {:.1} s to build the fast table; the limit is {} MiB and {:.0} s",
        cost.memory_bytes >> 20, cost.table_build_s, limit.memory_bytes >> 20, limit.table_build_s
    )]
    MeshTooLarge { n_theta: usize, n_z: usize, cost: MeshCost, limit: MeshCost },
}

/// The estimated cost of a FEM mesh: the three band matrices of [`FilmSolver`] (stiffness, its
/// ε-derivative, the factor: `n (bw + 1)` doubles each, `n = n_θ (n_z + 1)` nodes, half-bandwidth
/// `bw = 2 (n_z + 1) + 1`) and the band Cholesky work `∝ n bw²` per solve, timed on the 2-core reference
/// machine with one core (`tests/sfd_invariants.rs` checks the estimate against a measured solve).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshCost {
    /// Memory of the band matrices (bytes).
    pub memory_bytes: u64,
    /// One film solve with derivatives (s).
    pub solve_s: f64,
    /// The fast table's `2 n_eps` solves (s; `n_eps` of [`fast::n_eps_for`]).
    pub table_build_s: f64,
}

/// The largest mesh accepted: it fits in 1 GiB and builds its fast table in an estimated 20 s (the
/// default 72 × 12 mesh: ≈ 0.6 MB, 0.07 s; 144 × 48: ≈ 13 s estimated, 4.5 s measured; 512 × 64, which
/// would take about a minute, is refused).
pub const MESH_LIMIT: MeshCost =
    MeshCost { memory_bytes: 1 << 30, solve_s: f64::INFINITY, table_build_s: 20.0 };

/// Seconds per unit of `n (bw + 1)²` of one solve with derivatives: 5–7e-10 measured from the fast-table
/// build of 72 × 12 … 288 × 24 meshes (optimised build, one core of the reference machine); the upper
/// value is used, so large meshes are over- rather than under-estimated.
const SOLVE_S_PER_BAND_WORK: f64 = 7.0e-10;

/// Axial boundary condition at `z = ±L/2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EndCondition {
    /// Open ends, `p = 0` gauge (default).
    #[default]
    Open,
    /// Sealed ends `∂p/∂z = 0`, with `p = 0` pinned on the maximum-film line `Θ = φ + π` (docs/sfd.md).
    ZeroFlux,
}

/// Cavitation model (docs/sfd.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Cavitation {
    /// 2π film, no clamp.
    FullFilm,
    /// π film: full-film solution with `p < p_cav` set to `p_cav` (default).
    #[default]
    Gumbel,
    /// Reynolds condition `p ≥ p_cav` with complementarity, solved as an LCP.
    Reynolds,
}

/// Force evaluator used by [`SfdForceModel::force`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EvaluatorMode {
    /// Table over (ε, velocity direction) built from the FEM at start-up (full film and Gümbel with
    /// homogeneous data; other cases fall back to `Exact`, see [`SfdForceModel::effective_mode`]).
    #[default]
    Fast,
    /// One FEM solve per call.
    Exact,
}

/// SFD data, SI units. Defaults: docs/parameters.md.
///
/// `supply_pressure_pa ≠ 0` adds a central circumferential groove (node row `z = 0`, `n_z` even) held at
/// the supply pressure; with a zero supply pressure there is no groove.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SfdParams {
    pub radius_m: f64,
    pub length_m: f64,
    pub clearance_m: f64,
    pub viscosity_pa_s: f64,
    pub ends: EndCondition,
    pub cavitation: Cavitation,
    pub cavitation_pressure_pa: f64,
    pub supply_pressure_pa: f64,
    pub n_theta: usize,
    pub n_z: usize,
    pub eps_max: f64,
    pub mode: EvaluatorMode,
}

impl Default for SfdParams {
    /// docs/parameters.md: R = 0.040 m, L = 0.020 m, c = 1.5e-4 m, μ = 0.020 Pa s, open ends, Gümbel,
    /// p_cav = 0 gauge, no supply, 72 × 12 cells, ε_max = 0.95, fast evaluator.
    fn default() -> Self {
        Self {
            radius_m: 0.040,
            length_m: 0.020,
            clearance_m: 1.5e-4,
            viscosity_pa_s: 0.020,
            ends: EndCondition::Open,
            cavitation: Cavitation::Gumbel,
            cavitation_pressure_pa: 0.0,
            supply_pressure_pa: 0.0,
            n_theta: 72,
            n_z: 12,
            eps_max: 0.95,
            mode: EvaluatorMode::Fast,
        }
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), SfdError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SfdError::InvalidParameter { field, value: v, allowed: "finite and > 0" })
    }
}

impl SfdParams {
    /// Check every field; the error names the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), SfdError> {
        positive("radius_m", self.radius_m)?;
        positive("length_m", self.length_m)?;
        positive("clearance_m", self.clearance_m)?;
        positive("viscosity_pa_s", self.viscosity_pa_s)?;
        if self.clearance_m >= self.radius_m {
            return Err(SfdError::InvalidParameter {
                field: "clearance_m",
                value: self.clearance_m,
                allowed: "smaller than radius_m",
            });
        }
        if !self.cavitation_pressure_pa.is_finite() || self.cavitation_pressure_pa > 0.0 {
            return Err(SfdError::InvalidParameter {
                field: "cavitation_pressure_pa",
                value: self.cavitation_pressure_pa,
                allowed: "finite and <= 0 gauge (at most the end pressure)",
            });
        }
        if !self.supply_pressure_pa.is_finite() || self.supply_pressure_pa < 0.0 {
            return Err(SfdError::InvalidParameter {
                field: "supply_pressure_pa",
                value: self.supply_pressure_pa,
                allowed: "finite and >= 0",
            });
        }
        if self.n_theta < 8 || self.n_theta > 4096 {
            return Err(SfdError::InvalidParameter {
                field: "n_theta",
                value: self.n_theta as f64,
                allowed: "an integer in [8, 4096]",
            });
        }
        if self.n_z < 2 || self.n_z > 1024 {
            return Err(SfdError::InvalidParameter {
                field: "n_z",
                value: self.n_z as f64,
                allowed: "an integer in [2, 1024]",
            });
        }
        if self.supply_pressure_pa != 0.0 && !self.n_z.is_multiple_of(2) {
            return Err(SfdError::InvalidParameter {
                field: "n_z",
                value: self.n_z as f64,
                allowed: "even when supply_pressure_pa != 0 (groove on the node row z = 0)",
            });
        }
        if !(self.eps_max > 0.0 && self.eps_max < 1.0) {
            return Err(SfdError::InvalidParameter {
                field: "eps_max",
                value: self.eps_max,
                allowed: "in (0, 1)",
            });
        }
        let cost = self.mesh_cost();
        if cost.memory_bytes > MESH_LIMIT.memory_bytes || cost.table_build_s > MESH_LIMIT.table_build_s {
            return Err(SfdError::MeshTooLarge {
                n_theta: self.n_theta,
                n_z: self.n_z,
                cost,
                limit: MESH_LIMIT,
            });
        }
        Ok(())
    }

    /// The estimated memory and time of this mesh ([`MeshCost`]).
    pub fn mesh_cost(&self) -> MeshCost {
        let n = (self.n_theta * (self.n_z + 1)) as f64;
        let bw = (2 * (self.n_z + 1) + 1) as f64;
        let solve_s = SOLVE_S_PER_BAND_WORK * n * (bw + 1.0) * (bw + 1.0);
        MeshCost {
            memory_bytes: (3.0 * n * (bw + 1.0) * 8.0) as u64,
            solve_s,
            table_build_s: solve_s * 2.0 * fast::n_eps_for(self.ends) as f64,
        }
    }
}

/// Pressure field of one exact (aligned) FEM solve, for recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PressureField {
    /// Fixed-frame angle Θ of each node column (rad), increasing, starting at the maximum-film line
    /// `Θ = φ + π` reduced to `[0, 2π)` (values may exceed 2π; take them mod 2π).
    pub theta_rad: Vec<f64>,
    /// Axial coordinate of each node row (m), `−L/2 … L/2`.
    pub z_m: Vec<f64>,
    /// Nodal pressure (Pa), `p_pa[i * z_m.len() + k]` for column `i`, row `k`.
    pub p_pa: Vec<f64>,
    /// Film force on the journal in the fixed frame (N).
    pub force_n: [f64; 2],
    /// Largest nodal pressure (Pa).
    pub peak_pressure_pa: f64,
    /// Fraction of the free-node (lumped) film area with `p ≤ p_cav`.
    pub cavitated_fraction: f64,
}

/// Journal state in the fixed frame from polar data: `(x, y, ẋ, ẏ)` (m, m/s) for eccentricity ratio
/// `eps`, attitude `attitude_rad`, `ε̇` (1/s), `φ̇` (rad/s) and clearance `c` (m).
pub fn film_state_from_polar(
    eps: f64,
    attitude_rad: f64,
    eps_dot_1_s: f64,
    phi_dot_rad_s: f64,
    clearance_m: f64,
) -> (f64, f64, f64, f64) {
    let (s, c) = attitude_rad.sin_cos();
    let e = eps * clearance_m;
    let ed = eps_dot_1_s * clearance_m;
    let et = e * phi_dot_rad_s;
    (e * c, e * s, ed * c - et * s, ed * s + et * c)
}

/// Aligned-frame data of one evaluation: `G`, `∂G/∂e`, `∂G/∂v_r`, `∂G/∂v_t` (radial/tangential).
#[derive(Debug, Clone, Copy)]
pub(crate) struct AlignedForce {
    pub g: [f64; 2],
    pub g_e: [f64; 2],
    pub g_vr: [f64; 2],
    pub g_vt: [f64; 2],
}

/// Polar kinematics of a fixed-frame state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Polar {
    pub e: f64,
    pub cphi: f64,
    pub sphi: f64,
    pub v_r: f64,
    pub v_t: f64,
}

impl Polar {
    fn new(x: f64, y: f64, vx: f64, vy: f64) -> Self {
        let e = x.hypot(y);
        let (cphi, sphi) = if e > 0.0 { (x / e, y / e) } else { (1.0, 0.0) };
        Self { e, cphi, sphi, v_r: vx * cphi + vy * sphi, v_t: -vx * sphi + vy * cphi }
    }

    #[inline]
    fn rot(&self, v: [f64; 2]) -> [f64; 2] {
        [self.cphi * v[0] - self.sphi * v[1], self.sphi * v[0] + self.cphi * v[1]]
    }

    /// Chain rule from the aligned frame `F = Rot(φ) G(e, v_r, v_t)` to fixed-frame
    /// `∂F/∂(x, y, ẋ, ẏ)`, with `v_r = v·e_r`, `v_t = v·e_t`, `∂v_r/∂φ = v_t`, `∂v_t/∂φ = −v_r`.
    /// Below `e = 1e-9 c` the `∂/∂φ / e` terms are dropped (the aligned force is not differentiable in
    /// position at the centre for the clamped models; for full film the limit is 0 by symmetry).
    fn cartesian(&self, a: &AlignedForce, e_small: f64) -> ([f64; 2], [[f64; 4]; 2]) {
        let f = self.rot(a.g);
        let (c, s) = (self.cphi, self.sphi);
        let dvx = self.rot([a.g_vr[0] * c - a.g_vt[0] * s, a.g_vr[1] * c - a.g_vt[1] * s]);
        let dvy = self.rot([a.g_vr[0] * s + a.g_vt[0] * c, a.g_vr[1] * s + a.g_vt[1] * c]);
        let de = self.rot(a.g_e);
        let dphi = if self.e > e_small {
            let inner = [
                -a.g[1] + a.g_vr[0] * self.v_t - a.g_vt[0] * self.v_r,
                a.g[0] + a.g_vr[1] * self.v_t - a.g_vt[1] * self.v_r,
            ];
            let r = self.rot(inner);
            [r[0] / self.e, r[1] / self.e]
        } else {
            [0.0, 0.0]
        };
        let mut j = [[0.0; 4]; 2];
        for i in 0..2 {
            j[i][0] = c * de[i] - s * dphi[i];
            j[i][1] = s * de[i] + c * dphi[i];
            j[i][2] = dvx[i];
            j[i][3] = dvy[i];
        }
        (f, j)
    }
}

/// SFD film-force model: built once, holds its scratch buffers; `Clone + Send`.
#[derive(Debug, Clone)]
pub struct SfdForceModel {
    params: SfdParams,
    solver: FilmSolver,
    table: Option<Arc<fast::FastTable>>,
    build_time_s: f64,
}

impl SfdForceModel {
    /// Validate the parameters, build the mesh and (in `Fast` mode, when the data are homogeneous and
    /// the cavitation model is full film or Gümbel) the fast table.
    pub fn new(p: &SfdParams) -> Result<Self, SfdError> {
        p.validate()?;
        let mut solver = FilmSolver::new(p);
        let t0 = std::time::Instant::now();
        let table = if p.mode == EvaluatorMode::Fast
            && p.cavitation != Cavitation::Reynolds
            && solver.is_homogeneous()
        {
            Some(Arc::new(fast::FastTable::build(&mut solver, p.eps_max, fast::n_eps_for(p.ends))?))
        } else {
            None
        };
        Ok(Self { params: p.clone(), solver, table, build_time_s: t0.elapsed().as_secs_f64() })
    }

    /// The parameters.
    pub fn params(&self) -> &SfdParams {
        &self.params
    }

    /// Evaluator actually used: `Fast` only for full film / Gümbel with zero supply pressure and
    /// `p_cav = 0` (homogeneity, docs/sfd.md); Reynolds LCP and the other cases use `Exact`.
    pub fn effective_mode(&self) -> EvaluatorMode {
        if self.table.is_some() { EvaluatorMode::Fast } else { EvaluatorMode::Exact }
    }

    /// Wall time spent building the fast table in [`Self::new`] (s).
    pub fn table_build_time_s(&self) -> f64 {
        self.build_time_s
    }

    /// Mutable access to the exact solver (tests, diagnostics).
    pub fn solver_mut(&mut self) -> &mut FilmSolver {
        &mut self.solver
    }

    fn check(&self, x: f64, y: f64, vx: f64, vy: f64) -> Result<Polar, SfdError> {
        for (name, value) in [("x_m", x), ("y_m", y), ("vx_m_s", vx), ("vy_m_s", vy)] {
            if !value.is_finite() {
                return Err(SfdError::NonFiniteInput { name, value });
            }
        }
        let pol = Polar::new(x, y, vx, vy);
        let eps = pol.e / self.params.clearance_m;
        if eps >= self.params.eps_max {
            return Err(SfdError::EccentricityLimit { eps, eps_max: self.params.eps_max, x_m: x, y_m: y });
        }
        Ok(pol)
    }

    fn aligned_exact(&mut self, pol: &Polar, derivs: bool) -> Result<AlignedForce, SfdError> {
        let s =
            self.solver.solve(LocalFilm { a_m: pol.e, b_m: 0.0, c_m_s: pol.v_r, d_m_s: pol.v_t }, derivs)?;
        Ok(AlignedForce { g: s.g, g_e: s.dg_da, g_vr: s.dg_dc, g_vt: s.dg_dd })
    }

    fn aligned(&mut self, pol: &Polar, derivs: bool) -> Result<AlignedForce, SfdError> {
        match &self.table {
            Some(t) => Ok(t.eval(pol.e / self.params.clearance_m, pol.v_r, pol.v_t, self.params.clearance_m)),
            None => self.aligned_exact(pol, derivs),
        }
    }

    /// Film force on the journal (N) for journal position (m) and velocity (m/s) in the fixed frame.
    pub fn force(&mut self, x_m: f64, y_m: f64, vx_m_s: f64, vy_m_s: f64) -> Result<[f64; 2], SfdError> {
        let pol = self.check(x_m, y_m, vx_m_s, vy_m_s)?;
        let a = self.aligned(&pol, false)?;
        Ok(pol.rot(a.g))
    }

    /// Force and `∂(F_x, F_y)/∂(x, y, ẋ, ẏ)` (row = force component, column = variable).
    pub fn force_and_jacobian(
        &mut self,
        x_m: f64,
        y_m: f64,
        vx_m_s: f64,
        vy_m_s: f64,
    ) -> Result<([f64; 2], [[f64; 4]; 2]), SfdError> {
        let pol = self.check(x_m, y_m, vx_m_s, vy_m_s)?;
        let a = self.aligned(&pol, true)?;
        Ok(pol.cartesian(&a, 1e-9 * self.params.clearance_m))
    }

    /// Exact (per-call FEM, aligned mesh) force and Jacobian, whatever the configured mode.
    pub fn exact_force_and_jacobian(
        &mut self,
        x_m: f64,
        y_m: f64,
        vx_m_s: f64,
        vy_m_s: f64,
    ) -> Result<([f64; 2], [[f64; 4]; 2]), SfdError> {
        let pol = self.check(x_m, y_m, vx_m_s, vy_m_s)?;
        let a = self.aligned_exact(&pol, true)?;
        Ok(pol.cartesian(&a, 1e-9 * self.params.clearance_m))
    }

    /// Exact (per-call FEM, aligned mesh) force, whatever the configured mode.
    pub fn exact_force(
        &mut self,
        x_m: f64,
        y_m: f64,
        vx_m_s: f64,
        vy_m_s: f64,
    ) -> Result<[f64; 2], SfdError> {
        let pol = self.check(x_m, y_m, vx_m_s, vy_m_s)?;
        let a = self.aligned_exact(&pol, false)?;
        Ok(pol.rot(a.g))
    }

    /// Exact FEM pressure field on the aligned mesh, with force, peak pressure and cavitated fraction.
    pub fn pressure_field(
        &mut self,
        x_m: f64,
        y_m: f64,
        vx_m_s: f64,
        vy_m_s: f64,
    ) -> Result<PressureField, SfdError> {
        let pol = self.check(x_m, y_m, vx_m_s, vy_m_s)?;
        let a = self.aligned_exact(&pol, false)?;
        let force_n = pol.rot(a.g);
        let m = self.solver.mesh();
        let nz1 = m.n_z + 1;
        let theta0 = (pol.sphi.atan2(pol.cphi) + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
        let theta_rad: Vec<f64> = (0..m.n_theta).map(|i| theta0 + m.theta_rad(i)).collect();
        let z_m: Vec<f64> = (0..nz1).map(|k| m.z_m(k)).collect();
        let p = &self.solver.sol.p;
        let mut p_pa = Vec::with_capacity(m.n_nodes());
        for i in 0..m.n_theta {
            for k in 0..nz1 {
                p_pa.push(p[m.dof(i, k)]);
            }
        }
        let peak_pressure_pa = p.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let pmax = p.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let tol = 1e-12 * pmax;
        let fixed = self.solver.fixed_mask();
        let (mut cav, mut tot) = (0.0, 0.0);
        for n in 0..p.len() {
            if fixed[n] {
                continue;
            }
            tot += m.area[n];
            if p[n] <= self.params.cavitation_pressure_pa + tol {
                cav += m.area[n];
            }
        }
        Ok(PressureField {
            theta_rad,
            z_m,
            p_pa,
            force_n,
            peak_pressure_pa,
            cavitated_fraction: if tot > 0.0 { cav / tot } else { 0.0 },
        })
    }

    /// Centred damping `C0` (N s/m) from the closed form for the configured L/D and cavitation model
    /// (docs/sfd.md): `(12πμR³L/c³)[1 − tanh(L/D)/(L/D)]` for open ends, halved for the π film.
    pub fn centred_damping_n_s_m(&self) -> f64 {
        closed_form::centred_damping_n_s_m(&self.params)
    }
}
