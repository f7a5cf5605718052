//! Galerkin P1 finite-element solver of the squeeze-film Reynolds equation.
//!
//! Reynolds equation for a non-rotating journal (Hamrock, Schmid & Jacobson, *Fundamentals of Fluid
//! Film Lubrication*, 2nd ed., Eq. 7.58 with zero sliding velocity):
//! `∂/∂x(h³ ∂p/∂x) + ∂/∂z(h³ ∂p/∂z) = 12 μ ∂h/∂t`, `x = R θ`.
//! In the mesh's local angle `θ` (fixed-frame angle `Θ = θ0 + θ`) the film is written
//! `h = c + A cos θ + B sin θ`, `∂h/∂t = C cos θ + D sin θ`; for the fixed frame (`θ0 = 0`)
//! `A = −x_j, B = −y_j, C = −ẋ_j, D = −ẏ_j` (docs/sfd.md), and in the frame aligned with the attitude
//! angle (`θ0 = φ + π`, θ from the maximum film) `A = e, B = 0, C = ė, D = e φ̇`, i.e. the seed's
//! `h = c(1 + ε cos θ)`, `∂h/∂t = c(ε̇ cos θ + ε φ̇ sin θ)`.
//!
//! Weak form (Zienkiewicz–Taylor–Zhu Vol. 1 §3.5): `K p = b`, `K_ij = Σ_e (∫_e h³ dA) ∇φ_i·∇φ_j`
//! (gradients are constant on a P1 triangle, so the element matrix only needs `∫_e h³ dA`, computed by
//! 4-point Gauss in θ), `b_i = −12 μ ∫ ∂h/∂t φ_i dA` (consistent load). Dirichlet nodes are eliminated
//! symmetrically (identity rows, lifted values) so the band Cholesky applies.
//!
//! The local force moments are `G = (∬ p cos θ R dθ dz, ∬ p sin θ R dθ dz) = Σ_n p_n (wc_n, ws_n)`
//! with the consistent P1 weights; the fixed-frame force on the journal is `F = −Rot(θ0) G`.

use super::banded::BandMatrix;
use super::mesh::{GAUSS_S, GAUSS_W, Mesh};
use super::{Cavitation, EndCondition, SfdError, SfdParams};

/// Film geometry and squeeze velocity in the mesh's local frame (see module docs), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFilm {
    /// `h = c + a cos θ + b sin θ` (m).
    pub a_m: f64,
    /// (m)
    pub b_m: f64,
    /// `∂h/∂t = c_dot cos θ + d_dot sin θ` (m/s).
    pub c_m_s: f64,
    /// (m/s)
    pub d_m_s: f64,
}

/// Result of one exact solve, all fields nodal in degree-of-freedom order.
#[derive(Debug, Clone, Default)]
pub struct Solution {
    /// Final pressure (after the cavitation model), Pa.
    pub p: Vec<f64>,
    /// Full-film (unclamped) pressure, Pa.
    pub p_full: Vec<f64>,
    /// `∂p/∂c_dot`, `∂p/∂d_dot` (Pa s/m) and `∂p/∂a` (Pa/m) at the final cavitation set (if requested).
    pub dp_dc: Vec<f64>,
    pub dp_dd: Vec<f64>,
    pub dp_da: Vec<f64>,
    /// `true` for nodes whose value is prescribed (ends, pinned line, groove, LCP-active set).
    pub dirichlet: Vec<bool>,
    /// Local force moments `G` (N) and their derivatives (if requested).
    pub g: [f64; 2],
    pub dg_dc: [f64; 2],
    pub dg_dd: [f64; 2],
    pub dg_da: [f64; 2],
    /// Active-set iterations of the Reynolds LCP (0 for the other models).
    pub lcp_iterations: usize,
}

/// Exact FEM solver holding the mesh, the assembled matrices and every scratch buffer.
#[derive(Debug, Clone)]
pub struct FilmSolver {
    pub(crate) mesh: Mesh,
    mu: f64,
    clearance_m: f64,
    pub(crate) cavitation: Cavitation,
    pub(crate) p_cav: f64,
    p_supply: f64,
    k: BandMatrix,
    dk: BandMatrix,
    fac: BandMatrix,
    /// Permanent Dirichlet set and values.
    fixed: Vec<bool>,
    fixed_val: Vec<f64>,
    /// Current Dirichlet set (permanent ∪ LCP active) and values.
    dir: Vec<bool>,
    dir_val: Vec<f64>,
    col_w: Vec<[f64; 4]>,
    b: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
    /// Last solution.
    pub sol: Solution,
}

