//! Stability maps (`gearsfd map`) and their shards (`--shard I/N`, `gearsfd merge`) on small plans: the key
//! path on the configuration, the shard partition, every grid value validated before anything runs, merged
//! shards equal to the unsharded recording, refused merges (other map, missing or cut shard, output =
//! input), and a cage-stiffness map whose PPV peak follows the linearised natural frequency.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::config::{ConfigToml, RunConfig, vary};
use gearsfd::model::modes::damped_modes;
use gearsfd::record::CaseChain;
use gearsfd::record::equal::compare;
use gearsfd::record::{MapResult, Reader};
use gearsfd::results::modes::{critical_speeds, modes_for};
use gearsfd::results::plan::{Plan, PlanKind, PointOptions, Shard};
use gearsfd::sweep::map::map_plan;
use gearsfd::vocab::{DamperKind, Direction};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn gearsfd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd")).args(args).output().unwrap()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearsfd-map-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn vary_sets_real_keys_through_index_paths() {
    let t = ConfigToml::default();
    let v = vary(&t, "sfd.clearance_m", 1.2e-4).unwrap();
    assert_eq!(v.sfd.clearance_m, 1.2e-4);
    assert_eq!(ConfigToml { sfd: t.sfd.clone(), ..v.clone() }, t, "nothing else changes");
    let v = vary(&t, "supports.cage_stiffness_n_m[*]", 3e7).unwrap();
    assert_eq!(v.supports.cage_stiffness_n_m, [3e7, 3e7]);
    let v = vary(&t, "supports.cage_stiffness_n_m[1]", 3e7).unwrap();
    assert_eq!(v.supports.cage_stiffness_n_m, [t.supports.cage_stiffness_n_m[0], 3e7]);
    let v = vary(&t, "mesh.ste_harmonics_m[0][0]", 7e-6).unwrap();
    assert_eq!(v.mesh.ste_harmonics_m[0][0], 7e-6);
    assert_eq!(v.mesh.ste_harmonics_m[1], t.mesh.ste_harmonics_m[1]);
    let v = vary(&t, "mesh.ste_harmonics_m[*][*]", 7e-6).unwrap();
    assert!(v.mesh.ste_harmonics_m.iter().flatten().all(|x| *x == 7e-6));
    // the input torque carries the balanced output torque along: the configuration stays valid
    let v = vary(&t, "load.input_torque_n_m", 150.0).unwrap();
    let cfg = RunConfig::from_toml(v.clone()).unwrap();
    assert!((v.load.output_torque_n_m - cfg.gears.balanced_output_torque_n_m()).abs() < 1e-12);
    assert!((v.load.output_torque_n_m / t.load.output_torque_n_m - 1.5).abs() < 1e-12);
    // what cannot be varied, named with the key
    for (key, needle) in [
        ("gears.teeth[0]", "integer key"),
        ("sfd.clearance", "has no key \"clearance\""),
        ("supports.cage_stiffness_n_m", "add an index"),
        ("supports.cage_stiffness_n_m[2]", "index out of range"),
        ("sfd.clearance_m[0]", "not an array"),
        ("study.bistable_tolerance", "only keys of the sections"),
        ("sfd.ends", "not a number"),
        ("clearance_m", "SECTION.KEY"),
    ] {
        let e = vary(&t, key, 1.0).unwrap_err().to_string();
        assert!(e.contains(needle), "{key}: {e}");
    }
}

fn plan_of(key: &str, grid: &str, dampers: &[DamperKind], speeds: &str) -> Plan {
    let mut t = ConfigToml::default();
    let [lo, hi, step]: [f64; 3] =
        speeds.split(':').map(|s| s.parse().unwrap()).collect::<Vec<_>>().try_into().unwrap();
    (t.sweep.speed_min_rpm, t.sweep.speed_max_rpm, t.sweep.speed_step_rpm) = (lo, hi, step);
    let dirs = [Direction::Forward, Direction::Backward];
    map_plan(&t, key, grid, dampers, &dirs, PointOptions::default()).unwrap().1
}

