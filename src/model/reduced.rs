//! The reduced 8-DOF / 16-state dimensionless model (seed Eqs. (16)–(23)) with the errata of docs/model.md.
//!
//! State order (seed Eq. (23)): X1, X1', Y1, Y1', X2, X2', Y2, Y2', X4, X4', Y4, Y4', Xr1, Xr1', Xr2, Xr2',
//! displacements scaled by b1 and time τ = ωn t with ωn = sqrt(k_o1/M12).
//!
//! Derivation (corrected, from the dimensional Eqs. (3)–(11), (16)–(17)): with the mesh forces
//! `Fm_s = k_ms(t) f(x_rs) + c_ms x_rs'` (Eq. (12)) and `g_s = Fm_s/(b1 ωn²)`,
//!
//! ```text
//! X1''  = −c1 X1' − k1 X1 − g1 sin α1/m1 + Fx1/coe1                   (Eq. 3 / row 1 of Eq. 21)
//! X2''  = −c3 X2' − k3 X2 + (g1 sin α1 − g2 sin α2)/m23 + Fx2/coe2     (Eq. 6, coe2 = m23 b1 ωn²: erratum 3)
//! X4''  = −c6 X4' − k6 X4 + g2 sin α2/m4                               (Eq. 9)
//! Xr1'' = (X1''−X2'') sin α1 + (Y1''−Y2'') cos α1 + τ1 − f3 g1 + f5 g2 − E1''
//! Xr2'' = (X2''−X4'') sin α2 + (Y2''−Y4'') cos α2 + τ2 + f5 g1 − f4 g2 − E2''
//! ```
//!
//! with f3 = Rb1²/I1 + Rb2²/I23, f4 = Rb3²/I23 + Rb4²/I4, f5 = Rb2 Rb3/I23 (erratum 1: the seed prints the
//! differences and the opposite sign of the f5 coupling, from the sign error of its Eq. (8)),
//! τ1 = T1 Rb1/(I1 b1 ωn²), τ2 = T2 Rb4/(I4 b1 ωn²) and E_s = e_s/b1, whose second derivative enters with a
//! minus sign (erratum 4: x_r = … − e). The stage-2 dead zone is ±b2/b1 (erratum 2).

use super::params::{Equations, GearParams};
use super::support::{Journal, SupportForce};
use crate::integrate::{EvalError, Jacobian, OdeSystem};

/// Number of states of the reduced model.
pub const DIM: usize = 16;
/// Names of the 16 states in physical units, in seed Eq. (23) order.
pub const STATE_NAMES: [&str; DIM] = [
    "x1_m", "vx1_m_s", "y1_m", "vy1_m_s", "x2_m", "vx2_m_s", "y2_m", "vy2_m_s", "x4_m", "vx4_m_s", "y4_m",
    "vy4_m_s", "xr1_m", "vxr1_m_s", "xr2_m", "vxr2_m_s",
];
/// Indices of the displacement states (X1, Y1, X2, Y2, X4, Y4, Xr1, Xr2).
pub const POSITIONS: [usize; 8] = [0, 2, 4, 6, 8, 10, 12, 14];
const XR1: usize = 12;
const XR2: usize = 14;

/// Backlash dead-zone function f(X) with threshold β (seed Eq. (20), β = 1 for stage 1 and b2/b1 for stage 2)
/// and its derivative.
#[inline]
pub fn backlash(x: f64, beta: f64) -> (f64, f64) {
    if x >= beta {
        (x - beta, 1.0)
    } else if x <= -beta {
        (x + beta, 1.0)
    } else {
        (0.0, 0.0)
    }
}

