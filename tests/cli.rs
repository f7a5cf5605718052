//! End-to-end tests of the `gearsfd` binary.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use std::process::Command;

fn gearsfd(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd")).args(args).output().unwrap()
}

#[test]
fn params_prints_the_default_configuration_and_run_reproduces_it_from_a_file() {
    let out = gearsfd(&["params"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("[gears]") && text.contains("schema_version = 2"));
    let dir = std::env::temp_dir().join(format!("gearsfd-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("params.toml");
    std::fs::write(&path, &text).unwrap();
    let a = gearsfd(&["run", "--rpm", "6000", "--periods", "4"]);
    let b = gearsfd(&["run", "--rpm", "6000", "--periods", "4", "--config", path.to_str().unwrap()]);
    assert!(a.status.success() && b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    assert_eq!(a.stdout, b.stdout, "the printed defaults must reproduce the default run exactly");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn run_prints_a_json_summary() {
    let out = gearsfd(&["run", "--rpm", "4000", "--periods", "8", "--no-sfd"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["speed_rpm"], 4000.0);
    assert_eq!(v["analysis_periods"], 8);
    assert_eq!(v["method"], "rk4");
    // 4000 rpm: fm1 = 25 · 4000/60 Hz, T = 2 Tm1
    let fm1 = v["mesh_frequency_hz"][0].as_f64().unwrap();
    assert!((fm1 - 25.0 * 4000.0 / 60.0).abs() < 1e-9);
    assert!((v["system_period_s"].as_f64().unwrap() - 2.0 / fm1).abs() < 1e-15);
    for k in ["x1_m", "y1_m", "x2_m", "y2_m", "x4_m", "y4_m"] {
        let p = v["ppv_um"][k].as_f64().unwrap();
        assert!(p > 0.0 && p < 1000.0, "{k}: {p}");
    }
    // the mean mesh force of a periodic steady state equals the static force T1/Rb1 (to the window's
    // averaging error)
    let s = &v["stages"][0];
    let mean = s["mesh_force_n"]["mean"].as_f64().unwrap();
    let stat = s["static_force_n"].as_f64().unwrap();
    assert!((mean - stat).abs() < 1e-3 * stat, "{mean} vs {stat}");
    let steps = v["steps"]["accepted"].as_u64().unwrap();
    assert!(steps > 0);
}

#[test]
fn seed_initial_state_flag_is_accepted_and_converges_to_the_same_attractor_at_low_speed() {
    // The default transient (5 time constants) leaves e^-5 of the initial offset; the seed's state is far
    // from equilibrium, so give both runs 20 time constants.
    let text = String::from_utf8(gearsfd(&["params"]).stdout)
        .unwrap()
        .replace("transient_s = \"auto\"", "transient_s = 0.4");
    let dir = std::env::temp_dir().join(format!("gearsfd-seed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("long.toml");
    std::fs::write(&path, text).unwrap();
    let cfg = path.to_str().unwrap();
    let a = gearsfd(&["run", "--rpm", "3000", "--periods", "4", "--config", cfg]);
    let b = gearsfd(&["run", "--rpm", "3000", "--periods", "4", "--seed-initial", "--config", cfg]);
    std::fs::remove_dir_all(&dir).ok();
    let va: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    let vb: serde_json::Value = serde_json::from_slice(&b.stdout).unwrap();
    let pa = va["ppv_um"]["y1_m"].as_f64().unwrap();
    let pb = vb["ppv_um"]["y1_m"].as_f64().unwrap();
    assert!((pa - pb).abs() < 1e-6 * pa, "{pa} vs {pb}");
    // the transient ends at transient_s (rounded up to whole periods) or earlier once the stroboscopic
    // points settle, and says which
    let d = va["transient"]["duration_s"].as_f64().unwrap();
    let t = va["system_period_s"].as_f64().unwrap();
    match va["transient"]["ended_by"].as_str().unwrap() {
        "time_constants" => assert!((d - 0.4).abs() <= t, "{d}"),
        "poincare_settled" => assert!(d < 0.4, "{d}"),
        other => panic!("ended_by = {other}"),
    }
}

#[test]
fn bad_flags_exit_with_code_2_and_usage() {
    for args in [
        &["run"][..],
        &["run", "--rpm"],
        &["run", "--rpm", "abc"],
        &["frobnicate"],
        &["run", "--rpm", "1", "--bogus"],
    ] {
        let out = gearsfd(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.starts_with("error:") && (err.contains("Usage:") || err.contains("--help")),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn bad_values_exit_with_code_2_for_flags_and_1_for_files_and_name_the_value() {
    let out = gearsfd(&["run", "--rpm", "-5"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim(),
        "gearsfd: error: --rpm = -5: must be finite, > 0 and ≤ 1e6 rpm"
    );
    let out = gearsfd(&["run", "--rpm", "5000", "--config", "/nonexistent/gearsfd.toml"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("reading /nonexistent/gearsfd.toml"));
}

#[test]
fn sfd_helper_prints_forces_that_match_the_centred_damping_and_writes_the_field() {
    // A nearly centred journal in pure squeeze: F → −C0 v, with the π-film C0 of the finite-length closed form
    // (docs/outputs.md): C0 = (12πμR³L/c³)[1 − tanh(L/D)/(L/D)] / 2.
    let dir = std::env::temp_dir().join(format!("gearsfd-sfd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("field.csv");
    let out = gearsfd(&[
        "sfd",
        "--x-m",
        "1e-9",
        "--y-m",
        "0",
        "--vx-m-s",
        "0.01",
        "--vy-m-s",
        "0",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (mu, r, l, c) = (0.020f64, 0.040f64, 0.020f64, 1.5e-4f64);
    let ld = l / (2.0 * r);
    let c0 = 12.0 * std::f64::consts::PI * mu * r.powi(3) * l / c.powi(3) * (1.0 - ld.tanh() / ld) / 2.0;
    let fx = v["force_n"][0].as_f64().unwrap();
    // the default 72×12 mesh is ≈ 1 % from the converged force
    assert!((fx + c0 * 0.01).abs() < 0.02 * c0 * 0.01, "Fx = {fx} vs −C0 v = {}", -c0 * 0.01);
    assert!(v["power_w"].as_f64().unwrap() < 0.0);
    assert!((v["cavitated_fraction"].as_f64().unwrap() - 0.5).abs() < 0.05);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().next(), Some("theta_rad,z_m,p_pa"));
    assert_eq!(text.lines().count(), 1 + 72 * 13);
    std::fs::remove_dir_all(&dir).ok();
    // polar and Cartesian inputs exclude each other
    assert_eq!(gearsfd(&["sfd", "--eps", "0.3", "--x-m", "1e-6"]).status.code(), Some(2));
    let bad = gearsfd(&["sfd", "--eps", "1.2", "--attitude-deg", "0", "--eps-dot", "0", "--phi-dot", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&bad.stderr).trim(), "gearsfd: error: --eps = 1.2: must be in [0, 1)");
}

#[test]
fn stability_prints_motion_lyapunov_and_floquet() {
    let out =
        gearsfd(&["stability", "--rpm", "6000", "--no-sfd", "--lyapunov-periods", "50", "--exponents", "4"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["motion"]["class"], "periodic");
    assert_eq!(v["motion"]["period_n"], 1);
    assert_eq!(v["lyapunov"]["exponents_1_s"].as_array().unwrap().len(), 4);
    assert!(v["lyapunov"]["lambda_max_1_s"].as_f64().unwrap() < 0.0);
    let f = &v["floquet"];
    assert_eq!(f["method"], "shooting");
    assert_eq!(f["bifurcation"], "stable");
    assert_eq!(f["multipliers"].as_array().unwrap().len(), 16);
    assert!(f["max_modulus"].as_f64().unwrap() < 1.0);
    assert!(f["relative_residual"].as_f64().unwrap() < 1e-8);
    let bad = gearsfd(&["stability", "--rpm", "6000", "--exponents", "17"]);
    assert_eq!(bad.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&bad.stderr).trim(),
        "gearsfd: error: --exponents = 17: must be in 1…16"
    );
}

/// A negative value to an integer flag gets the flag's range error (exit 2), not clap's "unexpected
/// argument '-1'" (issue "Robustness, third round", item 13).
#[test]
fn a_negative_integer_flag_gets_its_range_error() {
    for (args, message) in [
        (
            &["run", "--rpm", "6000", "--periods", "-1"][..],
            "gearsfd: error: --periods = -1: must be an integer in [1, 100000]",
        ),
        (
            &["stability", "--rpm", "6000", "--exponents", "-3"],
            "gearsfd: error: --exponents = -3: must be in 1…16",
        ),
        (
            &["stability", "--rpm", "6000", "--lyapunov-periods", "-5"],
            "gearsfd: error: --lyapunov-periods = -5: must be an integer in [1, 1000000]",
        ),
        (
            &["stability", "--rpm", "6000", "--max-period", "-1"],
            "gearsfd: error: --max-period = -1: must be in 1…16",
        ),
        (&["study", "--threads", "-1"], "gearsfd: error: --threads = -1: must be in 1…1024"),
        (
            &["map", "--vary", "sfd.clearance_m=1e-4:2e-4:2", "--threads", "-2"],
            "gearsfd: error: --threads = -2: must be in 1…1024",
        ),
        (
            &["study", "--history-periods", "-4"],
            "gearsfd: error: --history-periods = -4: must be in 1…100000",
        ),
    ] {
        let o = gearsfd(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert_eq!(String::from_utf8_lossy(&o.stderr).trim(), message, "{args:?}");
    }
    let o = gearsfd(&["modes", "--orders", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("invalid value '-1' for '--orders <ORDERS>': -1 is not in 1..=20")
    );
}
