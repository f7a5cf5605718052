//! The plan-level messages, built from the points of every chain with the sweep rules: one `/sweep` per
//! twin group of chains (per damper variant in a study, per (value, damper) in a map) and a map's `/map`
//! messages. The producer writes them; `gearsfd merge` and every reader rebuild them with these same
//! functions, so a merged or recomputed message equals the stored one.

use super::plan::{GridScale, Plan};
use super::point::{EXTRA, GearPoint, LATERAL, PointSummary};
use super::rules::{EventOptions, SweepEvents, differ};
use crate::record::{
    BifurcationEvent, BistableRange, CaseChain, ClassRange, EventSource, Jump, MapLayer, MapResult, MapScale,
    SpeedRange, StabilityChange, SweepMax, SweepResult,
};
use crate::vocab::{DamperKind, Direction};

/// The `/sweep` message of one damper variant from its forward and backward points.
pub fn sweep_message(
    plan: &Plan,
    damper: DamperKind,
    fwd: Option<&[PointSummary]>,
    bwd: Option<&[PointSummary]>,
    ev: &SweepEvents,
) -> SweepResult {
    let group: Vec<u32> = plan.chains.iter().filter(|c| c.damper == damper).map(|c| c.index).collect();
    twins_message(plan, &group, fwd, bwd, ev)
}

/// The `/sweep` message of the twin chains `group` (one damper, one configuration value; forward and/or
/// backward) from their points.
pub fn twins_message(
    plan: &Plan,
    group: &[u32],
    fwd: Option<&[PointSummary]>,
    bwd: Option<&[PointSummary]>,
    ev: &SweepEvents,
) -> SweepResult {
    let first = group.first().map(|&i| &plan.chains[i as usize]);
    let damper = first.map_or(DamperKind::None, |c| c.damper);
    let ids = |d: Direction| {
        group
            .iter()
            .map(|&i| &plan.chains[i as usize])
            .find(|c| c.direction == d)
            .map(|c| {
                // case id per speed of the grid, increasing
                let mut v: Vec<(f64, u32)> =
                    c.case_ids.iter().map(|&id| (plan.cases[id as usize].speed_rpm, id)).collect();
                v.sort_by(|a, b| a.0.total_cmp(&b.0));
                v.into_iter().map(|x| x.1).collect()
            })
            .unwrap_or_default()
    };
    let failed: Vec<u32> = fwd.into_iter().chain(bwd).flatten().filter(|p| p.failed).map(|p| p.id).collect();
    let names: Vec<String> = LATERAL.iter().chain(EXTRA.iter()).map(|s| (*s).to_string()).collect();
    SweepResult {
        damper,
        label: damper.label().to_string(),
        speeds_rpm: plan.speeds_rpm.clone(),
        forward_case_ids: ids(Direction::Forward),
        backward_case_ids: ids(Direction::Backward),
        failed_case_ids: failed,
        class_ranges: ev
            .class_ranges
            .iter()
            .map(|r| ClassRange {
                direction: r.range.dir,
                class: r.class,
                period_n: r.period_n,
                lo_rpm: r.range.lo,
                hi_rpm: r.range.hi,
            })
            .collect(),
        chaotic_ranges: ev
            .chaotic_ranges
            .iter()
            .map(|r| SpeedRange { direction: r.dir, lo_rpm: r.lo, hi_rpm: r.hi })
            .collect(),
        bistable_ranges: ev
            .bistable_ranges
            .iter()
            .map(|b| BistableRange { lo_rpm: b.lo, hi_rpm: b.hi, reason: b.reason })
            .collect(),
        jumps: ev
            .jumps
            .iter()
            .map(|j| Jump {
                direction: j.dir,
                from_rpm: j.from,
                to_rpm: j.to,
                coordinate: LATERAL.get(j.coordinate).copied().unwrap_or("?").to_string(),
                from_ppv_um: j.from_ppv,
                to_ppv_um: j.to_ppv,
            })
            .collect(),
        bifurcation_events: ev
            .events
            .iter()
            .map(|e| BifurcationEvent {
                direction: e.dir,
                speed_lo_rpm: e.lo,
                speed_hi_rpm: e.hi,
                bifurcation: e.kind,
                change: if e.loss { StabilityChange::Loss } else { StabilityChange::Gain },
                source: if e.family_lost { EventSource::FamilyLost } else { EventSource::StabilityChange },
                critical_multiplier: [e.critical.0, e.critical.1],
                refined_speed_rpm: e.refined.map(|r| r.0),
                refined_multiplier: e.refined.map(|r| [r.1.0, r.1.1]),
            })
            .collect(),
        maxima: ev
            .maxima
            .iter()
            .map(|m| SweepMax {
                quantity: names.get(m.quantity).cloned().unwrap_or_default(),
                direction: m.dir,
                speed_rpm: m.param,
                value: m.value,
            })
            .collect(),
        chain: first
            .and_then(|c| c.variant.as_ref())
            .map(|v| CaseChain { key: v.key.clone(), value: v.value }),
    }
}

