//! Files that are not gearsfd recordings of a supported version give clear errors.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches may panic

mod record_support;

use std::collections::BTreeMap;

use gearsfd::record::{Reader, RecordError, SCHEMA_VERSION};

fn tmp(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name)
}

/// An MCAP written with the raw mcap crate: one JSON message, and optionally a metadata record.
fn raw_mcap(metadata: Option<(&str, BTreeMap<String, String>)>) -> Vec<u8> {
    let mut w = mcap::Writer::new(std::io::Cursor::new(Vec::new())).unwrap();
    if let Some((name, map)) = metadata {
        w.write_metadata(&mcap::records::Metadata { name: name.to_owned(), metadata: map }).unwrap();
    }
    let schema = w.add_schema("other.Thing", "jsonschema", b"{}").unwrap();
    let channel = w.add_channel(schema, "/thing", "json", &BTreeMap::new()).unwrap();
    let header =
        mcap::records::MessageHeader { channel_id: channel, sequence: 1, log_time: 5, publish_time: 5 };
    w.write_to_known_channel(&header, br#"{"a":1}"#).unwrap();
    w.finish().unwrap();
    w.into_inner().into_inner()
}

fn gearsfd_metadata(schema_version: &str) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("software_version".to_owned(), "9.9.9".to_owned()),
        ("schema_version".to_owned(), schema_version.to_owned()),
        ("command_line".to_owned(), "gearsfd run".to_owned()),
        ("config_toml".to_owned(), String::new()),
    ])
}

#[test]
fn non_mcap_file_is_rejected_with_its_path() {
    let path = tmp("not-an-mcap.txt");
    std::fs::write(&path, "[sweep]\nspeed_rpm = 1000\n").unwrap();
    let err = Reader::open(&path).unwrap_err();
    assert!(matches!(err, RecordError::NotMcap { .. }), "{err:?}");
    assert_eq!(
        err.to_string(),
        format!("{}: not an MCAP file (missing MCAP magic bytes at the start)", path.display())
    );
    let err = Reader::from_bytes(b"", "empty.mcap").unwrap_err();
    assert_eq!(err.to_string(), "empty.mcap: not an MCAP file (missing MCAP magic bytes at the start)");
}

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let path = tmp("does-not-exist.mcap");
    let err = Reader::open(&path).unwrap_err();
    assert!(matches!(err, RecordError::Io { .. }));
    assert!(err.to_string().starts_with(&path.display().to_string()));
}

#[test]
fn mcap_from_another_producer_is_rejected() {
    let bytes = raw_mcap(None);
    let err = Reader::from_bytes(&bytes, "other.mcap").unwrap_err();
    assert!(matches!(err, RecordError::ForeignProducer { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.starts_with(
            "other.mcap: not a gearsfd recording (no `gearsfd` metadata record; header library \"mcap-rust/"
        ),
        "{text}"
    );
    // Another producer's metadata under a different name does not count either.
    let bytes = raw_mcap(Some(("rosbag", gearsfd_metadata(SCHEMA_VERSION))));
    let err = Reader::from_bytes(&bytes, "other.mcap").unwrap_err();
    assert!(matches!(err, RecordError::ForeignProducer { .. }), "{err:?}");
}

#[test]
fn unsupported_schema_version_is_rejected() {
    let bytes = raw_mcap(Some(("gearsfd", gearsfd_metadata("999"))));
    let err = Reader::from_bytes(&bytes, "future.mcap").unwrap_err();
    match &err {
        RecordError::SchemaVersion { found, supported } => {
            assert_eq!(found, "999");
            assert_eq!(
                supported,
                &vec![
                    "1".to_owned(),
                    "2".to_owned(),
                    "3".to_owned(),
                    "4".to_owned(),
                    SCHEMA_VERSION.to_owned()
                ]
            );
        }
        other => panic!("expected SchemaVersion, got {other:?}"),
    }
    assert_eq!(
        err.to_string(),
        "unsupported recording schema_version \"999\" (this gearsfd reads [\"1\", \"2\", \"3\", \"4\", \"5\"])"
    );
}

#[test]
fn supported_version_from_raw_writer_is_read_and_wrong_schema_is_named() {
    let bytes = raw_mcap(Some(("gearsfd", gearsfd_metadata(SCHEMA_VERSION))));
    let r = Reader::from_bytes(&bytes, "raw.mcap").unwrap();
    assert_eq!(r.messages("/thing").count(), 1);
    assert_eq!(r.metadata().unwrap().software_version, "9.9.9");
    // no end record: the producer did not finish the file in gearsfd's sense
    assert!(r.warnings()[0].contains("did not finish"));
    assert!(r.cases().unwrap().is_empty());
}

#[test]
fn metadata_without_a_key_is_rejected() {
    let mut meta = gearsfd_metadata(SCHEMA_VERSION);
    meta.remove("config_toml");
    let bytes = raw_mcap(Some(("gearsfd", meta)));
    let err = Reader::from_bytes(&bytes, "raw.mcap").unwrap_err();
    assert_eq!(err.to_string(), "raw.mcap: `gearsfd` metadata record has no key \"config_toml\"");
}
