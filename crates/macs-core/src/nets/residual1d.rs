//! [`ResidualBlock1d`]: the UNet's unit, two GroupNorm → SiLU → Conv1d(k = 3) stages over the
//! frame axis with the step-and-condition embedding added between them (Ho et al.'s block in
//! 1D) or scaling and shifting the second normalisation ([`BlockConditioning`]), plus a 1 × 1
//! convolution on the shortcut when the width changes.

use super::activation::silu;
use burn::module::Module;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig, PaddingConfig1d};
use burn::tensor::ops::PadMode;
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::conv_matmul::conv1d;
use super::seeded::SeededInit;

/// What a k = 3 convolution sees beyond the first and last frame.
///
/// Zeros (Burn's padding) make every clip look as if it dropped to 0 — the normalised mean
/// position — just outside its ends, and the network has to learn to undo that; measured on
/// TrajDiff v2, the largest accelerations of heavy objects sit at frames 1 and 118 of 120.
/// Repeating the edge frame shows a motion that simply continues.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FramePadding {
    /// One zero frame each side (the networks shipped before this option).
    #[default]
    Zeros,
    /// The first and last frame repeated once.
    Edge,
}

/// How the step-and-condition embedding enters a residual block.
///
/// A shift can only add a per-channel offset to the features; a condition that changes how
/// fast a motion unfolds (a heavier object is moved slower) is a gain on them more than an
/// offset. The scale-and-shift form (Dhariwal & Nichol's adaptive GroupNorm) multiplies the
/// normalised features by 1 + s and adds b, both projected from the embedding.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BlockConditioning {
    /// Add the projected embedding before the second normalisation (the networks shipped
    /// before this option).
    #[default]
    Shift,
    /// GroupNorm(h) · (1 + s) + b, s and b projected from the embedding.
    ScaleShift,
}

/// One residual block, `[batch, channels_in, frames] → [batch, channels_out, frames]`.
#[derive(Module, Debug)]
pub struct ResidualBlock1d {
    /// Normalisation of the input.
    norm_in: GroupNorm,
    /// First convolution, `channels_in → channels_out`.
    conv_in: Conv1d,
    /// Projection of the embedding to a per-channel shift (and scale, first, with
    /// [`BlockConditioning::ScaleShift`]).
    embedding: Linear,
    /// Normalisation before the second convolution.
    norm_out: GroupNorm,
    /// Second convolution, `channels_out → channels_out`.
    conv_out: Conv1d,
    /// 1 × 1 convolution on the shortcut; `None` when the widths agree.
    shortcut: Option<Conv1d>,
    /// Whether the convolutions pad by repeating the edge frames ([`FramePadding::Edge`]).
    edge_padding: bool,
    /// Whether the embedding scales and shifts ([`BlockConditioning::ScaleShift`]).
    scale_shift: bool,
}

/// A length-preserving k = 3 convolution: padded by itself with zeros, or unpadded for
/// [`pad_frames`] to add the edge frames.
pub(crate) fn conv3(
    channels_in: usize,
    channels_out: usize,
    padding: FramePadding,
) -> Conv1dConfig {
    let config = Conv1dConfig::new(channels_in, channels_out, 3);
    match padding {
        FramePadding::Zeros => config.with_padding(PaddingConfig1d::Explicit(1, 1)),
        FramePadding::Edge => config.with_padding(PaddingConfig1d::Valid),
    }
}

/// `conv` (built by [`conv3`]) on `x` `[batch, channels, frames]`, with the edge frames
/// repeated first when `edge_padding`.
pub(crate) fn conv_frames(conv: &Conv1d, x: Tensor<3>, edge_padding: bool) -> Tensor<3> {
    if edge_padding {
        conv1d(conv, x.pad([(1, 1)], PadMode::Edge)) // [batch, out, frames]
    } else {
        conv1d(conv, x) // [batch, out, frames]
    }
}

impl ResidualBlock1d {
    /// Builds the block with seeded weights; `groups` must divide both widths (GroupNorm).
    pub(crate) fn new(
        (channels_in, channels_out): (usize, usize),
        embedding_dim: usize,
        groups: usize,
        (padding, conditioning): (FramePadding, BlockConditioning),
        init: &mut SeededInit,
        device: &Device,
    ) -> Self {
        let projected = match conditioning {
            BlockConditioning::Shift => channels_out,
            BlockConditioning::ScaleShift => 2 * channels_out,
        };
        let shortcut = (channels_in != channels_out)
            .then(|| init.conv1d(&Conv1dConfig::new(channels_in, channels_out, 1), device));
        Self {
            norm_in: GroupNormConfig::new(groups, channels_in).init(device),
            conv_in: init.conv1d(&conv3(channels_in, channels_out, padding), device),
            embedding: init.linear(&LinearConfig::new(embedding_dim, projected), device),
            norm_out: GroupNormConfig::new(groups, channels_out).init(device),
            conv_out: init.conv1d(&conv3(channels_out, channels_out, padding), device),
            shortcut,
            edge_padding: padding == FramePadding::Edge,
            scale_shift: conditioning == BlockConditioning::ScaleShift,
        }
    }