/// Dimensionless coefficients of the reduced model.
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficients {
    /// ωn (rad/s).
    pub omega_n: f64,
    /// Length scale b1 (m).
    pub b1: f64,
    /// sin α, cos α of both stages.
    pub sin_a: [f64; 2],
    #[allow(missing_docs)]
    pub cos_a: [f64; 2],
    /// Support stiffness/damping per unit mass: (k, c) for gear 1, the intermediate shaft, gear 4.
    pub k_sup: [f64; 3],
    #[allow(missing_docs)]
    pub c_sup: [f64; 3],
    /// 1/m1, 1/m23, 1/m4 (1/kg).
    pub inv_m: [f64; 3],
    /// Mean mesh stiffness / ωn² (kg).
    pub kappa0: [f64; 2],
    /// TVMS harmonics (amplitude/ωn², phase).
    pub kappa_h: [Vec<(f64, f64)>; 2],
    /// STE harmonics (amplitude/b1, phase).
    pub ste_h: [Vec<(f64, f64)>; 2],
    /// Mesh damping / ωn (kg).
    pub zeta: [f64; 2],
    /// Dead-zone thresholds [1, b2/b1].
    pub beta: [f64; 2],
    /// f3, f4, f5 (1/kg) and the sign σ of the f5 coupling (+1 corrected, −1 as printed).
    pub f3: f64,
    #[allow(missing_docs)]
    pub f4: f64,
    #[allow(missing_docs)]
    pub f5: f64,
    #[allow(missing_docs)]
    pub sigma: f64,
    /// Torque terms τ1, τ2.
    pub tau_t: [f64; 2],
    /// Dimensionless mesh frequencies w_s = ω_ms/ωn.
    pub w: [f64; 2],
    /// Mesh damping active inside the backlash.
    pub damping_in_backlash: bool,
    /// System period in τ.
    pub period: f64,
    /// Mesh periods per system period of each stage: z2/gcd(z2, z3) and z3/gcd(z2, z3).
    pub multiple: [u32; 2],
}

impl Coefficients {
    /// Coefficients for `p` at input speed `speed_rpm`.
    pub fn new(p: &GearParams, speed_rpm: f64) -> Self {
        let wn = p.omega_n_rad_s();
        let wn2 = wn * wn;
        let b1 = p.half_backlash_m[0];
        let rb = p.base_radii_m();
        let [i1, _, _, i4] = p.inertia_kg_m2;
        let i23 = p.i23();
        let m = [p.mass_kg[0], p.m23(), p.mass_kg[3]];
        let ks = [p.cage_stiffness_n_m[0], p.cage_stiffness_n_m[1], p.gear4_stiffness_n_m];
        let cs = [p.cage_damping_n_s_m[0], p.cage_damping_n_s_m[1], p.gear4_damping_n_s_m];
        let (f3, f4, sigma) = match p.equations {
            Equations::Corrected => {
                (rb[0] * rb[0] / i1 + rb[1] * rb[1] / i23, rb[2] * rb[2] / i23 + rb[3] * rb[3] / i4, 1.0)
            }
            // Seed Eq. (21) as printed: f3 = Rb1²/I1 − Rb2²/I23, f4 = Rb4²/I4 − Rb3²/I23, "+ f5(…)" in rows 7–8.
            Equations::AsPrinted => {
                (rb[0] * rb[0] / i1 - rb[1] * rb[1] / i23, rb[3] * rb[3] / i4 - rb[2] * rb[2] / i23, -1.0)
            }
        };
        let wm = p.mesh_frequencies_rad_s(speed_rpm);
        let harm = |h: &super::params::Harmonics, scale: f64| -> Vec<(f64, f64)> {
            h.amplitudes.iter().zip(&h.phases_rad).map(|(a, ph)| (a * scale, *ph)).collect()
        };
        Self {
            omega_n: wn,
            b1,
            sin_a: p.pressure_angle_rad.map(f64::sin),
            cos_a: p.pressure_angle_rad.map(f64::cos),
            k_sup: [0, 1, 2].map(|i| ks[i] / (m[i] * wn2)),
            c_sup: [0, 1, 2].map(|i| cs[i] / (m[i] * wn)),
            inv_m: m.map(|x| 1.0 / x),
            kappa0: p.mean_stiffness_n_m.map(|k| k / wn2),
            kappa_h: [harm(&p.stiffness_harmonics[0], 1.0 / wn2), harm(&p.stiffness_harmonics[1], 1.0 / wn2)],
            ste_h: [harm(&p.ste_harmonics[0], 1.0 / b1), harm(&p.ste_harmonics[1], 1.0 / b1)],
            zeta: p.mesh_damping_n_s_m.map(|c| c / wn),
            beta: [1.0, p.half_backlash_m[1] / b1],
            f3,
            f4,
            f5: rb[1] * rb[2] / i23,
            sigma,
            tau_t: [
                p.input_torque_n_m * rb[0] / (i1 * b1 * wn2),
                p.output_torque_n_m * rb[3] / (i4 * b1 * wn2),
            ],
            w: wm.map(|w| w / wn),
            damping_in_backlash: p.damping_in_backlash,
            period: p.system_period_s(speed_rpm) * wn,
            multiple: {
                let n1 = p.mesh_periods_per_system_period();
                [n1, n1 * p.teeth[2] / p.teeth[1]]
            },
        }
    }

