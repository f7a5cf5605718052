//! Linearised natural frequencies and decay rates of the transmission (mean mesh stiffness, teeth in
//! contact, no film force).

use super::params::{GearParams, Harmonics};
use super::reduced::{DIM, GearRotor, POSITIONS};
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
