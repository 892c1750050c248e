//! ConNet's data: the channels it reads per frame, their normalisation ([`ContactDataStats`]),
//! the batching of clips with their contact labels ([`contact_batch`]) and the share of labels
//! that are contacts ([`positive_fraction`]).
//!
//! # Input layout
//!
//! Per frame, [`CONTACT_INPUT_CHANNELS`] = 154 channels: the 42 keypoints (left hand first) as
//! channel 3k + c, the 21 trajectory channels of [`trajectory_batch`] (object centre and
//! reference vertices, normalised as TrajDiff's), and the 7 condition values (log₁₀ mass,
//! action one-hot) repeated on every frame (broadcast inside [`ConNet`](super::ConNet)).
//!
//! # Why one keypoint scale and no offset
//!
//! The keypoints are relative to the object centre, so the origin already is the one point that
//! matters for contact: whether a vertex touches the object depends on how far its joints are
//! from the centre compared with the object's size. Subtracting a per-axis mean would move that
//! origin, and per-axis scales would squash the hand differently along each world axis. One
//! scale, the RMS of all keypoint coordinates of the training clips (about 9 cm on the
//! procedural dataset), keeps the hand rigid and the object at 0 while bringing the values to
//! unit scale, the same choice TrajDiff makes for its reference vertices.

use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::{MIN_SCALE_M, NetError, TRAJ_CHANNELS, TrajDataStats, trajectory_batch};
use crate::data::{Clip, TWO_HAND_KEYPOINTS};
use crate::diffusion::CONDITION_DIM;
use crate::hand::Side;

/// Keypoint channels per frame: 42 keypoints × xyz.
pub const KEYPOINT_CHANNELS: usize = 3 * TWO_HAND_KEYPOINTS;

/// Input channels per frame of ConNet: keypoints, trajectory, condition.
pub const CONTACT_INPUT_CHANNELS: usize = KEYPOINT_CHANNELS + TRAJ_CHANNELS + CONDITION_DIM;

/// How ConNet's inputs are normalised (see the module docs for why this form).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactDataStats {
    /// The normalisation of the 21 trajectory channels, as for TrajDiff.
    pub trajectory: TrajDataStats,
    /// RMS of the object-relative keypoint coordinates, metres (≥ [`MIN_SCALE_M`]).
    pub keypoint_scale_m: f32,
}

impl ContactDataStats {
    /// No normalisation at all: for tests and for data already on unit scale.
    pub const IDENTITY: ContactDataStats = ContactDataStats {
        trajectory: TrajDataStats::IDENTITY,
        keypoint_scale_m: 1.0,
    };

    /// Whether these statistics could have come from data.
    pub(crate) fn check(&self) -> Result<(), String> {
        self.trajectory.check()?;
        super::traj_data::check_stats("keypoint statistics", &[], &[self.keypoint_scale_m])
    }

    /// The statistics of `clips` (the training split), accumulated in `f64`.
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no clips.
    pub fn from_clips<'a>(clips: impl IntoIterator<Item = &'a Clip>) -> Result<Self, NetError> {
        let clips: Vec<&Clip> = clips.into_iter().collect();
        let trajectory = TrajDataStats::from_clips(clips.iter().copied())?;
        let (mut square, mut count) = (0.0f64, 0.0f64);
        for &v in clips.iter().flat_map(|clip| clip.keypoints()) {
            square += f64::from(v).powi(2);
            count += 1.0;
        }
        let scale = (square / count.max(1.0)).sqrt() as f32;
        Ok(Self {
            trajectory,
            keypoint_scale_m: scale.max(MIN_SCALE_M),
        })
    }

    /// Object-relative keypoints in metres → network units, `[batch, 126, frames]`.
    pub fn normalise_keypoints(&self, keypoints_m: Tensor<3>) -> Tensor<3> {
        keypoints_m / self.keypoint_scale_m // [batch, 126, frames]
    }
}

