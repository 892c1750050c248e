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
    /// A clip's hand meshes have another vertex count than the network predicts contacts for.
    #[error("clip {clip} has {got} vertices per hand, but the network has {expected}")]
    VertexCountMismatch {
        /// Index of the offending clip in the batch.
        clip: usize,
        /// Vertices per hand of the network.
        expected: usize,
        /// Vertices per hand of the clip.
        got: usize,
    },
    /// A path (given, or asked for by a resampling) needs a start and an end.
    #[error("a path needs at least 2 points, got {got}")]
    TooFewPathPoints {
        /// The number of points given or asked for.
        got: usize,
    },
    /// All points of a path coincide, so it has no direction to travel and no arc length to
    /// resample by.
    #[error("the path has zero length: all its points coincide")]
    ZeroLengthPath,
    /// A tensor has the wrong shape for this network.
    #[error("expected a tensor of shape {expected}, got {got:?}")]
    ShapeMismatch {
        /// The expected shape, in words (`"[batch, 21, frames]"`).
        expected: &'static str,
        /// The shape given.
        got: Vec<usize>,
    },
    /// A baseline was asked for what the other kind generates (hands of a trajectory
    /// baseline, or the reverse).
    #[error("this baseline generates {got}, not {expected}")]
    WrongBaseline {
        /// What was asked for (`traj` or `hand`).
        expected: &'static str,
        /// What it generates.
        got: &'static str,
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
    /// A config could not be written or read as JSON.
    #[error("model config: {reason}")]
    Config {
        /// What serde reported.
        reason: String,
    },
    /// Weights do not fit the model their config describes, or are not a weights file at all.
    #[error("weights do not fit the {model} model: {reason}")]
    Weights {
        /// Which network.
        model: &'static str,
        /// What Burn reported (missing or unused tensors, shape mismatches, a bad header).
        reason: String,
    },
    /// A pair of networks that cannot guide each other (see
    /// [`TrajGenerator::with_mass_guidance`](super::TrajGenerator::with_mass_guidance)).
    #[error("mass guidance needs {requirement}")]
    GuidanceMismatch {
        /// What the pair lacks.
        requirement: &'static str,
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
