//! Property test of the configuration reader: random mutations of the default configuration — values,
//! types, array lengths and keys — are parsed and validated without a panic, every rejection names a key,
//! and a sample of the accepted ones runs (2 window periods after a 0.01 s transient) to finite output
//! within 2 s each (on two threads). Deterministic (SplitMix64 with a fixed seed): a failure prints the mutated text.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;
use common::SplitMix64;
use gearsfd::case::{CaseError, CaseResult, CaseSpec, Completion, Interrupt, NoSink, Setup, run_case};
use gearsfd::config::{Auto, ConfigToml, Method, RunConfig};
use gearsfd::sfd::EvaluatorMode;
use gearsfd::vocab::DamperKind;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;
use toml::Value;

const MUTATIONS: usize = 2400;
const MAX_RUNS: usize = 100;
const SEED: u64 = 0x5EED_0009;

/// The sections and top-level keys of the configuration, and the unknown keys the mutations add.
const TOP: [&str; 10] =
    ["schema_version", "gears", "mesh", "supports", "sfd", "load", "integrator", "output", "sweep", "study"];
const UNKNOWN: [&str; 3] = ["bogus", "mass_kgs", "Teeth"];

#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Every value's path in `v` (tables, arrays and their elements, leaves).
fn paths(v: &Value, prefix: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                prefix.push(Seg::Key(k.clone()));
                out.push(prefix.clone());
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                prefix.push(Seg::Index(i));
                out.push(prefix.clone());
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn get<'a>(v: &'a Value, path: &[Seg]) -> Option<&'a Value> {
    let mut cur = v;
    for s in path {
        cur = match (s, cur) {
            (Seg::Key(k), Value::Table(t)) => t.get(k)?,
            (Seg::Index(i), Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

fn get_mut<'a>(v: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    let mut cur = v;
    for s in path {
        cur = match (s, cur) {
            (Seg::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Seg::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

fn pick<'a, T>(rng: &mut SplitMix64, xs: &'a [T]) -> &'a T {
    &xs[(rng.next_u64() % xs.len() as u64) as usize]
}

const WORDS: [&str; 23] = [
    "auto",
    "rk4",
    "dopri5",
    "sfd",
    "none",
    "linear",
    "static",
    "seed",
    "open",
    "zero_flux",
    "gumbel",
    "full_film",
    "reynolds",
    "fast",
    "exact",
    "corrected",
    "as_printed",
    "forward",
    "backward",
    "",
    "AUTO",
    "ünïcødé",
    "x x x",
];

fn random_float(rng: &mut SplitMix64, orig: Option<f64>) -> f64 {
    let specials = [
        0.0,
        -0.0,
        -1.0,
        1.0,
        0.5,
        2.0,
        1e300,
        -1e300,
        1e-300,
        1e-9,
        1e6,
        1e12,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MIN_POSITIVE,
        f64::MAX,
    ];
    match (rng.next_u64() % 3, orig) {
        // a plausible edit: the original scaled by 0.5 … 2
        (0 | 1, Some(o)) => o * rng.range(0.5, 2.0),
        _ => *pick(rng, &specials),
    }
}

fn random_int(rng: &mut SplitMix64, orig: Option<i64>) -> i64 {
    let specials = [0, 1, -1, 2, 3, 7, 16, 100, 4096, 100_000, u32::MAX as i64, 1 << 32, i64::MAX, i64::MIN];
    match (rng.next_u64() % 3, orig) {
        (0, Some(o)) => o + (rng.next_u64() % 5) as i64 - 2,
        (1, Some(o)) => o.saturating_mul(2),
        _ => *pick(rng, &specials),
    }
}

/// A value of a type different from `v`'s.
fn other_type(rng: &mut SplitMix64, v: &Value) -> Value {
    loop {
        let c = match rng.next_u64() % 7 {
            0 => Value::String("abc".into()),
            1 => Value::Integer(7),
            2 => Value::Float(0.25),
            3 => Value::Boolean(true),
            4 => Value::Array(vec![Value::Integer(1), Value::Float(2.0)]),
            5 => Value::Array(Vec::new()),
            _ => {
                let mut t = toml::Table::new();
                t.insert("a".into(), Value::Integer(1));
                Value::Table(t)
            }
        };
        if std::mem::discriminant(&c) != std::mem::discriminant(v) {
            return c;
        }
    }
}

/// One random mutation of `root`; returns what it did.
fn mutate(rng: &mut SplitMix64, root: &mut Value) -> String {
    let mut all = Vec::new();
    paths(root, &mut Vec::new(), &mut all);
    let path = pick(rng, &all).clone();
    let name = format!("{path:?}");
    match rng.next_u64() % 10 {
        // values of the same type (most often: these are the mutations that may be accepted)
        0..=4 => {
            let Some(v) = get_mut(root, &path) else { return "none".into() };
            match v {
                Value::Float(x) => *x = random_float(rng, Some(*x)),
                Value::Integer(i) => *i = random_int(rng, Some(*i)),
                Value::String(s) => *s = pick(rng, &WORDS).to_string(),
                Value::Boolean(b) => *b = !*b,
                Value::Array(a) => {
                    for x in a.iter_mut() {
                        match x {
                            Value::Float(f) => *f = random_float(rng, Some(*f)),
                            Value::Integer(i) => *i = random_int(rng, Some(*i)),
                            _ => {}
                        }
                    }
                }
                _ => {}
            }
            format!("value at {name}")
        }
        // a value of another type
        5 => {
            let Some(v) = get_mut(root, &path) else { return "none".into() };
            *v = other_type(rng, v);
            format!("type at {name}")
        }
        // array lengths
        6 => {
            let arrays: Vec<&Vec<Seg>> =
                all.iter().filter(|p| matches!(get(root, p), Some(Value::Array(_)))).collect();
            let path = (*pick(rng, &arrays)).clone();
            let Some(Value::Array(a)) = get_mut(root, &path) else { return "none".into() };
            match rng.next_u64() % 4 {
                0 => {
                    let last = a.last().cloned().unwrap_or(Value::Integer(1));
                    a.push(last);
                }
                1 => {
                    a.pop();
                }
                2 => a.clear(),
                _ => a.push(Value::String("abc".into())),
            }
            format!("length at {path:?}")
        }
        // keys: remove one, add an unknown one, rename one, drop a section
        _ => {
            let tables: Vec<Vec<Seg>> = std::iter::once(Vec::new())
                .chain(all.iter().filter(|p| matches!(get(root, p), Some(Value::Table(_)))).cloned())
                .collect();
            let tpath = pick(rng, &tables).clone();
            let Some(Value::Table(t)) = get_mut(root, &tpath) else { return "none".into() };
            let keys: Vec<String> = t.keys().cloned().collect();
            match rng.next_u64() % 3 {
                0 if !keys.is_empty() => {
                    let k = pick(rng, &keys).clone();
                    t.remove(&k);
                    format!("removed {tpath:?}.{k}")
                }
                1 if !keys.is_empty() => {
                    let k = pick(rng, &keys).clone();
                    let v = t.remove(&k).unwrap();
                    t.insert(format!("{k}_x"), v);
                    format!("renamed {tpath:?}.{k}")
                }
                _ => {
                    let k = pick(rng, &UNKNOWN).to_string();
                    t.insert(k.clone(), Value::Integer(1));
                    format!("added {tpath:?}.{k}")
                }
            }
        }
    }
}

/// Whether the key an error names belongs to the configuration (or is one the mutation added).
fn plausible_key(key: &str) -> bool {
    let first = key.split(['.', '[']).next().unwrap_or("");
    TOP.contains(&first) || UNKNOWN.contains(&first) || TOP.iter().any(|t| first == format!("{t}_x"))
}

/// Every number in the JSON is finite: serde_json writes NaN and ±∞ as null, so a null is allowed only
/// where the summary documents an absent value.
fn assert_finite(v: &serde_json::Value, at: &str, text: &str) {
    const MAY_BE_NULL: [&str; 4] =
        ["film", "squeeze_reynolds_number", "settle_period_n", "max_eccentricity_ratio"];
    match v {
        serde_json::Value::Null => {
            let leaf = at.rsplit('.').next().unwrap_or("");
            let leaf = leaf.split('[').next().unwrap_or(leaf);
            assert!(MAY_BE_NULL.contains(&leaf), "non-finite output at {at}\n--- config ---\n{text}");
        }
        serde_json::Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite), "{at} = {n}"),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                assert_finite(x, &format!("{at}[{i}]"), text);
            }
        }
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                assert_finite(x, &format!("{at}.{k}"), text);
            }
        }
        _ => {}
    }
}

