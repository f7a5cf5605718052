//! The sweep rules: sweep-level results from the points of a forward and a backward chain — ranges of
//! motion classes, chaotic ranges, bistable ranges, jumps, and bifurcation events along the continued
//! orbit family. Pure functions of the [`PointSummary`]s (built from any model, or from a recording), so
//! the producer and every reader apply the same rules; the refinement by bisection, which integrates,
//! lives in `sweep::refine`.
//!
//! Rules (documented in the recording schemas too):
//! - **Class ranges**: maximal runs of speeds (increasing) with the same class and period n; failed points
//!   split ranges.
//! - **Bistable**: at a grid speed both directions' attractors differ when the classes differ, the periods
//!   differ, both are period-n and the Hausdorff distance between the two n-point sets exceeds
//!   `bistable_tolerance` × the larger attractor size (dimensionless state), or both are non-periodic and
//!   the PPV of some observed coordinate differs by more than `bistable_ppv_tolerance` (relative to the
//!   larger). A range is the first and last of consecutive differing grid speeds.
//! - **Jumps** (per direction, in sweep order): between adjacent points a → b the coordinate with the
//!   largest relative PPV change |Δ|/max(a, b) jumps when that change exceeds `jump_relative` **and** |Δ|
//!   exceeds `jump_trend_factor` × the larger of the neighbouring steps' changes (a discontinuity against
//!   the local trend), unless b's attractor is a's stable periodic orbit continued by Newton (the same
//!   branch: a steep resonance flank between grid speeds, not a jump). When both directions ran, a jump
//!   must also touch a bistable range (a or b inside one): the jump phenomenon is the end of one branch of
//!   a multi-valued response (Kahraman & Singh 1990), so where both directions agree at a and at b the
//!   change is a resonance peak between grid speeds, even if Newton lost the orbit on its flank.
//! - **Events**: between adjacent points whose family orbit is continued (`continued` at the second), a
//!   change between stable (all |μ| < 1) and unstable is an event, typed by the critical multiplier on
//!   the unstable side: real > 0 saddle-node (fold), real < 0 period doubling, complex pair Neimark–Sacker.
//!   Where the family stops continuing at a jump and its last leading multiplier is real and above
//!   1 − `fold_delta`, a fold (saddle-node) is reported too.
//! - **Refinement** (`sweep::refine`) bisects along the family (Newton from the nearest converged orbit):
//!   on stability for a stability change, on convergence for a lost family (Newton fails at a fold, where
//!   M − I is singular).

use super::point::{FamilyPoint, PointSummary};
use crate::analysis::Stability;
use crate::config::RunConfig;
use crate::record::{BifurcationKind, BistableReason};
use crate::vocab::{Direction, MotionClass};

/// Thresholds of the sweep-level rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventOptions {
    /// Hausdorff tolerance relative to the attractor size.
    pub bistable_tolerance: f64,
    /// Relative PPV tolerance for non-periodic attractors.
    pub bistable_ppv_tolerance: f64,
    /// Smallest relative PPV change of a jump (default 0.25).
    pub jump_relative: f64,
    /// A jump's change exceeds this multiple of the neighbouring changes (default 3).
    pub jump_trend_factor: f64,
    /// A lost family's leading multiplier must be real and above 1 − δ to count as a fold (default 0.05).
    pub fold_delta: f64,
    /// |Im μ| ≤ real_tol·|μ| counts as real (as the multiplier classification, 1e-8).
    pub real_tol: f64,
}

impl Default for EventOptions {
    fn default() -> Self {
        Self {
            bistable_tolerance: 1e-3,
            bistable_ppv_tolerance: 0.05,
            jump_relative: 0.25,
            jump_trend_factor: 3.0,
            fold_delta: 0.05,
            real_tol: 1e-8,
        }
    }
}

/// A range of consecutive grid speeds of one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    /// Direction.
    pub dir: Direction,
    /// First and last parameter (increasing).
    pub lo: f64,
    #[allow(missing_docs)]
    pub hi: f64,
}

