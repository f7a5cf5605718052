//! The sweep table of a study, recomputed from the stored cases (one table per damper variant).
//!
//! Rules (documented in the README; thresholds are constants here):
//! * a case's *attractor label* is its recorded motion class with the period (`period-2`), `failed` for a
//!   failed point;
//! * *class ranges*: maximal runs of consecutive speeds of one direction with the same label;
//! * *bistable ranges*: maximal runs of speeds where the forward and the backward case differ: another
//!   label, or a PPV of any lateral coordinate differing by more than [`BISTABLE_PPV_RELATIVE`] of the
//!   larger;
//! * *jumps*: between consecutive speeds of one direction, a lateral PPV changing by more than
//!   [`JUMP_RELATIVE`] of the larger of the two values (and by more than [`JUMP_FLOOR_OF_MAX`] of the
//!   sweep's largest PPV of that coordinate);
//! * *bifurcation events*: between consecutive speeds of one direction, the Floquet classification of the
//!   attractor changing from none to a bifurcation, or a period-n orbit becoming period-2n (a period
//!   doubling);
//! * the largest PPV per coordinate and, where recorded (schema 2), the largest transmitted support force.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use gearsfd::record::Bifurcation;
use serde::Serialize;
use serde_json::Value;

use crate::cases::{CaseData, LATERAL, Scan};
use crate::summary::class_name;

/// Forward and backward PPV differing by more than this share of the larger: different attractors.
pub const BISTABLE_PPV_RELATIVE: f64 = 0.05;
/// A PPV change between consecutive speeds by more than this share of the larger value is a jump.
pub const JUMP_RELATIVE: f64 = 0.5;
/// … if it also exceeds this share of the sweep's largest PPV of the coordinate.
pub const JUMP_FLOOR_OF_MAX: f64 = 0.05;

/// A labelled speed range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Range {
    /// Direction (`forward`, `backward`, or `both` for bistable ranges).
    pub direction: String,
    /// Label (class, `chaotic`, `bistable`).
    pub label: String,
    /// Lowest speed in rpm.
    pub lo_rpm: f64,
    /// Highest speed in rpm.
    pub hi_rpm: f64,
}

/// A jump of the response between consecutive speeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JumpRow {
    /// Direction.
    pub direction: String,
    /// Coordinate.
    pub coordinate: String,
    /// Speed before the jump.
    pub from_rpm: f64,
    /// Speed after the jump.
    pub to_rpm: f64,
    /// PPV before in µm.
    pub from_ppv_um: f64,
    /// PPV after in µm.
    pub to_ppv_um: f64,
}

/// A bifurcation located between two speeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventRow {
    /// Direction.
    pub direction: String,
    /// Bifurcation (`saddle_node`, `period_doubling`, `neimark_sacker`).
    pub bifurcation: String,
    /// Lower speed.
    pub lo_rpm: f64,
    /// Upper speed.
    pub hi_rpm: f64,
}

/// A maximum over the sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaxRow {
    /// Quantity (coordinate name or `support_force_n`).
    pub quantity: String,
    /// Value (µm or N).
    pub value: f64,
    /// Speed in rpm.
    pub speed_rpm: f64,
    /// Direction.
    pub direction: String,
}

/// The recomputed sweep table of one damper variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepTable {
    /// Damper variant.
    pub damper: String,
    /// Speeds in rpm (increasing).
    pub speeds_rpm: Vec<f64>,
    /// Class ranges per direction.
    pub class_ranges: Vec<Range>,
    /// Chaotic ranges per direction.
    pub chaotic_ranges: Vec<Range>,
    /// Bistable ranges.
    pub bistable_ranges: Vec<Range>,
    /// Jumps.
    pub jumps: Vec<JumpRow>,
    /// Bifurcation events.
    pub events: Vec<EventRow>,
    /// Largest PPV per lateral coordinate, and the largest support force where recorded.
    pub maxima: Vec<MaxRow>,
    /// The producer's `/sweep` bistable ranges for this variant, if stored (for comparison).
    pub stored_bistable_ranges_rpm: Option<Vec<[f64; 2]>>,
}

/// The attractor label of a case: `period-n`, `quasi_periodic`, `chaotic`, `unclassified`, `failed`,
/// `unfinished`.
pub fn label(c: &CaseData) -> String {
    if c.failure.is_some() {
        return "failed".into();
    }
    match &c.summary {
        None => "unfinished".into(),
        Some(s) => match (s.motion_class, s.period_n) {
            (gearsfd::record::MotionClass::Periodic, Some(n)) => format!("period-{n}"),
            (m, _) => class_name(m).into(),
        },
    }
}

fn ppv(c: &CaseData, name: &str) -> Option<f64> {
    c.summary.as_ref().and_then(|s| s.ppv_um.get(name).copied())
}