    /// Mesh stiffness κ_s(τ) = k_ms/ωn² and the STE terms (E_s, E_s', E_s'') of both stages at τ.
    #[inline]
    pub fn excitation(&self, tau: f64) -> Excitation {
        let mut ex = Excitation::default();
        // Both mesh phases are integer multiples of the system phase θ0 = 2πτ/T (ω_m1 = (z2/g) 2π/T,
        // ω_m2 = (z3/g) 2π/T, docs/model.md, correction 5): one sin_cos of θ0 and angle additions give both.
        let (s0, c0) = super::trig::sin_cos_turns(tau / self.period);
        for s in 0..2 {
            let m = self.multiple[s];
            let (s1, c1) = if m <= 16 {
                let (mut a, mut b) = (s0, c0);
                for _ in 1..m {
                    (a, b) = (a * c0 + b * s0, b * c0 - a * s0);
                }
                (a, b)
            } else {
                (self.w[s] * tau).sin_cos()
            };
            // sin(jθ), cos(jθ) by the angle-addition recurrence: one sin_cos per stage and call.
            let (mut sj, mut cj) = (s1, c1);
            let n = self.kappa_h[s].len().max(self.ste_h[s].len());
            let mut kappa = self.kappa0[s];
            let (mut e, mut ed, mut edd) = (0.0, 0.0, 0.0);
            for j in 0..n {
                let jf = (j + 1) as f64;
                if let Some(&(a, ph)) = self.kappa_h[s].get(j) {
                    kappa += a * if ph == 0.0 { sj } else { sj * ph.cos() + cj * ph.sin() };
                }
                if let Some(&(a, ph)) = self.ste_h[s].get(j) {
                    let (sv, cv) = if ph == 0.0 {
                        (sj, cj)
                    } else {
                        (sj * ph.cos() + cj * ph.sin(), cj * ph.cos() - sj * ph.sin())
                    };
                    let wj = jf * self.w[s];
                    e += a * sv;
                    ed += a * wj * cv;
                    edd -= a * wj * wj * sv;
                }
                let (sn, cn) = (sj * c1 + cj * s1, cj * c1 - sj * s1);
                sj = sn;
                cj = cn;
            }
            ex.kappa[s] = kappa;
            ex.ste[s] = [e, ed, edd];
        }
        ex
    }
}

impl Coefficients {
    /// Convert a dimensionless state to SI (positions ×b1, velocities ×b1 ωn).
    pub fn to_physical(&self, y: &[f64]) -> [f64; DIM] {
        let mut out = [0.0; DIM];
        for i in 0..DIM {
            out[i] = y[i] * if i % 2 == 0 { self.b1 } else { self.b1 * self.omega_n };
        }
        out
    }

    /// Mesh forces, deflections and contact state at (τ, y).
    pub fn mesh_state(&self, tau: f64, y: &[f64]) -> MeshState {
        let ex = self.excitation(tau);
        let wn2b = self.omega_n * self.omega_n * self.b1;
        let mut out = MeshState {
            force_n: [0.0; 2],
            deflection_m: [0.0; 2],
            separated: [false; 2],
            back_side: [false; 2],
        };
        for (s, idx) in [XR1, XR2].into_iter().enumerate() {
            let (f, df) = backlash(y[idx], self.beta[s]);
            let gate = if self.damping_in_backlash { 1.0 } else { df };
            out.force_n[s] = (ex.kappa[s] * f + self.zeta[s] * gate * y[idx + 1]) * wn2b;
            out.deflection_m[s] = y[idx] * self.b1;
            out.separated[s] = df == 0.0;
            out.back_side[s] = y[idx] <= -self.beta[s];
        }
        out
    }
}

/// Mesh excitation at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Excitation {
    /// κ_s = k_ms(τ)/ωn² (kg).
    pub kappa: [f64; 2],
    /// (E_s, dE_s/dτ, d²E_s/dτ²) with E_s = e_s/b1.
    pub ste: [[f64; 3]; 2],
}

