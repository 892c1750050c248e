//! HandDiff's data: the 126 keypoint channels per frame, their normalisation
//! ([`HandDataStats`]) and the batching of clips into keypoints, the trajectory they are
//! conditioned on and the mass/action condition ([`hand_batch`]).
//!
//! # Channel layout
//!
//! Channel 3k + c is coordinate c (x, y, z) of keypoint k, k = 0…41: the left hand's 21
//! MediaPipe keypoints, then the right hand's (the order of
//! [`Clip::keypoints`](crate::data::Clip::keypoints)), in metres relative to the object centre
//! of the same frame. It is TrajDiff's channels-first layout with points as three consecutive
//! channels, so the two losses share their terms (`motion_terms`), and a reshape to
//! `[batch, 42, 3, frames]` gives the points back.
//!
//! # Why this normalisation
//!
//! One per-axis mean, taken over all keypoints of both hands in all training frames, and ONE
//! scale shared by every channel, the RMS of all keypoint coordinates about that mean. The
//! mean removes where the hands sit around the object on average; a single scale keeps the
//! normalised keypoints the hands in uniformly scaled metres, so bone lengths, angles and
//! contact distances keep their meaning: a bone of length l is l / scale long in network
//! units whatever its direction, and the bone-length loss on normalised values is the loss in
//! metres divided by the scale², a constant. Per-channel scales would stretch each keypoint
//! along each axis differently, so a bone's normalised length would depend on its direction
//! and L_blen would no longer compare lengths. The statistics are stored in
//! [`HandDiffConfig`](super::HandDiffConfig), so a trained model always samples back into
//! metres with the numbers it was trained with.

use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::{MIN_SCALE_M, NetError, TrajBatch, TrajDataStats, trajectory_batch};
use crate::data::{Clip, TWO_HAND_KEYPOINTS};

/// Channels per frame: x, y, z of both hands' 42 keypoints.
pub const HAND_CHANNELS: usize = 3 * TWO_HAND_KEYPOINTS;

/// How HandDiff's channels are normalised (see the module docs for why this form).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HandDataStats {
    /// Per-axis mean of all keypoints over all training frames, metres, relative to the object
    /// centre.
    pub mean_m: [f32; 3],
    /// RMS of the keypoint coordinates about `mean_m`, metres (≥ [`MIN_SCALE_M`]).
    pub scale_m: f32,
}

impl HandDataStats {
    /// No normalisation at all: for tests and for data already on unit scale.
    pub const IDENTITY: HandDataStats = HandDataStats {
        mean_m: [0.0; 3],
        scale_m: 1.0,
    };

    /// Whether these statistics could have come from data.
    pub(crate) fn check(&self) -> Result<(), String> {
        super::traj_data::check_stats("keypoint statistics", &self.mean_m, &[self.scale_m])
    }

    /// The statistics of `clips` (the training split), accumulated in `f64`.
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no clips.
    pub fn from_clips<'a>(clips: impl IntoIterator<Item = &'a Clip>) -> Result<Self, NetError> {
        let (mut count, mut sum, mut square) = (0.0f64, [0.0f64; 3], [0.0f64; 3]);
        for clip in clips {
            for point in clip.keypoints().rows() {
                for (axis, &v) in point.iter().enumerate().take(3) {
                    sum[axis] += f64::from(v);
                    square[axis] += f64::from(v).powi(2);
                }
                count += 1.0;
            }
        }
        if count == 0.0 {
            return Err(NetError::EmptyBatch);
        }
        let mean = sum.map(|s| s / count);
        let variance: f64 = (0..3)
            .map(|a| (square[a] / count - mean[a].powi(2)).max(0.0))
            .sum::<f64>()
            / 3.0;
        Ok(Self {
            mean_m: mean.map(|m| m as f32),
            scale_m: (variance.sqrt() as f32).max(MIN_SCALE_M),
        })
    }

    /// The `[1, 126, 1]` offset tensor (the mean of each channel's axis): normalised =
    /// (metres − offset) / `scale_m`.
    pub fn offset(&self, device: &Device) -> Tensor<3> {
        let values: Vec<f32> = (0..HAND_CHANNELS).map(|c| self.mean_m[c % 3]).collect();
        Tensor::from_data(TensorData::new(values, [1, HAND_CHANNELS, 1]), device)
    }

    /// Metres → network units, `[batch, 126, frames]`.
    pub fn normalise(&self, x: Tensor<3>) -> Tensor<3> {
        let offset = self.offset(&x.device()); // [1, 126, 1]
        (x - offset).div_scalar(self.scale_m) // [batch, 126, frames]
    }

    /// Network units → metres, `[batch, 126, frames]`.
    pub fn denormalise(&self, x: Tensor<3>) -> Tensor<3> {
        let offset = self.offset(&x.device()); // [1, 126, 1]
        x.mul_scalar(self.scale_m) + offset // [batch, 126, frames]
    }
}