impl FilmSolver {
    /// Build the solver for validated parameters.
    pub fn new(p: &SfdParams) -> Self {
        let mesh = Mesh::new(p.n_theta, p.n_z, p.radius_m, p.length_m);
        let n = mesh.n_nodes();
        let bw = mesh.half_bandwidth();
        let mut fixed = vec![false; n];
        let mut fixed_val = vec![0.0; n];
        match p.ends {
            EndCondition::Open => {
                for i in 0..mesh.n_theta {
                    fixed[mesh.dof(i, 0)] = true;
                    fixed[mesh.dof(i, mesh.n_z)] = true;
                }
            }
            EndCondition::ZeroFlux => {
                // p pinned to 0 on the mesh line θ = 0 (the maximum-film line in the aligned frame,
                // docs/sfd.md "Long-bearing test").
                for k in 0..=mesh.n_z {
                    fixed[mesh.dof(0, k)] = true;
                }
            }
        }
        if p.supply_pressure_pa != 0.0 {
            // Central circumferential groove z = 0 held at the supply pressure.
            let kc = mesh.n_z / 2;
            for i in 0..mesh.n_theta {
                let d = mesh.dof(i, kc);
                if !fixed[d] {
                    fixed[d] = true;
                    fixed_val[d] = p.supply_pressure_pa;
                }
            }
        }
        let sol = Solution {
            p: vec![0.0; n],
            p_full: vec![0.0; n],
            dp_dc: vec![0.0; n],
            dp_dd: vec![0.0; n],
            dp_da: vec![0.0; n],
            dirichlet: fixed.clone(),
            ..Solution::default()
        };
        Self {
            mu: p.viscosity_pa_s,
            clearance_m: p.clearance_m,
            cavitation: p.cavitation,
            p_cav: p.cavitation_pressure_pa,
            p_supply: p.supply_pressure_pa,
            k: BandMatrix::zeros(n, bw),
            dk: BandMatrix::zeros(n, bw),
            fac: BandMatrix::zeros(n, bw),
            dir: fixed.clone(),
            dir_val: fixed_val.clone(),
            fixed,
            fixed_val,
            col_w: vec![[0.0; 4]; mesh.n_theta],
            b: vec![0.0; n],
            tmp: vec![0.0; n],
            tmp2: vec![0.0; n],
            mesh,
            sol,
        }
    }

    /// Radial clearance (m).
    pub fn clearance(&self) -> f64 {
        self.clearance_m
    }

    /// The mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// Whether the solution is positively homogeneous of degree 1 in the velocity (docs/sfd.md):
    /// no supply pressure and (for the clamping models) `p_cav` equal to the end pressure 0.
    pub fn is_homogeneous(&self) -> bool {
        self.p_supply == 0.0 && (self.cavitation == Cavitation::FullFilm || self.p_cav == 0.0)
    }

