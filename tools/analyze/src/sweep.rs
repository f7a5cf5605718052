//! The sweep-level results of a study (one `/sweep` per damper variant), recomputed from the stored cases
//! with the library's own rules, and compared with the producer's `/sweep` messages.
//!
//! Nothing here decides a range, a jump or an event: each finished case is turned into its sweep-level
//! [`PointSummary`] by `gearsfd::results::point::PointMessages::point` (while the scan streams past it,
//! see [`crate::cases::ScanOptions::points`]), the chains of the recording's plan (metadata key `plan`)
//! are fed in sweep order to `gearsfd::results::rules::sweep_events` with the thresholds of the recorded
//! configuration (`gearsfd::results::rules::event_options`), and `gearsfd::results::messages::sweep_message`
//! writes the result as a `/sweep` message — exactly what `gearsfd study` does before it writes the file.
//! The recomputed message therefore equals the stored one bit for bit unless the file was changed, except
//! for what needs the model: the refined event speeds of `study --refine` (bisection by shooting) are not
//! recomputed (this tool never re-simulates) and are compared as stored.
//!
//! A recording without a plan (schema version 1, or made by hand) gets one from its cases: per damper, the
//! forward cases at increasing and the backward cases at decreasing speed. A chain is used up to its first
//! point that is not in the file (a truncated or interrupted recording): a chain is computed in order, so
//! its finished points are a prefix.

use std::fmt::Write as _;

use gearsfd::config::RunConfig;
use gearsfd::record::{BistableReason, SweepResult};
use gearsfd::results::messages::sweep_message;
use gearsfd::results::plan::{Chain, Plan, PlanKind, PlannedCase, PointOptions};
use gearsfd::results::point::PointSummary;
use gearsfd::results::rules::{EventOptions, event_options, sweep_events};
use serde::Serialize;
use serde_json::Value;

use crate::cases::{CaseData, Scan};
use gearsfd::vocab::{DamperKind, Direction, MotionClass};

/// A field of `/sweep` whose stored and recomputed values differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Difference {
    /// Field name (`bistable_ranges`, …).
    pub field: String,
    /// Entries only in the stored message.
    pub only_stored: Vec<Value>,
    /// Entries only in the recomputed message.
    pub only_recomputed: Vec<Value>,
}

/// A failed point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailedPoint {
    /// Case id.
    pub case_id: u32,
    /// Speed in rpm.
    pub speed_rpm: f64,
    /// Direction.
    pub direction: String,
    /// `/failure.kind`.
    pub kind: String,
    /// `/failure.message`.
    pub message: String,
}

/// The sweep-level results of one damper variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepCheck {
    /// Damper variant (`sfd`, `none`, `linear`).
    pub damper: String,
    /// Support label of its cases.
    pub label: String,
    /// Recomputed from the stored points with the library's rules.
    pub recomputed: SweepResult,
    /// The producer's `/sweep` for this damper, if stored.
    pub stored: Option<SweepResult>,
    /// Whether stored and recomputed agree (ignoring the refined event speeds, which need the model).
    pub agrees: Option<bool>,
    /// Fields that differ.
    pub differences: Vec<Difference>,
    /// Failed points, with their reasons.
    pub failed_points: Vec<FailedPoint>,
    /// Planned points not in the file (or after a missing one in their chain), not used.
    pub missing_points: usize,
    /// Where the plan came from: `metadata` or `cases` (reconstructed).
    pub plan_source: String,
    /// Remarks (refined speeds not recomputed, a plan that does not match, …).
    pub notes: Vec<String>,
}

