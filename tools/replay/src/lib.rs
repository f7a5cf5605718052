//! gearsfd-replay: streams gearsfd MCAP recordings to the Rerun viewer.
//!
//! Layers, one way: [`input`] opens a recording through the tools' validated reader; [`mapping`] turns a recording (read with `gearsfd::record::Reader`) into a
//! list of viewer-free [`items::Item`]s — entity path, timeline values, component arrays;
//! [`select`] chooses the cases; [`sink`] sends items and the default blueprint to a Rerun
//! recording stream; the binary parses flags, reports progress and decides the exit code.
//! Every entity path is documented in `tools/replay/README.md`.

pub mod input;
pub mod items;
pub mod mapping;
pub mod select;
pub mod sink;
