//! Linearised natural frequencies and decay rates of the transmission (mean mesh stiffness, teeth in
//! contact, no film force).

use super::params::{GearParams, Harmonics};
use super::reduced::{DIM, GearRotor, POSITIONS};
use super::support::{LinearDamper, SupportForce};
use crate::integrate::{EvalError, Jacobian};
use nalgebra::{DMatrix, SMatrix};

fn time_invariant(p: &GearParams) -> GearParams {
    let mut q = p.clone();
    q.stiffness_harmonics = [Harmonics::default(), Harmonics::default()];
    q.ste_harmonics = [Harmonics::default(), Harmonics::default()];
    q
}

/// Undamped natural frequencies (Hz, ascending) of the reduced model: eigenvalues of the 8×8 stiffness
/// operator −∂(acceleration)/∂(displacement) at the static state, ω = ωn sqrt(λ).
pub fn natural_frequencies_hz(p: &GearParams) -> Result<Vec<f64>, EvalError> {
    let mut q = time_invariant(p);
    q.mesh_damping_n_s_m = [0.0; 2];
    q.cage_damping_n_s_m = [0.0; 2];
    q.gear4_damping_n_s_m = 0.0;
    let mut m = GearRotor::new(&q, 1000.0, [None, None]);
    let y = m.static_state();
    let mut jac = [0.0; DIM * DIM];
    m.jacobian(0.0, &y, &mut jac)?;
    let k = SMatrix::<f64, 8, 8>::from_fn(|i, j| -jac[(POSITIONS[i] + 1) * DIM + POSITIONS[j]]);
    let wn = q.omega_n_rad_s();
    let mut f: Vec<f64> = k
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re.max(0.0).sqrt() * wn / (2.0 * std::f64::consts::PI))
        .collect();
    f.sort_by(f64::total_cmp);
    Ok(f)
}

/// Slowest decay rate (1/s) of the linearised, damped model without film forces: min |Re λ| over the
/// eigenvalues of the 16×16 Jacobian at the static state. Film damping only adds to it, so 5/rate bounds the
/// transient conservatively.
pub fn slowest_decay_rate_1_s(p: &GearParams) -> Result<f64, EvalError> {
    let q = time_invariant(p);
    let mut m = GearRotor::new(&q, 1000.0, [None, None]);
    let y = m.static_state();
    let mut jac = vec![0.0; DIM * DIM];
    m.jacobian(0.0, &y, &mut jac)?;
    let j = DMatrix::from_row_slice(DIM, DIM, &jac);
    let rate = j.complex_eigenvalues().iter().map(|l| -l.re).fold(f64::INFINITY, f64::min);
    Ok(rate * q.omega_n_rad_s())
}

/// Fastest decay rate (1/s) of the linearised, damped model with linear viscous dampers of
/// `support_damping_n_s_m` at gear 1 and the intermediate shaft: max −Re λ over the eigenvalues of the
/// 16×16 Jacobian at the static state. An explicit step must resolve it as well as the highest natural
/// frequency: a heavily damped mode is a real eigenvalue far out on the negative axis, which the
/// undamped frequencies do not show.
pub fn fastest_decay_rate_1_s(p: &GearParams, support_damping_n_s_m: [f64; 2]) -> Result<f64, EvalError> {
    let q = time_invariant(p);
    let dampers = support_damping_n_s_m
        .map(|c| (c > 0.0).then(|| Box::new(LinearDamper { damping_n_s_m: c }) as Box<dyn SupportForce>));
    let mut m = GearRotor::new(&q, 1000.0, dampers);
    let y = m.static_state();
    let mut jac = vec![0.0; DIM * DIM];
    m.jacobian(0.0, &y, &mut jac)?;
    let j = DMatrix::from_row_slice(DIM, DIM, &jac);
    let rate = j.complex_eigenvalues().iter().map(|l| -l.re).fold(0.0, f64::max);
    Ok(rate * q.omega_n_rad_s())
}

/// One linearised mode of the damped model: natural frequency |λ|/2π and damping ratio −Re λ/|λ| of an
/// eigenvalue pair λ = −ζω ± iω√(1 − ζ²) of the 16×16 Jacobian at the static state (mean stiffness, no
/// film force).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
}

/// The damped linearised modes, by increasing frequency (overdamped real eigenvalues are left out).
pub fn damped_modes(p: &GearParams) -> Result<Vec<Mode>, EvalError> {
    let q = time_invariant(p);
    let mut m = GearRotor::new(&q, 1000.0, [None, None]);
    let y = m.static_state();
    let mut jac = vec![0.0; DIM * DIM];
    m.jacobian(0.0, &y, &mut jac)?;
    let j = DMatrix::from_row_slice(DIM, DIM, &jac);
    let wn = q.omega_n_rad_s();
    let mut modes: Vec<Mode> = j
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| Mode {
            frequency_hz: l.norm() * wn / std::f64::consts::TAU,
            damping_ratio: -l.re / l.norm(),
        })
        .collect();
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(modes)
}
