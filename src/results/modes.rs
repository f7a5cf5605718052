//! Critical speeds from a recorded `/modes` message: where a harmonic of a stage's mesh frequency equals a
//! natural frequency of the linearised model (a Campbell table). Pure arithmetic on the recorded modes, so
//! `gearsfd modes` and a reader's Campbell figure agree.

use crate::record::{CaseChain, ModesResult};
use serde::Serialize;

/// A critical speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CriticalSpeed {
    /// Mode index (by increasing frequency).
    pub mode: usize,
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Mesh stage (1 or 2).
    pub stage: u8,
    /// Harmonic of the mesh frequency.
    pub order: u32,
    /// Input speed (rpm) where `order` × f_mesh = f_mode.
    pub speed_rpm: f64,
}

/// The critical speeds in [lo, hi] rpm for mesh harmonics 1 … `orders` of both stages, by increasing
/// speed: n = f_mode / (k f_mesh,s per rpm), with f_m1 = z1 n/60 and f_m2 = f_m1 z3/z2.
pub fn critical_speeds(m: &ModesResult, orders: u32, lo_rpm: f64, hi_rpm: f64) -> Vec<CriticalSpeed> {
    let mut out = Vec::new();
    for (mode, md) in m.modes.iter().enumerate() {
        for (s, f1) in m.mesh_frequency_per_rpm_hz.iter().enumerate() {
            for order in 1..=orders {
                let speed_rpm = md.frequency_hz / (f64::from(order) * f1);
                if (lo_rpm..=hi_rpm).contains(&speed_rpm) {
                    out.push(CriticalSpeed {
                        mode,
                        frequency_hz: md.frequency_hz,
                        stage: s as u8 + 1,
                        order,
                        speed_rpm,
                    });
                }
            }
        }
    }
    out.sort_by(|a, b| a.speed_rpm.total_cmp(&b.speed_rpm));
    out
}

/// The `/modes` message of a recording that describes `chain` (a map chain's value; `None` outside
/// maps): the one with that chain, else the one without a chain.
pub fn modes_for<'a>(all: &'a [ModesResult], chain: Option<&CaseChain>) -> Option<&'a ModesResult> {
    all.iter().find(|m| m.chain.as_ref() == chain).or_else(|| all.iter().find(|m| m.chain.is_none()))
}
