//! Where a case's streamed output goes: samples of the recorded history and stroboscopic points, as they
//! are produced (bounded memory).

use crate::model::DIM;

/// Why a sink refused a sample. The case stops and reports it as [`super::CaseError::Sink`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SinkError {
    /// The recording behind the sink stopped (its own error is reported when the recording is finished).
    #[error("the recording stopped; its error is reported when the file is finished")]
    RecorderStopped,
    /// The sink was closed before the case ended.
    #[error("the sink was closed before the case ended")]
    Closed,
}

/// Receives the recorded output of a case as it is produced.
pub trait CaseSink {
    /// One sample of the recorded history, physical units (m, m/s), in [`crate::model::STATE_NAMES`] order.
    fn state_sample(&mut self, _t_s: f64, _x: &[f64; DIM]) -> Result<(), SinkError> {
        Ok(())
    }
    /// One stroboscopic point at the end of a system period, physical units.
    fn poincare_point(&mut self, _t_s: f64, _x: &[f64; DIM]) -> Result<(), SinkError> {
        Ok(())
    }
}

/// The sink that keeps nothing.
#[derive(Debug, Default)]
pub struct NoSink;
impl CaseSink for NoSink {}
