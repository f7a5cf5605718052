//! Fast SFD force evaluator, exact to FEM accuracy (docs/sfd.md "fast path").
//!
//! With zero supply pressure and `p_cav` equal to the end pressure (0), the aligned-frame force is
//! `G(ε, v) = |v| g(ε, ψ)`, `ψ = atan2(v_t, v_r)` (positive homogeneity of degree 1 and rotational
//! symmetry). The full-film nodal pressure is linear in the velocity,
//! `p = |v| (cos ψ p_r + sin ψ p_t)`, so two FEM solves per ε node give everything:
//!
//! * full film: `g = cos ψ A + sin ψ B`, `A = Σ_n p_r,n w_n`, `B = Σ_n p_t,n w_n` (`w_n` the consistent
//!   P1 force weights);
//! * Gümbel: node `n` is uncavitated iff `cos ψ p_r,n + sin ψ p_t,n > 0`, i.e. iff its angle
//!   `α_n = atan2(p_t,n, p_r,n)` lies in the arc `(ψ − π/2, ψ + π/2)`. Sorting the nodes by `α_n` and
//!   storing prefix sums of `p_r,n w_n`, `p_t,n w_n` (and of their ε derivatives from the differentiated
//!   FEM system) gives the *exact* discrete clamped force for any ψ with two binary searches. This keeps
//!   the node-crossing structure of the discrete Gümbel force (≈1 % ripple at ε = 0.9 on 72 θ cells,
//!   docs/sfd.md) that a smooth ψ interpolant could not reproduce to 1e-3.
//!
//! In ε the table is interpolated by cubic Hermite (Fritsch & Carlson, SIAM J. Numer. Anal. 17 (1980)
//! 238, basis functions) with exact nodal ε derivatives, on a grid uniform in `ξ = −ln(1 − ε)` (clustered
//! toward `ε_max`), after factoring out `(1 − ε²)^κ` (the short-bearing singularity, docs/parameters.md).
//! Forces are C¹ in ε (hence in position); in the velocity direction the Gümbel force is the exact
//! discrete one: continuous, with derivative jumps where FEM nodes switch between cavitated and
//! uncavitated (inherent to the nodal clamp; full film is smooth).

use super::fem::FilmSolver;
use super::{AlignedForce, Cavitation, SfdError};
use std::f64::consts::PI;

/// Default number of ε nodes of the table.
pub const DEFAULT_N_EPS: usize = 64;
/// ε nodes used for `ends`: zero-flux ends switch whole θ columns at once (no axial variation), whose
/// kinks the ε interpolation resolves only on a denser grid (Gümbel accuracy ≈1.3e-3 with 256 nodes,
/// versus ≈3e-5 with 64 nodes for open ends; tests/sfd_fast.rs).
pub fn n_eps_for(ends: super::EndCondition) -> usize {
    match ends {
        super::EndCondition::Open => DEFAULT_N_EPS,
        super::EndCondition::ZeroFlux => 256,
    }
}

/// Exponent of the factored singular weight `(1 − ε²)^κ`.
const KAPPA: f64 = 2.0;

#[derive(Debug, Clone)]
struct EpsNode {
    /// Sorted node angles α_n (Gümbel only).
    alpha: Vec<f64>,
    /// Prefix sums (length `alpha.len() + 1`) of `[p_r w, p_t w, ∂ε p_r w, ∂ε p_t w]` (2-vectors each).
    prefix: Vec<[f64; 8]>,
    /// Total over all free nodes.
    total: [f64; 8],
}

/// The fast table (immutable after [`FastTable::build`]; shared between clones through `Arc`).
#[derive(Debug, Clone)]
pub struct FastTable {
    clamp: bool,
    eps_max: f64,
    dxi: f64,
    eps: Vec<f64>,
    nodes: Vec<EpsNode>,
}

#[inline]
fn weight(eps: f64) -> (f64, f64) {
    // S = (1 − ε²)^κ and dS/dε
    let q = 1.0 - eps * eps;
    let s = q.powf(KAPPA);
    (s, -2.0 * KAPPA * eps * s / q)
}

