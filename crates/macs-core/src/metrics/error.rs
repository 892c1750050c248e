//! [`MetricsError`]: input the metrics cannot measure.

/// Why a metric could not be computed.
///
/// Metrics are averages and distances over sets of samples, so the failures are about the
/// input: nothing to average, arrays whose shapes disagree, or values that would silently turn
/// an average into NaN. They are reported rather than guessed around, because a metric computed
/// on the wrong data looks exactly like a metric computed on the right data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// There was nothing to measure: no frames, no vertices, an empty sample.
    #[error("{what} is empty: there is nothing to measure")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// Two inputs that must have the same length do not.
    #[error("{what}: expected {expected} entries, got {got}")]
    SizeMismatch {
        /// Which input.
        what: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        got: usize,
    },
    /// An array has the wrong shape.
    #[error("{what}: expected shape {expected:?}, got {got:?}")]
    ShapeMismatch {
        /// Which array.
        what: &'static str,
        /// Its required shape; `0` stands for "any length" along that axis.
        expected: Vec<usize>,
        /// Its shape.
        got: Vec<usize>,
    },
    /// A value is NaN or infinite.
    #[error("{what} has a non-finite value at index {index}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// The flat index of the first bad value (for points, the point's index).
        index: usize,
    },
    /// The frame rate is zero, negative or not finite.
    #[error("frame rate must be finite and positive, got {fps}")]
    InvalidFps {
        /// The rejected rate.
        fps: f64,
    },
}

/// `fps` is finite and positive.
pub(crate) fn check_fps(fps: f64) -> Result<(), MetricsError> {
    if fps.is_finite() && fps > 0.0 {
        Ok(())
    } else {
        Err(MetricsError::InvalidFps { fps })
    }
}
