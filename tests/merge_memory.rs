//! `gearsfd merge` streams its shards: its peak memory does not grow with their size. On 80 points with a
//! 600-period history each (2 shards, ≈ 147 MB), the merge before streaming peaked at 1.37 GB; the child's
//! peak resident memory (`getrusage(RUSAGE_CHILDREN).ru_maxrss`, the largest of this test binary's waited-for
//! children — the two `map` shards too, so they are checked below the bound first) must stay ≤ 150 MB, and
//! the merged file must hold every point. The only test of its binary, so no other child counts.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use std::process::Command;

fn gearsfd(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd")).args(args).output().unwrap()
}

/// The largest peak resident memory of the waited-for children so far (MiB; Linux reports KiB).
fn children_peak_mib() -> f64 {
    let u = nix::sys::resource::getrusage(nix::sys::resource::UsageWho::RUSAGE_CHILDREN).unwrap();
    u.max_rss() as f64 / 1024.0
}

#[test]
fn merge_memory_does_not_grow_with_the_shards() {
    let d = std::env::temp_dir().join(format!("gearsfd-merge-memory-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let params = gearsfd(&["params", "--preset", "default"]);
    let mut section = String::new();
    let text: String = String::from_utf8(params.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with('[') {
                section = l.to_owned();
            }
            if section == "[study]" && l.starts_with("recorded_periods =") {
                "recorded_periods = 600\n".to_owned()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let cfg = d.join("c.toml");
    std::fs::write(&cfg, text).unwrap();
    let shards: Vec<_> = (0..2).map(|i| d.join(format!("shard-{i}-of-2.mcap"))).collect();
    for (i, s) in shards.iter().enumerate() {
        let shard = format!("{i}/2");
        let o = gearsfd(&[
            "map",
            "--config",
            cfg.to_str().unwrap(),
            "--vary",
            "supports.cage_stiffness_n_m[*]=4e7:6e7:4",
            "--rpm",
            "6000:15000:1000",
            "--dampers",
            "none",
            "--no-lyapunov",
            "--quiet",
            "--threads",
            "1",
            "--shard",
            &shard,
            "--out",
            s.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let total: u64 = shards.iter().map(|s| std::fs::metadata(s).unwrap().len()).sum();
    assert!(total > 120 << 20, "the shards hold {total} bytes");
    let before = children_peak_mib();
    assert!(before < 150.0, "a map shard peaked at {before:.0} MiB");
    let out = d.join("merged.mcap");
    let o = gearsfd(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let peak = children_peak_mib();
    eprintln!("shards {:.0} MiB, merge peak ≤ {peak:.0} MiB", total as f64 / 1048576.0);
    assert!(peak <= 150.0, "the merge of {} MiB of shards peaked at {peak:.0} MiB", total >> 20);
    let summaries = gearsfd::record::Reader::open(&out).unwrap().topic_counts()["/summary"];
    assert_eq!(summaries, 80);
    std::fs::remove_dir_all(&d).ok();
}