/// A map's cells of one direction: `[value][speed]` of (case id, point).
type Grid<'a> = Vec<Vec<(u32, Option<&'a GearPoint>)>>;

/// The `/map` messages of a map plan, one per damper (plan order), from the points of every chain (plan
/// order, each in chain order). Cells are `[value][speed]`; a damper whose cases do not depend on the key
/// repeats its one chain pair in every row. The bistable flag is the `/sweep` rule ([`differ`]) at each
/// cell; false where either point failed. Empty for plans that are not maps.
pub fn map_messages(plan: &Plan, chains: &[Vec<GearPoint>], o: &EventOptions) -> Vec<MapResult> {
    let Some(axis) = &plan.map else { return Vec::new() };
    let ns = plan.speeds_rpm.len();
    let speed_index = |id: u32| {
        let s = plan.cases[id as usize].speed_rpm;
        plan.speeds_rpm.iter().position(|x| *x == s).unwrap_or(0)
    };
    let mut dirs: Vec<Direction> = plan.chains.iter().map(|c| c.direction).collect();
    dirs.sort();
    dirs.dedup();
    let mut out = Vec::new();
    for &damper in &plan.dampers {
        let depends = axis.dependent.contains(&damper);
        // the chain of (value row, direction)
        let chain_of = |row: usize, d: Direction| {
            plan.chains.iter().position(|c| {
                c.damper == damper
                    && c.direction == d
                    && match &c.variant {
                        Some(v) => depends && v.value == axis.values[row],
                        None => !depends,
                    }
            })
        };
        // per direction: [value][speed] of (case id, point)
        let grid = |d: Direction| -> Grid<'_> {
            (0..axis.values.len())
                .map(|row| {
                    let mut r = vec![(0, None); ns];
                    if let Some(i) = chain_of(row, d) {
                        for (k, &id) in plan.chains[i].case_ids.iter().enumerate() {
                            r[speed_index(id)] = (id, chains.get(i).and_then(|p| p.get(k)));
                        }
                    }
                    r
                })
                .collect()
        };
        let grids: Vec<(Direction, Grid<'_>)> = dirs.iter().map(|&d| (d, grid(d))).collect();
        let directions = grids
            .iter()
            .map(|(d, g)| MapLayer {
                direction: *d,
                case_ids: g.iter().map(|r| r.iter().map(|c| c.0).collect()).collect(),
                cells: g
                    .iter()
                    .map(|r| r.iter().filter_map(|c| c.1.map(|p| p.cell.clone())).collect())
                    .collect(),
            })
            .collect();
        let bistable = match &grids[..] {
            [(_, f), (_, b)] => f
                .iter()
                .zip(b)
                .map(|(fr, br)| {
                    fr.iter()
                        .zip(br)
                        .map(|(x, y)| match (x.1, y.1) {
                            (Some(p), Some(q)) if !p.summary.failed && !q.summary.failed => {
                                differ(&p.summary, &q.summary, o).is_some()
                            }
                            _ => false,
                        })
                        .collect()
                })
                .collect(),
            _ => Vec::new(),
        };
        out.push(MapResult {
            damper,
            label: damper.label().to_string(),
            key: axis.key.clone(),
            scale: match axis.scale {
                GridScale::Linear => MapScale::Linear,
                GridScale::Log => MapScale::Log,
            },
            values: axis.values.clone(),
            depends_on_key: depends,
            speeds_rpm: plan.speeds_rpm.clone(),
            directions,
            bistable,
        });
    }
    out
}
