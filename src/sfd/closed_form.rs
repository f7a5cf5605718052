//! Closed-form squeeze-film forces used as references (docs/sfd.md, "Validation").
//!
//! Conventions of the seed: θ from the maximum film, `h = c(1 + ε cos θ)`,
//! `∂h/∂t = c(ε̇ cos θ + ε φ̇ sin θ)`; radial/tangential force on the journal
//! `F_r = R∬ p cos θ dθ dz`, `F_t = R∬ p sin θ dθ dz`.
//!
//! * Short bearing (Ocvirk; San Andrés, *Squeeze Film Dampers*, Notes 13, Eqs. 13.15–13.20):
//!   `F_r = −(μRL³/c²)[ε̇ J₃⁰² + εφ̇ J₃¹¹]`, `F_t = −(μRL³/c²)[ε̇ J₃¹¹ + εφ̇ J₃²⁰]`, with Booker's integrals
//!   `J_n^{ij} = ∫ sinⁱθ cosʲθ / (1 + ε cos θ)ⁿ dθ` (Booker, J. Lubr. Technol. 87 (1965) 534) over the
//!   film region (2π, or the π film `θ₁ = π − atan2(ε̇, εφ̇)`, `θ₂ = θ₁ + π`).
//! * Long bearing (Sommerfeld; San Andrés Notes 13): 2π-film and π-film circular-orbit formulas.
//! * Centred damping `C0 = (12πμR³L/c³)[1 − tanh(L/D)/(L/D)]` (open ends, 2π film; docs/sfd.md), half for
//!   the π film; its `L/D → 0` limit is `πμRL³/c³`.

use super::{Cavitation, EndCondition, SfdParams};
use std::f64::consts::PI;

