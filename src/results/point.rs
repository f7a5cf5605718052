//! One finished point as the plan-level results see it: its [`PointSummary`] (for `/sweep` and the sweep
//! rules) and its [`MapCell`] (for `/map`), together a [`GearPoint`].
//!
//! Both are built by one function, [`PointFacts::point`], from the point's typed facts: its class and
//! period, PPVs, largest support forces, the recorded stroboscopic points and the range of the recorded
//! history (physical, as written to `/poincare` and `/state`), the continued family orbit and where the
//! previous family ended. The producer fills [`PointFacts`] from the values it computed, before any message
//! is written; a reader fills it from a recording's messages ([`PointMessages::facts`]), which hold those
//! same values. So a summary recomputed from a file equals the producer's bit for bit, and the `/sweep`
//! and `/map` a reader rebuilds equal the stored ones unless the file was changed.

use crate::analysis::Stability;
use crate::record::{
    AnyMessage, Bifurcation, CaseInfo, CaseSummary, FloquetResult, FloquetRole, MapCell, MultiplierRole,
    PoincareSet, STATE_DIM, StateBlock, StateRow,
};
use crate::vocab::MotionClass;

/// The lateral displacements whose peak-to-peak values a point reports (state names of `/state`).
pub const LATERAL: [&str; 6] = ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"];

/// Names of the extra quantities of a gear [`PointSummary`] (largest transmitted |F| per support).
pub const EXTRA: [&str; 3] = ["support_1", "support_2", "gear4_bearing"];

/// Where a family continues from: the previous point's family orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilySeed {
    /// Parameter value (speed in rpm for the gear model) at which the orbit was found.
    pub param: f64,
    /// Period multiple.
    pub n: u32,
    /// Point on the orbit at phase 0 (the model's dimensionless state).
    pub y0: Vec<f64>,
}

/// The family orbit at a point.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyPoint {
    /// Classification of its multipliers.
    pub stability: Stability,
    /// Critical multiplier (re, im).
    pub critical: (f64, f64),
    /// Continued from the previous point's family.
    pub continued: bool,
    /// Where it continues from (for refinement).
    pub seed: FamilySeed,
}

/// What the sweep-level analysis needs of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSummary {
    /// Parameter value (speed in rpm for the gear model).
    pub param: f64,
    /// Case id (or index) of the point.
    pub id: u32,
    /// The point failed.
    pub failed: bool,
    /// Motion class.
    pub class: MotionClass,
    /// Period n of periodic motion.
    pub period_n: Option<u32>,
    /// PPV of each observed coordinate.
    pub ppv: Vec<f64>,
    /// The last n stroboscopic points of a period-n attractor (dimensionless state).
    pub orbit_points: Vec<Vec<f64>>,
    /// Attractor size: norm of the per-component range over the recorded span (dimensionless state).
    pub size: f64,
    /// Family orbit.
    pub family: Option<FamilyPoint>,
    /// Further quantities whose maxima are reported (e.g. transmitted support forces).
    pub extra: Vec<f64>,
    /// The transient settled (points repeated).
    pub settled: bool,
    /// Where the previous point's family ended when it did not continue to this point: the last
    /// parameter at which Newton still converged (bisection toward this point) and its critical
    /// multiplier.
    pub family_end: Option<(f64, (f64, f64))>,
}

impl PointSummary {
    /// A failed point at `param`.
    pub fn failed(param: f64, id: u32) -> Self {
        Self {
            param,
            id,
            failed: true,
            class: MotionClass::Unresolved,
            period_n: None,
            ppv: Vec::new(),
            orbit_points: Vec::new(),
            size: 0.0,
            family: None,
            extra: Vec::new(),
            settled: false,
            family_end: None,
        }
    }
}

/// A finished point as the sweep-level and map-level results see it.
#[derive(Debug, Clone, PartialEq)]
pub struct GearPoint {
    /// For `/sweep`.
    pub summary: PointSummary,
    /// For `/map`.
    pub cell: MapCell,
}

impl GearPoint {
    /// A failed point.
    pub fn failed(speed_rpm: f64, case_id: u32) -> Self {
        Self {
            summary: PointSummary::failed(speed_rpm, case_id),
            cell: MapCell { failed: true, ..empty_cell() },
        }
    }
}

fn empty_cell() -> MapCell {
    MapCell {
        failed: false,
        motion_class: MotionClass::Unresolved,
        period_n: None,
        lambda_1_s: None,
        max_multiplier: None,
        multiplier_role: None,
        ppv_x1_um: None,
        ppv_y1_um: None,
        support_force_max_n: None,
    }
}

/// The scales of a case's dimensionless state (`/case.length_scale_b1_m`, `/case.time_scale_s`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Length scale b1 in m.
    pub length_m: f64,
    /// Time scale 1/ωn in s.
    pub time_s: f64,
}

