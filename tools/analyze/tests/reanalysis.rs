//! Reanalysis from the file alone reproduces the producer (schema version 2): the motion class from the
//! recorded Poincaré set (and λ), spectra from the recorded history, and the producer's `ppv_recorded_um`
//! from the recorded `/state` rows, bit for bit; the sampled PPV is below the dense `ppv_um` by at most
//! 1 % at 8000 rpm with the default sampling. Version-1 files are still reanalysed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::path::Path;

use gearsfd::analysis::amplitude_spectrum;
use gearsfd::case::{CaseSink, CaseSpec, Completion, Interrupt, Setup, SinkError, run_case};
use gearsfd::config::RunConfig;
use gearsfd::model::DIM;
use gearsfd::produce::{CasePlace, Grouping, RecordedCase, Recording, run_recorded_case};
use gearsfd::record::{Reader, RunInfo};
use gearsfd_analyze::cases::{Keep, LATERAL, state_index};
use gearsfd_analyze::classify::{Context, classify_all, classify_case};
use gearsfd_analyze::spectrum::{case_spectrum, choose_window, remove_mean};
use gearsfd_analyze::{ScanOptions, scan};

#[derive(Default)]
struct Collect(Vec<[f64; DIM]>);
impl CaseSink for Collect {
    fn state_sample(&mut self, _t_s: f64, x: &[f64; DIM]) -> Result<(), SinkError> {
        self.0.push(*x);
        Ok(())
    }
}

/// `gearsfd run --rpm 8000 --out FILE` (no stability: the class comes from the recorded Poincaré points),
/// through the producer's own recording functions, with the default sampling (64 periods × 32 samples).
fn record_run(path: &Path) -> (RunConfig, Vec<[f64; DIM]>) {
    let cfg = RunConfig::default();
    let setup = Setup::new(&cfg).unwrap();
    let speed = 8000.0;
    let run = RunInfo {
        command_line: "gearsfd run --rpm 8000 --out test.mcap".into(),
        config_toml: cfg.to_toml(),
        case_slots: 1,
        ..RunInfo::default()
    };
    let interrupt = Interrupt::never();
    let rec = Recording::start(path, &run, true, &interrupt).unwrap();
    let req = RecordedCase {
        cfg: &cfg,
        setup: &setup,
        place: CasePlace { case_id: 0, chain: None, point_index: None, direction: None, handover: false },
        spec: CaseSpec::single(&cfg, &setup, speed),
        stability: None,
        family_seed: None,
        pressure_fields: true,
    };
    run_recorded_case(&req, Grouping::PerAnalysis, &mut |g| rec.emit(g), &interrupt).unwrap();
    rec.finish().unwrap();
    let mut again = Collect::default();
    let spec = CaseSpec::single(&cfg, &setup, speed);
    let Completion::Done(_) = run_case(&cfg, &setup, &spec, &mut again, &interrupt).unwrap() else {
        panic!()
    };
    (cfg, again.0)
}

