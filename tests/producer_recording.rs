//! The producer's recordings: contents, rebuilding the run from the embedded configuration, and what an
//! interrupted or killed run leaves.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::config::RunConfig;
use gearsfd::model::DIM;
use gearsfd::record::{EndStatus, Reader};
mod common;
use gearsfd::case::{CaseSink, Setup, SinkError};
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

fn gearsfd(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd")).args(args).output().unwrap()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gearsfd-rec-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("{name}.mcap"))
}

#[derive(Default)]
struct Collect(Vec<(f64, [f64; DIM])>);
impl CaseSink for Collect {
    fn state_sample(&mut self, t_s: f64, x: &[f64; DIM]) -> Result<(), SinkError> {
        self.0.push((t_s, *x));
        Ok(())
    }
}

#[test]
fn a_recorded_run_holds_the_documented_channels_and_rebuilds_from_its_own_configuration() {
    let path = temp("rebuild");
    let out = gearsfd(&["run", "--rpm", "7000", "--periods", "10", "--out", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = Reader::open(&path).unwrap();
    assert!(r.warnings().is_empty(), "{:?}", r.warnings());
    assert_eq!(r.end_status(), Some(EndStatus::Complete));
    let counts = r.topic_counts();
    assert_eq!(counts["/case"], 1);
    assert_eq!(counts["/summary"], 1);
    assert_eq!(counts["/poincare"], 1);
    // 8 instants of the last period × 2 dampers (docs/outputs.md)
    assert_eq!(counts["/sfd/pressure"], 16);
    let case = &r.cases().unwrap()[0];
    assert_eq!(case.speed_rpm, 7000.0);
    assert_eq!(case.label, "with_sfd");
    assert_eq!(case.state_recorded_periods, 10);
    let spp = case.state_samples_per_period;
    assert_eq!(spp, 32);
    let hist = r.state_history(0).unwrap();
    assert_eq!(hist.rows.len(), 10 * 32 + 1);
    assert_eq!(r.poincare(0).unwrap().unwrap().points.len(), 10);
    // the last Poincaré point is the last sample
    assert_eq!(r.poincare(0).unwrap().unwrap().points[9], *hist.rows.last().unwrap());
    let fields = r.sfd_pressure(0).unwrap();
    for f in &fields {
        assert_eq!(f.pressure_pa.len(), f.theta_rad.len() * f.z_m.len());
        assert!(f.eps > 0.3 && f.eps < 0.5, "ε = {}", f.eps);
        assert!(f.peak_pa > 0.0 && f.cavitated_fraction > 0.2 && f.cavitated_fraction < 0.8);
    }
    // pressure instants are in the last period
    let t_last = hist.t_s[9 * 32];
    assert!(fields.iter().all(|f| f.t_s >= t_last - 1e-12));

    // Rebuild: the embedded configuration alone gives a run whose first state block equals the recorded one.
    let cfg = RunConfig::from_toml_str(r.config_toml().unwrap()).unwrap();
    assert_eq!(
        cfg.output.recorded_periods, 10,
        "command-line overrides are part of the recorded configuration"
    );
    let setup = Setup::new(&cfg).unwrap();
    let mut again = Collect::default();
    common::simulate(&cfg, &setup, case.speed_rpm, cfg.damper, &mut again);
    let first = &r.states(0).unwrap()[0];
    assert_eq!(first.t0_s, again.0[0].0);
    for (k, row) in first.rows.iter().enumerate() {
        assert_eq!(*row, again.0[k].1, "row {k} differs");
    }
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}

#[test]
fn stability_results_are_recorded_with_the_summary() {
    let path = temp("stability");
    let out = gearsfd(&[
        "run",
        "--rpm",
        "6000",
        "--no-sfd",
        "--periods",
        "4",
        "--stability",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = Reader::open(&path).unwrap();
    let counts = r.topic_counts();
    assert_eq!(counts.get("/sfd/pressure"), None, "no film, no pressure fields");
    assert_eq!(counts["/stability/floquet"], 3, "attractor and family (shooting), steady-state monodromy");
    let roles: Vec<_> =
        r.read_case::<gearsfd::record::FloquetResult>(0).unwrap().iter().map(|f| f.role).collect();
    use gearsfd::record::FloquetRole as R;
    assert_eq!(roles, [Some(R::Attractor), Some(R::Family), Some(R::SteadyState)]);
    assert_eq!(counts["/stability/lyapunov"], 1);
    let ly = r.lyapunov(0).unwrap().unwrap();
    assert_eq!(ly.exponents_1_s.len(), 16);
    assert!((ly.sum_1_s - ly.mean_trace_1_s).abs() < 1e-3 * ly.sum_1_s.abs());
    let s = r.summary(0).unwrap().unwrap();
    assert_eq!(s.period_n, Some(1));
    assert!(s.lambda_max_1_s.unwrap() < 0.0);
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(printed["recording"]["status"], "complete");
    assert_eq!(printed["stability"]["floquet"]["bifurcation"], "stable");
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}

fn start_long_run(path: &std::path::Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_gearsfd"))
        .args(["run", "--rpm", "8000", "--periods", "100000", "--out", path.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// Wait until the live file already holds a complete chunk with the case and some state blocks.
fn wait_for_data(path: &std::path::Path) {
    for _ in 0..600 {
        if let Ok(bytes) = std::fs::read(gearsfd::record::partial_path(path))
            && let Ok(r) = Reader::from_bytes(&bytes, path)
            && r.cases().map(|c| c.len()).unwrap_or(0) == 1
            && r.states(0).map(|s| s.len()).unwrap_or(0) > 10
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("the producer wrote no complete chunk in 30 s");
}

#[test]
fn ctrl_c_finishes_the_file_properly() {
    let path = temp("sigint");
    let child = start_long_run(&path);
    wait_for_data(&path);
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "interrupted by the user: exit code 130");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("interrupted;") && err.contains("messages kept in"), "{err}");
    let r = Reader::open(&path).unwrap();
    assert!(r.warnings().is_empty(), "a finished file has no damage: {:?}", r.warnings());
    assert_eq!(r.end_status(), Some(EndStatus::Interrupted));
    assert!(r.states(0).unwrap().len() > 10);
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}

#[test]
fn a_killed_run_leaves_a_file_whose_complete_chunks_are_readable() {
    let path = temp("sigkill");
    let mut child = start_long_run(&path);
    wait_for_data(&path);
    child.kill().unwrap(); // SIGKILL: no handler runs
    child.wait().unwrap();
    assert!(!path.exists(), "a killed run leaves only FILE.partial");
    let r = Reader::open(gearsfd::record::partial_path(&path)).unwrap();
    assert!(!r.warnings().is_empty(), "a truncated file must say so");
    assert_eq!(r.end_status(), None);
    assert_eq!(r.cases().unwrap().len(), 1);
    let blocks = r.states(0).unwrap();
    assert!(!blocks.is_empty());
    // every recovered block is whole and continues the previous one
    for w in blocks.windows(2) {
        assert_eq!(w[0].rows.len(), 256);
        let expected = w[0].t0_s + 256.0 * w[0].dt_s;
        assert!((w[1].t0_s - expected).abs() < 1e-9 * expected, "{} vs {expected}", w[1].t0_s);
    }
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}