/// The plan of a recording from its cases (files without a `plan` metadata key): per damper (in order of
/// appearance) a forward chain at increasing and a backward chain at decreasing speed; `cases` is indexed by
/// case id (ids absent from the file are placeholders that no chain names).
pub fn plan_from_cases(scan: &Scan) -> Option<Plan> {
    let swept: Vec<&CaseData> =
        scan.cases.iter().filter(|c| c.info.is_some() && c.direction() != "none").collect();
    if swept.is_empty() {
        return None;
    }
    let mut dampers: Vec<DamperKind> = Vec::new();
    for c in &swept {
        if let Some(d) = DamperKind::parse(&c.damper())
            && !dampers.contains(&d)
        {
            dampers.push(d);
        }
    }
    let mut speeds: Vec<f64> = swept.iter().map(|c| c.speed_rpm()).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let max_id = swept.iter().map(|c| c.id()).max()?;
    let mut cases: Vec<PlannedCase> = (0..=max_id)
        .map(|k| PlannedCase { case_id: k, chain: u32::MAX, point_index: 0, speed_rpm: f64::NAN })
        .collect();
    let mut chains = Vec::new();
    for &d in &dampers {
        for (dir, name) in [(Direction::Forward, "forward"), (Direction::Backward, "backward")] {
            let mut list: Vec<&CaseData> =
                swept.iter().copied().filter(|c| c.direction() == name && c.damper() == d.name()).collect();
            if list.is_empty() {
                continue;
            }
            list.sort_by(|a, b| a.speed_rpm().total_cmp(&b.speed_rpm()));
            if dir == Direction::Backward {
                list.reverse();
            }
            let index = chains.len() as u32;
            for (i, c) in list.iter().enumerate() {
                cases[c.id() as usize] = PlannedCase {
                    case_id: c.id(),
                    chain: index,
                    point_index: i as u32,
                    speed_rpm: c.speed_rpm(),
                };
            }
            chains.push(Chain {
                index,
                damper: d,
                direction: dir,
                case_ids: list.iter().map(|c| c.id()).collect(),
                // inferred plans are those of files without a recorded plan, which are never maps
                variant: None,
            });
        }
    }
    Some(Plan {
        kind: PlanKind::Study,
        speeds_rpm: speeds,
        dampers,
        chains,
        cases,
        points: PointOptions::default(),
        map: None,
    })
}

/// The plan in the recording's metadata, if any, checked against the file's cases (each case the plan
/// names and the file holds has the planned speed and damper). Err: why it cannot be used.
pub fn plan_from_metadata(scan: &Scan) -> Option<Result<Plan, String>> {
    let text = scan.metadata.as_ref()?.plan_json.as_ref()?;
    let plan: Plan = match serde_json::from_str(text) {
        Ok(p) => p,
        Err(e) => return Some(Err(format!("the recorded plan does not parse: {e}"))),
    };
    for chain in &plan.chains {
        for &id in &chain.case_ids {
            let Some(planned) = plan.cases.get(id as usize) else {
                return Some(Err(format!("the recorded plan names case {id} but lists no such case")));
            };
            if let Some(c) = scan.case(id) {
                let speed_ok =
                    (c.speed_rpm() - planned.speed_rpm).abs() <= 1e-9 * planned.speed_rpm.abs().max(1.0);
                if !speed_ok || c.damper() != chain.damper.name() {
                    return Some(Err(format!(
                        "case {id} is at {} rpm with damper {} in the file but at {} rpm with damper {} in the plan",
                        c.speed_rpm(),
                        c.damper(),
                        planned.speed_rpm,
                        chain.damper.name()
                    )));
                }
            }
        }
    }
    Some(Ok(plan))
}

/// The refined event fields cleared (they need the model; see the module docs).
fn without_refinement(s: &SweepResult) -> SweepResult {
    let mut s = s.clone();
    for e in &mut s.bifurcation_events {
        e.refined_speed_rpm = None;
        e.refined_multiplier = None;
    }
    s
}

fn values<T: Serialize>(v: &[T]) -> Vec<Value> {
    v.iter().map(|x| serde_json::to_value(x).unwrap_or(Value::Null)).collect()
}

