//! A map on a real Slurm cluster, as a user runs it: `tools/slurm/map.sbatch` as a job array (one shard
//! per task), `tools/slurm/merge.sbatch` submitted with `--dependency=afterok:<array job>`, waited for with
//! `sbatch --wait`; the merged recording equals the unsharded run. Needs the daemons
//! (`tools/slurm/local-cluster.sh up`, which `tools/test.sh` starts): without them the test fails.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::record::Reader;
use gearsfd::record::equal::compare;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(cmd: &str, args: &[&str]) -> std::io::Result<Output> {
    Command::new(cmd).args(args).output()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Whether a controller answers and the node takes jobs; the reason when not.
fn cluster() -> Result<(), String> {
    let ping = run("scontrol", &["ping"])
        .map_err(|e| format!("scontrol: {e} (apt-get install -y slurm-wlm munge)"))?;
    if !ping.status.success() || !text(&ping).contains("UP") {
        return Err(format!("no Slurm controller: {}", text(&ping).trim()));
    }
    let nodes = run("sinfo", &["-h", "-N", "-o", "%t"]).map_err(|e| format!("sinfo: {e}"))?;
    let states = text(&nodes);
    if !states.lines().any(|s| ["idle", "mix", "alloc"].contains(&s.trim().trim_end_matches('*'))) {
        return Err(format!("no Slurm node takes jobs (states: {:?})", states.trim()));
    }
    Ok(())
}

fn small_config(d: &Path) -> PathBuf {
    let text = String::from_utf8(
        Command::new(env!("CARGO_BIN_EXE_gearsfd"))
            .args(["params", "--preset", "rich"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let text = text
        .replace("window_periods = 200", "window_periods = 100")
        .replace("poincare_points = 200", "poincare_points = 100");
    let p = d.join("small.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_map_sharded_on_slurm_and_merged_equals_the_unsharded_run() {
    if let Err(why) = cluster() {
        panic!(
            "{why}: start the local cluster with `tools/slurm/local-cluster.sh up` (as root; tools/test.sh does)"
        );
    }
    let d = std::env::temp_dir().join(format!("gearsfd-slurm-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let cfg = small_config(&d);
    let slurm = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/slurm");
    let (shards, merged, unsharded) = (d.join("shards"), d.join("merged.mcap"), d.join("unsharded.mcap"));
    let export = format!("--export=ALL,GEARSFD_BIN={}", env!("CARGO_BIN_EXE_gearsfd"));
    let chdir = format!("--chdir={}", d.display());
    // 3 clearances × 5 speeds × 2 directions with the film: 6 chains in 3 twin groups, 2 shards
    let map = [
        "--config",
        cfg.to_str().unwrap(),
        "--vary",
        "sfd.clearance_m=100e-6:150e-6:3",
        "--rpm",
        "6000:8000:500",
        "--dampers",
        "sfd",
        "--no-lyapunov",
    ];
    let mut array = vec!["--parsable", "--array=0-1", "--cpus-per-task=1", "--time=10", &chdir, &export];
    let script = slurm.join("map.sbatch");
    array.push(script.to_str().unwrap());
    array.push(shards.to_str().unwrap());
    array.extend_from_slice(&map);
    let sub = run("sbatch", &array).unwrap();
    assert!(sub.status.success(), "sbatch (array): {}", text(&sub));
    let job = String::from_utf8_lossy(&sub.stdout).trim().split(';').next().unwrap().to_string();
    assert!(job.parse::<u64>().is_ok(), "job id {job:?}");
    let dependency = format!("--dependency=afterok:{job}");
    let merge_script = slurm.join("merge.sbatch");
    let wait = run(
        "sbatch",
        &[
            "--parsable",
            "--wait",
            &dependency,
            "--kill-on-invalid-dep=yes",
            "--time=10",
            &chdir,
            &export,
            merge_script.to_str().unwrap(),
            shards.to_str().unwrap(),
            merged.to_str().unwrap(),
        ],
    )
    .unwrap();
    let logs: String = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "out"))
        .map(|p| format!("--- {}\n{}", p.display(), std::fs::read_to_string(&p).unwrap_or_default()))
        .collect();
    assert!(wait.status.success(), "sbatch --wait (merge): {}\n{logs}", text(&wait));
    for i in 0..2 {
        assert!(shards.join(format!("shard-{i}-of-2.mcap")).exists(), "shard {i}: {logs}");
    }
    // the unsharded run, here
    let mut args = vec!["map", "--out", unsharded.to_str().unwrap(), "--quiet", "--threads", "2"];
    args.extend_from_slice(&map);
    let o = Command::new(env!("CARGO_BIN_EXE_gearsfd")).args(&args).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (Reader::open(&unsharded).unwrap(), Reader::open(&merged).unwrap());
    compare(&a, &b).unwrap();
    assert_eq!(b.topic_counts()["/case"], 30);
    assert_eq!(b.topic_counts()["/map"], 1);
    std::fs::remove_dir_all(&d).ok();
}
