//! Reading the configuration text: fixed-length arrays that refuse any other length, `"auto"` or a value,
//! and every syntax, type, length and key error turned into a one-line [`ConfigError`] that names the key.

use super::{Auto, AutoWord, ConfigError, ConfigToml, invalid};
use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Unexpected, Visitor};
use std::fmt;
use std::marker::PhantomData;

/// The largest configuration text read (bytes); `gearsfd params` prints about 6 kB.
pub const MAX_CONFIG_BYTES: usize = 1 << 20;

/// `deserialize_with` for a fixed-length array `[T; N]`: serde's own impl silently ignores extra
/// elements; this one counts them and refuses any length other than `N`.
pub(super) fn fixed<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct Fixed<T, const N: usize>(PhantomData<T>);

    impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for Fixed<T, N> {
        type Value = [T; N];

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "an array of exactly {N} elements")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
            let mut items = Vec::with_capacity(N);
            while items.len() < N {
                match seq.next_element::<T>()? {
                    Some(x) => items.push(x),
                    None => {
                        return Err(de::Error::custom(format!(
                            "must have exactly {N} elements (got {})",
                            items.len()
                        )));
                    }
                }
            }
            let mut extra = 0usize;
            while seq.next_element::<IgnoredAny>()?.is_some() {
                extra += 1;
            }
            if extra > 0 {
                return Err(de::Error::custom(format!("must have exactly {N} elements (got {})", N + extra)));
            }
            items.try_into().map_err(|_| de::Error::custom(format!("must have exactly {N} elements")))
        }
    }

    d.deserialize_seq(Fixed::<T, N>(PhantomData))
}

/// A value type that may stand in for `"auto"`.
pub(super) trait AutoValue: Sized {
    /// What the key accepts, for the type error.
    const EXPECTED: &'static str;
    /// From a TOML integer.
    fn from_i64(v: i64) -> Option<Self>;
    /// From a TOML float.
    fn from_f64(v: f64) -> Option<Self>;
}

impl AutoValue for u32 {
    const EXPECTED: &'static str = "a positive integer or \"auto\"";
    fn from_i64(v: i64) -> Option<Self> {
        u32::try_from(v).ok()
    }
    fn from_f64(_: f64) -> Option<Self> {
        None
    }
}

impl AutoValue for f64 {
    const EXPECTED: &'static str = "a number or \"auto\"";
    fn from_i64(v: i64) -> Option<Self> {
        Some(v as f64)
    }
    fn from_f64(v: f64) -> Option<Self> {
        Some(v)
    }
}

impl<'de, T: AutoValue> Deserialize<'de> for Auto<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);

        impl<'v, T: AutoValue> Visitor<'v> for V<T> {
            type Value = Auto<T>;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(T::EXPECTED)
            }

            fn visit_str<E: de::Error>(self, s: &str) -> Result<Auto<T>, E> {
                if s == "auto" {
                    Ok(Auto::Word(AutoWord::Auto))
                } else {
                    Err(E::invalid_value(Unexpected::Str(s), &self))
                }
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Auto<T>, E> {
                T::from_i64(v).map(Auto::Value).ok_or_else(|| E::invalid_value(Unexpected::Signed(v), &self))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Auto<T>, E> {
                match i64::try_from(v) {
                    Ok(i) => self.visit_i64(i),
                    Err(_) => Err(E::invalid_value(Unexpected::Unsigned(v), &self)),
                }
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Auto<T>, E> {
                T::from_f64(v).map(Auto::Value).ok_or_else(|| E::invalid_value(Unexpected::Float(v), &self))
            }
        }

        d.deserialize_any(V::<T>(PhantomData))
    }
}

/// Parse `text` into the configuration as written (syntax, types, lengths and keys; the ranges are
/// checked by [`super::RunConfig::from_toml`]).
pub(super) fn parse(text: &str) -> Result<ConfigToml, ConfigError> {
    if text.len() > MAX_CONFIG_BYTES {
        return Err(ConfigError::TooLarge { bytes: text.len() as u64, max: MAX_CONFIG_BYTES as u64 });
    }
    let de = toml::Deserializer::parse(text).map_err(|e| syntax(text, &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| keyed(text, e))
}

/// Line and column (1-based) of byte `at` of `text`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let at = (0..=at.min(text.len())).rev().find(|i| text.is_char_boundary(*i)).unwrap_or(0);
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

fn syntax(text: &str, e: &toml::de::Error) -> ConfigError {
    let msg = e.message().trim().replace('\n', "; ");
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            ConfigError::Syntax(format!("line {line}, column {column}: {msg}"))
        }
        None => ConfigError::Syntax(msg),
    }
}

