//! The run configuration: round trip of the printed defaults and the documented error of each class of bad
//! value.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::config::{ConfigError, RunConfig};

fn default_text() -> String {
    RunConfig::default().to_toml()
}

/// Replace the first line starting with `key =` inside `[section]` by `key = value`.
fn with(section: &str, key: &str, value: &str) -> String {
    let text = default_text();
    let mut out = Vec::new();
    let mut current = String::new();
    let mut done = false;
    for line in text.lines() {
        if line.starts_with('[') {
            current = line.trim_matches(|c| c == '[' || c == ']').to_string();
        }
        if !done && current == section && line.starts_with(&format!("{key} =")) {
            out.push(format!("{key} = {value}"));
            done = true;
        } else {
            out.push(line.to_string());
        }
    }
    assert!(done, "key {section}.{key} not found in the default configuration");
    out.join("\n")
}

fn err(text: &str) -> String {
    RunConfig::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn a_version_1_file_is_read_and_resolved_to_version_2() {
    // version 1: one output.periods for window and history, no [study] section
    let plain: String =
        default_text().lines().filter(|l| !l.starts_with('#')).map(|l| format!("{l}\n")).collect();
    let v1 = plain
        .replace("schema_version = 2", "schema_version = 1")
        .replace("window_periods = 64\nrecorded_periods = 64\n", "periods = 12\n");
    let v1 = match v1.find("[study]") {
        Some(i) => v1[..i].to_string(),
        None => v1,
    };
    let c = RunConfig::from_toml_str(&v1).unwrap();
    assert_eq!((c.output.window_periods, c.output.recorded_periods), (12, 12));
    assert_eq!(c.study, gearsfd::config::StudyToml::default());
    assert!(c.to_toml().contains("schema_version = 2"), "the resolved configuration is current");
    // a version 2 file may not use the version 1 key, and vice versa
    assert_eq!(
        err(&plain.replace("window_periods = 64\n", "periods = 64\nwindow_periods = 64\n")),
        "output.periods = 64: version 2 splits it: use output.window_periods (statistics) and output.recorded_periods (history)"
    );
    assert_eq!(
        err(&default_text().replace("schema_version = 2", "schema_version = 3")),
        "schema_version = 3: this build reads versions [1, 2]"
    );
}

#[test]
fn printed_defaults_parse_back_to_the_same_configuration() {
    let text = default_text();
    let parsed = RunConfig::from_toml_str(&text).unwrap();
    assert_eq!(parsed, RunConfig::default());
    assert_eq!(parsed.to_toml(), text, "printing is a fixed point");
    // the embedded set is docs/parameters.md
    let g = &parsed.gears;
    assert_eq!(g.teeth, [25, 50, 25, 50]);
    assert_eq!(g.mean_stiffness_n_m, [4.0e8, 5.0e8]);
    assert_eq!(g.half_backlash_m, [5.0e-5, 6.0e-5]);
    assert_eq!(g.output_torque_n_m, 400.0);
    let rb = g.base_radii_m();
    for (r, e) in rb.iter().zip([0.035238, 0.070477, 0.035238, 0.070477]) {
        assert!((r - e).abs() < 1e-6, "{r} vs {e}");
    }
    assert!((g.omega_n_rad_s() - 22697.0).abs() < 1.0, "ωn = {}", g.omega_n_rad_s());
    let t = g.system_period_s(6000.0);
    assert!((t - 2.0 * 60.0 / (6000.0 * 25.0)).abs() < 1e-18, "T = {t}");
}

#[test]
fn an_edited_file_changes_the_run() {
    let text = with("load", "input_torque_n_m", "50.0");
    let text = text.replace("output_torque_n_m = 400.0", "output_torque_n_m = 200.0");
    let c = RunConfig::from_toml_str(&text).unwrap();
    assert_eq!(c.gears.input_torque_n_m, 50.0);
    assert_eq!(c.gears.output_torque_n_m, 200.0);
}

#[test]
fn each_class_of_bad_value_gives_the_documented_error() {
    let cases: [(&str, &str, &str, &str); 14] = [
        (
            "gears",
            "mass_kg",
            "[1.2, -2.2, 1.0, 2.8]",
            "gears.mass_kg[1] = -2.2: must be in [0.001, 10000] kg",
        ),
        (
            "gears",
            "inertia_kg_m2",
            "[0.0, 6.5e-3, 6.5e-4, 8.5e-3]",
            "gears.inertia_kg_m2[0] = 0: must be in [1e-7, 1000] kg m²",
        ),
        ("gears", "module_m", "[nan, 0.003]", "gears.module_m[0] = NaN: must be in [0.0001, 0.1] m"),
        (
            "gears",
            "pressure_angle_deg",
            "[20.0, 50.0]",
            "gears.pressure_angle_deg[1] = 50: must be in (0, 45) degrees",
        ),
        ("gears", "teeth", "[25, 50, 3, 50]", "gears.teeth[2] = 3: must be an integer in [5, 1000]"),
        ("mesh", "damping_n_s_m", "[-1.0, 2570.0]", "mesh.damping_n_s_m[0] = -1: must be in [0, 1e6] N s/m"),
        (
            "mesh",
            "half_backlash_m",
            "[5.0e-5, inf]",
            "mesh.half_backlash_m[1] = inf: must be in [1e-7, 0.001] m",
        ),
        (
            "load",
            "output_torque_n_m",
            "300.0",
            "load.output_torque_n_m = 300: must equal T1 (Rb2/Rb1)(Rb4/Rb3) = 400 N m for load.input_torque_n_m = \
             100 N m and gears.teeth = [25, 50, 25, 50]",
        ),
        (
            "integrator",
            "steps_per_period",
            "0",
            "integrator.steps_per_period = 0: must be an integer in [1, 1000000]",
        ),
        ("integrator", "abstol", "0.0", "integrator.abstol = 0: must be in [1e-14, 1e-8]"),
        ("output", "window_periods", "0", "output.window_periods = 0: must be an integer in [1, 100000]"),
        ("study", "lyapunov_exponents", "17", "study.lyapunov_exponents = 17: must be an integer in [1, 16]"),
        (
            "study",
            "dampers",
            "[]",
            "study.dampers = []: must be a list of distinct \"sfd\", \"none\", \"linear\" (1 to 3)",
        ),
        (
            "sweep",
            "speed_max_rpm",
            "1000.0",
            "sweep.speed_max_rpm = 1000: must be ≥ sweep.speed_min_rpm = 2000",
        ),
    ];
    for (section, key, value, expected) in cases {
        assert_eq!(err(&with(section, key, value)), expected, "{section}.{key} = {value}");
    }
    // TVMS amplitudes that would make the stiffness negative
    assert_eq!(
        err(&with("mesh", "stiffness_harmonics_n_m", "[[3.0e8, 2.0e8], [1.0e8]]")
            .replace("stiffness_phases_rad = [[0.0], [0.0]]", "stiffness_phases_rad = [[0.0, 0.0], [0.0]]")),
        "mesh.stiffness_harmonics_n_m[0] = [300000000.0, 200000000.0] (sum 5e8): the amplitudes must sum to less than \
         mesh.mean_stiffness_n_m[0] = 4e8, or the stiffness turns negative"
    );
    // a phase list that does not match its amplitudes
    assert_eq!(
        err(&with("mesh", "ste_phases_rad", "[[0.0, 1.0], [0.0]]")),
        "mesh.ste_phases_rad[0] = 2 phases: must have one phase per amplitude of mesh.ste_harmonics_m[0] (1)"
    );
    // schema version
    assert_eq!(
        err(&default_text().replace("schema_version = 2", "schema_version = 7")),
        "schema_version = 7: this build reads versions [1, 2]"
    );
}

#[test]
fn unknown_keys_wrong_types_and_missing_keys_are_errors_naming_the_key() {
    let typo = default_text().replace("mass_kg =", "mass_kgs =");
    assert_eq!(
        err(&typo),
        "gears.mass_kgs = (unknown key): not a key of [gears] (expected one of `teeth`, `module_m`, \
         `pressure_angle_deg`, `mass_kg`, `inertia_kg_m2`)"
    );
    assert_eq!(
        err(&with("integrator", "method", "\"euler\"")),
        "integrator.method = \"euler\": must be `rk4` or `dopri5`"
    );
    let missing: String =
        default_text().lines().filter(|l| !l.starts_with("reltol")).collect::<Vec<_>>().join("\n");
    assert_eq!(
        err(&missing),
        "integrator.reltol = (missing): required: `gearsfd params` prints a complete configuration"
    );
    assert_eq!(
        err(&with("gears", "mass_kg", "[1.2, \"x\", 1.0, 2.8]")),
        "gears.mass_kg[1] = \"x\": must be a number"
    );
    assert_eq!(
        err(&with("gears", "teeth", "[25, -50, 25, 50]")),
        "gears.teeth[1] = -50: must be an integer in [5, 1000]"
    );
    assert_eq!(
        err(&format!("unknown = 1\n{}", default_text())).split(':').next(),
        Some("unknown = (unknown key)")
    );
    // not TOML at all: an error with the line and column, no panic
    match RunConfig::from_toml_str("[[[").unwrap_err() {
        ConfigError::Syntax(m) => assert!(m.starts_with("line 1, column "), "{m}"),
        e => panic!("{e}"),
    }
    assert_eq!(RunConfig::from_toml_str("").unwrap_err().key(), Some("schema_version"));
}

#[test]
fn sfd_section_errors_name_the_key() {
    // a clearance the static load would close: static ε = |F|/k_e/c ≥ 0.9 (docs/parameters.md: ε ≈ 0.38 by default)
    assert_eq!(
        err(&with("sfd", "clearance_m", "6.0e-5")),
        "sfd.clearance_m = 6e-5: the static load would close the film at damper 1: static eccentricity ratio \
         0.946 (load 2837.8 N / cage stiffness 5e7 N/m) must be < 0.9, i.e. clearance_m > 6.3062e-5 m (or stiffer \
         cages, supports.cage_stiffness_n_m)"
    );
    // …but the same clearance is fine without the film
    let text = with("sfd", "clearance_m", "6.0e-5").replace("damper = \"sfd\"", "damper = \"none\"");
    assert!(RunConfig::from_toml_str(&text).is_ok());
    assert_eq!(
        err(&with("sfd", "viscosity_pa_s", "-0.02")),
        "sfd.viscosity_pa_s = -0.02: must be in [0.0001, 10] Pa s"
    );
    assert_eq!(err(&with("sfd", "n_theta", "4")), "sfd.n_theta = 4: must be an integer in [8, 4096]");
    assert_eq!(
        err(&with("sfd", "density_kg_m3", "0.0")),
        "sfd.density_kg_m3 = 0: must be in [100, 20000] kg/m³"
    );
    // the default set's static eccentricity is the documented ≈ 0.38
    let g = RunConfig::default().gears;
    let load = g.static_support_loads_n()[0];
    let eps = load[0].hypot(load[1]) / g.cage_stiffness_n_m[0] / 1.5e-4;
    assert!((eps - 0.378).abs() < 0.002, "{eps}");
}
