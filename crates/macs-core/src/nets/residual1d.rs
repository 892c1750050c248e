//! [`ResidualBlock1d`]: the UNet's unit, two GroupNorm → SiLU → Conv1d(k = 3) stages over the
//! frame axis with the step-and-condition embedding added between them (Ho et al.'s block in
//! 1D), plus a 1 × 1 convolution on the shortcut when the width changes.

use burn::module::Module;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig, PaddingConfig1d};
use burn::tensor::activation::silu;
use burn::tensor::{Device, Tensor};

use super::seeded::SeededInit;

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
}

/// A length-preserving k = 3 convolution (one frame of zero padding each side).
pub(crate) fn conv3(channels_in: usize, channels_out: usize) -> Conv1dConfig {
    Conv1dConfig::new(channels_in, channels_out, 3).with_padding(PaddingConfig1d::Explicit(1, 1))
}

impl ResidualBlock1d {
    /// Builds the block with seeded weights; `groups` must divide both widths (GroupNorm).
    pub(crate) fn new(
        channels_in: usize,
        channels_out: usize,
        embedding_dim: usize,
        groups: usize,
        init: &mut SeededInit,
        device: &Device,
    ) -> Self {
        let shortcut = (channels_in != channels_out)
            .then(|| init.conv1d(&Conv1dConfig::new(channels_in, channels_out, 1), device));
        Self {
            norm_in: GroupNormConfig::new(groups, channels_in).init(device),
            conv_in: init.conv1d(&conv3(channels_in, channels_out), device),
            embedding: init.linear(&LinearConfig::new(embedding_dim, channels_out), device),
            norm_out: GroupNormConfig::new(groups, channels_out).init(device),
            conv_out: init.conv1d(&conv3(channels_out, channels_out), device),
            shortcut,
        }
    }

    /// Applies the block to `x` `[batch, channels_in, frames]` given the embedding
    /// `[batch, embedding_dim]`.
    pub fn forward(&self, x: Tensor<3>, embedding: Tensor<2>) -> Tensor<3> {
        let h = self.conv_in.forward(silu(self.norm_in.forward(x.clone()))); // [batch, out, frames]
        let shift = self.embedding.forward(silu(embedding)); // [batch, out]
        let h = h + shift.unsqueeze_dim::<3>(2); // [batch, out, frames]
        let h = self.conv_out.forward(silu(self.norm_out.forward(h))); // [batch, out, frames]
        let skip = match &self.shortcut {
            Some(conv) => conv.forward(x), // [batch, out, frames]
            None => x,                     // [batch, out, frames]
        };
        h + skip // [batch, out, frames]
    }
}