fn runs(points: &[(f64, String)], direction: &str, keep: impl Fn(&str) -> bool) -> Vec<Range> {
    let mut out: Vec<Range> = Vec::new();
    let mut prev_label: Option<&str> = None;
    for (speed, l) in points {
        if !keep(l) {
            prev_label = None;
            continue;
        }
        match (prev_label, out.last_mut()) {
            (Some(p), Some(last)) if p == l => last.hi_rpm = *speed,
            _ => out.push(Range {
                direction: direction.into(),
                label: l.clone(),
                lo_rpm: *speed,
                hi_rpm: *speed,
            }),
        }
        prev_label = Some(l);
    }
    out
}

/// The largest transmitted support force in N a schema-2 summary stores (`support_force`), if any.
pub fn support_force_max_n(c: &CaseData) -> Option<f64> {
    fn walk(v: &Value, best: &mut Option<f64>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    if k.starts_with("max")
                        && let Some(f) = x.as_f64()
                    {
                        *best = Some(best.map_or(f, |b: f64| b.max(f)));
                    } else {
                        walk(x, best);
                    }
                }
            }
            Value::Array(a) => a.iter().for_each(|x| walk(x, best)),
            _ => {}
        }
    }
    let mut best = None;
    walk(c.summary_json.get("support_force")?, &mut best);
    best
}

fn bifurcation_word(b: Bifurcation) -> Option<&'static str> {
    match b {
        Bifurcation::None => None,
        Bifurcation::SaddleNode => Some("saddle_node"),
        Bifurcation::PeriodDoubling => Some("period_doubling"),
        Bifurcation::NeimarkSacker => Some("neimark_sacker"),
        Bifurcation::Marginal => Some("marginal"),
    }
}

/// Recompute the sweep table of every damper variant of a scan.
pub fn sweep_tables(scan: &Scan) -> Vec<SweepTable> {
    let mut by_damper: BTreeMap<String, Vec<&CaseData>> = BTreeMap::new();
    for c in &scan.cases {
        by_damper.entry(c.damper()).or_default().push(c);
    }
    by_damper.into_iter().map(|(damper, cases)| table(scan, &damper, &cases)).collect()
}