    /// Assemble `K(a, b)` and, if `with_dk`, `∂K/∂a` (Zienkiewicz–Taylor–Zhu §3.5; element weights
    /// `∫_e h³ dA` and `∫_e 3h² cos θ dA` by 4-point Gauss in θ).
    fn assemble(&mut self, a: f64, b: f64, with_dk: bool) {
        let m = &self.mesh;
        let c = self.clearance_m;
        let dxdz = m.dx_m * m.dz_m;
        for i in 0..m.n_theta {
            // [lower ∫h³σ, upper ∫h³(1−σ), lower ∫3h²cosθ σ, upper ∫3h²cosθ (1−σ)] · dx dz
            let mut w = [0.0; 4];
            for q in 0..4 {
                let (cs, sn) = (m.cq[4 * i + q], m.sq[4 * i + q]);
                let h = c + a * cs + b * sn;
                let h2 = h * h;
                let s = GAUSS_S[q];
                let gw = GAUSS_W[q] * dxdz;
                w[0] += gw * h2 * h * s;
                w[1] += gw * h2 * h * (1.0 - s);
                w[2] += gw * 3.0 * h2 * cs * s;
                w[3] += gw * 3.0 * h2 * cs * (1.0 - s);
            }
            self.col_w[i] = w;
        }
        let ix2 = 1.0 / (m.dx_m * m.dx_m);
        let iz2 = 1.0 / (m.dz_m * m.dz_m);
        self.k.clear();
        if with_dk {
            self.dk.clear();
        }
        for i in 0..m.n_theta {
            let ip = (i + 1) % m.n_theta;
            let w = self.col_w[i];
            for k in 0..m.n_z {
                let na = m.dof(i, k);
                let nb = m.dof(ip, k);
                let nc = m.dof(ip, k + 1);
                let nd = m.dof(i, k + 1);
                // Lower triangle (a, b, c), right angle at b: ∇φ_a = (−1/dx, 0), ∇φ_b = (1/dx, −1/dz),
                // ∇φ_c = (0, 1/dz). Upper (a, c, d), right angle at d: ∇φ_a = (0, −1/dz),
                // ∇φ_c = (1/dx, 0), ∇φ_d = (−1/dx, 1/dz). The hypotenuse a–c couples with 0.
                for (mat, wl, wu) in [(&mut self.k, w[0], w[1]), (&mut self.dk, w[2], w[3])] {
                    mat.add(na, na, wl * ix2 + wu * iz2);
                    mat.add(nb, nb, wl * (ix2 + iz2));
                    mat.add(nc, nc, wl * iz2 + wu * ix2);
                    mat.add(nd, nd, wu * (ix2 + iz2));
                    mat.add(na, nb, -wl * ix2);
                    mat.add(nb, nc, -wl * iz2);
                    mat.add(na, nd, -wu * iz2);
                    mat.add(nc, nd, -wu * ix2);
                    if !with_dk {
                        break;
                    }
                }
            }
        }
    }

    /// Consistent load `b_n = −12 μ ∫ (c cos θ + d sin θ) φ_n dA` into `out`.
    fn load(&self, cdot: f64, ddot: f64, out: &mut [f64]) {
        let s = -12.0 * self.mu;
        for ((o, &wc), &ws) in out.iter_mut().zip(&self.mesh.wc).zip(&self.mesh.ws) {
            *o = s * (cdot * wc + ddot * ws);
        }
    }

    /// Copy `K` into the factor buffer, impose the current Dirichlet set and factorise.
    fn factor_current(&mut self) -> Result<(), SfdError> {
        self.fac.copy_from(&self.k);
        for d in 0..self.dir.len() {
            if self.dir[d] {
                self.fac.make_identity_row(d);
            }
        }
        self.fac.factor_in_place()
    }

    /// Solve `K p = rhs` with the current Dirichlet set; `with_values` lifts the prescribed values,
    /// otherwise they are taken as 0 (derivative and unit-velocity fields). `x` holds `rhs` on entry.
    fn solve_current(&mut self, x: &mut [f64], with_values: bool) {
        if with_values && self.dir_val.iter().zip(&self.dir).any(|(v, &d)| d && *v != 0.0) {
            for (t, (v, &d)) in self.tmp2.iter_mut().zip(self.dir_val.iter().zip(&self.dir)) {
                *t = if d { *v } else { 0.0 };
            }
            self.k.matvec(&self.tmp2, &mut self.tmp);
            for n in 0..x.len() {
                x[n] = if self.dir[n] { self.dir_val[n] } else { x[n] - self.tmp[n] };
            }
        } else {
            for n in 0..x.len() {
                if self.dir[n] {
                    x[n] = if with_values { self.dir_val[n] } else { 0.0 };
                }
            }
        }
        self.fac.solve_in_place(x);
    }

    /// Local force moments `G = Σ p_n (wc_n, ws_n)`.
    pub fn moments(&self, p: &[f64]) -> [f64; 2] {
        let mut g = [0.0; 2];
        for ((&pn, &wc), &ws) in p.iter().zip(&self.mesh.wc).zip(&self.mesh.ws) {
            g[0] += pn * wc;
            g[1] += pn * ws;
        }
        g
    }