impl Default for ContactDataStats {
    /// [`ContactDataStats::IDENTITY`].
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// A ConNet batch: normalised inputs and the contact labels of every vertex.
#[derive(Debug, Clone)]
pub struct ContactBatch {
    /// `[batch, 126, frames]`: keypoints, normalised with the batch's [`ContactDataStats`].
    pub keypoints: Tensor<3>,
    /// `[batch, 21, frames]`: the object trajectory, normalised as TrajDiff's.
    pub trajectory: Tensor<3>,
    /// `[batch, 7]`: log₁₀ mass, then the action one-hot.
    pub condition: Tensor<2>,
    /// `[batch, 2V, frames]`: 1 where a vertex touches the object, channel v for vertex v of
    /// the left hand, V + v for the right.
    pub targets: Tensor<3>,
}

/// Stacks `clips` (all of one frame count, all with `vertex_count` vertices per hand) into a
/// [`ContactBatch`] normalised with `stats`, labels from [`Clip::contacts`].
///
/// # Errors
///
/// [`NetError::EmptyBatch`] for no clips, [`NetError::FrameMismatch`] when frame counts
/// differ, [`NetError::VertexCountMismatch`] for a clip with another vertex count, and
/// [`NetError::Diffusion`] for a mass the condition cannot encode.
pub fn contact_batch<'a>(
    clips: impl IntoIterator<Item = &'a Clip>,
    stats: &ContactDataStats,
    vertex_count: usize,
    device: &Device,
) -> Result<ContactBatch, NetError> {
    let clips: Vec<&Clip> = clips.into_iter().collect();
    check_vertex_counts(clips.iter().copied(), vertex_count)?;
    // Checks the clips and frame counts, so the loops below index safely.
    let trajectory = trajectory_batch(clips.iter().copied(), &stats.trajectory, device)?;
    let frames = trajectory.x0.dims()[2];
    let mut targets = Vec::with_capacity(clips.len() * 2 * vertex_count * frames);
    for clip in &clips {
        let contacts = clip.contacts();
        for side in Side::BOTH {
            for v in 0..vertex_count {
                targets.extend((0..frames).map(|f| f32::from(u8::from(contacts.get(f, side, v)))));
            }
        }
    }
    let targets = TensorData::new(targets, [clips.len(), 2 * vertex_count, frames]);
    Ok(ContactBatch {
        keypoints: keypoint_batch(&clips, stats, device), // [batch, 126, frames]
        trajectory: trajectory.x0,                        // [batch, 21, frames]
        condition: trajectory.condition,                  // [batch, 7]
        targets: Tensor::from_data(targets, device),      // [batch, 2V, frames]
    })
}

/// The object-relative keypoints of `clips` (all of one frame count, checked by the caller),
/// normalised with `stats`, `[batch, 126, frames]`.
pub(crate) fn keypoint_batch(
    clips: &[&Clip],
    stats: &ContactDataStats,
    device: &Device,
) -> Tensor<3> {
    let frames = clips.first().map_or(0, |clip| clip.frames());
    let mut keypoints = Vec::with_capacity(clips.len() * KEYPOINT_CHANNELS * frames);
    for clip in clips {
        let points = clip.keypoints();
        for channel in 0..KEYPOINT_CHANNELS {
            keypoints.extend((0..frames).map(|f| points[[f, channel / 3, channel % 3]]));
        }
    }
    let shape = [clips.len(), KEYPOINT_CHANNELS, frames];
    let metres: Tensor<3> = Tensor::from_data(TensorData::new(keypoints, shape), device);
    stats.normalise_keypoints(metres) // [batch, 126, frames]
}

/// Every clip has `vertex_count` vertices per hand.
///
/// # Errors
///
/// [`NetError::VertexCountMismatch`] naming the first clip that has not.
pub(crate) fn check_vertex_counts<'a>(
    clips: impl IntoIterator<Item = &'a Clip>,
    vertex_count: usize,
) -> Result<(), NetError> {
    match clips
        .into_iter()
        .enumerate()
        .find(|(_, c)| c.vertex_count() != vertex_count)
    {
        Some((clip, c)) => Err(NetError::VertexCountMismatch {
            clip,
            expected: vertex_count,
            got: c.vertex_count(),
        }),
        None => Ok(()),
    }
}