fn table(scan: &Scan, damper: &str, cases: &[&CaseData]) -> SweepTable {
    let mut speeds: Vec<f64> = cases.iter().map(|c| c.speed_rpm()).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let mut t = SweepTable {
        damper: damper.to_owned(),
        speeds_rpm: speeds.clone(),
        class_ranges: Vec::new(),
        chaotic_ranges: Vec::new(),
        bistable_ranges: Vec::new(),
        jumps: Vec::new(),
        events: Vec::new(),
        maxima: Vec::new(),
        stored_bistable_ranges_rpm: None,
    };
    let mut dirs: BTreeMap<&str, Vec<&CaseData>> = BTreeMap::new();
    for c in cases {
        dirs.entry(c.direction()).or_default().push(c);
    }
    for list in dirs.values_mut() {
        list.sort_by(|a, b| a.speed_rpm().total_cmp(&b.speed_rpm()));
    }
    let max_of = |name: &str| cases.iter().filter_map(|c| ppv(c, name)).fold(0.0f64, f64::max);
    for (dir, list) in &dirs {
        let points: Vec<(f64, String)> = list.iter().map(|c| (c.speed_rpm(), label(c))).collect();
        t.class_ranges.extend(runs(&points, dir, |_| true));
        t.chaotic_ranges.extend(runs(&points, dir, |l| l == "chaotic"));
        // jumps and events in the order of the sweep (decreasing speed for a backward sweep)
        let mut in_order: Vec<&CaseData> = list.clone();
        if *dir == "backward" {
            in_order.reverse();
        }
        for w in in_order.windows(2) {
            let (a, b) = (w[0], w[1]);
            for name in LATERAL {
                if let (Some(pa), Some(pb)) = (ppv(a, name), ppv(b, name)) {
                    let big = pa.max(pb);
                    if (pb - pa).abs() > JUMP_RELATIVE * big
                        && (pb - pa).abs() > JUMP_FLOOR_OF_MAX * max_of(name)
                    {
                        t.jumps.push(JumpRow {
                            direction: (*dir).into(),
                            coordinate: name.into(),
                            from_rpm: a.speed_rpm(),
                            to_rpm: b.speed_rpm(),
                            from_ppv_um: pa,
                            to_ppv_um: pb,
                        });
                    }
                }
            }
            let fa = a.main_floquet().and_then(|f| bifurcation_word(f.bifurcation));
            let fb = b.main_floquet().and_then(|f| bifurcation_word(f.bifurcation));
            let doubled = match (&a.summary, &b.summary) {
                (Some(sa), Some(sb)) => {
                    matches!((sa.period_n, sb.period_n), (Some(n), Some(m)) if m == 2 * n)
                }
                _ => false,
            };
            let kind = match (fa, fb) {
                (None, Some(k)) => Some(k),
                _ if doubled => Some("period_doubling"),
                _ => None,
            };
            if let Some(k) = kind {
                let (lo, hi) = (a.speed_rpm().min(b.speed_rpm()), a.speed_rpm().max(b.speed_rpm()));
                t.events.push(EventRow {
                    direction: (*dir).into(),
                    bifurcation: k.into(),
                    lo_rpm: lo,
                    hi_rpm: hi,
                });
            }
        }
    }
    if let (Some(fwd), Some(bwd)) = (dirs.get("forward"), dirs.get("backward")) {
        let mut points = Vec::new();
        for &s in &speeds {
            let f = fwd.iter().find(|c| c.speed_rpm() == s);
            let b = bwd.iter().find(|c| c.speed_rpm() == s);
            let differ = match (f, b) {
                (Some(f), Some(b)) => {
                    label(f) != label(b)
                        || LATERAL.iter().any(|n| match (ppv(f, n), ppv(b, n)) {
                            (Some(x), Some(y)) => (x - y).abs() > BISTABLE_PPV_RELATIVE * x.max(y),
                            _ => false,
                        })
                }
                _ => false,
            };
            points.push((s, if differ { "bistable".to_owned() } else { String::new() }));
        }
        t.bistable_ranges = runs(&points, "both", |l| l == "bistable");
    }
    for name in LATERAL {
        if let Some(best) =
            cases.iter().filter_map(|c| ppv(c, name).map(|p| (p, c))).max_by(|a, b| a.0.total_cmp(&b.0))
        {
            t.maxima.push(MaxRow {
                quantity: name.into(),
                value: best.0,
                speed_rpm: best.1.speed_rpm(),
                direction: best.1.direction().into(),
            });
        }
    }
    if let Some(best) =
        cases.iter().filter_map(|c| support_force_max_n(c).map(|f| (f, c))).max_by(|a, b| a.0.total_cmp(&b.0))
    {
        t.maxima.push(MaxRow {
            quantity: "support_force_n".into(),
            value: best.0,
            speed_rpm: best.1.speed_rpm(),
            direction: best.1.direction().into(),
        });
    }
    let labels: Vec<String> = cases.iter().filter_map(|c| c.info.as_ref().map(|i| i.label.clone())).collect();
    t.stored_bistable_ranges_rpm = scan
        .sweeps
        .iter()
        .find(|s| labels.contains(&s.label) || s.label == damper)
        .map(|s| s.bistable_ranges.iter().map(|r| [r.lo_rpm, r.hi_rpm]).collect());
    t
}

fn ranges_text(r: &[Range]) -> String {
    if r.is_empty() {
        return "none".into();
    }
    r.iter()
        .map(|x| {
            let span = if x.lo_rpm == x.hi_rpm {
                format!("{}", x.lo_rpm)
            } else {
                format!("{}–{}", x.lo_rpm, x.hi_rpm)
            };
            if x.label == "bistable" || x.label == "chaotic" {
                format!("{} {span} rpm", x.direction)
            } else {
                format!("{} {span} rpm {}", x.direction, x.label)
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The table as text.
pub fn render_text(t: &SweepTable) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "sweep, damper {} ({} speeds):", t.damper, t.speeds_rpm.len());
    let _ = writeln!(o, "  classes    {}", ranges_text(&t.class_ranges));
    let _ = writeln!(o, "  chaotic    {}", ranges_text(&t.chaotic_ranges));
    let _ = writeln!(o, "  bistable   {}", ranges_text(&t.bistable_ranges));
    if let Some(s) = &t.stored_bistable_ranges_rpm {
        let _ = writeln!(o, "             (stored /sweep: {s:?})");
    }
    if t.jumps.is_empty() {
        let _ = writeln!(o, "  jumps      none");
    }
    for j in &t.jumps {
        let _ = writeln!(
            o,
            "  jump       {} {} {}→{} rpm: {:.3} → {:.3} µm",
            j.direction, j.coordinate, j.from_rpm, j.to_rpm, j.from_ppv_um, j.to_ppv_um
        );
    }
    if t.events.is_empty() {
        let _ = writeln!(o, "  events     none");
    }
    for e in &t.events {
        let _ = writeln!(
            o,
            "  event      {} {} between {} and {} rpm",
            e.direction, e.bifurcation, e.lo_rpm, e.hi_rpm
        );
    }
    for m in &t.maxima {
        let unit = if m.quantity.ends_with("_n") { "N" } else { "µm" };
        let _ = writeln!(
            o,
            "  max        {} {:.4} {unit} at {} rpm ({})",
            m.quantity, m.value, m.speed_rpm, m.direction
        );
    }
    o
}