/// The largest shard cost of the best split of `costs` into `n` shards, by enumeration.
fn best_split(costs: &[u64], n: usize) -> u64 {
    fn go(costs: &[u64], load: &mut Vec<u64>, best: &mut u64) {
        let Some((&c, rest)) = costs.split_first() else {
            *best = (*best).min(*load.iter().max().unwrap());
            return;
        };
        for k in 0..load.len() {
            // shards are interchangeable: only try the first empty one
            if load[k] == 0 && load[..k].contains(&0) {
                continue;
            }
            load[k] += c;
            if load[k] < *best {
                go(rest, load, best);
            }
            load[k] -= c;
        }
    }
    let mut best = u64::MAX;
    go(costs, &mut vec![0; n], &mut best);
    best
}

#[test]
fn shards_partition_the_chains_keep_twins_together_and_balance_the_cost() {
    use DamperKind::{Linear, None, Sfd};
    let plans = [
        // the no-SFD chains of an sfd.* map are planned once: one cheap twin group and 9 dear ones
        plan_of("sfd.clearance_m", "80e-6:250e-6:9", &[Sfd, None], "2000:6000:400"),
        // every damper depends on the cage stiffness: 3 × 5 groups of costs 5 : 1 : 1
        plan_of("supports.cage_stiffness_n_m[*]", "log:3e7:8e7:5", &[Sfd, None, Linear], "2000:4000:500"),
        // a study: one group per damper
        Plan::new(
            PlanKind::Study,
            &RunConfig::default(),
            &[Sfd, None],
            &[Direction::Forward, Direction::Backward],
            PointOptions::default(),
        )
        .unwrap(),
    ];
    assert_eq!(plans[0].chains.len(), 2 * 9 + 2, "the no-SFD twins are planned once");
    assert_eq!(plans[1].chains.len(), 2 * 15);
    for plan in &plans {
        let twins = plan.twins();
        let cost = |chains: &[u32]| chains.iter().map(|&c| plan.chains[c as usize].cost()).sum::<u64>();
        let group_costs: Vec<u64> = twins.iter().map(|g| cost(g)).collect();
        let total: u64 = group_costs.iter().sum();
        let dearest = *group_costs.iter().max().unwrap();
        for n in 1..=7u32 {
            let shards: Vec<Vec<u32>> = (0..n).map(|i| plan.shard(Shard { index: i, count: n })).collect();
            assert_eq!(shards, plan.shard_groups(n), "deterministic");
            // every chain in exactly one shard
            let mut all: Vec<u32> = shards.iter().flatten().copied().collect();
            all.sort_unstable();
            assert_eq!(all, (0..plan.chains.len() as u32).collect::<Vec<_>>(), "N = {n}");
            // twins together
            for g in &twins {
                let holder = shards.iter().position(|s| s.contains(&g[0])).unwrap();
                assert!(g.iter().all(|c| shards[holder].contains(c)), "N = {n}: twins {g:?} split");
            }
            // balance: Graham's bound (largest ≤ total/N + dearest group) and within 4/3 of the best split
            let largest = shards.iter().map(|s| cost(s)).max().unwrap();
            assert!(largest as f64 <= total as f64 / f64::from(n) + dearest as f64, "N = {n}");
            if twins.len() <= 12 {
                let best = best_split(&group_costs, n as usize);
                assert!(3 * largest <= 4 * best, "N = {n}: largest shard {largest}, best split {best}");
            }
        }
    }
    // the clearance map at N = 2: 9 SFD groups of cost 5 and one no-SFD group of cost 1 (× points)
    let p = &plans[0];
    let loads: Vec<u64> =
        p.shard_groups(2).iter().map(|s| s.iter().map(|&c| p.chains[c as usize].cost()).sum()).collect();
    let per = 2 * p.speeds_rpm.len() as u64;
    assert_eq!(loads, vec![5 * 5 * per, 4 * 5 * per + per], "LPT: 5 groups and 4 + the cheap one");
}