/// The text of the offending value, on one line and short.
fn value_text(text: &str, span: Option<std::ops::Range<usize>>) -> String {
    const MAX_CHARS: usize = 60;
    let Some(raw) = span.and_then(|s| text.get(s)) else { return "(?)".to_string() };
    let one_line = raw.split_whitespace().collect::<Vec<_>>().join(" ");
    if one_line.chars().count() > MAX_CHARS {
        format!("{}…", one_line.chars().take(MAX_CHARS).collect::<String>())
    } else if one_line.is_empty() {
        "(?)".to_string()
    } else {
        one_line
    }
}

/// serde's "expected …" in the words of the key docs.
fn human_expected(expected: &str) -> String {
    match expected {
        "f64" => "a number".to_string(),
        "u32" | "u64" | "usize" => "a non-negative integer".to_string(),
        "a boolean" => "true or false".to_string(),
        "a sequence" => "an array".to_string(),
        "struct ConfigToml" | "a map" => "a table".to_string(),
        e if e.starts_with("struct ") => "a table".to_string(),
        e => e.to_string(),
    }
}

/// The word in back quotes after `prefix` in `msg` (`unknown field `x`, …` → `x`).
fn quoted_after<'a>(msg: &'a str, prefix: &str) -> Option<&'a str> {
    msg.strip_prefix(prefix)?.strip_prefix('`')?.split('`').next()
}

fn keyed(text: &str, e: serde_path_to_error::Error<toml::de::Error>) -> ConfigError {
    let path = e.path().to_string();
    let inner = e.into_inner();
    let msg = inner.message().trim().replace('\n', "; ");
    let join =
        |leaf: &str| if path == "." || path.is_empty() { leaf.to_string() } else { format!("{path}.{leaf}") };
    if let Some(field) = quoted_after(&msg, "unknown field ") {
        // serde's list of the expected fields follows: keep it, it is the list of valid keys.
        let expected =
            msg.split_once(", expected ").map_or(String::new(), |(_, e)| format!(" (expected {e})"));
        let key = if path.ends_with(field) { path.clone() } else { join(field) };
        let section = match key.rsplit_once('.') {
            Some((s, _)) => format!("[{s}]"),
            None => "the configuration".to_string(),
        };
        return invalid(key, "(unknown key)", format!("not a key of {section}{expected}"));
    }
    if let Some(field) = quoted_after(&msg, "missing field ") {
        return invalid(
            join(field),
            "(missing)",
            "required: `gearsfd params` prints a complete configuration",
        );
    }
    let key = if path == "." || path.is_empty() { "(top level)".to_string() } else { path };
    // an integer or word key given another kind of value: its own range or words, not serde's type name
    if !msg.starts_with("must ")
        && let Some(d) = super::keys::key_doc(key.split('[').next().unwrap_or(&key))
    {
        let value = value_text(text, inner.span());
        match d.allowed {
            super::keys::Allowed::Int { lo, hi } => {
                let hint = match value.parse::<f64>() {
                    Ok(x)
                        if x.fract() == 0.0
                            && x >= lo as f64
                            && x <= hi as f64
                            && value.parse::<i64>().is_err() =>
                    {
                        format!(" (write it as {}: TOML reads {value} as a float)", x as u64)
                    }
                    _ => String::new(),
                };
                // a key that also takes "auto" says so (serde's expectation names it)
                let auto = if msg.contains("\"auto\"") { " or \"auto\"" } else { "" };
                return invalid(key, value, format!("must be {}{auto}{hint}", d.allowed.describe()));
            }
            super::keys::Allowed::Words(words) if !msg.contains("unknown variant") => {
                return invalid(key, value, format!("must be {words}"));
            }
            _ => {}
        }
    }
    let allowed = if msg.starts_with("must ") {
        msg
    } else if let Some((_, expected)) = msg.split_once(", expected ") {
        format!("must be {}", human_expected(expected))
    } else {
        msg
    };
    invalid(key, value_text(text, inner.span()), allowed)
}

/// `[study] lyapunov`: one of the words, or a boolean as written before `"auto"` existed (`true` is
/// `"always"`, so an old configuration keeps its numbers; `false` is `"never"`).
impl<'de> Deserialize<'de> for super::LyapunovMode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use super::LyapunovMode as M;
        struct V;

        impl Visitor<'_> for V {
            type Value = M;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("\"auto\", \"always\" or \"never\" (true = \"always\", false = \"never\")")
            }

            fn visit_bool<E: de::Error>(self, v: bool) -> Result<M, E> {
                Ok(if v { M::Always } else { M::Never })
            }

            fn visit_str<E: de::Error>(self, s: &str) -> Result<M, E> {
                match s {
                    "auto" => Ok(M::Auto),
                    "always" => Ok(M::Always),
                    "never" => Ok(M::Never),
                    _ => Err(E::invalid_value(Unexpected::Str(s), &self)),
                }
            }
        }

        d.deserialize_any(V)
    }
}