/// A class range.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassRange {
    /// The range.
    pub range: Range,
    /// Class.
    pub class: MotionClass,
    /// Period n.
    pub period_n: Option<u32>,
}

/// A bistable range.
#[derive(Debug, Clone, PartialEq)]
pub struct Bistable {
    /// First and last differing parameter.
    pub lo: f64,
    #[allow(missing_docs)]
    pub hi: f64,
    /// Why at the first.
    pub reason: BistableReason,
}

/// A jump.
#[derive(Debug, Clone, PartialEq)]
pub struct Jump {
    /// Direction.
    pub dir: Direction,
    /// Parameter before and after (sweep order).
    pub from: f64,
    #[allow(missing_docs)]
    pub to: f64,
    /// Index of the coordinate.
    pub coordinate: usize,
    /// PPV before and after.
    pub from_ppv: f64,
    #[allow(missing_docs)]
    pub to_ppv: f64,
}

/// A bifurcation event.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Direction.
    pub dir: Direction,
    /// The parameter interval (increasing).
    pub lo: f64,
    #[allow(missing_docs)]
    pub hi: f64,
    /// Type.
    pub kind: BifurcationKind,
    /// Stability lost (true) or gained in the sweep direction.
    pub loss: bool,
    /// Found from a lost family (fold) rather than a stability change.
    pub family_lost: bool,
    /// Critical multiplier on the unstable side.
    pub critical: (f64, f64),
    /// Refined parameter and critical multiplier.
    pub refined: Option<(f64, (f64, f64))>,
    /// Index (in sweep order) of the point before the event, for the refinement.
    pub at: usize,
}

/// The maximum of one quantity over one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Maximum {
    /// Direction.
    pub dir: Direction,
    /// Quantity index: observed coordinates first, then the extra quantities.
    pub quantity: usize,
    /// Parameter.
    pub param: f64,
    /// Value.
    pub value: f64,
}

/// Everything computed from the two chains.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SweepEvents {
    /// Class ranges.
    pub class_ranges: Vec<ClassRange>,
    /// Chaotic ranges.
    pub chaotic_ranges: Vec<Range>,
    /// Bistable ranges.
    pub bistable_ranges: Vec<Bistable>,
    /// Jumps.
    pub jumps: Vec<Jump>,
    /// Events.
    pub events: Vec<Event>,
    /// Maxima.
    pub maxima: Vec<Maximum>,
}

/// The thresholds of `cfg`'s `[study]` section.
pub fn event_options(cfg: &RunConfig) -> EventOptions {
    EventOptions {
        bistable_tolerance: cfg.study.bistable_tolerance,
        bistable_ppv_tolerance: cfg.study.bistable_ppv_tolerance,
        ..EventOptions::default()
    }
}

/// Whether a multiplier (re, im) counts as real: |Im μ| ≤ `tol`·|μ|.
pub fn is_real(c: (f64, f64), tol: f64) -> bool {
    c.1.abs() <= tol * c.0.hypot(c.1)
}

fn kind_of(c: (f64, f64), tol: f64) -> BifurcationKind {
    if !is_real(c, tol) {
        BifurcationKind::NeimarkSacker
    } else if c.0 > 0.0 {
        BifurcationKind::SaddleNode
    } else {
        BifurcationKind::PeriodDoubling
    }
}

/// Whether a family orbit is stable (all |μ| < 1).
pub fn stable(f: &FamilyPoint) -> bool {
    f.stability == Stability::Stable
}

/// Hausdorff distance between two finite point sets.
pub fn hausdorff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let d = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt();
    let one_way = |a: &[Vec<f64>], b: &[Vec<f64>]| {
        a.iter().map(|x| b.iter().map(|y| d(x, y)).fold(f64::INFINITY, f64::min)).fold(0.0, f64::max)
    };
    one_way(a, b).max(one_way(b, a))
}

