//! The only module that knows about threads: the chains of a plan run on worker threads, each chain
//! sequentially (a chain's points depend on each other; chains do not). Workers take the next chain from
//! a queue ordered by estimated cost, so the results do not depend on the thread count: every point is
//! computed from the same inputs whichever thread runs it, and it is recorded in its own slot.

use super::continuation::{ChainStart, run_chain};
use super::gear::GearChain;
use crate::case::{Completion, Interrupt, Setup};
use crate::config::RunConfig;
use crate::produce::ProduceError;
use crate::record::AnyMessage;
use crate::record::thread::WriterStopped;
use crate::results::plan::Plan;
use crate::results::point::GearPoint;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What the chains produced.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleOutcome {
    /// Per chain (plan order): all its points (reused and computed), chain order; empty for chains not
    /// selected.
    pub chains: Vec<Vec<GearPoint>>,
    /// Whether the run was interrupted.
    pub interrupted: bool,
    /// Worker threads that ran chains.
    pub threads_used: usize,
}

/// The configuration and setup of one chain (a map's chains differ in one configuration value).
#[derive(Debug, Clone, Copy)]
pub struct ChainEnv<'a> {
    /// Configuration.
    pub cfg: &'a RunConfig,
    /// Its setup.
    pub setup: &'a Setup,
}

/// Run the chains of `plan` that have an environment (`envs[i]`: chain i's configuration and setup; a
/// chain without one is not part of this run, e.g. of another shard, and keeps its `reused` points) from
/// `starts` (one per chain; `reused` holds the points already in the file) on up to `threads` threads.
/// `emit` records a finished point's group.
#[allow(clippy::too_many_arguments)]
pub fn run_chains(
    envs: &[Option<ChainEnv<'_>>],
    plan: &Plan,
    starts: Vec<ChainStart>,
    reused: Vec<Vec<GearPoint>>,
    emit: &(dyn Fn(Vec<AnyMessage>) -> Result<(), WriterStopped> + Sync),
    on_point: &(dyn Fn() + Sync),
    threads: usize,
    interrupt: &Interrupt,
) -> Result<ScheduleOutcome, ProduceError> {
    let n = plan.chains.len();
    // dearest first: the longest chains start early and the queue ends with cheap ones
    let mut order: Vec<usize> = (0..n).filter(|&i| envs.get(i).is_some_and(Option::is_some)).collect();
    order.sort_by_key(|&i| {
        let c = &plan.chains[i];
        let todo = c.case_ids.len().saturating_sub(starts[i].first) as u64;
        (std::cmp::Reverse(todo * crate::results::plan::point_cost(c.damper)), i)
    });
    let todo = order.len();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Vec<GearPoint>>>> = Mutex::new(vec![None; n]);
    let error: Mutex<Option<ProduceError>> = Mutex::new(None);
    let used = AtomicUsize::new(0);
    let abort = interrupt.child();
    let workers = threads.clamp(1, todo.max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let mut ran = false;
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&i) = order.get(k) else { break };
                    if abort.is_set() {
                        break;
                    }
                    ran = true;
                    let chain = &plan.chains[i];
                    let params: Vec<f64> =
                        chain.case_ids.iter().map(|&c| plan.cases[c as usize].speed_rpm).collect();
                    let Some(ChainEnv { cfg, setup }) = envs[i] else { continue };
                    let mut solver =
                        GearChain { cfg, setup, plan, chain, emit, points: Vec::new(), on_point };
                    let r = run_chain(&mut solver, &params, starts[i].clone(), &abort);
                    match r {
                        Ok(Completion::Done(())) | Ok(Completion::Interrupted) => {
                            let mut points = reused[i].clone();
                            points.extend(solver.points);
                            if let Ok(mut res) = results.lock() {
                                res[i] = Some(points);
                            }
                        }
                        Err(e) => {
                            abort.set();
                            if let Ok(mut slot) = error.lock() {
                                slot.get_or_insert(e);
                            }
                        }
                    }
                }
                if ran {
                    used.fetch_add(1, Ordering::SeqCst);
                }
            });
        }
    });
    if let Some(e) = error.into_inner().ok().flatten() {
        return Err(e);
    }
    let chains = results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .enumerate()
        .map(|(i, r)| r.unwrap_or_else(|| reused[i].clone()))
        .collect();
    Ok(ScheduleOutcome { chains, interrupted: interrupt.is_set(), threads_used: used.into_inner() })
}

/// Evaluate `f(worker, i)` for `i = 0 … n − 1` on up to `threads` worker threads and return the values in
/// index order. Each worker builds its own state with `init` once (e.g. a system and a stepper) and takes
/// the next index from a shared counter; as long as `f(_, i)` depends on `i` alone (not on what the
/// worker computed before), the result does not depend on the thread count (house style §10). A panic
/// in a worker is resumed on the calling thread.
pub fn map_indexed<W, T, I, F>(n: usize, threads: usize, init: I, f: F) -> Vec<T>
where
    T: Send,
    I: Fn() -> W + Sync,
    F: Fn(&mut W, usize) -> T + Sync,
{
    let workers = threads.clamp(1, n.max(1));
    if workers == 1 {
        let mut w = init();
        return (0..n).map(|i| f(&mut w, i)).collect();
    }
    let next = AtomicUsize::new(0);
    let parts: Vec<Vec<(usize, T)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let mut w = init();
                    let mut out = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::SeqCst);
                        if i >= n {
                            break;
                        }
                        out.push((i, f(&mut w, i)));
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| match h.join() {
                Ok(v) => v,
                Err(panic) => std::panic::resume_unwind(panic),
            })
            .collect()
    });
    let mut all: Vec<(usize, T)> = parts.into_iter().flatten().collect();
    all.sort_by_key(|(i, _)| *i);
    all.into_iter().map(|(_, t)| t).collect()
}
