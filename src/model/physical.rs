//! Independent 9-DOF physical-coordinate form of the transmission (seed Eqs. (3)–(17), SI units), used as a
//! test oracle for the reduced model.
//!
//! Coordinates q = (x1, y1, θ1, x2, y2, θ2, x4, y4, θ4) (seed Eq. (2)); state = (q, q'), time in s.
//! The intermediate-shaft torque balance uses the corrected sign `I23 θ2'' = Fm1 Rb2 − Fm2 Rb3`
//! (docs/model.md, correction 1) or the seed's printed Eq. (8) when `equations = as_printed`.

use super::params::{Equations, GearParams, Harmonics};
use super::reduced::backlash;
use super::support::{Journal, SupportForce};
use crate::integrate::{EvalError, OdeSystem};

/// Number of states of the physical model.
pub const DIM9: usize = 18;

/// The 9-DOF model in SI.
#[derive(Debug, Clone)]
pub struct PhysicalModel {
    p: GearParams,
    rb: [f64; 4],
    wm: [f64; 2],
    dampers: [Option<Box<dyn SupportForce>>; 2],
}

fn series(h: &Harmonics, w: f64, t: f64) -> (f64, f64) {
    // value and time derivative of Σ a_j sin(j w t + φ_j)
    let mut v = 0.0;
    let mut d = 0.0;
    for (j, (a, ph)) in h.amplitudes.iter().zip(&h.phases_rad).enumerate() {
        let wj = (j + 1) as f64 * w;
        v += a * (wj * t + ph).sin();
        d += a * wj * (wj * t + ph).cos();
    }
    (v, d)
}

impl PhysicalModel {
    /// The model at `speed_rpm`.
    pub fn new(p: &GearParams, speed_rpm: f64, dampers: [Option<Box<dyn SupportForce>>; 2]) -> Self {
        Self { p: p.clone(), rb: p.base_radii_m(), wm: p.mesh_frequencies_rad_s(speed_rpm), dampers }
    }

    /// STE e_s(t) and e_s'(t) (seed Eq. (15)).
    pub fn ste(&self, s: usize, t: f64) -> (f64, f64) {
        series(&self.p.ste_harmonics[s], self.wm[s], t)
    }

    /// Relative mesh displacements and velocities (x_r1, x_r1', x_r2, x_r2') at time t (seed Eqs. (16)–(17)).
    pub fn mesh_coordinates(&self, t: f64, y: &[f64]) -> [f64; 4] {
        let (q, v) = y.split_at(9);
        let [a1, a2] = self.p.pressure_angle_rad;
        let rb = self.rb;
        let (e1, de1) = self.ste(0, t);
        let (e2, de2) = self.ste(1, t);
        let xr1 = (q[0] - q[3]) * a1.sin() + (q[1] - q[4]) * a1.cos() + rb[0] * q[2] - rb[1] * q[5] - e1;
        let vr1 = (v[0] - v[3]) * a1.sin() + (v[1] - v[4]) * a1.cos() + rb[0] * v[2] - rb[1] * v[5] - de1;
        let xr2 = (q[3] - q[6]) * a2.sin() + (q[4] - q[7]) * a2.cos() + rb[2] * q[5] - rb[3] * q[8] - e2;
        let vr2 = (v[3] - v[6]) * a2.sin() + (v[4] - v[7]) * a2.cos() + rb[2] * v[5] - rb[3] * v[8] - de2;
        [xr1, vr1, xr2, vr2]
    }

    /// The reduced state in SI (x1, ẋ1, …, x_r2, ẋ_r2) corresponding to a 9-DOF state at time t.
    pub fn reduced_si(&self, t: f64, y: &[f64]) -> [f64; 16] {
        let m = self.mesh_coordinates(t, y);
        let (q, v) = y.split_at(9);
        [q[0], v[0], q[1], v[1], q[3], v[3], q[4], v[4], q[6], v[6], q[7], v[7], m[0], m[1], m[2], m[3]]
    }

    /// A 9-DOF state at time t that maps onto the reduced SI state `r` (θ2 = θ2' = 0 fixes the free
    /// rigid-body rotation, which the reduced model does not have).
    pub fn from_reduced_si(&self, t: f64, r: &[f64; 16]) -> [f64; DIM9] {
        let [a1, a2] = self.p.pressure_angle_rad;
        let rb = self.rb;
        let (e1, de1) = self.ste(0, t);
        let (e2, de2) = self.ste(1, t);
        let lat1 = (r[0] - r[4]) * a1.sin() + (r[2] - r[6]) * a1.cos();
        let dlat1 = (r[1] - r[5]) * a1.sin() + (r[3] - r[7]) * a1.cos();
        let lat2 = (r[4] - r[8]) * a2.sin() + (r[6] - r[10]) * a2.cos();
        let dlat2 = (r[5] - r[9]) * a2.sin() + (r[7] - r[11]) * a2.cos();
        let th1 = (r[12] - lat1 + e1) / rb[0];
        let dth1 = (r[13] - dlat1 + de1) / rb[0];
        let th4 = -(r[14] - lat2 + e2) / rb[3];
        let dth4 = -(r[15] - dlat2 + de2) / rb[3];
        [
            r[0], r[2], th1, r[4], r[6], 0.0, r[8], r[10], th4, r[1], r[3], dth1, r[5], r[7], 0.0, r[9],
            r[11], dth4,
        ]
    }

