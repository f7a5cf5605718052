//! The plan of a sweep: continuation chains of speeds × direction × damper, with case ids (= log_time
//! slots) fixed before anything runs. It is written into the recording's metadata as JSON.

use crate::config::{DamperKind, RunConfig, SweepDirectionToml};
use serde::{Deserialize, Serialize};

/// Largest number of speeds of one sweep.
pub const MAX_SPEEDS: usize = 100_000;

/// What kind of command made the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanKind {
    /// `gearsfd sweep`: one damper variant, forward and backward.
    Sweep,
    /// `gearsfd study`: several damper variants side by side.
    Study,
}

/// One continuation chain: the speeds of one direction with one damper, computed in order, each point
/// starting from the previous point's end state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// Index of the chain in the plan.
    pub index: u32,
    /// Damper at both locations.
    pub damper: DamperKind,
    /// Sweep direction.
    pub direction: SweepDirectionToml,
    /// Case ids in chain order (increasing speed forward, decreasing backward).
    pub case_ids: Vec<u32>,
}

/// One planned case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedCase {
    /// Case id (= index in `Plan::cases` = log_time slot).
    pub case_id: u32,
    /// Its chain.
    pub chain: u32,
    /// Its index along the chain.
    pub point_index: u32,
    /// Input speed (rpm).
    pub speed_rpm: f64,
}

/// Settings that change what a point computes, fixed in the plan (so a resumed run computes the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct PointOptions {
    /// Speeds (rpm) whose recorded history spans `history_periods` periods instead of the default.
    pub history_at_rpm: Vec<f64>,
    /// Periods of the long histories.
    pub history_periods: u32,
    /// Speeds with all 16 Lyapunov exponents.
    pub full_spectrum_at_rpm: Vec<f64>,
    /// Speeds with film pressure fields.
    pub pressure_at_rpm: Vec<f64>,
    /// Speeds re-run with twice the RK4 steps to check convergence.
    pub check_convergence_at_rpm: Vec<f64>,
}

/// A sweep plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Kind.
    pub kind: PlanKind,
    /// The speed grid (rpm), increasing.
    pub speeds_rpm: Vec<f64>,
    /// Damper variants in output order.
    pub dampers: Vec<DamperKind>,
    /// Chains, in case-id order.
    pub chains: Vec<Chain>,
    /// All cases; `cases[k].case_id == k`.
    pub cases: Vec<PlannedCase>,
    /// Per-point options.
    pub points: PointOptions,
}

/// A plan that cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Too many speeds.
    #[error(
        "the speed grid {lo}…{hi} rpm in steps of {step} rpm has {n} speeds; at most {MAX_SPEEDS} are allowed (raise sweep.speed_step_rpm)"
    )]
    TooManySpeeds {
        #[allow(missing_docs)]
        lo: f64,
        #[allow(missing_docs)]
        hi: f64,
        #[allow(missing_docs)]
        step: f64,
        #[allow(missing_docs)]
        n: usize,
    },
    /// A speed list names a speed that is not on the grid.
    #[error("{flag} {speed} rpm is not a speed of the grid {lo}…{hi} rpm in steps of {step} rpm")]
    OffGrid {
        #[allow(missing_docs)]
        flag: &'static str,
        #[allow(missing_docs)]
        speed: f64,
        #[allow(missing_docs)]
        lo: f64,
        #[allow(missing_docs)]
        hi: f64,
        #[allow(missing_docs)]
        step: f64,
    },
}

/// The speed grid `min, min + step, …` up to `max` (each speed computed as `min + k·step`, not summed;
/// `max` is included when it lies on the grid to 1e-9 of a step).
pub fn speed_grid(min_rpm: f64, max_rpm: f64, step_rpm: f64) -> Result<Vec<f64>, PlanError> {
    let n = ((max_rpm - min_rpm) / step_rpm + 1e-9).floor() as usize + 1;
    if n > MAX_SPEEDS {
        return Err(PlanError::TooManySpeeds { lo: min_rpm, hi: max_rpm, step: step_rpm, n });
    }
    Ok((0..n).map(|k| min_rpm + k as f64 * step_rpm).collect())
}

impl Plan {
    /// The chains of `dampers` × `directions` over the `[sweep]` grid of `cfg`; case ids chain by chain.
    pub fn new(
        kind: PlanKind,
        cfg: &RunConfig,
        dampers: &[DamperKind],
        directions: &[SweepDirectionToml],
        points: PointOptions,
    ) -> Result<Self, PlanError> {
        let w = &cfg.sweep;
        let speeds_rpm = speed_grid(w.speed_min_rpm, w.speed_max_rpm, w.speed_step_rpm)?;
        for (flag, list) in [
            ("--history-at", &points.history_at_rpm),
            ("--full-spectrum-at", &points.full_spectrum_at_rpm),
            ("--pressure-at", &points.pressure_at_rpm),
            ("--check-convergence", &points.check_convergence_at_rpm),
        ] {
            if let Some(&speed) = list.iter().find(|s| !speeds_rpm.iter().any(|g| (*g - **s).abs() < 1e-6)) {
                return Err(PlanError::OffGrid {
                    flag,
                    speed,
                    lo: w.speed_min_rpm,
                    hi: w.speed_max_rpm,
                    step: w.speed_step_rpm,
                });
            }
        }
        let mut chains = Vec::new();
        let mut cases = Vec::new();
        for &damper in dampers {
            for &direction in directions {
                let index = chains.len() as u32;
                let order: Vec<usize> = match direction {
                    SweepDirectionToml::Forward => (0..speeds_rpm.len()).collect(),
                    SweepDirectionToml::Backward => (0..speeds_rpm.len()).rev().collect(),
                };
                let mut case_ids = Vec::with_capacity(order.len());
                for (point_index, &k) in order.iter().enumerate() {
                    let case_id = cases.len() as u32;
                    cases.push(PlannedCase {
                        case_id,
                        chain: index,
                        point_index: point_index as u32,
                        speed_rpm: speeds_rpm[k],
                    });
                    case_ids.push(case_id);
                }
                chains.push(Chain { index, damper, direction, case_ids });
            }
        }
        Ok(Self { kind, speeds_rpm, dampers: dampers.to_vec(), chains, cases, points })
    }

    /// The plan as JSON (the recording's `plan` metadata).
    pub fn to_json(&self) -> String {
        match serde_json::to_string(self) {
            Ok(s) => s,
            Err(e) => unreachable!("a plan always serialises: {e}"),
        }
    }

    /// Whether `speed` is in `list` (grid speeds compared to 1e-6 rpm).
    pub fn listed(list: &[f64], speed: f64) -> bool {
        list.iter().any(|s| (s - speed).abs() < 1e-6)
    }
}
