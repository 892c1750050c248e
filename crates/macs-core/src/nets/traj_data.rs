//! TrajDiff's data: the 21 channels per frame, their normalisation ([`TrajDataStats`]) and
//! the batching of clips into `[batch, 21, frames]` ([`trajectory_batch`]).
//!
//! # Channel layout
//!
//! Channel 0–2 are the object centre x, y, z in the world frame (metres); channel 3 + 3k + c is
//! coordinate c of reference vertex k (order +x, −x, +y, −y, +z, −z of
//! [`object_reference_vertices`](crate::data::object_reference_vertices)) relative to the
//! centre.
//!
//! # Why this normalisation
//!
//! The translation gets a per-axis mean and standard deviation from the training clips: its
//! axes differ in offset (Y is height above the floor) and spread. The 18 vertex channels get
//! no offset (the ± vertices of a frame sum to zero, so their mean is exactly 0) and one shared
//! scale, the RMS of all vertex coordinates (r/√3 for radius r). A per-channel scale would
//! stretch the object differently along each world axis; one scale keeps the normalised
//! vertices a rigid object in scaled metres, so distances, rotations and Procrustes mean the
//! same before and after, and the reference-vertex loss can be computed on normalised values
//! (it equals the loss in metres divided by the scale², a constant that keeps it on the unit
//! scale of L_simple). The statistics are stored in [`TrajDiffConfig`](super::TrajDiffConfig),
//! so a trained model always samples back into metres with the numbers it was trained with.

use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::NetError;
use crate::data::Clip;
use crate::diffusion::{CONDITION_DIM, condition_tensor, condition_vector};

/// Channels per frame: the object translation (3) and the 6 reference vertices (18).
pub const TRAJ_CHANNELS: usize = 3 + 6 * 3;

/// The smallest standard deviation or scale used, in metres: a constant channel (an object
/// that never moves sideways) would otherwise divide by zero.
pub const MIN_SCALE_M: f32 = 1e-3;

/// How TrajDiff's channels are normalised (see the module docs for why this form).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajDataStats {
    /// Per-axis mean of the object centre over all training frames, metres.
    pub translation_mean_m: [f32; 3],
    /// Per-axis standard deviation of the object centre, metres (≥ [`MIN_SCALE_M`]).
    pub translation_std_m: [f32; 3],
    /// RMS of the reference-vertex coordinates, metres (≥ [`MIN_SCALE_M`]).
    pub vertex_scale_m: f32,
}

/// Means `what` are finite and scales at least [`MIN_SCALE_M`], as statistics computed from
/// clips always are. A config file's zero scale would put every sample on the mean (or
/// divide by it), a negative one mirror it, and neither is an error anywhere downstream.
pub(crate) fn check_stats(what: &str, means: &[f32], scales: &[f32]) -> Result<(), String> {
    if let Some(mean) = means.iter().find(|m| !m.is_finite()) {
        return Err(format!("{what}: a mean of {mean} m"));
    }
    match scales
        .iter()
        .find(|s| !(s.is_finite() && **s >= MIN_SCALE_M))
    {
        Some(scale) => Err(format!(
            "{what}: a scale of {scale} m, below the {MIN_SCALE_M} m any data gives"
        )),
        None => Ok(()),
    }
}

impl TrajDataStats {
    /// No normalisation at all: for tests and for data already on unit scale.
    pub const IDENTITY: TrajDataStats = TrajDataStats {
        translation_mean_m: [0.0; 3],
        translation_std_m: [1.0; 3],
        vertex_scale_m: 1.0,
    };

    /// Whether these statistics could have come from data (see `check_stats`).
    pub(crate) fn check(&self) -> Result<(), String> {
        let scales = [self.translation_std_m.as_slice(), &[self.vertex_scale_m]].concat();
        check_stats("trajectory statistics", &self.translation_mean_m, &scales)
    }