    /// Applies the block to `x` `[batch, channels_in, frames]` given the embedding
    /// `[batch, embedding_dim]`.
    pub fn forward(&self, x: Tensor<3>, embedding: Tensor<2>) -> Tensor<3> {
        let edge = self.edge_padding;
        let h = conv_frames(&self.conv_in, silu(self.norm_in.forward(x.clone())), edge); // [batch, out, frames]
        let projected = self.embedding.forward(silu(embedding)); // [batch, out] or [batch, 2 out]
        let h = if self.scale_shift {
            let out = h.dims()[1];
            let scale = projected.clone().narrow(1, 0, out); // [batch, out]
            let shift = projected.narrow(1, out, out); // [batch, out]
            let h = self.norm_out.forward(h); // [batch, out, frames]
            h.clone() * scale.unsqueeze_dim::<3>(2) + h + shift.unsqueeze_dim::<3>(2)
        } else {
            self.norm_out.forward(h + projected.unsqueeze_dim::<3>(2)) // [batch, out, frames]
        };
        let h = conv_frames(&self.conv_out, silu(h), edge); // [batch, out, frames]
        let skip = match &self.shortcut {
            Some(conv) => conv1d(conv, x), // [batch, out, frames]
            None => x,                     // [batch, out, frames]
        };
        h + skip // [batch, out, frames]
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::module::Param;

    use super::*;
    use crate::diffusion::NoiseSource;

    fn block(conditioning: BlockConditioning, device: &Device) -> ResidualBlock1d {
        let layout = (FramePadding::Edge, conditioning);
        ResidualBlock1d::new((4, 8), 6, 2, layout, &mut SeededInit::new(3), device)
    }

    /// The block's output less its shortcut: what the embedding acts on.
    fn residual(block: &ResidualBlock1d, x: Tensor<3>, embedding: Tensor<2>) -> Tensor<3> {
        let skip = conv1d(block.shortcut.as_ref().unwrap(), x.clone());
        block.forward(x, embedding) - skip
    }

    #[test]
    fn a_scale_of_minus_one_silences_the_features_and_leaves_the_shift() {
        // With s = −1 the normalised features are multiplied by 0: whatever the input, the
        // residual branch sees only the shift b. A shift-only block has no such gain.
        let device = Device::flex();
        let mut scale_shift = block(BlockConditioning::ScaleShift, &device);
        let weight = scale_shift.embedding.weight.val().zeros_like();
        let bias: Vec<f32> = (0..16)
            .map(|k| if k < 8 { -1.0 } else { 0.1 * k as f32 })
            .collect();
        scale_shift.embedding.weight = Param::from_tensor(weight);
        scale_shift.embedding.bias = Some(Param::from_tensor(Tensor::from_floats(
            bias.as_slice(),
            &device,
        )));
        let embedding: Tensor<2> = NoiseSource::new(1).gaussian([2, 6], &device);
        let a: Tensor<3> = NoiseSource::new(2).gaussian([2, 4, 10], &device);
        let b: Tensor<3> = NoiseSource::new(3)
            .gaussian([2, 4, 10], &device)
            .mul_scalar(3.0);
        let difference = |block: &ResidualBlock1d| {
            let ra = residual(block, a.clone(), embedding.clone());
            let rb = residual(block, b.clone(), embedding.clone());
            (ra - rb).abs().max().into_scalar::<f32>()
        };
        assert!(
            difference(&scale_shift) < 1e-5,
            "{}",
            difference(&scale_shift)
        );
        assert!(difference(&block(BlockConditioning::Shift, &device)) > 1e-2);
    }

    #[test]
    fn the_scale_doubles_the_projection_and_a_shift_record_does_not_load() {
        let device = Device::flex();
        let shift = block(BlockConditioning::Shift, &device);
        let scale_shift = block(BlockConditioning::ScaleShift, &device);
        assert_eq!(scale_shift.num_params() - shift.num_params(), 6 * 8 + 8);
        let bytes = shift.into_record().into_bytes().unwrap();
        let record = burn::store::ModuleRecord::from_bytes(bytes).unwrap();
        assert!(scale_shift.try_load_record(record).is_err());
    }
}
