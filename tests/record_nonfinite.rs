//! Non-finite numbers never reach a file: the writer names the topic and field instead.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches may panic

mod record_support;

use gearsfd::record::{DamperId, Reader, RecordError, Writer, WriterOptions};
use record_support as s;

fn writer() -> Writer<std::io::Cursor<Vec<u8>>> {
    let mut w =
        Writer::new(std::io::Cursor::new(Vec::new()), "mem", &s::run_info(), WriterOptions::default())
            .unwrap();
    w.write(&s::case(1, 1000.0)).unwrap();
    w
}

fn non_finite(err: RecordError) -> (&'static str, String) {
    match err {
        RecordError::NonFinite { topic, field } => (topic, field),
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

#[test]
fn nan_in_a_state_row_names_topic_and_field() {
    let mut w = writer();
    let mut block = s::state_block(1, 0.0, 1e-3, 8);
    block.rows[3][7] = f64::NAN;
    let err = w.write(&block).unwrap_err();
    assert_eq!(
        err.to_string(),
        "non-finite number in /state message at field `rows[3][7]`; message not written"
    );
    assert_eq!(non_finite(err), ("/state", "rows[3][7]".to_owned()));
}

#[test]
fn every_kind_of_field_is_located() {
    let mut w = writer();
    let mut p = s::pressure(1, DamperId::Second, 0.1);
    p.force_n[1] = f64::INFINITY;
    assert_eq!(non_finite(w.write(&p).unwrap_err()), ("/sfd/pressure", "force_n[1]".to_owned()));

    let mut p = s::pressure(1, DamperId::First, 0.1);
    p.eps = f64::NEG_INFINITY;
    assert_eq!(non_finite(w.write(&p).unwrap_err()).1, "eps");

    let mut m = s::summary(1);
    m.ppv_um.insert("y2_m".to_owned(), f64::NAN);
    assert_eq!(non_finite(w.write(&m).unwrap_err()), ("/summary", "ppv_um.y2_m".to_owned()));

    let mut m = s::summary(1);
    m.lambda_max_1_s = Some(f64::NAN);
    assert_eq!(non_finite(w.write(&m).unwrap_err()).1, "lambda_max_1_s");

    let mut m = s::summary(1);
    m.mesh_force_stage2.dynamic_factor = f64::INFINITY;
    assert_eq!(non_finite(w.write(&m).unwrap_err()).1, "mesh_force_stage2.dynamic_factor");

    let mut l = s::lyapunov(1);
    l.history.as_mut().unwrap().exponents_1_s[1][2] = f64::NAN;
    assert_eq!(
        non_finite(w.write(&l).unwrap_err()),
        ("/stability/lyapunov", "history.exponents_1_s[1][2]".to_owned())
    );

    let mut f = s::floquet(1);
    f.multipliers_im[3] = f64::NAN;
    assert_eq!(non_finite(w.write(&f).unwrap_err()).1, "multipliers_im[3]");

    let mut sw = s::sweep(vec![1]);
    sw.bifurcation_events[0].critical_multiplier[1] = f64::INFINITY;
    assert_eq!(
        non_finite(w.write(&sw).unwrap_err()),
        ("/sweep", "bifurcation_events[0].critical_multiplier[1]".to_owned())
    );

    let mut c = s::case(2, 1000.0);
    c.speed_rpm = f64::NAN;
    assert_eq!(non_finite(w.write(&c).unwrap_err()), ("/case", "speed_rpm".to_owned()));

    let mut ps = s::poincare(1);
    ps.t_s[5] = f64::NAN;
    assert_eq!(non_finite(w.write(&ps).unwrap_err()), ("/poincare", "t_s[5]".to_owned()));
}

#[test]
fn a_refused_message_leaves_the_file_intact() {
    let mut w = writer();
    let mut bad = s::state_block(1, 0.0, 1e-3, 8);
    bad.rows[0][0] = f64::NAN;
    assert!(w.write(&bad).is_err());
    let mut p = s::pressure(1, DamperId::First, 0.1);
    p.pressure_pa.pop();
    let err = w.write(&p).unwrap_err();
    assert!(matches!(err, RecordError::Invalid { topic: "/sfd/pressure", .. }), "{err:?}");
    assert!(err.to_string().contains("pressure_pa has 119 entries, expected n_theta·n_z = 24·5 = 120"));
    w.write(&s::state_block(1, 0.0, 1e-3, 8)).unwrap();
    let (bytes, summary) = w.finish_into_inner().unwrap();
    assert_eq!(summary.message_count, 2);
    let r = Reader::from_bytes(bytes.get_ref(), "mem").unwrap();
    assert!(r.warnings().is_empty());
    assert_eq!(r.states(1).unwrap().len(), 1);
    assert!(r.states(1).unwrap()[0].rows.iter().flatten().all(|v| v.is_finite()));
}