/// The gear–rotor system as an ODE in τ: [`OdeSystem`] + analytic [`Jacobian`].
#[derive(Debug, Clone)]
pub struct GearRotor {
    /// Coefficients.
    pub c: Coefficients,
    dampers: [Option<Box<dyn SupportForce>>; 2],
    cache_tau: f64,
    cache: Excitation,
}

/// Mesh quantities at one instant, for summaries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshState {
    /// Dynamic mesh force F_ms of each stage (N).
    pub force_n: [f64; 2],
    /// Relative mesh displacement x_rs (m).
    pub deflection_m: [f64; 2],
    /// Teeth separated (|x_rs| < b_s).
    pub separated: [bool; 2],
    /// Back-side contact (x_rs ≤ −b_s).
    pub back_side: [bool; 2],
}

impl GearRotor {
    /// The model at input speed `speed_rpm` with dampers at gear 1 and at the intermediate shaft
    /// (`None` = no film force; the squirrel cages remain).
    pub fn new(p: &GearParams, speed_rpm: f64, dampers: [Option<Box<dyn SupportForce>>; 2]) -> Self {
        Self {
            c: Coefficients::new(p, speed_rpm),
            dampers,
            cache_tau: f64::NAN,
            cache: Excitation::default(),
        }
    }

    /// System period in τ.
    pub fn period(&self) -> f64 {
        self.c.period
    }

    /// Convert a dimensionless state to SI (positions ×b1, velocities ×b1 ωn).
    pub fn to_physical(&self, y: &[f64]) -> [f64; DIM] {
        self.c.to_physical(y)
    }

    /// Convert an SI state to dimensionless.
    pub fn from_physical(&self, x: &[f64]) -> [f64; DIM] {
        let mut out = [0.0; DIM];
        for i in 0..DIM {
            out[i] = x[i] / if i % 2 == 0 { self.c.b1 } else { self.c.b1 * self.c.omega_n };
        }
        out
    }

    /// Static equilibrium under T1 with the mean stiffness and no STE (teeth in drive-side contact):
    /// Fm1 = T1/Rb1, Fm2 = Fm1 Rb2/Rb3, lateral deflections F/k.
    pub fn static_state(&self) -> [f64; DIM] {
        let c = &self.c;
        // At rest the lateral accelerations vanish, so the Xr rows reduce to
        // τ1 − f3 g1 + σ f5 g2 = 0 and τ2 + σ f5 g1 − f4 g2 = 0 (with a balanced T2: g1 = T1/(Rb1 b1 ωn²)).
        let g1 = (c.tau_t[0] + c.sigma * c.f5 * c.tau_t[1] / c.f4) / (c.f3 - c.f5 * c.f5 / c.f4);
        let g2 = (c.tau_t[1] + c.sigma * c.f5 * g1) / c.f4;
        let mut y = [0.0; DIM];
        y[0] = -g1 * c.sin_a[0] * c.inv_m[0] / c.k_sup[0];
        y[2] = -g1 * c.cos_a[0] * c.inv_m[0] / c.k_sup[0];
        y[4] = (g1 * c.sin_a[0] - g2 * c.sin_a[1]) * c.inv_m[1] / c.k_sup[1];
        y[6] = (g1 * c.cos_a[0] - g2 * c.cos_a[1]) * c.inv_m[1] / c.k_sup[1];
        y[8] = g2 * c.sin_a[1] * c.inv_m[2] / c.k_sup[2];
        y[10] = g2 * c.cos_a[1] * c.inv_m[2] / c.k_sup[2];
        y[XR1] = c.beta[0] + g1 / c.kappa0[0];
        y[XR2] = c.beta[1] + g2 / c.kappa0[1];
        y
    }

    /// Mesh quantities at (τ, y).
    pub fn mesh_state(&self, tau: f64, y: &[f64]) -> MeshState {
        self.c.mesh_state(tau, y)
    }

    #[inline(always)]
    fn excitation(&mut self, tau: f64) -> Excitation {
        // RK4 evaluates twice at t + h/2 and the end slope doubles as the next first stage: cache by τ.
        if tau != self.cache_tau {
            self.cache = self.c.excitation(tau);
            self.cache_tau = tau;
        }
        self.cache
    }