impl Scales {
    /// A recorded physical state (m, m/s) as the model's dimensionless state: displacements / b1,
    /// velocities / (b1 ωn) (the inverse of the model's conversion to physical units).
    pub fn dimensionless(&self, x: &[f64; STATE_DIM]) -> Vec<f64> {
        let (lb, vb) = (self.length_m, self.length_m / self.time_s);
        x.iter().enumerate().map(|(i, v)| v / if i % 2 == 0 { lb } else { vb }).collect()
    }
}

/// Per-component minimum and maximum of a set of physical states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateRange {
    /// Minimum per state.
    pub lo: [f64; STATE_DIM],
    /// Maximum per state.
    pub hi: [f64; STATE_DIM],
}

impl Default for StateRange {
    fn default() -> Self {
        Self { lo: [f64::INFINITY; STATE_DIM], hi: [f64::NEG_INFINITY; STATE_DIM] }
    }
}

impl StateRange {
    /// Widen by one state.
    pub fn add(&mut self, x: &StateRow) {
        for i in 0..STATE_DIM {
            self.lo[i] = self.lo[i].min(x[i]);
            self.hi[i] = self.hi[i].max(x[i]);
        }
    }

    /// Whether no state was added.
    pub fn is_empty(&self) -> bool {
        self.lo[0] > self.hi[0]
    }

    /// The norm of the per-component range in the dimensionless state. Division by a positive scale is
    /// monotonic, so the range of the converted states is the converted range.
    pub fn dimensionless_size(&self, scales: &Scales) -> f64 {
        let (lo, hi) = (scales.dimensionless(&self.lo), scales.dimensionless(&self.hi));
        lo.iter().zip(&hi).filter(|(a, b)| b >= a).map(|(a, b)| (b - a) * (b - a)).sum::<f64>().sqrt()
    }
}

/// The typed facts of one finished point (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PointFacts<'a> {
    /// Speed (rpm).
    pub speed_rpm: f64,
    /// Case id.
    pub case_id: u32,
    /// The case's scales.
    pub scales: Scales,
    /// Motion class.
    pub class: MotionClass,
    /// Period n (periodic motion only).
    pub period_n: Option<u32>,
    /// λ1 in 1/s, when computed.
    pub lambda_1_s: Option<f64>,
    /// PPV of the [`LATERAL`] displacements (µm); a missing one is 0.
    pub ppv_um: [f64; 6],
    /// Largest transmitted |F| at damper 1, damper 2 and the gear-4 bearing (N), when computed.
    pub support_force_max_n: Option<[f64; 3]>,
    /// The stroboscopic points as recorded (physical).
    pub section: &'a [StateRow],
    /// The range of the recorded history (physical); empty when none was recorded.
    pub history: StateRange,
    /// The continued family orbit.
    pub family: Option<FamilyPoint>,
    /// Where the previous family ended (speed, critical multiplier).
    pub family_end: Option<(f64, (f64, f64))>,
    /// The transient settled.
    pub settled: bool,
    /// Largest Floquet multiplier modulus and the result it comes from (the attractor's orbit, else the
    /// steady-state monodromy).
    pub max_multiplier: Option<(f64, MultiplierRole)>,
}

impl PointFacts<'_> {
    /// The point's summary and map cell.
    pub fn point(&self) -> GearPoint {
        let s = self.scales;
        let orbit_points = match self.period_n {
            Some(n) if self.class == MotionClass::Periodic => self.section
                [self.section.len().saturating_sub(n as usize)..]
                .iter()
                .map(|x| s.dimensionless(x))
                .collect(),
            _ => Vec::new(),
        };
        // Attractor size: the range of the recorded history, or of the stroboscopic points without one.
        let range = if self.history.is_empty() {
            let mut r = StateRange::default();
            self.section.iter().for_each(|x| r.add(x));
            r
        } else {
            self.history
        };
        let summary = PointSummary {
            param: self.speed_rpm,
            id: self.case_id,
            failed: false,
            class: self.class,
            period_n: self.period_n,
            ppv: self.ppv_um.to_vec(),
            orbit_points,
            size: range.dimensionless_size(&s),
            family: self.family.clone(),
            extra: self.support_force_max_n.map(|f| f.to_vec()).unwrap_or_default(),
            settled: self.settled,
            family_end: self.family_end,
        };
        let cell = MapCell {
            motion_class: self.class,
            period_n: self.period_n,
            lambda_1_s: self.lambda_1_s,
            max_multiplier: self.max_multiplier.map(|m| m.0),
            multiplier_role: self.max_multiplier.map(|m| m.1),
            ppv_x1_um: Some(self.ppv_um[0]),
            ppv_y1_um: Some(self.ppv_um[1]),
            support_force_max_n: self.support_force_max_n,
            ..empty_cell()
        };
        GearPoint { summary, cell }
    }
}

