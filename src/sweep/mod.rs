//! Where everything meets: single cases (transient, analysis window, summary) and, later, speed sweeps.

pub mod case;

pub use case::{CaseError, CaseResult, CaseSink, CaseSummary, NoSink, run_case};