/// The share of contact labels that are 1 over all frames, hands and vertices of `clips`: how
/// rare contacts are, which sets the loss's positive weight
/// ([`contact_positive_weight`](super::contact_positive_weight)).
///
/// # Errors
///
/// [`NetError::EmptyBatch`] when the clips hold no labels at all.
pub fn positive_fraction<'a>(clips: impl IntoIterator<Item = &'a Clip>) -> Result<f64, NetError> {
    let (mut positive, mut total) = (0u64, 0u64);
    for clip in clips {
        let contacts = clip.contacts();
        for f in 0..contacts.frames() {
            for side in Side::BOTH {
                positive += contacts.count(f, side) as u64;
            }
        }
        total += (contacts.frames() * 2 * contacts.vertex_count()) as u64;
    }
    if total == 0 {
        return Err(NetError::EmptyBatch);
    }
    Ok(positive as f64 / total as f64)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::readback::floats;
    use super::super::test_support::tiny_clips;
    use super::*;

    #[test]
    fn a_batch_lays_out_keypoints_and_labels_as_documented() {
        let device = Device::flex();
        let clips = tiny_clips(2, 6);
        let stats = ContactDataStats::from_clips(&clips).unwrap();
        let batch = contact_batch(&clips, &stats, 4, &device).unwrap();
        assert_eq!(batch.keypoints.dims(), [2, KEYPOINT_CHANNELS, 6]);
        assert_eq!(
            (batch.trajectory.dims(), batch.condition.dims()),
            ([2, 21, 6], [2, 7])
        );
        assert_eq!(batch.targets.dims(), [2, 8, 6]);
        let keypoints = floats(batch.keypoints).unwrap();
        let targets = floats(batch.targets).unwrap();
        let (k, c, f) = (29, 2, 4); // a right-hand keypoint
        let expected = clips[1].keypoints()[[f, k, c]] / stats.keypoint_scale_m;
        assert_eq!(keypoints[(KEYPOINT_CHANNELS + 3 * k + c) * 6 + f], expected);
        for (side, hand) in [(Side::Left, 0), (Side::Right, 1)] {
            for v in 0..4 {
                for f in 0..6 {
                    let label = targets[((8 + 4 * hand + v) * 6) + f];
                    assert_eq!(label == 1.0, clips[1].contact(f, side, v));
                }
            }
        }
        // The scale is the RMS of the keypoint coordinates.
        let all: Vec<f64> = clips
            .iter()
            .flat_map(|c| {
                c.keypoints()
                    .iter()
                    .map(|&v| f64::from(v))
                    .collect::<Vec<_>>()
            })
            .collect();
        let rms = (all.iter().map(|v| v * v).sum::<f64>() / all.len() as f64).sqrt();
        assert!((f64::from(stats.keypoint_scale_m) - rms).abs() < 1e-6);
    }

    #[test]
    fn the_positive_fraction_counts_every_label() {
        let clips = tiny_clips(3, 10);
        let mut positive = 0;
        for clip in &clips {
            for f in 0..10 {
                for side in Side::BOTH {
                    positive += (0..4).filter(|&v| clip.contact(f, side, v)).count();
                }
            }
        }
        let expected = positive as f64 / (3 * 10 * 2 * 4) as f64;
        assert_eq!(positive_fraction(&clips).unwrap(), expected);
        assert!(expected > 0.0 && expected < 1.0);
        assert_eq!(positive_fraction(&[]), Err(NetError::EmptyBatch));
    }

    #[test]
    fn clips_of_another_vertex_count_are_refused() {
        let clips = tiny_clips(2, 6);
        let error = contact_batch(&clips, &ContactDataStats::IDENTITY, 5, &Device::flex());
        assert_eq!(
            error.unwrap_err(),
            NetError::VertexCountMismatch {
                clip: 0,
                expected: 5,
                got: 4
            }
        );
    }
}
