//! Equality of two recordings (resume, thread count, shards + merge): their messages ordered by
//! (log_time, topic) have byte-identical JSON, their schemas are identical, and their `gearsfd` metadata
//! agree except `command_line`; the configurations agree setting by setting ([`config_settings`]: the
//! comments that document each key's range are not part of it). Chunking, compression, MCAP sequence
//! numbers and file order are not compared.

use super::Reader;

/// The first difference between two recordings.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Difference {
    /// A metadata key differs.
    #[error("metadata {key} differs: {a:?} vs {b:?}")]
    Metadata {
        /// The key.
        key: &'static str,
        /// Values.
        a: String,
        #[allow(missing_docs)]
        b: String,
    },
    /// The message counts differ.
    #[error("{a} messages vs {b}")]
    Count {
        #[allow(missing_docs)]
        a: usize,
        #[allow(missing_docs)]
        b: usize,
    },
    /// A message differs.
    #[error("message {index} in (log_time, topic) order differs: {a} vs {b}")]
    Message {
        /// Position in (log_time, topic) order.
        index: usize,
        /// Short descriptions.
        a: String,
        #[allow(missing_docs)]
        b: String,
    },
}

fn ordered<'a>(r: &'a Reader, skip: &[&str]) -> Vec<(u64, &'a str, &'a str, &'a [u8])> {
    let mut v: Vec<_> = r
        .all_messages()
        .iter()
        .filter(|m| !skip.contains(&m.topic.as_str()))
        .map(|m| (m.log_time_ns, m.topic.as_str(), m.schema_name.as_str(), m.data.as_slice()))
        .collect();
    v.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)));
    v
}

/// The settings of a recorded configuration: its lines without comments and blank lines. The comments
/// (each key's documented range) change with the build that wrote them, the settings do not.
pub fn config_settings(text: &str) -> String {
    text.lines()
        .map(str::trim_end)
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .collect::<Vec<_>>()
        .join("\n")
}

/// Compare two recordings under the equality above.
pub fn compare(a: &Reader, b: &Reader) -> Result<(), Difference> {
    compare_except(a, b, &Except::default())
}

/// What [`compare_except`] leaves out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Except<'a> {
    /// Topics whose messages are not compared (e.g. those a newer schema version adds).
    pub topics: &'a [&'a str],
    /// Metadata keys not compared (e.g. `schema_version`).
    pub metadata: &'a [&'a str],
}

/// [`compare`] without the topics and metadata keys of `except`: a recording of an older schema version
/// against the same command re-run by this build.
pub fn compare_except(a: &Reader, b: &Reader, except: &Except<'_>) -> Result<(), Difference> {
    let (ma, mb) = (a.metadata(), b.metadata());
    let field = |m: Option<&super::RecordingMetadata>, k: &str| -> String {
        match (m, k) {
            (None, _) => "(missing)".into(),
            (Some(m), "software_version") => m.software_version.clone(),
            (Some(m), "schema_version") => m.schema_version.clone(),
            (Some(m), "config_toml") => config_settings(&m.config_toml),
            (Some(m), "preset") => m.preset.clone().unwrap_or_default(),
            (Some(m), "plan_digest") => m.plan_digest.clone().unwrap_or_default(),
            (Some(m), "shard") => m.shard_json.clone().unwrap_or_default(),
            (Some(m), _) => m.plan_json.clone().unwrap_or_default(),
        }
    };
    for key in ["software_version", "schema_version", "config_toml", "preset", "plan", "plan_digest", "shard"]
        .into_iter()
        .filter(|k| !except.metadata.contains(k))
    {
        let (x, y) = (field(ma, key), field(mb, key));
        if x != y {
            return Err(Difference::Metadata { key, a: x, b: y });
        }
    }
    let (x, y) = (ordered(a, except.topics), ordered(b, except.topics));
    if x.len() != y.len() {
        return Err(Difference::Count { a: x.len(), b: y.len() });
    }
    let show = |m: &(u64, &str, &str, &[u8])| {
        format!("{} at {} ns ({}): {}", m.1, m.0, m.2, String::from_utf8_lossy(&m.3[..m.3.len().min(120)]))
    };
    for (index, (p, q)) in x.iter().zip(&y).enumerate() {
        if p != q {
            return Err(Difference::Message { index, a: show(p), b: show(q) });
        }
    }
    Ok(())
}