/// Booker's integral `J_n^{ij}(ε) = ∫_{θ1}^{θ2} sinⁱθ cosʲθ (1 + ε cos θ)⁻ⁿ dθ` by composite 8-point
/// Gauss–Legendre on 512 panels (relative accuracy ≈ 1e-13 for ε ≤ 0.95).
pub fn booker_j(n: i32, i: i32, j: i32, eps: f64, theta1: f64, theta2: f64) -> f64 {
    const X: [f64; 4] =
        [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
    const W: [f64; 4] =
        [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];
    let panels = 512;
    let hp = (theta2 - theta1) / panels as f64;
    let f = |t: f64| {
        let (s, c) = t.sin_cos();
        s.powi(i) * c.powi(j) / (1.0 + eps * c).powi(n)
    };
    let mut sum = 0.0;
    for k in 0..panels {
        let mid = theta1 + (k as f64 + 0.5) * hp;
        for q in 0..4 {
            let d = 0.5 * hp * X[q];
            sum += W[q] * (f(mid - d) + f(mid + d));
        }
    }
    sum * 0.5 * hp
}

/// Short-bearing `(F_r, F_t)` (N) for `ε`, `ε̇` (1/s), `φ̇` (rad/s); `pi_film` selects the π film.
pub fn short_bearing_forces(p: &SfdParams, eps: f64, eps_dot: f64, phi_dot: f64, pi_film: bool) -> [f64; 2] {
    let (t1, t2) = if pi_film {
        let t1 = PI - eps_dot.atan2(eps * phi_dot);
        (t1, t1 + PI)
    } else {
        (0.0, 2.0 * PI)
    };
    let k = p.viscosity_pa_s * p.radius_m * p.length_m.powi(3) / p.clearance_m.powi(2);
    let j02 = booker_j(3, 0, 2, eps, t1, t2);
    let j11 = booker_j(3, 1, 1, eps, t1, t2);
    let j20 = booker_j(3, 2, 0, eps, t1, t2);
    let et = eps * phi_dot;
    [-k * (eps_dot * j02 + et * j11), -k * (eps_dot * j11 + et * j20)]
}

/// Short-bearing π-film circular centred orbit (`ε̇ = 0`), analytic (docs/sfd.md).
pub fn short_bearing_pi_circular(p: &SfdParams, eps: f64, phi_dot: f64) -> [f64; 2] {
    let k = p.viscosity_pa_s * p.radius_m * p.length_m.powi(3) / p.clearance_m.powi(2);
    let q = 1.0 - eps * eps;
    [-2.0 * k * eps * eps * phi_dot.abs() / (q * q), -PI * k * eps * phi_dot / (2.0 * q.powf(1.5))]
}

/// Short-bearing 2π-film circular orbit, analytic.
pub fn short_bearing_2pi_circular(p: &SfdParams, eps: f64, phi_dot: f64) -> [f64; 2] {
    let k = p.viscosity_pa_s * p.radius_m * p.length_m.powi(3) / p.clearance_m.powi(2);
    [0.0, -PI * k * eps * phi_dot / (1.0 - eps * eps).powf(1.5)]
}

/// Short-bearing 2π-film pure squeeze, analytic.
pub fn short_bearing_2pi_squeeze(p: &SfdParams, eps: f64, eps_dot: f64) -> [f64; 2] {
    let k = p.viscosity_pa_s * p.radius_m * p.length_m.powi(3) / p.clearance_m.powi(2);
    [-PI * k * (1.0 + 2.0 * eps * eps) * eps_dot / (1.0 - eps * eps).powf(2.5), 0.0]
}

/// Long-bearing 2π film `(F_r, F_t)` (N) for general `(ε̇, φ̇)` (linear superposition).
pub fn long_bearing_2pi(p: &SfdParams, eps: f64, eps_dot: f64, phi_dot: f64) -> [f64; 2] {
    let k = p.viscosity_pa_s * p.radius_m.powi(3) * p.length_m / p.clearance_m.powi(2);
    let q = 1.0 - eps * eps;
    [-12.0 * PI * k * eps_dot / q.powf(1.5), -24.0 * PI * k * eps * phi_dot / ((2.0 + eps * eps) * q.sqrt())]
}

/// Long-bearing π film, circular centred orbits only (`ε̇ = 0`).
pub fn long_bearing_pi_circular(p: &SfdParams, eps: f64, phi_dot: f64) -> [f64; 2] {
    let k = p.viscosity_pa_s * p.radius_m.powi(3) * p.length_m / p.clearance_m.powi(2);
    let q = 1.0 - eps * eps;
    [
        -24.0 * k * eps * eps * phi_dot.abs() / ((2.0 + eps * eps) * q),
        -12.0 * PI * k * eps * phi_dot / ((2.0 + eps * eps) * q.sqrt()),
    ]
}

/// Centred damping `C0` (N s/m), `F → −C0 v` as `ε → 0`.
///
/// Open ends: `(12πμR³L/c³)[1 − tanh(L/D)/(L/D)]` (2π film, docs/sfd.md); zero-flux ends: the long-bearing
/// value `12πμR³L/c³`. Halved for the π film (Gümbel). For the Reynolds LCP no closed form exists; the
/// π-film value is returned as the reference.
pub fn centred_damping_n_s_m(p: &SfdParams) -> f64 {
    let (r, l, c, mu) = (p.radius_m, p.length_m, p.clearance_m, p.viscosity_pa_s);
    let base = 12.0 * PI * mu * r.powi(3) * l / c.powi(3);
    let full = match p.ends {
        EndCondition::Open => {
            let ld = l / (2.0 * r);
            base * (1.0 - ld.tanh() / ld)
        }
        EndCondition::ZeroFlux => base,
    };
    match p.cavitation {
        Cavitation::FullFilm => full,
        Cavitation::Gumbel | Cavitation::Reynolds => 0.5 * full,
    }
}

/// Short-bearing centred damping `πμRL³/c³` (2π film), the `L/D → 0` limit of [`centred_damping_n_s_m`].
pub fn short_bearing_centred_damping_n_s_m(p: &SfdParams) -> f64 {
    PI * p.viscosity_pa_s * p.radius_m * p.length_m.powi(3) / p.clearance_m.powi(3)
}