    fn mesh_force(&self, s: usize, t: f64, xr: f64, vr: f64) -> f64 {
        let p = &self.p;
        let (dk, _) = series(&p.stiffness_harmonics[s], self.wm[s], t);
        let k = p.mean_stiffness_n_m[s] + dk;
        let (f, df) = backlash(xr, p.half_backlash_m[s]);
        let gate = if p.damping_in_backlash { 1.0 } else { df };
        k * f + p.mesh_damping_n_s_m[s] * gate * vr // seed Eq. (12)
    }
}

impl OdeSystem for PhysicalModel {
    fn dim(&self) -> usize {
        DIM9
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), EvalError> {
        let m = self.mesh_coordinates(t, y);
        let fm1 = self.mesh_force(0, t, m[0], m[1]);
        let fm2 = self.mesh_force(1, t, m[2], m[3]);
        let p = &self.p;
        let (q, v) = y.split_at(9);
        let mut film = [[0.0; 2]; 2];
        for (k, base) in [(0usize, 0usize), (1, 3)] {
            if let Some(d) = self.dampers[k].as_mut() {
                let j = Journal { x_m: q[base], y_m: q[base + 1], vx_m_s: v[base], vy_m_s: v[base + 1] };
                film[k] = d
                    .evaluate(&j, false)
                    .map_err(|e| EvalError { t, kind: e.kind(), message: format!("damper {}: {e}", k + 1) })?
                    .force_n;
            }
        }
        let [a1, a2] = p.pressure_angle_rad;
        let (s1, c1, s2, c2) = (a1.sin(), a1.cos(), a2.sin(), a2.cos());
        let [m1, _, _, m4] = p.mass_kg;
        let m23 = p.m23();
        let [i1, _, _, i4] = p.inertia_kg_m2;
        let i23 = p.i23();
        let [ke1, ke2] = p.cage_stiffness_n_m;
        let [ce1, ce2] = p.cage_damping_n_s_m;
        let (kb4, cb4) = (p.gear4_stiffness_n_m, p.gear4_damping_n_s_m);
        let rb = self.rb;
        // Seed Eq. (8): the printed sign is the negative of the physical torque balance.
        let theta2_sign = match p.equations {
            Equations::Corrected => 1.0,
            Equations::AsPrinted => -1.0,
        };
        let acc = [
            (-ce1 * v[0] - ke1 * q[0] - fm1 * s1 + film[0][0]) / m1, // Eq. (3)
            (-ce1 * v[1] - ke1 * q[1] - fm1 * c1 + film[0][1]) / m1, // Eq. (4)
            (p.input_torque_n_m - fm1 * rb[0]) / i1,                 // Eq. (5)
            (-ce2 * v[3] - ke2 * q[3] + fm1 * s1 - fm2 * s2 + film[1][0]) / m23, // Eq. (6)
            (-ce2 * v[4] - ke2 * q[4] + fm1 * c1 - fm2 * c2 + film[1][1]) / m23, // Eq. (7)
            theta2_sign * (fm1 * rb[1] - fm2 * rb[2]) / i23,         // Eq. (8), corrected
            (-cb4 * v[6] - kb4 * q[6] + fm2 * s2) / m4,              // Eq. (9)
            (-cb4 * v[7] - kb4 * q[7] + fm2 * c2) / m4,              // Eq. (10)
            (fm2 * rb[3] - p.output_torque_n_m) / i4,                // Eq. (11)
        ];
        dy[..9].copy_from_slice(v);
        dy[9..].copy_from_slice(&acc);
        Ok(())
    }
}

/// Mass and stiffness matrices of the 9-DOF model linearised with the mean mesh stiffness, teeth in contact
/// and no dampers: K = diag(supports) + k_o1 a1 a1ᵀ + k_o2 a2 a2ᵀ, with a_s the line-of-action vectors of
/// seed Eqs. (16)–(17) (corrected signs).
pub fn mass_stiffness(p: &GearParams) -> ([f64; 9], [[f64; 9]; 9]) {
    let rb = p.base_radii_m();
    let [a1, a2] = p.pressure_angle_rad;
    let mass = [
        p.mass_kg[0],
        p.mass_kg[0],
        p.inertia_kg_m2[0],
        p.m23(),
        p.m23(),
        p.i23(),
        p.mass_kg[3],
        p.mass_kg[3],
        p.inertia_kg_m2[3],
    ];
    let v1 = [a1.sin(), a1.cos(), rb[0], -a1.sin(), -a1.cos(), -rb[1], 0.0, 0.0, 0.0];
    let v2 = [0.0, 0.0, 0.0, a2.sin(), a2.cos(), rb[2], -a2.sin(), -a2.cos(), -rb[3]];
    let mut k = [[0.0; 9]; 9];
    let diag = [
        p.cage_stiffness_n_m[0],
        p.cage_stiffness_n_m[0],
        0.0,
        p.cage_stiffness_n_m[1],
        p.cage_stiffness_n_m[1],
        0.0,
        p.gear4_stiffness_n_m,
        p.gear4_stiffness_n_m,
        0.0,
    ];
    for i in 0..9 {
        k[i][i] = diag[i];
        for j in 0..9 {
            k[i][j] += p.mean_stiffness_n_m[0] * v1[i] * v1[j] + p.mean_stiffness_n_m[1] * v2[i] * v2[j];
        }
    }
    (mass, k)
}