/// The fields of two `/sweep` messages that differ.
pub fn differences(stored: &SweepResult, recomputed: &SweepResult) -> Vec<Difference> {
    let a = without_refinement(stored);
    let b = without_refinement(recomputed);
    let fields: [(&str, Vec<Value>, Vec<Value>); 12] = [
        ("damper", values(&[a.damper]), values(&[b.damper])),
        ("label", values(&[&a.label]), values(&[&b.label])),
        ("speeds_rpm", values(&a.speeds_rpm), values(&b.speeds_rpm)),
        ("forward_case_ids", values(&a.forward_case_ids), values(&b.forward_case_ids)),
        ("backward_case_ids", values(&a.backward_case_ids), values(&b.backward_case_ids)),
        ("failed_case_ids", values(&a.failed_case_ids), values(&b.failed_case_ids)),
        ("class_ranges", values(&a.class_ranges), values(&b.class_ranges)),
        ("chaotic_ranges", values(&a.chaotic_ranges), values(&b.chaotic_ranges)),
        ("bistable_ranges", values(&a.bistable_ranges), values(&b.bistable_ranges)),
        ("jumps", values(&a.jumps), values(&b.jumps)),
        ("bifurcation_events", values(&a.bifurcation_events), values(&b.bifurcation_events)),
        ("maxima", values(&a.maxima), values(&b.maxima)),
    ];
    let mut out = Vec::new();
    for (field, x, y) in fields {
        if x == y {
            continue;
        }
        let only_stored: Vec<Value> = x.iter().filter(|v| !y.contains(v)).cloned().collect();
        let only_recomputed: Vec<Value> = y.iter().filter(|v| !x.contains(v)).cloned().collect();
        out.push(Difference { field: field.into(), only_stored, only_recomputed });
    }
    out
}

/// The sweep-level results of every damper variant of a study, recomputed and compared (the scan must have
/// been made with [`crate::cases::ScanOptions::points`]). Empty for a file that is not a sweep.
pub fn sweep_checks(scan: &Scan) -> Vec<SweepCheck> {
    let mut notes = Vec::new();
    let (plan, plan_source) = match plan_from_metadata(scan) {
        Some(Ok(p)) => (p, "metadata"),
        Some(Err(why)) => {
            notes.push(format!("{why}; the chains are rebuilt from the cases"));
            match plan_from_cases(scan) {
                Some(p) => (p, "cases"),
                None => return Vec::new(),
            }
        }
        None => match plan_from_cases(scan) {
            Some(p) => (p, "cases"),
            None => return Vec::new(),
        },
    };
    let meta = scan.metadata.as_ref();
    let cfg = meta.map(|m| RunConfig::from_toml_str(&m.config_toml));
    let opts = match &cfg {
        Some(Ok(c)) => event_options(c),
        Some(Err(e)) => {
            notes.push(format!(
                "the recorded configuration does not parse ({e}); the default thresholds of the sweep rules are used"
            ));
            EventOptions::default()
        }
        None => EventOptions::default(),
    };
    let refine = matches!(&cfg, Some(Ok(c)) if c.study.refine);
    if !scan.sweeps_v1.is_empty() {
        notes.push(format!(
            "the file's {} version-1 /sweep messages have another shape and are not compared",
            scan.sweeps_v1.len()
        ));
    }
    let mut out = Vec::new();
    for &damper in &plan.dampers {
        let mut missing = 0;
        let mut chain_points = |d: Direction| -> Option<Vec<PointSummary>> {
            let chain = plan.chains.iter().find(|c| c.damper == damper && c.direction == d)?;
            let mut pts = Vec::new();
            for (i, &id) in chain.case_ids.iter().enumerate() {
                match scan.case(id).and_then(|c| c.point.clone()) {
                    Some(p) => pts.push(p),
                    None => {
                        missing += chain.case_ids.len() - i;
                        break;
                    }
                }
            }
            Some(pts)
        };
        let f = chain_points(Direction::Forward);
        let b = chain_points(Direction::Backward);
        let ev = sweep_events(f.as_deref(), b.as_deref(), &opts);
        let recomputed = sweep_message(&plan, damper, f.as_deref(), b.as_deref(), &ev);
        let stored = scan.sweeps.iter().find(|s| s.damper == damper).cloned();
        let differences = stored.as_ref().map(|s| differences(s, &recomputed)).unwrap_or_default();
        let mut n = notes.clone();
        if refine
            || stored
                .as_ref()
                .is_some_and(|s| s.bifurcation_events.iter().any(|e| e.refined_speed_rpm.is_some()))
        {
            n.push(
                "refined event speeds (study --refine) come from bisection with the model and are shown as stored, not recomputed"
                    .into(),
            );
        }
        if missing > 0 {
            n.push(format!("{missing} planned points are not in the file; the chains are used up to their first missing point"));
        }
        let failed_points = recomputed
            .failed_case_ids
            .iter()
            .filter_map(|&id| scan.case(id))
            .map(|c| FailedPoint {
                case_id: c.id(),
                speed_rpm: c.speed_rpm(),
                direction: c.direction().into(),
                kind: c.failure.as_ref().map_or_else(String::new, |f| {
                    serde_json::to_value(f.kind)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_owned))
                        .unwrap_or_default()
                }),
                message: c.failure.as_ref().map_or_else(String::new, |f| f.message.clone()),
            })
            .collect();
        out.push(SweepCheck {
            damper: damper.name().into(),
            label: recomputed.label.clone(),
            agrees: stored.as_ref().map(|_| differences.is_empty()),
            recomputed,
            stored,
            differences,
            failed_points,
            missing_points: missing,
            plan_source: plan_source.into(),
            notes: n,
        });
    }
    out
}