/// Whether two attractors at the same parameter differ (module docs).
pub fn differ(f: &PointSummary, b: &PointSummary, o: &EventOptions) -> Option<BistableReason> {
    if f.class != b.class {
        return Some(BistableReason::Class);
    }
    match (f.class, f.period_n, b.period_n) {
        (MotionClass::Periodic, Some(n), Some(m)) if n != m => Some(BistableReason::Period),
        (MotionClass::Periodic, Some(_), Some(_)) => {
            let h = hausdorff(&f.orbit_points, &b.orbit_points);
            (h > o.bistable_tolerance * f.size.max(b.size)).then_some(BistableReason::Orbit)
        }
        _ => f
            .ppv
            .iter()
            .zip(&b.ppv)
            .any(|(x, y)| (x - y).abs() > o.bistable_ppv_tolerance * x.abs().max(y.abs()))
            .then_some(BistableReason::Amplitude),
    }
}

fn dir_ranges<T: PartialEq + Clone>(points: &[(f64, Option<T>)]) -> Vec<(f64, f64, T)> {
    // `points` in increasing parameter; None = gap (failed or not matching)
    let mut out: Vec<(f64, f64, T)> = Vec::new();
    let mut open: Option<(f64, f64, T)> = None;
    for (p, v) in points {
        match (v, open.as_mut()) {
            (Some(v), Some((_, hi, cur))) if cur == v => *hi = *p,
            (Some(v), _) => {
                if let Some(r) = open.take() {
                    out.push(r);
                }
                open = Some((*p, *p, v.clone()));
            }
            (None, _) => {
                if let Some(r) = open.take() {
                    out.push(r);
                }
            }
        }
    }
    out.extend(open);
    out
}

/// Whether b's attractor is a's stable periodic orbit continued (the same branch): then a steep PPV
/// change is a resonance flank, not a jump.
fn same_branch(a: &PointSummary, b: &PointSummary) -> bool {
    match (&a.family, &b.family) {
        (Some(fa), Some(fb)) => {
            fb.continued
                && stable(fa)
                && stable(fb)
                && a.class == MotionClass::Periodic
                && b.class == MotionClass::Periodic
                && a.period_n == Some(fa.seed.n)
                && b.period_n == Some(fb.seed.n)
        }
        _ => false,
    }
}

fn jumps_of(dir: Direction, pts: &[PointSummary], o: &EventOptions) -> Vec<Jump> {
    let mut out = Vec::new();
    let ok = |i: usize| pts.get(i).filter(|p| !p.failed);
    for i in 0..pts.len().saturating_sub(1) {
        let (Some(a), Some(b)) = (ok(i), ok(i + 1)) else { continue };
        if same_branch(a, b) {
            continue;
        }
        let mut best: Option<(usize, f64)> = None;
        for c in 0..a.ppv.len().min(b.ppv.len()) {
            let delta = (b.ppv[c] - a.ppv[c]).abs();
            let rel = delta / a.ppv[c].abs().max(b.ppv[c].abs()).max(f64::MIN_POSITIVE);
            let prev = if i > 0 { ok(i - 1).map_or(0.0, |p| (a.ppv[c] - p.ppv[c]).abs()) } else { 0.0 };
            let next = ok(i + 2).map_or(0.0, |q| (q.ppv[c] - b.ppv[c]).abs());
            if rel > o.jump_relative
                && delta > o.jump_trend_factor * prev.max(next)
                && best.is_none_or(|(_, r)| rel > r)
            {
                best = Some((c, rel));
            }
        }
        if let Some((c, _)) = best {
            out.push(Jump {
                dir,
                from: a.param,
                to: b.param,
                coordinate: c,
                from_ppv: a.ppv[c],
                to_ppv: b.ppv[c],
            });
        }
    }
    out
}

