//! The committed reference recording (recordings/reference/run-8000rpm.mcap) stays readable, and the current
//! code, given only the configuration embedded in it, reproduces its state history and summary. A deliberate
//! change of the numerics must regenerate the reference (see recordings/README.md).
#![allow(clippy::unwrap_used, clippy::expect_used)]
use gearsfd::config::RunConfig;
use gearsfd::model::DIM;
use gearsfd::record::{EndStatus, Reader};
mod common;
use gearsfd::case::{CaseSink, Setup, SinkError};
use gearsfd::vocab::MotionClass;

#[derive(Default)]
struct Collect(Vec<[f64; DIM]>);
impl CaseSink for Collect {
    fn state_sample(&mut self, _t_s: f64, x: &[f64; DIM]) -> Result<(), SinkError> {
        self.0.push(*x);
        Ok(())
    }
}

#[test]
fn reference_recording_is_reproduced_from_its_embedded_configuration() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/recordings/reference/run-8000rpm.mcap");
    let r = Reader::open(path).unwrap();
    assert!(r.warnings().is_empty());
    assert_eq!(r.end_status(), Some(EndStatus::Complete));
    let meta = r.metadata().unwrap();
    assert_eq!(
        meta.command_line,
        "gearsfd run --rpm 8000 --periods 8 --stability --out recordings/reference/run-8000rpm.mcap"
    );
    let cfg = RunConfig::from_toml_str(r.config_toml().unwrap()).unwrap();
    let case = &r.cases().unwrap()[0];
    let setup = Setup::new(&cfg).unwrap();
    let mut again = Collect::default();
    let mut spec = gearsfd::case::CaseSpec::single(&cfg, &setup, case.speed_rpm);
    // the recording ran with --stability: 200 stroboscopic points
    spec.window.poincare_points = case.poincare_points.unwrap();
    let result =
        match gearsfd::case::run_case(&cfg, &setup, &spec, &mut again, &gearsfd::case::Interrupt::never())
            .unwrap()
        {
            gearsfd::case::Completion::Done(r) => r,
            gearsfd::case::Completion::Interrupted => panic!(),
        };
    let hist = r.state_history(0).unwrap();
    assert_eq!(hist.rows.len(), again.0.len());
    for (k, (a, b)) in hist.rows.iter().zip(&again.0).enumerate() {
        for i in 0..DIM {
            assert!(
                (a[i] - b[i]).abs() <= 1e-12 * a[i].abs().max(1e-9),
                "sample {k}, state {i}: {} vs {}",
                a[i],
                b[i]
            );
        }
    }
    let s = r.summary(0).unwrap().unwrap();
    assert_eq!(s.motion_class, MotionClass::Periodic);
    assert_eq!(s.period_n, Some(1));
    for name in ["x1_m", "y1_m", "y4_m"] {
        let (a, b) = (s.ppv_um[name], result.summary.ppv_um[name]);
        assert!((a - b).abs() <= 1e-9 * a, "{name}: {a} vs {b}");
    }
    // the recorded stability: a stable period-1 orbit with Σλ ≈ ⟨tr J⟩
    let f = r.floquet(0).unwrap().unwrap();
    assert!(f.max_modulus < 1.0);
    let l = r.lyapunov(0).unwrap().unwrap();
    assert!((l.sum_1_s - l.mean_trace_1_s).abs() < 1e-3 * l.sum_1_s.abs());
}