#[test]
fn every_grid_value_is_validated_before_anything_runs() {
    let d = dir("invalid");
    let out = d.join("never.mcap");
    // 1e-6 m: the static load closes the film
    let o = gearsfd(&[
        "map",
        "--vary",
        "sfd.clearance_m=1e-6:150e-6:3",
        "--rpm",
        "6000:7000:500",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--vary sfd.clearance_m = 0.000001") && e.contains("close the film"), "{e}");
    assert!(!out.exists() && !gearsfd::record::partial_path(&out).exists(), "nothing created");
    // a key no chosen damper uses
    let o = gearsfd(&["map", "--vary", "sfd.viscosity_pa_s=0.01:0.02:2", "--dampers", "none"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("none of the dampers none uses this key"), "{}", stderr(&o));
    for bad in ["sfd.clearance_m=1:2", "sfd.clearance_m=log:-1:2:3", "sfd.clearance_m=2:1:3", "nonsense"] {
        let o = gearsfd(&["map", "--vary", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
    }
    let o = gearsfd(&["map", "--vary", "sfd.clearance_m=1e-4:2e-4:2", "--shard", "2/2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).ok();
}

/// The rich preset with the small test settings: 100 window periods and stroboscopic points, 32 recorded
/// periods, Lyapunov 50 + 50 periods (extended to at most 200).
fn small_config(d: &Path) -> PathBuf {
    let text = String::from_utf8(gearsfd(&["params", "--preset", "rich"]).stdout).unwrap();
    let mut study = false;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with('[') {
                study = l == "[study]";
            }
            let key = l.split(" = ").next().unwrap_or("");
            match (study, key) {
                (true, "window_periods") => "window_periods = 100".into(),
                (true, "poincare_points") => "poincare_points = 100".into(),
                (true, "recorded_periods") => "recorded_periods = 32".into(),
                (true, "lyapunov_settle_periods") => "lyapunov_settle_periods = 50".into(),
                (true, "lyapunov_periods") => "lyapunov_periods = 50".into(),
                (true, "lyapunov_max_periods") => "lyapunov_max_periods = 200".into(),
                _ => l.to_string(),
            }
        })
        .collect();
    let p = d.join("small.toml");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    p
}

struct Fixture {
    dir: PathBuf,
    cfg: PathBuf,
    unsharded: PathBuf,
    shards: Vec<PathBuf>,
}

const VARY: &str = "sfd.clearance_m=100e-6:150e-6:2";
const RPM: &str = "6000:7000:500";

fn map_args<'a>(cfg: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "map",
        "--config",
        cfg.to_str().unwrap(),
        "--vary",
        VARY,
        "--rpm",
        RPM,
        "--dampers",
        "sfd,none",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ];
    a.extend_from_slice(extra);
    a
}

/// 2 clearances × 3 speeds × 2 directions with the SFD, and the no-SFD pair once: unsharded on two
/// threads, and as 3 shards.
fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let d = dir("merge");
        let cfg = small_config(&d);
        let unsharded = d.join("unsharded.mcap");
        let o = gearsfd(&map_args(&cfg, &unsharded, &["--threads", "2"]));
        assert!(o.status.success(), "{}", stderr(&o));
        let shards: Vec<PathBuf> = (0..3)
            .map(|i| {
                let p = d.join(format!("shard-{i}-of-3.mcap"));
                let s = format!("{i}/3");
                let o = gearsfd(&map_args(&cfg, &p, &["--shard", &s, "--threads", "1"]));
                assert!(o.status.success(), "{}", stderr(&o));
                p
            })
            .collect();
        Fixture { dir: d, cfg, unsharded, shards }
    })
}

fn merge(inputs: &[&Path], out: &Path) -> Output {
    let mut a = vec!["merge"];
    a.extend(inputs.iter().map(|p| p.to_str().unwrap()));
    a.extend(["-o", out.to_str().unwrap(), "--quiet"]);
    gearsfd(&a)
}