    /// `∂p/∂a = −K̃⁻¹ (∂K/∂a · p)` on the free nodes (differentiated assembled system), into `out`.
    fn d_da(&mut self, p: &[f64], out: &mut [f64]) {
        self.dk.matvec(p, out);
        for v in out.iter_mut() {
            *v = -*v;
        }
        self.solve_current(out, false);
    }

    /// Exact solve with the configured cavitation model. With `derivs` the fields `∂p/∂(c, d, a)`
    /// at the final cavitation set and the matching moment derivatives are computed as well.
    pub fn solve(&mut self, f: LocalFilm, derivs: bool) -> Result<&Solution, SfdError> {
        self.assemble(f.a_m, f.b_m, derivs);
        self.dir.copy_from_slice(&self.fixed);
        self.dir_val.copy_from_slice(&self.fixed_val);
        self.factor_current()?;
        let mut p = std::mem::take(&mut self.sol.p_full);
        self.load(f.c_m_s, f.d_m_s, &mut p);
        self.b.copy_from_slice(&p);
        self.solve_current(&mut p, true);
        self.sol.p_full = p;
        self.sol.lcp_iterations = 0;
        match self.cavitation {
            Cavitation::FullFilm => {
                let (pf, pp) = (&self.sol.p_full, &mut self.sol.p);
                pp.copy_from_slice(pf);
            }
            Cavitation::Gumbel => {
                // Gümbel (half-Sommerfeld) condition: p < p_cav set to p_cav after the full-film solve
                // (San Andrés, *Squeeze Film Dampers*, Notes 13, §"π-film").
                for n in 0..self.sol.p.len() {
                    let v = self.sol.p_full[n];
                    self.sol.p[n] = if self.fixed[n] { v } else { v.max(self.p_cav) };
                }
            }
            Cavitation::Reynolds => {
                self.solve_lcp()?;
            }
        }
        self.sol.dirichlet.copy_from_slice(&self.dir);
        self.sol.g = self.moments(&self.sol.p);
        if derivs {
            self.derivatives();
        }
        Ok(&self.sol)
    }

    /// Derivative fields at the final cavitation set (fixed locally): velocity derivatives are exact by
    /// linearity of the solve; `∂/∂a` by differentiating the assembled system.
    fn derivatives(&mut self) {
        let mut dc = std::mem::take(&mut self.sol.dp_dc);
        let mut dd = std::mem::take(&mut self.sol.dp_dd);
        let mut da = std::mem::take(&mut self.sol.dp_da);
        self.load(1.0, 0.0, &mut dc);
        self.solve_current(&mut dc, false);
        self.load(0.0, 1.0, &mut dd);
        self.solve_current(&mut dd, false);
        // ∂p/∂a of the field actually solved (full film for Gümbel, reduced system for the LCP).
        let pbase = std::mem::take(&mut self.sol.p_full);
        if self.cavitation == Cavitation::Reynolds {
            let pr = std::mem::take(&mut self.sol.p);
            self.d_da(&pr, &mut da);
            self.sol.p = pr;
        } else {
            self.d_da(&pbase, &mut da);
        }
        self.sol.p_full = pbase;
        if self.cavitation == Cavitation::Gumbel {
            for n in 0..dc.len() {
                if !self.fixed[n] && self.sol.p_full[n] <= self.p_cav {
                    dc[n] = 0.0;
                    dd[n] = 0.0;
                    da[n] = 0.0;
                }
            }
        }
        self.sol.dg_dc = self.moments(&dc);
        self.sol.dg_dd = self.moments(&dd);
        self.sol.dg_da = self.moments(&da);
        self.sol.dp_dc = dc;
        self.sol.dp_dd = dd;
        self.sol.dp_da = da;
    }

    /// Full-film unit-velocity fields at `h = c + a cos θ` with homogeneous Dirichlet data:
    /// `p_c` (unit `c_dot`), `p_d` (unit `d_dot`) in Pa s/m and their `a` derivatives (Pa s/m²).
    pub(crate) fn full_film_unit_fields(
        &mut self,
        a: f64,
        pc: &mut [f64],
        pd: &mut [f64],
        dpc: &mut [f64],
        dpd: &mut [f64],
    ) -> Result<(), SfdError> {
        self.assemble(a, 0.0, true);
        self.dir.copy_from_slice(&self.fixed);
        self.dir_val.copy_from_slice(&self.fixed_val);
        self.factor_current()?;
        self.load(1.0, 0.0, pc);
        self.solve_current(pc, false);
        self.load(0.0, 1.0, pd);
        self.solve_current(pd, false);
        self.d_da(pc, dpc);
        self.d_da(pd, dpd);
        Ok(())
    }

