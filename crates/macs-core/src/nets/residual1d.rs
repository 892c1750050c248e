//! [`ResidualBlock1d`]: the UNet's unit, two GroupNorm → SiLU → Conv1d(k = 3) stages over the
//! frame axis with the step-and-condition embedding added between them (Ho et al.'s block in
//! 1D), plus a 1 × 1 convolution on the shortcut when the width changes.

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

/// One residual block, `[batch, channels_in, frames] → [batch, channels_out, frames]`.
#[derive(Module, Debug)]
pub struct ResidualBlock1d {
    /// Normalisation of the input.
    norm_in: GroupNorm,
    /// First convolution, `channels_in → channels_out`.
    conv_in: Conv1d,
    /// Projection of the embedding to a per-channel shift.
    embedding: Linear,
    /// Normalisation before the second convolution.
    norm_out: GroupNorm,
    /// Second convolution, `channels_out → channels_out`.
    conv_out: Conv1d,
    /// 1 × 1 convolution on the shortcut; `None` when the widths agree.
    shortcut: Option<Conv1d>,
    /// Whether the convolutions pad by repeating the edge frames ([`FramePadding::Edge`]).
    edge_padding: bool,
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
        padding: FramePadding,
        init: &mut SeededInit,
        device: &Device,
    ) -> Self {
        let shortcut = (channels_in != channels_out)
            .then(|| init.conv1d(&Conv1dConfig::new(channels_in, channels_out, 1), device));
        Self {
            norm_in: GroupNormConfig::new(groups, channels_in).init(device),
            conv_in: init.conv1d(&conv3(channels_in, channels_out, padding), device),
            embedding: init.linear(&LinearConfig::new(embedding_dim, channels_out), device),
            norm_out: GroupNormConfig::new(groups, channels_out).init(device),
            conv_out: init.conv1d(&conv3(channels_out, channels_out, padding), device),
            shortcut,
            edge_padding: padding == FramePadding::Edge,
        }
    }

    /// Applies the block to `x` `[batch, channels_in, frames]` given the embedding
    /// `[batch, embedding_dim]`.
    pub fn forward(&self, x: Tensor<3>, embedding: Tensor<2>) -> Tensor<3> {
        let edge = self.edge_padding;
        let h = conv_frames(&self.conv_in, silu(self.norm_in.forward(x.clone())), edge); // [batch, out, frames]
        let shift = self.embedding.forward(silu(embedding)); // [batch, out]
        let h = h + shift.unsqueeze_dim::<3>(2); // [batch, out, frames]
        let h = conv_frames(&self.conv_out, silu(self.norm_out.forward(h)), edge); // [batch, out, frames]
        let skip = match &self.shortcut {
            Some(conv) => conv1d(conv, x), // [batch, out, frames]
            None => x,                     // [batch, out, frames]
        };
        h + skip // [batch, out, frames]
    }
}