/// The short run of an accepted configuration, or why it is not run (too costly for a unit test).
fn short_run(cfg: &RunConfig) -> Option<RunConfig> {
    let mut t: ConfigToml = cfg.toml.clone();
    t.output.periods = None;
    t.output.window_periods = Some(2);
    t.output.recorded_periods = Some(2);
    t.integrator.transient_s = Auto::Value(0.01);
    t.integrator.max_steps = 400_000;
    let c = RunConfig::from_toml(t).ok()?;
    let sfd_cost = c.sfd.mesh_cost();
    if c.damper == DamperKind::Sfd && (c.sfd.mode == EvaluatorMode::Exact || sfd_cost.table_build_s > 0.3) {
        return None;
    }
    if c.integrator.method == Method::Dopri5 && c.integrator.abstol.min(c.integrator.reltol) < 1e-11 {
        return None;
    }
    Some(c)
}

#[test]
fn random_mutations_of_the_default_configuration_never_panic_and_every_rejection_names_a_key() {
    let start = Instant::now();
    let base: Value = Value::Table(RunConfig::default().to_toml().parse::<toml::Table>().unwrap());
    let mut rng = SplitMix64(SEED);
    let (mut rejected, mut accepted, mut done, mut slowest) = (0usize, 0usize, 0usize, 0.0f64);
    let mut to_run: Vec<(usize, Vec<String>, RunConfig)> = Vec::new();
    let mut failures: std::collections::BTreeMap<String, usize> = Default::default();
    let mut keys_named: std::collections::BTreeSet<String> = Default::default();
    for i in 0..MUTATIONS {
        let mut v = base.clone();
        let n = 1 + rng.next_u64() % 3;
        let what: Vec<String> = (0..n).map(|_| mutate(&mut rng, &mut v)).collect();
        let Ok(text) = toml::to_string(&v) else { continue };
        let parsed = catch_unwind(|| RunConfig::from_toml_str(&text));
        let parsed =
            parsed.unwrap_or_else(|_| panic!("mutation {i} ({what:?}) panicked\n--- config ---\n{text}"));
        let cfg = match parsed {
            Err(e) => {
                rejected += 1;
                let msg = e.to_string();
                let key = e
                    .key()
                    .unwrap_or_else(|| panic!("mutation {i} ({what:?}): `{msg}` names no key\n{text}"));
                assert!(plausible_key(key), "mutation {i} ({what:?}): `{msg}` names `{key}`\n{text}");
                assert!(!msg.contains('\n'), "one line: {msg}");
                assert!(!msg.contains(&"0".repeat(20)), "a huge value is written with an exponent: {msg}");
                keys_named.insert(key.split('[').next().unwrap_or(key).to_string());
                continue;
            }
            Ok(c) => c,
        };
        accepted += 1;
        if to_run.len() < MAX_RUNS
            && let Some(cfg) = short_run(&cfg)
        {
            to_run.push((i, what, cfg));
        }
    }
    // the short runs, on two worker threads (the machine's cores); each is timed on its own
    let parse_s = start.elapsed().as_secs_f64();
    let ran = to_run.len();
    let results: Vec<(usize, f64, Result<Completion<CaseResult>, CaseError>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = to_run
            .chunks(MAX_RUNS.div_ceil(2))
            .map(|chunk| {
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|(i, what, cfg)| {
                            let t0 = Instant::now();
                            let outcome = catch_unwind(AssertUnwindSafe(|| {
                                let setup = Setup::new(cfg)?;
                                let spec = CaseSpec::single(cfg, &setup, 6000.0);
                                run_case(cfg, &setup, &spec, &mut NoSink, &Interrupt::never())
                            }))
                            .unwrap_or_else(|_| {
                                panic!(
                                    "run of mutation {i} ({what:?}) panicked\n--- config ---\n{}",
                                    cfg.to_toml()
                                )
                            });
                            (*i, t0.elapsed().as_secs_f64(), outcome)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers.into_iter().flat_map(|w| w.join().unwrap()).collect()
    });
    for ((i, what, cfg), (j, elapsed, outcome)) in to_run.iter().zip(results) {
        assert_eq!(*i, j);
        slowest = slowest.max(elapsed);
        assert!(elapsed <= 2.0, "run of mutation {i} ({what:?}) took {elapsed:.2} s\n{}", cfg.to_toml());
        match outcome {
            Ok(Completion::Done(r)) => {
                done += 1;
                assert_finite(&serde_json::to_value(&r.summary).unwrap(), "summary", &cfg.to_toml());
                assert!(r.end_state.iter().all(|x| x.is_finite()));
            }
            Ok(Completion::Interrupted) => unreachable!("never interrupted"),
            // a run may fail — with a typed error whose message names what happened, never a panic
            Err(e) => {
                println!("run of mutation {i} ({what:?}) failed: {e}");
                *failures.entry(format!("{:?}", e.kind())).or_default() += 1
            }
        }
    }
    let total = start.elapsed().as_secs_f64();
    println!(
        "{MUTATIONS} mutations: {rejected} rejected, {accepted} accepted; {ran} run ({done} finished, failures \
         {failures:?}), slowest run {slowest:.2} s; {} distinct keys named; {total:.1} s in all ({parse_s:.1} s parsing)",
        keys_named.len()
    );
    assert!(rejected + accepted >= 2000, "at least 2000 mutations checked");
    assert!(accepted >= 2 * MAX_RUNS, "enough accepted mutations to run: {accepted}");
    assert_eq!(ran, MAX_RUNS);
    assert_eq!(done, ran, "every short run finishes: {failures:?}");
    assert!(keys_named.len() >= 60, "the rejections name many different keys: {}", keys_named.len());
    assert!(total <= 60.0, "the property test took {total:.1} s");
}