    /// Primal–dual active-set method for the Reynolds LCP
    /// `p ≥ p_cav, r = K p − b ≥ 0, (p − p_cav)·r = 0` on the free nodes
    /// (Cottle, Pang & Stone, *The Linear Complementarity Problem*, §4; finite monotone termination for
    /// M-matrices: Hintermüller, Ito & Kunisch, SIAM J. Optim. 13 (2003) 865, Thm. 3.1 / §7).
    /// Starts from the full-film solution already in `sol.p_full` with `b` holding the load.
    fn solve_lcp(&mut self) -> Result<(), SfdError> {
        let n = self.sol.p.len();
        let pscale = self.sol.p_full.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tol_p = 1e-12 * pscale.max(1e-300);
        // active set: initial = free nodes with p_full < p_cav
        let mut changed = false;
        for i in 0..n {
            self.dir[i] = self.fixed[i];
            if !self.fixed[i] && self.sol.p_full[i] < self.p_cav - tol_p {
                self.dir[i] = true;
                self.dir_val[i] = self.p_cav;
                changed = true;
            }
        }
        let mut p = std::mem::take(&mut self.sol.p);
        p.copy_from_slice(&self.sol.p_full);
        let max_iter = n + 2;
        let mut it = 0usize;
        while changed {
            it += 1;
            if it > max_iter {
                self.sol.p = p;
                return Err(SfdError::LcpNoConvergence { iterations: it - 1, n_nodes: n });
            }
            self.factor_current()?;
            p.copy_from_slice(&self.b);
            self.solve_current(&mut p, true);
            // multipliers r = K p − b on the active set
            self.k.matvec(&p, &mut self.tmp);
            let rscale = self.b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let tol_r = 1e-12 * rscale.max(1e-300);
            changed = false;
            for i in 0..n {
                if self.fixed[i] {
                    continue;
                }
                if self.dir[i] {
                    let r = self.tmp[i] - self.b[i];
                    if r < -tol_r {
                        self.dir[i] = false;
                        changed = true;
                    }
                } else if p[i] < self.p_cav - tol_p {
                    self.dir[i] = true;
                    self.dir_val[i] = self.p_cav;
                    changed = true;
                }
            }
            if changed {
                continue;
            }
        }
        // The factor in `fac` matches the final `dir` (the last pass changed nothing; if the loop never
        // ran it is the full-film factor), so the derivative solves can reuse it.
        self.sol.p = p;
        self.sol.lcp_iterations = it;
        Ok(())
    }

    /// LCP residual `r = K p − b` of the last solve (N·m⁻²·m² units of the load), for diagnostics/tests.
    pub fn residual(&mut self) -> Vec<f64> {
        let mut r = vec![0.0; self.b.len()];
        self.k.matvec(&self.sol.p, &mut r);
        for (ri, bi) in r.iter_mut().zip(&self.b) {
            *ri -= bi;
        }
        r
    }

    /// Permanent Dirichlet mask (ends, pinned line, groove).
    pub fn fixed_mask(&self) -> &[bool] {
        &self.fixed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The assembled matrix is a Stieltjes matrix (symmetric, non-positive off-diagonals, weakly
    /// diagonally dominant rows with zero row sums before the Dirichlet conditions): the discrete
    /// maximum principle behind the LCP bound (Ciarlet & Raviart 1973).
    #[test]
    fn stiffness_is_a_stieltjes_matrix() {
        let p = SfdParams::default();
        let mut s = FilmSolver::new(&p);
        s.assemble(0.7 * p.clearance_m, 0.2 * p.clearance_m, false);
        let n = s.k.order();
        for i in 0..n {
            let mut row = 0.0;
            for j in 0..n {
                let v = s.k.get(i, j);
                if i != j {
                    assert!(v <= 0.0, "positive off-diagonal ({i}, {j}) = {v}");
                }
                row += v;
            }
            assert!(row.abs() <= 1e-9 * s.k.get(i, i), "row sum {row}");
        }
    }
}
