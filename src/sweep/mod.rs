//! Where everything meets: single cases (transient, analysis window, summary), their stability, and, later,
//! speed sweeps.

pub mod case;
pub mod recording;
pub mod stability;

pub use case::{CaseError, CaseResult, CaseSink, CaseSummary, NoSink, Setup, run_case};
pub use stability::{StabilityOptions, StabilityReport, analyse};