fn events_of(dir: Direction, pts: &[PointSummary], jumps: &[Jump], o: &EventOptions) -> Vec<Event> {
    let mut out = Vec::new();
    let interval = |a: &PointSummary, b: &PointSummary| (a.param.min(b.param), a.param.max(b.param));
    for i in 0..pts.len().saturating_sub(1) {
        let (a, b) = (&pts[i], &pts[i + 1]);
        if a.failed || b.failed {
            continue;
        }
        let (lo, hi) = interval(a, b);
        let Some(fa) = &a.family else { continue };
        match &b.family {
            Some(fb) if fb.continued => {
                let (sa, sb) = (stable(fa), stable(fb));
                if sa != sb {
                    let unstable = if sa { fb } else { fa };
                    out.push(Event {
                        dir,
                        lo,
                        hi,
                        kind: kind_of(unstable.critical, o.real_tol),
                        loss: sa,
                        family_lost: false,
                        critical: unstable.critical,
                        refined: None,
                        at: i,
                    });
                }
            }
            _ => {
                // the family ended between a and b: its last multiplier, from the approach recorded at b
                let critical = b.family_end.map_or(fa.critical, |(_, c)| c);
                let jump = jumps.iter().any(|j| j.from == a.param && j.to == b.param);
                if jump && is_real(critical, o.real_tol) && critical.0 > 1.0 - o.fold_delta {
                    out.push(Event {
                        dir,
                        lo,
                        hi,
                        kind: BifurcationKind::SaddleNode,
                        loss: true,
                        family_lost: true,
                        critical,
                        refined: None,
                        at: i,
                    });
                }
            }
        }
    }
    out
}

fn maxima_of(dir: Direction, pts: &[PointSummary]) -> Vec<Maximum> {
    let Some(first) = pts.iter().find(|p| !p.failed) else { return Vec::new() };
    let n = first.ppv.len() + first.extra.len();
    (0..n)
        .filter_map(|q| {
            let value = |p: &PointSummary| {
                if q < p.ppv.len() { p.ppv.get(q).copied() } else { p.extra.get(q - p.ppv.len()).copied() }
            };
            let mut best: Option<(f64, f64)> = None;
            // increasing parameter, so ties go to the lowest speed whatever the direction
            let mut order: Vec<&PointSummary> = pts.iter().filter(|p| !p.failed).collect();
            order.sort_by(|a, b| a.param.total_cmp(&b.param));
            for p in order {
                if let Some(v) = value(p)
                    && best.is_none_or(|(_, b)| v > b)
                {
                    best = Some((p.param, v));
                }
            }
            best.map(|(param, value)| Maximum { dir, quantity: q, param, value })
        })
        .collect()
}

/// The sweep-level results of a forward and/or a backward chain (each in its sweep order).
pub fn sweep_events(
    forward: Option<&[PointSummary]>,
    backward: Option<&[PointSummary]>,
    o: &EventOptions,
) -> SweepEvents {
    let mut ev = SweepEvents::default();
    if let (Some(f), Some(b)) = (forward, backward) {
        ev.bistable_ranges = bistable_ranges(f, b, o);
    }
    // with both directions, a jump touches a bistable range (module docs)
    let touches_bistable = |j: &Jump| {
        forward.is_none()
            || backward.is_none()
            || ev.bistable_ranges.iter().any(|r| [j.from, j.to].iter().any(|&p| r.lo <= p && p <= r.hi))
    };
    for (dir, pts) in [(Direction::Forward, forward), (Direction::Backward, backward)] {
        let Some(pts) = pts else { continue };
        let mut inc: Vec<&PointSummary> = pts.iter().collect();
        inc.sort_by(|a, b| a.param.total_cmp(&b.param));
        type Key = (MotionClass, Option<u32>);
        let classes: Vec<(f64, Option<Key>)> =
            inc.iter().map(|p| (p.param, (!p.failed).then_some((p.class, p.period_n)))).collect();
        for (lo, hi, (class, period_n)) in dir_ranges(&classes) {
            ev.class_ranges.push(ClassRange { range: Range { dir, lo, hi }, class, period_n });
        }
        let chaotic: Vec<(f64, Option<bool>)> = inc
            .iter()
            .map(|p| (p.param, (!p.failed && p.class == MotionClass::Chaotic).then_some(true)))
            .collect();
        for (lo, hi, _) in dir_ranges(&chaotic) {
            ev.chaotic_ranges.push(Range { dir, lo, hi });
        }
        let jumps: Vec<Jump> = jumps_of(dir, pts, o).into_iter().filter(|j| touches_bistable(j)).collect();
        ev.events.extend(events_of(dir, pts, &jumps, o));
        ev.jumps.extend(jumps);
        ev.maxima.extend(maxima_of(dir, pts));
    }
    ev
}