impl FastTable {
    /// Build from `2 n_eps` full-film FEM solves (plus their exact ε derivatives).
    pub fn build(solver: &mut FilmSolver, eps_max: f64, n_eps: usize) -> Result<Self, SfdError> {
        let clamp = solver.cavitation == Cavitation::Gumbel;
        let n = solver.mesh().n_nodes();
        let c = solver.clearance();
        let xi_max = -(-eps_max).ln_1p();
        let dxi = xi_max / (n_eps - 1) as f64;
        let (mut pc, mut pd, mut dpc, mut dpd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut eps_v = Vec::with_capacity(n_eps);
        let mut nodes = Vec::with_capacity(n_eps);
        for j in 0..n_eps {
            let eps = -(-(j as f64) * dxi).exp_m1();
            let eps = if j == n_eps - 1 { eps_max } else { eps };
            solver.full_film_unit_fields(eps * c, &mut pc, &mut pd, &mut dpc, &mut dpd)?;
            let fixed = solver.fixed_mask();
            let (wc, ws) = (&solver.mesh().wc, &solver.mesh().ws);
            let mut entries: Vec<(f64, [f64; 8])> = Vec::with_capacity(n);
            for i in 0..n {
                if fixed[i] {
                    continue;
                }
                let (a, b, da, db) = (pc[i], pd[i], dpc[i] * c, dpd[i] * c);
                let v = [
                    a * wc[i],
                    a * ws[i],
                    b * wc[i],
                    b * ws[i],
                    da * wc[i],
                    da * ws[i],
                    db * wc[i],
                    db * ws[i],
                ];
                entries.push((b.atan2(a), v));
            }
            entries.sort_by(|x, y| x.0.total_cmp(&y.0));
            let mut prefix = Vec::with_capacity(entries.len() + 1);
            let mut acc = [0.0; 8];
            prefix.push(acc);
            for (_, v) in &entries {
                for k in 0..8 {
                    acc[k] += v[k];
                }
                prefix.push(acc);
            }
            let alpha = if clamp { entries.iter().map(|e| e.0).collect() } else { Vec::new() };
            if !clamp {
                prefix = Vec::new();
            }
            nodes.push(EpsNode { alpha, prefix, total: acc });
            eps_v.push(eps);
        }
        Ok(Self { clamp, eps_max, dxi, eps: eps_v, nodes })
    }

    /// Number of ε nodes.
    pub fn n_eps(&self) -> usize {
        self.eps.len()
    }

    /// Upper end of the table.
    pub fn eps_max(&self) -> f64 {
        self.eps_max
    }

    /// Arc sum over uncavitated nodes for direction `psi` (`lo = ψ − π/2` wrapped into `[−π, π)`).
    #[inline]
    fn arc(&self, j: usize, lo: f64, hi: f64) -> [f64; 8] {
        let nd = &self.nodes[j];
        if !self.clamp {
            return nd.total;
        }
        let il = nd.alpha.partition_point(|&a| a < lo);
        let ih = nd.alpha.partition_point(|&a| a < hi);
        let (pl, ph) = (&nd.prefix[il], &nd.prefix[ih]);
        let mut s = [0.0; 8];
        if lo < hi {
            for k in 0..8 {
                s[k] = ph[k] - pl[k];
            }
        } else {
            for k in 0..8 {
                s[k] = nd.total[k] - pl[k] + ph[k];
            }
        }
        s
    }

    /// Aligned-frame force and derivatives for `ε < ε_max` (checked by the caller), radial/tangential
    /// velocity (m/s), clearance `c` (m).
    pub(crate) fn eval(&self, eps: f64, v_r: f64, v_t: f64, c: f64) -> AlignedForce {
        let vmag = v_r.hypot(v_t);
        let (cp, sp) = if vmag > 0.0 { (v_r / vmag, v_t / vmag) } else { (1.0, 0.0) };
        let (lo, hi) = if self.clamp {
            let psi = sp.atan2(cp);
            let mut lo = psi - 0.5 * PI;
            if lo < -PI {
                lo += 2.0 * PI;
            }
            let mut hi = psi + 0.5 * PI;
            if hi >= PI {
                hi -= 2.0 * PI;
            }
            (lo, hi)
        } else {
            (0.0, 0.0)
        };
        let xi = -(-eps).ln_1p();
        let n = self.eps.len();
        let j = ((xi / self.dxi) as usize).min(n - 2);
        let t = (xi - j as f64 * self.dxi) / self.dxi;
        // nodal data: f = g S, f_ξ = (g_ε S + g S')(1 − ε); same for g_ψ
        let mut f = [[0.0; 2]; 2];
        let mut fx = [[0.0; 2]; 2];
        let mut fp = [[0.0; 2]; 2];
        let mut fpx = [[0.0; 2]; 2];
        for (m, jj) in [j, j + 1].into_iter().enumerate() {
            let s = self.arc(jj, lo, hi);
            let e = self.eps[jj];
            let (w, dw) = weight(e);
            for k in 0..2 {
                let g = cp * s[k] + sp * s[2 + k];
                let ge = cp * s[4 + k] + sp * s[6 + k];
                let gp = -sp * s[k] + cp * s[2 + k];
                let gpe = -sp * s[4 + k] + cp * s[6 + k];
                f[m][k] = g * w;
                fx[m][k] = (ge * w + g * dw) * (1.0 - e);
                fp[m][k] = gp * w;
                fpx[m][k] = (gpe * w + gp * dw) * (1.0 - e);
            }
        }
        let (t2, t3) = (t * t, t * t * t);
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        let d00 = 6.0 * t2 - 6.0 * t;
        let d10 = 3.0 * t2 - 4.0 * t + 1.0;
        let d01 = -6.0 * t2 + 6.0 * t;
        let d11 = 3.0 * t2 - 2.0 * t;
        let h = self.dxi;
        let (w, dw) = weight(eps);
        let mut out = AlignedForce { g: [0.0; 2], g_e: [0.0; 2], g_vr: [0.0; 2], g_vt: [0.0; 2] };
        for k in 0..2 {
            let fv = h00 * f[0][k] + h10 * h * fx[0][k] + h01 * f[1][k] + h11 * h * fx[1][k];
            let fd = (d00 * f[0][k] + d10 * h * fx[0][k] + d01 * f[1][k] + d11 * h * fx[1][k]) / h;
            let fpv = h00 * fp[0][k] + h10 * h * fpx[0][k] + h01 * fp[1][k] + h11 * h * fpx[1][k];
            let g = fv / w;
            let ge = (fd / (1.0 - eps) - g * dw) / w;
            let gp = fpv / w;
            out.g[k] = vmag * g;
            out.g_e[k] = vmag * ge / c;
            out.g_vr[k] = cp * g - sp * gp;
            out.g_vt[k] = sp * g + cp * gp;
        }
        out
    }
}