    /// The statistics of `clips` (the training split), accumulated in `f64`.
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no clips.
    pub fn from_clips<'a>(clips: impl IntoIterator<Item = &'a Clip>) -> Result<Self, NetError> {
        let (mut count, mut vertex_count) = (0.0f64, 0.0f64);
        let (mut sum, mut square, mut vertex_square) = ([0.0f64; 3], [0.0f64; 3], 0.0f64);
        for clip in clips {
            for row in clip.object_translation().rows() {
                for (axis, &v) in row.iter().enumerate().take(3) {
                    sum[axis] += f64::from(v);
                    square[axis] += f64::from(v).powi(2);
                }
                count += 1.0;
            }
            for &v in clip.object_reference_vertices() {
                vertex_square += f64::from(v).powi(2);
                vertex_count += 1.0;
            }
        }
        if count == 0.0 {
            return Err(NetError::EmptyBatch);
        }
        let mean = sum.map(|s| s / count);
        let std = std::array::from_fn(|a| {
            let variance = (square[a] / count - mean[a].powi(2)).max(0.0);
            (variance.sqrt() as f32).max(MIN_SCALE_M)
        });
        let vertex_scale = (vertex_square / vertex_count.max(1.0)).sqrt() as f32;
        Ok(Self {
            translation_mean_m: mean.map(|m| m as f32),
            translation_std_m: std,
            vertex_scale_m: vertex_scale.max(MIN_SCALE_M),
        })
    }

    /// The `[1, 21, 1]` offset and scale tensors: normalised = (metres − offset) / scale.
    pub fn offset_scale(&self, device: &Device) -> (Tensor<3>, Tensor<3>) {
        let mut offset = [0.0f32; TRAJ_CHANNELS];
        let mut scale = [self.vertex_scale_m; TRAJ_CHANNELS];
        offset[..3].copy_from_slice(&self.translation_mean_m);
        scale[..3].copy_from_slice(&self.translation_std_m);
        let tensor = |values: [f32; TRAJ_CHANNELS]| {
            Tensor::from_data(
                TensorData::new(values.to_vec(), [1, TRAJ_CHANNELS, 1]),
                device,
            )
        };
        (tensor(offset), tensor(scale))
    }

    /// Metres → network units, `[batch, 21, frames]`.
    pub fn normalise(&self, x: Tensor<3>) -> Tensor<3> {
        let (offset, scale) = self.offset_scale(&x.device());
        (x - offset) / scale // [batch, 21, frames]
    }

    /// Network units → metres, `[batch, 21, frames]`.
    pub fn denormalise(&self, x: Tensor<3>) -> Tensor<3> {
        let (offset, scale) = self.offset_scale(&x.device());
        x * scale + offset // [batch, 21, frames]
    }
}

impl Default for TrajDataStats {
    /// [`TrajDataStats::IDENTITY`].
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// A training batch: the normalised clean trajectories x₀ and their conditions c.
#[derive(Debug, Clone)]
pub struct TrajBatch {
    /// `[batch, 21, frames]`, normalised with the batch's [`TrajDataStats`].
    pub x0: Tensor<3>,
    /// `[batch, 7]`: log₁₀ mass, then the action one-hot.
    pub condition: Tensor<2>,
}

/// Stacks `clips` (all of one frame count) into a [`TrajBatch`] normalised with `stats`.
///
/// # Errors
///
/// [`NetError::EmptyBatch`] for no clips, [`NetError::FrameMismatch`] when frame counts
/// differ, and [`NetError::Diffusion`] for a mass the condition cannot encode.
pub fn trajectory_batch<'a>(
    clips: impl IntoIterator<Item = &'a Clip>,
    stats: &TrajDataStats,
    device: &Device,
) -> Result<TrajBatch, NetError> {
    let clips: Vec<&Clip> = clips.into_iter().collect();
    let frames = clips.first().ok_or(NetError::EmptyBatch)?.frames();
    let mut values = Vec::with_capacity(clips.len() * TRAJ_CHANNELS * frames);
    let mut conditions: Vec<[f32; CONDITION_DIM]> = Vec::with_capacity(clips.len());
    for (index, clip) in clips.iter().enumerate() {
        if clip.frames() != frames {
            let got = clip.frames();
            return Err(NetError::FrameMismatch {
                clip: index,
                expected: frames,
                got,
            });
        }
        let translation = clip.object_translation();
        let vertices = clip.object_reference_vertices();
        for channel in 0..TRAJ_CHANNELS {
            values.extend((0..frames).map(|f| match channel {
                0..3 => translation[[f, channel]],
                _ => vertices[[f, (channel - 3) / 3, (channel - 3) % 3]],
            }));
        }
        conditions.push(condition_vector(clip.mass_kg(), Some(clip.action()))?);
    }
    let shape = [clips.len(), TRAJ_CHANNELS, frames];
    let metres: Tensor<3> = Tensor::from_data(TensorData::new(values, shape), device);
    Ok(TrajBatch {
        x0: stats.normalise(metres),                      // [batch, 21, frames]
        condition: condition_tensor(&conditions, device), // [batch, 7]
    })
}
