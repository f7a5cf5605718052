//! Input robustness (issue 9, items 1–9, 16, 17, 21): one regression test per defect found by feeding the
//! producer bad configurations and flags, each asserting the exact message or outcome.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::case::{
    CaseSpec, Completion, Interrupt, MAX_AUTO_TRANSIENT_S, NoSink, Setup, TransientEnd, run_case,
};
use gearsfd::config::RunConfig;
use gearsfd::vocab::DamperKind;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gearsfd_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearsfd")).current_dir(dir).args(args).output().unwrap()
}

fn gearsfd(args: &[&str]) -> Output {
    gearsfd_in(Path::new(env!("CARGO_TARGET_TMPDIR")), args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).trim().to_string()
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("robust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn default_text() -> String {
    RunConfig::default().to_toml()
}

/// The default text with `section.key = value` (the line of that key replaced).
fn with(section: &str, key: &str, value: &str) -> String {
    let mut current = String::new();
    let mut done = false;
    let lines: Vec<String> = default_text()
        .lines()
        .map(|line| {
            if line.starts_with('[') {
                current = line.trim_matches(|c| c == '[' || c == ']').to_string();
            }
            if !done && current == section && line.starts_with(&format!("{key} =")) {
                done = true;
                format!("{key} = {value}")
            } else {
                line.to_string()
            }
        })
        .collect();
    assert!(done, "{section}.{key} not in the default configuration");
    lines.join("\n")
}

fn err(text: &str) -> String {
    RunConfig::from_toml_str(text).unwrap_err().to_string()
}

fn write_config(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("c.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The fixed-length array keys: (section, key, length, a valid element).
const FIXED: [(&str, &str, usize, &str); 15] = [
    ("gears", "teeth", 4, "25"),
    ("gears", "module_m", 2, "0.003"),
    ("gears", "pressure_angle_deg", 2, "20.0"),
    ("gears", "mass_kg", 4, "1.0"),
    ("gears", "inertia_kg_m2", 4, "1e-3"),
    ("mesh", "mean_stiffness_n_m", 2, "4e8"),
    ("mesh", "stiffness_harmonics_n_m", 2, "[1e7]"),
    ("mesh", "stiffness_phases_rad", 2, "[0.0]"),
    ("mesh", "ste_harmonics_m", 2, "[1e-5]"),
    ("mesh", "ste_phases_rad", 2, "[0.0]"),
    ("mesh", "half_backlash_m", 2, "5e-5"),
    ("mesh", "damping_n_s_m", 2, "1000.0"),
    ("supports", "cage_stiffness_n_m", 2, "5e7"),
    ("supports", "cage_damping_n_s_m", 2, "500.0"),
    ("supports", "linear_damping_n_s_m", 2, "2980.0"),
];

#[test]
fn item_1_every_fixed_length_array_refuses_other_lengths_with_key_and_lengths() {
    for (section, key, n, elem) in FIXED {
        for m in [n - 1, n + 1, 0, n + 3] {
            let value = format!("[{}]", vec![elem; m].join(", "));
            assert_eq!(
                err(&with(section, key, &value)),
                format!("{section}.{key} = {value}: must have exactly {n} elements (got {m})"),
            );
        }
    }
    // the reported case: a fifth element of another type is still a length error
    assert_eq!(
        err(&with("gears", "teeth", "[25,50,25,50,\"abc\"]")),
        "gears.teeth = [25,50,25,50,\"abc\"]: must have exactly 4 elements (got 5)"
    );
    assert_eq!(
        err(&with("gears", "mass_kg", "[1.2, 2.2, 1.0, 2.8, 5.0]")),
        "gears.mass_kg = [1.2, 2.2, 1.0, 2.8, 5.0]: must have exactly 4 elements (got 5)"
    );
}

/// Every numeric key of the default configuration, with its section and whether it is an array.
fn numeric_keys() -> Vec<(String, String, String)> {
    let table: toml::Table = default_text().parse().unwrap();
    let mut out = Vec::new();
    for (section, v) in &table {
        let Some(t) = v.as_table() else { continue };
        for (key, v) in t {
            let numeric = |v: &toml::Value| v.is_float() || v.is_integer();
            let leaf = match v {
                v if numeric(v) => "1e300".to_string(),
                toml::Value::Array(a) if a.iter().all(numeric) && !a.is_empty() => {
                    format!("[{}]", vec!["1e300"; a.len()].join(", "))
                }
                toml::Value::Array(a)
                    if a.iter().all(|x| x.as_array().is_some_and(|i| i.iter().all(numeric))) =>
                {
                    let inner: Vec<String> = a
                        .iter()
                        .map(|x| format!("[{}]", vec!["1e300"; x.as_array().unwrap().len()].join(", ")))
                        .collect();
                    format!("[{}]", inner.join(", "))
                }
                _ => continue,
            };
            out.push((section.clone(), key.clone(), leaf));
        }
    }
    out
}

#[test]
fn item_2_every_numeric_key_at_1e300_is_refused_naming_that_key() {
    let keys = numeric_keys();
    assert!(keys.len() >= 50, "{} numeric keys", keys.len());
    for (section, key, value) in &keys {
        let e = RunConfig::from_toml_str(&with(section, key, value)).unwrap_err();
        let named = e.key().unwrap_or_else(|| panic!("{section}.{key} = {value}: {e} names no key"));
        assert!(named.starts_with(&format!("{section}.{key}")), "{section}.{key} = {value}: {e}");
        assert!(!e.to_string().contains(&"0".repeat(20)), "a huge value is written with an exponent: {e}");
    }
    // the reported cases, exactly
    for (section, key, value, expected) in [
        (
            "gears",
            "mass_kg",
            "[1e300, 2.2, 1.0, 2.8]",
            "gears.mass_kg[0] = 1e300: must be in [0.001, 10000] kg",
        ),
        ("gears", "module_m", "[1e300, 0.003]", "gears.module_m[0] = 1e300: must be in [0.0001, 0.1] m"),
        (
            "mesh",
            "half_backlash_m",
            "[1e300, 6e-5]",
            "mesh.half_backlash_m[0] = 1e300: must be in [1e-7, 0.001] m",
        ),
        (
            "mesh",
            "ste_harmonics_m",
            "[[1e300], [1e-5]]",
            "mesh.ste_harmonics_m[0][0] = 1e300: must be in [0, 0.001] m",
        ),
        (
            "mesh",
            "mean_stiffness_n_m",
            "[1e300, 5e8]",
            "mesh.mean_stiffness_n_m[0] = 1e300: must be in [1e5, 1e11] N/m",
        ),
        ("sfd", "density_kg_m3", "1e300", "sfd.density_kg_m3 = 1e300: must be in [100, 20000] kg/m³"),
        ("integrator", "transient_s", "1e300", "integrator.transient_s = 1e300: must be in [0, 100] s"),
        (
            "integrator",
            "settle_tolerance",
            "1e300",
            "integrator.settle_tolerance = 1e300: must be in [1e-15, 1e-6]",
        ),
        ("sweep", "speed_step_rpm", "1e300", "sweep.speed_step_rpm = 1e300: must be in (0, 1e6] rpm"),
    ] {
        assert_eq!(err(&with(section, key, value)), expected);
    }
}

#[test]
fn item_2_gearsfd_params_documents_the_range_of_every_key() {
    let text = default_text();
    let lines: Vec<&str> = text.lines().collect();
    let mut keys = 0;
    for (i, l) in lines.iter().enumerate() {
        if l.starts_with('#') || l.starts_with('[') || l.trim().is_empty() {
            continue;
        }
        keys += 1;
        let above = lines[i - 1];
        assert!(above.starts_with("# "), "no comment above `{l}`");
        assert!(
            above.contains(" in [")
                || above.contains(" in (")
                || above.contains('"')
                || above.contains("true or"),
            "the comment above `{l}` gives no range: {above}"
        );
    }
    assert_eq!(keys, 73, "every key of the printed configuration");
    // the comments do not change what the text means
    assert_eq!(RunConfig::from_toml_str(&text).unwrap(), RunConfig::default());
}

#[test]
fn item_3_unbounded_work_is_refused_with_the_bound() {
    for (section, key, expected) in [
        ("output", "window_periods", "output.window_periods = 4294967295: must be an integer in [1, 100000]"),
        (
            "output",
            "samples_per_period",
            "output.samples_per_period = 4294967295: must be an integer in [1, 4096]",
        ),
        (
            "integrator",
            "steps_per_period",
            "integrator.steps_per_period = 4294967295: must be an integer in [1, 1000000]",
        ),
        (
            "study",
            "lyapunov_periods",
            "study.lyapunov_periods = 4294967295: must be an integer in [1, 1000000]",
        ),
    ] {
        assert_eq!(err(&with(section, key, "4294967295")), expected);
    }
    let long = with("output", "recorded_periods", "100000")
        .replace("samples_per_period = 32", "samples_per_period = 64");
    assert_eq!(
        err(&long),
        "output.recorded_periods = 100000: 100000 periods × output.samples_per_period = 64 is 6.4e6 samples; at \
         most 3.2e6 are recorded: record fewer periods or fewer samples per period"
    );
    let dir = tmp_dir("samples");
    let cfg = write_config(&dir, &with("output", "samples_per_period", "64"));
    let o = gearsfd(&["run", "--rpm", "4000", "--periods", "100000", "--config", cfg.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: --periods = 100000: with output.samples_per_period = 64 that records 6400000 samples; at \
         most 3200000"
    );
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(
        err(&with("sweep", "speed_step_rpm", "1e-3")),
        "sweep.speed_step_rpm = 0.001: gives 1.8000001e7 speeds from 2000 to 20000 rpm; at most 10000 speeds: use a \
         larger step"
    );
    let o = gearsfd(&["run", "--rpm", "4000", "--periods", "4294967295"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o), "gearsfd: error: --periods = 4294967295: must be an integer in [1, 100000]");
    let o = gearsfd(&["stability", "--rpm", "4000", "--lyapunov-periods", "4294967295"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: --lyapunov-periods = 4294967295: must be an integer in [1, 1000000]"
    );
    let o = gearsfd(&["study", "--rpm", "1:1000000:0.001"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: --rpm 1:1000000:0.001: 9.99999001e8 speeds; at most 10000: use a larger STEP"
    );
    // a file larger than any configuration is not read to the end
    let o = gearsfd(&["run", "--rpm", "4000", "--config", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: --config /dev/zero: more than 1048576 bytes; a configuration is about 6 kB (`gearsfd \
         params` prints one)"
    );
    assert_eq!(
        RunConfig::from_toml_str(&"#".repeat(2 << 20)).unwrap_err().to_string(),
        "configuration of 2097152 bytes: at most 1048576 bytes (`gearsfd params` prints about 6 kB)"
    );
}

#[test]
fn item_3_max_steps_is_the_budget_of_the_whole_case() {
    // 8000 rpm: 79 RK4 steps per period; the transient alone is ≈ 75 periods, each period one integration
    // call of 79 steps: a per-call limit of 1000 never triggered.
    let mut cfg = RunConfig::default();
    cfg.integrator.max_steps = 1000;
    let setup = Setup::new(&cfg).unwrap();
    let spec = CaseSpec::single(&cfg, &setup, 8000.0);
    let e = run_case(&cfg, &setup, &spec, &mut NoSink, &Interrupt::never()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "integration failed at 8000 rpm, in the transient: the step budget integrator.max_steps = 1000 ran out \
         0.007595 s into it: raise integrator.max_steps (at most 1e10) or shorten the transient or window"
    );
    assert!(
        std::error::Error::source(&e).is_none(),
        "the message holds its cause: a chain must not repeat it"
    );
    assert_eq!(e.kind(), gearsfd::case::FailureKind::StepLimit);
    // through the binary: one line, the cause once
    let dir = tmp_dir("budget");
    let cfg = write_config(&dir, &with("integrator", "max_steps", "1000"));
    let o = gearsfd(&["run", "--rpm", "8000", "--config", cfg.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stderr(&o), format!("gearsfd: error: {e}"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn item_4_fem_meshes_are_limited_by_their_estimated_cost() {
    assert_eq!(
        err(&with("sfd", "n_theta", "512").replace("n_z = 12", "n_z = 64")),
        "sfd.n_theta = 512 (with n_z = 64): the 512 × 64 FEM mesh needs ≈ 100 MiB and ≈ 52.0 s to build the fast \
         table (≈ 405.91 ms per film solve) on one core; the limit is 1024 MiB and 20 s: use fewer cells (the \
         default is 72 × 12)"
    );
    let e = err(&with("sfd", "n_theta", "4096").replace("n_z = 12", "n_z = 1024"));
    assert!(
        e.starts_with("sfd.n_z = 1024 (with n_theta = 4096): the 4096 × 1024 FEM mesh needs ≈ 197184 MiB"),
        "{e}"
    );
    // what fits is accepted
    RunConfig::from_toml_str(&with("sfd", "n_theta", "144").replace("n_z = 12", "n_z = 48")).unwrap();
    // the sfd helper refuses it before building anything
    let dir = tmp_dir("mesh");
    let cfg = write_config(&dir, &with("sfd", "n_theta", "512").replace("n_z = 12", "n_z = 64"));
    let start = std::time::Instant::now();
    let o = gearsfd(&[
        "sfd",
        "--eps",
        "0.3",
        "--attitude-deg",
        "0",
        "--eps-dot",
        "0",
        "--phi-dot",
        "100",
        "--config",
        cfg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("the limit is 1024 MiB and 20 s"), "{}", stderr(&o));
    assert!(start.elapsed().as_secs_f64() < 5.0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn item_4_the_mesh_cost_estimate_is_not_optimistic() {
    // The estimate of the default mesh against a measured fast-table build (≈ 0.07 s on the idle reference
    // machine; the estimate is 0.066 s). Wall time on a shared machine may be several times longer: the
    // bounds catch a constant that is off by an order of magnitude, not a loaded machine.
    let p = gearsfd::sfd::SfdParams::default();
    let est = p.mesh_cost().table_build_s;
    assert!((est - 0.066).abs() < 0.001, "estimate {est} s");
    let start = std::time::Instant::now();
    let _m = gearsfd::sfd::SfdForceModel::new(&p).unwrap();
    let measured = start.elapsed().as_secs_f64();
    assert!(est > measured / 20.0 && est < measured * 30.0, "estimate {est} s vs measured {measured} s");
}

#[test]
fn item_5_the_fast_evaluator_refuses_data_it_cannot_tabulate() {
    assert_eq!(
        err(&with("sfd", "cavitation_pressure_pa", "-1.0")),
        "sfd.cavitation_pressure_pa = -1: the fast tables need cavitation_pressure_pa = 0 with \"gumbel\": set \
         sfd.mode = \"exact\" to solve the film by FEM at every force call (≈ 0.51 ms per call, 8 calls per RK4 \
         step: ≈ 0.3 s per system period at 8000 rpm with the default step)"
    );
    assert!(err(&with("sfd", "supply_pressure_pa", "2e5")).starts_with(
        "sfd.supply_pressure_pa = 2e5: the fast tables need supply_pressure_pa = 0 (no groove): set sfd.mode = \"exact\""
    ));
    assert!(err(&with("sfd", "cavitation", "\"reynolds\"")).starts_with(
        "sfd.cavitation = \"reynolds\": the fast tables cover \"gumbel\" and \"full_film\" only: set sfd.mode = \"exact\""
    ));
    // with mode = "exact" the same data are accepted, and the evaluator is what the configuration says
    let c = RunConfig::from_toml_str(
        &with("sfd", "cavitation_pressure_pa", "-1.0").replace("mode = \"fast\"", "mode = \"exact\""),
    )
    .unwrap();
    assert_eq!(c.sfd.mode, gearsfd::sfd::EvaluatorMode::Exact);
    // full film ignores the cavitation pressure: the table holds
    let c = RunConfig::from_toml_str(
        &with("sfd", "cavitation_pressure_pa", "-1.0")
            .replace("cavitation = \"gumbel\"", "cavitation = \"full_film\""),
    )
    .unwrap();
    let m = gearsfd::sfd::SfdForceModel::new(&c.sfd).unwrap();
    assert_eq!(m.effective_mode(), gearsfd::sfd::EvaluatorMode::Fast);
}

#[test]
fn item_6_no_sfd_validates_the_configuration_that_runs() {
    let dir = tmp_dir("nosfd");
    // a clearance the static load closes (static e/c = 0.95 at damper 1)
    let cfg = write_config(&dir, &with("sfd", "clearance_m", "6.0e-5"));
    let cfg = cfg.to_str().unwrap();
    let o = gearsfd(&["run", "--rpm", "4000", "--periods", "2", "--config", cfg]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).starts_with(&format!("gearsfd: error: in {cfg}: sfd.clearance_m = 6e-5: the static load"))
    );
    // a static eccentricity beyond sfd.eps_max (below the 0.9 rule) names eps_max
    assert_eq!(
        err(&with("sfd", "eps_max", "0.3")),
        "sfd.eps_max = 0.3: the static load puts journal 1 at eccentricity ratio 0.378 (load 2837.8 N / cage \
         stiffness 5e7 N/m / clearance 0.00015 m): eps_max must exceed it, or enlarge sfd.clearance_m"
    );
    let o = gearsfd(&["run", "--rpm", "4000", "--periods", "2", "--no-sfd", "--config", cfg]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["damper"], "none");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn item_7_messages_name_the_flag_or_key_the_value_and_the_range() {
    assert_eq!(
        err(&with("integrator", "steps_per_period", "\"many\"")),
        "integrator.steps_per_period = \"many\": must be an integer in [1, 1000000] or \"auto\""
    );
    assert_eq!(
        err(&with("integrator", "steps_per_period", "1.5")),
        "integrator.steps_per_period = 1.5: must be an integer in [1, 1000000] or \"auto\""
    );
    assert_eq!(
        err(&with("integrator", "transient_s", "\"long\"")),
        "integrator.transient_s = \"long\": must be a number or \"auto\""
    );
    assert_eq!(
        err(&with("study", "transient_cap_s", "true")),
        "study.transient_cap_s = true: must be a number or \"auto\""
    );
    // --rpm takes negative and infinite values as values, and refuses them by name
    for (v, shown) in
        [("-1", "-1"), ("-inf", "-inf"), ("inf", "inf"), ("nan", "NaN"), ("1e300", "1e300"), ("0", "0")]
    {
        let o = gearsfd(&["run", "--rpm", v]);
        assert_eq!(o.status.code(), Some(2), "--rpm {v}");
        assert_eq!(stderr(&o), format!("gearsfd: error: --rpm = {shown}: must be finite, > 0 and ≤ 1e6 rpm"));
    }
    // speed lists take negative and infinite values as values too
    let o = gearsfd(&["study", "--rpm", "2000:2000:100", "--pressure-at", "-inf"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: --pressure-at -inf rpm is not a speed of the grid 2000…2000 rpm in steps of 100 rpm"
    );
    // the sfd helper names the flag that is wrong
    let o = gearsfd(&["sfd", "--eps", "0.3", "--attitude-deg", "0", "--eps-dot", "0", "--phi-dot", "inf"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o), "gearsfd: error: --phi-dot = inf: must be a finite number");
    let o = gearsfd(&["sfd", "--eps", "0.3", "--attitude-deg", "0", "--eps-dot", "0", "--phi-dot", "1e300"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: journal speed |v| = 4.4999999999999995e295 m/s (from --eps-dot, --phi-dot): must be ≤ 1000 m/s (film \
         velocities are about c ω, a few m/s)"
    );
    // a flag's value is reported under the flag, not under the configuration key it sets
    let o = gearsfd(&["run", "--rpm", "4000", "--periods", "0"]);
    assert_eq!(stderr(&o), "gearsfd: error: --periods = 0: must be an integer in [1, 100000]");
    // a file that cannot be read: the path and the cause, once
    let o = gearsfd(&["run", "--rpm", "4000", "--config", "/nonexistent/c.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: reading /nonexistent/c.toml: No such file or directory (os error 2)"
    );
}

#[test]
fn item_8_the_automatic_step_resolves_the_mesh_frequency() {
    let cfg = RunConfig::default();
    let setup = Setup::new(&cfg).unwrap();
    // the mode rule alone gives 4 steps per system period at 200 000 rpm; 16 per mesh period (2 mesh periods
    // per system period) give 32
    assert_eq!(setup.rk4_steps_per_period(&cfg, 200_000.0), 32);
    assert_eq!(setup.rk4_steps_per_period(&cfg, 1.0e6), 32);
    // at 8000 rpm the mode rule still decides (unchanged)
    assert_eq!(setup.rk4_steps_per_period(&cfg, 8000.0), 79);
    let spec = CaseSpec::single(&cfg, &setup, 200_000.0);
    let Completion::Done(r) = run_case(&cfg, &setup, &spec, &mut NoSink, &Interrupt::never()).unwrap() else {
        panic!()
    };
    // converged (512 steps per period): 3.5638; with the old 4 steps: 2.695
    let df = r.summary.stages[0].dynamic_factor;
    assert!((df - 3.5638).abs() < 0.005, "stage-1 dynamic factor {df}");
    // more harmonics: 16 steps per period of the highest one
    let mut c3 = cfg.clone();
    c3.gears.stiffness_harmonics[0].amplitudes = vec![8e7, 1e7, 1e6];
    c3.gears.stiffness_harmonics[0].phases_rad = vec![0.0; 3];
    assert_eq!(Setup::new(&c3).unwrap().rk4_steps_per_period(&c3, 200_000.0), 96);
    // a heavily damped mode is resolved by its decay rate: mesh damping 1e6 N s/m (the top of its range) made
    // the explicit step unstable and closed the film within microseconds
    let mut heavy = cfg.clone();
    heavy.gears.mesh_damping_n_s_m = [1e6, 1e6];
    let hs = Setup::new(&heavy).unwrap();
    assert!(hs.step_frequency_hz() > 10.0 * hs.f_max_hz, "{} vs {}", hs.step_frequency_hz(), hs.f_max_hz);
    let n = hs.rk4_steps_per_period(&heavy, 6000.0);
    assert!(n > 1000, "{n} steps per period");
    let mut short = heavy.clone();
    short.integrator.transient_s = Some(0.01);
    short.output.window_periods = 2;
    short.output.recorded_periods = 2;
    let spec = CaseSpec::single(&short, &hs, 6000.0);
    let Completion::Done(r) = run_case(&short, &hs, &spec, &mut NoSink, &Interrupt::never()).unwrap() else {
        panic!()
    };
    assert!(r.summary.stages[0].dynamic_factor.is_finite());
    // a speed the automatic step cannot resolve within 1e6 steps per period is refused, by the flag
    let o = gearsfd(&["run", "--rpm", "0.5", "--no-sfd"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: --rpm 0.5: the automatic RK4 step needs 1.248e6 steps per system period (the 6500 Hz mode \
         over a 9.6 s period), more than the 1e6 allowed: choose a higher speed or give integrator.steps_per_period"
    );
}

#[test]
fn item_9_an_undamped_mode_gets_the_bounded_settle_test() {
    let mut cfg = RunConfig::default();
    cfg.gears.gear4_stiffness_n_m = 5e8;
    cfg.gears.gear4_damping_n_s_m = 0.0;
    cfg.damper = DamperKind::None;
    let setup = Setup::new(&cfg).unwrap();
    assert!(setup.slowest_decay_rate_1_s.abs() < 1e-3, "an undamped mode: {}", setup.slowest_decay_rate_1_s);
    assert_eq!(setup.transient_s(&cfg), MAX_AUTO_TRANSIENT_S);
    assert!(setup.transient_is_capped(&cfg));
    let spec = CaseSpec::single(&cfg, &setup, 8000.0);
    assert_eq!(spec.transient.cap_periods, (MAX_AUTO_TRANSIENT_S / 0.0006).ceil() as u64);
    let Completion::Done(r) = run_case(&cfg, &setup, &spec, &mut NoSink, &Interrupt::never()).unwrap() else {
        panic!()
    };
    let t = &r.summary.transient;
    // the seed's gear-4 mode is undamped but the mesh excitation does not drive it: the settle test ends
    // the transient after the damped modes have decayed — long after the old 2 periods
    assert!(t.periods > 100, "{t:?}");
    assert!(t.settled || t.ended_by == TransientEnd::Cap, "{t:?}");
    assert_ne!(t.ended_by, TransientEnd::TimeConstants, "{t:?}");
    // the default set keeps its 5 time constants
    let d = RunConfig::default();
    let s = Setup::new(&d).unwrap();
    assert!((s.transient_s(&d) - 5.0 / s.slowest_decay_rate_1_s).abs() < 1e-12);
    assert!(!s.transient_is_capped(&d));
    // an explicit zero transient still runs the documented minimum of 2 periods
    let mut z = RunConfig::default();
    z.integrator.transient_s = Some(0.0);
    assert_eq!(CaseSpec::single(&z, &s, 8000.0).transient.cap_periods, gearsfd::case::MIN_TRANSIENT_PERIODS);
}

#[test]
fn item_16_bare_out_takes_the_documented_default_name() {
    let dir = tmp_dir("bare-out");
    let o = gearsfd_in(&dir, &["run", "--rpm", "4000", "--periods", "2", "--out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("recordings/run-4000rpm.mcap").exists());
    // a bare --out followed by another flag; the default name is taken, so a numeric suffix is added
    let o = gearsfd_in(&dir, &["run", "--rpm", "4000", "--out", "--periods", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("recordings/run-4000rpm-2.mcap").exists());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["recording"]["path"].as_str().unwrap().ends_with("recordings/run-4000rpm-2.mcap"), "{v}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn item_17_the_sfd_helper_needs_a_complete_journal_state() {
    let o = gearsfd(&["sfd"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "gearsfd: error: the journal state is incomplete (missing --eps, --attitude-deg, --eps-dot, --phi-dot): give \
         all of --eps, --attitude-deg, --eps-dot, --phi-dot (polar) or all of --x-m, --y-m, --vx-m-s, --vy-m-s \
         (fixed frame)"
    );
    let o = gearsfd(&["sfd", "--x-m", "1e-5", "--vy-m-s", "0.1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("gearsfd: error: the journal state is incomplete (missing --y-m, --vx-m-s)")
    );
    let o = gearsfd(&["sfd", "--x-m", "1e-5", "--y-m", "0", "--vx-m-s", "0", "--vy-m-s", "0.1"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn item_21_a_non_positive_clearance_is_refused_with_or_without_the_film() {
    for v in ["0.0", "-1e-4", "-0.0"] {
        for damper in ["sfd", "none", "linear"] {
            let text =
                with("sfd", "clearance_m", v).replace("damper = \"sfd\"", &format!("damper = \"{damper}\""));
            let shown = v.trim_end_matches(".0").replace("-1e-4", "-0.0001");
            assert_eq!(
                err(&text),
                format!("sfd.clearance_m = {shown}: must be in [1e-6, 0.01] m"),
                "{damper}"
            );
        }
    }
    let dir = tmp_dir("clearance");
    let cfg = write_config(&dir, &with("sfd", "clearance_m", "-1e-4"));
    let o =
        gearsfd(&["run", "--rpm", "4000", "--periods", "2", "--no-sfd", "--config", cfg.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        format!("gearsfd: error: in {}: sfd.clearance_m = -0.0001: must be in [1e-6, 0.01] m", cfg.display())
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Third round, item 12: an integer key given a float says how to write it (TOML reads `1e7` as a float,
/// so the documented bounds are written out in digits), an out-of-range or negative integer gets the key's
/// range (not "not an integer"), and a word key given a number lists its words.
#[test]
fn third_round_item_12_integer_and_word_keys_name_their_range_or_words() {
    for (section, key, value, message) in [
        (
            "integrator",
            "max_steps",
            "1e7",
            "integrator.max_steps = 1e7: must be an integer in [1, 10000000000] (write it as 10000000: TOML reads 1e7 \
             as a float)",
        ),
        (
            "output",
            "samples_per_period",
            "1e4",
            "output.samples_per_period = 1e4: must be an integer in [1, 4096]",
        ),
        (
            "output",
            "samples_per_period",
            "32.5",
            "output.samples_per_period = 32.5: must be an integer in [1, 4096]",
        ),
        (
            "output",
            "samples_per_period",
            "4294967296",
            "output.samples_per_period = 4294967296: must be an integer in [1, 4096]",
        ),
        (
            "integrator",
            "max_steps",
            "-1",
            "integrator.max_steps = -1: must be an integer in [1, 10000000000]",
        ),
        (
            "sfd",
            "mode",
            "3",
            "sfd.mode = 3: must be \"fast\" (tables built from the FEM at start-up) or \"exact\" (one FEM solve per call)",
        ),
        ("integrator", "method", "1.5", "integrator.method = 1.5: must be \"rk4\" or \"dopri5\""),
    ] {
        assert_eq!(err(&with(section, key, value)), message, "{section}.{key} = {value}");
    }
    // the comments of `gearsfd params` give integer bounds in digits, as a user must write them
    let text = default_text();
    assert!(text.contains("# RK4 steps per system period; an integer in [1, 1000000];"), "{text}");
}

/// Third round, item 10: `mesh.damping_in_backlash = false` (a discontinuous vector field, no saltation
/// matrices) is warned about at start-up, and the commands that shoot or compute Floquet multipliers or
/// Lyapunov exponents refuse it unless `--allow-discontinuous`.
#[test]
fn third_round_item_10_a_discontinuous_mesh_is_warned_about_and_refused_by_the_analyses() {
    let d = tmp_dir("discontinuous");
    let cfg = write_config(&d, &with("mesh", "damping_in_backlash", "false"));
    let c = cfg.to_str().unwrap();
    let warning = "gearsfd: warning: mesh.damping_in_backlash = false switches the mesh damping off where the \
                   teeth separate: the vector field jumps there, and shooting, Floquet multipliers and Lyapunov \
                   exponents, which need a smooth flow (no saltation matrices are applied), can be wrong without a \
                   sign";
    let run = gearsfd(&["run", "--config", c, "--rpm", "6000", "--periods", "2", "--no-sfd"]);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    assert_eq!(stderr(&run).trim(), warning);
    for (args, command) in [
        (vec!["stability", "--config", c, "--rpm", "6000", "--no-sfd"], "stability"),
        (vec!["run", "--config", c, "--rpm", "6000", "--stability", "--no-sfd"], "run --stability"),
        (vec!["study", "--config", c, "--rpm", "6000:7000:1000", "--dampers", "none"], "study"),
        (vec!["map", "--config", c, "--vary", "sfd.clearance_m=1e-4:2e-4:2", "--dampers", "none"], "map"),
    ] {
        let o = gearsfd(&args);
        assert_eq!(o.status.code(), Some(2), "{command}: {}", stderr(&o));
        assert!(
            stderr(&o).trim().ends_with(&format!(
                "can be wrong without a sign; `gearsfd {command}` computes them: pass --allow-discontinuous to run it \
                 anyway, or set mesh.damping_in_backlash = true"
            )),
            "{command}: {}",
            stderr(&o)
        );
    }
    let allowed =
        gearsfd(&["stability", "--config", c, "--rpm", "6000", "--no-sfd", "--allow-discontinuous"]);
    assert_eq!(allowed.status.code(), Some(0), "{}", stderr(&allowed));
    assert_eq!(stderr(&allowed).trim(), warning);
    std::fs::remove_dir_all(&d).ok();
}

/// Third round, item 11: a documented-slow setting says at start-up what the case will cost, and the run
/// shows that it works (a line every 10 s on a pipe); a cheap run prints neither.
#[test]
fn third_round_item_11_a_slow_case_prints_its_estimate_at_start_up() {
    use std::io::BufRead;
    let d = tmp_dir("estimate");
    let cfg = write_config(&d, &with("sfd", "mode", "\"exact\""));
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearsfd"))
        .args(["run", "--config", cfg.to_str().unwrap(), "--rpm", "8000"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    child.kill().unwrap();
    child.wait().unwrap();
    let prefix = "gearsfd: this case: estimated ≈ ";
    assert!(first.starts_with(prefix), "{first}");
    assert!(
        first.ends_with(" ms each)")
            && first.contains("RK4 steps at 8000 rpm, the film solved by FEM at every call"),
        "{first}"
    );
    // 1.76e4 RK4 steps × 5.4 solves' worth of ≈ 0.5 ms each: tens of seconds (30 s measured, release)
    let seconds: f64 = first[prefix.len()..].split(' ').next().unwrap().parse().unwrap();
    assert!(first[prefix.len()..].contains(" s on one core"), "{first}");
    assert!((20.0..120.0).contains(&seconds), "{first}");
    let cheap = gearsfd(&["run", "--rpm", "8000", "--stability"]);
    assert_eq!(cheap.status.code(), Some(0));
    assert_eq!(stderr(&cheap), "", "a run of a second or two prints no estimate");
    std::fs::remove_dir_all(&d).ok();
}

/// Third round, item 10: the measured tolerance bounds, one value inside and one outside each.
#[test]
fn third_round_item_10_tolerances_are_bounded_where_the_results_stay_within_1_percent() {
    assert!(RunConfig::from_toml_str(&with("integrator", "settle_tolerance", "1e-6")).is_ok());
    assert_eq!(
        err(&with("integrator", "settle_tolerance", "1e-5")),
        "integrator.settle_tolerance = 1e-5: must be in [1e-15, 1e-6]"
    );
    for key in ["abstol", "reltol"] {
        assert!(RunConfig::from_toml_str(&with("integrator", key, "1e-8")).is_ok(), "{key}");
        assert_eq!(
            err(&with("integrator", key, "1e-7")),
            format!("integrator.{key} = 1e-7: must be in [1e-14, 1e-8]")
        );
    }
}
