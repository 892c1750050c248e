//! Why a fit was refused.

/// Bad input to [`crate::fit_sequence`]. The fitter checks everything up front, so a fit that
/// starts never produces NaN.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// The clip has no frames.
    #[error("the sequence has no frames")]
    EmptySequence,
    /// A setting of the [`FitConfig`](crate::FitConfig) the solver cannot work with.
    #[error("fit setting {setting} is {value}; it needs {needs}")]
    InvalidConfig {
        /// The setting's field name.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        needs: &'static str,
    },
    /// A per-frame input has another length than the keypoints.
    #[error("{what}: expected {expected} frames (one per keypoint frame), got {got}")]
    FrameCountMismatch {
        /// Which input.
        what: &'static str,
        /// Number of keypoint frames.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// A target keypoint is NaN or infinite.
    #[error("frame {frame}, hand {hand}: keypoint {keypoint} is not finite")]
    NonFiniteKeypoint {
        /// Frame index.
        frame: usize,
        /// 0 = left, 1 = right.
        hand: usize,
        /// Keypoint index (MediaPipe order).
        keypoint: usize,
    },
    /// Contact probabilities do not cover the hand's vertices.
    #[error("frame {frame}, hand {hand}: {got} contact probabilities for {expected} vertices")]
    VertexCountMismatch {
        /// Frame index.
        frame: usize,
        /// 0 = left, 1 = right.
        hand: usize,
        /// The hand's vertex count.
        expected: usize,
        /// Probabilities given.
        got: usize,
    },
    /// A contact probability is NaN or infinite.
    #[error("frame {frame}, hand {hand}: a contact probability is not finite")]
    NonFiniteProbability {
        /// Frame index.
        frame: usize,
        /// 0 = left, 1 = right.
        hand: usize,
    },
    /// An object pose is NaN or infinite, or its quaternion is not of unit length (a scaled
    /// quaternion would scale and shear the object the hands are fitted to).
    #[error(
        "frame {frame}: the object pose is not a rigid transform (a finite translation and a unit quaternion)"
    )]
    InvalidObjectPose {
        /// Frame index.
        frame: usize,
    },
    /// Contact probabilities were given without an object to touch: L_touch would be dropped
    /// without a word, and the diagnostics' contact distance would read 0 as if none were asked.
    #[error("contact probabilities were given, but no object for the hands to touch")]
    ContactsWithoutObject,
}