/// A class with its period: `period-2`, `quasi-periodic`, `chaotic`, `unresolved`.
pub fn class_label(c: MotionClass, n: Option<u32>) -> String {
    match (c, n) {
        (MotionClass::Periodic, Some(n)) => format!("period-{n}"),
        (MotionClass::Periodic, None) => "periodic".into(),
        (MotionClass::QuasiPeriodic, _) => "quasi-periodic".into(),
        (MotionClass::Chaotic, _) => "chaotic".into(),
        (MotionClass::Unresolved, _) => "unresolved".into(),
    }
}

fn word<T: Serialize>(v: T) -> String {
    serde_json::to_value(v).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
}

fn span(lo: f64, hi: f64) -> String {
    if lo == hi { format!("{lo}") } else { format!("{lo}–{hi}") }
}

/// The sweep table of one damper as text (the same content as `gearsfd study` prints, with the comparison).
pub fn render_text(c: &SweepCheck) -> String {
    let s = &c.recomputed;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "sweep, damper {} ({}), {} speeds, recomputed with the library's rules (plan from the {}):",
        c.damper,
        c.label,
        s.speeds_rpm.len(),
        c.plan_source
    );
    for d in [Direction::Forward, Direction::Backward] {
        let r: Vec<String> = s
            .class_ranges
            .iter()
            .filter(|r| r.direction == d)
            .map(|r| format!("{} {} rpm", class_label(r.class, r.period_n), span(r.lo_rpm, r.hi_rpm)))
            .collect();
        if !r.is_empty() {
            let _ = writeln!(o, "  motion {}   {}", d.short(), r.join("; "));
        }
    }
    let or_none = |v: Vec<String>| if v.is_empty() { "none".to_owned() } else { v.join("; ") };
    let _ = writeln!(
        o,
        "  chaotic      {}",
        or_none(
            s.chaotic_ranges
                .iter()
                .map(|r| format!("{} {} rpm", r.direction.short(), span(r.lo_rpm, r.hi_rpm)))
                .collect()
        )
    );
    let _ = writeln!(
        o,
        "  bistable     {}",
        or_none(
            s.bistable_ranges
                .iter()
                .map(|r| format!(
                    "{} rpm ({})",
                    span(r.lo_rpm, r.hi_rpm),
                    match r.reason {
                        BistableReason::Class => "class",
                        BistableReason::Period => "period",
                        BistableReason::Orbit => "orbit",
                        BistableReason::Amplitude => "amplitude",
                    }
                ))
                .collect()
        )
    );
    let events = c.stored.as_ref().filter(|_| c.agrees == Some(true)).unwrap_or(s);
    if events.bifurcation_events.is_empty() {
        let _ = writeln!(o, "  events       none");
    }
    for e in &events.bifurcation_events {
        let m = e.critical_multiplier;
        let refined =
            e.refined_speed_rpm.map_or_else(String::new, |r| format!(", refined {r:.1} rpm (stored)"));
        let _ = writeln!(
            o,
            "  event        {} {} {} rpm: {} of stability ({}), critical μ = {:.4}{:+.4}i (|μ| = {:.4}){refined}",
            e.direction.short(),
            word(e.bifurcation),
            span(e.speed_lo_rpm, e.speed_hi_rpm),
            word(e.change),
            word(e.source),
            m[0],
            m[1],
            m[0].hypot(m[1])
        );
    }
    if s.jumps.is_empty() {
        let _ = writeln!(o, "  jumps        none");
    }
    for j in &s.jumps {
        let _ = writeln!(
            o,
            "  jump         {} {}→{} rpm {}: {:.3} → {:.3} µm",
            j.direction.short(),
            j.from_rpm,
            j.to_rpm,
            j.coordinate,
            j.from_ppv_um,
            j.to_ppv_um
        );
    }
    // per quantity in the message's order (the lateral PPVs, then the supports)
    let mut maxima: Vec<(&str, Vec<String>)> = Vec::new();
    for m in &s.maxima {
        let unit = if m.quantity.ends_with("_m") { "µm" } else { "N" };
        let entry = format!("{} {:.4} {unit} at {} rpm", m.direction.short(), m.value, m.speed_rpm);
        match maxima.iter_mut().find(|(q, _)| *q == m.quantity) {
            Some((_, v)) => v.push(entry),
            None => maxima.push((m.quantity.as_str(), vec![entry])),
        }
    }
    for (q, v) in &maxima {
        let what = if q.ends_with("_m") { "max PPV" } else { "max |F|" };
        let _ = writeln!(o, "  {what:<12} {q:<14} {}", v.join("; "));
    }
    if c.failed_points.is_empty() {
        let _ = writeln!(o, "  failed       none");
    }
    for f in &c.failed_points {
        let _ = writeln!(
            o,
            "  failed       case {} {} {} rpm: {} ({})",
            f.case_id, f.direction, f.speed_rpm, f.kind, f.message
        );
    }
    match (c.agrees, &c.stored) {
        (None, _) | (_, None) => {
            let _ = writeln!(o, "  stored /sweep: none for this damper");
        }
        (Some(true), _) => {
            let _ = writeln!(o, "  stored /sweep: identical to the recomputed one");
        }
        (Some(false), _) => {
            let _ = writeln!(
                o,
                "  stored /sweep: DIFFERS from the recomputed one in {} fields:",
                c.differences.len()
            );
            for d in &c.differences {
                let _ = writeln!(o, "    {}:", d.field);
                for v in &d.only_stored {
                    let _ = writeln!(o, "      stored only:     {v}");
                }
                for v in &d.only_recomputed {
                    let _ = writeln!(o, "      recomputed only: {v}");
                }
                if d.only_stored.is_empty() && d.only_recomputed.is_empty() {
                    let _ = writeln!(o, "      the same entries in another order");
                }
            }
        }
    }
    for n in &c.notes {
        let _ = writeln!(o, "  note: {n}");
    }
    o
}

/// The bistable ranges of a damper to shade in figures: the stored `/sweep` (the producer's), else the
/// recomputed one.
pub fn bistable_ranges_rpm(checks: &[SweepCheck], damper: &str) -> Vec<(f64, f64)> {
    checks
        .iter()
        .find(|c| c.damper == damper)
        .map(|c| {
            c.stored
                .as_ref()
                .unwrap_or(&c.recomputed)
                .bistable_ranges
                .iter()
                .map(|r| (r.lo_rpm, r.hi_rpm))
                .collect()
        })
        .unwrap_or_default()
}