    /// Dimensionless film forces on journal k (gear 1 for k = 0, intermediate shaft for k = 1), scaled by
    /// coe_k = m_k b1 ωn² (seed Eq. (21); coe2 uses m23, erratum 3), and optionally their derivatives with
    /// respect to (X, Y, X', Y') of that journal.
    fn film(
        &mut self,
        k: usize,
        tau: f64,
        y: &[f64],
        with_jac: bool,
    ) -> Result<([f64; 2], [[f64; 4]; 2]), EvalError> {
        let c = &self.c;
        let Some(d) = self.dampers[k].as_mut() else {
            return Ok(([0.0; 2], [[0.0; 4]; 2]));
        };
        let base = 4 * k; // X1 at 0, X2 at 4
        let (lb, vb) = (c.b1, c.b1 * c.omega_n);
        let j = Journal {
            x_m: y[base] * lb,
            y_m: y[base + 2] * lb,
            vx_m_s: y[base + 1] * vb,
            vy_m_s: y[base + 3] * vb,
        };
        let v = d.evaluate(&j, with_jac).map_err(|e| EvalError {
            t: tau,
            kind: e.kind(),
            message: format!("damper {} at t = {:.6e} s: {e}", k + 1, tau / c.omega_n),
        })?;
        let inv_coe = c.inv_m[k] / (c.b1 * c.omega_n * c.omega_n);
        let f = [v.force_n[0] * inv_coe, v.force_n[1] * inv_coe];
        let mut jac = [[0.0; 4]; 2];
        if with_jac {
            for i in 0..2 {
                // ∂(F/coe)/∂X = ∂F/∂x · b1/coe, ∂(F/coe)/∂X' = ∂F/∂ẋ · b1 ωn/coe.
                jac[i] = [
                    v.jac[i][0] * lb * inv_coe,
                    v.jac[i][1] * lb * inv_coe,
                    v.jac[i][2] * vb * inv_coe,
                    v.jac[i][3] * vb * inv_coe,
                ];
            }
        }
        Ok((f, jac))
    }