#[test]
fn merged_shards_equal_the_unsharded_recording() {
    let f = fixture();
    let u = Reader::open(&f.unsharded).unwrap();
    // the shards hold per-point messages only, each chain in one shard
    let mut points = 0;
    for s in &f.shards {
        let r = Reader::open(s).unwrap();
        let counts = r.topic_counts();
        assert!(!counts.contains_key("/sweep") && !counts.contains_key("/map"), "{counts:?}");
        points += counts.get("/case").copied().unwrap_or(0);
        assert!(r.metadata().unwrap().shard_json.is_some());
    }
    assert_eq!(points, 18, "(2 values × sfd + 1 × none) × 2 directions × 3 speeds");
    let out = f.dir.join("merged.mcap");
    let shards: Vec<&Path> = f.shards.iter().rev().map(PathBuf::as_path).collect();
    let o = merge(&shards, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = Reader::open(&out).unwrap();
    compare(&u, &m).unwrap();
    assert!(m.metadata().unwrap().shard_json.is_none());
    assert_eq!(m.metadata().unwrap().plan_digest, u.metadata().unwrap().plan_digest);
    // the same comparison notices a different map
    assert!(compare(&u, &Reader::open(&f.shards[0]).unwrap()).is_err());

    // what the map holds: one per damper, [value][speed] grids for both directions
    let maps: Vec<MapResult> = u.maps().unwrap();
    assert_eq!(maps.len(), 2);
    assert_eq!(u.topic_counts()["/sweep"], 3, "one per (value, sfd) and one for the no-SFD pair");
    let (sfd, none) = (&maps[0], &maps[1]);
    assert!(sfd.depends_on_key && !none.depends_on_key);
    assert_eq!(sfd.values, vec![100e-6, 150e-6]);
    assert_eq!(sfd.speeds_rpm, vec![6000.0, 6500.0, 7000.0]);
    for m in &maps {
        assert_eq!(m.directions.len(), 2);
        assert_eq!(m.bistable.len(), 2);
        for l in &m.directions {
            assert_eq!(l.cells.len(), 2);
            assert!(l.cells.iter().all(|r| r.len() == 3));
            for c in l.cells.iter().flatten() {
                assert!(!c.failed && c.lambda_1_s.is_some() && c.max_multiplier.is_some());
                assert!(c.ppv_x1_um.unwrap() > 0.0 && c.support_force_max_n.unwrap()[0] > 0.0);
            }
        }
    }
    // the no-SFD rows are one pair of chains; the SFD rows are two
    assert_eq!(none.directions[0].case_ids[0], none.directions[0].case_ids[1]);
    assert_ne!(sfd.directions[0].case_ids[0], sfd.directions[0].case_ids[1]);
    let case = u.case(sfd.directions[1].case_ids[1][0]).unwrap().unwrap();
    assert_eq!(case.chain.as_ref().map(|c| (c.key.as_str(), c.value)), Some(("sfd.clearance_m", 150e-6)));
    assert_eq!(case.speed_rpm, 6000.0);
    assert!(u.case(none.directions[0].case_ids[0][0]).unwrap().unwrap().chain.is_none());
    // the film changes the response: the clearance rows differ
    let ppv = |m: &MapResult, row: usize| m.directions[0].cells[row][1].ppv_y1_um.unwrap();
    assert_ne!(ppv(sfd, 0), ppv(sfd, 1));
}

#[test]
fn merge_refuses_other_maps_missing_or_cut_shards_and_its_own_inputs() {
    let f = fixture();
    let out = f.dir.join("refused.mcap");
    let [s0, s1, s2] = [&f.shards[0], &f.shards[1], &f.shards[2]].map(PathBuf::as_path);
    // a missing shard is named, with the line that reruns it
    let o = merge(&[s0, s2], &out);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("1 of 3 shards missing: shard 1 (not given)"), "{e}");
    let line = e.lines().find(|l| l.trim_start().starts_with("sbatch")).unwrap().trim();
    let expected = format!(
        "sbatch --array=1 --export=ALL,GEARSFD_SHARDS=3 tools/slurm/map.sbatch {} --config {} --vary {VARY} --rpm {RPM} --dampers sfd,none",
        f.dir.display(),
        f.cfg.display()
    );
    assert_eq!(line, expected);
    assert!(!out.exists());
    // a cut shard counts as missing
    let cut = f.dir.join("cut-1-of-3.mcap");
    let bytes = std::fs::read(s1).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let o = merge(&[s0, &cut, s2], &out);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("shard 1 (") && stderr(&o).contains("not finished"), "{}", stderr(&o));
    // a shard of another map (other values of the key) is refused
    let other = f.dir.join("other-1-of-3.mcap");
    let mut a = map_args(&f.cfg, &other, &["--shard", "1/3"]);
    let k = a.iter().position(|x| *x == VARY).unwrap();
    a[k] = "sfd.clearance_m=100e-6:160e-6:2";
    let o = gearsfd(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = merge(&[s0, &other, s2], &out);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("are shards of different maps") && e.contains("the plan"), "{e}");
    // the same shard twice, the output among the inputs
    let o = merge(&[s0, s1, s1, s2], &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("shard 1/3 is given twice"));
    let o = merge(&[s0, s1, s2], s1);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("that is one of the shards"), "{}", stderr(&o));
    // not a shard
    let o = merge(&[&f.unsharded], &out);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("not a shard of a map"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn the_ppv_peak_of_a_cage_stiffness_map_follows_the_linearised_natural_frequency() {
    // Without film, gear 1's lateral response peaks where the stage-2 mesh frequency crosses the mode of
    // the squirrel cages (f ∝ √k_cage); three stiffnesses move that critical speed across five speeds.
    let d = dir("cage");
    let out = d.join("cage.mcap");
    let (grid, step) = ("3300:5300:500", 500.0);
    let o = gearsfd(&[
        "map",
        "--preset",
        "default",
        "--vary",
        "supports.cage_stiffness_n_m[*]=log:3e7:8e7:3",
        "--dampers",
        "none",
        "--rpm",
        grid,
        "--no-lyapunov",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = Reader::open(&out).unwrap();
    let m = &r.maps().unwrap()[0];
    assert!(m.depends_on_key);
    // the linearised modes of each configuration, as recorded in /modes (one per value), equal those of
    // the model on the configuration with that value
    let base = gearsfd::config::presets::toml("default").unwrap();
    let all = r.modes().unwrap();
    assert_eq!(all.len(), m.values.len(), "one /modes per value");
    let modes: Vec<_> = m
        .values
        .iter()
        .map(|&k| {
            let cfg = RunConfig::from_toml(vary(&base, &m.key, k).unwrap()).unwrap();
            let chain = CaseChain { key: m.key.clone(), value: k };
            let recorded = modes_for(&all, Some(&chain)).unwrap().clone();
            assert_eq!(recorded.chain.as_ref(), Some(&chain));
            let f: Vec<f64> = damped_modes(&cfg.gears).unwrap().iter().map(|m| m.frequency_hz).collect();
            assert_eq!(recorded.modes.iter().map(|m| m.frequency_hz).collect::<Vec<_>>(), f);
            recorded
        })
        .collect();
    // the PPV(y1) peak of each row and direction
    let mut peaks = Vec::new();
    for (row, _) in m.values.iter().enumerate() {
        for layer in &m.directions {
            let cells = &layer.cells[row];
            let (k, _) = cells
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.ppv_y1_um.unwrap().total_cmp(&b.1.ppv_y1_um.unwrap()))
                .unwrap();
            peaks.push((row, m.speeds_rpm[k]));
        }
    }
    // the modes that move with the cages (f ∝ √k: ≈ 1.63 over 3e7 … 8e7 N/m), and where each crosses the
    // stage-2 mesh frequency at each stiffness
    let (first, last) = (&modes[0].modes, &modes[modes.len() - 1].modes);
    let cage_modes: Vec<usize> =
        (0..first.len()).filter(|&i| last[i].frequency_hz / first[i].frequency_hz > 1.5).collect();
    assert!(!cage_modes.is_empty());
    let crossing = |mode: usize, row: usize| {
        critical_speeds(&modes[row], 1, 1000.0, 10000.0)
            .iter()
            .find(|c| c.mode == mode && c.stage == 2)
            .map(|c| c.speed_rpm)
    };
    // one cage mode explains every peak within the speed step
    let followed: Vec<usize> = cage_modes
        .iter()
        .copied()
        .filter(|&mode| {
            peaks.iter().all(|&(row, peak)| crossing(mode, row).is_some_and(|c| (peak - c).abs() <= step))
        })
        .collect();
    let table: Vec<String> = peaks
        .iter()
        .map(|&(row, peak)| {
            let c: Vec<String> = cage_modes
                .iter()
                .map(|&i| format!("mode {i}: {:.0}", crossing(i, row).unwrap_or(0.0)))
                .collect();
            format!("k = {:e}: peak {peak} rpm, crossings {}", m.values[row], c.join(", "))
        })
        .collect();
    assert_eq!(followed.len(), 1, "{table:#?}");
    let peaks: Vec<f64> = peaks.iter().map(|p| p.1).collect();
    assert!(peaks.windows(2).all(|w| w[1] >= w[0]) && peaks[0] < peaks[peaks.len() - 1], "{peaks:?}");
    std::fs::remove_dir_all(&d).ok();
}
