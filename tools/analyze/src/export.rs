//! `export`: one row per case (CSV or JSON), and per-case histories on request.

use std::fmt::Write as _;

use gearsfd::record::STATE_NAMES;
use serde::Serialize;

use crate::cases::{CaseData, LATERAL, MESH};
use crate::summary::class_name;

/// One exported case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Case id.
    pub case_id: u32,
    /// Label of the case.
    pub label: String,
    /// Damper.
    pub damper: String,
    /// Direction.
    pub direction: String,
    /// Speed in rpm.
    pub speed_rpm: f64,
    /// Motion class (`failed`, `unfinished` too).
    pub motion_class: String,
    /// The producer's reason (schema 2 `motion_reason`), or the failure kind of a failed point.
    pub reason: Option<String>,
    /// Period.
    pub period_n: Option<u32>,
    /// λ1 in 1/s.
    pub lambda_max_1_s: Option<f64>,
    /// Largest |μ|.
    pub max_floquet_modulus: Option<f64>,
    /// Floquet bifurcation word of the reported result.
    pub bifurcation: Option<String>,
    /// Role of the reported Floquet result: `attractor`, else `steady_state` (schema 2; empty for version 1).
    pub floquet_role: Option<String>,
    /// Whether the reported multipliers are those of a periodic orbit (schema 2).
    pub periodic_orbit: Option<bool>,
    /// Dense PPV per lateral coordinate in µm.
    pub ppv_um: Vec<Option<f64>>,
    /// PPV of the recorded samples per lateral coordinate in µm (recomputed).
    pub ppv_recorded_um: Vec<Option<f64>>,
    /// DTE, stage 1 and 2, in µm: the producer's `dte_ppv_um` over the window (schema 2), else the PPV of the
    /// recorded relative mesh displacement (version 1).
    pub dte_ppv_um: Vec<Option<f64>>,
    /// Dynamic factor, stage 1 and 2.
    pub dynamic_factor: Vec<Option<f64>>,
    /// Recorded samples.
    pub samples: usize,
}

/// The row of a case.
pub fn row(c: &CaseData) -> Row {
    let s = c.summary.as_ref();
    Row {
        case_id: c.id(),
        label: c.info.as_ref().map_or_else(String::new, |i| i.label.clone()),
        damper: c.damper(),
        direction: c.direction().into(),
        speed_rpm: c.speed_rpm(),
        motion_class: if c.failure.is_some() {
            "failed".into()
        } else {
            s.map_or_else(|| "unfinished".into(), |s| class_name(s.motion_class).into())
        },
        reason: match (&c.failure, s) {
            (Some(f), _) => serde_json::to_value(f.kind).ok().and_then(|v| v.as_str().map(str::to_owned)),
            (None, Some(s)) => s.motion_reason.clone(),
            _ => None,
        },
        period_n: s.and_then(|s| s.period_n),
        lambda_max_1_s: c.lambda_max_1_s(),
        max_floquet_modulus: c.main_floquet().map(|f| f.max_modulus),
        bifurcation: c
            .main_floquet()
            .and_then(|f| serde_json::to_value(f.bifurcation).ok())
            .and_then(|v| v.as_str().map(str::to_owned)),
        floquet_role: c
            .main_floquet()
            .and_then(|f| f.role)
            .and_then(|r| serde_json::to_value(r).ok())
            .and_then(|v| v.as_str().map(str::to_owned)),
        periodic_orbit: c.main_floquet().and_then(|f| f.periodic_orbit),
        ppv_um: LATERAL.iter().map(|n| s.and_then(|s| s.ppv_um.get(*n).copied())).collect(),
        ppv_recorded_um: LATERAL.iter().map(|n| c.ppv_recorded_um(n)).collect(),
        dte_ppv_um: (0..MESH.len()).map(|k| c.dte_ppv_um(k)).collect(),
        dynamic_factor: vec![
            s.map(|s| s.mesh_force_stage1.dynamic_factor),
            s.map(|s| s.mesh_force_stage2.dynamic_factor),
        ],
        samples: c.history.samples,
    }
}

fn cell(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x:e}"))
}

/// Rows as CSV (header first; empty cells for absent values; floats in shortest round-trip form).
pub fn csv(rows: &[Row]) -> String {
    let mut o = String::from(
        "case_id,label,damper,direction,speed_rpm,motion_class,reason,period_n,lambda_max_1_s,max_floquet_modulus,bifurcation,floquet_role,periodic_orbit",
    );
    for n in LATERAL {
        let _ = write!(o, ",ppv_{n}_um");
    }
    for n in LATERAL {
        let _ = write!(o, ",ppv_recorded_{n}_um");
    }
    o.push_str(",dte_ppv_stage1_um,dte_ppv_stage2_um,dynamic_factor_stage1,dynamic_factor_stage2,samples\n");
    for r in rows {
        let _ = write!(
            o,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.case_id,
            r.label,
            r.damper,
            r.direction,
            r.speed_rpm,
            r.motion_class,
            r.reason.clone().unwrap_or_default(),
            r.period_n.map_or_else(String::new, |n| n.to_string()),
            cell(r.lambda_max_1_s),
            cell(r.max_floquet_modulus),
            r.bifurcation.clone().unwrap_or_default(),
            r.floquet_role.clone().unwrap_or_default(),
            r.periodic_orbit.map_or_else(String::new, |b| b.to_string())
        );
        for v in r.ppv_um.iter().chain(&r.ppv_recorded_um).chain(&r.dte_ppv_um).chain(&r.dynamic_factor) {
            let _ = write!(o, ",{}", cell(*v));
        }
        let _ = writeln!(o, ",{}", r.samples);
    }
    o
}

/// A case's state history as CSV: `t_s` and the 16 states.
pub fn history_csv(c: &CaseData) -> String {
    let mut o = String::from("t_s");
    for n in STATE_NAMES {
        let _ = write!(o, ",{n}");
    }
    o.push('\n');
    for (i, r) in c.rows.iter().enumerate() {
        let _ = write!(o, "{:e}", c.history.t0_s + i as f64 * c.history.dt_s);
        for v in r {
            let _ = write!(o, ",{v:e}");
        }
        o.push('\n');
    }
    o
}