#[test]
fn reanalysis_reproduces_class_spectrum_and_recorded_ppv() {
    let dir = support::tmp("reanalysis");
    let file = dir.join("run-8000rpm.mcap");
    let (cfg, samples) = record_run(&file);
    assert_eq!((cfg.output.recorded_periods, cfg.output.samples_per_period), (64, 32), "default sampling");
    let s = scan(&file, &ScanOptions { rows: Keep::All, quiet: true, ..Default::default() }, &mut |c| {
        // the spectrum from the file equals the spectrum of the simulated samples, bit for bit
        let k = state_index("x1_m").unwrap();
        let sp = case_spectrum(c, k, 5).unwrap();
        let info = c.info.as_ref().unwrap();
        let (used, window, _, _) = choose_window(samples.len(), c.history.dt_s, info.system_period_s);
        let mut x: Vec<f64> = samples[..used].iter().map(|r| r[k]).collect();
        remove_mean(&mut x);
        let direct = amplitude_spectrum(&x, c.history.dt_s, window, None).unwrap();
        assert_eq!(sp.spectrum.amplitude.len(), direct.amplitude.len());
        for (a, b) in sp.spectrum.amplitude.iter().zip(&direct.amplitude) {
            assert_eq!(a.to_bits(), b.to_bits(), "spectrum differs from the simulated samples'");
        }
        Ok(())
    })
    .unwrap();
    let case = &s.cases[0];
    assert_eq!(case.history.samples, samples.len());

    // the class: the producer classified exactly these points (classify_section, no stability analysis)
    let row = classify_case(case, &Context::of(&s));
    assert!(
        row.agrees,
        "recorded {:?} (n {:?}, {:?}), recomputed {:?} (n {:?}): {}",
        row.recorded_class, row.recorded_period_n, row.recorded_reason, row.class, row.period_n, row.reason
    );
    assert_eq!(row.basis, "evidence");
    assert!(row.recorded_reason.is_some(), "schema 2 records the reason");

    // recorded PPV: the producer's `ppv_recorded_um` is reproduced from the recorded /state rows, bit for
    // bit, by this code and by an independent computation from `Reader` ((max − min) × 1e6 of the recorded
    // values), and lies at most 1 % below the dense window PPV of the producer
    let reader = Reader::open(&file).unwrap();
    let h = reader.state_history(0).unwrap();
    let dense = &case.summary.as_ref().unwrap().ppv_um;
    for name in LATERAL {
        let k = state_index(name).unwrap();
        let (lo, hi) =
            h.rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r[k]), b.max(r[k])));
        let independent = (hi - lo) * 1e6;
        let ours = case.ppv_recorded_um(name).unwrap();
        let stored = case.stored_ppv_recorded_um(name).unwrap();
        assert_eq!(ours.to_bits(), independent.to_bits(), "{name}: {ours} vs {independent}");
        assert_eq!(stored.to_bits(), ours.to_bits(), "{name}: stored {stored} vs recomputed {ours}");
        let d = dense[name];
        eprintln!("{name}: recorded {ours:.6} µm, dense {d:.6} µm ({:+.4} %)", 100.0 * (ours / d - 1.0));
        assert!(ours <= d * (1.0 + 1e-12), "{name}: sampled PPV {ours} above the dense {d}");
        assert!(ours >= 0.99 * d, "{name}: sampled PPV {ours} more than 1 % below the dense {d}");
    }
}

#[test]
fn the_reference_recordings_are_reanalysed_consistently() {
    // schema version 2: `run --stability` (shooting, Floquet roles, 16 exponents with their spreads)
    let s = scan(&support::reference(), &ScanOptions { quiet: true, ..Default::default() }, &mut |_| Ok(()))
        .unwrap();
    let rows = classify_all(&s);
    let row = &rows[0];
    assert!(row.agrees && row.class.as_deref() == Some("periodic") && row.period_n == Some(1), "{row:?}");
    assert_eq!(row.basis, "evidence");
    let c = &s.cases[0];
    let dense = &c.summary.as_ref().unwrap().ppv_um;
    for name in LATERAL {
        let (ours, d) = (c.ppv_recorded_um(name).unwrap(), dense[name]);
        assert_eq!(ours.to_bits(), c.stored_ppv_recorded_um(name).unwrap().to_bits(), "{name}");
        assert!(ours <= d * (1.0 + 1e-12) && ours >= 0.99 * d, "{name}: {ours} vs {d}");
    }
    // schema version 1: the version-1 rule (a shooting-converged stable orbit decides)
    let s =
        scan(&support::reference_v1(), &ScanOptions { quiet: true, ..Default::default() }, &mut |_| Ok(()))
            .unwrap();
    assert_eq!(s.schema_version(), Some("1"));
    let row = &classify_all(&s)[0];
    assert!(row.agrees && row.basis == "shooting" && row.period_n == Some(1), "{row:?}");
    let c = &s.cases[0];
    assert_eq!(c.damper(), "sfd", "the damper of a version-1 case comes from its label");
    assert!(c.stored_ppv_recorded_um("x1_m").is_none(), "version 1 has no ppv_recorded_um");
    let dense = &c.summary.as_ref().unwrap().ppv_um;
    for name in LATERAL {
        let (ours, d) = (c.ppv_recorded_um(name).unwrap(), dense[name]);
        assert!(ours <= d * (1.0 + 1e-12) && ours >= 0.99 * d, "{name}: {ours} vs {d}");
    }
}