/// The bistable ranges of a forward and a backward chain (module docs).
fn bistable_ranges(f: &[PointSummary], b: &[PointSummary], o: &EventOptions) -> Vec<Bistable> {
    let mut per_param: Vec<(f64, Option<BistableReason>)> = f
        .iter()
        .filter(|p| !p.failed)
        .filter_map(|p| {
            b.iter()
                .find(|q| !q.failed && (q.param - p.param).abs() <= 1e-9 * p.param.abs().max(1.0))
                .map(|q| (p.param, differ(p, q, o)))
        })
        .collect();
    per_param.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::new();
    let mut open: Option<Bistable> = None;
    for (p, d) in per_param {
        match (d, open.as_mut()) {
            (Some(_), Some(r)) => r.hi = p,
            (Some(reason), None) => open = Some(Bistable { lo: p, hi: p, reason }),
            (None, _) => out.extend(open.take()),
        }
    }
    out.extend(open);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Period-1 points at parameters 1…5 with the PPVs `ppv` and one-point orbits `orbit`, no family.
    fn chain(ppv: &[f64], orbit: &[f64], backward: bool) -> Vec<PointSummary> {
        let mut pts: Vec<PointSummary> = ppv
            .iter()
            .zip(orbit)
            .enumerate()
            .map(|(i, (&p, &x))| PointSummary {
                param: (i + 1) as f64,
                id: i as u32,
                failed: false,
                class: MotionClass::Periodic,
                period_n: Some(1),
                ppv: vec![p],
                orbit_points: vec![vec![x]],
                size: 1.0,
                family: None,
                extra: vec![],
                settled: true,
                family_end: None,
            })
            .collect();
        if backward {
            pts.reverse();
        }
        pts
    }

    #[test]
    fn a_steep_step_is_a_jump_only_next_to_a_bistable_range() {
        // PPV 1.05 → 4.0 between parameters 2 and 3: 74 % and 29 × the neighbouring changes
        let ppv = [1.0, 1.05, 4.0, 4.1, 4.15];
        let o = EventOptions::default();
        // both directions on the same attractors: a resonance flank, no jump
        let f = chain(&ppv, &ppv, false);
        let b = chain(&ppv, &ppv, true);
        let ev = sweep_events(Some(&f), Some(&b), &o);
        assert!(ev.bistable_ranges.is_empty());
        assert!(ev.jumps.is_empty(), "{:?}", ev.jumps);
        // one direction only: nothing to compare with, the step is a jump
        let ev = sweep_events(Some(&f), None, &o);
        assert_eq!(ev.jumps.len(), 1);
        assert_eq!((ev.jumps[0].from, ev.jumps[0].to), (2.0, 3.0));
        // the backward attractor differs at 2 (orbit 1.05 against 3.0): bistable there, the forward step
        // from 2 to 3 is the end of a branch
        let mut orbit = ppv;
        orbit[1] = 3.0;
        let b = chain(&ppv, &orbit, true);
        let ev = sweep_events(Some(&f), Some(&b), &o);
        assert_eq!(ev.bistable_ranges.iter().map(|r| (r.lo, r.hi)).collect::<Vec<_>>(), [(2.0, 2.0)]);
        let fj: Vec<(f64, f64)> =
            ev.jumps.iter().filter(|j| j.dir == Direction::Forward).map(|j| (j.from, j.to)).collect();
        assert_eq!(fj, [(2.0, 3.0)]);
    }
}
