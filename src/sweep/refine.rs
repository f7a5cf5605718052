//! The refinement of sweep-level events along the continued orbit family (it integrates, so it is not
//! one of the pure rules of `results::rules`): bisection by Newton shooting from the nearest converged
//! orbit — on stability for a stability change, on convergence where the family is lost (Newton fails at
//! a fold, where M − I is singular) — and the approach to where a family ended.

use crate::analysis::{Multipliers, Stability};
use crate::results::point::{FamilySeed, PointSummary};
use crate::results::rules::{SweepEvents, stable};
use crate::vocab::Direction;

/// Family orbits at arbitrary parameter values, for the refinement.
pub trait FamilyShooter {
    /// Error of a shot.
    type Error;
    /// Continue `seed` to `param` by Newton shooting: the converged orbit's seed and multipliers.
    fn family_at(
        &mut self,
        param: f64,
        seed: &FamilySeed,
    ) -> Result<Option<(FamilySeed, Multipliers)>, Self::Error>;
}

/// Bisect between a converged family orbit (`seed`, at `seed.param`) and a parameter `to` where Newton
/// no longer converges from it, continuing the orbit as the bracket shrinks, until the bracket is below
/// `tol`: the last converged parameter, its seed and multipliers (at a fold the branch ends there and
/// the critical multiplier approaches +1).
pub fn approach_family_end<S: FamilyShooter + ?Sized>(
    shooter: &mut S,
    seed: &FamilySeed,
    to: f64,
    tol: f64,
) -> Result<Option<(f64, FamilySeed, Multipliers)>, S::Error> {
    let (mut near, mut far) = (seed.param, to);
    let mut seed = seed.clone();
    let mut last = None;
    let mut iterations = 0;
    while (far - near).abs() > tol && iterations < 60 {
        iterations += 1;
        let mid = 0.5 * (near + far);
        match shooter.family_at(mid, &seed)? {
            Some((s, m)) => {
                near = mid;
                seed = s;
                last = Some(m);
            }
            None => far = mid,
        }
    }
    Ok(last.map(|m| (near, seed, m)))
}

/// Refine every event of `ev` by bisection along the family until the bracket is below `tol` (in the
/// parameter). `chains` gives each direction's points in sweep order (as passed to [`sweep_events`]).
pub fn refine<S: FamilyShooter>(
    ev: &mut SweepEvents,
    forward: Option<&[PointSummary]>,
    backward: Option<&[PointSummary]>,
    shooter: &mut S,
    tol: f64,
) -> Result<(), S::Error> {
    for e in &mut ev.events {
        let Some(pts) = (match e.dir {
            Direction::Forward => forward,
            Direction::Backward => backward,
        }) else {
            continue;
        };
        let (a, b) = (&pts[e.at], &pts[e.at + 1]);
        let Some(fa) = &a.family else { continue };
        if e.family_lost {
            if let Some((at, _, m)) = approach_family_end(shooter, &fa.seed, b.param, tol)? {
                e.refined = Some((at, (m.critical.re, m.critical.im)));
            }
            continue;
        }
        // `near`: parameter and seed of the last converged orbit on the side of `a`; `far`: the other end.
        let (mut near_p, mut seed, mut far_p) = (a.param, fa.seed.clone(), b.param);
        let mut near_critical = fa.critical;
        let stable_a = stable(fa);
        let mut far_critical = b.family.as_ref().map_or(fa.critical, |f| f.critical);
        let mut iterations = 0;
        while (far_p - near_p).abs() > tol && iterations < 60 {
            iterations += 1;
            let mid = 0.5 * (near_p + far_p);
            match shooter.family_at(mid, &seed)? {
                Some((s, m)) => {
                    let c = (m.critical.re, m.critical.im);
                    let same_side = e.family_lost || ((m.stability == Stability::Stable) == stable_a);
                    if same_side {
                        near_p = mid;
                        seed = s;
                        near_critical = c;
                    } else {
                        far_p = mid;
                        far_critical = c;
                    }
                }
                None => far_p = mid,
            }
        }
        let critical = if e.family_lost || !stable_a { near_critical } else { far_critical };
        let at = if e.family_lost { near_p } else { 0.5 * (near_p + far_p) };
        e.refined = Some((at, critical));
    }
    Ok(())
}