/// The stability class of a recorded bifurcation word.
pub fn stability_of(b: Bifurcation) -> Stability {
    match b {
        Bifurcation::None => Stability::Stable,
        Bifurcation::Marginal => Stability::Marginal,
        Bifurcation::SaddleNode => Stability::SaddleNode,
        Bifurcation::PeriodDoubling => Stability::PeriodDoubling,
        Bifurcation::NeimarkSacker => Stability::NeimarkSacker,
    }
}

/// The messages of one recorded point, by type.
#[derive(Debug, Default)]
pub struct PointMessages<'a> {
    /// `/case`.
    pub case: Option<&'a CaseInfo>,
    /// `/state` blocks.
    pub states: Vec<&'a StateBlock>,
    /// The range of state blocks already folded away (a streaming reader that does not keep the rows):
    /// widened by [`Self::states`].
    pub folded_history: Option<StateRange>,
    /// `/poincare`.
    pub poincare: Option<&'a PoincareSet>,
    /// `/stability/floquet`.
    pub floquet: Vec<&'a FloquetResult>,
    /// `/summary`.
    pub summary: Option<&'a CaseSummary>,
    /// A `/failure` was recorded.
    pub failed: bool,
}

impl<'a> PointMessages<'a> {
    /// Sort a group of messages by type.
    pub fn of(group: &'a [AnyMessage]) -> Self {
        let mut m = Self::default();
        for msg in group {
            match msg {
                AnyMessage::Case(c) => m.case = Some(c),
                AnyMessage::State(s) => m.states.push(s),
                AnyMessage::Poincare(p) => m.poincare = Some(p),
                AnyMessage::Floquet(f) => m.floquet.push(f),
                AnyMessage::Summary(s) => m.summary = Some(s),
                AnyMessage::Failure(_) => m.failed = true,
                AnyMessage::Pressure(_)
                | AnyMessage::Lyapunov(_)
                | AnyMessage::Sweep(_)
                | AnyMessage::Map(_)
                | AnyMessage::Modes(_)
                | AnyMessage::Raw { .. } => {}
            }
        }
        m
    }

    fn role(&self, r: FloquetRole) -> Option<&'a FloquetResult> {
        self.floquet.iter().copied().find(|f| f.role == Some(r))
    }

    /// The point's facts as recorded; `None` when the point is incomplete or failed.
    pub fn facts(&self) -> Option<PointFacts<'a>> {
        let case = self.case?;
        let s = self.summary?;
        let first = |f: &FloquetResult| Some((*f.multipliers_re.first()?, *f.multipliers_im.first()?));
        let family = self.role(FloquetRole::Family).and_then(|f| {
            Some(FamilyPoint {
                stability: stability_of(f.bifurcation),
                critical: first(f)?,
                continued: f.continued.unwrap_or(false),
                seed: FamilySeed { param: case.speed_rpm, n: f.period_n, y0: f.orbit_state?.to_vec() },
            })
        });
        let family_end = self.role(FloquetRole::FamilyEnd).and_then(|f| Some((f.at_speed_rpm?, first(f)?)));
        let mut history = self.folded_history.unwrap_or_default();
        self.states.iter().flat_map(|b| b.rows.iter()).for_each(|x| history.add(x));
        let max_multiplier = match (self.role(FloquetRole::Attractor), self.role(FloquetRole::SteadyState)) {
            (Some(f), _) => Some((f.max_modulus, MultiplierRole::Attractor)),
            (None, Some(f)) => Some((f.max_modulus, MultiplierRole::SteadyState)),
            (None, None) => None,
        };
        Some(PointFacts {
            speed_rpm: case.speed_rpm,
            case_id: case.case_id,
            scales: Scales { length_m: case.length_scale_b1_m, time_s: case.time_scale_s },
            class: s.motion_class,
            period_n: s.period_n,
            lambda_1_s: s.lambda_max_1_s,
            ppv_um: LATERAL.map(|k| s.ppv_um.get(k).copied().unwrap_or(0.0)),
            support_force_max_n: s.support_force.as_ref().map(|f| [f[0].max_n, f[1].max_n, f[2].max_n]),
            section: self.poincare.map_or(&[], |p| p.points.as_slice()),
            history,
            family,
            family_end,
            settled: s.transient.as_ref().is_some_and(|t| t.settled),
            max_multiplier,
        })
    }

    /// The point as recorded: its summary and map cell (a failed point's when it failed); `None` when it
    /// is incomplete.
    pub fn point(&self) -> Option<GearPoint> {
        let case = self.case?;
        if self.failed {
            return Some(GearPoint::failed(case.speed_rpm, case.case_id));
        }
        Some(self.facts()?.point())
    }
}
