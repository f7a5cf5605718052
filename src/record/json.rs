//! JSON encoding of messages with a guard against non-finite numbers.
//!
//! serde_json silently writes NaN and ±∞ as `null`. The formatter below refuses every `null`
//! instead and remembers where it was in the document, so the writer can report
//! `RecordError::NonFinite { topic, field: "rows[3][7]" }`. This is sound because the message
//! structs never serialise `null` on purpose: optional fields are skipped when absent
//! (see `messages.rs`). The check costs one pass that serialisation makes anyway.

use std::io;

use serde::Serialize;
use serde_json::ser::{CharEscape, CompactFormatter, Formatter};

/// One step of the path to the value being written.
#[derive(Debug)]
enum Segment {
    Key(String),
    Index(usize),
}

/// Compact JSON with a path-tracking refusal of `null`.
struct FiniteFormatter<'a> {
    path: Vec<Segment>,
    in_key: bool,
    bad_field: &'a mut Option<String>,
}

impl FiniteFormatter<'_> {
    fn path_string(&self) -> String {
        let mut s = String::new();
        for seg in &self.path {
            match seg {
                Segment::Key(k) => {
                    if !s.is_empty() {
                        s.push('.');
                    }
                    s.push_str(k);
                }
                Segment::Index(i) => {
                    s.push('[');
                    s.push_str(&i.to_string());
                    s.push(']');
                }
            }
        }
        s
    }
}

impl Formatter for FiniteFormatter<'_> {
    fn write_null<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        *self.bad_field = Some(self.path_string());
        Err(io::Error::new(io::ErrorKind::InvalidData, "non-finite number"))
    }

    fn write_string_fragment<W: ?Sized + io::Write>(
        &mut self,
        writer: &mut W,
        fragment: &str,
    ) -> io::Result<()> {
        if self.in_key
            && let Some(Segment::Key(k)) = self.path.last_mut()
        {
            k.push_str(fragment);
        }
        CompactFormatter.write_string_fragment(writer, fragment)
    }

    fn write_char_escape<W: ?Sized + io::Write>(
        &mut self,
        writer: &mut W,
        char_escape: CharEscape,
    ) -> io::Result<()> {
        if self.in_key
            && let Some(Segment::Key(k)) = self.path.last_mut()
        {
            k.push('?');
        }
        CompactFormatter.write_char_escape(writer, char_escape)
    }

    fn begin_array<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.path.push(Segment::Index(0));
        CompactFormatter.begin_array(writer)
    }

    fn end_array<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.path.pop();
        CompactFormatter.end_array(writer)
    }

    fn begin_array_value<W: ?Sized + io::Write>(&mut self, writer: &mut W, first: bool) -> io::Result<()> {
        if !first && let Some(Segment::Index(i)) = self.path.last_mut() {
            *i += 1;
        }
        CompactFormatter.begin_array_value(writer, first)
    }

    fn begin_object<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.path.push(Segment::Key(String::new()));
        CompactFormatter.begin_object(writer)
    }

    fn end_object<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.path.pop();
        CompactFormatter.end_object(writer)
    }

    fn begin_object_key<W: ?Sized + io::Write>(&mut self, writer: &mut W, first: bool) -> io::Result<()> {
        if let Some(Segment::Key(k)) = self.path.last_mut() {
            k.clear();
        }
        self.in_key = true;
        CompactFormatter.begin_object_key(writer, first)
    }

    fn end_object_key<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.in_key = false;
        CompactFormatter.end_object_key(writer)
    }
}

/// Why a message could not be encoded.
#[derive(Debug)]
pub(crate) enum EncodeFailure {
    /// A non-finite float at this field path.
    NonFinite(String),
    /// Any other serde_json failure (not expected for the message structs).
    Json(serde_json::Error),
}

/// Encode `msg` as compact JSON into `out` (cleared first). On failure `out` holds garbage that
/// must not be written anywhere.
pub(crate) fn encode_finite<M: Serialize + ?Sized>(msg: &M, out: &mut Vec<u8>) -> Result<(), EncodeFailure> {
    out.clear();
    let mut bad_field = None;
    let result = {
        let formatter = FiniteFormatter { path: Vec::new(), in_key: false, bad_field: &mut bad_field };
        let mut ser = serde_json::Serializer::with_formatter(&mut *out, formatter);
        msg.serialize(&mut ser)
    };
    match (result, bad_field) {
        (Ok(()), _) => Ok(()),
        (Err(_), Some(field)) => Err(EncodeFailure::NonFinite(field)),
        (Err(e), None) => Err(EncodeFailure::Json(e)),
    }
}