    /// The right-hand side and, if `jac` is given, the Jacobian (row-major 16×16).
    fn eval(
        &mut self,
        tau: f64,
        y: &[f64],
        dy: &mut [f64],
        jac: Option<&mut [f64]>,
    ) -> Result<(), EvalError> {
        let with_jac = jac.is_some();
        let ex = self.excitation(tau);
        let (mut f1, mut fj1) = ([0.0; 2], [[0.0; 4]; 2]);
        let (mut f2, mut fj2) = ([0.0; 2], [[0.0; 4]; 2]);
        if self.dampers[0].is_some() {
            (f1, fj1) = self.film(0, tau, y, with_jac)?;
        }
        if self.dampers[1].is_some() {
            (f2, fj2) = self.film(1, tau, y, with_jac)?;
        }
        let c = &self.c;
        let (s1, c1, s2, c2) = (c.sin_a[0], c.cos_a[0], c.sin_a[1], c.cos_a[1]);
        let (fx1, dfx1) = backlash(y[XR1], c.beta[0]);
        let (fx2, dfx2) = backlash(y[XR2], c.beta[1]);
        let gate1 = if c.damping_in_backlash { 1.0 } else { dfx1 };
        let gate2 = if c.damping_in_backlash { 1.0 } else { dfx2 };
        let g1 = ex.kappa[0] * fx1 + c.zeta[0] * gate1 * y[XR1 + 1];
        let g2 = ex.kappa[1] * fx2 + c.zeta[1] * gate2 * y[XR2 + 1];
        let [im1, im23, im4] = c.inv_m;
        let ax1 = -c.c_sup[0] * y[1] - c.k_sup[0] * y[0] - g1 * s1 * im1 + f1[0];
        let ay1 = -c.c_sup[0] * y[3] - c.k_sup[0] * y[2] - g1 * c1 * im1 + f1[1];
        let ax2 = -c.c_sup[1] * y[5] - c.k_sup[1] * y[4] + (g1 * s1 - g2 * s2) * im23 + f2[0];
        let ay2 = -c.c_sup[1] * y[7] - c.k_sup[1] * y[6] + (g1 * c1 - g2 * c2) * im23 + f2[1];
        let ax4 = -c.c_sup[2] * y[9] - c.k_sup[2] * y[8] + g2 * s2 * im4;
        let ay4 = -c.c_sup[2] * y[11] - c.k_sup[2] * y[10] + g2 * c2 * im4;
        let ar1 =
            (ax1 - ax2) * s1 + (ay1 - ay2) * c1 + c.tau_t[0] - c.f3 * g1 + c.sigma * c.f5 * g2 - ex.ste[0][2];
        let ar2 =
            (ax2 - ax4) * s2 + (ay2 - ay4) * c2 + c.tau_t[1] + c.sigma * c.f5 * g1 - c.f4 * g2 - ex.ste[1][2];
        let acc = [ax1, ay1, ax2, ay2, ax4, ay4, ar1, ar2];
        for (i, a) in acc.into_iter().enumerate() {
            dy[2 * i] = y[2 * i + 1];
            dy[2 * i + 1] = a;
        }
        let Some(jac) = jac else { return Ok(()) };
        // Rows of ∂(acceleration)/∂y, assembled like the accelerations themselves.
        let mut dg1 = [0.0; DIM];
        dg1[XR1] = ex.kappa[0] * dfx1;
        dg1[XR1 + 1] = c.zeta[0] * gate1;
        let mut dg2 = [0.0; DIM];
        dg2[XR2] = ex.kappa[1] * dfx2;
        dg2[XR2 + 1] = c.zeta[1] * gate2;
        let support = |pos: usize, k: usize| {
            let mut r = [0.0; DIM];
            r[pos] = -c.k_sup[k];
            r[pos + 1] = -c.c_sup[k];
            r
        };
        let film = |r: &mut [f64; DIM], base: usize, fj: &[f64; 4]| {
            // journal variables (X, Y, X', Y') at base, base + 2, base + 1, base + 3
            r[base] += fj[0];
            r[base + 2] += fj[1];
            r[base + 1] += fj[2];
            r[base + 3] += fj[3];
        };
        let mut rx1 = support(0, 0);
        let mut ry1 = support(2, 0);
        let mut rx2 = support(4, 1);
        let mut ry2 = support(6, 1);
        let mut rx4 = support(8, 2);
        let mut ry4 = support(10, 2);
        film(&mut rx1, 0, &fj1[0]);
        film(&mut ry1, 0, &fj1[1]);
        film(&mut rx2, 4, &fj2[0]);
        film(&mut ry2, 4, &fj2[1]);
        let mut rr1 = [0.0; DIM];
        let mut rr2 = [0.0; DIM];
        for j in 0..DIM {
            rx1[j] -= dg1[j] * s1 * im1;
            ry1[j] -= dg1[j] * c1 * im1;
            rx2[j] += (dg1[j] * s1 - dg2[j] * s2) * im23;
            ry2[j] += (dg1[j] * c1 - dg2[j] * c2) * im23;
            rx4[j] += dg2[j] * s2 * im4;
            ry4[j] += dg2[j] * c2 * im4;
        }
        for j in 0..DIM {
            rr1[j] =
                (rx1[j] - rx2[j]) * s1 + (ry1[j] - ry2[j]) * c1 - c.f3 * dg1[j] + c.sigma * c.f5 * dg2[j];
            rr2[j] =
                (rx2[j] - rx4[j]) * s2 + (ry2[j] - ry4[j]) * c2 + c.sigma * c.f5 * dg1[j] - c.f4 * dg2[j];
        }
        jac.fill(0.0);
        for (i, row) in [rx1, ry1, rx2, ry2, rx4, ry4, rr1, rr2].iter().enumerate() {
            jac[(2 * i) * DIM + 2 * i + 1] = 1.0;
            jac[(2 * i + 1) * DIM..(2 * i + 2) * DIM].copy_from_slice(row);
        }
        Ok(())
    }
}

impl OdeSystem for GearRotor {
    fn dim(&self) -> usize {
        DIM
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), EvalError> {
        self.eval(t, y, dydt, None)
    }
}

impl Jacobian for GearRotor {
    fn jacobian(&mut self, t: f64, y: &[f64], jac: &mut [f64]) -> Result<(), EvalError> {
        let mut dy = [0.0; DIM];
        self.eval(t, y, &mut dy, Some(jac))
    }

    /// One evaluation shares the excitation and film evaluations between f and J.
    fn rhs_and_jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), EvalError> {
        self.eval(t, y, dydt, Some(jac))
    }
}
