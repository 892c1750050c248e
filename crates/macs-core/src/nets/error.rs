//! [`NetError`]: what can be wrong with a batch of clips, a sampled tensor or a training step.

use crate::diffusion::DiffusionError;
use crate::rotation::RotationError;

/// Why clips could not be turned into a network batch, a sample could not be turned back into
/// object poses, or a training step could not run.
///
/// Each variant carries the values a caller needs to fix the input, so the message is enough.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NetError {
    /// A batch (or a set of statistics) needs at least one clip.
    #[error("a batch needs at least one clip")]
    EmptyBatch,
    /// The clips of one batch must share a frame count, since they become one tensor.
    #[error("clip {clip} has {got} frames, but the batch has {expected}")]
    FrameMismatch {
        /// Index of the offending clip in the batch.
        clip: usize,
        /// Frames of the first clip.
        expected: usize,
        /// Frames of the offending clip.
        got: usize,
    },
    /// A tensor has the wrong shape for this network.
    #[error("expected a tensor of shape {expected}, got {got:?}")]
    ShapeMismatch {
        /// The expected shape, in words (`"[batch, 21, frames]"`).
        expected: &'static str,
        /// The shape given.
        got: Vec<usize>,
    },
    /// A value that should be finite is not (a diverged model, a corrupt statistic).
    #[error("{quantity} is {value}, which is not finite")]
    NonFinite {
        /// Which quantity.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The tensor's elements could not be read back as `f32`.
    #[error("could not read tensor data: {reason}")]
    TensorData {
        /// What Burn reported.
        reason: String,
    },
    /// The diffusion core refused the input (mass, timesteps, shapes).
    #[error(transparent)]
    Diffusion(#[from] DiffusionError),
    /// Procrustes could not recover a rotation from the reference vertices.
    #[error("frame {frame} of sample {sample}: {source}")]
    Rotation {
        /// Index of the sample in the batch.
        sample: usize,
        /// Frame index.
        frame: usize,
        /// What Procrustes reported.
        source: RotationError,
    },
}