impl Default for HandDataStats {
    /// [`HandDataStats::IDENTITY`].
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// A training batch: the normalised clean keypoints x₀ and what they are conditioned on.
#[derive(Debug, Clone)]
pub struct HandBatch {
    /// `[batch, 126, frames]`, normalised with the batch's [`HandDataStats`].
    pub x0: Tensor<3>,
    /// `[batch, 21, frames]`: the object trajectory of the same clips, normalised with the
    /// batch's [`TrajDataStats`] (TrajDiff's layout, see [`trajectory_batch`]).
    pub trajectory: Tensor<3>,
    /// `[batch, 7]`: log₁₀ mass, then the action one-hot.
    pub condition: Tensor<2>,
}

/// Stacks `clips` (all of one frame count) into a [`HandBatch`]: keypoints normalised with
/// `hand_stats`, trajectories with `traj_stats`.
///
/// # Errors
///
/// [`NetError::EmptyBatch`] for no clips, [`NetError::FrameMismatch`] when frame counts
/// differ, and [`NetError::Diffusion`] for a mass the condition cannot encode.
pub fn hand_batch<'a>(
    clips: impl IntoIterator<Item = &'a Clip>,
    hand_stats: &HandDataStats,
    traj_stats: &TrajDataStats,
    device: &Device,
) -> Result<HandBatch, NetError> {
    let clips: Vec<&Clip> = clips.into_iter().collect();
    // Checks the batch (not empty, one frame count) and builds the trajectory and condition.
    let TrajBatch {
        x0: trajectory,
        condition,
    } = trajectory_batch(clips.iter().copied(), traj_stats, device)?;
    let frames = trajectory.dims()[2];
    let mut values = Vec::with_capacity(clips.len() * HAND_CHANNELS * frames);
    for clip in &clips {
        let keypoints = clip.keypoints(); // [frames, 42, 3]
        for channel in 0..HAND_CHANNELS {
            values.extend((0..frames).map(|f| keypoints[[f, channel / 3, channel % 3]]));
        }
    }
    let shape = [clips.len(), HAND_CHANNELS, frames];
    let metres: Tensor<3> = Tensor::from_data(TensorData::new(values, shape), device);
    Ok(HandBatch {
        x0: hand_stats.normalise(metres), // [batch, 126, frames]
        trajectory,                       // [batch, 21, frames]
        condition,                        // [batch, 7]
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::test_support::tiny_hand_clips;
    use super::*;

    #[test]
    fn batches_hold_keypoint_k_coordinate_c_in_channel_3k_plus_c() {
        let device = Device::flex();
        let frames = 7;
        let clips = tiny_hand_clips(3, frames);
        let hand_stats = HandDataStats::from_clips(&clips).unwrap();
        let traj_stats = TrajDataStats::from_clips(&clips).unwrap();
        let batch = hand_batch(&clips, &hand_stats, &traj_stats, &device).unwrap();
        assert_eq!(batch.x0.dims(), [3, HAND_CHANNELS, frames]);
        assert_eq!(batch.trajectory.dims(), [3, 21, frames]);
        assert_eq!(batch.condition.dims(), [3, 7]);
        let trajectory = trajectory_batch(&clips, &traj_stats, &device).unwrap();
        assert_eq!(batch.trajectory.into_data(), trajectory.x0.into_data());

        let metres = hand_stats.denormalise(batch.x0);
        let values = metres.into_data().try_into_vec::<f32>().unwrap();
        for (b, clip) in clips.iter().enumerate() {
            for ((f, k, c), &expected) in clip.keypoints().indexed_iter() {
                let got = values[(b * HAND_CHANNELS + 3 * k + c) * frames + f];
                assert!((got - expected).abs() < 1e-6, "clip {b} {f} {k} {c}");
            }
        }
    }

    #[test]
    fn normalised_keypoints_are_centred_unit_rms_and_uniformly_scaled() {
        let device = Device::flex();
        let clips = tiny_hand_clips(4, 9);
        let stats = HandDataStats::from_clips(&clips).unwrap();
        // Hands about 8–11 cm either side of the object: the scale is centimetres, not metres.
        assert!(stats.scale_m > 0.02 && stats.scale_m < 0.2, "{stats:?}");
        let batch = hand_batch(&clips, &stats, &TrajDataStats::IDENTITY, &device).unwrap();
        let x = batch.x0.reshape([4, 42, 3, 9]); // [batch, 42, 3, frames]
        let mean = x.clone().mean_dim(0).mean_dim(1).mean_dim(3).reshape([3]); // [3]
        let rms = x.clone().square().mean().sqrt().into_scalar::<f32>();
        assert!(mean.abs().max().into_scalar::<f32>() < 1e-5);
        assert!((rms - 1.0).abs() < 1e-4, "{rms}");
        // A bone is its length / scale long whatever its direction: wrist → thumb CMC of the
        // left hand in frame 0, measured in both units.
        let clip = &clips[0];
        let bone_m = (0..3)
            .map(|c| (clip.keypoints()[[0, 1, c]] - clip.keypoints()[[0, 0, c]]).powi(2))
            .sum::<f32>()
            .sqrt();
        let bone = (x.clone().narrow(1, 1, 1) - x.narrow(1, 0, 1))
            .narrow(0, 0, 1)
            .narrow(3, 0, 1)
            .square()
            .sum()
            .sqrt()
            .into_scalar::<f32>();
        assert!(
            (bone * stats.scale_m - bone_m).abs() < 1e-6,
            "{bone} {bone_m}"
        );
    }

    #[test]
    fn bad_batches_are_errors() {
        let device = Device::flex();
        assert_eq!(
            HandDataStats::from_clips(&[]).unwrap_err(),
            NetError::EmptyBatch
        );
        let (hand, traj) = (HandDataStats::IDENTITY, TrajDataStats::IDENTITY);
        let empty: [Clip; 0] = [];
        let error = hand_batch(&empty, &hand, &traj, &device).unwrap_err();
        assert_eq!(error, NetError::EmptyBatch);
        let mut clips = tiny_hand_clips(2, 6);
        clips.push(tiny_hand_clips(1, 5).remove(0));
        let error = hand_batch(&clips, &hand, &traj, &device).unwrap_err();
        assert_eq!(
            error,
            NetError::FrameMismatch {
                clip: 2,
                expected: 6,
                got: 5
            }
        );
    }
}
